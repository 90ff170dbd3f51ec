/* gelos — generic marker columns: reader.
 *
 * There is no spec: this is the layout data sets use when they publish
 * marker trajectories as a table (a CSV from pandas, R's write.csv, a
 * MATLAB writetable, a lab's own script). What such files share, and what
 * is taken from them here:
 *  - one header line of column names; coordinate columns named
 *    <marker>_x / <marker>.X / "<marker> X" (pandas' flattened MultiIndex,
 *    R's make.names, spreadsheets), X, Y, Z adjacent;
 *  - optionally a frame column and a time column (seconds);
 *  - missing values as empty cells, "NA" (R), "NaN" / "nan" (MATLAB,
 *    numpy) or another token given in the options;
 *  - units and frame rate stated elsewhere (a README, a paper), so given in
 *    the options; without a rate, the time column's median step is used.
 * Quoted cells are taken as quoted CSV ("a""b" is a"b), as R quotes its
 * header names.
 */
#include "gelos_columns.h"

#include <math.h>
#include <string.h>

#include "capture_rows.h"
#include "gelos_text.h"

void gelos_columns_opts_default(gelos_columns_opts *o)
{
    memset(o, 0, sizeof *o);
    o->unit_mm = 1;
    memcpy(o->missing, "NA", 3);
}

static int copy_span(char *dst, size_t n, gelos_span s)
{
    if (s.n >= n)
        return 1;
    if (s.n)
        memcpy(dst, s.p, s.n);
    dst[s.n] = 0;
    return 0;
}

gelos_status gelos_columns_opts_parse(const char *spec, gelos_columns_opts *o, gelos_diag *d)
{
    gelos_cursor c;
    char buf[64];
    gelos_columns_opts_default(o);
    if (!spec)
        return GELOS_OK;
    gelos_cursor_init(&c, spec, strlen(spec));
    while (!gelos_cursor_eof(&c)) {
        gelos_span item, key, val;
        const char *at = c.p;
        gelos_cursor ic;
        gelos_cursor_until(&c, &item, ',');
        gelos_cursor_char(&c, ',');
        item = gelos_span_trim(item);
        if (!item.n)
            continue;
        gelos_cursor_init(&ic, item.p, item.n);
        gelos_cursor_until(&ic, &key, '=');
        if (gelos_cursor_char(&ic, '='))
            return gelos_diag_set(
                d, GELOS_ERR_FORMAT, "--columns", 0, (unsigned long)(at - spec) + 1, -1,
                "expected key=value, found \"%s\"", gelos_span_show(item, buf, sizeof buf));
        val = gelos_span_trim(gelos_cursor_rest(&ic));
        key = gelos_span_trim(key);
        if (gelos_span_eq(key, "rate")) {
            if (gelos_span_to_double(val, &o->rate) || !(o->rate > 0))
                goto bad;
        } else if (gelos_span_eq(key, "units")) {
            if (gelos_span_ieq(val, "mm"))
                o->unit_mm = 1;
            else if (gelos_span_ieq(val, "cm"))
                o->unit_mm = 10;
            else if (gelos_span_ieq(val, "m"))
                o->unit_mm = 1000;
            else
                goto bad;
        } else if (gelos_span_eq(key, "missing")) {
            if (copy_span(o->missing, sizeof o->missing, val))
                goto bad;
        } else if (gelos_span_eq(key, "delim")) {
            if (gelos_span_eq(val, "comma"))
                o->delim = ',';
            else if (gelos_span_eq(val, "tab"))
                o->delim = '\t';
            else if (gelos_span_eq(val, "semicolon"))
                o->delim = ';';
            else
                goto bad;
        } else if (gelos_span_eq(key, "time")) {
            if (copy_span(o->time_column, sizeof o->time_column, val))
                goto bad;
        } else {
            return gelos_diag_set(d, GELOS_ERR_FORMAT, "--columns", 0,
                                  (unsigned long)(at - spec) + 1, -1,
                                  "expected rate, units, missing, delim or time, found \"%s\"",
                                  gelos_span_show(key, buf, sizeof buf));
        }
        continue;
    bad:
        return gelos_diag_set(d, GELOS_ERR_FORMAT, "--columns", 0, (unsigned long)(at - spec) + 1,
                              -1, "expected %s, found \"%s\"",
                              gelos_span_eq(key, "rate")    ? "rate=<Hz above 0>"
                              : gelos_span_eq(key, "units") ? "units=mm, cm or m"
                              : gelos_span_eq(key, "delim") ? "delim=comma, tab or semicolon"
                                                            : "a value under 32 bytes",
                              gelos_span_show(item, buf, sizeof buf));
    }
    return GELOS_OK;
}

/* What a column holds. */
enum { COL_OTHER = 0, COL_FRAME, COL_TIME, COL_COORD };

typedef struct col_rd {
    gelos_src *src;
    gelos_diag *d;
    const char *name;
    const gelos_columns_opts *o;
    const char *line;
    size_t len;
    unsigned long line_no;
    char delim;
    gelos_span *cells;
    size_t n_cells, cap;
    /* the header's columns: what each holds, the coordinate of each COORD
     * column ([marker][3] index), the markers, the first time column or -1 */
    size_t n_head;
    unsigned char *kind;
    size_t *coord_of;
    size_t n_markers, time_col;
} col_rd;

static gelos_status nomem(col_rd *r)
{
    return gelos_diag_set(r->d, GELOS_ERR_NOMEM, r->name, r->line_no, 0, -1, "out of memory");
}

static unsigned long col_of(const col_rd *r, gelos_span cell)
{
    return cell.p ? (unsigned long)(cell.p - r->line) + 1 : (unsigned long)r->len + 1;
}

/* Split the current line into CSV cells (quotes honoured). */
static gelos_status split(col_rd *r)
{
    gelos_cursor c;
    int more = 1;
    r->n_cells = 0;
    gelos_cursor_init(&c, r->line, r->len);
    while (more) {
        gelos_span s;
        if (r->n_cells == r->cap) {
            gelos_span *nv = gelos_grow(r->cells, &r->cap, r->cap + 1, sizeof *nv, 64);
            if (!nv)
                return nomem(r);
            r->cells = nv;
        }
        if (gelos_cursor_csv_cell(&c, &s, r->delim, NULL, &more))
            return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line_no,
                                  gelos_cursor_column(&c, r->line), -1,
                                  "expected a closing quote and then '%c' or the end of the line",
                                  r->delim == '\t' ? ' ' : r->delim);
        r->cells[r->n_cells++] = s;
    }
    return GELOS_OK;
}

/* A line to skip: blank or a '#' comment. */
static int skip_line(const char *p, size_t n)
{
    gelos_span s = gelos_span_trim(gelos_span_make(p, n));
    return s.n == 0 || s.p[0] == '#';
}

static int next_line(col_rd *r, gelos_status *st)
{
    for (;;) {
        int got = gelos_src_getline(r->src, &r->line, &r->len);
        if (got < 0) {
            *st = gelos_src_error(r->src) ? GELOS_ERR_IO : GELOS_ERR_NOMEM;
            gelos_diag_set(r->d, *st, r->name, r->line_no + 1, 0, -1,
                           *st == GELOS_ERR_IO ? "read error" : "out of memory reading a line");
            return -1;
        }
        if (got == 0)
            return 0;
        r->line_no++;
        if (!skip_line(r->line, r->len))
            return 1;
    }
}

/* Axis (0, 1, 2) of a coordinate column name and the length of its marker
 * part, or -1. */
static int axis_of(gelos_span s, size_t *base)
{
    char a, sep;
    if (s.n < 3)
        return -1;
    a = s.p[s.n - 1];
    sep = s.p[s.n - 2];
    if (sep != '_' && sep != '.' && sep != ' ')
        return -1;
    *base = s.n - 2;
    if (a == 'x' || a == 'X')
        return 0;
    if (a == 'y' || a == 'Y')
        return 1;
    if (a == 'z' || a == 'Z')
        return 2;
    return -1;
}

static int is_time_name(const gelos_columns_opts *o, gelos_span s)
{
    if (o->time_column[0])
        return gelos_span_ieq(s, o->time_column);
    return gelos_span_ieq(s, "t") || gelos_span_istarts(s, "time");
}

/* The header line: a UTF-8 byte-order mark skipped, the delimiter (the
 * options' or, as the line suggests, tab, semicolon or comma) and the
 * header's cells in r->cells. */
static gelos_status col_header(col_rd *r)
{
    gelos_status st = GELOS_OK;
    int got = next_line(r, &st);
    if (got <= 0) {
        if (got == 0)
            st = gelos_diag_set(r->d, GELOS_ERR_TRUNCATED, r->name, 0, 0, 0,
                                "expected a header line of column names, found an empty file");
        return st;
    }
    if (r->line_no == 1 && r->len >= 3 && memcmp(r->line, "\xEF\xBB\xBF", 3) == 0) {
        r->line += 3;
        r->len -= 3;
    }
    r->delim = r->o->delim;
    if (!r->delim)
        r->delim = memchr(r->line, '\t', r->len)                                   ? '\t'
                   : !memchr(r->line, ',', r->len) && memchr(r->line, ';', r->len) ? ';'
                                                                                   : ',';
    return split(r);
}

/* Whether header cells i, i+1, i+2 name the X, Y and Z of one marker. */
static int is_xyz(const col_rd *r, size_t i)
{
    gelos_span s = gelos_span_trim(r->cells[i]);
    size_t b0, b1, b2;
    return i + 2 < r->n_head && axis_of(s, &b0) == 0 &&
           axis_of(gelos_span_trim(r->cells[i + 1]), &b1) == 1 &&
           axis_of(gelos_span_trim(r->cells[i + 2]), &b2) == 2 && b0 == b1 && b1 == b2 &&
           memcmp(s.p, gelos_span_trim(r->cells[i + 1]).p, b0) == 0 &&
           memcmp(s.p, gelos_span_trim(r->cells[i + 2]).p, b0) == 0;
}

/* What each header column holds, into r->kind and (coordinates) r->coord_of,
 * with r->n_markers and r->time_col (the first time column); the others
 * are warned of as ignored. No coordinate column is an error. */
static gelos_status col_classify(col_rd *r)
{
    size_t i, n_other = 0;
    for (i = 0; i < r->n_head; i++) {
        gelos_span s = gelos_span_trim(r->cells[i]);
        if (is_xyz(r, i)) {
            r->kind[i] = r->kind[i + 1] = r->kind[i + 2] = COL_COORD;
            r->coord_of[i] = 3 * r->n_markers;
            r->coord_of[i + 1] = 3 * r->n_markers + 1;
            r->coord_of[i + 2] = 3 * r->n_markers + 2;
            r->n_markers++;
            i += 2;
        } else if (gelos_span_ieq(s, "frame") || gelos_span_ieq(s, "frame#")) {
            r->kind[i] = COL_FRAME;
        } else if (r->time_col == (size_t)-1 && is_time_name(r->o, s)) {
            r->kind[i] = COL_TIME;
            r->time_col = i;
        } else {
            n_other++;
        }
    }
    if (r->n_markers == 0)
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line_no, 1, -1,
                              "expected coordinate columns named like Name_x, Name.X or \"Name "
                              "X\" (X, Y, Z adjacent), found none among %zu columns",
                              r->n_head);
    if (n_other)
        gelos_diag_warn(r->d,
                        "%s:%lu: %zu columns are neither coordinates, frame nor time; ignored",
                        r->name, r->line_no, n_other);
    return GELOS_OK;
}

/* The markers' names, from their X columns less the axis suffix, into
 * rows (initialised here for r->n_markers). */
static gelos_status col_names(col_rd *r, capture_rows *rows)
{
    size_t i;
    if (capture_rows_init(rows, r->n_markers) != GELOS_OK)
        return nomem(r);
    for (i = 0; i < r->n_head; i++)
        if (r->kind[i] == COL_COORD && r->coord_of[i] % 3 == 0) {
            gelos_span s = gelos_span_trim(r->cells[i]);
            char *nm = gelos_strndup(s.p, s.n - 2);
            if (!nm)
                return nomem(r);
            rows->names[r->coord_of[i] / 3] = nm;
        }
    return GELOS_OK;
}

/* The current data line (split) as a row of rows: its coordinates and
 * time ("nan", an empty cell or the missing token a missing value), the
 * markers with only one or two coordinates counted. */
static gelos_status col_row(col_rd *r, capture_rows *rows)
{
    double *xyz;
    size_t i, m;
    char buf[64];
    if (!(xyz = capture_rows_add(rows)))
        return nomem(r);
    for (i = 0; i < r->n_head && i < r->n_cells; i++) {
        double v;
        gelos_span s = gelos_span_trim(r->cells[i]);
        unsigned char kind = r->kind[i];
        if (kind != COL_COORD && kind != COL_TIME)
            continue;
        if (gelos_span_ieq(s, "nan"))
            v = NAN;
        else if (capture_cell_value(s, r->o->missing, &v))
            return gelos_diag_set(
                r->d, GELOS_ERR_FORMAT, r->name, r->line_no, col_of(r, r->cells[i]), -1,
                "expected a number%s in column '%s', found \"%s\"",
                kind == COL_TIME ? "" : ", an empty cell or the missing token",
                rows->names[kind == COL_COORD ? r->coord_of[i] / 3 : 0] && kind == COL_COORD
                    ? rows->names[r->coord_of[i] / 3]
                    : "time",
                gelos_span_show(s, buf, sizeof buf));
        if (kind == COL_TIME)
            rows->time[rows->n_rows - 1] = v;
        else
            xyz[r->coord_of[i]] = v;
    }
    for (m = 0; m < r->n_markers; m++) {
        int k = isfinite(xyz[3 * m]) + isfinite(xyz[3 * m + 1]) + isfinite(xyz[3 * m + 2]);
        if (k == 1 || k == 2)
            rows->n_partial++;
    }
    return GELOS_OK;
}

/* A columns file from src into t, read with options o (NULL: the
 * defaults): the header classified, every data line a row, then the rows
 * as a take at the options' rate or the time column's. */
static gelos_status col_read_src(gelos_src *src, const gelos_columns_opts *o, gelos_take *t,
                                 gelos_diag *d)
{
    col_rd r;
    capture_rows rows;
    gelos_columns_opts def;
    gelos_status st = GELOS_OK;
    int got;
    double rate;

    if (!o) {
        gelos_columns_opts_default(&def);
        o = &def;
    }
    memset(&r, 0, sizeof r);
    memset(&rows, 0, sizeof rows);
    memset(t, 0, sizeof *t);
    t->neutral_frame = -1;
    r.src = src;
    r.d = d;
    r.o = o;
    r.name = gelos_src_name(src);
    r.time_col = (size_t)-1;
    if ((st = col_header(&r)) != GELOS_OK)
        goto fail;
    r.n_head = r.n_cells;
    r.kind = gelos_calloc(r.n_head, 1);
    r.coord_of = gelos_calloc(r.n_head, sizeof *r.coord_of);
    if (!r.kind || !r.coord_of) {
        st = nomem(&r);
        goto fail;
    }
    if ((st = col_classify(&r)) != GELOS_OK || (st = col_names(&r, &rows)) != GELOS_OK)
        goto fail;
    while ((got = next_line(&r, &st)) > 0)
        if ((st = split(&r)) != GELOS_OK || (st = col_row(&r, &rows)) != GELOS_OK)
            goto fail;
    if (got < 0)
        goto fail;
    rate = o->rate > 0 ? o->rate : capture_rows_rate_from_time(&rows);
    if (!(rate > 0)) {
        st = gelos_diag_set(d, GELOS_ERR_FORMAT, r.name, 0, 0, -1,
                            "expected a frame rate: give one (--columns rate=HZ) or a time "
                            "column with increasing times, found %s",
                            r.time_col == (size_t)-1 ? "no time column" : "no usable times");
        goto fail;
    }
    st = capture_rows_to_take(&rows, rate, o->unit_mm > 0 ? o->unit_mm : 1, r.name, t, d);
fail:
    gelos_free(r.kind);
    gelos_free(r.coord_of);
    gelos_free(r.cells);
    capture_rows_free(&rows);
    return st;
}

GELOS_READER_DOORS_OPTS(gelos_columns, gelos_take, gelos_columns_opts, col_read_src)
