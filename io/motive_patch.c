/* gelos — Motive CSV: the original bytes with only missing marker cells
 * filled (gelos fill).
 *
 * The file is read with the Motive reader (motive_csv.c) for what each
 * column is and which cells are missing; this file only finds bytes. A
 * light line/cell scanner walks the file as the reader does (lines end at
 * LF, a CR before it belongs to the line end; cells split at commas, quoted
 * cells as gelos_cursor_csv_cell reads them) and records the byte span of
 * each cell to replace; the output is the input with those spans
 * substituted and every other byte copied: header rows, rigid bodies, rigid
 * body markers, bones, IDs, units, line ends, frame-number jumps and the
 * rows after a cut last row stay as they are.
 *
 * Which cells: the X, Y, Z cells of "Marker" columns (labelled and
 * unlabeled; legacy 1.1: the point-cloud markers of `rigidbody` rows) in
 * rows where the take holds a value the file lacks, and only those whose
 * text is empty or NaN ("nan", "NAN"). Rigid bodies and the solved
 * positions of rigid-body and bone markers are Motive's output, not
 * measurements, and are never written. In the legacy format a point-cloud
 * marker is also missing when its tracked flag is 0 with numbers in its
 * cells; those cells hold text already and are left, as is the flag.
 *
 * How a number is written: in the style of its own column, learned from the
 * column's numeric cells: the same count of decimals when every cell has
 * it (Motive's fixed "%.6f"), at most the largest count with trailing zeros
 * dropped when the counts vary (files re-saved by spreadsheets), the
 * shortest exact text (gelos_fmt_double) when the column has no number or
 * uses exponents. Always '.' whatever the locale.
 *
 * The scanner checks as it goes that it sees what the reader saw (the frame
 * number of every data row, the rows of the legacy rigid bodies); a file
 * where they disagree is refused rather than patched in the wrong place.
 */
#include <math.h>
#include <string.h>

#include "gelos_motive.h"
#include "gelos_text.h"
#include "patch_internal.h"

#define PATCH_MAX_DEC 15

typedef struct patch_want {
    size_t row, col; /* data row, data column */
    size_t sample;   /* row * markers + take marker */
    double v;        /* file units */
} patch_want;

typedef struct patch_rep {
    size_t at, n; /* bytes replaced */
    size_t col, sample;
    double v;
} patch_rep;

typedef struct colstyle {
    unsigned n_num, min_dec, max_dec;
    int any_exp;
} colstyle;

typedef struct pscan {
    const char *name;
    const unsigned char *data;
    size_t size, pos; /* next line starts at pos */
    const char *line;
    size_t line_at, len; /* line bytes [line_at, line_at + len) */
    unsigned long line_no;
    gelos_span *cells;        /* cells of the current line (content) */
    size_t *cell_at, *cell_n; /* raw span of each cell (quotes included) */
    size_t n_cells, cap_cells;
    patch_rep *reps;
    size_t n_reps, cap_reps;
    colstyle *style;      /* [n_columns] */
    uint8_t *patched_col; /* [n_columns]: a Marker position column */
    gelos_diag *d;
} pscan;

static gelos_status pnomem(pscan *s)
{
    return gelos_diag_set(s->d, GELOS_ERR_NOMEM, s->name, s->line_no, 0, -1, "out of memory");
}

static int next_line(pscan *s)
{
    const unsigned char *p, *nl;
    size_t left, n;
    if (s->pos >= s->size)
        return 0;
    p = s->data + s->pos;
    left = s->size - s->pos;
    nl = memchr(p, '\n', left);
    n = nl ? (size_t)(nl - p) : left;
    s->line = (const char *)p;
    s->line_at = s->pos;
    s->pos += n + (nl ? 1 : 0);
    if (n && p[n - 1] == '\r')
        n--;
    s->len = n;
    s->line_no++;
    return 1;
}

static int is_blank(const pscan *s)
{
    for (size_t i = 0; i < s->len; i++)
        if (s->line[i] != ' ' && s->line[i] != '\t' && s->line[i] != '\r')
            return 0;
    return 1;
}

/* Split the current line; `skip` bytes at its start (a BOM) are left out. */
static gelos_status split(pscan *s, size_t skip)
{
    gelos_cursor c;
    int more = 1, q;
    gelos_span cell;
    s->n_cells = 0;
    if (skip > s->len)
        skip = s->len;
    gelos_cursor_init(&c, s->line + skip, s->len - skip);
    while (more) {
        const char *start = c.p;
        if (gelos_cursor_csv_cell(&c, &cell, ',', &q, &more))
            return gelos_diag_set(s->d, GELOS_ERR_FORMAT, s->name, s->line_no,
                                  (unsigned long)(c.p - s->line) + 1, -1,
                                  "a quoted cell is not closed properly");
        if (s->n_cells == s->cap_cells) {
            size_t nc = s->cap_cells ? 2 * s->cap_cells : 64;
            gelos_span *v = gelos_reallocarray(s->cells, nc, sizeof *v);
            size_t *a, *b;
            if (!v)
                return pnomem(s);
            s->cells = v;
            a = gelos_reallocarray(s->cell_at, nc, sizeof *a);
            if (!a)
                return pnomem(s);
            s->cell_at = a;
            b = gelos_reallocarray(s->cell_n, nc, sizeof *b);
            if (!b)
                return pnomem(s);
            s->cell_n = b;
            s->cap_cells = nc;
        }
        s->cells[s->n_cells] = gelos_span_trim(cell);
        s->cell_at[s->n_cells] = s->line_at + (size_t)(start - s->line);
        s->cell_n[s->n_cells] = (size_t)(c.p - start) - (more ? 1u : 0u);
        s->n_cells++;
    }
    return GELOS_OK;
}

static int cell_missing(gelos_span c)
{
    return c.n == 0 || gelos_span_ieq(c, "nan");
}

/* Decimals of a number's text; -1 when it is not a plain decimal. */
static void style_add(colstyle *st, gelos_span c)
{
    size_t i, dot = c.n, dec;
    double x;
    if (cell_missing(c) || gelos_span_to_double(c, &x))
        return;
    for (i = 0; i < c.n; i++) {
        if (c.p[i] == 'e' || c.p[i] == 'E') {
            st->any_exp = 1;
            return;
        }
        if (c.p[i] == '.')
            dot = i;
    }
    dec = dot < c.n ? c.n - dot - 1 : 0;
    if (dec > PATCH_MAX_DEC)
        dec = PATCH_MAX_DEC;
    if (!st->n_num || dec < st->min_dec)
        st->min_dec = (unsigned)dec;
    if (dec > st->max_dec)
        st->max_dec = (unsigned)dec;
    st->n_num++;
}

/* The text of v in its column's style into buf[GELOS_FMT_DOUBLE_MAX + 32]. */
static size_t style_fmt(const colstyle *st, double v, char *buf, size_t n)
{
    size_t len;
    if (!st->n_num || st->any_exp || fabs(v) >= 1e15)
        return gelos_fmt_double(buf, n, v);
    gelos_snprintf_c(buf, n, "%.*f", (int)st->max_dec, v);
    len = strlen(buf);
    if (st->min_dec != st->max_dec && memchr(buf, '.', len)) {
        while (len && buf[len - 1] == '0')
            buf[--len] = '\0';
        if (len && buf[len - 1] == '.')
            buf[--len] = '\0';
    }
    /* "-0.000000" and "-0" are a zero */
    {
        size_t i;
        int zero = buf[0] == '-';
        for (i = 1; zero && i < len; i++)
            zero = buf[i] == '0' || buf[i] == '.';
        if (zero) {
            memmove(buf, buf + 1, len);
            len--;
        }
    }
    return len;
}

static gelos_status add_rep(pscan *s, size_t cell, const patch_want *w)
{
    if (s->n_reps == s->cap_reps) {
        patch_rep *r = gelos_grow(s->reps, &s->cap_reps, s->cap_reps + 1, sizeof *r, 64);
        if (!r)
            return pnomem(s);
        s->reps = r;
    }
    s->reps[s->n_reps].at = s->cell_at[cell];
    s->reps[s->n_reps].n = s->cell_n[cell];
    s->reps[s->n_reps].col = w->col;
    s->reps[s->n_reps].sample = w->sample;
    s->reps[s->n_reps].v = w->v;
    s->n_reps++;
    return GELOS_OK;
}

static gelos_status disagree(pscan *s, const char *what)
{
    return gelos_diag_set(s->d, GELOS_ERR_FORMAT, s->name, s->line_no, 1, -1,
                          "the patch scanner and the reader disagree here: %s", what);
}

static int frame_is(gelos_span c, long want)
{
    long f;
    return gelos_span_to_long(c, &f, -2147483647L, 2147483647L) == 0 && f == want;
}

/* Format 1.2x: the data rows after the "Frame,Time" row. `w` sorted by row
 * then column. */
static gelos_status scan_v12(pscan *s, const gelos_motive *m, const patch_want *w, size_t n_w)
{
    gelos_status st;
    size_t row = 0, wi = 0, c;
    /* the reader's first line (the second when the first is blank) is the
     * key/value line or ",Type": never the axis row */
    if (!next_line(s) || (is_blank(s) && s->pos < s->size && !next_line(s)))
        return disagree(s, "the file ends before the \"Frame,Time\" row");
    for (;;) {
        if (!next_line(s))
            return disagree(s, "the file ends before the \"Frame,Time\" row");
        if (is_blank(s))
            continue;
        if ((st = split(s, 0)))
            return st;
        if (gelos_span_ieq(s->cells[0], "Frame"))
            break;
    }
    while (row < m->n_frames && next_line(s)) {
        if (is_blank(s))
            continue;
        if ((st = split(s, 0)))
            return st;
        if (!frame_is(s->cells[0], m->frame[row]))
            return disagree(s, "expected the data row of this frame number");
        if (s->n_cells < m->n_columns + 2)
            return disagree(s, "a data row with fewer cells than columns");
        for (c = 0; c < m->n_columns; c++)
            if (s->patched_col[c])
                style_add(&s->style[c], s->cells[c + 2]);
        for (; wi < n_w && w[wi].row == row; wi++) {
            size_t cell = w[wi].col + 2;
            if (cell_missing(s->cells[cell]) && (st = add_rep(s, cell, &w[wi])))
                return st;
        }
        row++;
    }
    if (row < m->n_frames)
        return disagree(s, "the file ends before the last data row");
    return GELOS_OK;
}

/* A legacy rigid body definition and its Rigid Body asset. */
typedef struct ldef {
    long id;
    size_t n, asset;
} ldef;

/* A `rigidbody` definition row (before the first frame), appended. */
static gelos_status legacy_def(pscan *s, ldef **defs, size_t *n_defs)
{
    long id;
    size_t n;
    ldef *p;
    if (s->n_cells < 4 || gelos_span_to_long(s->cells[2], &id, -2147483647L, 2147483647L) ||
        gelos_span_to_size(s->cells[3], &n, s->n_cells))
        return disagree(s, "a rigid body definition the reader did not read");
    p = gelos_reallocarray(*defs, *n_defs + 1, sizeof *p);
    if (!p)
        return pnomem(s);
    *defs = p;
    p[*n_defs].id = id;
    p[*n_defs].n = n;
    p[*n_defs].asset = (size_t)-1;
    (*n_defs)++;
    return GELOS_OK;
}

/* At the first frame: each definition's assets, which must be laid out as
 * the reader lays them out. */
static gelos_status legacy_match(pscan *s, const gelos_motive *m, ldef *defs, size_t n_defs)
{
    size_t a, k = 0;
    for (a = 0; a < m->n_assets && k < n_defs; a++)
        if (m->assets[a].kind == GELOS_MOTIVE_RIGID_BODY)
            defs[k++].asset = a;
    for (k = 0; k < n_defs; k++) {
        size_t j, r0 = defs[k].asset;
        int ok = r0 != (size_t)-1 && r0 + 2 * defs[k].n < m->n_assets;
        for (j = 0; ok && j < defs[k].n; j++)
            ok = m->assets[r0 + 1 + j].kind == GELOS_MOTIVE_RIGID_BODY_MARKER &&
                 m->assets[r0 + 1 + defs[k].n + j].kind == GELOS_MOTIVE_MARKER;
        if (!ok)
            return disagree(s, "rigid body definitions other than the reader's");
    }
    return GELOS_OK;
}

/* A `rigidbody` row of frame `row`: its point-cloud cells' style noted,
 * and the wants of this row (from w_row0; *wi moves past them) that fall
 * in its empty cells queued. */
static gelos_status legacy_rb_row(pscan *s, const gelos_motive *m, const ldef *defs, size_t n_defs,
                                  long row, const patch_want *w, size_t n_w, size_t w_row0,
                                  size_t *wi)
{
    long id;
    size_t nm, which = n_defs, k, j, base;
    gelos_status st;
    if (row < 0 || s->n_cells < 8 ||
        gelos_span_to_long(s->cells[4], &id, -2147483647L, 2147483647L) ||
        gelos_span_to_size(s->cells[6], &nm, s->n_cells))
        return disagree(s, "a rigidbody row the reader did not read");
    for (k = 0; k < n_defs; k++)
        if (defs[k].id == id)
            which = k;
    if (which == n_defs || defs[which].n != nm || s->n_cells != 8 + 9 * nm)
        return GELOS_OK;               /* ignored by the reader too */
    base = defs[which].asset + 1 + nm; /* first point-cloud Marker */
    for (k = 0; k < nm; k++) {
        const gelos_motive_asset *mk = &m->assets[base + k];
        for (j = 0; j < 3; j++) {
            size_t cell = 7 + 4 * nm + 3 * k + j;
            if (mk->pos[j] >= 0 && s->patched_col[mk->pos[j]])
                style_add(&s->style[mk->pos[j]], s->cells[cell]);
        }
    }
    for (*wi = w_row0; *wi < n_w && w[*wi].row == (size_t)row; (*wi)++) {
        size_t col = w[*wi].col;
        for (k = 0; k < nm; k++) {
            const gelos_motive_asset *mk = &m->assets[base + k];
            for (j = 0; j < 3; j++) {
                size_t cell = 7 + 4 * nm + 3 * k + j;
                if (mk->pos[j] == (long)col && cell_missing(s->cells[cell]) &&
                    (st = add_rep(s, cell, &w[*wi])))
                    return st;
            }
        }
    }
    return GELOS_OK;
}

/* Legacy 1.1: `frame` rows are data rows; the `rigidbody` row after each
 * holds the point-cloud markers of one rigid body. The reader's layout:
 * per defined rigid body (in definition order) a Rigid Body asset, its n
 * Rigid Body Markers, then its n point-cloud Markers. */
static gelos_status scan_legacy(pscan *s, const gelos_motive *m, const patch_want *w, size_t n_w)
{
    ldef *defs = NULL;
    size_t n_defs = 0, wi = 0, w_row0 = 0;
    long row = -1;
    int built = 0, first = 1;
    gelos_status st = GELOS_OK;

    /* the reader's first line: the first, or the second when the first is
     * blank (processed even when blank) */
    if (!next_line(s))
        return disagree(s, "an empty file");
    if (is_blank(s) && s->pos < s->size)
        next_line(s);
    for (;;) {
        gelos_span c0;
        size_t skip = 0;
        if (!first && !next_line(s))
            break;
        if (is_blank(s) && !first)
            continue;
        if (first) {
            gelos_cursor bc;
            gelos_cursor_init(&bc, s->line, s->len);
            if (gelos_cursor_skip_bom(&bc))
                skip = (size_t)(bc.p - s->line);
            first = 0;
        }
        if ((st = split(s, skip)))
            goto done;
        c0 = s->cells[0];
        if (gelos_span_ieq(c0, "rigidbody") && !built) {
            if ((st = legacy_def(s, &defs, &n_defs)))
                goto done;
        } else if (gelos_span_ieq(c0, "frame")) {
            if (!built && (st = legacy_match(s, m, defs, n_defs)))
                goto done;
            built = 1;
            row++;
            if ((size_t)row >= m->n_frames || s->n_cells < 2 ||
                !frame_is(s->cells[1], m->frame[row])) {
                st = disagree(s, "expected the frame row of this frame number");
                goto done;
            }
            while (wi < n_w && w[wi].row < (size_t)row)
                wi++;
            w_row0 = wi;
        } else if (gelos_span_ieq(c0, "rigidbody")) {
            if ((st = legacy_rb_row(s, m, defs, n_defs, row, w, n_w, w_row0, &wi)))
                goto done;
        }
        /* comment, info and handedness lines hold no data */
    }
    if (row + 1 != (long)m->n_frames)
        st = disagree(s, "a frame count other than the reader's");
done:
    gelos_free(defs);
    return st;
}

static int cmp_size(const void *a, const void *b)
{
    size_t x = *(const size_t *)a, y = *(const size_t *)b;
    return x < y ? -1 : x > y;
}

static int cmp_want(const void *a, const void *b)
{
    const patch_want *x = a, *y = b;
    if (x->row != y->row)
        return x->row < y->row ? -1 : 1;
    if (x->col != y->col)
        return x->col < y->col ? -1 : 1;
    return 0;
}

/* Take marker k -> asset, as gelos_motive_to_take selects them. */
static size_t select_markers(const gelos_motive *m, size_t *sel)
{
    size_t n = 0, i, f;
    for (int pass = 0; pass < 4; pass++)
        for (i = 0; i < m->n_assets; i++) {
            const gelos_motive_asset *a = &m->assets[i];
            int take_it = 0;
            if (a->pos[0] < 0 || a->pos[1] < 0 || a->pos[2] < 0)
                continue;
            if (pass == 0)
                take_it = a->kind == GELOS_MOTIVE_MARKER && !a->unlabeled;
            else if (pass == 1)
                take_it = a->kind == GELOS_MOTIVE_RIGID_BODY_MARKER;
            else if (pass == 2)
                take_it = a->kind == GELOS_MOTIVE_BONE_MARKER;
            else if (a->kind == GELOS_MOTIVE_MARKER && a->unlabeled)
                for (f = 0; f < m->n_frames && !take_it; f++)
                    take_it = !isnan(gelos_motive_value(m, f, (size_t)a->pos[0])) &&
                              !isnan(gelos_motive_value(m, f, (size_t)a->pos[1])) &&
                              !isnan(gelos_motive_value(m, f, (size_t)a->pos[2]));
            if (take_it)
                sel[n++] = i;
        }
    return n;
}

static int name_matches(const char *take_name, const char *asset_name)
{
    const char *base = asset_name[0] ? asset_name : "Marker";
    size_t n = strlen(base);
    return take_name && strncmp(take_name, base, n) == 0 &&
           (take_name[n] == '\0' || (take_name[n] == ' ' && take_name[n + 1] == '('));
}

/* The take's markers must be the file's, in the reader's order; the
 * columns of markers (the ones filled) are marked in s->patched_col. */
static gelos_status check_markers(pscan *s, const gelos_motive *m, const gelos_take *t,
                                  const size_t *sel, size_t n_sel, const char *name, gelos_diag *d)
{
    for (size_t k = 0; k < n_sel; k++) {
        const gelos_motive_asset *a = &m->assets[sel[k]];
        if (!name_matches(t->marker_names ? t->marker_names[k] : NULL, a->name))
            return gelos_diag_set(d, GELOS_ERR_INVALID, name, 0, 0, -1,
                                  "the take's marker %zu is \"%s\", the file's \"%s\"", k,
                                  t->marker_names && t->marker_names[k] ? t->marker_names[k] : "",
                                  a->name);
        if (a->kind == GELOS_MOTIVE_MARKER)
            for (size_t j = 0; j < 3; j++)
                s->patched_col[a->pos[j]] = 1;
    }
    return GELOS_OK;
}

/* The cells to fill: every empty coordinate of a marker the take has at
 * that frame, in file units (*w grown, *n_w of them); an observed sample
 * must be the file's own. GELOS_ERR_NOMEM without a diagnostic. */
static gelos_status collect_wants(const gelos_motive *m, const gelos_take *t, const size_t *sel,
                                  size_t n_sel, patch_want **w, size_t *n_w,
                                  gelos_motive_patch_stats *stats, const char *name, gelos_diag *d)
{
    size_t cap_w = 0, row, k, j;
    for (row = 0; row < m->n_frames; row++) {
        size_t f = (size_t)(m->frame[row] - m->frame[0]);
        for (k = 0; k < n_sel; k++) {
            const gelos_motive_asset *a = &m->assets[sel[k]];
            const double *p = gelos_take_xyz(t, f, k);
            int have = 1, has = t->mask[f * n_sel + k] != 0;
            for (j = 0; j < 3; j++)
                have &= !isnan(gelos_motive_value(m, row, (size_t)a->pos[j]));
            if (have) {
                /* an observed sample must be the file's own */
                for (j = 0; j < 3 && has; j++)
                    if (p[j] != gelos_motive_value(m, row, (size_t)a->pos[j]))
                        break;
                if (!has || j < 3)
                    return gelos_diag_set(d, GELOS_ERR_INVALID, name, 0, 0, -1,
                                          "the take's marker \"%s\" at frame %ld differs from "
                                          "the file's sample",
                                          a->name, m->frame[row]);
                continue;
            }
            if (a->kind != GELOS_MOTIVE_MARKER)
                continue;
            stats->n_missing++;
            if (!has)
                continue;
            for (j = 0; j < 3; j++) {
                if (!isnan(gelos_motive_value(m, row, (size_t)a->pos[j])))
                    continue;
                if (*n_w == cap_w) {
                    patch_want *nw = gelos_grow(*w, &cap_w, cap_w + 1, sizeof *nw, 256);
                    if (!nw)
                        return GELOS_ERR_NOMEM;
                    *w = nw;
                }
                (*w)[*n_w].row = row;
                (*w)[*n_w].col = (size_t)a->pos[j];
                (*w)[*n_w].sample = row * n_sel + k;
                (*w)[*n_w].v = p[j] / m->unit_mm;
                (*n_w)++;
            }
        }
    }
    return GELOS_OK;
}

/* Samples written: distinct (row, marker) among the replacements. */
static gelos_status count_written(const pscan *s, gelos_motive_patch_stats *stats)
{
    size_t i, *ids = gelos_mallocarray(s->n_reps + 1, sizeof *ids);
    if (!ids)
        return GELOS_ERR_NOMEM;
    for (i = 0; i < s->n_reps; i++)
        ids[i] = s->reps[i].sample;
    gelos_sort(ids, s->n_reps, sizeof *ids, cmp_size);
    for (i = 0; i < s->n_reps; i++)
        stats->n_written += i == 0 || ids[i] != ids[i - 1];
    gelos_free(ids);
    return GELOS_OK;
}

/* The file with the replacements made, into a new buffer *out (*out_n
 * bytes). GELOS_ERR_NOMEM. */
static gelos_status apply_reps(pscan *s, const void *data, size_t n, unsigned char **out,
                               size_t *out_n)
{
    /* replacements are in file order (rows, then cells left to right;
     * a legacy row's cells in the order wanted, so sorted here) */
    size_t i, from = 0, len = n, at = 0;
    char txt[GELOS_FMT_DOUBLE_MAX + 32];
    unsigned char *buf;
    for (i = 1; i < s->n_reps; i++) {
        size_t q = i;
        while (q > 0 && s->reps[q - 1].at > s->reps[q].at) {
            patch_rep tmp = s->reps[q];
            s->reps[q] = s->reps[q - 1];
            s->reps[q - 1] = tmp;
            q--;
        }
    }
    for (i = 0; i < s->n_reps; i++)
        len += style_fmt(&s->style[s->reps[i].col], s->reps[i].v, txt, sizeof txt) - s->reps[i].n;
    buf = gelos_malloc(len ? len : 1);
    if (!buf)
        return GELOS_ERR_NOMEM;
    for (i = 0; i < s->n_reps; i++) {
        size_t tl = style_fmt(&s->style[s->reps[i].col], s->reps[i].v, txt, sizeof txt);
        memcpy(buf + at, (const unsigned char *)data + from, s->reps[i].at - from);
        at += s->reps[i].at - from;
        memcpy(buf + at, txt, tl);
        at += tl;
        from = s->reps[i].at + s->reps[i].n;
    }
    if (n > from)
        memcpy(buf + at, (const unsigned char *)data + from, n - from);
    at += n - from;
    *out = buf;
    *out_n = at;
    return GELOS_OK;
}

gelos_status gelos_motive_patch_mem(const void *data, size_t n, const char *name,
                                    const gelos_take *t, unsigned char **out, size_t *out_n,
                                    gelos_motive_patch_stats *stats, gelos_diag *d)
{
    gelos_motive *m = NULL;
    gelos_motive_patch_stats local;
    gelos_diag rd;
    size_t *sel = NULL, n_sel, n_w = 0;
    patch_want *w = NULL;
    pscan s;
    gelos_status st;

    memset(&s, 0, sizeof s);
    if (!stats)
        stats = &local;
    memset(stats, 0, sizeof *stats);
    if (!name)
        name = "<motive>";
    if (!t || !out || !out_n || (n && !data))
        return gelos_diag_set(d, GELOS_ERR_INVALID, name, 0, 0, -1,
                              "gelos_motive_patch_mem: NULL argument");
    *out = NULL;
    *out_n = 0;
    /* The caller read the file already and saw its warnings. */
    gelos_diag_init(&rd);
    if ((st = gelos_motive_read_mem(data, n, name, &m, &rd)) != GELOS_OK) {
        gelos_diag_set(d, st, rd.path[0] ? rd.path : name, rd.line, rd.column, -1, "%s",
                       rd.message);
        goto done;
    }
    sel = gelos_calloc(m->n_assets + 1, sizeof *sel);
    s.style = gelos_calloc(m->n_columns + 1, sizeof *s.style);
    s.patched_col = gelos_calloc(m->n_columns + 1, 1);
    if (!sel || !s.style || !s.patched_col)
        goto nomem;
    n_sel = select_markers(m, sel);
    if (t->n_markers != n_sel ||
        (m->n_frames && t->n_frames != (size_t)(m->frame[m->n_frames - 1] - m->frame[0]) + 1)) {
        st = gelos_diag_set(d, GELOS_ERR_INVALID, name, 0, 0, -1,
                            "the take (%zu markers, %zu frames) is not this file's (%zu markers, "
                            "%zu rows from frame %ld)",
                            t->n_markers, t->n_frames, n_sel, m->n_frames,
                            m->n_frames ? m->frame[0] : 0L);
        goto done;
    }
    if ((st = check_markers(&s, m, t, sel, n_sel, name, d)) != GELOS_OK)
        goto done;
    if ((st = collect_wants(m, t, sel, n_sel, &w, &n_w, stats, name, d)) != GELOS_OK) {
        if (st == GELOS_ERR_NOMEM)
            goto nomem;
        goto done;
    }
    gelos_sort(w, n_w, sizeof *w, cmp_want);

    s.name = name;
    s.data = data;
    s.size = n;
    s.d = d;
    st = m->legacy ? scan_legacy(&s, m, w, n_w) : scan_v12(&s, m, w, n_w);
    if (st)
        goto done;
    if (count_written(&s, stats) != GELOS_OK || apply_reps(&s, data, n, out, out_n) != GELOS_OK)
        goto nomem;
    stats->n_cells = s.n_reps; /* nothing fails after this */
    goto done;
nomem:
    st = gelos_diag_set(d, GELOS_ERR_NOMEM, name, 0, 0, -1, "out of memory patching");
done:
    gelos_free(sel);
    gelos_free(w);
    gelos_free(s.cells);
    gelos_free(s.cell_at);
    gelos_free(s.cell_n);
    gelos_free(s.reps);
    gelos_free(s.style);
    gelos_free(s.patched_col);
    gelos_motive_free(m);
    return st;
}

gelos_status gelos_patch_slurp(const char *path, unsigned char **data, size_t *n, gelos_diag *d)
{
    gelos_src *src = NULL;
    unsigned char *buf = NULL;
    uint64_t size;
    gelos_status st;
    *data = NULL;
    *n = 0;
    if ((st = gelos_src_open_path(&src, path, d)) != GELOS_OK)
        return st;
    size = gelos_src_size(src);
    if (size > (uint64_t)SIZE_MAX - 1) {
        gelos_src_close(src);
        return gelos_diag_set(d, GELOS_ERR_OVERFLOW, path, 0, 0, -1, "the file is too large");
    }
    buf = gelos_malloc((size_t)size + 1);
    if (!buf) {
        gelos_src_close(src);
        return gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
    }
    if (gelos_src_read(src, buf, (size_t)size) != (size_t)size) {
        gelos_src_close(src);
        gelos_free(buf);
        return gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "read error");
    }
    gelos_src_close(src);
    *data = buf;
    *n = (size_t)size;
    return GELOS_OK;
}

gelos_status gelos_motive_patch_path(const char *in_path, const gelos_take *t, const char *out_path,
                                     gelos_motive_patch_stats *stats, gelos_diag *d)
{
    unsigned char *in = NULL, *out = NULL;
    size_t n = 0, out_n = 0;
    gelos_status st;
    if ((st = gelos_patch_slurp(in_path, &in, &n, d)) != GELOS_OK)
        return st;
    st = gelos_motive_patch_mem(in, n, in_path, t, &out, &out_n, stats, d);
    gelos_free(in);
    if (st == GELOS_OK)
        st = gelos_write_file_atomic(out_path, out, out_n, d);
    gelos_free(out);
    return st;
}
