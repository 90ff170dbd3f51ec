/* gelos — TRC marker files: reader and writer.
 *
 * The format (Motion Analysis Corporation, "PathFileType 4"; the layout
 * OpenSim's TRCFileAdapter and BTK's TRCFileIO read). Text, one record per
 * line, cells separated by tabs:
 *
 *   line 1   PathFileType  4  (X/Y/Z)  <file name>
 *   line 2   DataRate CameraRate NumFrames NumMarkers Units OrigDataRate
 *            OrigDataStartFrame OrigNumFrames           (key names)
 *   line 3   the values of those keys, in the same order
 *   line 4   Frame#  Time  <name 1>  ""  ""  <name 2>  ""  ""  ...
 *   line 5   ""  ""  X1  Y1  Z1  X2  Y2  Z2  ...
 *   line 6   empty
 *   line 7+  <frame>  <time s>  x1 y1 z1  x2 y2 z2  ...   (in Units)
 *
 * A missing marker is written as empty cells. Units is "mm" or "m" in
 * practice ("cm" is accepted too).
 *
 * Quirks of real files, and where they come from (see the shared TRC
 * folder's SOURCES.md):
 *  - BTKData Knee.trc (Kaydara FiLMBOX): line 1 names the exporter, not a
 *    path; lines 1..3 end with a tab, so a value row has more cells than
 *    keys; marker names with inner, leading and trailing spaces; CRLF; the
 *    last cell of each data row is a single space, so a missing Z may be
 *    " " rather than "". Blank cells count as empty here.
 *  - pyomeca markers.trc: re-saved by a spreadsheet, so COMMA-separated and
 *    every line padded with commas; line 6 is commas only; header NumFrames
 *    652 for 93 data rows. The separator is taken from line 2 (tab if it
 *    holds one, else comma), lines of blank cells are skipped, and the
 *    rows are counted rather than trusting NumFrames.
 *  - OrigDataStartFrame may be 0 or 1; it is kept as metadata only.
 */
#include "gelos_trc.h"

#include <math.h>
#include <string.h>

#include "capture_rows.h"
#include "gelos_text.h"

/* The header keys, in the order the writer emits them. */
static const char *const trc_keys[] = {"DataRate",           "CameraRate",   "NumFrames",
                                       "NumMarkers",         "Units",        "OrigDataRate",
                                       "OrigDataStartFrame", "OrigNumFrames"};
#define TRC_N_KEYS (sizeof trc_keys / sizeof trc_keys[0])

typedef struct trc_rd {
    capture_lines in;
    char delim;
} trc_rd;

static gelos_status split(trc_rd *r)
{
    if (capture_split(&r->in.cells, r->in.line, r->in.len, r->delim))
        return gelos_diag_set(r->in.d, GELOS_ERR_NOMEM, r->in.name, r->in.line_no, 0, -1,
                              "out of memory");
    return GELOS_OK;
}

static gelos_status need_line(trc_rd *r, const char *what)
{
    gelos_status st = GELOS_OK;
    int got = capture_next_line(&r->in, &st);
    if (got < 0)
        return st;
    if (got == 0)
        return gelos_diag_set(r->in.d, GELOS_ERR_TRUNCATED, r->in.name, r->in.line_no + 1, 1, -1,
                              "expected %s, found the end of the file", what);
    return split(r);
}

static double unit_mm_of(gelos_span u)
{
    if (gelos_span_ieq(u, "mm"))
        return 1;
    if (gelos_span_ieq(u, "cm"))
        return 10;
    if (gelos_span_ieq(u, "m"))
        return 1000;
    return 0;
}

typedef struct trc_head {
    double rate, camera_rate, unit_mm;
    long num_frames, num_markers;
} trc_head;

/* Lines 2 (current, split) and 3: keys and values, matched by name so a
 * reordered or extended header still reads. */
static gelos_status read_header(trc_rd *r, gelos_take *meta, trc_head *h)
{
    gelos_status st;
    char *keys[32];
    size_t n_keys = 0, i;
    char buf[64];
    memset(keys, 0, sizeof keys);
    h->rate = h->camera_rate = 0;
    h->unit_mm = 1;
    h->num_frames = h->num_markers = -1;
    for (i = 0; i < r->in.cells.n && n_keys < 32; i++) {
        gelos_span k = gelos_span_trim(r->in.cells.v[i]);
        if (!k.n)
            continue;
        if (i != n_keys) {
            st = gelos_diag_set(r->in.d, GELOS_ERR_FORMAT, r->in.name, r->in.line_no,
                                capture_col(&r->in, r->in.cells.v[i]), -1,
                                "expected header key names without gaps, found \"%s\" after an "
                                "empty cell",
                                gelos_span_show(k, buf, sizeof buf));
            goto done;
        }
        if (!(keys[n_keys++] = gelos_span_dup(k))) {
            st = gelos_diag_set(r->in.d, GELOS_ERR_NOMEM, r->in.name, r->in.line_no, 0, -1,
                                "out of memory");
            goto done;
        }
    }
    if (n_keys == 0 || strcmp(keys[0], "DataRate") != 0) {
        st = gelos_diag_set(r->in.d, GELOS_ERR_FORMAT, r->in.name, r->in.line_no, 1, -1,
                            "expected \"DataRate\" as the first key of line 2, found \"%s\"",
                            n_keys ? keys[0] : "");
        goto done;
    }
    if ((st = need_line(r, "the header values")) != GELOS_OK)
        goto done;
    for (i = 0; i < n_keys; i++) {
        gelos_span v =
            i < r->in.cells.n ? gelos_span_trim(r->in.cells.v[i]) : gelos_span_make(NULL, 0);
        gelos_span cell =
            i < r->in.cells.n ? r->in.cells.v[i] : gelos_span_make(r->in.line + r->in.len, 0);
        char *key = gelos_asprintf("trc.%s", keys[i]), *val = gelos_span_dup(v);
        int bad = 0;
        if (!key || !val || gelos_take_set_meta(meta, key, val)) {
            gelos_free(key);
            gelos_free(val);
            st = gelos_diag_set(r->in.d, GELOS_ERR_NOMEM, r->in.name, r->in.line_no, 0, -1,
                                "out of memory");
            goto done;
        }
        gelos_free(key);
        gelos_free(val);
        if (!strcmp(keys[i], "DataRate"))
            bad = v.n && (gelos_span_to_double(v, &h->rate) || !(h->rate > 0));
        else if (!strcmp(keys[i], "CameraRate"))
            bad = v.n && (gelos_span_to_double(v, &h->camera_rate) || !(h->camera_rate > 0));
        else if (!strcmp(keys[i], "NumFrames"))
            bad = v.n && gelos_span_to_long(v, &h->num_frames, 0, 1000000000L);
        else if (!strcmp(keys[i], "NumMarkers"))
            bad = v.n && gelos_span_to_long(v, &h->num_markers, 0, 100000L);
        else if (!strcmp(keys[i], "Units")) {
            h->unit_mm = unit_mm_of(v);
            if (!h->unit_mm) {
                st = gelos_diag_set(r->in.d, GELOS_ERR_UNSUPPORTED, r->in.name, r->in.line_no,
                                    capture_col(&r->in, cell), -1,
                                    "expected Units mm, cm or m, found \"%s\"",
                                    gelos_span_show(v, buf, sizeof buf));
                goto done;
            }
        }
        if (bad) {
            st = gelos_diag_set(r->in.d, GELOS_ERR_FORMAT, r->in.name, r->in.line_no,
                                capture_col(&r->in, cell), -1, "expected a %s for %s, found \"%s\"",
                                strcmp(keys[i], "DataRate") && strcmp(keys[i], "CameraRate")
                                    ? "count"
                                    : "positive rate",
                                keys[i], gelos_span_show(v, buf, sizeof buf));
            goto done;
        }
    }
done:
    for (i = 0; i < n_keys; i++)
        gelos_free(keys[i]);
    return st;
}

/* Line 4 (names) into rows; how many markers it names. */
static gelos_status read_names(trc_rd *r, const trc_head *h, capture_rows *rows)
{
    gelos_status st;
    size_t last = 0, n, m;
    char buf[64];
    if ((st = need_line(r, "the marker names row (Frame#, Time, names)")) != GELOS_OK)
        return st;
    if (!gelos_span_ieq(gelos_span_trim(r->in.cells.v[0]), "Frame#"))
        return gelos_diag_set(r->in.d, GELOS_ERR_FORMAT, r->in.name, r->in.line_no, 1, -1,
                              "expected \"Frame#\" at the start of the names row, found \"%s\"",
                              gelos_span_show(r->in.cells.v[0], buf, sizeof buf));
    for (m = 2; m < r->in.cells.n; m++)
        if (gelos_span_trim(r->in.cells.v[m]).n)
            last = m;
    n = last >= 2 ? (last - 2) / 3 + 1 : 0;
    if (h->num_markers >= 0 && (size_t)h->num_markers != n) {
        gelos_diag_warn(r->in.d, "%s:%lu: NumMarkers says %ld, the names row names %zu; using %zu",
                        r->in.name, r->in.line_no, h->num_markers, n,
                        n > (size_t)h->num_markers ? n : (size_t)h->num_markers);
        if ((size_t)h->num_markers > n)
            n = (size_t)h->num_markers;
    }
    if ((st = capture_rows_init(rows, n)) != GELOS_OK)
        return gelos_diag_set(r->in.d, st, r->in.name, r->in.line_no, 0, -1, "out of memory");
    for (m = 0; m < n; m++) {
        size_t c = 2 + 3 * m;
        gelos_span s = c < r->in.cells.n ? r->in.cells.v[c] : gelos_span_make(NULL, 0);
        /* names keep their inner spaces; the ends are trimmed at to_take */
        if (!(rows->names[m] = gelos_span_dup(s)))
            return gelos_diag_set(r->in.d, GELOS_ERR_NOMEM, r->in.name, r->in.line_no, 0, -1,
                                  "out of memory");
        if (c + 1 < r->in.cells.n && gelos_span_trim(r->in.cells.v[c + 1]).n)
            return gelos_diag_set(r->in.d, GELOS_ERR_FORMAT, r->in.name, r->in.line_no,
                                  capture_col(&r->in, r->in.cells.v[c + 1]), -1,
                                  "expected two empty cells after the name \"%s\", found \"%s\"",
                                  rows->names[m],
                                  gelos_span_show(r->in.cells.v[c + 1], buf, sizeof buf));
    }
    return GELOS_OK;
}

static gelos_status read_row(trc_rd *r, capture_rows *rows, size_t *extra)
{
    double *xyz = capture_rows_add(rows), v;
    size_t i, per = rows->n_markers * 3, m;
    char buf[64];
    if (!xyz)
        return gelos_diag_set(r->in.d, GELOS_ERR_NOMEM, r->in.name, r->in.line_no, 0, -1,
                              "out of memory");
    if (r->in.cells.n < 2 || capture_cell_value(r->in.cells.v[1], NULL, &v) || !isfinite(v))
        return gelos_diag_set(
            r->in.d, GELOS_ERR_FORMAT, r->in.name, r->in.line_no,
            r->in.cells.n < 2 ? (unsigned long)r->in.len + 1
                              : capture_col(&r->in, r->in.cells.v[1]),
            -1, "expected a time in seconds in column 2, found \"%s\"",
            r->in.cells.n < 2 ? "" : gelos_span_show(r->in.cells.v[1], buf, sizeof buf));
    rows->time[rows->n_rows - 1] = v;
    for (i = 0; i < per && 2 + i < r->in.cells.n; i++) {
        gelos_span c = r->in.cells.v[2 + i];
        if (capture_cell_value(c, NULL, &xyz[i]))
            return gelos_diag_set(
                r->in.d, GELOS_ERR_FORMAT, r->in.name, r->in.line_no, capture_col(&r->in, c), -1,
                "expected a number or an empty cell for %c%zu of '%s', found "
                "\"%s\"",
                "XYZ"[i % 3], i / 3 + 1, rows->names[i / 3], gelos_span_show(c, buf, sizeof buf));
    }
    for (i = 2 + per; i < r->in.cells.n; i++)
        if (gelos_span_trim(r->in.cells.v[i]).n)
            (*extra)++;
    for (m = 0; m < rows->n_markers; m++) {
        int k = isfinite(xyz[3 * m]) + isfinite(xyz[3 * m + 1]) + isfinite(xyz[3 * m + 2]);
        if (k == 1 || k == 2)
            rows->n_partial++;
    }
    return GELOS_OK;
}

/* Line 1: "PathFileType", a tab or comma, then type 4 (X/Y/Z). */
static gelos_status read_file_type(trc_rd *r)
{
    gelos_status st = GELOS_OK;
    gelos_cursor c;
    gelos_span w;
    char buf[64], sep;
    unsigned long col;
    int got = capture_next_line(&r->in, &st);
    if (got <= 0) {
        if (got == 0)
            st = gelos_diag_set(r->in.d, GELOS_ERR_TRUNCATED, r->in.name, 0, 0, 0,
                                "the file is empty");
        return st;
    }
    gelos_cursor_init(&c, r->in.line, r->in.len);
    gelos_cursor_skip_bom(&c);
    if (gelos_cursor_lit(&c, "PathFileType"))
        return gelos_diag_set(r->in.d, GELOS_ERR_FORMAT, r->in.name, 1,
                              gelos_cursor_column(&c, r->in.line), -1,
                              "expected a TRC file starting with \"PathFileType\", found \"%s\"",
                              gelos_span_show(gelos_cursor_rest(&c), buf, 24));
    /* The type follows after a tab or comma; the separator of the file
     * is decided on line 2. */
    sep = gelos_cursor_char(&c, '\t') == 0 ? '\t' : gelos_cursor_char(&c, ',') == 0 ? ',' : 0;
    col = gelos_cursor_column(&c, r->in.line);
    if (!sep)
        return gelos_diag_set(r->in.d, GELOS_ERR_FORMAT, r->in.name, 1, col, -1,
                              "expected a tab or comma after PathFileType, found \"%s\"",
                              gelos_span_show(gelos_cursor_rest(&c), buf, 8));
    gelos_cursor_until(&c, &w, sep);
    if (!gelos_span_eq(gelos_span_trim(w), "4"))
        return gelos_diag_set(r->in.d, GELOS_ERR_UNSUPPORTED, r->in.name, 1, col, -1,
                              "expected PathFileType 4 (X/Y/Z), found \"%s\"",
                              gelos_span_show(w, buf, sizeof buf));
    return GELOS_OK;
}

/* Line 5 (the axis labels, which some writers leave out) to the end: each
 * data row into rows, axes rows and lines of separators passed over;
 * *extra counts the cells beyond the markers' columns. */
static gelos_status read_rows(trc_rd *r, capture_rows *rows, size_t *extra)
{
    gelos_status st;
    int got;
    if ((st = need_line(r, "the X1 Y1 Z1 row")) != GELOS_OK)
        return st;
    for (;;) {
        if (capture_cells_blank(&r->in.cells) ||
            (r->in.cells.n > 2 && gelos_span_trim(r->in.cells.v[0]).n == 0 &&
             gelos_span_istarts(gelos_span_trim(r->in.cells.v[2]), "X"))) {
            /* axes row or a line of separators */
        } else if ((st = read_row(r, rows, extra)) != GELOS_OK) {
            return st;
        }
        got = capture_next_line(&r->in, &st);
        if (got < 0)
            return st;
        if (got == 0)
            return GELOS_OK;
        if ((st = split(r)) != GELOS_OK)
            return st;
    }
}

static gelos_status trc_read(gelos_src *src, void *out, gelos_diag *d)
{
    gelos_take *t = out, meta;
    trc_rd r;
    trc_head h;
    capture_rows rows;
    gelos_status st = GELOS_OK;
    size_t extra = 0;
    int got;

    memset(&r, 0, sizeof r);
    memset(&rows, 0, sizeof rows);
    memset(&meta, 0, sizeof meta);
    memset(t, 0, sizeof *t);
    t->neutral_frame = -1;
    r.in.src = src;
    r.in.d = d;
    r.in.name = gelos_src_name(src);
    if ((st = read_file_type(&r)) != GELOS_OK)
        goto fail;
    /* line 2: tab-separated if it holds a tab, else comma (pyomeca) */
    got = capture_next_line(&r.in, &st);
    if (got <= 0) {
        if (got == 0)
            st = gelos_diag_set(d, GELOS_ERR_TRUNCATED, r.in.name, 2, 1, -1,
                                "expected the header key names, found the end of the file");
        goto fail;
    }
    r.delim = memchr(r.in.line, '\t', r.in.len) ? '\t' : ',';
    if ((st = split(&r)) != GELOS_OK || (st = read_header(&r, &meta, &h)) != GELOS_OK ||
        (st = read_names(&r, &h, &rows)) != GELOS_OK ||
        (st = read_rows(&r, &rows, &extra)) != GELOS_OK)
        goto fail;
    if (h.num_frames >= 0 && (size_t)h.num_frames != rows.n_rows)
        gelos_diag_warn(d, "%s: NumFrames says %ld, the file holds %zu data rows; using the rows",
                        r.in.name, h.num_frames, rows.n_rows);
    if (extra)
        gelos_diag_warn(d, "%s: %zu cells beyond the %zu markers' columns ignored", r.in.name,
                        extra, rows.n_markers);
    st = capture_rows_to_take(&rows, h.rate > 0 ? h.rate : h.camera_rate, h.unit_mm, r.in.name, t,
                              d);
    if (st)
        goto fail;
    /* metadata moves over */
    t->meta = meta.meta;
    t->n_meta = meta.n_meta;
    meta.meta = NULL;
    meta.n_meta = 0;
fail:
    capture_rows_free(&rows);
    capture_cells_free(&r.in.cells);
    gelos_take_free(&meta);
    return st;
}

CAPTURE_TAKE_DOORS(gelos_trc, trc_read)

/* ---- writer -------------------------------------------------------------- */

typedef struct trc_wr {
    FILE *f;
    const char *eol;
    int failed;
} trc_wr;

static void put(trc_wr *w, const char *s)
{
    if (fputs(s, w->f) == EOF)
        w->failed = 1;
}

static void put_num(trc_wr *w, double x)
{
    char b[GELOS_FMT_DOUBLE_MAX];
    gelos_fmt_double(b, sizeof b, x);
    put(w, b);
}

static void put_size(trc_wr *w, size_t n)
{
    char b[32];
    gelos_snprintf_c(b, sizeof b, "%zu", n);
    put(w, b);
}

gelos_status gelos_trc_write_take_file(FILE *f, const gelos_take *t, const gelos_trc_write_opts *o,
                                       gelos_diag *d)
{
    trc_wr w;
    gelos_trc_write_opts def;
    double scale;
    size_t i, m, a;
    if (!o) {
        memset(&def, 0, sizeof def);
        o = &def;
    }
    if (!(t->rate > 0) || !isfinite(t->rate))
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "expected a take with a positive rate, found %g", t->rate);
    for (m = 0; m < t->n_markers; m++)
        if (!t->marker_names[m] || strpbrk(t->marker_names[m], "\t\r\n"))
            return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                  "marker %zu: expected a name without tabs or line breaks", m + 1);
    w.f = f;
    w.eol = o->crlf ? "\r\n" : "\n";
    w.failed = 0;
    scale = o->meters ? 1e-3 : 1;
    put(&w, "PathFileType\t4\t(X/Y/Z)\t");
    put(&w, o->file_name ? o->file_name : "gelos");
    put(&w, w.eol);
    for (i = 0; i < TRC_N_KEYS; i++) {
        put(&w, trc_keys[i]);
        put(&w, i + 1 < TRC_N_KEYS ? "\t" : w.eol);
    }
    put_num(&w, t->rate);
    put(&w, "\t");
    put_num(&w, t->rate);
    put(&w, "\t");
    put_size(&w, t->n_frames);
    put(&w, "\t");
    put_size(&w, t->n_markers);
    put(&w, o->meters ? "\tm\t" : "\tmm\t");
    put_num(&w, t->rate);
    put(&w, "\t1\t");
    put_size(&w, t->n_frames);
    put(&w, w.eol);
    put(&w, "Frame#\tTime");
    for (m = 0; m < t->n_markers; m++) {
        put(&w, "\t");
        put(&w, t->marker_names[m]);
        put(&w, "\t\t");
    }
    put(&w, w.eol);
    put(&w, "\t");
    for (m = 0; m < t->n_markers; m++)
        for (a = 0; a < 3; a++) {
            char b[40];
            gelos_snprintf_c(b, sizeof b, "\t%c%zu", "XYZ"[a], m + 1);
            put(&w, b);
        }
    put(&w, w.eol);
    put(&w, w.eol);
    for (i = 0; i < t->n_frames && !w.failed; i++) {
        put_size(&w, i + 1);
        put(&w, "\t");
        put_num(&w, t->start_time + (double)i / t->rate);
        for (m = 0; m < t->n_markers; m++) {
            const double *p = gelos_take_xyz(t, i, m);
            int present =
                t->mask[i * t->n_markers + m] && isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2]);
            for (a = 0; a < 3; a++) {
                put(&w, "\t");
                if (present)
                    put_num(&w, p[a] * scale);
            }
        }
        put(&w, w.eol);
    }
    if (w.failed || ferror(f))
        return gelos_diag_set(d, GELOS_ERR_IO, "", 0, 0, -1, "write failed");
    return GELOS_OK;
}

typedef struct trc_wctx {
    const gelos_take *t;
    const gelos_trc_write_opts *o;
} trc_wctx;

static gelos_status trc_write_fn(FILE *f, const void *ctx, gelos_diag *d)
{
    const trc_wctx *c = ctx;
    return gelos_trc_write_take_file(f, c->t, c->o, d);
}

gelos_status gelos_trc_write_take_path(const char *path, const gelos_take *t,
                                       const gelos_trc_write_opts *o, gelos_diag *d)
{
    trc_wctx c;
    gelos_trc_write_opts def;
    const char *base = strrchr(path, '/');
    c.t = t;
    if (!o || !o->file_name) {
        if (o)
            def = *o;
        else
            memset(&def, 0, sizeof def);
        def.file_name = base ? base + 1 : path;
        o = &def;
    }
    c.o = o;
    return gelos_write_atomic(path, trc_write_fn, &c, d);
}
