/* Files real software writes, each class built here as a fixture: C3D
 * files whose header scale and POINT:SCALE disagree, whose parameters run
 * past their declared blocks, with absurd scales and rates, with points
 * beyond 10 m; Motive CSV exports without a Type row, with an axis row of
 * X only, NUL bytes in the Name row, markers without positions, a cut last
 * row, frame-number jumps, a rate of 1e-300; and a folder with one bad
 * file among good ones. `test_captures --seeds DIR` writes the fixtures
 * for the fuzz smoke tests. */
#include <dirent.h>
#include <stdint.h>
#include <sys/stat.h>
#include <unistd.h>

#include "gelos_c3d.h"
#include "gelos_ingest.h"
#include "gelos_motive.h"
#include "testutil.h"

/* ---- a small Intel C3D writer, independent of io/c3d.c ------------------ */

typedef struct bytes {
    unsigned char *p;
    size_t n, cap;
} bytes;

static void put(bytes *b, const void *v, size_t n)
{
    if (b->n + n > b->cap) {
        b->cap = (b->n + n) * 2 + 1024;
        b->p = realloc(b->p, b->cap);
    }
    memcpy(b->p + b->n, v, n);
    b->n += n;
}

static void put_u8(bytes *b, int v)
{
    unsigned char c = (unsigned char)v;
    put(b, &c, 1);
}

static void put_i16(bytes *b, int v)
{
    unsigned char c[2] = {(unsigned char)(v & 0xff), (unsigned char)((v >> 8) & 0xff)};
    put(b, c, 2);
}

static void put_f32(bytes *b, float f)
{
    uint32_t u;
    unsigned char c[4];
    memcpy(&u, &f, 4);
    for (int i = 0; i < 4; i++)
        c[i] = (unsigned char)(u >> (8 * i));
    put(b, c, 4);
}

typedef struct spec {
    float hdr_scale, par_scale; /* par_scale 0: no POINT:SCALE */
    float hdr_rate, par_rate;   /* par_rate 0: no POINT:RATE */
    int n_points, n_frames;
    int declared_blocks; /* 0: as many as the records use */
    int label_len;
    int data_start_param; /* < 0: none */
    const char *units;    /* NULL: none */
    double base_mm;       /* coordinates around this */
    int float_words;      /* the data as float words (else int16) */
    double data_scale;    /* int16 words = coordinate / data_scale */
    /* out */
    size_t scale_off, rate_off;
} spec;

static void spec_default(spec *s)
{
    memset(s, 0, sizeof *s);
    s->hdr_scale = s->par_scale = -1.0f;
    s->hdr_rate = s->par_rate = 100.0f;
    s->n_points = 3;
    s->n_frames = 5;
    s->label_len = 4;
    s->data_start_param = -2; /* the right one */
    s->units = "mm";
    s->base_mm = 1500;
    s->float_words = 1;
}

/* Coordinate axis k of point i in frame f. */
static double coord(const spec *s, int f, int i, int k)
{
    return (k == 0 ? s->base_mm : k == 1 ? -s->base_mm / 2 : s->base_mm / 3) + 10.0 * i + f;
}

/* One parameter record; returns its offset in the section. */
static size_t record(bytes *b, const char *name, int type, int nd, const int *dims,
                     const void *data, size_t data_len)
{
    size_t at = b->n;
    put_u8(b, (int)strlen(name));
    put_u8(b, 1); /* group POINT */
    put(b, name, strlen(name));
    put_i16(b, 2 + 2 + nd + (int)data_len + 1);
    put_u8(b, type);
    put_u8(b, nd);
    for (int i = 0; i < nd; i++)
        put_u8(b, dims[i]);
    put(b, data, data_len);
    put_u8(b, 0);
    return at;
}

static bytes build_c3d(spec *s)
{
    bytes p = {0}, out = {0};
    unsigned char hdr[512];
    int blocks, data_start, dims[2];
    int16_t v16;
    float vf;
    char *labels;
    /* parameter section */
    put_u8(&p, 1);
    put_u8(&p, 0x50);
    put_u8(&p, 0); /* blocks, set below */
    put_u8(&p, 84);
    put_u8(&p, 5);
    put_u8(&p, -1 & 0xff);
    put(&p, "POINT", 5);
    put_i16(&p, 3);
    put_u8(&p, 0);
    v16 = (int16_t)s->n_points;
    record(&p, "USED", 2, 0, NULL, &v16, 2);
    if (s->par_scale != 0) {
        bytes t = {0};
        put_f32(&t, s->par_scale);
        s->scale_off = 512 + record(&p, "SCALE", 4, 0, NULL, t.p, 4);
        free(t.p);
    }
    if (s->par_rate != 0) {
        bytes t = {0};
        put_f32(&t, s->par_rate);
        s->rate_off = 512 + record(&p, "RATE", 4, 0, NULL, t.p, 4);
        free(t.p);
    }
    v16 = (int16_t)s->n_frames;
    record(&p, "FRAMES", 2, 0, NULL, &v16, 2);
    if (s->units) {
        dims[0] = (int)strlen(s->units);
        record(&p, "UNITS", -1, 1, dims, s->units, strlen(s->units));
    }
    labels = calloc((size_t)s->label_len * (size_t)s->n_points + 1, 1);
    memset(labels, ' ', (size_t)s->label_len * (size_t)s->n_points);
    for (int i = 0; i < s->n_points; i++) {
        char nm[16];
        int k = snprintf(nm, sizeof nm, "P%d", i + 1);
        memcpy(labels + (size_t)i * (size_t)s->label_len, nm, (size_t)k);
    }
    dims[0] = s->label_len;
    dims[1] = s->n_points;
    record(&p, "LABELS", -1, 2, dims, labels, (size_t)s->label_len * (size_t)s->n_points);
    free(labels);
    /* DATA_START last: its value needs the section's size */
    blocks = (int)((p.n + 16 + 511) / 512);
    data_start = 2 + blocks;
    v16 = (int16_t)(s->data_start_param == -2 ? data_start : s->data_start_param);
    if (s->data_start_param != -1) {
        size_t at = record(&p, "DATA_START", 2, 0, NULL, &v16, 2);
        p.p[at + 2 + 10] = 0; /* the last record: 'next' 0 */
        p.p[at + 2 + 11] = 0;
    }
    while (p.n % 512)
        put_u8(&p, 0);
    p.p[2] = (unsigned char)(s->declared_blocks ? s->declared_blocks : blocks);
    /* header */
    memset(hdr, 0, sizeof hdr);
    {
        bytes h = {0};
        put_u8(&h, 2);
        put_u8(&h, 0x50);
        put_i16(&h, s->n_points);
        put_i16(&h, 0);
        put_i16(&h, 1);
        put_i16(&h, s->n_frames);
        put_i16(&h, 0);
        put_f32(&h, s->hdr_scale);
        put_i16(&h, data_start);
        put_i16(&h, 0);
        put_f32(&h, s->hdr_rate);
        memcpy(hdr, h.p, h.n);
        free(h.p);
    }
    put(&out, hdr, 512);
    put(&out, p.p, p.n);
    while (out.n < (size_t)(data_start - 1) * 512)
        put_u8(&out, 0);
    for (int f = 0; f < s->n_frames; f++)
        for (int i = 0; i < s->n_points; i++) {
            for (int k = 0; k < 3; k++) {
                if (s->float_words)
                    put_f32(&out, (float)coord(s, f, i, k));
                else
                    put_i16(&out, (int)lround(coord(s, f, i, k) / s->data_scale));
            }
            if (s->float_words)
                put_f32(&out, 0.0f);
            else
                put_i16(&out, 0);
        }
    vf = 0;
    (void)vf;
    free(p.p);
    return out;
}

static int has_warning(const gelos_diag *d, const char *needle)
{
    for (unsigned i = 0; i < d->n_kept && i < GELOS_DIAG_MAX_WARN; i++)
        if (strstr(d->warn[i], needle))
            return 1;
    return 0;
}

static void show_diag(const char *what, gelos_status st, const gelos_diag *d)
{
    char buf[2048];
    gelos_diag_format(d, buf, sizeof buf);
    printf("  %s: %s%s%s\n", what, gelos_status_str(st), st ? ": " : "", st ? buf : "");
    for (unsigned i = 0; i < d->n_kept && i < GELOS_DIAG_MAX_WARN; i++)
        printf("    warning: %s\n", d->warn[i]);
}

/* Read b with opts; *c NULL on failure. */
static gelos_status read_c3d(const bytes *b, const char *name, const gelos_c3d_read_opts *o,
                             gelos_c3d **c, gelos_diag *d)
{
    gelos_status st;
    gelos_diag_init(d);
    st = gelos_c3d_read_mem_opts(b->p, b->n, name, o, c, d);
    show_diag(name, st, d);
    return st;
}

/* ---- C3D ---------------------------------------------------------------- */

/* The vendor sample: an integer file written with 0.0551 whose POINT:SCALE
 * says 0.0215. Nothing in the data favours either (both keep the face
 * within 10 m), so the header's, as btk keeps it: the coordinates as
 * written, not 0.39 x too small. */
static void test_scale_disagree(void)
{
    spec s;
    bytes b;
    gelos_c3d *c = NULL;
    gelos_diag d;
    gelos_c3d_read_opts o;
    spec_default(&s);
    s.float_words = 0;
    s.hdr_scale = 0.0551f;
    s.par_scale = 0.0215f;
    s.data_scale = 0.0551;
    s.base_mm = 1500;
    b = build_c3d(&s);
    CHECK(read_c3d(&b, "scale_tie.c3d", NULL, &c, &d) == GELOS_OK);
    if (c) {
        CHECK_NEAR(c->points[0], coord(&s, 0, 0, 0), 0.03);
        CHECK_NEAR(c->points[4 * 7 + 1], coord(&s, 2, 1, 1), 0.03);
        CHECK(c->point_scale_from == GELOS_C3D_SCALE_HEADER);
        CHECK(has_warning(&d, "disagree") && has_warning(&d, "--point-scale"));
        gelos_c3d_free(c);
    }
    /* the caller decides: 0.0215 as POINT:SCALE says */
    memset(&o, 0, sizeof o);
    o.point_scale = 0.0215;
    CHECK(read_c3d(&b, "scale_tie.c3d", &o, &c, &d) == GELOS_OK);
    if (c) {
        CHECK_NEAR(c->points[0], coord(&s, 0, 0, 0) * 0.0215 / 0.0551, 0.03);
        CHECK(c->point_scale_from == GELOS_C3D_SCALE_CALLER && has_warning(&d, "given"));
        gelos_c3d_free(c);
    }
    o.point_scale = -1e30;
    CHECK(read_c3d(&b, "scale_tie.c3d", &o, &c, &d) == GELOS_ERR_INVALID && !c);
    free(b.p);

    /* the header's 0.5 would put the points 15 m away; POINT:SCALE's 0.05
     * keeps them at 1.5 m: the parameter, on that evidence */
    spec_default(&s);
    s.float_words = 0;
    s.hdr_scale = 0.5f;
    s.par_scale = 0.05f;
    s.data_scale = 0.05;
    b = build_c3d(&s);
    CHECK(read_c3d(&b, "scale_far.c3d", NULL, &c, &d) == GELOS_OK);
    if (c) {
        CHECK_NEAR(c->points[0], coord(&s, 0, 0, 0), 0.03);
        CHECK(c->point_scale_from == GELOS_C3D_SCALE_EVIDENCE_PARAM);
        CHECK(has_warning(&d, "POINT:SCALE used"));
        gelos_c3d_free(c);
    }
    free(b.p);

    /* opposite signs: the data section holds float words, as the header says */
    spec_default(&s);
    s.hdr_scale = -0.1f;
    s.par_scale = 0.1f;
    b = build_c3d(&s);
    CHECK(read_c3d(&b, "scale_sign.c3d", NULL, &c, &d) == GELOS_OK);
    if (c) {
        CHECK(c->float_data && c->n_frames == 5);
        CHECK_NEAR(c->points[0], coord(&s, 0, 0, 0), 1e-3);
        CHECK(has_warning(&d, "differ in sign"));
        gelos_c3d_free(c);
    }
    free(b.p);
}

/* Parameters running on to block 7 of a section whose header says 3
 * blocks, POINT:DATA_START 0, the header's DATA_START right. */
static void test_param_overrun(void)
{
    spec s;
    bytes b;
    gelos_c3d *c = NULL;
    gelos_diag d;
    char lab[16];
    spec_default(&s);
    s.n_points = 33;
    s.label_len = 80;
    s.declared_blocks = 3;
    s.data_start_param = 0;
    b = build_c3d(&s);
    CHECK(b.p[512 + 2] == 3 && b.p[16] > 7);
    CHECK(read_c3d(&b, "overrun.c3d", NULL, &c, &d) == GELOS_OK);
    if (c) {
        CHECK(c->n_points == 33 && c->n_frames == 5);
        CHECK(strcmp(c->point_labels[32], "P33") == 0);
        CHECK_NEAR(c->points[4 * 32], coord(&s, 0, 32, 0), 1e-3);
        CHECK(has_warning(&d, "run on to block 7"));
        CHECK(gelos_c3d_param_str(gelos_c3d_find_param(c, "POINT", "UNITS"), 0, lab, sizeof lab) ==
                  0 &&
              strcmp(lab, "mm") == 0);
        gelos_c3d_free(c);
    }
    free(b.p);
}

/* A scale of -1e30 and a rate of 1e-40 Hz (a float's 1e-300) are refused
 * at their bytes, not read into 1e26 mm residuals or a 40-digit duration. */
static void test_absurd_values(void)
{
    spec s;
    bytes b;
    gelos_c3d *c = NULL;
    gelos_diag d;
    spec_default(&s);
    s.par_scale = -1e30f;
    b = build_c3d(&s);
    CHECK(read_c3d(&b, "scale_huge.c3d", NULL, &c, &d) == GELOS_ERR_RANGE && !c);
    CHECK_MSG(d.offset == (long long)s.scale_off && strstr(d.message, "POINT:SCALE"),
              "offset %lld, want %zu", d.offset, s.scale_off);
    free(b.p);
    spec_default(&s);
    s.par_rate = 1e-40f;
    b = build_c3d(&s);
    CHECK(read_c3d(&b, "rate_tiny.c3d", NULL, &c, &d) == GELOS_ERR_RANGE && !c);
    CHECK(d.offset == (long long)s.rate_off && strstr(d.message, "POINT:RATE"));
    free(b.p);
    spec_default(&s);
    s.par_rate = 0;
    s.hdr_rate = 1e-40f;
    b = build_c3d(&s);
    CHECK(read_c3d(&b, "rate_tiny_hdr.c3d", NULL, &c, &d) == GELOS_ERR_RANGE && !c);
    CHECK(d.offset == 20);
    free(b.p);
}

/* ---- Motive CSV --------------------------------------------------------- */

static const char *kv =
    "Format Version,1.23,Take Name,t,Capture Frame Rate,100,Export Frame Rate,100,"
    "Total Exported Frames,3,Rotation Type,Quaternion,Length Units,Millimeters,"
    "Coordinate Space,Global\n\n";

static gelos_status read_csv(const char *txt, size_t n, const char *name, gelos_motive **m,
                             gelos_diag *d)
{
    gelos_status st;
    gelos_diag_init(d);
    st = gelos_motive_read_mem(txt, n, name, m, d);
    show_diag(name, st, d);
    return st;
}

static char *csv_of(const char *rows)
{
    char *t = malloc(strlen(kv) + strlen(rows) + 1);
    strcpy(t, kv);
    strcat(t, rows);
    return t;
}

static void expect_csv_error(const char *rows, const char *name, unsigned long line,
                             unsigned long col, const char *needle)
{
    char *t = csv_of(rows);
    gelos_motive *m = NULL;
    gelos_diag d;
    CHECK_MSG(read_csv(t, strlen(t), name, &m, &d) == GELOS_ERR_FORMAT && !m, "%s", name);
    CHECK_MSG(d.line == line && (!col || d.column == col), "%s: at %lu:%lu, want %lu:%lu", name,
              d.line, d.column, line, col);
    CHECK_MSG(strstr(d.message, needle), "%s: \"%s\" lacks \"%s\"", name, d.message, needle);
    gelos_motive_free(m);
    free(t);
}

static void test_motive_broken(void)
{
    static const char nul_rows[] = ",Type,Marker,Marker,Marker\n"
                                   ",Name,Face:Lip\0er,Face:Lip\0er,Face:Lip\0er\n"
                                   ",ID,1,1,1\n,,Position,Position,Position\n"
                                   "Frame,Time (Seconds),X,Y,Z\n0,0,1,2,3\n";
    /* no Type row: today a take of 0 markers, '0.00 % missing' */
    expect_csv_error(",Name,Face:Lip,Face:Lip,Face:Lip\n,ID,1,1,1\n,,Position,Position,Position\n"
                     "Frame,Time (Seconds),X,Y,Z\n0,0,1,2,3\n1,0.01,1,2,3\n",
                     "notype.csv", 3, 1, "Type");
    /* an axis row of X only */
    expect_csv_error(",Type,Marker,Marker,Marker\n,Name,Face:Lip,Face:Lip,Face:Lip\n,ID,1,1,1\n"
                     ",,Position,Position,Position\nFrame,Time (Seconds),X,X,X\n0,0,1,2,3\n",
                     "allx.csv", 7, 4, "found X again");
    /* a header naming 33 markers whose axis row gives none a position */
    {
        char rows[8192], *p = rows;
        p += sprintf(p, ",Type");
        for (int i = 0; i < 99; i++)
            p += sprintf(p, ",Marker");
        p += sprintf(p, "\n,Name");
        for (int i = 0; i < 99; i++)
            p += sprintf(p, ",M%d", i / 3);
        p += sprintf(p, "\n,,");
        for (int i = 0; i < 99; i++)
            p += sprintf(p, "%sPosition", i ? "," : "");
        p += sprintf(p, "\nFrame,Time (Seconds)");
        for (int i = 0; i < 99; i++)
            p += sprintf(p, ",Q");
        p += sprintf(p, "\n0,0");
        for (int i = 0; i < 99; i++)
            p += sprintf(p, ",1");
        sprintf(p, "\n");
        expect_csv_error(rows, "noaxes.csv", 6, 0, "names 33 marker");
    }
    /* NUL bytes in the Name row: the names after them would be lost */
    {
        size_t n = strlen(kv) + sizeof nul_rows - 1;
        char *t = malloc(n);
        gelos_motive *m = NULL;
        gelos_diag d;
        memcpy(t, kv, strlen(kv));
        memcpy(t + strlen(kv), nul_rows, sizeof nul_rows - 1);
        CHECK(read_csv(t, n, "nul.csv", &m, &d) == GELOS_ERR_FORMAT && !m);
        CHECK_MSG(d.line == 4 && d.column == 15 && strstr(d.message, "NUL"), "at %lu:%lu", d.line,
                  d.column);
        free(t);
    }
    /* a rate of 1e-300 */
    {
        const char *t =
            "Format Version,1.23,Export Frame Rate,1e-300\n\n,Type,Marker,Marker,Marker\n"
            ",Name,A,A,A\n,ID,1,1,1\n,,Position,Position,Position\n"
            "Frame,Time (Seconds),X,Y,Z\n0,0,1,2,3\n";
        gelos_motive *m = NULL;
        gelos_diag d;
        CHECK(read_csv(t, strlen(t), "rate.csv", &m, &d) == GELOS_ERR_FORMAT && !m);
        CHECK(d.line == 1 && strstr(d.message, "frame rate"));
    }
}

static const char *good_rows = ",Type,Marker,Marker,Marker\n,Name,Face:Lip,Face:Lip,Face:Lip\n"
                               ",ID,1,1,1\n,,Position,Position,Position\n"
                               "Frame,Time (Seconds),X,Y,Z\n"
                               "0,0.000,1,2,3\n1,0.010,1.5,2.5,3.5\n5,0.050,2,3,4\n";

static void test_motive_sound(void)
{
    gelos_motive *m = NULL;
    gelos_diag d;
    gelos_take t;
    char *txt = csv_of(good_rows);
    size_t n = strlen(txt);
    /* frame numbers jumping from 1 to 5: told with where */
    CHECK(read_csv(txt, n, "jump.csv", &m, &d) == GELOS_OK);
    CHECK(has_warning(&d, "jump.csv:10: frame numbers jump from 1 to 5 (1 jump, 3 frame numbers"));
    gelos_motive_free(m);
    /* cut inside the last row: the complete rows read, with a warning */
    m = NULL;
    CHECK(read_csv(txt, n - 5, "cut.csv", &m, &d) == GELOS_OK);
    if (m) {
        CHECK(m->n_frames == 2 && m->frame[1] == 1);
        CHECK(has_warning(&d, "cut.csv:10: the file ends inside a data row; the 2 complete rows"));
        CHECK(gelos_motive_to_take(m, NULL, &t, &d) == GELOS_OK && t.n_frames == 2);
        gelos_take_free(&t);
        gelos_motive_free(m);
    }
    /* cut inside a number, every cell there */
    m = NULL;
    CHECK(read_csv(txt, n - 2, "cutnum.csv", &m, &d) == GELOS_OK);
    CHECK(m && m->n_frames == 3);
    gelos_motive_free(m);
    free(txt);
    /* a legacy 1.1 export says its real rate */
    {
        char path[1024];
        if (tu_shared_data("optitrack/olin_legacy_rowformat_v1.1.csv", path, sizeof path)) {
            gelos_diag_init(&d);
            m = NULL;
            CHECK_OK(gelos_motive_read_path(path, &m, &d), &d);
            if (m) {
                CHECK_NEAR(gelos_motive_rate(m), 120.0, 1e-9);
                gelos_motive_free(m);
            }
        }
    }
}

/* ---- folders -------------------------------------------------------------- */

static void write_bytes(const char *path, const void *p, size_t n)
{
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL);
    if (f) {
        fwrite(p, 1, n, f);
        fclose(f);
    }
}

typedef struct seen {
    int n, bad;
    char first_bad[2048];
} seen;

static void on_file(void *ud, const char *path, gelos_status st, const gelos_diag *d)
{
    seen *s = ud;
    s->n++;
    (void)path;
    if (st) {
        if (!s->bad)
            gelos_diag_format(d, s->first_bad, sizeof s->first_bad);
        s->bad++;
    }
}

static int exists(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0;
}

static void test_folder(void)
{
    char dir[512], corpus[600], p[2048];
    const char *in[1];
    gelos_ingest_list l;
    gelos_ingest_opts o;
    gelos_ingest_summary sum;
    gelos_diag d;
    gelos_status st;
    seen sn;
    spec s;
    bytes b;
    char *bad = csv_of(",Name,A,A,A\n,ID,1,1,1\n,,Position,Position,Position\n"
                       "Frame,Time (Seconds),X,Y,Z\n0,0,1,2,3\n");
    snprintf(dir, sizeof dir, "%s/captures_folder", GELOS_TEST_TMP);
    snprintf(corpus, sizeof corpus, "%s/captures_corpus", GELOS_TEST_TMP);
    snprintf(p, sizeof p, "rm -rf '%s' '%s' && mkdir -p '%s'", dir, corpus, dir);
    CHECK(system(p) == 0);
    spec_default(&s);
    b = build_c3d(&s);
    snprintf(p, sizeof p, "%s/s1_a.c3d", dir);
    write_bytes(p, b.p, b.n);
    snprintf(p, sizeof p, "%s/s1_c.c3d", dir);
    write_bytes(p, b.p, b.n);
    free(b.p);
    /* court scale: 15 m from the origin, fine for a raw take */
    s.base_mm = 15000;
    b = build_c3d(&s);
    snprintf(p, sizeof p, "%s/s1_d.c3d", dir);
    write_bytes(p, b.p, b.n);
    free(b.p);
    snprintf(p, sizeof p, "%s/s1_b.csv", dir);
    write_bytes(p, bad, strlen(bad));
    free(bad);
    in[0] = dir;
    gelos_diag_init(&d);
    CHECK_OK(gelos_ingest_scan(in, 1, &l, &d), &d);
    memset(&o, 0, sizeof o);
    memset(&sn, 0, sizeof sn);
    o.on_file = on_file;
    o.on_file_ud = &sn;
    /* one bad file: every file reported, nothing written, no folder left */
    gelos_diag_init(&d);
    st = gelos_ingest_run_opts(&l, corpus, &o, NULL, NULL, &sum, &d);
    show_diag("folder", st, &d);
    CHECK(st == GELOS_ERR_FORMAT && sum.n_failed == 1 && sn.n == 4 && sn.bad == 1);
    CHECK_MSG(strstr(sn.first_bad, "s1_b.csv:3:1:"), "%s", sn.first_bad);
    CHECK(strstr(d.path, "s1_b.csv") && d.line == 3);
    CHECK(!exists(corpus));
    CHECK(has_warning(&d, "s1_d.c3d: 15 samples lie beyond 10 m"));
    /* --keep-going: the three good takes written, the run still failed */
    o.keep_going = 1;
    memset(&sn, 0, sizeof sn);
    gelos_diag_init(&d);
    st = gelos_ingest_run_opts(&l, corpus, &o, NULL, NULL, &sum, &d);
    CHECK(st == GELOS_ERR_FORMAT && sum.n_takes == 3 && sum.n_failed == 1 && sn.bad == 1);
    snprintf(p, sizeof p, "%s/takes/s1_c.c3d", corpus);
    CHECK(exists(p));
    snprintf(p, sizeof p, "%s/takes/s1_d.c3d", corpus);
    CHECK(exists(p));
    snprintf(p, sizeof p, "%s/manifest.json", corpus);
    CHECK(exists(p));
    snprintf(p, sizeof p, "%s/takes/s1_b.c3d", corpus);
    CHECK(!exists(p));
    gelos_ingest_list_free(&l);
}

/* Fixtures as files, for the fuzz smoke tests. */
static int write_seeds(const char *dir)
{
    char p[1024];
    spec s;
    bytes b;
    char *t;
    spec_default(&s);
    s.float_words = 0;
    s.hdr_scale = 0.0551f;
    s.par_scale = 0.0215f;
    s.data_scale = 0.0551;
    b = build_c3d(&s);
    snprintf(p, sizeof p, "%s/scale_disagree.c3d", dir);
    write_bytes(p, b.p, b.n);
    free(b.p);
    spec_default(&s);
    s.n_points = 33;
    s.label_len = 80;
    s.declared_blocks = 3;
    s.data_start_param = 0;
    b = build_c3d(&s);
    snprintf(p, sizeof p, "%s/param_overrun.c3d", dir);
    write_bytes(p, b.p, b.n);
    free(b.p);
    t = csv_of(good_rows);
    snprintf(p, sizeof p, "%s/jump_cut.csv", dir);
    write_bytes(p, t, strlen(t) - 5);
    free(t);
    return tu_failures ? 1 : 0;
}

int main(int argc, char **argv)
{
    if (argc == 3 && strcmp(argv[1], "--seeds") == 0)
        return write_seeds(argv[2]);
    test_scale_disagree();
    test_param_overrun();
    test_absurd_values();
    test_motive_broken();
    test_motive_sound();
    test_folder();
    return tu_finish("test_captures");
}
