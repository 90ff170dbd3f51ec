/* gelos fill changes nothing but the gaps.
 *
 * Fixtures built here, from a synthetic trajectory with known truth: Motive
 * CSV 1.23 (two rigid bodies, rigid-body markers, labelled and unlabeled
 * markers, CRLF, a frame-number jump, empty cells) and legacy 1.1 (two
 * rigid bodies, NAN point-cloud markers, CRLF, a jump), and C3D in every
 * encoding (Intel, DEC, MIPS; int16 and float) with analog channels,
 * events and an extra parameter group. Each is filled through the library
 * (read, gelos_fill_take, patch) and, when the gelos binary is given as
 * argv[1], through `gelos fill`; the output is compared with the input by
 * a checker of its own (cells split at commas and read with strtod; C3D
 * records located from the fixture's own layout): without gaps every byte
 * comes back, with gaps only the missing cells / point records differ and
 * they hold values close to the truth. The real files of ../shared/data
 * are extra cases (skipped when absent), including samples invalidated on
 * purpose and compared with the values that were there.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_c3d.h"
#include "gelos_clean.h"
#include "gelos_motive.h"
#include "testutil.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define RATE 100.0
#define NT 12 /* truth markers */

/* ---- truth: markers on a moving, deforming body (two latent motions) ---- */

static void truth(size_t m, double t, double p[3])
{
    double a = sin(2 * M_PI * 0.5 * t), b = sin(2 * M_PI * 0.31 * t + 0.7);
    double base[3] = {100.0 + 37.0 * (double)(m % 4), 900.0 + 23.0 * (double)(m / 4),
                      -200.0 + 11.0 * (double)((m * 7) % 5)};
    p[0] = base[0] + 20.0 * a + (3.0 + (double)m) * b;
    p[1] = base[1] + 8.0 * b - (double)(m % 3) * 2.0 * a;
    p[2] = base[2] + 12.0 * a * (1.0 + 0.1 * (double)m);
}

/* ---- a growing text/byte buffer --------------------------------------------- */

typedef struct buf {
    char *p;
    size_t n, cap;
} buf;

static void bput(buf *b, const void *p, size_t n)
{
    if (b->n + n + 1 > b->cap) {
        b->cap = (b->n + n + 1) * 2;
        b->p = realloc(b->p, b->cap);
    }
    memcpy(b->p + b->n, p, n);
    b->n += n;
    b->p[b->n] = '\0';
}

static void bprintf(buf *b, const char *fmt, ...)
{
    char tmp[4096];
    va_list ap;
    int k;
    va_start(ap, fmt);
    k = vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    bput(b, tmp, (size_t)k);
}

static int write_file(const char *path, const void *p, size_t n)
{
    FILE *f = fopen(path, "wb");
    size_t w;
    if (!f)
        return -1;
    w = fwrite(p, 1, n, f);
    return fclose(f) == 0 && w == n ? 0 : -1;
}

static const char *gelos_bin = NULL;
static const char *pfx = "lib"; /* file names of this run: "lib" or "cli" */

/* Fill `in` (the file at `path`) with `gelos fill` into out_path; the bytes
 * written, NULL when the binary is not given. */
static unsigned char *cli_fill(const char *path, const char *out_path, const char *extra, size_t *n)
{
    char cmd[4352]; /* three paths of up to 1 KiB and the options */
    if (!gelos_bin)
        return NULL;
    remove(out_path);
    snprintf(cmd, sizeof cmd, "'%s' fill %s '%s' -o '%s' > /dev/null 2>&1", gelos_bin,
             extra ? extra : "", path, out_path);
    CHECK_MSG(system(cmd) == 0, "%s", cmd);
    return tu_slurp(out_path, n);
}

/* ---- Motive CSV: fixtures -------------------------------------------------- */

/* A gap of one marker: frames [a, b). */
typedef struct gap {
    int marker;
    long a, b;
} gap;

static int in_gaps(const gap *g, size_t n, int marker, long frame)
{
    for (size_t i = 0; i < n; i++)
        if (g[i].marker == marker && frame >= g[i].a && frame < g[i].b)
            return 1;
    return 0;
}

#define V12_FRAMES 600
#define JUMP_A 200 /* frame numbers [JUMP_A, JUMP_B) absent */
#define JUMP_B 210

/* Columns of the 1.23 fixture, after Frame and Time: Head (RB, 8), 3 Head
 * markers (4 each), 6 labelled markers M1..M6 (3 each), Prop (RB, 8), one
 * unlabeled marker (3). Truth marker of each marker asset: M1..M6 -> 0..5,
 * Unlabeled -> 6, Head:MarkerK -> 6 + K. */
typedef struct v12col {
    int marker_truth; /* -1: not a Marker column (rigid body, rigid-body marker) */
    int axis;
} v12col;

static size_t v12_columns(v12col *c)
{
    size_t n = 0, k;
    for (k = 0; k < 8; k++)
        c[n++] = (v12col){-1, 0};
    for (k = 0; k < 3 * 4; k++)
        c[n++] = (v12col){-1, 0};
    for (k = 0; k < 6 * 3; k++)
        c[n++] = (v12col){(int)(k / 3), (int)(k % 3)};
    for (k = 0; k < 8; k++)
        c[n++] = (v12col){-1, 0};
    for (k = 0; k < 3; k++)
        c[n++] = (v12col){6, (int)k};
    return n;
}

static const gap v12_gaps[] = {
    {0, 50, 60},   {1, 120, 125}, {2, 300, 330},
    {4, 190, 200}, {6, 400, 412}, {3, 211, 214}, /* just after the jump */
};
#define V12_RB_LOST_A 500 /* Head and its markers empty, Prop empty too */
#define V12_RB_LOST_B 505

static void build_v12(buf *b, int gaps, const char *eol)
{
    size_t nc, k, c;
    v12col col[64];
    long f;
    nc = v12_columns(col);
    bprintf(b,
            "Format Version,1.23,Take Name,patch fixture,Take Notes,,Capture Frame Rate,"
            "100.000000,Export Frame Rate,100.000000,Capture Start Time,2024-05-06 "
            "01.02.03.456 PM,Capture Start Frame,1234,Total Frames in Take,%d,Total "
            "Exported Frames,%d,Rotation Type,Quaternion,Length Units,Millimeters,"
            "Coordinate Space,Global%s",
            V12_FRAMES - (JUMP_B - JUMP_A), V12_FRAMES - (JUMP_B - JUMP_A), eol);
    bprintf(b, "%s", eol);
    bprintf(b, ",Type");
    for (k = 0; k < 8; k++)
        bprintf(b, ",Rigid Body");
    for (k = 0; k < 12; k++)
        bprintf(b, ",Rigid Body Marker");
    for (k = 0; k < 18; k++)
        bprintf(b, ",Marker");
    for (k = 0; k < 8; k++)
        bprintf(b, ",Rigid Body");
    for (k = 0; k < 3; k++)
        bprintf(b, ",Marker");
    bprintf(b, "%s,Name", eol);
    for (k = 0; k < 8; k++)
        bprintf(b, ",Head");
    for (k = 0; k < 12; k++)
        bprintf(b, ",Head:Marker%zu", k / 4 + 1);
    for (k = 0; k < 18; k++)
        bprintf(b, ",M%zu", k / 3 + 1);
    for (k = 0; k < 8; k++)
        bprintf(b, ",Prop");
    for (k = 0; k < 3; k++)
        bprintf(b, ",Unlabeled 1001");
    bprintf(b, "%s,ID", eol);
    for (k = 0; k < 8; k++)
        bprintf(b, ",1");
    for (k = 0; k < 12; k++)
        bprintf(b, ",1:%zu", k / 4 + 1);
    for (k = 0; k < 18; k++)
        bprintf(b, ",\"7B3F%02zu\"", k / 3);
    for (k = 0; k < 8; k++)
        bprintf(b, ",\"2A3F0001\"");
    for (k = 0; k < 3; k++)
        bprintf(b, ",1001");
    bprintf(b, "%s,", eol);
    for (k = 0; k < 2; k++) {
        bprintf(b, ",Rotation,Rotation,Rotation,Rotation,Position,Position,Position,Mean Marker "
                   "Error");
        if (k == 0) {
            size_t j;
            for (j = 0; j < 3; j++)
                bprintf(b, ",Position,Position,Position,Marker Quality");
            for (j = 0; j < 18; j++)
                bprintf(b, ",Position");
        }
    }
    bprintf(b, ",Position,Position,Position%sFrame,Time (Seconds)", eol);
    for (k = 0; k < 2; k++) {
        bprintf(b, ",X,Y,Z,W,X,Y,Z,");
        if (k == 0) {
            size_t j;
            for (j = 0; j < 3; j++)
                bprintf(b, ",X,Y,Z,");
            for (j = 0; j < 18; j++)
                bprintf(b, ",%c", "XYZ"[j % 3]);
        }
    }
    bprintf(b, ",X,Y,Z%s", eol);
    for (f = 0; f < V12_FRAMES; f++) {
        double t = (double)f / RATE, p[3];
        int lost = f >= V12_RB_LOST_A && f < V12_RB_LOST_B;
        if (f >= JUMP_A && f < JUMP_B)
            continue;
        bprintf(b, "%ld,%.6f", f, t);
        for (c = 0; c < nc; c++) {
            if (c < 8) { /* Head */
                static const double q[4] = {0.01, 0.02, 0.03, 0.99935};
                if (lost)
                    bprintf(b, ",");
                else
                    bprintf(b, ",%.6f", c < 4 ? q[c] : c < 7 ? 10.0 * (double)c : 0.12);
            } else if (c < 20) { /* Head markers: position + quality */
                size_t j = (c - 8) % 4;
                if (lost)
                    bprintf(b, ",");
                else if (j == 3)
                    bprintf(b, ",%.6f", 0.95);
                else {
                    truth(7 + (c - 8) / 4, t, p);
                    bprintf(b, ",%.6f", p[j]);
                }
            } else if (col[c].marker_truth >= 0) {
                int m = col[c].marker_truth;
                truth((size_t)m, t, p);
                if (gaps && (in_gaps(v12_gaps, sizeof v12_gaps / sizeof v12_gaps[0], m, f) ||
                             (m == 3 && f == 250 && col[c].axis == 1)))
                    bprintf(b, ",");
                else
                    bprintf(b, ",%.6f", p[col[c].axis]);
            } else { /* Prop */
                if (gaps && f >= 100 && f < 110)
                    bprintf(b, ",");
                else
                    bprintf(b, ",%.6f", c - 38 < 4 ? 0.5 : 1.0 + (double)(c - 38));
            }
        }
        bprintf(b, "%s", eol);
    }
}

/* Cells of a line split at commas (the fixtures and real files quote no
 * comma); the line end is kept with the last cell. */
static size_t split_cells(const char *p, size_t n, const char **cell, size_t *len, size_t max)
{
    size_t k = 0, s = 0, i;
    for (i = 0; i <= n && k < max; i++)
        if (i == n || p[i] == ',') {
            cell[k] = p + s;
            len[k] = i - s;
            k++;
            s = i + 1;
        }
    return k;
}

static int blank_or_nan(const char *c, size_t n)
{
    while (n && (c[n - 1] == '\r' || c[n - 1] == ' '))
        n--;
    while (n && c[0] == ' ') {
        c++;
        n--;
    }
    return n == 0 || (n == 3 && (c[0] == 'n' || c[0] == 'N') && (c[1] == 'a' || c[1] == 'A') &&
                      (c[2] == 'n' || c[2] == 'N'));
}

/* A cell's number (strtod), NAN when the cell is not a whole number; its
 * decimals in *dec. */
static double cell_num(const char *c, size_t n, int *dec)
{
    char tmp[64], *end;
    double v;
    const char *dot;
    size_t k = n;
    while (k && c[k - 1] == '\r')
        k--;
    if (k == 0 || k >= sizeof tmp)
        return NAN;
    memcpy(tmp, c, k);
    tmp[k] = '\0';
    v = strtod(tmp, &end);
    if (*end)
        return NAN;
    dot = strchr(tmp, '.');
    *dec = dot ? (int)strlen(dot + 1) : 0;
    return v;
}

/* Callback of the CSV checker: is cell `c` of data line `cells` a cell
 * the fill may write, and its truth (file units)? */
typedef int (*cell_truth_fn)(const char **cells, size_t n_cells, size_t c, double *truth_v);

typedef struct csvdiff {
    size_t changed, bad_place, bad_text, far, missing_after;
    double max_err;
} csvdiff;

/* Compare an input and an output line by line and cell by cell. `data0`:
 * the lines before it are never data. */
static csvdiff csv_compare(const char *a, size_t na, const char *b, size_t nb, cell_truth_fn fn,
                           int want_dec, double tol)
{
    csvdiff r;
    size_t ia = 0, ib = 0;
    static const char *ca[4096], *cb[4096];
    static size_t la[4096], lb[4096];
    memset(&r, 0, sizeof r);
    while (ia < na || ib < nb) {
        const char *ea = memchr(a + ia, '\n', na - ia), *eb = memchr(b + ib, '\n', nb - ib);
        size_t lna = ea ? (size_t)(ea - (a + ia)) : na - ia;
        size_t lnb = eb ? (size_t)(eb - (b + ib)) : nb - ib;
        if (ia >= na || ib >= nb) {
            r.bad_place++;
            break;
        }
        if (lna != lnb || memcmp(a + ia, b + ib, lna) != 0) {
            size_t nca = split_cells(a + ia, lna, ca, la, 4096);
            size_t ncb = split_cells(b + ib, lnb, cb, lb, 4096);
            size_t c;
            if (nca != ncb) {
                r.bad_place++;
            } else {
                for (c = 0; c < nca; c++) {
                    double tv, v;
                    int dec = -1;
                    if (la[c] == lb[c] && memcmp(ca[c], cb[c], la[c]) == 0)
                        continue;
                    r.changed++;
                    if (!blank_or_nan(ca[c], la[c]) || !fn(ca, nca, c, &tv)) {
                        r.bad_place++;
                        continue;
                    }
                    /* the line end stays the line end */
                    if ((la[c] && ca[c][la[c] - 1] == '\r') !=
                        (lb[c] && cb[c][lb[c] - 1] == '\r')) {
                        r.bad_text++;
                        continue;
                    }
                    v = cell_num(cb[c], lb[c], &dec);
                    if (isnan(v) || (want_dec >= 0 && dec != want_dec)) {
                        r.bad_text++;
                        continue;
                    }
                    if (!isnan(tv)) {
                        if (fabs(v - tv) > r.max_err)
                            r.max_err = fabs(v - tv);
                        if (fabs(v - tv) > tol)
                            r.far++;
                    }
                }
            }
        }
        ia += lna + (ea ? 1 : 0);
        ib += lnb + (eb ? 1 : 0);
    }
    return r;
}

static v12col g_v12[64];

static int v12_truth(const char **cells, size_t n_cells, size_t c, double *tv)
{
    long f;
    double p[3];
    char *end;
    if (n_cells != 2 + 49 || c < 2 || g_v12[c - 2].marker_truth < 0)
        return 0;
    f = strtol(cells[0], &end, 10);
    truth((size_t)g_v12[c - 2].marker_truth, (double)f / RATE, p);
    *tv = p[g_v12[c - 2].axis];
    return 1;
}

/* read, fill (auto), patch: the library path of gelos fill */
static unsigned char *lib_fill_motive(const unsigned char *in, size_t n, size_t *out_n,
                                      gelos_motive_patch_stats *ps, double max_gap)
{
    gelos_motive *m = NULL;
    gelos_take t;
    gelos_diag d;
    gelos_clean_opts o;
    unsigned char *out = NULL;
    gelos_diag_init(&d);
    gelos_clean_opts_default(&o);
    o.max_gap_s = max_gap;
    memset(&t, 0, sizeof t);
    CHECK_OK(gelos_motive_read_mem(in, n, "fixture.csv", &m, &d), &d);
    if (!m)
        return NULL;
    CHECK_OK(gelos_motive_to_take(m, NULL, &t, &d), &d);
    CHECK_OK(gelos_fill_take(&t, &o, GELOS_FILL_AUTO, NULL, NULL, &d), &d);
    CHECK_OK(gelos_motive_patch_mem(in, n, "fixture.csv", &t, &out, out_n, ps, &d), &d);
    gelos_take_free(&t);
    gelos_motive_free(m);
    return out;
}

static void test_v12(const char *eol)
{
    buf clean = {0}, holes = {0};
    unsigned char *out;
    size_t out_n = 0, n_empty = 0;
    gelos_motive_patch_stats ps;
    csvdiff r;
    char in_path[512], out_path[512];
    long f;
    int m;

    v12_columns(g_v12);
    build_v12(&clean, 0, eol);
    build_v12(&holes, 1, eol);
    /* no gap among the markers (the rigid bodies lose nothing either):
     * every byte back */
    out = lib_fill_motive((unsigned char *)clean.p, clean.n, &out_n, &ps, 2.0);
    CHECK(out && out_n == clean.n && memcmp(out, clean.p, clean.n) == 0);
    CHECK(ps.n_missing == 0 && ps.n_cells == 0);
    free(out);
    snprintf(in_path, sizeof in_path, "%s/%s_patch_v12%s.csv", GELOS_TEST_TMP, pfx,
             eol[0] == '\r' ? "_crlf" : "");
    snprintf(out_path, sizeof out_path, "%s/%s_patch_v12_out.csv", GELOS_TEST_TMP, pfx);
    CHECK(write_file(in_path, clean.p, clean.n) == 0);
    out = cli_fill(in_path, out_path, NULL, &out_n);
    if (gelos_bin)
        CHECK_MSG(out && out_n == clean.n && memcmp(out, clean.p, clean.n) == 0,
                  "gelos fill changed a file without gaps (%zu -> %zu bytes)", clean.n, out_n);
    free(out);

    /* gaps: only the empty Marker cells change, to numbers near the truth
     * in the file's 6 decimals */
    for (m = 0; m < 7; m++)
        for (f = 0; f < V12_FRAMES; f++)
            if (!(f >= JUMP_A && f < JUMP_B) &&
                in_gaps(v12_gaps, sizeof v12_gaps / sizeof v12_gaps[0], m, f))
                n_empty += 3;
    n_empty += 1; /* M4's Y at frame 250 */
    out = lib_fill_motive((unsigned char *)holes.p, holes.n, &out_n, &ps, 2.0);
    CHECK(out != NULL);
    if (out) {
        r = csv_compare(holes.p, holes.n, (const char *)out, out_n, v12_truth, 6, 1.0);
        CHECK_MSG(r.changed == n_empty && r.bad_place == 0 && r.bad_text == 0 && r.far == 0,
                  "%zu cells changed of %zu empty, %zu misplaced, %zu badly written, %zu far "
                  "(largest error %.3f mm)",
                  r.changed, n_empty, r.bad_place, r.bad_text, r.far, r.max_err);
        CHECK(ps.n_cells == n_empty);
        /* the rigid-body markers' empty cells are no Marker's: left */
        CHECK(ps.n_missing == (n_empty - 1) / 3 + 1);
        CHECK(ps.n_written == ps.n_missing);
        printf("motive 1.23%s: %zu of %zu empty marker cells filled, largest error %.3f mm\n",
               eol[0] == '\r' ? " CRLF" : "", r.changed, n_empty, r.max_err);
        {
            /* read back: the filled samples as written, the rest bitwise */
            gelos_motive *a = NULL, *b = NULL;
            gelos_diag d;
            size_t i, n_diff = 0;
            gelos_diag_init(&d);
            CHECK_OK(gelos_motive_read_mem(holes.p, holes.n, "a", &a, &d), &d);
            CHECK_OK(gelos_motive_read_mem(out, out_n, "b", &b, &d), &d);
            if (a && b && a->n_frames == b->n_frames && a->n_columns == b->n_columns) {
                for (i = 0; i < a->n_frames * a->n_columns; i++) {
                    double x = a->data[i], y = b->data[i];
                    if (isnan(x) ? !isnan(y) : x != y)
                        n_diff++;
                    if (!isnan(x))
                        CHECK(x == y);
                }
                CHECK(n_diff == n_empty);
                CHECK(a->n_empty == b->n_empty + n_empty);
            } else {
                CHECK(!"the patched file reads with the same layout");
            }
            gelos_motive_free(a);
            gelos_motive_free(b);
        }
    }
    free(out);
    CHECK(write_file(in_path, holes.p, holes.n) == 0);
    out = cli_fill(in_path, out_path, NULL, &out_n);
    if (out) {
        r = csv_compare(holes.p, holes.n, (const char *)out, out_n, v12_truth, 6, 1.0);
        CHECK_MSG(r.changed == n_empty && r.bad_place == 0 && r.bad_text == 0 && r.far == 0,
                  "gelos fill: %zu cells changed of %zu empty, %zu misplaced, %zu badly written, "
                  "%zu far (largest error %.3f mm)",
                  r.changed, n_empty, r.bad_place, r.bad_text, r.far, r.max_err);
    }
    free(out);
    free(clean.p);
    free(holes.p);
}

/* ---- Motive CSV: legacy 1.1 ------------------------------------------------- */

#define LG_FRAMES 500
#define LG_JUMP_A 220
#define LG_JUMP_B 225
/* rigid body A: 3 markers (truth 0..2), B: 2 markers (truth 3, 4) */
static const gap lg_gaps[] = {{1, 40, 52}, {3, 150, 170}, {2, 300, 303}, {4, 226, 236}};
#define LG_B_LOST_A 400 /* B untracked: stale solved positions, NAN point cloud */
#define LG_B_LOST_B 404

static int lg_missing(int m, long f)
{
    return in_gaps(lg_gaps, sizeof lg_gaps / sizeof lg_gaps[0], m, f) ||
           (m >= 3 && f >= LG_B_LOST_A && f < LG_B_LOST_B);
}

static void build_legacy(buf *b, int gaps)
{
    const char *eol = "\r\n";
    long f;
    int r, k;
    bprintf(b, "comment,\"OptiTrack Export Data\"%scomment,\"== fixture\"%srighthanded%s", eol, eol,
            eol);
    bprintf(b, "info,version,1.1%sinfo,framecount,%d%sinfo,rigidbodycount,2%s", eol,
            LG_FRAMES - (LG_JUMP_B - LG_JUMP_A), eol, eol);
    bprintf(b, "rigidbody,\"Body A\",1,3,0.01,0.02,0.03,-0.01,0.00,0.02,0.00,0.01,-0.02%s", eol);
    bprintf(b, "rigidbody,\"Body B\",2,2,0.01,0.00,0.00,-0.01,0.00,0.00%s", eol);
    for (f = 0; f < LG_FRAMES; f++) {
        double t = (double)f / 120.0, p[3];
        int nvis = 0;
        if (f >= LG_JUMP_A && f < LG_JUMP_B)
            continue;
        for (k = 0; k < 5; k++)
            nvis += !(gaps && lg_missing(k, f));
        bprintf(b, "frame,%ld,%.8f,2", f, t);
        for (r = 0; r < 2; r++)
            bprintf(b,
                    ",%d,%.8f,%.8f,%.8f,0.01000000,0.02000000,0.03000000,0.99935000,"
                    "1.00000000,2.00000000,3.00000000",
                    r + 1, 0.1 * r, 0.9, 0.7);
        bprintf(b, ",%d", nvis);
        for (k = 0; k < 5; k++)
            if (!(gaps && lg_missing(k, f))) {
                truth((size_t)k, t, p);
                bprintf(b, ",%.8f,%.8f,%.8f,%d,Body %c-Marker %d", p[0] / 1000, p[1] / 1000,
                        p[2] / 1000, 2 * k, k < 3 ? 'A' : 'B', k < 3 ? k + 1 : k - 2);
            }
        bprintf(b, "%s", eol);
        for (r = 0; r < 2; r++) {
            int first = r == 0 ? 0 : 3, nm = r == 0 ? 3 : 2;
            int since = gaps && r == 1 && f >= LG_B_LOST_A && f < LG_B_LOST_B ? 1 : 0;
            bprintf(b, "rigidbody,%ld,%.8f,\"Body %c\",%d,%d,%d", f, t, 'A' + r, r + 1, since, nm);
            for (k = 0; k < nm; k++) {
                truth((size_t)(first + k), since ? t - 0.01 : t, p);
                bprintf(b, ",%.8f,%.8f,%.8f,%d", p[0] / 1000 + 0.0003, p[1] / 1000, p[2] / 1000,
                        2 * (first + k));
            }
            for (k = 0; k < nm; k++) {
                if (gaps && lg_missing(first + k, f)) {
                    bprintf(b, ",NAN,NAN,NAN");
                } else {
                    truth((size_t)(first + k), t, p);
                    bprintf(b, ",%.8f,%.8f,%.8f", p[0] / 1000, p[1] / 1000, p[2] / 1000);
                }
            }
            for (k = 0; k < nm; k++)
                bprintf(b, ",%d", gaps && lg_missing(first + k, f) ? 0 : 1);
            for (k = 0; k < nm; k++)
                bprintf(b, ",%.8f", 0.9);
            bprintf(b, ",%.8f%s", 0.0004, eol);
        }
    }
}

static int lg_truth(const char **cells, size_t n_cells, size_t c, double *tv)
{
    char id[16];
    long f;
    int nm, first, k, j;
    double p[3];
    if (n_cells < 8 || strncmp(cells[0], "rigidbody,", 10) != 0)
        return 0;
    f = strtol(cells[1], NULL, 10);
    memcpy(id, cells[4], 1);
    id[1] = '\0';
    nm = id[0] == '1' ? 3 : 2;
    first = id[0] == '1' ? 0 : 3;
    if (c < (size_t)(7 + 4 * nm) || c >= (size_t)(7 + 7 * nm))
        return 0; /* only point-cloud positions may change */
    k = (int)(c - 7 - 4 * nm) / 3;
    j = (int)(c - 7 - 4 * nm) % 3;
    truth((size_t)(first + k), (double)f / 120.0, p);
    *tv = p[j] / 1000;
    return 1;
}

static void test_legacy(void)
{
    buf clean = {0}, holes = {0};
    unsigned char *out;
    size_t out_n = 0, n_nan = 0;
    gelos_motive_patch_stats ps;
    csvdiff r;
    long f;
    int m;
    char in_path[512], out_path[512];

    build_legacy(&clean, 0);
    build_legacy(&holes, 1);
    out = lib_fill_motive((unsigned char *)clean.p, clean.n, &out_n, &ps, 2.0);
    CHECK(out && out_n == clean.n && memcmp(out, clean.p, clean.n) == 0);
    free(out);
    snprintf(in_path, sizeof in_path, "%s/%s_patch_legacy.csv", GELOS_TEST_TMP, pfx);
    snprintf(out_path, sizeof out_path, "%s/%s_patch_legacy_out.csv", GELOS_TEST_TMP, pfx);
    CHECK(write_file(in_path, clean.p, clean.n) == 0);
    out = cli_fill(in_path, out_path, NULL, &out_n);
    if (gelos_bin)
        CHECK(out && out_n == clean.n && memcmp(out, clean.p, clean.n) == 0);
    free(out);

    for (m = 0; m < 5; m++)
        for (f = 0; f < LG_FRAMES; f++)
            if (!(f >= LG_JUMP_A && f < LG_JUMP_B) && lg_missing(m, f))
                n_nan += 3;
    out = lib_fill_motive((unsigned char *)holes.p, holes.n, &out_n, &ps, 2.0);
    if (out) {
        /* 0.5 mm in metres, the file's 8 decimals */
        r = csv_compare(holes.p, holes.n, (const char *)out, out_n, lg_truth, 8, 0.0005);
        CHECK_MSG(r.changed == n_nan && r.bad_place == 0 && r.bad_text == 0 && r.far == 0,
                  "%zu cells changed of %zu NAN, %zu misplaced, %zu badly written, %zu far "
                  "(largest error %.6f m)",
                  r.changed, n_nan, r.bad_place, r.bad_text, r.far, r.max_err);
        CHECK(ps.n_written == n_nan / 3);
        printf("motive 1.1: %zu of %zu NAN point-cloud cells filled, largest error %.3f mm\n",
               r.changed, n_nan, 1000 * r.max_err);
    }
    free(out);
    CHECK(write_file(in_path, holes.p, holes.n) == 0);
    out = cli_fill(in_path, out_path, NULL, &out_n);
    if (out) {
        r = csv_compare(holes.p, holes.n, (const char *)out, out_n, lg_truth, 8, 0.0005);
        CHECK_MSG(r.changed == n_nan && r.bad_place == 0 && r.bad_text == 0 && r.far == 0,
                  "gelos fill: %zu cells changed of %zu NAN, %zu misplaced, %zu badly written, "
                  "%zu far",
                  r.changed, n_nan, r.bad_place, r.bad_text, r.far);
    }
    free(out);
    free(clean.p);
    free(holes.p);
}

/* ---- C3D fixtures --------------------------------------------------------- */

#define C3_POINTS 8
#define C3_FRAMES 300
#define C3_ANALOG 2     /* channels */
#define C3_APF 2        /* samples per channel per frame */
#define C3_DATA_BLOCK 6 /* 1-based */

static const gap c3_gaps[] = {{1, 40, 52}, {3, 150, 160}, {5, 200, 203}, {6, 100, 125}};

static void put16(unsigned char *p, unsigned v, int proc)
{
    if (proc == GELOS_C3D_MIPS) {
        p[0] = (unsigned char)(v >> 8);
        p[1] = (unsigned char)v;
    } else {
        p[0] = (unsigned char)v;
        p[1] = (unsigned char)(v >> 8);
    }
}

static unsigned get16(const unsigned char *p, int proc)
{
    return proc == GELOS_C3D_MIPS ? (unsigned)(p[0] << 8 | p[1]) : (unsigned)(p[0] | p[1] << 8);
}

/* IEEE single in the processor's order; DEC: VAX F computed from the value */
static void putf(unsigned char *p, float x, int proc)
{
    uint32_t u;
    if (proc == GELOS_C3D_DEC) {
        int e;
        double mnt;
        if (x == 0) {
            memset(p, 0, 4);
            return;
        }
        mnt = frexp(fabs((double)x), &e); /* x = mnt 2^e, mnt in [0.5, 1) */
        /* VAX: (1 + f/2^23) 2^(E - 129) = 2 mnt 2^(e - 1): E = e + 128 */
        u = (x < 0 ? 0x80000000u : 0) | ((uint32_t)(e + 128) << 23) |
            ((uint32_t)lround((2 * mnt - 1) * 8388608.0) & 0x7fffffu);
        put16(p, u >> 16, GELOS_C3D_INTEL);
        put16(p + 2, u & 0xffffu, GELOS_C3D_INTEL);
        return;
    }
    memcpy(&u, &x, 4);
    if (proc == GELOS_C3D_MIPS) {
        put16(p, u >> 16, proc);
        put16(p + 2, u & 0xffffu, proc);
    } else {
        put16(p, u & 0xffffu, proc);
        put16(p + 2, u >> 16, proc);
    }
}

static float getf(const unsigned char *p, int proc)
{
    uint32_t u;
    float x;
    if (proc == GELOS_C3D_DEC) {
        uint32_t hi = get16(p, GELOS_C3D_INTEL), lo = get16(p + 2, GELOS_C3D_INTEL);
        int e;
        u = hi << 16 | lo;
        e = (int)((u >> 23) & 0xff);
        if (!e)
            return 0;
        x = (float)ldexp(1.0 + (double)(u & 0x7fffff) / 8388608.0, e - 129);
        return (u >> 31) ? -x : x;
    }
    u = proc == GELOS_C3D_MIPS ? get16(p, proc) << 16 | get16(p + 2, proc)
                               : get16(p + 2, proc) << 16 | get16(p, proc);
    memcpy(&x, &u, 4);
    return x;
}

typedef struct pwriter {
    unsigned char *sec;
    size_t n;
    int proc;
    size_t last; /* offset of the last record's 'next' word */
} pwriter;

static void prec_begin(pwriter *w, const char *name, int id, int nchars_sign)
{
    size_t nl = strlen(name);
    w->sec[w->n++] = (unsigned char)(signed char)(nchars_sign * (int)nl);
    w->sec[w->n++] = (unsigned char)(signed char)id;
    memcpy(w->sec + w->n, name, nl);
    w->n += nl;
    w->last = w->n;
    w->n += 2;
}

static void prec_end(pwriter *w, const char *desc)
{
    size_t dl = strlen(desc);
    w->sec[w->n++] = (unsigned char)dl;
    memcpy(w->sec + w->n, desc, dl);
    w->n += dl;
    put16(w->sec + w->last, (unsigned)(w->n - w->last), w->proc);
}

static void pgroup(pwriter *w, const char *name, int id, const char *desc)
{
    prec_begin(w, name, -id, 1);
    prec_end(w, desc);
}

static void pint(pwriter *w, int gid, const char *name, const int *v, size_t n, int arr)
{
    size_t i;
    prec_begin(w, name, gid, 1);
    w->sec[w->n++] = 2;
    w->sec[w->n++] = (unsigned char)(arr ? 1 : 0);
    if (arr)
        w->sec[w->n++] = (unsigned char)n;
    for (i = 0; i < n; i++, w->n += 2)
        put16(w->sec + w->n, (unsigned)(v[i] & 0xffff), w->proc);
    prec_end(w, "");
}

static void pfloat(pwriter *w, int gid, const char *name, const float *v, size_t n, int arr)
{
    size_t i;
    prec_begin(w, name, gid, 1);
    w->sec[w->n++] = 4;
    w->sec[w->n++] = (unsigned char)(arr ? 1 : 0);
    if (arr)
        w->sec[w->n++] = (unsigned char)n;
    for (i = 0; i < n; i++, w->n += 4)
        putf(w->sec + w->n, v[i], w->proc);
    prec_end(w, "");
}

/* n strings of width `len` */
static void pchars(pwriter *w, int gid, const char *name, const char *const *v, size_t n,
                   size_t len)
{
    size_t i, k;
    prec_begin(w, name, gid, -1); /* locked, as some writers do */
    w->sec[w->n++] = (unsigned char)(signed char)-1;
    w->sec[w->n++] = 2;
    w->sec[w->n++] = (unsigned char)len;
    w->sec[w->n++] = (unsigned char)n;
    for (i = 0; i < n; i++)
        for (k = 0; k < len; k++)
            w->sec[w->n++] = (unsigned char)(k < strlen(v[i]) ? v[i][k] : ' ');
    prec_end(w, "");
}

static int c3_missing(int gaps, size_t m, size_t f)
{
    return gaps && in_gaps(c3_gaps, sizeof c3_gaps / sizeof c3_gaps[0], (int)m, (long)f);
}

/* scale > 0: int16 words; < 0: floats. Units metres when `metres`. */
static unsigned char *build_c3d(int proc, double scale, int gaps, int metres, size_t *n_out)
{
    size_t word = scale < 0 ? 4 : 2, frame_words = C3_POINTS * 4 + C3_ANALOG * C3_APF;
    size_t n = (C3_DATA_BLOCK - 1) * 512 + C3_FRAMES * frame_words * word, f, i;
    unsigned char *b = calloc(1, n), *h = b;
    pwriter w = {b + 512, 4, proc, 0};
    double unit = metres ? 1000.0 : 1.0;
    static const char *const labels[C3_POINTS] = {"LASI", "RASI", "LPSI", "RPSI",
                                                  "LKNE", "RKNE", "LANK", "RANK"};
    static const char *const alab[C3_ANALOG] = {"Fz1", "EMG"};
    /* header */
    h[0] = 2;
    h[1] = 0x50;
    put16(h + 2, C3_POINTS, proc);
    put16(h + 4, C3_ANALOG * C3_APF, proc);
    put16(h + 6, 1, proc);
    put16(h + 8, C3_FRAMES, proc);
    put16(h + 10, 10, proc);
    putf(h + 12, (float)scale, proc);
    put16(h + 16, C3_DATA_BLOCK, proc);
    put16(h + 18, C3_APF, proc);
    putf(h + 20, (float)RATE, proc);
    put16(h + 2 * 149, 12345, proc);
    put16(h + 2 * 150, 1, proc);
    putf(h + 2 * 152, 1.5f, proc);
    h[2 * 188] = 1;
    memcpy(h + 2 * 198, "FOOT", 4);
    /* parameters */
    b[512] = 1;
    b[513] = 0x50;
    b[514] = C3_DATA_BLOCK - 2;
    b[515] = (unsigned char)proc;
    {
        int v;
        float fv;
        float sc[C3_ANALOG] = {0.5f, 0.01f}, t2[2] = {0.0f, 1.5f}, gain[3] = {1, 2, 3};
        int off[C3_ANALOG] = {0, 2048};
        const char *units[1] = {metres ? "m" : "mm"}, *ev[1] = {"Foot Strike"}, *ctx[1] = {"Left"},
                   *serial[1] = {"SN-4711"};
        const char *au[C3_ANALOG] = {"N", "V"};
        pgroup(&w, "POINT", 1, "3D points");
        v = C3_POINTS;
        pint(&w, 1, "USED", &v, 1, 0);
        fv = (float)scale;
        pfloat(&w, 1, "SCALE", &fv, 1, 0);
        fv = (float)RATE;
        pfloat(&w, 1, "RATE", &fv, 1, 0);
        v = C3_FRAMES;
        pint(&w, 1, "FRAMES", &v, 1, 0);
        v = C3_DATA_BLOCK;
        pint(&w, 1, "DATA_START", &v, 1, 0);
        pchars(&w, 1, "UNITS", units, 1, strlen(units[0]));
        pchars(&w, 1, "LABELS", labels, C3_POINTS, 4);
        pgroup(&w, "ANALOG", 2, "analog channels");
        v = C3_ANALOG;
        pint(&w, 2, "USED", &v, 1, 0);
        fv = (float)(RATE * C3_APF);
        pfloat(&w, 2, "RATE", &fv, 1, 0);
        pfloat(&w, 2, "SCALE", sc, C3_ANALOG, 1);
        pint(&w, 2, "OFFSET", off, C3_ANALOG, 1);
        fv = 1.0f;
        pfloat(&w, 2, "GEN_SCALE", &fv, 1, 0);
        pchars(&w, 2, "LABELS", alab, C3_ANALOG, 3);
        pchars(&w, 2, "UNITS", au, C3_ANALOG, 1);
        pgroup(&w, "EVENT", 3, "events");
        v = 1;
        pint(&w, 3, "USED", &v, 1, 0);
        {
            /* TIMES is [2][1]: minutes, seconds */
            size_t k;
            prec_begin(&w, "TIMES", 3, 1);
            w.sec[w.n++] = 4;
            w.sec[w.n++] = 2;
            w.sec[w.n++] = 2;
            w.sec[w.n++] = 1;
            for (k = 0; k < 2; k++, w.n += 4)
                putf(w.sec + w.n, t2[k], proc);
            prec_end(&w, "");
        }
        pchars(&w, 3, "LABELS", ev, 1, strlen(ev[0]));
        pchars(&w, 3, "CONTEXTS", ctx, 1, 4);
        pgroup(&w, "VENDOR", 4, "a group no reader knows");
        pchars(&w, 4, "SERIAL", serial, 1, strlen(serial[0]));
        pfloat(&w, 4, "GAIN", gain, 3, 1);
        put16(w.sec + w.last, 0, proc); /* the last record */
    }
    /* data */
    for (f = 0; f < C3_FRAMES; f++) {
        unsigned char *q = b + (C3_DATA_BLOCK - 1) * 512 + f * frame_words * word;
        for (i = 0; i < C3_POINTS; i++, q += 4 * word) {
            double p[3];
            size_t k;
            int miss = c3_missing(gaps, i, f);
            truth(i, (double)f / RATE, p);
            for (k = 0; k < 3; k++) {
                double v = miss ? 0 : p[k] / unit;
                if (word == 2)
                    put16(q + 2 * k, (unsigned)(lround(v / scale) & 0xffff), proc);
                else
                    putf(q + 4 * k, (float)v, proc);
            }
            if (word == 2)
                put16(q + 6, miss ? 0xffffu : 0x0302u, proc);
            else
                putf(q + 12, miss ? -1.0f : (float)0x0302, proc);
        }
        for (i = 0; i < C3_ANALOG * C3_APF; i++, q += word) {
            long raw = (long)((f * 7 + i * 13) % 4096);
            if (word == 2)
                put16(q, (unsigned)raw, proc);
            else
                putf(q, (float)raw, proc);
        }
    }
    *n_out = n;
    return b;
}

typedef struct c3diff {
    size_t bytes_outside, records_changed, records_missing, residual_bad, far;
    double max_err;
} c3diff;

static c3diff c3d_compare(const unsigned char *a, const unsigned char *b, size_t n, int proc,
                          double scale, int gaps, double unit, double tol)
{
    c3diff r;
    size_t word = scale < 0 ? 4 : 2, frame_words = C3_POINTS * 4 + C3_ANALOG * C3_APF;
    size_t data = (C3_DATA_BLOCK - 1) * 512, i, f, k;
    memset(&r, 0, sizeof r);
    for (i = 0; i < n; i++) {
        size_t rel, fr, in_frame, pt;
        if (a[i] == b[i])
            continue;
        if (i < data) {
            r.bytes_outside++;
            continue;
        }
        rel = i - data;
        fr = rel / (frame_words * word);
        in_frame = rel % (frame_words * word);
        pt = in_frame / (4 * word);
        if (pt >= C3_POINTS || !c3_missing(gaps, pt, fr))
            r.bytes_outside++;
    }
    for (f = 0; f < C3_FRAMES; f++)
        for (i = 0; i < C3_POINTS; i++) {
            const unsigned char *q = b + data + (f * frame_words + i * 4) * word;
            double p[3], v;
            if (!c3_missing(gaps, i, f))
                continue;
            r.records_missing++;
            if (memcmp(q, a + (q - b), 4 * word) != 0)
                r.records_changed++;
            truth(i, (double)f / RATE, p);
            for (k = 0; k < 3; k++) {
                v = word == 2 ? (double)(int16_t)get16(q + 2 * k, proc) * scale
                              : (double)getf(q + 4 * k, proc);
                v *= unit;
                if (fabs(v - p[k]) > r.max_err)
                    r.max_err = fabs(v - p[k]);
                if (fabs(v - p[k]) > tol)
                    r.far++;
            }
            if (word == 2 ? get16(q + 6, proc) != 0 : getf(q + 12, proc) != 0.0f)
                r.residual_bad++;
        }
    return r;
}

static unsigned char *lib_fill_c3d(const unsigned char *in, size_t n, size_t *out_n,
                                   gelos_c3d_patch_stats *ps)
{
    gelos_c3d *c = NULL;
    gelos_take t;
    gelos_diag d;
    unsigned char *out = NULL;
    gelos_diag_init(&d);
    memset(&t, 0, sizeof t);
    CHECK_OK(gelos_c3d_read_mem(in, n, "fixture.c3d", &c, &d), &d);
    if (!c)
        return NULL;
    CHECK_OK(gelos_c3d_to_take(c, &t, &d), &d);
    CHECK_OK(gelos_fill_take(&t, NULL, GELOS_FILL_AUTO, NULL, NULL, &d), &d);
    CHECK_OK(gelos_c3d_patch_mem(in, n, "fixture.c3d", NULL, &t, &out, out_n, ps, &d), &d);
    gelos_take_free(&t);
    gelos_c3d_free(c);
    return out;
}

static void test_c3d_fixtures(void)
{
    static const struct {
        int proc;
        double scale;
        int metres;
        const char *name;
    } cases[] = {
        {GELOS_C3D_INTEL, 0.05, 0, "intel_int"}, {GELOS_C3D_INTEL, -0.1, 0, "intel_float"},
        {GELOS_C3D_DEC, 0.05, 0, "dec_int"},     {GELOS_C3D_DEC, -0.1, 1, "dec_float_m"},
        {GELOS_C3D_MIPS, 0.05, 0, "mips_int"},   {GELOS_C3D_MIPS, -0.1, 1, "mips_float_m"},
    };
    size_t ci;
    for (ci = 0; ci < sizeof cases / sizeof cases[0]; ci++) {
        size_t n, out_n = 0, n_missing = 0, f, i;
        unsigned char *clean = build_c3d(cases[ci].proc, cases[ci].scale, 0, cases[ci].metres, &n);
        unsigned char *holes = build_c3d(cases[ci].proc, cases[ci].scale, 1, cases[ci].metres, &n);
        unsigned char *out;
        gelos_c3d_patch_stats ps;
        double unit = cases[ci].metres ? 1000.0 : 1.0;
        /* integer words: a quantum of 0.05 mm on top of the fill's error */
        double tol = 1.0;
        char in_path[512], out_path[512];
        c3diff r;
        for (f = 0; f < C3_FRAMES; f++)
            for (i = 0; i < C3_POINTS; i++)
                n_missing += (size_t)c3_missing(1, i, f);
        out = lib_fill_c3d(clean, n, &out_n, &ps);
        CHECK_MSG(out && out_n == n && memcmp(out, clean, n) == 0, "%s: no gap, bytes changed",
                  cases[ci].name);
        free(out);
        snprintf(in_path, sizeof in_path, "%s/%s_patch_%s.c3d", GELOS_TEST_TMP, pfx,
                 cases[ci].name);
        snprintf(out_path, sizeof out_path, "%s/%s_patch_%s_out.c3d", GELOS_TEST_TMP, pfx,
                 cases[ci].name);
        CHECK(write_file(in_path, clean, n) == 0);
        out = cli_fill(in_path, out_path, NULL, &out_n);
        if (gelos_bin)
            CHECK_MSG(out && out_n == n && memcmp(out, clean, n) == 0,
                      "gelos fill %s: no gap, bytes changed", cases[ci].name);
        free(out);

        out = lib_fill_c3d(holes, n, &out_n, &ps);
        if (out) {
            r = c3d_compare(holes, out, n, cases[ci].proc, cases[ci].scale, 1, unit, tol);
            CHECK_MSG(out_n == n && r.bytes_outside == 0 && r.records_changed == n_missing &&
                          r.residual_bad == 0 && r.far == 0,
                      "%s: %zu bytes changed outside the gaps, %zu of %zu records written, %zu "
                      "residual words not 0, %zu values far (largest error %.3f mm)",
                      cases[ci].name, r.bytes_outside, r.records_changed, n_missing, r.residual_bad,
                      r.far, r.max_err);
            CHECK(ps.n_missing == n_missing && ps.n_written == n_missing);
            printf("c3d %s: %zu of %zu invalid records filled, largest error %.3f mm\n",
                   cases[ci].name, r.records_changed, n_missing, r.max_err);
            {
                /* gelos reads the filled samples back as written */
                gelos_c3d *c = NULL;
                gelos_take t;
                gelos_diag d;
                gelos_diag_init(&d);
                CHECK_OK(gelos_c3d_read_mem(out, out_n, "out", &c, &d), &d);
                if (c) {
                    CHECK_OK(gelos_c3d_to_take(c, &t, &d), &d);
                    CHECK(gelos_take_count_missing(&t) == 0);
                    CHECK(c->n_analog == C3_ANALOG && c->n_events == 1);
                    gelos_take_free(&t);
                }
                gelos_c3d_free(c);
            }
        }
        free(out);
        CHECK(write_file(in_path, holes, n) == 0);
        out = cli_fill(in_path, out_path, NULL, &out_n);
        if (out) {
            r = c3d_compare(holes, out, n, cases[ci].proc, cases[ci].scale, 1, unit, tol);
            CHECK_MSG(out_n == n && r.bytes_outside == 0 && r.records_changed == n_missing &&
                          r.residual_bad == 0 && r.far == 0,
                      "gelos fill %s: %zu bytes outside, %zu of %zu records, %zu far",
                      cases[ci].name, r.bytes_outside, r.records_changed, n_missing, r.far);
        }
        free(out);
        free(clean);
        free(holes);
    }
}

/* ---- real files ------------------------------------------------------------- */

/* The layout from the header alone (independent of the reader): processor,
 * word size, points, analog words, first data byte. */
typedef struct c3layout {
    int proc;
    size_t word, points, analog, data, frame_bytes;
    double scale;
} c3layout;

static int c3d_layout(const unsigned char *b, size_t n, c3layout *l)
{
    size_t pb;
    if (n < 1024 || b[1] != 0x50)
        return -1;
    pb = ((size_t)b[0] - 1) * 512;
    if (pb + 4 > n)
        return -1;
    l->proc = b[pb + 3];
    l->points = get16(b + 2, l->proc);
    l->analog = get16(b + 4, l->proc);
    l->scale = getf(b + 12, l->proc);
    l->word = l->scale < 0 ? 4 : 2;
    l->data = ((size_t)get16(b + 16, l->proc) - 1) * 512;
    l->frame_bytes = (l->points * 4 + l->analog) * l->word;
    return 0;
}

/* 1 when the point record at byte i is marked invalid in `a`. */
static int record_invalid(const unsigned char *a, const c3layout *l, size_t rec)
{
    if (l->word == 2)
        return (int16_t)get16(a + rec + 6, l->proc) < 0;
    return !(getf(a + rec + 12, l->proc) >= 0);
}

static void test_real_c3d(int *ran)
{
    static const char *files[] = {
        "ezc3d_Qualisys.c3d", "ezc3d_Vicon.c3d", "s01_Eb015pi.c3d",     "s01_Eb015pr.c3d",
        "s01_Eb015vi.c3d",    "s01_Eb015vr.c3d", "s02_dec_int.c3d",     "s02_dec_real.c3d",
        "s02_pc_int.c3d",     "s02_sgi_int.c3d", "s03_gait-pig-nz.c3d", "s07_16bitanalog.c3d",
        "s08_TESTBPI.c3d",    "s08_TESTDPI.c3d", "s16_basketball.c3d",  "s29_Facial-Sing.c3d"};
    size_t fi;
    for (fi = 0; fi < sizeof files / sizeof files[0]; fi++) {
        char path[1024], out_path[1024];
        size_t n, out_n = 0, i, outside = 0;
        unsigned char *in, *out;
        c3layout l;
        snprintf(path, sizeof path, "%s/c3d/%s", GELOS_SHARED_DATA, files[fi]);
        if (!(in = tu_slurp(path, &n)))
            continue;
        (*ran)++;
        CHECK(c3d_layout(in, n, &l) == 0);
        snprintf(out_path, sizeof out_path, "%s/%s_patch_real_%s", GELOS_TEST_TMP, pfx, files[fi]);
        out =
            gelos_bin ? cli_fill(path, out_path, NULL, &out_n) : lib_fill_c3d(in, n, &out_n, NULL);
        if (!out) {
            CHECK_MSG(0, "%s: no output", files[fi]);
            free(in);
            continue;
        }
        CHECK(out_n == n);
        for (i = 0; i < n && i < out_n; i++) {
            size_t rel, rec;
            if (in[i] == out[i])
                continue;
            if (i < l.data) {
                outside++;
                continue;
            }
            rel = (i - l.data) % l.frame_bytes;
            rec = i - rel % (4 * l.word);
            if (rel >= l.points * 4 * l.word || !record_invalid(in, &l, rec))
                outside++;
        }
        CHECK_MSG(outside == 0, "%s: %zu bytes changed outside invalid point records", files[fi],
                  outside);
        printf("real %s: only invalid point records changed\n", files[fi]);
        free(in);
        free(out);
    }
}

static double coord(const unsigned char *b, const c3layout *l, size_t rec, size_t k)
{
    return l->word == 2 ? (double)(int16_t)get16(b + rec + 2 * k, l->proc) * l->scale
                        : (double)getf(b + rec + 4 * k, l->proc);
}

/* Samples of one point invalidated on purpose in a real file, filled, and
 * compared with the values that were there. */
static void test_real_c3d_holes(int *ran)
{
    static const char *files[] = {"s02_pc_int.c3d", "s02_sgi_int.c3d", "s02_dec_real.c3d",
                                  "s02_dec_int.c3d"};
    size_t fi;
    for (fi = 0; fi < sizeof files / sizeof files[0]; fi++) {
        char path[1024];
        size_t n, out_n = 0, f, k, n_holes = 0, n_far = 0;
        unsigned char *in, *holed, *out;
        c3layout l;
        double max_err = 0, max_lin = 0;
        snprintf(path, sizeof path, "%s/c3d/%s", GELOS_SHARED_DATA, files[fi]);
        if (!(in = tu_slurp(path, &n)))
            continue;
        (*ran)++;
        CHECK(c3d_layout(in, n, &l) == 0);
        int holed_at[8] = {0};
        holed = malloc(n);
        memcpy(holed, in, n);
        /* point 2 of frames 20..27, where the file has it */
        for (f = 20; f < 28; f++) {
            size_t rec = l.data + f * l.frame_bytes + 2 * 4 * l.word;
            if (rec + 4 * l.word > n || record_invalid(in, &l, rec))
                continue;
            holed_at[f - 20] = 1;
            if (l.word == 2)
                put16(holed + rec + 6, 0xffffu, l.proc);
            else
                putf(holed + rec + 12, -1.0f, l.proc);
            n_holes++;
        }
        CHECK(n_holes > 0);
        out = lib_fill_c3d(holed, n, &out_n, NULL);
        if (out) {
            for (f = 20; f < 28; f++) {
                size_t rec = l.data + f * l.frame_bytes + 2 * 4 * l.word;
                if (!holed_at[f - 20])
                    continue;
                for (k = 0; k < 3; k++) {
                    /* the straight line between the samples around the
                     * holes: the reference a filler should beat */
                    size_t r0 = l.data + 19 * l.frame_bytes + 2 * 4 * l.word;
                    size_t r1 = l.data + 28 * l.frame_bytes + 2 * 4 * l.word;
                    double a = coord(in, &l, rec, k), b = coord(out, &l, rec, k);
                    double u = (double)(f - 19) / 9.0;
                    double lin = (1 - u) * coord(in, &l, r0, k) + u * coord(in, &l, r1, k);
                    if (fabs(a - b) > max_err)
                        max_err = fabs(a - b);
                    if (fabs(a - lin) > max_lin)
                        max_lin = fabs(a - lin);
                }
            }
            (void)n_far;
            CHECK_MSG(max_err <= 1.0 + max_lin,
                      "%s: filled holes up to %.2f mm from the values removed, a straight "
                      "line %.2f mm",
                      files[fi], max_err, max_lin);
            printf("real %s: %zu samples removed and filled, largest error %.2f mm (a "
                   "straight line: %.2f mm)\n",
                   files[fi], n_holes, max_err, max_lin);
        }
        free(out);
        free(holed);
        free(in);
    }
}

static int any_cell(const char **cells, size_t n_cells, size_t c, double *tv)
{
    (void)cells;
    (void)n_cells;
    (void)c;
    *tv = NAN;
    return 1;
}

static void test_real_motive(int *ran)
{
    static const struct {
        const char *file, *opts;
        int dec;
    } files[] = {
        {"pathviewr_motive_example_rigidbodies_v1.23.csv", "", -1},
        {"ha5dzs_test_default_headeronly_v1.23.csv", "", -1},
        {"ha5dzs_test_markers_enabled_v1.23.csv", "", 6},
        {"olin_legacy_rowformat_v1.1.csv", "--max-gap 3", 8},
    };
    size_t fi;
    for (fi = 0; fi < sizeof files / sizeof files[0]; fi++) {
        char path[1024], out_path[1024];
        size_t n, out_n = 0;
        unsigned char *in, *out;
        gelos_motive_patch_stats ps;
        snprintf(path, sizeof path, "%s/optitrack/%s", GELOS_SHARED_DATA, files[fi].file);
        if (!(in = tu_slurp(path, &n)))
            continue;
        (*ran)++;
        snprintf(out_path, sizeof out_path, "%s/%s_patch_real_%s", GELOS_TEST_TMP, pfx,
                 files[fi].file);
        out = gelos_bin ? cli_fill(path, out_path, files[fi].opts, &out_n)
                        : lib_fill_motive(in, n, &out_n, &ps, fi == 3 ? 3.0 : 2.0);
        if (!out) {
            CHECK_MSG(0, "%s: no output", files[fi].file);
            free(in);
            continue;
        }
        if (fi < 2) {
            /* rigid bodies only, or no data column: every byte back */
            CHECK_MSG(out_n == n && memcmp(in, out, n) == 0, "%s changed", files[fi].file);
        } else {
            csvdiff r = csv_compare((const char *)in, n, (const char *)out, out_n, any_cell,
                                    files[fi].dec, 0);
            CHECK_MSG(r.changed > 0 && r.bad_place == 0 && r.bad_text == 0,
                      "%s: %zu cells changed, %zu were not empty, %zu badly written",
                      files[fi].file, r.changed, r.bad_place, r.bad_text);
            printf("real %s: %zu empty cells filled, nothing else changed\n", files[fi].file,
                   r.changed);
        }
        free(out);
        free(in);
    }
}

/* On a capture that is no face (a rigid body's markers), gelos fill speaks
 * of markers, and falls back to splines where the model cannot be learned
 * (524 frames have 8 of the 10 markers, none all 10) instead of refusing. */
static void test_cli_messages(int *ran)
{
    char path[1024], out_path[1024], cmd[4096], text[8192];
    size_t n = 0;
    FILE *p;
    snprintf(path, sizeof path, "%s/optitrack/olin_legacy_rowformat_v1.1.csv", GELOS_SHARED_DATA);
    if (!gelos_bin || !(p = fopen(path, "rb")))
        return;
    fclose(p);
    (*ran)++;
    snprintf(out_path, sizeof out_path, "%s/cli_patch_messages.csv", GELOS_TEST_TMP);
    snprintf(cmd, sizeof cmd, "'%s' fill -v '%s' -o '%s' 2>&1; echo \"exit $?\"", gelos_bin, path,
             out_path);
    p = popen(cmd, "r");
    CHECK(p != NULL);
    if (!p)
        return;
    n = fread(text, 1, sizeof text - 1, p);
    text[n] = '\0';
    pclose(p);
    CHECK_MSG(strstr(text, "exit 0") != NULL, "%s", text);
    CHECK_MSG(strstr(text, "filled by spline instead") != NULL, "%s", text);
    CHECK_MSG(strstr(text, "face") == NULL && strstr(text, "Face") == NULL, "%s", text);
}

/* gelos's own C3D (its GELOS group, flags in GELOS_FLAGS_k channels): the
 * filled samples come back flagged FILLED, every other flag as it was. */
static void test_gelos_c3d_flags(void)
{
    gelos_take t, back;
    gelos_diag d;
    char path[512];
    unsigned char *in, *out;
    size_t n, out_n = 0, f, m, n_filled = 0;
    gelos_c3d_patch_stats ps;
    gelos_c3d *c = NULL;
    gelos_diag_init(&d);
    CHECK_OK(gelos_take_alloc(&t, 300, 6, 0), &d);
    t.rate = RATE;
    for (m = 0; m < 6; m++) {
        char nm[16];
        snprintf(nm, sizeof nm, "P%zu", m);
        CHECK_OK(gelos_take_set_marker_name(&t, m, nm), &d);
    }
    for (f = 0; f < 300; f++)
        for (m = 0; m < 6; m++) {
            double p[3];
            truth(m, (double)f / RATE, p);
            if (!((m == 2 && f >= 40 && f < 52) || (m == 4 && f >= 100 && f < 103)))
                gelos_take_set_sample(&t, f, m, p,
                                      GELOS_SAMPLE_OBSERVED |
                                          (f == 7 && m == 1 ? GELOS_SAMPLE_SPIKE : 0u));
        }
    snprintf(path, sizeof path, "%s/%s_gelos_flags.c3d", GELOS_TEST_TMP, pfx);
    CHECK_OK(gelos_c3d_write_take_path(path, &t, &d), &d);
    in = tu_slurp(path, &n);
    CHECK(in != NULL);
    if (!in) {
        gelos_take_free(&t);
        return;
    }
    out = lib_fill_c3d(in, n, &out_n, &ps);
    CHECK(out && out_n == n && ps.n_written == 15);
    if (out) {
        CHECK_OK(gelos_c3d_read_mem(out, out_n, "back", &c, &d), &d);
        if (c) {
            CHECK_OK(gelos_c3d_to_take(c, &back, &d), &d);
            for (f = 0; f < 300; f++)
                for (m = 0; m < 6; m++) {
                    size_t ix = f * 6 + m;
                    if (t.mask[ix]) {
                        CHECK(back.flags[ix] == t.flags[ix]);
                    } else {
                        CHECK(back.mask[ix] && (back.flags[ix] & GELOS_SAMPLE_FILLED));
                        n_filled++;
                    }
                }
            CHECK(n_filled == 15);
            gelos_take_free(&back);
        }
        gelos_c3d_free(c);
    }
    free(out);
    free(in);
    gelos_take_free(&t);
}

/* A patch that cannot be made writes nothing: a take that is not the
 * file's, a value beyond the file's 16-bit words. */
static void test_refusals(void)
{
    buf csv = {0};
    gelos_motive *m = NULL;
    gelos_take t;
    gelos_diag d;
    gelos_status st;
    char in_path[512], out_path[512];
    unsigned char *c3;
    size_t n, f;
    FILE *probe;

    build_v12(&csv, 1, "\r\n");
    snprintf(in_path, sizeof in_path, "%s/%s_refuse.csv", GELOS_TEST_TMP, pfx);
    snprintf(out_path, sizeof out_path, "%s/%s_refuse_out.csv", GELOS_TEST_TMP, pfx);
    CHECK(write_file(in_path, csv.p, csv.n) == 0);
    remove(out_path);
    gelos_diag_init(&d);
    CHECK_OK(gelos_motive_read_mem(csv.p, csv.n, "x", &m, &d), &d);
    CHECK_OK(gelos_motive_to_take(m, NULL, &t, &d), &d);
    /* an observed sample moved: not this file's take */
    gelos_take_xyz(&t, 0, 0)[1] += 1.0;
    st = gelos_motive_patch_path(in_path, &t, out_path, NULL, &d);
    CHECK(st == GELOS_ERR_INVALID);
    CHECK_MSG(strstr(d.message, "differs") != NULL, "%s", d.message);
    CHECK((probe = fopen(out_path, "rb")) == NULL);
    if (probe)
        fclose(probe);
    gelos_take_free(&t);
    gelos_motive_free(m);
    free(csv.p);

    c3 = build_c3d(GELOS_C3D_INTEL, 0.05, 1, 0, &n);
    snprintf(in_path, sizeof in_path, "%s/%s_refuse.c3d", GELOS_TEST_TMP, pfx);
    snprintf(out_path, sizeof out_path, "%s/%s_refuse_out.c3d", GELOS_TEST_TMP, pfx);
    CHECK(write_file(in_path, c3, n) == 0);
    remove(out_path);
    {
        gelos_c3d *c = NULL;
        gelos_diag_init(&d);
        CHECK_OK(gelos_c3d_read_mem(c3, n, "x", &c, &d), &d);
        CHECK_OK(gelos_c3d_to_take(c, &t, &d), &d);
        gelos_c3d_free(c);
    }
    for (f = 0; f < C3_FRAMES; f++)
        if (c3_missing(1, 1, f)) {
            const double far[3] = {5000.0, 0, 0}; /* 5 m: 100000 quanta of 0.05 mm */
            gelos_take_set_sample(&t, f, 1, far, GELOS_SAMPLE_FILLED);
        }
    st = gelos_c3d_patch_path(in_path, NULL, &t, out_path, NULL, &d);
    CHECK(st == GELOS_ERR_RANGE);
    CHECK_MSG(strstr(d.message, "16-bit") != NULL, "%s", d.message);
    CHECK((probe = fopen(out_path, "rb")) == NULL);
    if (probe)
        fclose(probe);
    gelos_take_free(&t);
    free(c3);

    /* DATA_START (header word 9) pointing at the header itself: the reader
     * takes the frames from byte 0, where the first record's residual word
     * is the header's negative scale, so point 0 of frame 0 reads as missing;
     * filling it would overwrite the header */
    c3 = build_c3d(GELOS_C3D_INTEL, -0.1, 1, 0, &n);
    c3[16] = 1;
    c3[17] = 0;
    {
        gelos_c3d *c = NULL;
        unsigned char *out = NULL;
        size_t out_n = 0, k;
        gelos_diag_init(&d);
        CHECK_OK(gelos_c3d_read_mem(c3, n, "x", &c, &d), &d);
        {
            unsigned w, seen = 0;
            for (w = 0; w < d.n_kept; w++)
                seen |= strstr(d.warn[w], "DATA_START block 1 is the header") != NULL;
            CHECK_MSG(seen, "no warning of DATA_START in the header (%u warnings)", d.n_kept);
        }
        CHECK_OK(gelos_c3d_to_take(c, &t, &d), &d);
        gelos_c3d_free(c);
        CHECK(t.n_frames > 0 && !t.mask[0]);
        for (f = 0; f < t.n_frames; f++)
            for (k = 0; k < t.n_markers; k++)
                if (!t.mask[f * t.n_markers + k]) {
                    const double p[3] = {1.0, 2.0, 3.0};
                    gelos_take_set_sample(&t, f, k, p, GELOS_SAMPLE_FILLED);
                }
        st = gelos_c3d_patch_mem(c3, n, "hdr.c3d", NULL, &t, &out, &out_n, NULL, &d);
        CHECK_MSG(st == GELOS_ERR_FORMAT && out == NULL, "status %d", (int)st);
        CHECK_MSG(strstr(d.message, "point 0 of frame 0 would be filled inside the header") !=
                          NULL &&
                      d.offset == 0,
                  "%s (byte %lld)", d.message, (long long)d.offset);
        gelos_free(out);
        gelos_take_free(&t);
    }
    free(c3);
}

/* test_fill_patch [--real] [GELOS]: the fixtures, or (--real) the shared
 * real files (exit 77 when absent); through `gelos fill` when the binary is
 * given. */
int main(int argc, char **argv)
{
    int ran = 0, real = 0, i;
    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--real") == 0) {
            real = 1;
        } else {
            gelos_bin = argv[i];
            pfx = "cli";
        }
    }
    if (!real) {
        test_v12("\n");
        test_v12("\r\n");
        test_legacy();
        test_c3d_fixtures();
        test_refusals();
        test_gelos_c3d_flags();
    } else {
        test_real_c3d(&ran);
        test_real_c3d_holes(&ran);
        test_real_motive(&ran);
        test_cli_messages(&ran);
        if (!ran) {
            printf("%s absent: the real-file cases are skipped\n", GELOS_SHARED_DATA);
            return TU_SKIP;
        }
    }
    printf("test_fill_patch: %d checks, %d failed\n", tu_checks, tu_failures);
    return tu_failures ? 1 : 0;
}
