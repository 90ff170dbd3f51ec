/* gelos — OptiTrack Motive CSV exports: reader (format 1.1 legacy rows and
 * 1.2x), conversion to a take, writer (format 1.23).
 *
 * ---- Format 1.2x (Motive 1.x, 2.x, 3.x; versions 1.21 .. 1.25) ----------
 *
 *   line 1   key,value,key,value,...      e.g.
 *            Format Version,1.23,Take Name,test,Take Notes,,
 *            Capture Frame Rate,360.000000,Export Frame Rate,360.000000,
 *            Capture Start Time,2023-11-28 10.27.58.765 DU.,
 *            Capture Start Frame,78593,Total Frames in Take,1353,
 *            Total Exported Frames,1353,Rotation Type,Quaternion,
 *            Length Units,Millimeters,Coordinate Space,Global
 *            Keys come and go between versions ("Capture Start Frame",
 *            "Take Notes" are not always there), so they are read by name.
 *            Capture Start Time is localised: the AM/PM marker may be "PM",
 *            "DU." (Hungarian), "下午" (Chinese), "오후" (Korean): kept as
 *            text. Rotation Type: Quaternion, or an Euler order XYZ, XZY,
 *            YXZ, YZX, ZXY, ZYX (angles in degrees). Length Units: Meters,
 *            Centimeters, Millimeters.
 *   line 2   empty
 *   rows     ,Type,<kind per column>        Rigid Body | Rigid Body Marker |
 *                                           Marker | Bone | Bone Marker
 *            ,Name,<asset name per column>  "Head", "Head:Marker1",
 *                                           "Unlabeled 1036"
 *            ,ID,<id per column>            integers, or quoted hex GUIDs
 *            ,Parent,<parent per column>    1.25 skeleton exports only
 *            ,,<quantity per column>        Rotation | Position |
 *                                           Mean Marker Error | Marker Quality
 *            Frame,Time (Seconds),<axis per column>   X | Y | Z | W | (empty)
 *   data     <frame>,<time>,<value per column>
 *            An empty cell is a dropout. A rigid body has 4 (quaternion X,Y,
 *            Z,W) or 3 (Euler X,Y,Z) rotation columns, 3 position columns and
 *            a Mean Marker Error column whose axis cell is empty; a rigid
 *            body marker has position + Marker Quality; a marker has
 *            position only. The Time column is rounded (NMotive writes
 *            0.003, 0.006, 0.008 for 360 Hz), so time is computed from the
 *            frame number and the rate and the column is only checked.
 *            With every data export option off, the Type/Name/ID rows hold
 *            just ",Type" and the data rows "Frame,Time".
 *   Lines end in LF (NMotive) or CRLF (files re-saved on Windows); a UTF-8
 *   byte order mark may precede line 1.
 *
 * ---- Format 1.1 (legacy row format, Motive 1.0-era "OptiTrack Export") --
 *
 *   comment,"..."                       free text
 *   righthanded | lefthanded
 *   info,version,1.1 / info,framecount,<n> / info,rigidbodycount,<n>
 *   rigidbody,"<name>",<id>,<n markers>,<x,y,z per marker>   (definitions)
 *   frame,<index>,<time>,<n rb>,<per rb: id,x,y,z,qx,qy,qz,qw,yaw,pitch,roll>,
 *         <n markers>,<per marker: x,y,z,id,name>
 *   rigidbody,<index>,<time>,"<name>",<id>,<frames since tracked>,<n>,
 *         <n x (x,y,z,id) solved marker>,<n x (x,y,z) point-cloud marker,
 *         NAN when missing>,<n x tracked 0|1>,<n x quality>,<mean error>
 *   Lengths are metres. The per-frame marker list of `frame` rows repeats
 *   the point-cloud markers (or unlabeled points whose id changes from frame
 *   to frame); it is checked but not kept.
 *
 * Broken exports seen in the wild, and what the reader does: no Type row
 * (every column unreadable), an axis row of X only, NUL bytes in a
 * description row, markers none of which has X, Y, Z columns: refused at
 * the line and column; a last row cut by the end of the file: the complete
 * rows, with a warning; frame numbers that jump: a warning at the first
 * jump; a rate below 0.001 Hz: refused.
 *
 * Memory: the header lines are streamed through gelos_src_getline, the data
 * rows read in blocks of 256 KiB (see "data rows" below); only the header
 * rows (until the columns are built), one block and the numeric arrays are
 * kept.
 */
#define _GNU_SOURCE /* sched_getaffinity */
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <string.h>
#include <unistd.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "gelos_motive.h"
#include "gelos_numparse.h"
#include "csv_wide.h"
#include "gelos_text.h"
#include "prefault.h"

#define SHOW_MAX 64
#define RATE_MAX 1e6
#define RATE_MIN 1e-3 /* one frame in 1000 s; below, durations run to hundreds of digits */
#define HEADER_MAX 256
#define GELOS_PI 3.14159265358979323846

/* ---- small helpers ------------------------------------------------------- */

typedef struct cellvec {
    gelos_span *v;
    unsigned char *quoted; /* 0, 1 quoted, 2 quoted with "" inside */
    size_t n, cap;
} cellvec;

static void cellvec_free(cellvec *c)
{
    gelos_free(c->v);
    gelos_free(c->quoted);
    memset(c, 0, sizeof *c);
}

static int cellvec_push(cellvec *c, gelos_span s, int q)
{
    if (c->n == c->cap) {
        size_t ncap = c->cap ? c->cap * 2 : 64;
        gelos_span *nv;
        unsigned char *nq;
        if (ncap < c->cap)
            return -1;
        nv = gelos_reallocarray(c->v, ncap, sizeof *nv);
        if (!nv)
            return -1;
        c->v = nv;
        nq = gelos_reallocarray(c->quoted, ncap, 1);
        if (!nq)
            return -1;
        c->quoted = nq;
        c->cap = ncap;
    }
    c->v[c->n] = s;
    c->quoted[c->n] = (unsigned char)q;
    c->n++;
    return 0;
}

/* String set (FNV-1a, linear probing) for unique names. Keys not owned. */
typedef struct nameset {
    const char **k;
    size_t cap, n;
} nameset;

static uint64_t fnv1a(const char *s)
{
    uint64_t h = 1469598103934665603ull;
    for (; *s; s++) {
        h ^= (unsigned char)*s;
        h *= 1099511628211ull;
    }
    return h;
}

static int nameset_init(nameset *ns, size_t expect)
{
    size_t cap = 16;
    while (cap < expect * 2 + 2) {
        if (cap > SIZE_MAX / 4)
            return -1;
        cap *= 2;
    }
    ns->k = gelos_calloc(cap, sizeof *ns->k);
    ns->cap = cap;
    ns->n = 0;
    return ns->k ? 0 : -1;
}

/* 1 if s is in the set. */
static int nameset_has(const nameset *ns, const char *s)
{
    size_t i = (size_t)(fnv1a(s) & (ns->cap - 1));
    while (ns->k[i]) {
        if (strcmp(ns->k[i], s) == 0)
            return 1;
        i = (i + 1) & (ns->cap - 1);
    }
    return 0;
}

/* Insert s (must not be present, and the set sized for it). */
static void nameset_add(nameset *ns, const char *s)
{
    size_t i = (size_t)(fnv1a(s) & (ns->cap - 1));
    while (ns->k[i])
        i = (i + 1) & (ns->cap - 1);
    ns->k[i] = s;
    ns->n++;
}

/* "%.6f" with '.' whatever the locale, and without "-0.000000". */
static void fmt6(double v, char *buf, size_t n)
{
    gelos_snprintf_c(buf, n, "%.6f", v);
    if (strcmp(buf, "-0.000000") == 0)
        memmove(buf, buf + 1, strlen(buf));
}

/* ---- reader state -------------------------------------------------------- */

enum { ROW_TYPE, ROW_NAME, ROW_ID, ROW_PARENT, ROW_QUANTITY, ROW_AXIS, ROW_COUNT };

typedef struct hdrrow {
    char *text; /* copy of the line; cells point into it */
    cellvec cells;
    unsigned long line_no;
} hdrrow;

typedef struct rd {
    gelos_src *src;
    gelos_motive *m;
    gelos_diag *d;
    const char *name;
    const char *line;
    size_t len;
    unsigned long line_no;
    cellvec cells; /* cells of the current line (legacy rows) */
    hdrrow rows[ROW_COUNT];
    size_t cap_rows; /* capacity of m->frame / time / data */
    size_t time_mismatch;
    unsigned long time_first_line;
    size_t n_jumps;             /* rows whose frame number skips some */
    unsigned long jump_line;    /* the first such row */
    long jump_from, jump_to;    /* its frame numbers */
    double jump_missing;        /* frame numbers skipped over all jumps */
    unsigned threads;           /* gelos_motive_read_opts.threads */
    int no_wide;                /* gelos_motive_read_opts.no_wide */
    size_t *present;            /* [n_tri]: per asset with a position, rows that hold it */
    size_t n_tri, rows_counted; /* (rowpart.present, rows_counted) */
    int counted;                /* the assets' n_present set while the rows were read */
    gelos_status line_st;       /* why next_line failed */
    uint64_t bad_off;           /* a failing data row: the source offset after it */
    int row_short;              /* ... and whether it had too few cells */
} rd;

static gelos_status nomem(rd *r)
{
    return gelos_diag_set(r->d, GELOS_ERR_NOMEM, r->name, r->line_no, 0, -1, "out of memory");
}

/* 1: a line, 0: end of input, -1: failure (diagnostic set). */
static int next_line(rd *r)
{
    int got = gelos_src_getline(r->src, &r->line, &r->len);
    if (got < 0) {
        if (gelos_src_error(r->src))
            r->line_st =
                gelos_diag_set(r->d, GELOS_ERR_IO, r->name, r->line_no + 1, 0, -1, "read error");
        else
            r->line_st = nomem(r);
        return -1;
    }
    if (got == 0)
        return 0;
    r->line_no++;
    return 1;
}

static unsigned long col_of(const rd *r, const char *p, int quoted)
{
    return (unsigned long)(p - r->line) + 1 - (quoted ? 1u : 0u);
}

/* Split the current line into r->cells. */
static gelos_status split_line(rd *r, const char *text, size_t len, cellvec *cv)
{
    gelos_cursor c;
    int more = 1, q;
    gelos_span cell;
    cv->n = 0;
    gelos_cursor_init(&c, text, len);
    while (more) {
        if (gelos_cursor_csv_cell(&c, &cell, ',', &q, &more))
            return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line_no,
                                  (unsigned long)(c.p - text) + 1, -1,
                                  "a quoted cell is not closed properly");
        if (cellvec_push(cv, cell, q))
            return nomem(r);
    }
    return GELOS_OK;
}

static gelos_status bad_number(rd *r, const char *what, gelos_span cell, unsigned long col)
{
    char shown[SHOW_MAX];
    return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line_no, col, -1,
                          "expected %s, found \"%s\"", what,
                          gelos_span_show(cell, shown, sizeof shown));
}

static gelos_status header_add(gelos_motive *m, gelos_span key, int kq, gelos_span val, int vq)
{
    gelos_meta *nh;
    char *k = kq == 2 ? gelos_span_dup_csv(key) : gelos_span_dup(key);
    char *v = vq == 2 ? gelos_span_dup_csv(val) : gelos_span_dup(val);
    if (!k || !v)
        goto fail;
    for (size_t i = 0; i < m->n_header; i++) {
        if (strcmp(m->header[i].key, k) == 0) {
            gelos_free(m->header[i].value);
            m->header[i].value = v;
            gelos_free(k);
            return GELOS_OK;
        }
    }
    if (m->n_header >= HEADER_MAX) {
        /* Real exports have about a dozen keys; more is noise, not data. */
        gelos_free(k);
        gelos_free(v);
        return GELOS_OK;
    }
    nh = gelos_reallocarray(m->header, m->n_header + 1, sizeof *nh);
    if (!nh)
        goto fail;
    m->header = nh;
    m->header[m->n_header].key = k;
    m->header[m->n_header].value = v;
    m->n_header++;
    return GELOS_OK;
fail:
    gelos_free(k);
    gelos_free(v);
    return GELOS_ERR_NOMEM;
}

/* Room for `need` rows in the three row arrays (each grown by doubling,
 * from 256). GELOS_OK, GELOS_ERR_OVERFLOW or GELOS_ERR_NOMEM (the arrays
 * that were grown stay valid). */
static gelos_status grow_rows(long **frame, double **time, double **data, size_t *cap, size_t need,
                              size_t n_columns)
{
    size_t ncap, cells;
    long *nf;
    double *nt, *nd;
    if (need <= *cap)
        return GELOS_OK;
    ncap = *cap ? *cap : 256;
    while (ncap < need) {
        if (ncap > SIZE_MAX / 2)
            return GELOS_ERR_OVERFLOW;
        ncap *= 2;
    }
    if (gelos_mul_overflow(ncap, n_columns ? n_columns : 1, &cells))
        return GELOS_ERR_OVERFLOW;
    nf = gelos_reallocarray(*frame, ncap, sizeof *nf);
    if (!nf)
        return GELOS_ERR_NOMEM;
    *frame = nf;
    nt = gelos_reallocarray(*time, ncap, sizeof *nt);
    if (!nt)
        return GELOS_ERR_NOMEM;
    *time = nt;
    nd = gelos_reallocarray(*data, cells, sizeof *nd);
    if (!nd)
        return GELOS_ERR_NOMEM;
    *data = nd;
    *cap = ncap;
    return GELOS_OK;
}

static gelos_status rows_reserve(rd *r, size_t need)
{
    gelos_motive *m = r->m;
    size_t had = m->n_frames, nc = m->n_columns;
    gelos_status st = grow_rows(&m->frame, &m->time, &m->data, &r->cap_rows, need, nc);
    if (st == GELOS_ERR_OVERFLOW)
        return gelos_diag_set(r->d, GELOS_ERR_OVERFLOW, r->name, r->line_no, 0, -1,
                              "too many rows");
    if (st)
        return nomem(r);
    if (need > had)
        io_prefault(m->data + had * nc, (need - had) * nc * sizeof *m->data);
    return GELOS_OK;
}

/* Append a row of NaN with its frame number and time; returns its values. */
static gelos_status row_new(rd *r, long frame, double time, double **vals)
{
    gelos_motive *m = r->m;
    gelos_status st = rows_reserve(r, m->n_frames + 1);
    double *v;
    if (st)
        return st;
    m->frame[m->n_frames] = frame;
    m->time[m->n_frames] = time;
    v = m->data + m->n_frames * m->n_columns;
    for (size_t i = 0; i < m->n_columns; i++)
        v[i] = NAN;
    m->n_frames++;
    *vals = v;
    return GELOS_OK;
}

static void column_label(const gelos_motive *m, size_t c, char *buf, size_t n)
{
    const gelos_motive_column *col = &m->columns[c];
    const char *an = m->assets[col->asset].name;
    static const char *qn[] = {"Rotation", "Position", "Mean Marker Error", "Marker Quality",
                               "value"};
    if (col->axis && (col->quantity == GELOS_MOTIVE_Q_POSITION))
        snprintf(buf, n, "%s %c", an, col->axis);
    else if (col->axis)
        snprintf(buf, n, "%s %s %c", an, qn[col->quantity], col->axis);
    else
        snprintf(buf, n, "%s %s", an, qn[col->quantity]);
}

/* ---- assets and columns -------------------------------------------------- */

static gelos_motive_kind kind_of(gelos_span s)
{
    if (gelos_span_ieq(s, "Rigid Body"))
        return GELOS_MOTIVE_RIGID_BODY;
    if (gelos_span_ieq(s, "Rigid Body Marker"))
        return GELOS_MOTIVE_RIGID_BODY_MARKER;
    if (gelos_span_ieq(s, "Marker"))
        return GELOS_MOTIVE_MARKER;
    if (gelos_span_ieq(s, "Bone"))
        return GELOS_MOTIVE_BONE;
    if (gelos_span_ieq(s, "Bone Marker"))
        return GELOS_MOTIVE_BONE_MARKER;
    return GELOS_MOTIVE_OTHER;
}

static gelos_motive_quantity quantity_of(gelos_span s)
{
    if (gelos_span_ieq(s, "Rotation"))
        return GELOS_MOTIVE_Q_ROTATION;
    if (gelos_span_ieq(s, "Position"))
        return GELOS_MOTIVE_Q_POSITION;
    if (gelos_span_ieq(s, "Mean Marker Error") || gelos_span_ieq(s, "Mean Error"))
        return GELOS_MOTIVE_Q_MEAN_ERROR;
    if (gelos_span_ieq(s, "Marker Quality"))
        return GELOS_MOTIVE_Q_QUALITY;
    return GELOS_MOTIVE_Q_OTHER;
}

static char axis_of(gelos_span s)
{
    if (s.n == 1 && (s.p[0] == 'X' || s.p[0] == 'Y' || s.p[0] == 'Z' || s.p[0] == 'W'))
        return s.p[0];
    if (s.n == 1 && (s.p[0] == 'x' || s.p[0] == 'y' || s.p[0] == 'z' || s.p[0] == 'w'))
        return (char)(s.p[0] - 'a' + 'A');
    return 0;
}

/* Slot of a column inside its asset: 0..3 rotation, 4..6 position, 7 mean
 * error, 8 quality, -1 none. */
static int slot_of(gelos_motive_quantity q, char axis)
{
    int a = axis == 'X' ? 0 : axis == 'Y' ? 1 : axis == 'Z' ? 2 : axis == 'W' ? 3 : -1;
    switch (q) {
    case GELOS_MOTIVE_Q_ROTATION:
        return a;
    case GELOS_MOTIVE_Q_POSITION:
        return a >= 0 && a < 3 ? 4 + a : -1;
    case GELOS_MOTIVE_Q_MEAN_ERROR:
        return 7;
    case GELOS_MOTIVE_Q_QUALITY:
        return 8;
    case GELOS_MOTIVE_Q_OTHER:
        return -1;
    }
    return -1;
}

static long *slot_ptr(gelos_motive_asset *a, int slot)
{
    if (slot < 0)
        return NULL;
    if (slot < 4)
        return &a->rot[slot];
    if (slot < 7)
        return &a->pos[slot - 4];
    return slot == 7 ? &a->mean_error : &a->quality;
}

static gelos_status asset_new(gelos_motive *m, size_t *cap, gelos_motive_kind kind,
                              const char *type, const char *name, const char *id,
                              const char *parent)
{
    gelos_motive_asset *a;
    if (m->n_assets == *cap) {
        gelos_motive_asset *na = gelos_grow(m->assets, cap, *cap + 1, sizeof *na, 16);
        if (!na)
            return GELOS_ERR_NOMEM;
        m->assets = na;
    }
    a = &m->assets[m->n_assets];
    memset(a, 0, sizeof *a);
    a->kind = kind;
    a->type = gelos_strdup(type);
    a->name = gelos_strdup(name);
    a->id = gelos_strdup(id);
    a->parent = gelos_strdup(parent);
    for (int i = 0; i < 4; i++)
        a->rot[i] = -1;
    for (int i = 0; i < 3; i++)
        a->pos[i] = -1;
    a->mean_error = a->quality = -1;
    a->first_column = m->n_columns;
    a->unlabeled =
        kind == GELOS_MOTIVE_MARKER && (gelos_span_istarts(gelos_span_cstr(name), "Unlabeled") ||
                                        gelos_span_istarts(gelos_span_cstr(name), "Marker-"));
    m->n_assets++;
    if (!a->type || !a->name || !a->id || !a->parent)
        return GELOS_ERR_NOMEM;
    return GELOS_OK;
}

static gelos_span hdr_cell(const rd *r, int row, size_t i, int *q)
{
    const cellvec *cv = &r->rows[row].cells;
    *q = 0;
    if (!r->rows[row].text || i >= cv->n)
        return gelos_span_make("", 0);
    *q = cv->quoted[i];
    return gelos_span_trim(cv->v[i]);
}

static int span_same(gelos_span a, gelos_span b)
{
    return a.n == b.n && (a.n == 0 || memcmp(a.p, b.p, a.n) == 0);
}

static char *cell_dup(gelos_span s, int q)
{
    return q == 2 ? gelos_span_dup_csv(s) : gelos_span_dup(s);
}

/* Build assets and columns from the stored Type/Name/ID/Parent/quantity/
 * axis rows. */
/* Data columns the description rows describe: up to the last non-blank
 * cell of any of them. */
static size_t header_columns(const rd *r)
{
    size_t ncols = 0;
    for (int k = 0; k < ROW_COUNT; k++) {
        const cellvec *cv = &r->rows[k].cells;
        size_t last = 0;
        if (!r->rows[k].text)
            continue;
        for (size_t i = 2; i < cv->n; i++)
            if (gelos_span_trim(cv->v[i]).n)
                last = i - 1;
        if (last > ncols)
            ncols = last;
    }
    return ncols;
}

/* The first column of a quantity and the first of a type gelos keeps but
 * does not interpret, warned about once each ("holds" / "is of type"). */
static void warn_uninterpreted(rd *r, int *warned, int row, size_t i, const char *what,
                               gelos_span s)
{
    char shown[SHOW_MAX];
    if (*warned)
        return;
    gelos_diag_warn(r->d, "%s:%lu: column %zu %s '%s', which gelos keeps but does not interpret",
                    r->name, r->rows[row].line_no, i + 3, what,
                    gelos_span_show(s, shown, sizeof shown));
    *warned = 1;
}

/* A new asset of column i (data column, 0-based) from its description
 * cells. */
static gelos_status column_asset(rd *r, size_t i, size_t *asset_cap, gelos_motive_kind kind)
{
    int qt, qn, qi, qp;
    gelos_span t = hdr_cell(r, ROW_TYPE, i + 2, &qt), n = hdr_cell(r, ROW_NAME, i + 2, &qn);
    gelos_span d = hdr_cell(r, ROW_ID, i + 2, &qi), p = hdr_cell(r, ROW_PARENT, i + 2, &qp);
    char *ty = cell_dup(t, qt), *na = cell_dup(n, qn), *id = cell_dup(d, qi), *pa = cell_dup(p, qp);
    gelos_status st =
        ty && na && id && pa ? asset_new(r->m, asset_cap, kind, ty, na, id, pa) : GELOS_ERR_NOMEM;
    gelos_free(ty);
    gelos_free(na);
    gelos_free(id);
    gelos_free(pa);
    return st ? nomem(r) : GELOS_OK;
}

static gelos_status build_columns(rd *r)
{
    gelos_motive *m = r->m;
    size_t ncols = header_columns(r), asset_cap = 0;
    int warned_type = 0, warned_qty = 0;
    gelos_status st;

    m->columns = gelos_calloc(ncols ? ncols : 1, sizeof *m->columns);
    if (!m->columns)
        return nomem(r);
    if (!r->rows[ROW_QUANTITY].text && ncols)
        gelos_diag_warn(r->d,
                        "%s: no Rotation/Position row above the Frame,Time row; "
                        "columns taken as positions",
                        r->name);
    for (size_t i = 0; i < ncols; i++) {
        int qt, qn, qi, qp, qq, qa, slot;
        gelos_span t = hdr_cell(r, ROW_TYPE, i + 2, &qt);
        gelos_span n = hdr_cell(r, ROW_NAME, i + 2, &qn);
        gelos_span d = hdr_cell(r, ROW_ID, i + 2, &qi);
        gelos_span p = hdr_cell(r, ROW_PARENT, i + 2, &qp);
        gelos_span qs = hdr_cell(r, ROW_QUANTITY, i + 2, &qq);
        gelos_span ax = hdr_cell(r, ROW_AXIS, i + 2, &qa);
        gelos_motive_quantity quant =
            r->rows[ROW_QUANTITY].text ? quantity_of(qs) : GELOS_MOTIVE_Q_POSITION;
        char axis = axis_of(ax);
        gelos_motive_kind kind = kind_of(t);
        gelos_motive_asset *cur = m->n_assets ? &m->assets[m->n_assets - 1] : NULL;
        int fresh = 1;

        if (quant == GELOS_MOTIVE_Q_OTHER && qs.n)
            warn_uninterpreted(r, &warned_qty, ROW_QUANTITY, i, "holds", qs);
        if (kind == GELOS_MOTIVE_OTHER && t.n)
            warn_uninterpreted(r, &warned_type, ROW_TYPE, i, "is of type", t);
        slot = slot_of(quant, axis);
        if (cur && i > 0) {
            int pq, same;
            long *sp = slot_ptr(cur, slot);
            same = span_same(t, hdr_cell(r, ROW_TYPE, i + 1, &pq)) &&
                   span_same(n, hdr_cell(r, ROW_NAME, i + 1, &pq)) &&
                   span_same(d, hdr_cell(r, ROW_ID, i + 1, &pq)) &&
                   span_same(p, hdr_cell(r, ROW_PARENT, i + 1, &pq));
            /* One asset's Position X, X, X (an axis row that is all X):
             * read as three assets, none would have a position. */
            if (same && sp && *sp >= 0 && quant == GELOS_MOTIVE_Q_POSITION && n.n) {
                char shown[SHOW_MAX];
                return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->rows[ROW_AXIS].line_no,
                                      (unsigned long)i + 3, -1,
                                      "column %zu: expected the next axis of '%s' (X, Y, Z), "
                                      "found %c again",
                                      i + 3, gelos_span_show(n, shown, sizeof shown), axis);
            }
            fresh = !same || (sp && *sp >= 0);
        }
        if (fresh) {
            if ((st = column_asset(r, i, &asset_cap, kind)) != GELOS_OK)
                return st;
            cur = &m->assets[m->n_assets - 1];
        }
        m->columns[i].asset = m->n_assets - 1;
        m->columns[i].quantity = quant;
        m->columns[i].axis = axis;
        if (slot >= 0)
            *slot_ptr(cur, slot) = (long)i;
        cur->n_columns++;
        m->n_columns = i + 1;
    }
    m->n_columns = ncols;
    return GELOS_OK;
}

/* ---- format 1.2x --------------------------------------------------------- */

static gelos_status parse_rate(rd *r, gelos_span v, unsigned long col, double *out)
{
    double x;
    if (gelos_span_to_double(v, &x) || !(x >= RATE_MIN) || x > RATE_MAX)
        return bad_number(r, "a frame rate in frames per second (0.001 <= rate <= 1000000)", v,
                          col);
    *out = x;
    return GELOS_OK;
}

static gelos_status parse_count(rd *r, gelos_span v, unsigned long col, long *out)
{
    if (gelos_span_to_long(v, out, 0, 2147483647L))
        return bad_number(r, "a frame count or number (0 .. 2147483647)", v, col);
    return GELOS_OK;
}

/* "2023-11-28 10.27.58.765 DU." -> "2023-11-28T10:27:58.765". Motive
 * writes the time with dots and the Windows locale's AM/PM designator:
 * PM, 下午 (Chinese), 오후 (Korean), 午後 (Japanese), DU. (Hungarian
 * délután); AM, 上午, 오전, 午前, DE. Without a designator the clock is
 * taken as 24 h. Returns 0, or -1 when the text is not of that form. */
static int capture_start_iso(gelos_span s, char out[32])
{
    static const char *pm[] = {"PM",
                               "P.M.",
                               "\xE4\xB8\x8B\xE5\x8D\x88",
                               "\xEC\x98\xA4\xED\x9B\x84",
                               "\xE5\x8D\x88\xE5\xBE\x8C",
                               "DU."};
    static const char *am[] = {"AM",
                               "A.M.",
                               "\xE4\xB8\x8A\xE5\x8D\x88",
                               "\xEC\x98\xA4\xEC\xA0\x84",
                               "\xE5\x8D\x88\xE5\x89\x8D",
                               "DE."};
    gelos_cursor c;
    gelos_span f[6], ms = gelos_span_make("", 0), des;
    long v[6];
    static const long lo[6] = {1900, 1, 1, 0, 0, 0}, hi[6] = {2999, 12, 31, 23, 59, 60};
    static const char seps[6] = {'-', '-', ' ', '.', '.', '.'};
    int half = 0;

    gelos_cursor_init(&c, s.p, s.n);
    for (int i = 0; i < 6; i++) {
        const char *st = c.p;
        while (c.p < c.end && *c.p >= '0' && *c.p <= '9')
            c.p++;
        f[i] = gelos_span_make(st, (size_t)(c.p - st));
        if (gelos_span_to_long(f[i], &v[i], lo[i], hi[i]))
            return -1;
        if (i < 5 && gelos_cursor_char(&c, seps[i]))
            return -1;
    }
    if (gelos_cursor_char(&c, '.') == 0) {
        const char *st = c.p;
        while (c.p < c.end && *c.p >= '0' && *c.p <= '9' && c.p - st < 6)
            c.p++;
        ms = gelos_span_make(st, (size_t)(c.p - st));
    }
    gelos_cursor_skip_blanks(&c);
    des = gelos_span_trim(gelos_cursor_rest(&c));
    for (int i = 0; i < 6 && des.n; i++) {
        if (gelos_span_ieq(des, pm[i]))
            half = 2;
        else if (gelos_span_ieq(des, am[i]))
            half = 1;
    }
    if (des.n && !half)
        return -1;
    if (half && (v[3] < 1 || v[3] > 12))
        return -1;
    if (half == 2 && v[3] < 12)
        v[3] += 12;
    else if (half == 1 && v[3] == 12)
        v[3] = 0;
    snprintf(out, 32, "%04ld-%02ld-%02ldT%02ld:%02ld:%02ld%s%.*s", v[0], v[1], v[2], v[3], v[4],
             v[5], ms.n ? "." : "", (int)ms.n, ms.n ? ms.p : "");
    return 0;
}

/* Rotation Type: Quaternion or an Euler order. */
static gelos_status kv_rotation(rd *r, gelos_span val, unsigned long vcol)
{
    static const char *names[] = {"Quaternion", "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};
    char shown[SHOW_MAX];
    for (int i = 0; i < 7; i++)
        if (gelos_span_ieq(val, names[i])) {
            r->m->rotation = (gelos_motive_rotation)i;
            return GELOS_OK;
        }
    return gelos_diag_set(r->d, GELOS_ERR_UNSUPPORTED, r->name, r->line_no, vcol, -1,
                          "expected a Rotation Type (Quaternion, XYZ, XZY, "
                          "YXZ, YZX, ZXY, ZYX), found \"%s\"",
                          gelos_span_show(val, shown, sizeof shown));
}

/* Length Units: millimetres per unit. */
static gelos_status kv_units(rd *r, gelos_span val, unsigned long vcol)
{
    char shown[SHOW_MAX];
    if (gelos_span_ieq(val, "Meters") || gelos_span_ieq(val, "Metres"))
        r->m->unit_mm = 1000.0;
    else if (gelos_span_ieq(val, "Centimeters") || gelos_span_ieq(val, "Centimetres"))
        r->m->unit_mm = 10.0;
    else if (gelos_span_ieq(val, "Millimeters") || gelos_span_ieq(val, "Millimetres"))
        r->m->unit_mm = 1.0;
    else
        return gelos_diag_set(r->d, GELOS_ERR_UNSUPPORTED, r->name, r->line_no, vcol, -1,
                              "expected Length Units Meters, Centimeters or "
                              "Millimeters, found \"%s\"",
                              gelos_span_show(val, shown, sizeof shown));
    return GELOS_OK;
}

/* The field a numeric key names: a frame rate (*rate) or a frame count
 * or number (*count); 0 for another key. */
static int kv_number_field(gelos_motive *m, gelos_span key, double **rate, long **count)
{
    static const char *const keys[5] = {"Capture Frame Rate", "Export Frame Rate",
                                        "Capture Start Frame", "Total Frames in Take",
                                        "Total Exported Frames"};
    double *rates[2] = {&m->capture_rate, &m->export_rate};
    long *counts[3] = {&m->capture_start_frame, &m->total_frames, &m->total_exported};
    for (int i = 0; i < 5; i++)
        if (gelos_span_ieq(key, keys[i])) {
            *rate = i < 2 ? rates[i] : NULL;
            *count = i < 2 ? NULL : counts[i - 2];
            return 1;
        }
    return 0;
}

/* One key/value pair of the first line, the keys gelos reads settled
 * (the value at column vcol). */
static gelos_status kv_value(rd *r, gelos_span key, gelos_span val, int vq, unsigned long vcol)
{
    gelos_motive *m = r->m;
    double *rate;
    long *count;
    if (gelos_span_ieq(key, "Format Version")) {
        if (gelos_span_to_double(val, &m->format_version))
            return bad_number(r, "a format version such as 1.23", val, vcol);
        if (m->format_version < 1.2 - 1e-9 || m->format_version > 1.25 + 1e-9)
            gelos_diag_warn(r->d,
                            "%s:1: format version %g is outside 1.2-1.25, which "
                            "gelos knows; reading it as 1.2x",
                            r->name, m->format_version);
    } else if (gelos_span_ieq(key, "Take Name")) {
        char *tn = cell_dup(val, vq);
        if (!tn)
            return nomem(r);
        gelos_free(m->take_name);
        m->take_name = tn;
    } else if (kv_number_field(m, key, &rate, &count)) {
        return rate ? parse_rate(r, val, vcol, rate) : parse_count(r, val, vcol, count);
    } else if (gelos_span_ieq(key, "Rotation Type")) {
        return kv_rotation(r, val, vcol);
    } else if (gelos_span_ieq(key, "Length Units")) {
        return kv_units(r, val, vcol);
    } else if (gelos_span_ieq(key, "Capture Start Time")) {
        if (capture_start_iso(val, m->capture_start_iso)) {
            m->capture_start_iso[0] = '\0';
            gelos_diag_warn(r->d,
                            "%s:1:%lu: Capture Start Time not understood; kept as "
                            "text only",
                            r->name, vcol);
        }
    } else if (gelos_span_ieq(key, "Coordinate Space")) {
        if (gelos_span_ieq(val, "Local"))
            m->local = 1;
        else if (!gelos_span_ieq(val, "Global"))
            gelos_diag_warn(r->d, "%s:1:%lu: unknown Coordinate Space; taken as Global", r->name,
                            vcol);
    }
    return GELOS_OK;
}

static gelos_status parse_kv_header(rd *r)
{
    gelos_motive *m = r->m;
    gelos_cursor c;
    gelos_span key, val;
    int more = 1, kq, vq;
    gelos_status st;

    gelos_cursor_init(&c, r->line, r->len);
    gelos_cursor_skip_bom(&c);
    while (more) {
        const char *kp, *vp;
        unsigned long vcol;
        kp = c.p;
        if (gelos_cursor_csv_cell(&c, &key, ',', &kq, &more))
            return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line_no,
                                  (unsigned long)(c.p - r->line) + 1, -1,
                                  "a quoted cell is not closed properly");
        key = gelos_span_trim(key);
        val = gelos_span_make("", 0);
        vq = 0;
        vp = c.p;
        if (more && gelos_cursor_csv_cell(&c, &val, ',', &vq, &more))
            return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line_no,
                                  (unsigned long)(c.p - r->line) + 1, -1,
                                  "a quoted cell is not closed properly");
        val = gelos_span_trim(val);
        vcol = (unsigned long)(vp - r->line) + 1;
        (void)kp;
        if (key.n == 0) {
            if (val.n)
                gelos_diag_warn(r->d, "%s:%lu:%lu: a header value without a key is ignored",
                                r->name, r->line_no, vcol);
            continue;
        }
        if (header_add(m, key, kq, val, vq))
            return nomem(r);
        if ((st = kv_value(r, key, val, vq, vcol)) != GELOS_OK)
            return st;
    }
    if (m->local)
        gelos_diag_warn(r->d,
                        "%s: Coordinate Space is Local: positions are relative to each "
                        "asset's parent, not the lab",
                        r->name);
    return GELOS_OK;
}

static int is_blank_line(const char *p, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (p[i] != ' ' && p[i] != '\t' && p[i] != '\r')
            return 0;
    return 1;
}

static gelos_status keep_row(rd *r, int k)
{
    hdrrow *h = &r->rows[k];
    if (h->text) {
        gelos_diag_warn(r->d,
                        "%s:%lu: a second description row of the same kind replaces "
                        "the one on line %lu",
                        r->name, r->line_no, h->line_no);
        gelos_free(h->text);
        h->text = NULL;
    }
    /* not strndup: a NUL inside the line is kept */
    h->text = gelos_malloc(r->len + 1);
    if (!h->text)
        return nomem(r);
    if (r->len)
        memcpy(h->text, r->line, r->len);
    h->text[r->len] = '\0';
    h->line_no = r->line_no;
    {
        /* A NUL inside a description row cuts every name after it in
         * whatever reads it as a C string: the markers would be lost. */
        const char *z = memchr(h->text, '\0', r->len);
        if (z)
            return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line_no,
                                  (unsigned long)(z - h->text) + 1, -1,
                                  "expected text in this description row, found a NUL byte "
                                  "(the export is damaged)");
    }
    return split_line(r, h->text, r->len, &h->cells);
}

/* Description rows up to and including "Frame,Time". */
static gelos_status read_description(rd *r)
{
    gelos_status st;
    for (;;) {
        int got = next_line(r), q0, q1;
        gelos_span c0, c1;
        if (got < 0)
            return r->line_st;
        if (got == 0)
            return gelos_diag_set(r->d, GELOS_ERR_TRUNCATED, r->name, r->line_no + 1, 1, -1,
                                  "the file ends before the \"Frame,Time\" row that "
                                  "starts the data");
        if (is_blank_line(r->line, r->len))
            continue;
        if ((st = split_line(r, r->line, r->len, &r->cells)))
            return st;
        c0 = gelos_span_trim(r->cells.v[0]);
        q0 = r->cells.quoted[0];
        c1 = r->cells.n > 1 ? gelos_span_trim(r->cells.v[1]) : gelos_span_make("", 0);
        q1 = r->cells.n > 1 ? r->cells.quoted[1] : 0;
        (void)q0;
        (void)q1;
        if (gelos_span_ieq(c0, "Frame")) {
            return keep_row(r, ROW_AXIS);
        } else if (c0.n == 0) {
            int k = gelos_span_ieq(c1, "Type")     ? ROW_TYPE
                    : gelos_span_ieq(c1, "Name")   ? ROW_NAME
                    : gelos_span_ieq(c1, "ID")     ? ROW_ID
                    : gelos_span_ieq(c1, "Parent") ? ROW_PARENT
                    : c1.n == 0                    ? ROW_QUANTITY
                                                   : -1;
            if (k < 0) {
                char shown[SHOW_MAX];
                gelos_diag_warn(r->d, "%s:%lu: unknown description row \"%s\" ignored", r->name,
                                r->line_no, gelos_span_show(c1, shown, sizeof shown));
                continue;
            }
            if ((st = keep_row(r, k)))
                return st;
        } else {
            char shown[SHOW_MAX];
            return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line_no, 1, -1,
                                  "expected a column description row (\",Type\", \",Name\", "
                                  "\",ID\", \",Parent\", \",,Rotation...\") or the "
                                  "\"Frame,Time\" row, found \"%s\"",
                                  gelos_span_show(c0, shown, sizeof shown));
        }
    }
}

static void note_jump(rd *r, long from, long to)
{
    if (!r->n_jumps) {
        r->jump_line = r->line_no;
        r->jump_from = from;
        r->jump_to = to;
    }
    r->n_jumps++;
    r->jump_missing += (double)to - (double)from - 1.0;
}

static void warn_jumps(rd *r)
{
    if (r->n_jumps)
        gelos_diag_warn(r->d,
                        "%s:%lu: frame numbers jump from %ld to %ld (%zu jump%s, %.0f frame "
                        "numbers absent); the absent frames are left missing",
                        r->name, r->jump_line, r->jump_from, r->jump_to, r->n_jumps,
                        r->n_jumps == 1 ? "" : "s", r->jump_missing);
}

/* 1 when the input's last byte is a line end: a row cut by the end of the
 * file has none after it. */
static int ends_in_newline(rd *r)
{
    uint64_t n = gelos_src_size(r->src), at = gelos_src_tell(r->src);
    unsigned char b = 0;
    int ok;
    if (n == 0)
        return 1;
    ok = gelos_src_seek(r->src, n - 1) == GELOS_OK && gelos_src_read(r->src, &b, 1) == 1;
    gelos_src_seek(r->src, at);
    return ok && (b == '\n' || b == '\r');
}

/* After a bad data row: 1 when nothing but blank lines follows it. */
static int rest_is_blank(rd *r)
{
    int got;
    while ((got = next_line(r)) > 0)
        if (!is_blank_line(r->line, r->len))
            return 0;
    return got == 0;
}

/* ---- data rows ------------------------------------------------------------
 *
 * The rows after "Frame,Time" are most of the file and all of its reading
 * time. They are read in blocks of whole lines (ROWS_BLOCK bytes from a
 * file or a path, into one buffer that stays in the cache: a third of the
 * kernel's time of reading the file whole into fresh memory; a memory
 * source in one block, in place), and a block of at least
 * two ROWS_PART_MIN is cut at line ends into parts that threads read at
 * once, each into rows of its own (the first part straight into the
 * take's), joined in file order afterwards. Only what a row needs of the
 * rows before it -- that its frame number increases, whether it jumps --
 * is settled at the joins; counts add up; the first failure in file order
 * is the one reported, with the line it would have had read alone.
 *
 * On a CPU with AVX-512 (gelos_csv_wide_available), a line's Frame and
 * Time are read as below and its value cells four at a time by
 * gelos_csv_cells_wide (csv_wide.h); a line it does not take goes the
 * way below, which every other CPU takes for every line.
 *
 * A line is split at its commas by a scan of 64 bytes at a time (SSE2, or
 * eight bytes at a time elsewhere) for ',' and '\n', and each cell read by
 * gelos_decimal_back16 from the 16 bytes that end at its separator (x86-64;
 * gelos_decimal_short elsewhere), else by gelos_decimal_to_double. The
 * rows' arrays are mapped in one call when reserved (io_prefault). Anything
 * this fast path does not take as it
 * is -- quotes, blanks around a number, "nan", a missing or extra cell, a
 * bad number, a frame number that does not increase -- sends the whole line
 * to row_slow, the reader's original cell-by-cell code, which reads it or
 * says what is wrong exactly as before. */

#define ROWS_BLOCK ((size_t)256 << 10)
#define ROWS_BLOCK_THREAD ((size_t)1 << 20)
#define ROWS_PART_MIN ((size_t)256 << 10)
#define ROWS_THREADS_MAX 8
#define ROWS_FRONT 16
#define ROWS_PAD 64

typedef struct rowctx {
    const gelos_motive *m;
    const char *name;
    const double *scale; /* [n_columns]: unit_mm for lengths, else 1 */
    double rate;         /* frame rate the Time column is checked against, 0: none */
    size_t want;         /* cells per row: Frame, Time and the columns */
    int wide;            /* the value cells by gelos_csv_cells_wide */
    const size_t *tri;   /* [n_tri][3]: the position columns of the assets that have them */
    size_t n_tri;
    /* with `wide`: the position columns as bits, and the asset (of tri) of each */
    const uint64_t *posmask; /* [n_words], or NULL: count through tri */
    const size_t *owner;     /* [n_columns] */
    size_t n_words;
} rowctx;

/* One part of a block and what reading it gave. Line numbers are counted
 * from the part's start (1 = its first line). */
typedef struct rowpart {
    const rowctx *cx;
    const char *p, *end, *lim; /* whole lines [p, end); bytes up to lim may be read */
    const char *lo;            /* ... and from lo on */
    long *frame;
    double *time, *data;
    size_t n, cap;       /* rows held, room */
    unsigned long lines; /* lines read, a failing one included */
    size_t n_empty;
    size_t n_jumps;
    unsigned long jump_line;
    long jump_from, jump_to;
    double jump_missing;
    size_t time_mismatch;
    unsigned long time_first_line;
    int have_first; /* the first row's frame number was read */
    long first_frame;
    unsigned long first_line;
    /* [cx->n_tri] rows with a complete position, per asset (with posmask:
     * less those without, modulo 2^64, to add rows_counted to), then
     * [cx->n_tri] stamps and [cx->n_words] bits of a row, for posmask */
    size_t *present;
    size_t rows_counted;
    gelos_status st; /* the part stopped at this failure */
    int row_short;
    const char *bad_end; /* just after the failing line */
    gelos_diag diag;
} rowpart;

/* The size_t's of a part's rowpart.present. */
static size_t present_size(const rowctx *cx)
{
    return 2 * cx->n_tri + cx->n_words + 1;
}

static void part_jump(rowpart *pt, unsigned long line, long from, long to)
{
    if (!pt->n_jumps) {
        pt->jump_line = line;
        pt->jump_from = from;
        pt->jump_to = to;
    }
    pt->n_jumps++;
    pt->jump_missing += (double)to - (double)from - 1.0;
}

static void part_time(const rowctx *cx, rowpart *pt, long frame, double time, unsigned long line)
{
    /* The Time column is rounded (to 1 ms by NMotive): only a consistency
     * check against frame / rate. */
    if (cx->rate > 0) {
        double expect = (double)frame / cx->rate;
        if (fabs(time - expect) > 0.0011 + 1e-6 * fabs(expect)) {
            if (!pt->time_mismatch)
                pt->time_first_line = line;
            pt->time_mismatch++;
        }
    }
}

/* A row read (its values in place, room for it made): its frame number
 * and time kept, its jump and time checked, its empty cells counted, and
 * the assets whose position it holds (while the row is in the cache). */
static inline void part_append(const rowctx *cx, rowpart *pt, long frame, double time,
                               unsigned long line_no, size_t n_empty)
{
    const double *row = pt->data + pt->n * cx->m->n_columns;
    if (cx->posmask) {
        /* the row's missing positions are few: find them among its NaN
         * bits, each asset counted once (its stamp this row's) */
        size_t *stamp = pt->present + cx->n_tri, tag = pt->n + 1;
        uint64_t *bits = (uint64_t *)(void *)(stamp + cx->n_tri);
        gelos_csv_nan_bits(row, cx->m->n_columns, bits);
        for (size_t w = 0; w < cx->n_words; w++) {
            for (uint64_t x = bits[w] & cx->posmask[w]; x; x &= x - 1u) {
                size_t b = cx->owner[64 * w + (size_t)__builtin_ctzll(x)];
                if (stamp[b] != tag) {
                    stamp[b] = tag;
                    pt->present[b]--;
                }
            }
        }
        pt->rows_counted++;
    } else {
        for (size_t b = 0; b < cx->n_tri; b++) {
            const size_t *c = cx->tri + 3 * b;
            pt->present[b] += !isnan(row[c[0]]) & !isnan(row[c[1]]) & !isnan(row[c[2]]);
        }
    }
    if (pt->n && frame > pt->frame[pt->n - 1] + 1)
        part_jump(pt, line_no, pt->frame[pt->n - 1], frame);
    part_time(cx, pt, frame, time, line_no);
    pt->frame[pt->n] = frame;
    pt->time[pt->n] = time;
    pt->n++;
    pt->n_empty += n_empty;
}

static gelos_status part_nomem(const rowctx *cx, rowpart *pt, unsigned long line, gelos_status st)
{
    if (st == GELOS_ERR_OVERFLOW)
        return gelos_diag_set(&pt->diag, st, cx->name, line, 0, -1, "too many rows");
    return gelos_diag_set(&pt->diag, GELOS_ERR_NOMEM, cx->name, line, 0, -1, "out of memory");
}

static gelos_status part_bad_number(const rowctx *cx, rowpart *pt, unsigned long line,
                                    const char *what, gelos_span cell, unsigned long col)
{
    char shown[SHOW_MAX];
    return gelos_diag_set(&pt->diag, GELOS_ERR_FORMAT, cx->name, line, col, -1,
                          "expected %s, found \"%s\"", what,
                          gelos_span_show(cell, shown, sizeof shown));
}

/* One line, cell by cell, as the reader always read it: a blank line is
 * skipped, a row appended, or the failure set in pt->diag and returned.
 * Nothing of a failing row is kept. */
static gelos_status row_slow(const rowctx *cx, rowpart *pt, const char *line, size_t len,
                             unsigned long line_no)
{
    const gelos_motive *m = cx->m;
    gelos_cursor c;
    gelos_span cell;
    int more = 1, q;
    size_t i = 0, want = cx->want, n_empty = 0;
    long frame = 0;
    double time = 0, *vals = NULL;
    gelos_status st;
#define COL(p_) ((unsigned long)((p_)-line) + 1 - (q ? 1u : 0u))

    pt->row_short = 0;
    if (is_blank_line(line, len))
        return GELOS_OK;
    if ((st = grow_rows(&pt->frame, &pt->time, &pt->data, &pt->cap, pt->n + 1, m->n_columns)))
        return part_nomem(cx, pt, line_no, st);
    gelos_cursor_init(&c, line, len);
    while (more) {
        if (gelos_cursor_csv_cell(&c, &cell, ',', &q, &more))
            return gelos_diag_set(&pt->diag, GELOS_ERR_FORMAT, cx->name, line_no,
                                  (unsigned long)(c.p - line) + 1, -1,
                                  "a quoted cell is not closed properly");
        cell = gelos_span_trim(cell);
        if (i == 0) {
            if (gelos_span_to_long(cell, &frame, -2147483647L, 2147483647L))
                return part_bad_number(cx, pt, line_no,
                                       "a frame number in column 'Frame' (column 1)", cell,
                                       COL(cell.p ? cell.p : line));
            if (!pt->n && !pt->have_first) {
                pt->have_first = 1;
                pt->first_frame = frame;
                pt->first_line = line_no;
            }
            if (pt->n && frame <= pt->frame[pt->n - 1])
                return gelos_diag_set(&pt->diag, GELOS_ERR_FORMAT, cx->name, line_no, 1, -1,
                                      "frame number %ld does not follow %ld: frame numbers "
                                      "must increase",
                                      frame, pt->frame[pt->n - 1]);
        } else if (i == 1) {
            if (gelos_span_to_double(cell, &time))
                return part_bad_number(cx, pt, line_no,
                                       "a time in seconds in column 'Time' (column 2)", cell,
                                       COL(cell.p ? cell.p : line));
            vals = pt->data + pt->n * m->n_columns;
            for (size_t k = 0; k < m->n_columns; k++)
                vals[k] = NAN;
        } else if (i < want) {
            size_t k = i - 2;
            double x;
            if (cell.n == 0) {
                n_empty++;
            } else if (gelos_span_ieq(cell, "nan")) {
                /* missing, as some converters write it */
            } else if (gelos_span_to_double(cell, &x)) {
                char label[300], what[400];
                column_label(m, k, label, sizeof label);
                snprintf(what, sizeof what, "a number in column '%s' (column %zu)", label, i + 1);
                return part_bad_number(cx, pt, line_no, what, cell, COL(cell.p));
            } else {
                vals[k] = x * cx->scale[k];
            }
        } else if (cell.n) {
            char shown[SHOW_MAX];
            return gelos_diag_set(&pt->diag, GELOS_ERR_FORMAT, cx->name, line_no, COL(cell.p), -1,
                                  "the header describes %zu columns, but column %zu holds "
                                  "\"%s\"",
                                  want, i + 1, gelos_span_show(cell, shown, sizeof shown));
        }
        i++;
    }
#undef COL
    pt->row_short = i < want;
    if (i < want)
        return gelos_diag_set(&pt->diag, GELOS_ERR_FORMAT, cx->name, line_no, len + 1, -1,
                              "expected %zu cells (Frame, Time and the %zu columns of the "
                              "header), found %zu",
                              want, m->n_columns, i);
    part_append(cx, pt, frame, time, line_no, n_empty);
    return GELOS_OK;
}

/* x86-64 machines with AVX2 get a clone of the row loop (part_run, every
 * step of a row inlined into it) in VEX encoding
 * (three-operand SSE, no register copies), the rest the SSE2 one; the
 * values are the same bits (integer steps and one IEEE division each). */
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(GELOS_NO_CLONES)
#define ROWS_CLONES __attribute__((target_clones("avx2", "default")))
#define ROWS_INLINE static inline __attribute__((always_inline))
#else
#define ROWS_CLONES
#define ROWS_INLINE static inline
#endif

/* ---- the separator scan ---- */

typedef struct sepscan {
    const char *base; /* the 64 bytes `mask` describes start here */
    uint64_t mask;    /* bit i: base[i] is ',' or '\n' (and before end) */
    const char *end, *lim;
} sepscan;

static uint64_t sep_bits64(const char *p)
{
#if defined(__SSE2__)
    const __m128i comma = _mm_set1_epi8(','), nl = _mm_set1_epi8('\n');
    uint64_t m = 0;
    for (int j = 0; j < 4; j++) {
        __m128i v = _mm_loadu_si128((const __m128i *)(const void *)(p + 16 * j));
        __m128i e = _mm_or_si128(_mm_cmpeq_epi8(v, comma), _mm_cmpeq_epi8(v, nl));
        m |= (uint64_t)(unsigned)_mm_movemask_epi8(e) << (16 * j);
    }
    return m;
#else
    uint64_t m = 0;
    for (int j = 0; j < 64; j++)
        m |= (uint64_t)(p[j] == ',' || p[j] == '\n') << j;
    return m;
#endif
}

static uint64_t sep_mask(const char *p, const char *end, const char *lim)
{
    uint64_t m;
    if (lim - p >= 64) {
        m = sep_bits64(p);
    } else {
        char tmp[64];
        memset(tmp, 0, sizeof tmp);
        memcpy(tmp, p, (size_t)(lim - p));
        m = sep_bits64(tmp);
    }
    if (end - p < 64)
        m &= ((uint64_t)1 << (end - p)) - 1u;
    return m;
}

static void sep_start(sepscan *sc, const char *p, const char *end, const char *lim)
{
    sc->base = p;
    sc->end = end;
    sc->lim = lim;
    sc->mask = p < end ? sep_mask(p, end, lim) : 0;
}

/* The next ',' or '\n', or end. */
ROWS_INLINE const char *sep_next(sepscan *sc)
{
    int i;
    while (!sc->mask) {
        if (sc->end - sc->base <= 64)
            return sc->end;
        sc->base += 64;
        sc->mask = sep_mask(sc->base, sc->end, sc->lim);
    }
#if defined(__GNUC__)
    i = __builtin_ctzll(sc->mask);
#else
    for (i = 0; !((sc->mask >> i) & 1u); i++)
        ;
#endif
    sc->mask &= sc->mask - 1u;
    return sc->base + i;
}

/* A frame number as the slow path reads it, when it is plain: optional
 * sign, 1 to 10 digits, within +-2147483647. */
static inline int fast_frame(const char *s, size_t n, long *out)
{
    size_t i = 0;
    int neg = 0;
    long v = 0;
    if (n && (s[0] == '-' || s[0] == '+')) {
        neg = s[0] == '-';
        i = 1;
    }
    if (i == n || n - i > 10)
        return -1;
    for (; i < n; i++) {
        if (s[i] < '0' || s[i] > '9')
            return -1;
        v = v * 10 + (s[i] - '0');
    }
    if (v > 2147483647L)
        return -1;
    *out = neg ? -v : v;
    return 0;
}

/* A number cell [cs, ce) (not empty) the fast way: the 16 bytes ending at
 * ce when they may be read (from lo on), else or when of another shape
 * gelos_decimal_to_double (bytes up to lim may be read). */
ROWS_INLINE int cell_number(const char *cs, const char *ce, const char *lo, const char *lim,
                            double *x)
{
#if defined(GELOS_DECIMAL_BACK16)
    if ((size_t)(ce - cs) <= 16 && ce - lo >= 16 && gelos_decimal_back16(cs, ce, x) == 0)
        return 0;
#else
    (void)lo;
    if (gelos_decimal_short(cs, ce, lim, x) == 0)
        return 0;
#endif
    return gelos_decimal_to_double(cs, (size_t)(ce - cs), (size_t)(lim - cs), x);
}

/* One value cell: empty (a dropout), a number, or "nan". 0, or -1 for the
 * slow path. */
ROWS_INLINE int value_cell(const char *cs, const char *ce, const char *lo, const char *lim,
                           double scale, double *val, size_t *n_empty)
{
    double x;
    if (ce == cs) {
        *val = NAN;
        (*n_empty)++;
    } else if (cell_number(cs, ce, lo, lim, &x) == 0) {
        *val = x * scale;
    } else if (ce - cs == 3 && (cs[0] | 0x20) == 'n' && (cs[1] | 0x20) == 'a' &&
               (cs[2] | 0x20) == 'n') {
        *val = NAN;
    } else {
        return -1;
    }
    return 0;
}

/* The end of a row's last cell at separator s: the line's end, a '\r'
 * before it dropped; NULL when s is a comma (more cells than the header). */
static inline const char *last_cell_end(const char *cs, const char *s, const char *end)
{
    if (s != end && *s != '\n')
        return NULL;
    return s > cs && s[-1] == '\r' ? s - 1 : s;
}

/* A fast row's frame number: the part's first one kept; -1 when it does
 * not follow the row before (the slow path then says so). */
ROWS_INLINE int part_frame(rowpart *pt, long frame, unsigned long line_no)
{
    if (!pt->n && !pt->have_first) {
        pt->have_first = 1;
        pt->first_frame = frame;
        pt->first_line = line_no;
    }
    return pt->n && frame <= pt->frame[pt->n - 1] ? -1 : 0;
}

/* One line the fast way: exactly Frame, Time and the columns, each cell
 * plain; on success *pp moves past it. -1: not taken as it is (the scan
 * is then out of step; the caller restarts it). */
ROWS_INLINE int row_fast(const rowctx *cx, rowpart *pt, sepscan *sc, const char **pp,
                         unsigned long line_no)
{
    const char *cs = *pp, *end = sc->end, *lim = sc->lim, *lo = pt->lo, *s, *ce;
    const double *scale = cx->scale;
    size_t k, n_empty = 0, nc = cx->m->n_columns;
    long frame = 0;
    double time = 0, *vals;

    if (pt->n == pt->cap && grow_rows(&pt->frame, &pt->time, &pt->data, &pt->cap, pt->n + 1, nc))
        return -1;
    vals = pt->data + pt->n * nc;
    s = sep_next(sc);
    if (s == end || *s != ',' || fast_frame(cs, (size_t)(s - cs), &frame))
        return -1;
    if (part_frame(pt, frame, line_no))
        return -1;
    cs = s + 1;
    s = sep_next(sc);
    ce = nc ? (s != end && *s == ',' ? s : NULL) : last_cell_end(cs, s, end);
    if (!ce || ce == cs || cell_number(cs, ce, lo, lim, &time))
        return -1;
    for (k = 0; k + 1 < nc; k++) {
        cs = s + 1;
        s = sep_next(sc);
        if (s == end || *s != ',' || value_cell(cs, s, lo, lim, scale[k], &vals[k], &n_empty))
            return -1;
    }
    if (nc) {
        cs = s + 1;
        s = sep_next(sc);
        if (!(ce = last_cell_end(cs, s, end)) ||
            value_cell(cs, ce, lo, lim, scale[k], &vals[k], &n_empty))
            return -1;
    }
    *pp = s < end ? s + 1 : end;
    part_append(cx, pt, frame, time, line_no, n_empty);
    return 0;
}

/* The end of the cell that starts at cs: its ',' (else -1), within `max`
 * bytes. */
ROWS_INLINE const char *comma_within(const char *cs, const char *end, size_t max)
{
    const char *s = cs, *stop = (size_t)(end - cs) > max ? cs + max : end;
    while (s < stop && *s != ',' && *s != '\n')
        s++;
    return s < stop && *s == ',' ? s : NULL;
}

/* One line the wide way: Frame and Time as row_fast reads them, the
 * value cells by gelos_csv_cells_wide (four or eight at a time); on success *pp
 * moves past the line. -1: not taken as it is. */
ROWS_INLINE int row_fast_wide(const rowctx *cx, rowpart *pt, const char **pp, unsigned long line_no)
{
    const char *cs = *pp, *end = pt->end, *s, *after;
    size_t nc = cx->m->n_columns, n_empty = 0;
    long frame = 0;
    double time = 0;

    if (pt->n == pt->cap && grow_rows(&pt->frame, &pt->time, &pt->data, &pt->cap, pt->n + 1, nc))
        return -1;
    if (!(s = comma_within(cs, end, 12)) || fast_frame(cs, (size_t)(s - cs), &frame))
        return -1;
    if (part_frame(pt, frame, line_no))
        return -1;
    cs = s + 1;
    if (!(s = comma_within(cs, end, 17)) || s == cs || cell_number(cs, s, pt->lo, pt->lim, &time) ||
        gelos_csv_cells_wide(s + 1, end, pt->lim, nc, cx->scale, pt->data + pt->n * nc, &n_empty,
                             &after))
        return -1;
    *pp = after;
    part_append(cx, pt, frame, time, line_no, n_empty);
    return 0;
}

/* Read every line of a part, stopping at the first failure. */
ROWS_CLONES static void part_run(const rowctx *cx, rowpart *pt)
{
    const char *p = pt->p, *end = pt->end;
    sepscan sc;
    sep_start(&sc, p, end, pt->lim);
    while (p < end) {
        const char *line = p;
        pt->lines++;
        if (cx->wide) {
            if (row_fast_wide(cx, pt, &p, pt->lines) == 0)
                continue;
            sep_start(&sc, line, end, pt->lim);
        }
        if (row_fast(cx, pt, &sc, &p, pt->lines) != 0) {
            const char *nl = memchr(line, '\n', (size_t)(end - line));
            size_t len = (size_t)((nl ? nl : end) - line);
            if (len && line[len - 1] == '\r')
                len--;
            p = nl ? nl + 1 : end;
            if ((pt->st = row_slow(cx, pt, line, len, pt->lines)) != GELOS_OK) {
                pt->bad_end = p;
                return;
            }
            sep_start(&sc, p, end, pt->lim);
        }
    }
}

static void *part_thread(void *arg)
{
    rowpart *pt = arg;
    part_run(pt->cx, pt);
    return NULL;
}

/* Threads for the rows: `want`, or with 0 one per CPU this process may
 * run on; at most ROWS_THREADS_MAX. */
static unsigned rows_threads(unsigned want)
{
    long n = want;
    if (n == 0) {
#if defined(__linux__)
        cpu_set_t set;
        n = sched_getaffinity(0, sizeof set, &set) == 0 ? CPU_COUNT(&set) : 1;
#else
        n = sysconf(_SC_NPROCESSORS_ONLN);
#endif
    }
    if (n < 1)
        n = 1;
    return n > ROWS_THREADS_MAX ? ROWS_THREADS_MAX : (unsigned)n;
}

/* The end of the `line`-th line (1-based) of [p, end), just after its '\n'. */
static const char *line_end_at(const char *p, const char *end, unsigned long line)
{
    while (p < end) {
        const char *nl = memchr(p, '\n', (size_t)(end - p));
        p = nl ? nl + 1 : end;
        if (--line == 0)
            break;
    }
    return p;
}

/* Frame-number jumps found in a part, counted into the reader's (the
 * first one kept for the warning). */
static void add_jumps(rd *r, unsigned long line, long from, long to, size_t n, double missing)
{
    if (!r->n_jumps) {
        r->jump_line = line;
        r->jump_from = from;
        r->jump_to = to;
    }
    r->n_jumps += n;
    r->jump_missing += missing;
}

/* A block of whole lines [b, be) at source offset `off`; bytes [lo, lim)
 * may be read. */
typedef struct rowblock {
    const char *b, *be, *lo, *lim;
    uint64_t off;
} rowblock;

/* Cut the block into np parts at line ends. */
static void parts_split(const rowctx *cx, const rowblock *bk, rowpart *pts, size_t np)
{
    size_t len = (size_t)(bk->be - bk->b);
    const char *at = bk->b;
    for (size_t k = 0; k < np; k++) {
        rowpart *pt = &pts[k];
        const char *e = bk->be;
        if (k + 1 < np) {
            const char *t = bk->b + len / np * (k + 1), *nl;
            if (t < at)
                t = at;
            nl = memchr(t, '\n', (size_t)(bk->be - t));
            e = nl ? nl + 1 : bk->be;
        }
        pt->cx = cx;
        pt->p = at;
        pt->end = e;
        pt->lo = bk->lo;
        pt->lim = bk->lim;
        gelos_diag_init(&pt->diag);
        at = e;
    }
}

/* Read the parts, the first on this thread into the take's rows. */
static void parts_run(rd *r, const rowctx *cx, rowpart *pts, size_t np)
{
    gelos_motive *m = r->m;
    pthread_t tid[ROWS_THREADS_MAX];
    int started[ROWS_THREADS_MAX] = {0};
    size_t k;
    pts[0].frame = m->frame;
    pts[0].time = m->time;
    pts[0].data = m->data;
    pts[0].n = m->n_frames;
    pts[0].cap = r->cap_rows;
    for (k = 1; k < np; k++)
        started[k] = pthread_create(&tid[k], NULL, part_thread, &pts[k]) == 0;
    part_run(cx, &pts[0]);
    for (k = 1; k < np; k++) {
        if (started[k])
            pthread_join(tid[k], NULL);
        else
            part_run(cx, &pts[k]);
    }
    m->frame = pts[0].frame;
    m->time = pts[0].time;
    m->data = pts[0].data;
    m->n_frames = pts[0].n;
    r->cap_rows = pts[0].cap;
}

/* Part pt, read after the rows before it (a later part: its rows are
 * appended), settled with them: what its first row needs of the row before
 * it, its counts, its failure. `base` is the line number before the part. */
static gelos_status join_part(rd *r, const rowblock *bk, const rowpart *pt, int later,
                              unsigned long base)
{
    gelos_motive *m = r->m;
    gelos_status st;
    if (later && pt->have_first && m->n_frames) {
        long prev = m->frame[m->n_frames - 1];
        if (pt->first_frame <= prev) {
            r->row_short = 0;
            r->bad_off = bk->off + (uint64_t)(line_end_at(pt->p, pt->end, pt->first_line) - bk->b);
            r->line_no = base + pt->first_line;
            return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, base + pt->first_line, 1, -1,
                                  "frame number %ld does not follow %ld: frame numbers "
                                  "must increase",
                                  pt->first_frame, prev);
        }
        if (pt->n && pt->first_frame > prev + 1)
            add_jumps(r, base + pt->first_line, prev, pt->first_frame, 1,
                      (double)pt->first_frame - (double)prev - 1.0);
    }
    if (later && pt->n) {
        size_t nc = m->n_columns;
        r->line_no = base + pt->lines;
        if ((st = rows_reserve(r, m->n_frames + pt->n)))
            return st;
        memcpy(m->frame + m->n_frames, pt->frame, pt->n * sizeof *m->frame);
        memcpy(m->time + m->n_frames, pt->time, pt->n * sizeof *m->time);
        if (nc)
            memcpy(m->data + m->n_frames * nc, pt->data, pt->n * nc * sizeof *m->data);
        m->n_frames += pt->n;
        for (size_t b = 0; b < r->n_tri; b++)
            r->present[b] += pt->present[b];
        r->rows_counted += pt->rows_counted;
    }
    if (!later)
        r->rows_counted += pt->rows_counted;
    m->n_empty += pt->n_empty;
    if (pt->n_jumps)
        add_jumps(r, base + pt->jump_line, pt->jump_from, pt->jump_to, pt->n_jumps,
                  pt->jump_missing);
    if (pt->time_mismatch) {
        if (!r->time_mismatch)
            r->time_first_line = base + pt->time_first_line;
        r->time_mismatch += pt->time_mismatch;
    }
    r->line_no = base + pt->lines;
    if (pt->st) {
        const gelos_diag *pd = &pt->diag;
        r->row_short = pt->row_short;
        r->bad_off = bk->off + (uint64_t)(pt->bad_end - bk->b);
        return gelos_diag_set(r->d, pd->status, r->name, pd->line ? base + pd->line : 0, pd->column,
                              pd->offset, "%s", pd->message);
    }
    return GELOS_OK;
}

/* Read the block into r->m, in parts on up to `threads` threads. On a
 * failure r->d says where (its line counted on from r->line_no),
 * r->bad_off is the source offset just after the failing line and
 * r->row_short whether it had too few cells. */
static gelos_status rows_block(rd *r, const rowctx *cx, const rowblock *bk, unsigned threads)
{
    size_t np = threads, k;
    rowpart *pts;
    unsigned long base = r->line_no;
    gelos_status st = GELOS_OK;

    if ((size_t)(bk->be - bk->b) / ROWS_PART_MIN < np)
        np = (size_t)(bk->be - bk->b) / ROWS_PART_MIN;
    if (np < 1)
        np = 1;
    pts = gelos_calloc(np, sizeof *pts);
    if (!pts)
        return nomem(r);
    for (k = 0; k < np; k++) {
        pts[k].present = k ? gelos_calloc(present_size(cx), sizeof(size_t)) : r->present;
        if (!pts[k].present) {
            while (--k > 0)
                gelos_free(pts[k].present);
            gelos_free(pts);
            return nomem(r);
        }
    }
    parts_split(cx, bk, pts, np);
    parts_run(r, cx, pts, np);
    for (k = 0; k < np && st == GELOS_OK; k++) {
        st = join_part(r, bk, &pts[k], k > 0, base);
        base += pts[k].lines;
    }
    for (k = 1; k < np; k++) {
        gelos_free(pts[k].frame);
        gelos_free(pts[k].time);
        gelos_free(pts[k].data);
        gelos_free(pts[k].present);
    }
    gelos_free(pts);
    return st;
}

/* The last '\n' of [p, p + n), or NULL. */
static const char *last_newline(const char *p, size_t n)
{
    while (n--)
        if (p[n] == '\n')
            return p + n;
    return NULL;
}

/* Room for as many rows as lines like the first of [b, b + n) fit in the
 * `rest` bytes of rows left. */
static gelos_status rows_estimate(rd *r, const char *b, size_t n, uint64_t rest)
{
    const char *nl = memchr(b, '\n', n);
    size_t first = nl ? (size_t)(nl - b) + 1 : n ? n : 1;
    if (first < r->m->n_columns + 4)
        first = r->m->n_columns + 4; /* the shortest row that reads */
    return rows_reserve(r, r->m->n_frames + (size_t)(rest / first) + 1);
}

/* The rows of a source in memory, read in place. */
static gelos_status rows_mem(rd *r, const rowctx *cx, unsigned threads)
{
    const char *mem = (const char *)gelos_src_data(r->src);
    uint64_t size = gelos_src_size(r->src), off = gelos_src_tell(r->src);
    rowblock bk;
    gelos_status st;
    if (size <= off)
        return GELOS_OK;
    if ((st = rows_estimate(r, mem + off, (size_t)(size - off), size - off)))
        return st;
    bk.b = mem + off;
    bk.be = bk.lim = mem + size;
    bk.lo = mem;
    bk.off = off;
    return rows_block(r, cx, &bk, threads);
}

/* The rows of a stream, read in blocks of whole lines into one buffer
 * (ROWS_BLOCK, or ROWS_BLOCK_THREAD per thread) that stays in the cache;
 * ROWS_FRONT bytes before it and ROWS_PAD after it may be read. */
static gelos_status rows_stream(rd *r, const rowctx *cx, unsigned threads)
{
    uint64_t size = gelos_src_size(r->src), buf_off = gelos_src_tell(r->src);
    size_t cap = threads > 1 ? threads * ROWS_BLOCK_THREAD : ROWS_BLOCK, have = 0;
    char *alloc, *buf;
    rowblock bk;
    gelos_status st = GELOS_OK;

    if (size - buf_off < cap)
        cap = (size_t)(size - buf_off);
    alloc = gelos_calloc(ROWS_FRONT + cap + ROWS_PAD, 1);
    if (!alloc)
        return nomem(r);
    buf = alloc + ROWS_FRONT;
    for (;;) {
        size_t got = gelos_src_read(r->src, buf + have, cap - have);
        int eof;
        if (gelos_src_error(r->src)) {
            st = gelos_diag_set(r->d, GELOS_ERR_IO, r->name, r->line_no + 1, 0, -1, "read error");
            break;
        }
        have += got;
        eof = gelos_src_tell(r->src) >= size || got == 0;
        bk.be = buf + have;
        if (!eof) {
            const char *nl = last_newline(buf, have);
            if (!nl) {
                /* a line longer than the buffer */
                char *na;
                if (cap > SIZE_MAX / 4) {
                    st = gelos_diag_set(r->d, GELOS_ERR_OVERFLOW, r->name, r->line_no + 1, 0, -1,
                                        "line too long");
                    break;
                }
                na = gelos_reallocarray(alloc, ROWS_FRONT + cap * 2 + ROWS_PAD, 1);
                if (!na) {
                    st = nomem(r);
                    break;
                }
                alloc = na;
                buf = alloc + ROWS_FRONT;
                cap *= 2;
                continue;
            }
            bk.be = nl + 1;
        }
        memset(buf + have, 0, ROWS_PAD);
        if (!r->cap_rows && (st = rows_estimate(r, buf, have, size - buf_off)))
            break;
        bk.b = buf;
        bk.lo = alloc;
        bk.lim = buf + have + ROWS_PAD;
        bk.off = buf_off;
        st = rows_block(r, cx, &bk, threads);
        if (st || eof)
            break;
        have = (size_t)(buf + have - bk.be);
        buf_off += (uint64_t)(bk.be - buf);
        memmove(buf, bk.be, have);
    }
    gelos_free(alloc);
    return st;
}

/* After a failing row: when it is the last row, cut by the end of the file
 * (an export or a copy that stopped early), the complete rows before it are
 * the take, as for a C3D cut inside its data, with a warning. */
static gelos_status rows_cut_tail(rd *r, gelos_status st)
{
    unsigned long bad_line = r->line_no;
    char why[300];
    if (st != GELOS_ERR_FORMAT || !(r->row_short || !ends_in_newline(r)) ||
        gelos_src_seek(r->src, r->bad_off) != GELOS_OK || !rest_is_blank(r))
        return st;
    gelos_diag_format(r->d, why, sizeof why);
    if (r->d) {
        r->d->status = GELOS_OK;
        r->d->message[0] = '\0';
        r->d->path[0] = '\0';
        r->d->line = r->d->column = 0;
    }
    gelos_diag_warn(r->d,
                    "%s:%lu: the file ends inside a data row; the %zu complete "
                    "rows before it are read (%.120s)",
                    r->name, bad_line, r->m->n_frames, why);
    return GELOS_OK;
}

/* An estimate of the rows too generous: the room given back (shrinking
 * cannot fail in a way that loses rows: on failure the larger arrays stay). */
static void rows_shrink(rd *r)
{
    gelos_motive *m = r->m;
    size_t n = m->n_frames ? m->n_frames : 1, nc = m->n_columns;
    long *nf;
    double *nt, *nd;
    if (r->cap_rows <= m->n_frames + m->n_frames / 8 + 256)
        return;
    nf = gelos_reallocarray(m->frame, n, sizeof *nf);
    if (nf)
        m->frame = nf;
    nt = gelos_reallocarray(m->time, n, sizeof *nt);
    if (nt)
        m->time = nt;
    nd = gelos_reallocarray(m->data, n * (nc ? nc : 1), sizeof *nd);
    if (nd)
        m->data = nd;
}

/* Every data row, from the source's position to its end. */
/* With the wide rows: the position columns as bits, and the asset that
 * owns each (a column of two assets is counted for the first). */
static gelos_status rows_posmask(rd *r, rowctx *cx, const size_t *tri)
{
    size_t nc = r->m->n_columns, nw = (nc + 63) / 64;
    uint64_t *pm = gelos_calloc(nw + 1, sizeof *pm);
    size_t *owner = gelos_mallocarray(nc + 1, sizeof *owner);
    if (!pm || !owner) {
        gelos_free(pm);
        gelos_free(owner);
        return nomem(r);
    }
    for (size_t b = cx->n_tri; b-- > 0;) {
        for (int x = 0; x < 3; x++) {
            size_t c = tri[3 * b + (size_t)x];
            pm[c / 64] |= (uint64_t)1 << (c % 64);
            owner[c] = b;
        }
    }
    cx->posmask = pm;
    cx->owner = owner;
    cx->n_words = nw;
    return GELOS_OK;
}

/* The position columns of the assets that have them (cx->tri) and their
 * counts (r->present), for part_append to count rows with a position. */
static gelos_status rows_present_init(rd *r, rowctx *cx)
{
    const gelos_motive *m = r->m;
    size_t n = 0, *tri;
    cx->posmask = NULL;
    cx->owner = NULL;
    cx->n_words = 0;
    for (size_t a = 0; a < m->n_assets; a++)
        n += m->assets[a].pos[0] >= 0 && m->assets[a].pos[1] >= 0 && m->assets[a].pos[2] >= 0;
    tri = gelos_mallocarray(3 * n + 1, sizeof *tri);
    if (!tri)
        return nomem(r);
    n = 0;
    for (size_t a = 0; a < m->n_assets; a++) {
        const long *pos = m->assets[a].pos;
        if (pos[0] >= 0 && pos[1] >= 0 && pos[2] >= 0) {
            for (int x = 0; x < 3; x++)
                tri[3 * n + (size_t)x] = (size_t)pos[x];
            n++;
        }
    }
    cx->tri = tri;
    cx->n_tri = r->n_tri = n;
    r->rows_counted = 0;
    if ((cx->wide && n && rows_posmask(r, cx, tri) != GELOS_OK) ||
        !(r->present = gelos_calloc(present_size(cx), sizeof *r->present))) {
        gelos_free(tri);
        gelos_free((void *)cx->posmask);
        gelos_free((void *)cx->owner);
        cx->tri = NULL;
        cx->posmask = NULL;
        cx->owner = NULL;
        return nomem(r);
    }
    return GELOS_OK;
}

/* The counts into the assets (when the rows read), and released. */
static void rows_present_done(rd *r, rowctx *cx, gelos_status st)
{
    gelos_motive *m = r->m;
    size_t b = 0;
    for (size_t a = 0; st == GELOS_OK && a < m->n_assets; a++) {
        const long *pos = m->assets[a].pos;
        m->assets[a].n_present =
            pos[0] >= 0 && pos[1] >= 0 && pos[2] >= 0 ? r->present[b++] + r->rows_counted : 0;
    }
    r->counted = st == GELOS_OK;
    gelos_free((void *)cx->tri);
    gelos_free((void *)cx->posmask);
    gelos_free((void *)cx->owner);
    gelos_free(r->present);
    cx->tri = NULL;
    r->present = NULL;
}

static gelos_status read_rows(rd *r)
{
    gelos_motive *m = r->m;
    size_t nc = m->n_columns;
    unsigned threads = rows_threads(r->threads);
    double *scale;
    rowctx cx;
    gelos_status st;

    scale = gelos_mallocarray(nc ? nc : 1, sizeof *scale);
    if (!scale)
        return nomem(r);
    for (size_t k = 0; k < nc; k++) {
        gelos_motive_quantity qt = m->columns[k].quantity;
        scale[k] =
            qt == GELOS_MOTIVE_Q_POSITION || qt == GELOS_MOTIVE_Q_MEAN_ERROR ? m->unit_mm : 1.0;
    }
    cx.m = m;
    cx.name = r->name;
    cx.scale = scale;
    cx.rate = m->export_rate > 0 ? m->export_rate : m->capture_rate;
    cx.want = nc + 2;
    cx.wide = nc && !r->no_wide && gelos_csv_wide_available();
    if ((st = rows_present_init(r, &cx))) {
        gelos_free(scale);
        return st;
    }
    r->bad_off = 0;
    r->row_short = 0;
    st = gelos_src_data(r->src) ? rows_mem(r, &cx, threads) : rows_stream(r, &cx, threads);
    if (st != GELOS_OK)
        st = rows_cut_tail(r, st);
    if (st == GELOS_OK)
        rows_shrink(r);
    rows_present_done(r, &cx, st);
    gelos_free(scale);
    return st;
}

/* The description rows must describe columns gelos can read: a Type row
 * when there are data columns, and markers with X, Y, Z positions when the
 * Type row names markers. */
static gelos_status check_columns(rd *r)
{
    gelos_motive *m = r->m;
    size_t n_mk = 0, n_pos = 0;
    unsigned long line = r->rows[ROW_AXIS].line_no;
    if (m->n_columns && !r->rows[ROW_TYPE].text)
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name,
                              r->rows[ROW_NAME].text ? r->rows[ROW_NAME].line_no : line, 1, -1,
                              "expected a \",Type,...\" row naming what each of the %zu columns "
                              "holds (Marker, Rigid Body, ...), found none: no column can be "
                              "read as a marker",
                              m->n_columns);
    for (size_t a = 0; a < m->n_assets; a++) {
        const gelos_motive_asset *as = &m->assets[a];
        if (as->kind != GELOS_MOTIVE_MARKER && as->kind != GELOS_MOTIVE_RIGID_BODY_MARKER &&
            as->kind != GELOS_MOTIVE_BONE_MARKER)
            continue;
        n_mk++;
        n_pos += as->pos[0] >= 0 && as->pos[1] >= 0 && as->pos[2] >= 0;
    }
    if (n_mk && !n_pos)
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, line, 1, -1,
                              "the Type row names %zu marker column groups, but the axis row "
                              "gives none of them X, Y and Z positions: the take would hold no "
                              "marker",
                              n_mk);
    if (n_pos < n_mk)
        gelos_diag_warn(r->d,
                        "%s:%lu: %zu of %zu markers lack an X, Y or Z position column; "
                        "they are left out",
                        r->name, line, n_mk - n_pos, n_mk);
    return GELOS_OK;
}

static gelos_status read_v12(rd *r, int have_kv)
{
    gelos_motive *m = r->m;
    gelos_status st;

    if (have_kv && (st = parse_kv_header(r)))
        return st;
    if ((st = read_description(r)))
        return st;
    if ((st = build_columns(r)) || (st = check_columns(r)))
        return st;
    for (int k = 0; k < ROW_COUNT; k++) {
        gelos_free(r->rows[k].text);
        r->rows[k].text = NULL;
        cellvec_free(&r->rows[k].cells);
    }
    if ((st = read_rows(r)))
        return st;
    warn_jumps(r);
    if (r->time_mismatch)
        gelos_diag_warn(r->d,
                        "%s:%lu: the Time column disagrees with frame / rate on %zu "
                        "rows; time is taken from the frame numbers",
                        r->name, r->time_first_line, r->time_mismatch);
    if (m->total_exported >= 0 && (size_t)m->total_exported != m->n_frames)
        gelos_diag_warn(r->d, "%s: the header says %ld exported frames, the file holds %zu",
                        r->name, m->total_exported, m->n_frames);
    return GELOS_OK;
}

/* ---- format 1.1 (legacy rows) -------------------------------------------- */

typedef struct legacy_rb {
    long id;
    size_t n_markers;
    size_t rb;        /* asset index of the rigid body */
    size_t first_rbm; /* asset index of its first Rigid Body Marker */
    size_t first_mk;  /* asset index of its first Marker (point cloud) */
} legacy_rb;

static gelos_status legacy_number(rd *r, size_t i, const char *what, double *out)
{
    gelos_span s = gelos_span_trim(r->cells.v[i]);
    if (gelos_span_ieq(s, "nan")) {
        *out = NAN;
        return GELOS_OK;
    }
    if (gelos_span_to_double(s, out))
        return bad_number(r, what, s, col_of(r, r->cells.v[i].p, r->cells.quoted[i]));
    return GELOS_OK;
}

static gelos_status legacy_count(rd *r, size_t i, const char *what, size_t max, size_t *out)
{
    gelos_span s = gelos_span_trim(r->cells.v[i]);
    if (gelos_span_to_size(s, out, max))
        return bad_number(r, what, s, col_of(r, r->cells.v[i].p, r->cells.quoted[i]));
    return GELOS_OK;
}

static gelos_status legacy_cells(rd *r, size_t want)
{
    if (r->cells.n != want)
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line_no, 1, -1,
                              "expected %zu cells on this row (from its counts), found %zu", want,
                              r->cells.n);
    return GELOS_OK;
}

/* Columns for every defined rigid body: RB (quaternion, position, mean
 * error), then per marker a Rigid Body Marker (position, quality) and a
 * Marker (point-cloud position). */
static gelos_status legacy_build(rd *r, legacy_rb *rbs, size_t n_rbs, char **names)
{
    gelos_motive *m = r->m;
    size_t total = 0, cap = 0, col = 0;
    for (size_t i = 0; i < n_rbs; i++) {
        size_t add;
        if (gelos_mul_overflow(rbs[i].n_markers, 7, &add) || gelos_add_overflow(add, 8, &add) ||
            gelos_add_overflow(total, add, &total))
            return gelos_diag_set(r->d, GELOS_ERR_OVERFLOW, r->name, r->line_no, 0, -1,
                                  "too many rigid body markers");
    }
    m->columns = gelos_calloc(total ? total : 1, sizeof *m->columns);
    if (!m->columns)
        return nomem(r);
    for (size_t i = 0; i < n_rbs; i++) {
        char id[32];
        snprintf(id, sizeof id, "%ld", rbs[i].id);
        if (asset_new(m, &cap, GELOS_MOTIVE_RIGID_BODY, "Rigid Body", names[i], id, ""))
            return nomem(r);
        rbs[i].rb = m->n_assets - 1;
        for (int k = 0; k < 8; k++) {
            gelos_motive_asset *a = &m->assets[rbs[i].rb];
            m->columns[col].asset = rbs[i].rb;
            m->columns[col].quantity = k < 4   ? GELOS_MOTIVE_Q_ROTATION
                                       : k < 7 ? GELOS_MOTIVE_Q_POSITION
                                               : GELOS_MOTIVE_Q_MEAN_ERROR;
            m->columns[col].axis = k == 7 ? 0 : "XYZWXYZ"[k];
            *slot_ptr(a, k) = (long)col;
            a->n_columns++;
            col++;
            m->n_columns = col;
        }
        for (int pass = 0; pass < 2; pass++) {
            for (size_t k = 0; k < rbs[i].n_markers; k++) {
                char *nm = gelos_asprintf("%s:Marker%zu", names[i], k + 1);
                gelos_motive_asset *a;
                gelos_status st;
                if (!nm)
                    return nomem(r);
                st = asset_new(m, &cap,
                               pass == 0 ? GELOS_MOTIVE_RIGID_BODY_MARKER : GELOS_MOTIVE_MARKER,
                               pass == 0 ? "Rigid Body Marker" : "Marker", nm, "", "");
                gelos_free(nm);
                if (st)
                    return nomem(r);
                if (k == 0) {
                    if (pass == 0)
                        rbs[i].first_rbm = m->n_assets - 1;
                    else
                        rbs[i].first_mk = m->n_assets - 1;
                }
                a = &m->assets[m->n_assets - 1];
                for (int j = 0; j < (pass == 0 ? 4 : 3); j++) {
                    m->columns[col].asset = m->n_assets - 1;
                    m->columns[col].quantity =
                        j < 3 ? GELOS_MOTIVE_Q_POSITION : GELOS_MOTIVE_Q_QUALITY;
                    m->columns[col].axis = j < 3 ? "XYZ"[j] : 0;
                    *slot_ptr(a, j < 3 ? 4 + j : 8) = (long)col;
                    a->n_columns++;
                    col++;
                    m->n_columns = col;
                }
            }
        }
    }
    m->n_columns = total;
    return GELOS_OK;
}

/* What read_legacy keeps between rows: the rigid body definitions (their
 * columns are built at the first frame row) and the current frame's
 * values. */
typedef struct legacy_state {
    legacy_rb *rbs;
    char **names; /* [n_rbs] */
    size_t n_rbs;
    int built;
    double *vals; /* the current frame's row */
} legacy_state;

/* The definition of rigid body `id`, or ls->n_rbs. */
static size_t legacy_find(const legacy_state *ls, long id)
{
    size_t j, which = ls->n_rbs;
    for (j = 0; j < ls->n_rbs; j++)
        if (ls->rbs[j].id == id)
            which = j;
    return which;
}

/* info,<key>,<value>: kept as a header entry; framecount and version read. */
static gelos_status legacy_info(rd *r)
{
    gelos_motive *m = r->m;
    gelos_span k, v;
    if (r->cells.n < 3)
        return legacy_cells(r, 3);
    k = gelos_span_trim(r->cells.v[1]);
    v = gelos_span_trim(r->cells.v[2]);
    if (header_add(m, k, r->cells.quoted[1], v, r->cells.quoted[2]))
        return nomem(r);
    if (gelos_span_ieq(k, "framecount"))
        return parse_count(r, v, col_of(r, r->cells.v[2].p, 0), &m->total_exported);
    if (gelos_span_ieq(k, "version") && gelos_span_to_double(v, &m->format_version))
        return bad_number(r, "a version number", v, col_of(r, r->cells.v[2].p, 0));
    return GELOS_OK;
}

/* A definition before the first frame: rigidbody,"name",id,n,x,y,z... */
static gelos_status legacy_rb_def(rd *r, legacy_state *ls)
{
    size_t n;
    long id;
    void *p;
    gelos_span s;
    gelos_status st;
    if (r->cells.n < 4)
        return legacy_cells(r, 4);
    s = gelos_span_trim(r->cells.v[2]);
    if (gelos_span_to_long(s, &id, -2147483647L, 2147483647L))
        return bad_number(r, "a rigid body id", s, col_of(r, r->cells.v[2].p, 0));
    if ((st = legacy_count(r, 3, "a marker count", r->cells.n, &n)) ||
        (st = legacy_cells(r, 4 + 3 * n)))
        return st;
    p = gelos_reallocarray(ls->rbs, ls->n_rbs + 1, sizeof *ls->rbs);
    if (!p)
        return nomem(r);
    ls->rbs = p;
    p = gelos_reallocarray(ls->names, ls->n_rbs + 1, sizeof *ls->names);
    if (!p)
        return nomem(r);
    ls->names = p;
    ls->names[ls->n_rbs] = cell_dup(gelos_span_trim(r->cells.v[1]), r->cells.quoted[1]);
    if (!ls->names[ls->n_rbs])
        return nomem(r);
    ls->rbs[ls->n_rbs].id = id;
    ls->rbs[ls->n_rbs].n_markers = n;
    ls->n_rbs++;
    return GELOS_OK;
}

/* One rigid body of a frame row, at cell `base`: id, x, y, z, qx, qy, qz,
 * qw into the frame's values. */
static gelos_status legacy_frame_rb(rd *r, legacy_state *ls, size_t base)
{
    gelos_motive *m = r->m;
    gelos_span s = gelos_span_trim(r->cells.v[base]);
    long id;
    double v[7];
    size_t which;
    gelos_status st;
    const gelos_motive_asset *a;
    if (gelos_span_to_long(s, &id, -2147483647L, 2147483647L))
        return bad_number(r, "a rigid body id", s, col_of(r, r->cells.v[base].p, 0));
    for (int k = 0; k < 7; k++)
        if ((st = legacy_number(r, base + 1 + (size_t)k, "a number", &v[k])))
            return st;
    which = legacy_find(ls, id);
    if (which == ls->n_rbs) {
        gelos_diag_warn(r->d,
                        "%s:%lu: rigid body id %ld has no definition; "
                        "ignored",
                        r->name, r->line_no, id);
        return GELOS_OK;
    }
    a = &m->assets[ls->rbs[which].rb];
    /* file order x,y,z,qx,qy,qz,qw */
    ls->vals[a->pos[0]] = v[0] * m->unit_mm;
    ls->vals[a->pos[1]] = v[1] * m->unit_mm;
    ls->vals[a->pos[2]] = v[2] * m->unit_mm;
    ls->vals[a->rot[0]] = v[3];
    ls->vals[a->rot[1]] = v[4];
    ls->vals[a->rot[2]] = v[5];
    ls->vals[a->rot[3]] = v[6];
    return GELOS_OK;
}

/* frame,<number>,<time>,<n rigid bodies>,<11 cells each>,<n markers>,
 * <5 cells each>: a new row (the columns built at the first one). */
static gelos_status legacy_frame(rd *r, legacy_state *ls)
{
    gelos_motive *m = r->m;
    size_t nrb, nmk, at, want;
    long frame;
    double time;
    gelos_span s;
    gelos_status st;
    if (!ls->built) {
        if ((st = legacy_build(r, ls->rbs, ls->n_rbs, ls->names)))
            return st;
        ls->built = 1;
    }
    if (r->cells.n < 5)
        return legacy_cells(r, 5);
    s = gelos_span_trim(r->cells.v[1]);
    if (gelos_span_to_long(s, &frame, -2147483647L, 2147483647L))
        return bad_number(r, "a frame number", s, col_of(r, r->cells.v[1].p, 0));
    if (m->n_frames && frame <= m->frame[m->n_frames - 1])
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line_no, 1, -1,
                              "frame number %ld does not follow %ld: frame numbers "
                              "must increase",
                              frame, m->frame[m->n_frames - 1]);
    if (m->n_frames && frame > m->frame[m->n_frames - 1] + 1)
        note_jump(r, m->frame[m->n_frames - 1], frame);
    if ((st = legacy_number(r, 2, "a time in seconds", &time)) ||
        (st = legacy_count(r, 3, "a rigid body count", r->cells.n / 11, &nrb)))
        return st;
    at = 4 + 11 * nrb;
    if (at >= r->cells.n)
        return legacy_cells(r, at + 1);
    if ((st = legacy_count(r, at, "a marker count", r->cells.n / 5, &nmk)))
        return st;
    want = at + 1 + 5 * nmk;
    if ((st = legacy_cells(r, want)) || (st = row_new(r, frame, time, &ls->vals)))
        return st;
    for (size_t b = 0; b < nrb; b++)
        if ((st = legacy_frame_rb(r, ls, 4 + 11 * b)))
            return st;
    for (size_t k = 0; k < nmk; k++) {
        double v;
        for (int j = 0; j < 3; j++)
            if ((st = legacy_number(r, at + 1 + 5 * k + (size_t)j, "a number", &v)))
                return st;
    }
    return GELOS_OK;
}

/* rigidbody,<frame>,...: the per-frame extension of a rigid body (its
 * markers, measured and as the body places them, the mean error). */
static gelos_status legacy_rb_row(rd *r, legacy_state *ls)
{
    gelos_motive *m = r->m;
    size_t nm, which, since;
    long frame, id;
    gelos_span s;
    const gelos_motive_asset *a;
    gelos_status st;
    double me;
    if (r->cells.n < 8)
        return legacy_cells(r, 8);
    s = gelos_span_trim(r->cells.v[1]);
    if (gelos_span_to_long(s, &frame, -2147483647L, 2147483647L))
        return bad_number(r, "a frame number", s, col_of(r, r->cells.v[1].p, 0));
    if (!m->n_frames || m->frame[m->n_frames - 1] != frame)
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line_no, 1, -1,
                              "a rigidbody row for frame %ld that does not follow its "
                              "frame row",
                              frame);
    s = gelos_span_trim(r->cells.v[4]);
    if (gelos_span_to_long(s, &id, -2147483647L, 2147483647L))
        return bad_number(r, "a rigid body id", s, col_of(r, r->cells.v[4].p, 0));
    if ((st = legacy_count(r, 5, "a frame count", (size_t)-1, &since)) ||
        (st = legacy_count(r, 6, "a marker count", r->cells.n / 9, &nm)) ||
        (st = legacy_cells(r, 8 + 9 * nm)))
        return st;
    which = legacy_find(ls, id);
    if (which == ls->n_rbs || ls->rbs[which].n_markers != nm) {
        gelos_diag_warn(r->d,
                        "%s:%lu: rigidbody row does not match a definition "
                        "(id %ld, %zu markers); ignored",
                        r->name, r->line_no, id, nm);
        return GELOS_OK;
    }
    a = &m->assets[ls->rbs[which].rb];
    if ((st = legacy_number(r, 7 + 9 * nm, "a mean error", &me)))
        return st;
    /* Documented as mm/marker, but written in metres like every other
     * length of the file (values ~0.002). */
    if (since == 0)
        ls->vals[a->mean_error] = me * m->unit_mm;
    for (size_t k = 0; k < nm; k++) {
        const gelos_motive_asset *rbm = &m->assets[ls->rbs[which].first_rbm + k];
        const gelos_motive_asset *mk = &m->assets[ls->rbs[which].first_mk + k];
        double p[3], pc[3], tracked, quality;
        for (int j = 0; j < 3; j++) {
            if ((st = legacy_number(r, 7 + 4 * k + (size_t)j, "a number", &p[j])) ||
                (st = legacy_number(r, 7 + 4 * nm + 3 * k + (size_t)j, "a number", &pc[j])))
                return st;
        }
        if ((st = legacy_number(r, 7 + 7 * nm + k, "0 or 1", &tracked)) ||
            (st = legacy_number(r, 7 + 8 * nm + k, "a marker quality", &quality)))
            return st;
        if (since == 0)
            for (int j = 0; j < 3; j++)
                ls->vals[rbm->pos[j]] = p[j] * m->unit_mm;
        ls->vals[rbm->quality] = quality;
        if (tracked != 0 && !isnan(pc[0]) && !isnan(pc[1]) && !isnan(pc[2]))
            for (int j = 0; j < 3; j++)
                ls->vals[mk->pos[j]] = pc[j] * m->unit_mm;
    }
    return GELOS_OK;
}

/* One row of the file, by its first cell. */
static gelos_status legacy_row(rd *r, legacy_state *ls, gelos_span c0)
{
    gelos_motive *m = r->m;
    char shown[SHOW_MAX];
    if (gelos_span_ieq(c0, "comment"))
        return GELOS_OK;
    if (gelos_span_ieq(c0, "righthanded") || gelos_span_ieq(c0, "lefthanded")) {
        if (header_add(m, gelos_span_cstr("Handedness"), 0, c0, 0))
            return nomem(r);
        if (gelos_span_ieq(c0, "lefthanded"))
            gelos_diag_warn(r->d, "%s:%lu: left-handed coordinates are kept as written", r->name,
                            r->line_no);
        return GELOS_OK;
    }
    if (gelos_span_ieq(c0, "info"))
        return legacy_info(r);
    if (gelos_span_ieq(c0, "rigidbody") && !ls->built)
        return legacy_rb_def(r, ls);
    if (gelos_span_ieq(c0, "frame"))
        return legacy_frame(r, ls);
    if (gelos_span_ieq(c0, "rigidbody"))
        return legacy_rb_row(r, ls);
    return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line_no, 1, -1,
                          "expected a comment, info, rigidbody or frame row, found \"%s\"",
                          gelos_span_show(c0, shown, sizeof shown));
}

/* No rate in this format: estimated from the time stamps, rounded to
 * 1/1000 fps when that is what it is (0.00833333 s -> 120). */
static void legacy_rate(gelos_motive *m)
{
    double dt, df;
    if (m->n_frames < 2)
        return;
    dt = m->time[m->n_frames - 1] - m->time[0];
    df = (double)(m->frame[m->n_frames - 1] - m->frame[0]);
    if (dt > 0 && df > 0) {
        double rate = df / dt, rr = floor(rate * 1000 + 0.5) / 1000;
        if (fabs(rate - rr) < 1e-4 * rate)
            rate = rr;
        if (rate >= RATE_MIN && rate <= RATE_MAX)
            m->export_rate = rate;
    }
}

static gelos_status read_legacy(rd *r)
{
    gelos_motive *m = r->m;
    legacy_state ls;
    int got, first = 1;
    gelos_status st = GELOS_OK;

    memset(&ls, 0, sizeof ls);
    m->legacy = 1;
    m->unit_mm = 1000.0;
    m->format_version = 1.1;
    for (;;) {
        if (!first) {
            got = next_line(r);
            if (got < 0) {
                st = r->line_st;
                goto done;
            }
            if (got == 0)
                break;
        }
        if (is_blank_line(r->line, r->len) && !first)
            continue;
        if ((st = split_line(r, r->line, r->len, &r->cells)))
            goto done;
        if (first) {
            gelos_cursor bc;
            gelos_cursor_init(&bc, r->cells.v[0].p, r->cells.v[0].n);
            if (gelos_cursor_skip_bom(&bc))
                r->cells.v[0] = gelos_cursor_rest(&bc);
            first = 0;
        }
        if ((st = legacy_row(r, &ls, gelos_span_trim(r->cells.v[0]))))
            goto done;
    }
    if (!ls.built && (st = legacy_build(r, ls.rbs, ls.n_rbs, ls.names)))
        goto done;
    legacy_rate(m);
    warn_jumps(r);
    if (m->total_exported >= 0 && (size_t)m->total_exported != m->n_frames)
        gelos_diag_warn(r->d, "%s: the header says %ld frames, the file holds %zu", r->name,
                        m->total_exported, m->n_frames);
done:
    for (size_t i = 0; i < ls.n_rbs; i++)
        gelos_free(ls.names[i]);
    gelos_free(ls.names);
    gelos_free(ls.rbs);
    return st;
}

/* ---- entry points -------------------------------------------------------- */

void gelos_motive_free(gelos_motive *m)
{
    if (!m)
        return;
    for (size_t i = 0; i < m->n_header; i++) {
        gelos_free(m->header[i].key);
        gelos_free(m->header[i].value);
    }
    for (size_t i = 0; i < m->n_assets; i++) {
        gelos_free(m->assets[i].type);
        gelos_free(m->assets[i].name);
        gelos_free(m->assets[i].id);
        gelos_free(m->assets[i].parent);
    }
    gelos_free(m->header);
    gelos_free(m->assets);
    gelos_free(m->columns);
    gelos_free(m->take_name);
    gelos_free(m->frame);
    gelos_free(m->time);
    gelos_free(m->data);
    gelos_free(m);
}

/* The key/value first line: a known key in a key position. Keys come in
 * any order, so "Format Version" need not be first. */
/* Frames with a complete position, per asset, for the rows of the legacy
 * format (the 1.2x rows count theirs as each row is read, part_append):
 * one pass over the rows in order, for up to 128 assets at a time whose
 * position columns and counts are kept in local arrays. */
static void count_present(gelos_motive *m)
{
    enum { BATCH = 128 };
    size_t col[BATCH][3], cnt[BATCH], who[BATCH];
    for (size_t a0 = 0; a0 < m->n_assets; a0 += BATCH) {
        size_t nb = 0;
        for (size_t a = a0; a < m->n_assets && a < a0 + BATCH; a++) {
            gelos_motive_asset *as = &m->assets[a];
            as->n_present = 0;
            if (as->pos[0] < 0 || as->pos[1] < 0 || as->pos[2] < 0)
                continue;
            for (int x = 0; x < 3; x++)
                col[nb][x] = (size_t)as->pos[x];
            cnt[nb] = 0;
            who[nb++] = a;
        }
        for (size_t f = 0; f < m->n_frames; f++) {
            const double *row = m->data + f * m->n_columns;
            for (size_t b = 0; b < nb; b++)
                cnt[b] += !isnan(row[col[b][0]]) & !isnan(row[col[b][1]]) & !isnan(row[col[b][2]]);
        }
        for (size_t b = 0; b < nb; b++)
            m->assets[who[b]].n_present = cnt[b];
    }
}

static int is_kv_header(const cellvec *cv)
{
    static const char *keys[] = {
        "Format Version",     "Take Name",     "Export Frame Rate", "Capture Frame Rate",
        "Capture Start Time", "Rotation Type", "Length Units",      "Total Exported Frames"};
    for (size_t i = 0; i + 1 < cv->n; i += 2)
        for (size_t k = 0; k < sizeof keys / sizeof keys[0]; k++)
            if (gelos_span_ieq(gelos_span_trim(cv->v[i]), keys[k]))
                return 1;
    return 0;
}

static gelos_status motive_read(gelos_src *src, const gelos_motive_read_opts *o, gelos_motive **out,
                                gelos_diag *d)
{
    rd r;
    gelos_motive *m;
    gelos_status st;
    int got;
    gelos_span c0, c1;
    gelos_cursor c;

    *out = NULL;
    memset(&r, 0, sizeof r);
    r.src = src;
    r.d = d;
    r.threads = o ? o->threads : 0;
    r.no_wide = o ? o->no_wide : 0;
    r.name = gelos_src_name(src);
    m = r.m = gelos_calloc(1, sizeof *m);
    if (!m)
        return nomem(&r);
    m->capture_start_frame = m->total_frames = m->total_exported = -1;
    m->unit_mm = 1.0;
    m->take_name = gelos_strdup("");
    if (!m->take_name) {
        st = nomem(&r);
        goto fail;
    }
    /* first non-blank line decides the format */
    do {
        got = next_line(&r);
        if (got < 0) {
            st = r.line_st;
            goto fail;
        }
        if (got == 0) {
            st = gelos_diag_set(d, GELOS_ERR_TRUNCATED, r.name, 0, 0, 0, "the file is empty");
            goto fail;
        }
    } while (is_blank_line(r.line, r.len) && r.line_no < 2);
    gelos_cursor_init(&c, r.line, r.len);
    gelos_cursor_skip_bom(&c);
    if ((st = split_line(&r, c.p, gelos_cursor_left(&c), &r.cells)))
        goto fail;
    c0 = gelos_span_trim(r.cells.v[0]);
    c1 = r.cells.n > 1 ? gelos_span_trim(r.cells.v[1]) : gelos_span_make("", 0);
    if (is_kv_header(&r.cells)) {
        st = read_v12(&r, 1);
    } else if (gelos_span_ieq(c0, "comment") || gelos_span_ieq(c0, "info") ||
               gelos_span_ieq(c0, "righthanded") || gelos_span_ieq(c0, "lefthanded")) {
        st = read_legacy(&r);
    } else if (c0.n == 0 && (gelos_span_ieq(c1, "Type") || gelos_span_ieq(c1, "Name"))) {
        /* exported with the header option off: no key/value line */
        gelos_diag_warn(d,
                        "%s:1: no \"Format Version\" header line; frame rate and units "
                        "unknown (taken as millimetres)",
                        r.name);
        if ((st = keep_row(&r, gelos_span_ieq(c1, "Type") ? ROW_TYPE : ROW_NAME)))
            goto fail;
        st = read_v12(&r, 0);
    } else {
        char shown[SHOW_MAX];
        st = gelos_diag_set(d, GELOS_ERR_FORMAT, r.name, r.line_no, 1, -1,
                            "expected a Motive CSV export (\"Format Version,...\" or the "
                            "legacy \"info,version,1.1\" rows), found \"%s\"",
                            gelos_span_show(c0, shown, sizeof shown));
    }
    if (st)
        goto fail;
    if (!r.counted)
        count_present(m);
    cellvec_free(&r.cells);
    *out = m;
    return GELOS_OK;
fail:
    if (d && d->status == GELOS_OK)
        gelos_diag_set(d, st, r.name, r.line_no, 0, -1, "%s", gelos_status_str(st));
    for (int k = 0; k < ROW_COUNT; k++) {
        gelos_free(r.rows[k].text);
        cellvec_free(&r.rows[k].cells);
    }
    cellvec_free(&r.cells);
    gelos_motive_free(m);
    return st;
}

gelos_status gelos_motive_read_path_opts(const char *path, const gelos_motive_read_opts *o,
                                         gelos_motive **out, gelos_diag *d)
{
    /* Streamed: the rows come ROWS_BLOCK bytes at a time into one buffer
     * that stays in the cache, which costs a third of reading the whole
     * file into fresh memory first (the kernel's copy and the new pages). */
    gelos_src *s = NULL;
    gelos_status st = gelos_src_open_path(&s, path, d);
    if (st)
        return st;
    st = motive_read(s, o, out, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_motive_read_file_opts(FILE *f, const char *name, const gelos_motive_read_opts *o,
                                         gelos_motive **out, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st = gelos_src_open_file(&s, f, name, d);
    if (st)
        return st;
    st = motive_read(s, o, out, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_motive_read_mem_opts(const void *data, size_t n, const char *name,
                                        const gelos_motive_read_opts *o, gelos_motive **out,
                                        gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st = gelos_src_open_mem(&s, data, n, name, d);
    if (st)
        return st;
    st = motive_read(s, o, out, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_motive_read_path(const char *path, gelos_motive **out, gelos_diag *d)
{
    return gelos_motive_read_path_opts(path, NULL, out, d);
}

gelos_status gelos_motive_read_file(FILE *f, const char *name, gelos_motive **out, gelos_diag *d)
{
    return gelos_motive_read_file_opts(f, name, NULL, out, d);
}

gelos_status gelos_motive_read_mem(const void *data, size_t n, const char *name, gelos_motive **out,
                                   gelos_diag *d)
{
    return gelos_motive_read_mem_opts(data, n, name, NULL, out, d);
}

long gelos_motive_find_asset(const gelos_motive *m, gelos_motive_kind kind, const char *name)
{
    for (size_t i = 0; i < m->n_assets; i++)
        if (m->assets[i].kind == kind && strcmp(m->assets[i].name, name) == 0)
            return (long)i;
    return -1;
}

double gelos_motive_rate(const gelos_motive *m)
{
    if (m->export_rate > 0)
        return m->export_rate;
    if (m->capture_rate > 0)
        return m->capture_rate;
    if (m->n_frames >= 2) {
        double dt = m->time[m->n_frames - 1] - m->time[0];
        double df = (double)m->frame[m->n_frames - 1] - (double)m->frame[0];
        if (dt > 0 && df > 0 && df / dt <= RATE_MAX && df / dt >= RATE_MIN)
            return df / dt;
    }
    return 0;
}

/* ---- to a take ----------------------------------------------------------- */

static int asset_has_pos(const gelos_motive_asset *a)
{
    return a->pos[0] >= 0 && a->pos[1] >= 0 && a->pos[2] >= 0;
}

static int asset_has_rot(const gelos_motive *m, const gelos_motive_asset *a)
{
    if (a->rot[0] < 0 || a->rot[1] < 0 || a->rot[2] < 0)
        return 0;
    return a->rot[3] >= 0 || m->rotation != GELOS_MOTIVE_ROT_QUATERNION;
}

static int row_has_pos(const gelos_motive *m, size_t row, const gelos_motive_asset *a)
{
    for (int j = 0; j < 3; j++)
        if (isnan(gelos_motive_value(m, row, (size_t)a->pos[j])))
            return 0;
    return 1;
}

/* Rotation of an asset at a row as a quaternion (w, x, y, z); 0 if
 * missing or unusable. */
static int row_quat(const gelos_motive *m, size_t row, const gelos_motive_asset *a, double q[4])
{
    double v[4];
    int n = a->rot[3] >= 0 ? 4 : 3;
    for (int j = 0; j < n; j++) {
        v[j] = gelos_motive_value(m, row, (size_t)a->rot[j]);
        if (!isfinite(v[j]))
            return 0;
    }
    if (n == 4) {
        double nn;
        q[0] = v[3];
        q[1] = v[0];
        q[2] = v[1];
        q[3] = v[2];
        nn = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
        return nn > 1e-12 && isfinite(nn);
    }
    {
        /* Euler: R = R_a(θa) R_b(θb) R_c(θc) for the order "abc". */
        static const char *orders[] = {"XYZ", "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};
        const char *o = orders[m->rotation];
        double acc[4] = {1, 0, 0, 0};
        for (int k = 0; k < 3; k++) {
            int ax = o[k] - 'X';
            double h = v[ax] * (GELOS_PI / 180.0) / 2, e[4] = {cos(h), 0, 0, 0}, t[4];
            if (fabs(v[ax]) > 1e6)
                return 0;
            e[1 + ax] = sin(h);
            gelos_quat_mul(acc, e, t);
            memcpy(acc, t, sizeof acc);
        }
        memcpy(q, acc, sizeof acc);
        return 1;
    }
}

/* The head: the rigid body named, else the first with rotation and
 * position columns (*head -1 when none). */
static gelos_status find_head(const gelos_motive *m, const char *rigid_body, long *head,
                              gelos_diag *d)
{
    const char *src = "Motive CSV";
    *head = -1;
    if (!rigid_body) {
        for (size_t i = 0; i < m->n_assets && *head < 0; i++)
            if (m->assets[i].kind == GELOS_MOTIVE_RIGID_BODY && asset_has_rot(m, &m->assets[i]) &&
                asset_has_pos(&m->assets[i]))
                *head = (long)i;
        return GELOS_OK;
    }
    *head = gelos_motive_find_asset(m, GELOS_MOTIVE_RIGID_BODY, rigid_body);
    if (*head < 0)
        return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, src, 0, 0, -1, "no rigid body named '%s'",
                              rigid_body);
    if (!asset_has_rot(m, &m->assets[*head]) || !asset_has_pos(&m->assets[*head]))
        return gelos_diag_set(d, GELOS_ERR_FORMAT, src, 0, 0, -1,
                              "rigid body '%s' lacks rotation or position columns", rigid_body);
    return GELOS_OK;
}

/* The markers of the take, in order: labelled markers, rigid body markers,
 * bone markers, unlabeled markers with data. Returns their count. */
static size_t select_markers(const gelos_motive *m, size_t *sel)
{
    size_t n_sel = 0;
    for (int pass = 0; pass < 4; pass++) {
        for (size_t i = 0; i < m->n_assets; i++) {
            const gelos_motive_asset *a = &m->assets[i];
            int take_it = 0;
            if (!asset_has_pos(a))
                continue;
            switch (pass) {
            case 0:
                take_it = a->kind == GELOS_MOTIVE_MARKER && !a->unlabeled;
                break;
            case 1:
                take_it = a->kind == GELOS_MOTIVE_RIGID_BODY_MARKER;
                break;
            case 2:
                take_it = a->kind == GELOS_MOTIVE_BONE_MARKER;
                break;
            default:
                if (a->kind == GELOS_MOTIVE_MARKER && a->unlabeled)
                    for (size_t f = 0; f < m->n_frames && !take_it; f++)
                        take_it = row_has_pos(m, f, a);
                break;
            }
            if (take_it)
                sel[n_sel++] = i;
        }
    }
    return n_sel;
}

/* Unique names for the selected markers ("Name (2)" for a repeat). */
static gelos_status marker_names(const gelos_motive *m, const size_t *sel, size_t n_sel,
                                 char **names, nameset *ns)
{
    for (size_t k = 0; k < n_sel; k++) {
        const char *base = m->assets[sel[k]].name;
        char *nm = gelos_strdup(base[0] ? base : "Marker");
        for (unsigned dup = 2; nm && nameset_has(ns, nm); dup++) {
            gelos_free(nm);
            nm = gelos_asprintf("%s (%u)", base[0] ? base : "Marker", dup);
        }
        if (!nm)
            return GELOS_ERR_NOMEM;
        names[k] = nm;
        nameset_add(ns, nm);
    }
    return GELOS_OK;
}

/* Every row's positions and head pose into the take (frame numbers from
 * f0 on). */
static void take_rows(const gelos_motive *m, gelos_take *t, const size_t *sel, size_t n_sel,
                      long head, long f0)
{
    for (size_t row = 0; row < m->n_frames; row++) {
        size_t f = (size_t)(m->frame[row] - f0);
        for (size_t k = 0; k < n_sel; k++) {
            const gelos_motive_asset *a = &m->assets[sel[k]];
            double p[3];
            if (!row_has_pos(m, row, a))
                continue;
            for (int j = 0; j < 3; j++)
                p[j] = gelos_motive_value(m, row, (size_t)a->pos[j]);
            gelos_take_set_sample(t, f, k, p, GELOS_SAMPLE_OBSERVED);
        }
        if (head >= 0) {
            const gelos_motive_asset *a = &m->assets[head];
            double q[4], p[3];
            if (row_has_pos(m, row, a) && row_quat(m, row, a, q)) {
                for (int j = 0; j < 3; j++)
                    p[j] = gelos_motive_value(m, row, (size_t)a->pos[j]);
                gelos_take_set_head(t, f, q, p);
            }
        }
    }
}

/* The take's name and metadata: the header's keys, the head's rigid body,
 * the capture start. */
static gelos_status take_meta(const gelos_motive *m, gelos_take *t, long head)
{
    const char *tn = m->take_name && m->take_name[0] ? m->take_name : "take";
    gelos_status st;
    if ((st = gelos_take_set_str(&t->name, tn)))
        return st;
    for (size_t i = 0; i < m->n_header; i++)
        if ((st = gelos_take_set_meta(t, m->header[i].key, m->header[i].value)))
            return st;
    if (head >= 0 && (st = gelos_take_set_meta(t, "gelos.head_rigid_body", m->assets[head].name)))
        return st;
    if (m->capture_start_iso[0] &&
        (st = gelos_take_set_meta(t, "gelos.capture_start", m->capture_start_iso)))
        return st;
    return GELOS_OK;
}

gelos_status gelos_motive_to_take(const gelos_motive *m, const char *rigid_body, gelos_take *t,
                                  gelos_diag *d)
{
    size_t *sel = NULL, n_sel = 0, n_out_frames = 0;
    char **names = NULL;
    nameset ns = {0};
    long head = -1;
    long f0 = 0;
    double rate = gelos_motive_rate(m);
    gelos_status st = GELOS_OK;
    const char *src = "Motive CSV";

    memset(t, 0, sizeof *t);
    t->neutral_frame = -1;
    if (!(rate > 0))
        return gelos_diag_set(d, GELOS_ERR_FORMAT, src, 0, 0, -1,
                              "the file gives no frame rate (no Export/Capture Frame Rate and "
                              "no usable Time column)");
    if (m->n_frames) {
        f0 = m->frame[0];
        n_out_frames = (size_t)(m->frame[m->n_frames - 1] - f0) + 1;
    }
    if ((st = find_head(m, rigid_body, &head, d)) != GELOS_OK)
        return st;
    sel = gelos_calloc(m->n_assets ? m->n_assets : 1, sizeof *sel);
    names = gelos_calloc(m->n_assets ? m->n_assets : 1, sizeof *names);
    if (!sel || !names || nameset_init(&ns, m->n_assets)) {
        st = GELOS_ERR_NOMEM;
        goto fail;
    }
    n_sel = select_markers(m, sel);
    if ((st = marker_names(m, sel, n_sel, names, &ns)) != GELOS_OK)
        goto fail;
    /* Missing frame numbers become missing frames, but not at any cost: a
     * take mostly made of invented frames is refused. */
    {
        double per = 3.0 * (double)n_sel + (head >= 0 ? 10.0 : 1.0);
        double cost = (double)n_out_frames * per, limit = 64.0 * (double)m->n_frames * per;
        if (cost > limit && cost > 1048576.0) {
            st = gelos_diag_set(d, GELOS_ERR_RANGE, src, 0, 0, -1,
                                "frame numbers run from %ld to %ld over only %zu rows", f0,
                                m->frame[m->n_frames - 1], m->n_frames);
            goto fail_quiet;
        }
    }
    if ((st = gelos_take_alloc(t, n_out_frames, n_sel, head >= 0)))
        goto fail;
    for (size_t k = 0; k < n_sel; k++) {
        t->marker_names[k] = names[k];
        names[k] = NULL;
    }
    t->rate = rate;
    t->start_time = (double)f0 / rate;
    t->coords = GELOS_COORDS_LAB;
    take_rows(m, t, sel, n_sel, head, f0);
    if ((st = take_meta(m, t, head)) != GELOS_OK)
        goto fail;
    gelos_free(ns.k);
    gelos_free(sel);
    gelos_free(names);
    return GELOS_OK;
fail:
    gelos_diag_set(d, st, src, 0, 0, -1, "converting to a take: %s", gelos_status_str(st));
fail_quiet:
    if (names)
        for (size_t k = 0; k < n_sel; k++)
            gelos_free(names[k]);
    gelos_free(names);
    gelos_free(sel);
    gelos_free(ns.k);
    gelos_take_free(t);
    return st;
}

gelos_status gelos_motive_load_take(const char *path, gelos_take *t, gelos_diag *d)
{
    gelos_motive *m = NULL;
    gelos_status st = gelos_motive_read_path(path, &m, d);
    if (st) {
        memset(t, 0, sizeof *t);
        t->neutral_frame = -1;
        return st;
    }
    st = gelos_motive_to_take(m, NULL, t, d);
    if (st && d)
        snprintf(d->path, sizeof d->path, "%s", path);
    gelos_motive_free(m);
    return st;
}

/* ---- writer (format 1.23) ------------------------------------------------ */

typedef struct wr {
    FILE *f;
    const char *eol;
} wr;

static void put_text(wr *w, const char *s)
{
    int quote = strpbrk(s, ",\"\r\n") != NULL;
    if (!quote) {
        fputs(s, w->f);
        return;
    }
    fputc('"', w->f);
    for (; *s; s++) {
        if (*s == '"')
            fputc('"', w->f);
        fputc(*s, w->f);
    }
    fputc('"', w->f);
}

static void put_num(wr *w, double v)
{
    char buf[400]; /* "%.6f" of DBL_MAX needs 316 bytes */
    fputc(',', w->f);
    if (isnan(v))
        return;
    fmt6(v, buf, sizeof buf);
    fputs(buf, w->f);
}

static void put_kv(wr *w, const char *k, const char *v, int first)
{
    if (!first)
        fputc(',', w->f);
    put_text(w, k);
    fputc(',', w->f);
    put_text(w, v);
}

/* What the writer's stages share: the stream, the take, the layout (the
 * head's 8 columns, n_rbm rigid body markers after the n_face face
 * markers of the take, written first), the length scale. */
typedef struct wlayout {
    wr w;
    const gelos_take *t;
    const char *rb; /* the head's rigid body name */
    size_t n_rbm, n_face;
    int has_head;
    double scale; /* file units per mm */
} wlayout;

/* The first line (keys and values) and the empty line after it. */
static void write_kv_line(const wlayout *l, const gelos_motive_write_opts *o)
{
    const gelos_take *t = l->t;
    const char *tn = o->take_name ? o->take_name : t->name ? t->name : "take";
    const char *cs = o->capture_start ? o->capture_start : "2000-01-01 12.00.00.000 PM";
    wr w = l->w;
    char num[64];
    put_kv(&w, "Format Version", "1.23", 1);
    put_kv(&w, "Take Name", tn, 0);
    put_kv(&w, "Take Notes", "", 0);
    fmt6(t->rate, num, sizeof num);
    put_kv(&w, "Capture Frame Rate", num, 0);
    put_kv(&w, "Export Frame Rate", num, 0);
    put_kv(&w, "Capture Start Time", cs, 0);
    snprintf(num, sizeof num, "%zu", t->n_frames);
    put_kv(&w, "Total Frames in Take", num, 0);
    put_kv(&w, "Total Exported Frames", num, 0);
    put_kv(&w, "Rotation Type", "Quaternion", 0);
    put_kv(&w, "Length Units", o->meters ? "Meters" : "Millimeters", 0);
    put_kv(&w, "Coordinate Space", "Global", 0);
    fputs(w.eol, w.f);
    fputs(w.eol, w.f);
}

/* One cell of a Type (row 0), Name (1) or ID (2) row. */
static void put_desc(wr *w, int row, const char *type, const char *name, size_t id)
{
    fputc(',', w->f);
    if (row == 0)
        fputs(type, w->f);
    else if (row == 1)
        put_text(w, name);
    else
        fprintf(w->f, "%zu", id);
}

/* The Type, Name, ID, quantity and axis rows. */
static void write_desc_rows(const wlayout *l)
{
    const gelos_take *t = l->t;
    wr w = l->w;
    FILE *f = w.f;
    for (int row = 0; row < 3; row++) {
        static const char *heads[] = {",Type", ",Name", ",ID"};
        size_t idn = 1;
        fputs(heads[row], f);
        if (l->has_head) {
            for (int k = 0; k < 8; k++)
                put_desc(&w, row, "Rigid Body", l->rb, idn);
            idn++;
        }
        for (size_t mk = l->n_face; mk < t->n_markers; mk++, idn++)
            for (int k = 0; k < 4; k++)
                put_desc(&w, row, "Rigid Body Marker",
                         t->marker_names[mk] ? t->marker_names[mk] : "", idn);
        for (size_t mk = 0; mk < l->n_face; mk++, idn++)
            for (int k = 0; k < 3; k++)
                put_desc(&w, row, "Marker", t->marker_names[mk] ? t->marker_names[mk] : "", idn);
        fputs(w.eol, f);
    }
    fputs(",", f);
    if (l->has_head)
        fputs(",Rotation,Rotation,Rotation,Rotation,Position,Position,Position,"
              "Mean Marker Error",
              f);
    for (size_t mk = 0; mk < l->n_rbm; mk++)
        fputs(",Position,Position,Position,Marker Quality", f);
    for (size_t mk = 0; mk < l->n_face; mk++)
        fputs(",Position,Position,Position", f);
    fputs(w.eol, f);
    fputs("Frame,Time (Seconds)", f);
    if (l->has_head)
        fputs(",X,Y,Z,W,X,Y,Z,", f);
    for (size_t mk = 0; mk < l->n_rbm; mk++)
        fputs(",X,Y,Z,", f);
    for (size_t mk = 0; mk < l->n_face; mk++)
        fputs(",X,Y,Z", f);
    fputs(w.eol, f);
}

/* Data row fr (frame number frame). */
static void write_row(const wlayout *l, size_t fr, long frame)
{
    const gelos_take *t = l->t;
    wr w = l->w;
    FILE *f = w.f;
    fprintf(f, "%ld", frame);
    put_num(&w, (double)frame / t->rate);
    if (l->has_head) {
        if (t->head_mask && t->head_mask[fr]) {
            const double *q = t->head_quat + fr * 4, *p = t->head_pos + fr * 3;
            put_num(&w, q[1]);
            put_num(&w, q[2]);
            put_num(&w, q[3]);
            put_num(&w, q[0]);
            for (int j = 0; j < 3; j++)
                put_num(&w, p[j] * l->scale);
        } else {
            fputs(",,,,,,,", f);
        }
        fputc(',', f); /* Mean Marker Error: not known to a take */
    }
    for (size_t mk = l->n_face; mk < t->n_markers; mk++) {
        size_t s = fr * t->n_markers + mk;
        if (t->mask[s]) {
            const double *p = t->xyz + s * 3;
            for (int j = 0; j < 3; j++)
                put_num(&w, p[j] * l->scale);
            put_num(&w, 1.0);
        } else {
            fputs(",,,,", f);
        }
    }
    for (size_t mk = 0; mk < l->n_face; mk++) {
        size_t s = fr * t->n_markers + mk;
        if (t->mask[s]) {
            const double *p = t->xyz + s * 3;
            for (int j = 0; j < 3; j++)
                put_num(&w, p[j] * l->scale);
        } else {
            fputs(",,,", f);
        }
    }
    fputs(w.eol, f);
}

gelos_status gelos_motive_write_take_file(FILE *f, const gelos_take *t,
                                          const gelos_motive_write_opts *o, gelos_diag *d)
{
    gelos_motive_write_opts def = {0};
    wlayout l;
    long f0;

    if (!o) {
        def.meters = 1;
        o = &def;
    }
    if (!f || !t || !(t->rate > 0) || !isfinite(t->rate))
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "writing Motive CSV: no stream, no take or no frame rate");
    if (t->coords != GELOS_COORDS_LAB)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "writing Motive CSV: the take is not in the lab frame");
    if (o->n_rigid_body_markers > t->n_markers)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "writing Motive CSV: %zu rigid body markers asked for a take of "
                              "%zu markers",
                              o->n_rigid_body_markers, t->n_markers);
    l.w.f = f;
    l.w.eol = o->crlf ? "\r\n" : "\n";
    l.t = t;
    l.rb = o->rigid_body_name && o->rigid_body_name[0] ? o->rigid_body_name : "Head";
    l.n_rbm = o->n_rigid_body_markers;
    l.n_face = t->n_markers - l.n_rbm;
    l.has_head = t->has_head && t->head_quat && t->head_pos;
    l.scale = o->meters ? 0.001 : 1.0;
    f0 = (long)floor(t->start_time * t->rate + 0.5);
    write_kv_line(&l, o);
    write_desc_rows(&l);
    for (size_t fr = 0; fr < t->n_frames; fr++)
        write_row(&l, fr, f0 + (long)fr);
    if (fflush(f) != 0 || ferror(f))
        return gelos_diag_set(d, GELOS_ERR_IO, "", 0, 0, -1, "writing Motive CSV failed");
    return GELOS_OK;
}

typedef struct write_args {
    const gelos_take *t;
    const gelos_motive_write_opts *o;
} write_args;

static gelos_status write_take_cb(FILE *f, const void *ctx, gelos_diag *d)
{
    const write_args *a = ctx;
    return gelos_motive_write_take_file(f, a->t, a->o, d);
}

gelos_status gelos_motive_write_take_path(const char *path, const gelos_take *t,
                                          const gelos_motive_write_opts *o, gelos_diag *d)
{
    write_args a = {t, o};
    return gelos_write_atomic(path, write_take_cb, &a, d);
}
