/* gelos — rows of a plain-column capture to a take (see capture_rows.h). */
#include "capture_rows.h"

#include <math.h>
#include <string.h>

gelos_status capture_rows_init(capture_rows *r, size_t n_markers)
{
    size_t bytes;
    memset(r, 0, sizeof *r);
    if (gelos_mul_overflow(n_markers, 3 * sizeof(double), &bytes))
        return GELOS_ERR_OVERFLOW;
    r->n_markers = n_markers;
    r->names = gelos_calloc(n_markers ? n_markers : 1, sizeof *r->names);
    return r->names ? GELOS_OK : GELOS_ERR_NOMEM;
}

void capture_rows_free(capture_rows *r)
{
    size_t i;
    if (!r)
        return;
    for (i = 0; r->names && i < r->n_markers; i++)
        gelos_free(r->names[i]);
    gelos_free(r->names);
    gelos_free(r->xyz);
    gelos_free(r->time);
    memset(r, 0, sizeof *r);
}

double *capture_rows_add(capture_rows *r)
{
    size_t per = r->n_markers * 3, i;
    double *row;
    if (r->n_rows == r->cap) {
        size_t nc = r->cap ? r->cap * 2 : 256, cells;
        double *nx, *nt;
        if (gelos_mul_overflow(nc, per ? per : 1, &cells))
            return NULL;
        nx = gelos_reallocarray(r->xyz, cells, sizeof *nx);
        if (!nx)
            return NULL;
        r->xyz = nx;
        nt = gelos_reallocarray(r->time, nc, sizeof *nt);
        if (!nt)
            return NULL;
        r->time = nt;
        r->cap = nc;
    }
    row = r->xyz + r->n_rows * per;
    for (i = 0; i < per; i++)
        row[i] = NAN;
    r->time[r->n_rows] = NAN;
    r->n_rows++;
    return row;
}

int capture_cell_value(gelos_span cell, const char *missing, double *out)
{
    gelos_span s = gelos_span_trim(cell);
    *out = NAN;
    if (s.n == 0 || (missing && missing[0] && gelos_span_eq(s, missing)))
        return GELOS_TEXT_OK;
    return gelos_span_to_double(s, out);
}

static char *unique_name(const capture_rows *r, gelos_take *t, size_t m)
{
    gelos_span s = gelos_span_trim(gelos_span_cstr(r->names[m]));
    char *base = s.n ? gelos_span_dup(s) : gelos_asprintf("Marker %zu", m + 1);
    char *name = base;
    unsigned k = 2;
    while (name && gelos_take_find_marker(t, name) >= 0) {
        if (name != base)
            gelos_free(name);
        name = gelos_asprintf("%s (%u)", base, k++);
    }
    if (name != base)
        gelos_free(base);
    return name;
}

gelos_status capture_rows_to_take(const capture_rows *r, double rate, double unit_mm,
                                  const char *path, gelos_take *t, gelos_diag *d)
{
    gelos_status st;
    size_t f, m;
    memset(t, 0, sizeof *t);
    t->neutral_frame = -1;
    if (r->n_rows == 0)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, path, 0, 0, -1,
                              "expected at least one frame of data, found none");
    if (!(rate > 0) || !isfinite(rate))
        return gelos_diag_set(d, GELOS_ERR_FORMAT, path, 0, 0, -1,
                              "expected a positive frame rate, found %g", rate);
    st = gelos_take_alloc(t, r->n_rows, r->n_markers, 0);
    if (st)
        return gelos_diag_set(d, st, path, 0, 0, -1, "out of memory for %zu frames of %zu markers",
                              r->n_rows, r->n_markers);
    t->rate = rate;
    t->coords = GELOS_COORDS_LAB;
    t->start_time = isfinite(r->time[0]) ? r->time[0] : 0;
    for (m = 0; m < r->n_markers; m++) {
        char *name = unique_name(r, t, m);
        if (!name) {
            gelos_take_free(t);
            return gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
        }
        t->marker_names[m] = name;
    }
    for (f = 0; f < r->n_rows; f++)
        for (m = 0; m < r->n_markers; m++) {
            const double *v = r->xyz + (f * r->n_markers + m) * 3;
            double p[3];
            if (!isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2]))
                continue;
            p[0] = v[0] * unit_mm;
            p[1] = v[1] * unit_mm;
            p[2] = v[2] * unit_mm;
            gelos_take_set_sample(t, f, m, p, GELOS_SAMPLE_OBSERVED);
        }
    if (r->n_partial)
        gelos_diag_warn(d, "%s: %zu samples had only some of X, Y, Z; read as missing", path,
                        r->n_partial);
    return GELOS_OK;
}

static int cmp_dbl(const void *a, const void *b)
{
    return gelos_cmp_double(a, b);
}

double capture_rows_rate_from_time(const capture_rows *r)
{
    size_t i, n = 0;
    double *dt, med = 0;
    if (r->n_rows < 2)
        return 0;
    dt = gelos_mallocarray(r->n_rows - 1, sizeof *dt);
    if (!dt)
        return 0;
    for (i = 1; i < r->n_rows; i++) {
        double s = r->time[i] - r->time[i - 1];
        if (isfinite(s) && s > 0)
            dt[n++] = s;
    }
    gelos_sort(dt, n, sizeof *dt, cmp_dbl);
    if (n)
        med = dt[n / 2];
    /* Times written with few decimals (0.016667) make each step a little
     * off; when the steps agree to 1 %, the span over all of them is the
     * better estimate. */
    if (n == r->n_rows - 1 && dt[0] > 0.99 * med && dt[n - 1] < 1.01 * med)
        med = (r->time[r->n_rows - 1] - r->time[0]) / (double)n;
    gelos_free(dt);
    return med > 0 ? 1.0 / med : 0;
}

gelos_status capture_split(capture_cells *c, const char *line, size_t len, char delim)
{
    gelos_cursor cur;
    c->n = 0;
    gelos_cursor_init(&cur, line, len);
    for (;;) {
        gelos_span w;
        if (c->n == c->cap) {
            gelos_span *nv = gelos_grow(c->v, &c->cap, c->cap + 1, sizeof *nv, 64);
            if (!nv)
                return GELOS_ERR_NOMEM;
            c->v = nv;
        }
        gelos_cursor_until(&cur, &w, delim);
        c->v[c->n++] = w;
        if (gelos_cursor_char(&cur, delim))
            break;
    }
    return GELOS_OK;
}

void capture_cells_free(capture_cells *c)
{
    if (!c)
        return;
    gelos_free(c->v);
    memset(c, 0, sizeof *c);
}

int capture_cells_blank(const capture_cells *c)
{
    size_t i;
    for (i = 0; i < c->n; i++)
        if (gelos_span_trim(c->v[i]).n)
            return 0;
    return 1;
}

int capture_next_line(capture_lines *r, gelos_status *st)
{
    int got = gelos_src_getline(r->src, &r->line, &r->len);
    if (got < 0) {
        *st = gelos_src_error(r->src) ? GELOS_ERR_IO : GELOS_ERR_NOMEM;
        gelos_diag_set(r->d, *st, r->name, r->line_no + 1, 0, -1,
                       *st == GELOS_ERR_IO ? "read error" : "out of memory reading a line");
        return -1;
    }
    if (got > 0) {
        r->line_no++;
        if (r->split_delim && capture_split(&r->cells, r->line, r->len, r->split_delim)) {
            *st =
                gelos_diag_set(r->d, GELOS_ERR_NOMEM, r->name, r->line_no, 0, -1, "out of memory");
            return -1;
        }
    }
    return got;
}

unsigned long capture_col(const capture_lines *r, gelos_span cell)
{
    return cell.p ? (unsigned long)(cell.p - r->line) + 1 : 1;
}
