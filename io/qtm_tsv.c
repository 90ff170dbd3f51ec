/* gelos — QTM TSV 3D exports: reader.
 *
 * The format (Qualisys Track Manager, File > Export > TSV, 3D data). Text,
 * tab-separated, one record per line:
 *
 *   NO_OF_FRAMES     <n>
 *   NO_OF_CAMERAS    <n>
 *   NO_OF_MARKERS    <n>
 *   FREQUENCY        <Hz>
 *   NO_OF_ANALOG     <n>
 *   ANALOG_FREQUENCY <Hz>
 *   DESCRIPTION      <text>
 *   TIME_STAMP       <date, time>  <seconds since the computer started>
 *   DATA_INCLUDED    3D
 *   EVENT            <label>  <frame>  <time s>      (zero or more)
 *   MARKER_NAMES     <name 1>  <name 2>  ...
 *   TRAJECTORY_TYPES Measured|Mixed|...              (newer QTM only)
 *   Frame  Time  <name 1> X  <name 1> Y  <name 1> Z  ...  (newer QTM only)
 *   <frame>  <time>  x1 y1 z1  x2 y2 z2 ...           (Frame, Time: newer only)
 *
 * Coordinates are in mm. An unmeasured marker is written as 0 0 0 (older
 * exports) or as empty cells.
 *
 * Quirks of real files, and where they come from (the shared QTM folder's
 * SOURCES.md):
 *  - reiv27 Measurement2.tsv (QTM, 2026): 11 header lines, TIME_STAMP with
 *    two values and a comma inside the first, the column-header row with a
 *    trailing tab (one cell more than the data rows), CRLF.
 *  - imusim stand_3D.tsv (QTM, 2010): 10 header lines, no
 *    TRAJECTORY_TYPES, no column-header row and no Frame/Time columns: the
 *    data start right after MARKER_NAMES, and frame times come from
 *    FREQUENCY.
 * So the header is read as KEY<TAB>... lines (an upper-case key) until the
 * first line that is not one, whatever the keys and their number.
 */
#include "gelos_qtm.h"

#include <math.h>
#include <string.h>

#include "capture_rows.h"
#include "gelos_text.h"

typedef struct qtm_event {
    char *label;
    double time; /* s, the file's clock */
} qtm_event;

/* The reader's state, stage by stage: the header's values, the marker
 * names and rows, the events and the other keys as metadata. */
typedef struct qtm_rd {
    capture_lines in;
    int got;           /* capture_next_line's result for the current line */
    capture_rows rows; /* MARKER_NAMES, then the data rows */
    gelos_take meta;   /* header keys as "qtm.KEY" metadata */
    qtm_event *evs;    /* EVENT lines */
    size_t n_ev;
    double rate;              /* FREQUENCY */
    long n_frames, n_markers; /* NO_OF_FRAMES, NO_OF_MARKERS; -1 when absent */
    int have_names;           /* MARKER_NAMES seen */
    size_t first;             /* cell of the first coordinate */
    int has_time;             /* a Time column (cell 1) */
} qtm_rd;

/* A header key: an upper-case letter, then upper-case letters, digits and
 * '_'. "Frame" and numbers are not. */
static int is_key(gelos_span s)
{
    size_t i;
    if (s.n < 2 || s.p[0] < 'A' || s.p[0] > 'Z')
        return 0;
    for (i = 1; i < s.n; i++)
        if (!((s.p[i] >= 'A' && s.p[i] <= 'Z') || (s.p[i] >= '0' && s.p[i] <= '9') ||
              s.p[i] == '_'))
            return 0;
    return 1;
}

static gelos_status nomem(qtm_rd *r)
{
    return gelos_diag_set(r->in.d, GELOS_ERR_NOMEM, r->in.name, r->in.line_no, 0, -1,
                          "out of memory");
}

/* One row of coordinates starting at cell `first`. */
static gelos_status read_row(qtm_rd *r, capture_rows *rows, size_t first, int has_time)
{
    double *xyz = capture_rows_add(rows);
    size_t per = rows->n_markers * 3, i, m;
    char buf[64];
    if (!xyz)
        return nomem(r);
    if (has_time) {
        double v;
        if (r->in.cells.n < 2 || capture_cell_value(r->in.cells.v[1], NULL, &v) || !isfinite(v))
            return gelos_diag_set(
                r->in.d, GELOS_ERR_FORMAT, r->in.name, r->in.line_no,
                r->in.cells.n < 2 ? (unsigned long)r->in.len + 1
                                  : capture_col(&r->in, r->in.cells.v[1]),
                -1, "expected a time in seconds in the Time column, found \"%s\"",
                r->in.cells.n < 2 ? "" : gelos_span_show(r->in.cells.v[1], buf, sizeof buf));
        rows->time[rows->n_rows - 1] = v;
    }
    for (i = 0; i < per && first + i < r->in.cells.n; i++) {
        gelos_span c = r->in.cells.v[first + i];
        if (capture_cell_value(c, NULL, &xyz[i]))
            return gelos_diag_set(
                r->in.d, GELOS_ERR_FORMAT, r->in.name, r->in.line_no, capture_col(&r->in, c), -1,
                "expected a number or an empty cell for %c of '%s', found "
                "\"%s\"",
                "XYZ"[i % 3], rows -> names[i / 3], gelos_span_show(c, buf, sizeof buf));
    }
    for (m = 0; m < rows->n_markers; m++) {
        double *p = xyz + 3 * m;
        int k = isfinite(p[0]) + isfinite(p[1]) + isfinite(p[2]);
        if (k == 3 && p[0] == 0 && p[1] == 0 && p[2] == 0)
            p[0] = p[1] = p[2] = NAN;
        else if (k == 1 || k == 2)
            rows->n_partial++;
    }
    return GELOS_OK;
}

/* The cell after a header key, or the end of the line when there is none
 * (for the column of a message). */
static unsigned long value_col(const qtm_rd *r, size_t cell)
{
    return r->in.cells.n <= cell ? (unsigned long)r->in.len + 1
                                 : capture_col(&r->in, r->in.cells.v[cell]);
}

static gelos_status header_names(qtm_rd *r)
{
    size_t n = r->in.cells.n - 1, i;
    while (n > 0 && gelos_span_trim(r->in.cells.v[n]).n == 0)
        n--; /* trailing tabs */
    capture_rows_free(&r->rows);
    if (capture_rows_init(&r->rows, n) != GELOS_OK)
        return nomem(r);
    for (i = 0; i < n; i++)
        if (!(r->rows.names[i] = gelos_span_dup(r->in.cells.v[i + 1])))
            return nomem(r);
    r->have_names = 1;
    return GELOS_OK;
}

static gelos_status header_event(qtm_rd *r, gelos_span rest)
{
    double tm;
    qtm_event *nv;
    char buf[64];
    if (r->in.cells.n < 4 || capture_cell_value(r->in.cells.v[3], NULL, &tm) || !isfinite(tm))
        return gelos_diag_set(r->in.d, GELOS_ERR_FORMAT, r->in.name, r->in.line_no, value_col(r, 3),
                              -1, "expected EVENT <label> <frame> <time>, found \"%s\"",
                              gelos_span_show(rest, buf, sizeof buf));
    nv = gelos_reallocarray(r->evs, r->n_ev + 1, sizeof *r->evs);
    if (!nv)
        return nomem(r);
    r->evs = nv;
    r->evs[r->n_ev].time = tm;
    if (!(r->evs[r->n_ev].label = gelos_span_dup(r->in.cells.v[1])))
        return nomem(r);
    r->n_ev++;
    return GELOS_OK;
}

/* FREQUENCY, NO_OF_FRAMES, NO_OF_MARKERS and DATA_INCLUDED checked and
 * kept; every key but TRAJECTORY_TYPES also kept as metadata. */
static gelos_status header_value(qtm_rd *r, gelos_span key, gelos_span rest)
{
    char buf[64];
    if (gelos_span_eq(key, "FREQUENCY")) {
        if (r->in.cells.n < 2 ||
            gelos_span_to_double(gelos_span_trim(r->in.cells.v[1]), &r->rate) || !(r->rate > 0))
            return gelos_diag_set(r->in.d, GELOS_ERR_FORMAT, r->in.name, r->in.line_no,
                                  value_col(r, 1), -1,
                                  "expected a positive FREQUENCY in Hz, found \"%s\"",
                                  gelos_span_show(rest, buf, sizeof buf));
    } else if (gelos_span_eq(key, "NO_OF_FRAMES") || gelos_span_eq(key, "NO_OF_MARKERS")) {
        long v;
        if (r->in.cells.n < 2 ||
            gelos_span_to_long(gelos_span_trim(r->in.cells.v[1]), &v, 0, 1000000000L))
            return gelos_diag_set(r->in.d, GELOS_ERR_FORMAT, r->in.name, r->in.line_no,
                                  value_col(r, 1), -1, "expected a count after %s, found \"%s\"",
                                  key.p[6] == 'F' ? "NO_OF_FRAMES" : "NO_OF_MARKERS",
                                  gelos_span_show(rest, buf, sizeof buf));
        if (key.p[6] == 'F')
            r->n_frames = v;
        else
            r->n_markers = v;
    } else if (gelos_span_eq(key, "DATA_INCLUDED")) {
        if (r->in.cells.n < 2 || !gelos_span_ieq(gelos_span_trim(r->in.cells.v[1]), "3D"))
            return gelos_diag_set(r->in.d, GELOS_ERR_UNSUPPORTED, r->in.name, r->in.line_no,
                                  value_col(r, 1), -1,
                                  "expected DATA_INCLUDED 3D (marker positions), found \"%s\"",
                                  gelos_span_show(rest, buf, sizeof buf));
    }
    if (!gelos_span_eq(key, "TRAJECTORY_TYPES")) {
        char *k = gelos_asprintf("qtm.%.*s", (int)key.n, key.p);
        char *v = gelos_span_dup(gelos_span_trim(rest));
        gelos_status st = !k || !v || gelos_take_set_meta(&r->meta, k, v) ? nomem(r) : GELOS_OK;
        gelos_free(k);
        gelos_free(v);
        return st;
    }
    return GELOS_OK;
}

/* The KEY<TAB>... lines, up to the first line that is not one (it is then
 * the current line). */
static gelos_status read_header(qtm_rd *r)
{
    gelos_status st = GELOS_OK;
    for (;;) {
        gelos_span key, rest;
        r->got = capture_next_line(&r->in, &st);
        if (r->got < 0)
            return st;
        if (r->got == 0)
            return gelos_diag_set(r->in.d, r->have_names ? GELOS_ERR_FORMAT : GELOS_ERR_TRUNCATED,
                                  r->in.name, r->in.line_no + 1, 1, -1,
                                  "expected %s, found the end of the file",
                                  r->have_names ? "frames of data" : "a MARKER_NAMES line");
        key = r->in.cells.v[0];
        if (r->in.line_no == 1 && key.n >= 3 && (unsigned char)key.p[0] == 0xEF)
            key = gelos_span_make(key.p + 3, key.n - 3); /* BOM */
        if (!is_key(key))
            break;
        rest = r->in.cells.n > 1
                   ? gelos_span_make(r->in.cells.v[1].p,
                                     (size_t)(r->in.line + r->in.len - r->in.cells.v[1].p))
                   : gelos_span_make(NULL, 0);
        if (gelos_span_eq(key, "MARKER_NAMES"))
            st = header_names(r);
        else if (gelos_span_eq(key, "EVENT"))
            st = header_event(r, rest);
        else
            st = header_value(r, key, rest);
        if (st)
            return st;
    }
    return GELOS_OK;
}

/* What the data need from the header: the names and the rate. */
static gelos_status check_header(qtm_rd *r)
{
    char buf[64];
    if (!r->have_names)
        return gelos_diag_set(r->in.d, GELOS_ERR_FORMAT, r->in.name, r->in.line_no, 1, -1,
                              "expected a MARKER_NAMES line before the data, found \"%s\"",
                              gelos_span_show(r->in.cells.v[0], buf, sizeof buf));
    if (!(r->rate > 0))
        return gelos_diag_set(r->in.d, GELOS_ERR_FORMAT, r->in.name, r->in.line_no, 1, -1,
                              "expected a FREQUENCY line in the header, found none");
    if (r->n_markers >= 0 && (size_t)r->n_markers != r->rows.n_markers)
        gelos_diag_warn(r->in.d,
                        "%s: NO_OF_MARKERS says %ld, MARKER_NAMES names %zu; using the names",
                        r->in.name, r->n_markers, r->rows.n_markers);
    return GELOS_OK;
}

/* The column-header row of newer exports ("Frame", "Time", "<name> X",
 * ...), when the current line is one: checked, r->first and r->has_time
 * set, and the next line read. */
static gelos_status column_header(qtm_rd *r)
{
    gelos_status st = GELOS_OK;
    size_t i;
    char buf[64];
    if (!gelos_span_eq(gelos_span_trim(r->in.cells.v[0]), "Frame"))
        return GELOS_OK;
    r->first = 1;
    if (r->in.cells.n > 1 && gelos_span_eq(gelos_span_trim(r->in.cells.v[1]), "Time")) {
        r->has_time = 1;
        r->first = 2;
    }
    for (i = 0; i < r->rows.n_markers; i++) {
        size_t c = r->first + 3 * i;
        gelos_span h =
            c < r->in.cells.n ? gelos_span_trim(r->in.cells.v[c]) : gelos_span_make(NULL, 0);
        gelos_span nm = gelos_span_cstr(r->rows.names[i]);
        if (!(h.n == nm.n + 2 && memcmp(h.p, nm.p, nm.n) == 0 && h.p[nm.n] == ' ' &&
              h.p[nm.n + 1] == 'X'))
            return gelos_diag_set(r->in.d, GELOS_ERR_FORMAT, r->in.name, r->in.line_no,
                                  value_col(r, c), -1, "expected the column \"%s X\", found \"%s\"",
                                  r->rows.names[i], gelos_span_show(h, buf, sizeof buf));
    }
    r->got = capture_next_line(&r->in, &st);
    return r->got < 0 ? st : GELOS_OK;
}

/* The data rows, from the current line to the end. */
static gelos_status read_data(qtm_rd *r)
{
    gelos_status st = GELOS_OK;
    while (r->got > 0) {
        if (!capture_cells_blank(&r->in.cells) &&
            (st = read_row(r, &r->rows, r->first, r->has_time)) != GELOS_OK)
            return st;
        r->got = capture_next_line(&r->in, &st);
        if (r->got < 0)
            return st;
    }
    if (r->n_frames >= 0 && (size_t)r->n_frames != r->rows.n_rows)
        gelos_diag_warn(r->in.d,
                        "%s: NO_OF_FRAMES says %ld, the file holds %zu rows; using the rows",
                        r->in.name, r->n_frames, r->rows.n_rows);
    return GELOS_OK;
}

/* The rows as a take, with the events (times from the take's start) and
 * the header's metadata. */
static gelos_status to_take(qtm_rd *r, gelos_take *t)
{
    size_t i;
    gelos_status st = capture_rows_to_take(&r->rows, r->rate, 1.0, r->in.name, t, r->in.d);
    if (st)
        return st;
    for (i = 0; i < r->n_ev; i++)
        if (gelos_take_add_event(t, r->evs[i].label, "", r->evs[i].time - t->start_time, 0)) {
            gelos_take_free(t);
            return nomem(r);
        }
    t->meta = r->meta.meta;
    t->n_meta = r->meta.n_meta;
    r->meta.meta = NULL;
    r->meta.n_meta = 0;
    return GELOS_OK;
}

static gelos_status qtm_read(gelos_src *src, void *out, gelos_diag *d)
{
    gelos_take *t = out;
    qtm_rd r;
    gelos_status st;
    size_t i;

    memset(&r, 0, sizeof r);
    r.in.split_delim = '\t';
    r.n_frames = r.n_markers = -1;
    memset(t, 0, sizeof *t);
    t->neutral_frame = -1;
    r.in.src = src;
    r.in.d = d;
    r.in.name = gelos_src_name(src);
    if ((st = read_header(&r)) == GELOS_OK && (st = check_header(&r)) == GELOS_OK &&
        (st = column_header(&r)) == GELOS_OK && (st = read_data(&r)) == GELOS_OK)
        st = to_take(&r, t);
    for (i = 0; i < r.n_ev; i++)
        gelos_free(r.evs[i].label);
    gelos_free(r.evs);
    capture_rows_free(&r.rows);
    capture_cells_free(&r.in.cells);
    gelos_take_free(&r.meta);
    return st;
}

CAPTURE_TAKE_DOORS(gelos_qtm, qtm_read)
