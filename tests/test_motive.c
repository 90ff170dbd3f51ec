/* Tests of the Motive CSV reader and writer (io/motive_csv.c): the real
 * exports of ../shared/data/optitrack with the values their SOURCES.md
 * states, round trips, format variants, corrupt input and allocation
 * failures. */
#include <stdint.h>

#include "gelos_motive.h"
#include "testutil.h"

/* ---- helpers ------------------------------------------------------------- */

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;

static uint32_t rnd(void)
{
    return (uint32_t)(tu_xorshift64(&rng_state) >> 16); /* bits 16-47 of the state */
}

static double urand(double lo, double hi)
{
    return lo + (hi - lo) * (rnd() / 4294967296.0);
}

typedef struct buf {
    char *p;
    size_t n;
} buf;

/* Whole content written by the take writer into memory. */
static buf write_to_mem(const gelos_take *t, const gelos_motive_write_opts *o)
{
    buf b = {NULL, 0};
    gelos_diag d;
    FILE *f = tmpfile();
    long len;
    gelos_diag_init(&d);
    CHECK(f != NULL);
    if (!f)
        return b;
    CHECK_OK(gelos_motive_write_take_file(f, t, o, &d), &d);
    len = ftell(f);
    rewind(f);
    b.p = malloc((size_t)len + 1);
    b.n = fread(b.p, 1, (size_t)len, f);
    b.p[b.n] = '\0';
    fclose(f);
    return b;
}

static void save_seed(const char *name, const char *p, size_t n)
{
    /* Round-trip outputs double as fuzzing seeds (outside the project). */
    const char *dir = getenv("GELOS_MOTIVE_SEEDS");
    char path[512];
    FILE *f;
    if (!dir)
        return;
    snprintf(path, sizeof path, "%s/%s", dir, name);
    f = fopen(path, "wb");
    if (f) {
        fwrite(p, 1, n, f);
        fclose(f);
    }
}

/* A synthetic take: face markers with NaN holes, rigid-body markers, head
 * pose with some unknown frames. */
static void make_take(gelos_take *t, size_t n_frames, size_t n_face, size_t n_rbm, double rate)
{
    size_t nm = n_face + n_rbm;
    CHECK(gelos_take_alloc(t, n_frames, nm, 1) == GELOS_OK);
    gelos_take_set_str(&t->name, "s1_u003");
    t->rate = rate;
    t->start_time = 17.0 / rate;
    for (size_t k = 0; k < nm; k++) {
        char name[64];
        if (k < n_face)
            snprintf(name, sizeof name, "Face:M%02zu", k);
        else
            snprintf(name, sizeof name, "Head:Marker%zu", k - n_face + 1);
        gelos_take_set_marker_name(t, k, name);
    }
    for (size_t f = 0; f < n_frames; f++) {
        for (size_t k = 0; k < nm; k++) {
            double p[3] = {urand(-900, 900), urand(800, 1900), urand(-900, 900)};
            if (rnd() % 7 == 0)
                continue;
            gelos_take_set_sample(t, f, k, p, GELOS_SAMPLE_OBSERVED);
        }
        if (rnd() % 9) {
            double q[4] = {urand(-1, 1), urand(-1, 1), urand(-1, 1), urand(-1, 1)};
            double p[3] = {urand(-500, 500), urand(1400, 1700), urand(-500, 500)};
            gelos_quat_normalize(q);
            if (q[0] < 0)
                for (int j = 0; j < 4; j++)
                    q[j] = -q[j];
            gelos_take_set_head(t, f, q, p);
        }
    }
}

/* Two takes equal within `tol` mm (and quaternions within 2e-6, up to sign). */
static void check_same_take(const gelos_take *a, const gelos_take *b, double tol, int line)
{
    size_t bad = 0;
    CHECK_MSG(a->n_frames == b->n_frames, "line %d: frames %zu vs %zu", line, a->n_frames,
              b->n_frames);
    CHECK_MSG(a->n_markers == b->n_markers, "line %d: markers %zu vs %zu", line, a->n_markers,
              b->n_markers);
    CHECK_NEAR(a->rate, b->rate, 1e-6);
    CHECK_NEAR(a->start_time, b->start_time, 1e-9);
    CHECK(a->has_head == b->has_head);
    if (a->n_frames != b->n_frames || a->n_markers != b->n_markers)
        return;
    for (size_t k = 0; k < a->n_markers; k++)
        CHECK_MSG(strcmp(a->marker_names[k], b->marker_names[k]) == 0, "line %d: %s vs %s", line,
                  a->marker_names[k], b->marker_names[k]);
    for (size_t s = 0; s < a->n_frames * a->n_markers; s++) {
        if (a->mask[s] != b->mask[s]) {
            bad++;
            continue;
        }
        if (!a->mask[s])
            continue;
        if (b->flags[s] != GELOS_SAMPLE_OBSERVED)
            bad++;
        for (int j = 0; j < 3; j++)
            if (!(fabs(a->xyz[s * 3 + j] - b->xyz[s * 3 + j]) <= tol))
                bad++;
    }
    if (a->has_head && b->has_head) {
        for (size_t f = 0; f < a->n_frames; f++) {
            double dot = 0;
            if (a->head_mask[f] != b->head_mask[f]) {
                bad++;
                continue;
            }
            if (!a->head_mask[f])
                continue;
            for (int j = 0; j < 3; j++)
                if (!(fabs(a->head_pos[f * 3 + j] - b->head_pos[f * 3 + j]) <= tol))
                    bad++;
            for (int j = 0; j < 4; j++)
                dot += a->head_quat[f * 4 + j] * b->head_quat[f * 4 + j];
            if (!(fabs(fabs(dot) - 1) <= 1e-9 + 4e-6))
                bad++;
        }
    }
    CHECK_MSG(bad == 0, "line %d: %zu values differ", line, bad);
}

static char *read_diag_message(const gelos_diag *d)
{
    static char msg[2048];
    gelos_diag_format(d, msg, sizeof msg);
    return msg;
}

/* ---- the shared real files ----------------------------------------------- */

static size_t asset_missing_cells(const gelos_motive *m, size_t a)
{
    size_t n = 0;
    const gelos_motive_asset *as = &m->assets[a];
    for (size_t f = 0; f < m->n_frames; f++)
        for (size_t c = as->first_column; c < as->first_column + as->n_columns; c++)
            if (isnan(gelos_motive_value(m, f, c)))
                n++;
    return n;
}

static const char *meta(const gelos_motive *m, const char *key)
{
    for (size_t i = 0; i < m->n_header; i++)
        if (strcmp(m->header[i].key, key) == 0)
            return m->header[i].value;
    return NULL;
}

static int test_markers_enabled(void)
{
    char path[1024];
    gelos_motive *m = NULL;
    gelos_take t;
    gelos_diag d;
    int all_unlabeled = 1;
    if (!tu_shared_data("optitrack/ha5dzs_test_markers_enabled_v1.23.csv", path, sizeof path))
        return 0;
    gelos_diag_init(&d);
    CHECK_OK(gelos_motive_read_path(path, &m, &d), &d);
    if (!m)
        return 1;
    CHECK(!m->legacy);
    CHECK_NEAR(m->format_version, 1.23, 1e-12);
    CHECK(strcmp(m->take_name, "test") == 0);
    CHECK_NEAR(m->capture_rate, 360, 0);
    CHECK_NEAR(m->export_rate, 360, 0);
    CHECK(m->capture_start_frame == 78593);
    CHECK(m->total_frames == 1353 && m->total_exported == 1353);
    CHECK(m->rotation == GELOS_MOTIVE_ROT_QUATERNION);
    CHECK(m->unit_mm == 1.0 && !m->local);
    CHECK(meta(m, "Capture Start Time") &&
          strcmp(meta(m, "Capture Start Time"), "2023-11-28 10.27.58.765 DU.") == 0);
    CHECK(meta(m, "Take Notes") && strcmp(meta(m, "Take Notes"), "") == 0);
    /* "DU." is Hungarian for p.m. */
    CHECK(strcmp(m->capture_start_iso, "2023-11-28T22:27:58.765") == 0);
    CHECK(m->n_columns == 54);
    CHECK(m->n_assets == 18);
    for (size_t i = 0; i < m->n_assets && i < 18; i++) {
        char want[32];
        snprintf(want, sizeof want, "Unlabeled %zu", 1036 + i);
        CHECK_MSG(strcmp(m->assets[i].name, want) == 0, "%s", m->assets[i].name);
        all_unlabeled &= m->assets[i].kind == GELOS_MOTIVE_MARKER && m->assets[i].unlabeled &&
                         m->assets[i].n_columns == 3 && m->assets[i].pos[0] >= 0;
    }
    CHECK(all_unlabeled);
    CHECK(strcmp(m->assets[0].id, "1A2A8F984BAAD11EE") == 0);
    CHECK(m->n_frames == 1353);
    CHECK(m->frame[0] == 0 && m->frame[1352] == 1352);
    CHECK_NEAR(m->time[1], 0.003, 1e-12);
    CHECK_NEAR(m->time[3], 0.008, 1e-12); /* rounded, not 3/360 */
    CHECK(m->n_empty == 6147);
    CHECK(asset_missing_cells(m, 15) == 1044); /* Unlabeled 1051 */
    CHECK(asset_missing_cells(m, 16) == 1047); /* Unlabeled 1052 */
    CHECK(asset_missing_cells(m, 17) == 4056); /* Unlabeled 1053 */
    CHECK_NEAR(gelos_motive_value(m, 0, 0), 2659.741943, 1e-9);
    CHECK_NEAR(gelos_motive_value(m, 0, 2), -2862.191650, 1e-9);

    CHECK_OK(gelos_motive_to_take(m, NULL, &t, &d), &d);
    CHECK(t.n_frames == 1353 && t.n_markers == 18 && !t.has_head);
    CHECK_NEAR(t.rate, 360, 0);
    CHECK_NEAR(t.start_time, 0, 0);
    CHECK(strcmp(t.name, "test") == 0);
    CHECK(gelos_take_count_missing(&t) == 6147 / 3);
    CHECK(gelos_take_find_marker(&t, "Unlabeled 1053") == 17);
    CHECK(gelos_take_get_meta(&t, "Capture Start Frame") &&
          strcmp(gelos_take_get_meta(&t, "Capture Start Frame"), "78593") == 0);
    CHECK(t.flags[0] == GELOS_SAMPLE_OBSERVED);
    CHECK_OK(gelos_take_validate(&t, &d), &d);
    gelos_take_free(&t);
    gelos_motive_free(m);

    /* the FILE* door gives the same */
    {
        FILE *f = fopen(path, "rb");
        m = NULL;
        CHECK_OK(gelos_motive_read_file(f, "markers.csv", &m, &d), &d);
        CHECK(m && m->n_frames == 1353 && m->n_empty == 6147);
        gelos_motive_free(m);
        fclose(f);
    }
    return 0;
}

static int test_headeronly(void)
{
    char path[1024];
    gelos_motive *m = NULL;
    gelos_take t;
    gelos_diag d;
    if (!tu_shared_data("optitrack/ha5dzs_test_default_headeronly_v1.23.csv", path, sizeof path))
        return 0;
    gelos_diag_init(&d);
    CHECK_OK(gelos_motive_read_path(path, &m, &d), &d);
    if (!m)
        return 1;
    CHECK(m->n_columns == 0 && m->n_assets == 0);
    CHECK(m->n_frames == 1353);
    CHECK(m->frame[1352] == 1352);
    CHECK_NEAR(m->export_rate, 360, 0);
    CHECK_OK(gelos_motive_to_take(m, NULL, &t, &d), &d);
    CHECK(t.n_frames == 1353 && t.n_markers == 0 && !t.has_head);
    gelos_take_free(&t);
    gelos_motive_free(m);
    return 0;
}

static int test_pathviewr(void)
{
    char path[1024];
    gelos_motive *m = NULL;
    gelos_take t;
    gelos_diag d;
    static const char *names[] = {"device02", "device03", "device05"};
    if (!tu_shared_data("optitrack/pathviewr_motive_example_rigidbodies_v1.23.csv", path,
                        sizeof path))
        return 0;
    gelos_diag_init(&d);
    CHECK_OK(gelos_motive_read_path(path, &m, &d), &d);
    if (!m)
        return 1;
    CHECK(strcmp(m->take_name, "sept-18_mixed-group_16-30") == 0);
    CHECK_NEAR(m->export_rate, 100, 0);
    CHECK(m->unit_mm == 1000.0);
    CHECK(m->total_frames == 190951 && m->total_exported == 190951);
    CHECK(m->capture_start_frame == -1); /* key absent in this export */
    CHECK(strcmp(meta(m, "Capture Start Time"), "2019-09-18 04.30.02.695 PM") == 0);
    CHECK(strcmp(m->capture_start_iso, "2019-09-18T16:30:02.695") == 0);
    CHECK(m->n_columns == 24 && m->n_assets == 3);
    for (size_t i = 0; i < 3 && i < m->n_assets; i++) {
        const gelos_motive_asset *a = &m->assets[i];
        CHECK(a->kind == GELOS_MOTIVE_RIGID_BODY && strcmp(a->name, names[i]) == 0);
        CHECK(a->n_columns == 8 && a->first_column == 8 * i);
        CHECK(a->rot[0] == (long)(8 * i) && a->rot[3] == (long)(8 * i + 3));
        CHECK(a->pos[0] == (long)(8 * i + 4) && a->mean_error == (long)(8 * i + 7));
    }
    CHECK(strcmp(m->assets[0].id, "9E207518D8A311E969D7AB6B1FACE49B") == 0);
    CHECK(m->n_frames == 934);
    CHECK(m->frame[0] == 72210 && m->frame[933] == 105100);
    CHECK_NEAR(m->time[0], 722.1, 1e-9);
    CHECK(m->n_empty == 1512);
    CHECK_NEAR(gelos_motive_value(m, 0, 0), 0.134648, 1e-12);
    CHECK_NEAR(gelos_motive_value(m, 0, 1), -0.97705, 1e-12);
    CHECK_NEAR(gelos_motive_value(m, 0, 4), 142.319, 1e-9); /* metres -> mm */
    CHECK_NEAR(gelos_motive_value(m, 0, 7), 0.113, 1e-9);   /* mean error in mm */
    CHECK_NEAR(gelos_motive_value(m, 933, 22), 430.917, 1e-9);

    CHECK_OK(gelos_motive_to_take(m, NULL, &t, &d), &d);
    CHECK(t.has_head && t.n_markers == 0);
    CHECK(t.n_frames == 105100 - 72210 + 1);
    CHECK_NEAR(t.start_time, 722.1, 1e-9);
    CHECK(t.head_mask[0] == 1 && t.head_mask[t.n_frames - 1] == 1);
    CHECK_NEAR(t.head_pos[0], 142.319, 1e-9);
    CHECK_NEAR(t.head_pos[2], 2000.101, 1e-9);
    {
        double q[4] = {0.121543, 0.134648, -0.97705, -0.111668};
        double dot = 0;
        gelos_quat_normalize(q);
        for (int j = 0; j < 4; j++)
            dot += q[j] * t.head_quat[j];
        CHECK_NEAR(fabs(dot), 1, 1e-12);
    }
    CHECK(strcmp(gelos_take_get_meta(&t, "gelos.head_rigid_body"), "device02") == 0);
    CHECK(strcmp(gelos_take_get_meta(&t, "Length Units"), "Meters") == 0);
    CHECK_OK(gelos_take_validate(&t, &d), &d);
    gelos_take_free(&t);

    CHECK_OK(gelos_motive_to_take(m, "device05", &t, &d), &d);
    CHECK(t.has_head && strcmp(gelos_take_get_meta(&t, "gelos.head_rigid_body"), "device05") == 0);
    CHECK_NEAR(t.head_pos[2], 2660.563, 1e-9);
    gelos_take_free(&t);
    gelos_diag_init(&d);
    CHECK(gelos_motive_to_take(m, "nobody", &t, &d) == GELOS_ERR_NOT_FOUND);
    CHECK(strstr(d.message, "nobody") != NULL);
    gelos_motive_free(m);
    return 0;
}

static int test_legacy(void)
{
    char path[1024];
    gelos_motive *m = NULL;
    gelos_take t;
    gelos_diag d;
    size_t missing_pc = 0, head_missing = 0;
    if (!tu_shared_data("optitrack/olin_legacy_rowformat_v1.1.csv", path, sizeof path))
        return 0;
    gelos_diag_init(&d);
    CHECK_OK(gelos_motive_read_path(path, &m, &d), &d);
    if (!m)
        return 1;
    CHECK(m->legacy && m->format_version == 1.1);
    CHECK(m->total_exported == 548 && m->n_frames == 548);
    CHECK_NEAR(m->export_rate, 120, 0);
    CHECK(m->unit_mm == 1000.0);
    CHECK(strcmp(meta(m, "Handedness"), "righthanded") == 0);
    CHECK(strcmp(meta(m, "rigidbodycount"), "1") == 0);
    /* 1 rigid body, its 5 solved markers, its 5 point-cloud markers */
    CHECK(m->n_assets == 11 && m->n_columns == 8 + 5 * 4 + 5 * 3);
    CHECK(m->assets[0].kind == GELOS_MOTIVE_RIGID_BODY &&
          strcmp(m->assets[0].name, "Rigid Body 1") == 0 && strcmp(m->assets[0].id, "1") == 0);
    CHECK(m->assets[1].kind == GELOS_MOTIVE_RIGID_BODY_MARKER &&
          strcmp(m->assets[1].name, "Rigid Body 1:Marker1") == 0);
    CHECK(m->assets[6].kind == GELOS_MOTIVE_MARKER &&
          strcmp(m->assets[6].name, "Rigid Body 1:Marker1") == 0);
    CHECK(m->frame[0] == 0 && m->frame[547] == 547);
    CHECK_NEAR(m->time[547], 4.55833333, 1e-12);
    /* frame 0: x,y,z = -0.01044001,0.90504020,0.70895135; q = 0.43526953,... */
    CHECK_NEAR(gelos_motive_value(m, 0, (size_t)m->assets[0].pos[0]), -10.44001, 1e-9);
    CHECK_NEAR(gelos_motive_value(m, 0, (size_t)m->assets[0].rot[0]), 0.43526953, 1e-12);
    CHECK_NEAR(gelos_motive_value(m, 0, (size_t)m->assets[0].rot[3]), 0.34042403, 1e-12);
    CHECK_NEAR(gelos_motive_value(m, 0, (size_t)m->assets[0].mean_error), 2.306, 1e-9);
    CHECK_NEAR(gelos_motive_value(m, 0, (size_t)m->assets[1].quality), 0.57722825, 1e-12);
    /* the point cloud's NAN,NAN,NAN: 1887 NAN tokens in the file, 3 of them
     * in a comment, so 628 missing point-cloud samples */
    for (size_t a = 6; a < 11; a++)
        for (size_t f = 0; f < m->n_frames; f++)
            missing_pc += isnan(gelos_motive_value(m, f, (size_t)m->assets[a].pos[0]));
    CHECK_MSG(missing_pc == 628, "%zu", missing_pc);
    /* 20 frame rows report no tracked rigid body (frames 266-270, 306-320) */
    CHECK_OK(gelos_motive_to_take(m, NULL, &t, &d), &d);
    CHECK(t.has_head && t.n_frames == 548 && t.n_markers == 10);
    for (size_t f = 0; f < t.n_frames; f++)
        head_missing += !t.head_mask[f];
    CHECK(head_missing == 20 && !t.head_mask[266] && !t.head_mask[320] && t.head_mask[321]);
    CHECK(strcmp(t.marker_names[0], "Rigid Body 1:Marker1") == 0);
    CHECK(strcmp(t.marker_names[5], "Rigid Body 1:Marker1 (2)") == 0);
    CHECK_NEAR(t.rate, 120, 0);
    CHECK_NEAR(t.head_pos[1], 905.0402, 1e-9);
    CHECK_OK(gelos_take_validate(&t, &d), &d);
    gelos_take_free(&t);
    gelos_motive_free(m);
    return 0;
}

/* ---- round trips and variants -------------------------------------------- */

static void test_round_trip(void)
{
    for (int meters = 0; meters < 2; meters++) {
        for (int crlf = 0; crlf < 2; crlf++) {
            gelos_take a, b;
            gelos_motive_write_opts o = {0};
            gelos_diag d;
            gelos_motive *m = NULL;
            buf out;
            char seed[64];
            make_take(&a, 57, 6, 3, 100.0);
            o.meters = meters;
            o.crlf = crlf;
            o.n_rigid_body_markers = 3;
            o.rigid_body_name = "Head";
            out = write_to_mem(&a, &o);
            snprintf(seed, sizeof seed, "roundtrip_m%d_crlf%d.csv", meters, crlf);
            save_seed(seed, out.p, out.n);
            CHECK(strncmp(out.p, "Format Version,1.23,Take Name,s1_u003,", 38) == 0);
            CHECK((strstr(out.p, "\r\n") != NULL) == crlf);
            CHECK(strstr(out.p, meters ? "Length Units,Meters" : "Length Units,Millimeters"));
            gelos_diag_init(&d);
            CHECK_OK(gelos_motive_read_mem(out.p, out.n, "rt.csv", &m, &d), &d);
            CHECK(d.n_warn == 0);
            if (m) {
                CHECK(m->n_assets == 1 + 3 + 6);
                CHECK(m->assets[0].kind == GELOS_MOTIVE_RIGID_BODY &&
                      strcmp(m->assets[0].name, "Head") == 0);
                CHECK(m->assets[1].kind == GELOS_MOTIVE_RIGID_BODY_MARKER &&
                      m->assets[1].quality >= 0);
                CHECK(m->frame[0] == 17);
                CHECK_OK(gelos_motive_to_take(m, NULL, &b, &d), &d);
                check_same_take(&a, &b, meters ? 0.5e-3 + 1e-9 : 0.5e-6 + 1e-9, __LINE__);
                CHECK(strcmp(b.name, "s1_u003") == 0);
                gelos_take_free(&b);
                gelos_motive_free(m);
            }
            free(out.p);
            gelos_take_free(&a);
        }
    }
    /* the path door writes atomically and reads back */
    {
        gelos_take a, b;
        gelos_diag d;
        char path[600];
        snprintf(path, sizeof path, "%s/motive_rt.csv", GELOS_TEST_TMP);
        make_take(&a, 20, 4, 0, 120.0);
        gelos_diag_init(&d);
        CHECK_OK(gelos_motive_write_take_path(path, &a, NULL, &d), &d);
        CHECK_OK(gelos_motive_load_take(path, &b, &d), &d);
        check_same_take(&a, &b, 0.5e-3 + 1e-9, __LINE__);
        gelos_take_free(&b);
        gelos_take_free(&a);
    }
    /* a take without head */
    {
        gelos_take a, b;
        gelos_diag d;
        gelos_motive *m = NULL;
        buf out;
        CHECK(gelos_take_alloc(&a, 3, 1, 0) == GELOS_OK);
        a.rate = 50;
        gelos_take_set_marker_name(&a, 0, "Face, \"odd\" name");
        {
            double p[3] = {1, 2, 3};
            gelos_take_set_sample(&a, 1, 0, p, GELOS_SAMPLE_OBSERVED);
        }
        out = write_to_mem(&a, NULL);
        gelos_diag_init(&d);
        CHECK_OK(gelos_motive_read_mem(out.p, out.n, "nohead.csv", &m, &d), &d);
        if (m) {
            CHECK_OK(gelos_motive_to_take(m, NULL, &b, &d), &d);
            CHECK(strcmp(b.name, "take") == 0);
            gelos_take_set_str(&a.name, "take");
            check_same_take(&a, &b, 1e-6, __LINE__);
            gelos_take_free(&b);
            gelos_motive_free(m);
        }
        free(out.p);
        gelos_take_free(&a);
    }
}

/* A hand-made 1.2x text in the style of a real export. */
static const char *small_csv =
    "Format Version,1.23,Take Name,small,Take Notes,,Capture Frame Rate,100.000000,"
    "Export Frame Rate,100.000000,Capture Start Time,2024-03-05 02.15.00.000 오후,"
    "Total Frames in Take,3,Total Exported Frames,3,Rotation Type,Quaternion,"
    "Length Units,Millimeters,Coordinate Space,Global\n"
    "\n"
    ",Type,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,"
    "Rigid Body,Marker,Marker,Marker\n"
    ",Name,Head,Head,Head,Head,Head,Head,Head,Head,Face:LipUpper,Face:LipUpper,Face:LipUpper\n"
    ",ID,1,1,1,1,1,1,1,1,2,2,2\n"
    ",,Rotation,Rotation,Rotation,Rotation,Position,Position,Position,Mean Marker Error,"
    "Position,Position,Position\n"
    "Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,,X,Y,Z\n"
    "5,0.050000,0,0,0,1,10,20,30,0.1,1.5,2.5,3.5\n"
    "6,0.060000,0,0,0,1,10,20,30,0.1,,,\n"
    "7,0.070000,0,0,0,1,10,20,30,0.1,1.7,2.7,3.7\n";

/* Replace every "\n" of s by "\r\n" (fresh string). */
static char *to_crlf(const char *s)
{
    size_t n = strlen(s), k = 0;
    char *o = malloc(2 * n + 1);
    for (size_t i = 0; i < n; i++) {
        if (s[i] == '\n')
            o[k++] = '\r';
        o[k++] = s[i];
    }
    o[k] = '\0';
    return o;
}

static void test_variants(void)
{
    gelos_diag d;
    gelos_motive *m = NULL;
    gelos_take t;
    char *crlf = to_crlf(small_csv);
    size_t bom_n = strlen(small_csv) + 3;
    char *bom = malloc(bom_n + 1);
    memcpy(bom, "\xEF\xBB\xBF", 3);
    memcpy(bom + 3, small_csv, strlen(small_csv) + 1);

    const char *texts[] = {small_csv, crlf, bom};
    size_t lens[] = {strlen(small_csv), strlen(crlf), bom_n};
    for (int v = 0; v < 3; v++) {
        gelos_diag_init(&d);
        m = NULL;
        CHECK_OK(gelos_motive_read_mem(texts[v], lens[v], "small.csv", &m, &d), &d);
        if (!m)
            continue;
        CHECK(strcmp(m->header[0].key, "Format Version") == 0);
        CHECK(strcmp(meta(m, "Capture Start Time"), "2024-03-05 02.15.00.000 오후") == 0);
        CHECK(strcmp(m->capture_start_iso, "2024-03-05T14:15:00.000") == 0);
        CHECK(m->n_frames == 3 && m->n_empty == 3);
        CHECK_OK(gelos_motive_to_take(m, NULL, &t, &d), &d);
        CHECK(t.n_markers == 1 && strcmp(t.marker_names[0], "Face:LipUpper") == 0);
        CHECK(t.has_head && t.head_mask[1] && t.mask[0] && !t.mask[1] && t.mask[2]);
        CHECK_NEAR(t.start_time, 0.05, 1e-12);
        CHECK_NEAR(t.xyz[6], 1.7, 1e-12);
        CHECK(strcmp(t.name, "small") == 0);
        gelos_take_free(&t);
        gelos_motive_free(m);
    }
    free(crlf);
    free(bom);

    /* keys in another order, some absent, others unknown; Centimeters */
    {
        const char *txt =
            "Length Units,Centimeters,Export Frame Rate,50,Format Version,1.25,Take Name,"
            "\"a, b\",New Key,42,Coordinate Space,Global\n\n"
            ",Type,Marker,Marker,Marker\n,Name,M1,M1,M1\n,ID,1,1,1\n,Parent,,,\n"
            ",,Position,Position,Position\nFrame,Time (Seconds),X,Y,Z\n"
            "0,0,1,2,3\n1,0.02,4,5,6\n";
        gelos_diag_init(&d);
        m = NULL;
        CHECK_OK(gelos_motive_read_mem(txt, strlen(txt), "order.csv", &m, &d), &d);
        if (m) {
            CHECK(strcmp(m->take_name, "a, b") == 0);
            CHECK(m->unit_mm == 10.0 && m->export_rate == 50 && m->capture_rate == 0);
            CHECK_NEAR(m->format_version, 1.25, 1e-12);
            CHECK(strcmp(meta(m, "New Key"), "42") == 0);
            CHECK_NEAR(gelos_motive_value(m, 1, 2), 60, 1e-12);
            CHECK_OK(gelos_motive_to_take(m, NULL, &t, &d), &d);
            CHECK(t.rate == 50 && t.n_markers == 1 && !t.has_head);
            gelos_take_free(&t);
            gelos_motive_free(m);
        }
    }
    /* unlabeled markers without data are dropped; rigid body markers,
     * bones and bone markers */
    {
        const char *txt =
            "Format Version,1.25,Export Frame Rate,100,Length Units,Meters\n\n"
            ",Type,Marker,Marker,Marker,Marker,Marker,Marker,Rigid Body Marker,"
            "Rigid Body Marker,Rigid Body Marker,Rigid Body Marker,Bone,Bone,Bone,Bone,"
            "Bone,Bone,Bone,Bone Marker,Bone Marker,Bone Marker\n"
            ",Name,Unlabeled 1000,Unlabeled 1000,Unlabeled 1000,Unlabeled 1001,"
            "Unlabeled 1001,Unlabeled 1001,RB:M1,RB:M1,RB:M1,RB:M1,Skel:Hip,Skel:Hip,Skel:Hip,"
            "Skel:Hip,Skel:Hip,Skel:Hip,Skel:Hip,Skel:HipM,Skel:HipM,Skel:HipM\n"
            ",Parent,,,,,,,,,,,,,,,,,,Skel:Hip,Skel:Hip,Skel:Hip\n"
            ",,Position,Position,Position,Position,Position,Position,Position,Position,"
            "Position,Marker Quality,Rotation,Rotation,Rotation,Rotation,Position,Position,"
            "Position,Position,Position,Position\n"
            "Frame,Time (Seconds),X,Y,Z,X,Y,Z,X,Y,Z,,X,Y,Z,W,X,Y,Z,X,Y,Z\n"
            "0,0,,,,1,1,1,0.5,0.5,0.5,0.9,0,0,0,1,0,1,0,0.1,0.2,0.3\n";
        gelos_diag_init(&d);
        m = NULL;
        CHECK_OK(gelos_motive_read_mem(txt, strlen(txt), "kinds.csv", &m, &d), &d);
        if (m) {
            CHECK(m->n_assets == 5);
            CHECK(m->assets[2].kind == GELOS_MOTIVE_RIGID_BODY_MARKER && m->assets[2].quality == 9);
            CHECK(m->assets[3].kind == GELOS_MOTIVE_BONE && m->assets[3].rot[3] == 13);
            CHECK(m->assets[4].kind == GELOS_MOTIVE_BONE_MARKER &&
                  strcmp(m->assets[4].parent, "Skel:Hip") == 0);
            CHECK_OK(gelos_motive_to_take(m, NULL, &t, &d), &d);
            CHECK(t.n_markers == 3 && !t.has_head);
            CHECK(t.n_markers == 3 && strcmp(t.marker_names[0], "RB:M1") == 0 &&
                  strcmp(t.marker_names[1], "Skel:HipM") == 0 &&
                  strcmp(t.marker_names[2], "Unlabeled 1001") == 0);
            CHECK_NEAR(t.xyz[0], 500, 1e-9);
            gelos_take_free(&t);
            gelos_motive_free(m);
        }
    }
}

static void test_start_times(void)
{
    static const char *in[] = {"2019-09-18 12.05.00.100 AM", "2019-09-18 12.05.00.100 下午",
                               "2019-09-18 07.05.00 上午",   "2019-09-18 11.59.59.999 午後",
                               "2019-09-18 23.05.00.000",    "2019-09-18 01.00.00.000 오전",
                               "18/09/2019 1:00 PM"};
    static const char *want[] = {"2019-09-18T00:05:00.100",
                                 "2019-09-18T12:05:00.100",
                                 "2019-09-18T07:05:00",
                                 "2019-09-18T23:59:59.999",
                                 "2019-09-18T23:05:00.000",
                                 "2019-09-18T01:00:00.000",
                                 ""};
    for (int i = 0; i < 7; i++) {
        char txt[512];
        gelos_motive *m = NULL;
        gelos_diag d;
        gelos_take t;
        snprintf(txt, sizeof txt,
                 "Format Version,1.23,Export Frame Rate,100,Capture Start Time,%s\n\n,Type\n"
                 ",Name\n,ID\n,\nFrame,Time (Seconds)\n0,0\n",
                 in[i]);
        gelos_diag_init(&d);
        CHECK_OK(gelos_motive_read_mem(txt, strlen(txt), "st.csv", &m, &d), &d);
        if (!m)
            continue;
        CHECK_MSG(strcmp(m->capture_start_iso, want[i]) == 0, "%s -> %s", in[i],
                  m->capture_start_iso);
        CHECK((d.n_warn > 0) == (want[i][0] == 0));
        CHECK_OK(gelos_motive_to_take(m, NULL, &t, &d), &d);
        if (want[i][0])
            CHECK(strcmp(gelos_take_get_meta(&t, "gelos.capture_start"), want[i]) == 0);
        gelos_take_free(&t);
        gelos_motive_free(m);
    }
}

/* Independent Euler -> matrix: R = R_a R_b R_c for the order "abc". */
static void axis_matrix(char ax, double deg, double r[9])
{
    double a = deg * 3.14159265358979323846 / 180.0, c = cos(a), s = sin(a);
    memset(r, 0, 9 * sizeof *r);
    if (ax == 'X') {
        r[0] = 1;
        r[4] = c;
        r[5] = -s;
        r[7] = s;
        r[8] = c;
    } else if (ax == 'Y') {
        r[4] = 1;
        r[0] = c;
        r[2] = s;
        r[6] = -s;
        r[8] = c;
    } else {
        r[8] = 1;
        r[0] = c;
        r[1] = -s;
        r[3] = s;
        r[4] = c;
    }
}

static void matmul(const double a[9], const double b[9], double o[9])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            o[i * 3 + j] = 0;
            for (int k = 0; k < 3; k++)
                o[i * 3 + j] += a[i * 3 + k] * b[k * 3 + j];
        }
}

static void test_euler(void)
{
    static const char *orders[] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};
    for (int o = 0; o < 6; o++) {
        char txt[4096];
        size_t k;
        double ang[5][3];
        gelos_diag d;
        gelos_motive *m = NULL;
        gelos_take t;
        k = (size_t)snprintf(txt, sizeof txt,
                             "Format Version,1.23,Export Frame Rate,100,Rotation Type,%s,"
                             "Length Units,Millimeters\n\n"
                             ",Type,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,"
                             "Rigid Body,Rigid Body\n,Name,H,H,H,H,H,H,H\n"
                             ",,Rotation,Rotation,Rotation,Position,Position,Position,"
                             "Mean Marker Error\nFrame,Time (Seconds),X,Y,Z,X,Y,Z,\n",
                             orders[o]);
        for (int f = 0; f < 5; f++) {
            for (int j = 0; j < 3; j++)
                ang[f][j] = urand(-170, 170);
            ang[f][(o + f) % 3] = urand(-80, 80);
            k += (size_t)snprintf(txt + k, sizeof txt - k, "%d,%.6f,%.6f,%.6f,%.6f,1,2,3,0\n", f,
                                  f / 100.0, ang[f][0], ang[f][1], ang[f][2]);
        }
        gelos_diag_init(&d);
        CHECK_OK(gelos_motive_read_mem(txt, k, "euler.csv", &m, &d), &d);
        if (!m)
            continue;
        CHECK(m->rotation == (gelos_motive_rotation)(GELOS_MOTIVE_ROT_XYZ + o));
        CHECK(m->assets[0].rot[3] == -1 && m->assets[0].rot[2] == 2);
        CHECK_OK(gelos_motive_to_take(m, NULL, &t, &d), &d);
        CHECK(t.has_head);
        for (int f = 0; f < 5 && t.has_head; f++) {
            double ra[9], rb[9], rc[9], tmp[9], want[9], got[9], err = 0;
            const char *ord = orders[o];
            axis_matrix(ord[0], ang[f][ord[0] - 'X'], ra);
            axis_matrix(ord[1], ang[f][ord[1] - 'X'], rb);
            axis_matrix(ord[2], ang[f][ord[2] - 'X'], rc);
            matmul(ra, rb, tmp);
            matmul(tmp, rc, want);
            gelos_quat_to_matrix(t.head_quat + 4 * f, got);
            for (int j = 0; j < 9; j++)
                err = fmax(err, fabs(want[j] - got[j]));
            CHECK_MSG(err < 1e-7, "order %s frame %d: error %g", ord, f, err);
        }
        gelos_take_free(&t);
        gelos_motive_free(m);
    }
}

/* ---- corrupt input ------------------------------------------------------- */

static void expect_error(const char *txt, gelos_status want, unsigned long line, unsigned long col,
                         const char *needle, int at)
{
    gelos_diag d;
    gelos_motive *m = NULL;
    gelos_status st;
    gelos_diag_init(&d);
    st = gelos_motive_read_mem(txt, strlen(txt), "bad.csv", &m, &d);
    CHECK_MSG(st == want, "line %d: status %s, want %s (%s)", at, gelos_status_str(st),
              gelos_status_str(want), read_diag_message(&d));
    CHECK(m == NULL);
    CHECK_MSG(d.line == line && (col == 0 || d.column == col), "line %d: at %lu:%lu, want %lu:%lu",
              at, d.line, d.column, line, col);
    CHECK_MSG(!needle || strstr(read_diag_message(&d), needle), "line %d: \"%s\" lacks \"%s\"", at,
              read_diag_message(&d), needle ? needle : "");
    gelos_motive_free(m);
}

static char *replace_once(const char *s, const char *from, const char *to)
{
    const char *hit = strstr(s, from);
    size_t n = strlen(s) - strlen(from) + strlen(to);
    char *o = malloc(n + 1);
    size_t pre = (size_t)(hit - s);
    memcpy(o, s, pre);
    memcpy(o + pre, to, strlen(to));
    strcpy(o + pre + strlen(to), hit + strlen(from));
    return o;
}

static void test_corrupt(void)
{
    char *t;
    /* a garbage number: file:line:col and the column's name */
    t = replace_once(small_csv, "1.7,2.7", "1.2.3,2.7");
    expect_error(t, GELOS_ERR_FORMAT, 10, 33,
                 "bad.csv:10:33: expected a number in column 'Face:LipUpper X' (column 11), "
                 "found \"1.2.3\"",
                 __LINE__);
    free(t);
    t = replace_once(small_csv, "0,0,0,1,10,20,30,0.1,,,", "0,0,0,1,10,20,30,0.1,,,,,");
    free(t);
    t = replace_once(small_csv, "0,0,0,1,10,20,30,0.1,,,", "0,0,0,1,10,20,30,0.1,,,,7");
    expect_error(t, GELOS_ERR_FORMAT, 9, 0, "the header describes", __LINE__);
    free(t);
    t = replace_once(small_csv, "0,0,0,1,10,20,30,0.1,,,", "0,0,0,1,10,20,30,0.1,,");
    expect_error(t, GELOS_ERR_FORMAT, 9, 0, "expected 13 cells", __LINE__);
    free(t);
    t = replace_once(small_csv, "6,0.06", "x6,0.06");
    expect_error(t, GELOS_ERR_FORMAT, 9, 1, "frame number", __LINE__);
    free(t);
    t = replace_once(small_csv, "6,0.06", "4,0.06");
    expect_error(t, GELOS_ERR_FORMAT, 9, 1, "must increase", __LINE__);
    free(t);
    t = replace_once(small_csv, "Export Frame Rate,100.000000", "Export Frame Rate,1e400");
    expect_error(t, GELOS_ERR_FORMAT, 1, 0, "frame rate", __LINE__);
    free(t);
    t = replace_once(small_csv, "Export Frame Rate,100.000000", "Export Frame Rate,-100");
    expect_error(t, GELOS_ERR_FORMAT, 1, 0, "found \"-100\"", __LINE__);
    free(t);
    t = replace_once(small_csv, "Total Exported Frames,3",
                     "Total Exported Frames,99999999999999999999");
    expect_error(t, GELOS_ERR_FORMAT, 1, 0, "frame count", __LINE__);
    free(t);
    t = replace_once(small_csv, "Rotation Type,Quaternion", "Rotation Type,Axis-Angle");
    expect_error(t, GELOS_ERR_UNSUPPORTED, 1, 0, "Rotation Type", __LINE__);
    free(t);
    t = replace_once(small_csv, "Length Units,Millimeters", "Length Units,Furlongs");
    expect_error(t, GELOS_ERR_UNSUPPORTED, 1, 0, "Furlongs", __LINE__);
    free(t);
    t = replace_once(small_csv, ",ID,1,1", ",ID,\"1,1");
    expect_error(t, GELOS_ERR_FORMAT, 5, 0, "quoted", __LINE__);
    free(t);
    t = replace_once(small_csv, "Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,,X,Y,Z\n", "");
    expect_error(t, GELOS_ERR_FORMAT, 7, 1, "expected a column description row", __LINE__);
    free(t);
    expect_error("", GELOS_ERR_TRUNCATED, 0, 0, "empty", __LINE__);
    /* a NULL diagnostic is allowed */
    {
        gelos_motive *m = NULL;
        CHECK(gelos_motive_read_mem("x", 1, NULL, &m, NULL) == GELOS_ERR_FORMAT && !m);
        CHECK(gelos_motive_read_mem(small_csv, 60, NULL, &m, NULL) == GELOS_ERR_TRUNCATED);
    }
    /* an unknown column type and quantity are kept with a warning */
    {
        const char *txt = "Format Version,1.23,Export Frame Rate,10\n\n,Type,Force Plate,Marker,"
                          "Marker,Marker,Marker\n,Name,FP,M,M,M,M\n,,Fz,Position,Position,"
                          "Position,Size\nFrame,Time (Seconds),,X,Y,Z,\n0,0,5,1,2,3,0.01\n";
        gelos_motive *m = NULL;
        gelos_diag d;
        gelos_take tk;
        gelos_diag_init(&d);
        CHECK_OK(gelos_motive_read_mem(txt, strlen(txt), "other.csv", &m, &d), &d);
        if (m) {
            CHECK(d.n_warn == 2 && m->n_assets == 2 && m->assets[0].kind == GELOS_MOTIVE_OTHER);
            CHECK(m->columns[4].quantity == GELOS_MOTIVE_Q_OTHER);
            CHECK_OK(gelos_motive_to_take(m, NULL, &tk, &d), &d);
            CHECK(tk.n_markers == 1);
            gelos_take_free(&tk);
            gelos_motive_free(m);
        }
    }
    expect_error("hello,world\n", GELOS_ERR_FORMAT, 1, 1, "expected a Motive CSV export", __LINE__);
    expect_error("Format Version,1.23\n\n,Type,Marker\n", GELOS_ERR_TRUNCATED, 4, 0, "Frame,Time",
                 __LINE__);
    expect_error("info,version,1.1\nframe,0,0,5,1\n", GELOS_ERR_FORMAT, 2, 0, "rigid body count",
                 __LINE__);
    expect_error("info,version,1.1\nframe,0,0,0,1,1,2,3,4\n", GELOS_ERR_FORMAT, 2, 0,
                 "expected 10 cells", __LINE__);

    /* an absurd jump of frame numbers: read, but to_take refuses */
    {
        const char *txt = "Format Version,1.23,Export Frame Rate,100\n\n,Type,Marker,Marker,"
                          "Marker\n,Name,A,A,A\n,,Position,Position,Position\n"
                          "Frame,Time,X,Y,Z\n0,0,1,2,3\n2000000000,20000000,1,2,3\n";
        gelos_motive *m = NULL;
        gelos_take tk;
        gelos_diag d;
        gelos_diag_init(&d);
        CHECK_OK(gelos_motive_read_mem(txt, strlen(txt), "jump.csv", &m, &d), &d);
        if (m) {
            CHECK(gelos_motive_to_take(m, NULL, &tk, &d) == GELOS_ERR_RANGE);
            CHECK(tk.xyz == NULL);
            gelos_motive_free(m);
        }
    }

    /* truncation at random points and random byte damage: an error with a
     * line number or success, never a crash */
    {
        gelos_take a;
        gelos_motive_write_opts o = {0};
        buf out;
        size_t bad_loc = 0;
        make_take(&a, 30, 5, 2, 100.0);
        o.meters = 1;
        o.n_rigid_body_markers = 2;
        out = write_to_mem(&a, &o);
        for (int it = 0; it < 400; it++) {
            size_t cut = rnd() % out.n;
            char *copy = malloc(out.n + 1);
            gelos_motive *m = NULL;
            gelos_diag d;
            gelos_status st;
            gelos_take tk;
            memcpy(copy, out.p, out.n);
            if (it % 2) {
                int nd = 1 + (int)(rnd() % 4);
                for (int j = 0; j < nd; j++)
                    copy[rnd() % out.n] = "x.,-\"\n\r9e \0"[rnd() % 12];
                cut = out.n;
            }
            gelos_diag_init(&d);
            st = gelos_motive_read_mem(copy, cut, "cut.csv", &m, &d);
            if (st == GELOS_OK) {
                CHECK(m != NULL);
                if (gelos_motive_to_take(m, NULL, &tk, &d) == GELOS_OK)
                    gelos_take_free(&tk);
            } else {
                CHECK(m == NULL);
                if (st != GELOS_ERR_TRUNCATED && d.line == 0)
                    bad_loc++;
                if (d.line == 0)
                    fprintf(stderr, "no line: %s\n", read_diag_message(&d));
            }
            gelos_motive_free(m);
            free(copy);
        }
        CHECK_MSG(bad_loc == 0, "%zu errors without a line", bad_loc);
        free(out.p);
        gelos_take_free(&a);
    }
}

/* ---- allocation failures ------------------------------------------------- */

static long fail_at = -1, alloc_count = 0;

static void *fail_malloc(size_t n, void *ud)
{
    (void)ud;
    if (fail_at >= 0 && alloc_count++ == fail_at)
        return NULL;
    return malloc(n);
}

static void *fail_realloc(void *p, size_t n, void *ud)
{
    (void)ud;
    if (fail_at >= 0 && alloc_count++ == fail_at)
        return NULL;
    return realloc(p, n);
}

static void fail_free(void *p, void *ud)
{
    (void)ud;
    free(p);
}

static void test_alloc_failures(void)
{
    gelos_allocator al = {fail_malloc, fail_realloc, fail_free, NULL};
    gelos_take a;
    gelos_motive_write_opts o = {0};
    buf out, legacy;
    int done = 0, wrong = 0;
    long k;
    make_take(&a, 12, 3, 1, 100.0);
    o.n_rigid_body_markers = 1;
    out = write_to_mem(&a, &o);
    gelos_take_free(&a);
    legacy.p = strdup("comment,x\nrighthanded\ninfo,version,1.1\ninfo,framecount,2\n"
                      "rigidbody,\"RB\",1,1,0,0,0\n"
                      "frame,0,0,1,1,0.1,0.2,0.3,0,0,0,1,0,0,0,1,0.1,0.2,0.3,7,M-7\n"
                      "rigidbody,0,0,\"RB\",1,0,1,0.1,0.2,0.3,1,NAN,NAN,NAN,0,0.5,0.001\n"
                      "frame,1,0.01,0,0\n");
    legacy.n = strlen(legacy.p);
    gelos_set_allocator(&al);
    for (int which = 0; which < 2; which++) {
        const buf *in = which ? &legacy : &out;
        done = 0;
        for (k = 0; k < 10000 && !done; k++) {
            gelos_motive *m = NULL;
            gelos_take t;
            gelos_diag d;
            gelos_status st;
            gelos_diag_init(&d);
            fail_at = k;
            alloc_count = 0;
            st = gelos_motive_read_mem(in->p, in->n, "alloc.csv", &m, &d);
            if (st == GELOS_OK)
                st = gelos_motive_to_take(m, NULL, &t, &d);
            else if (st != GELOS_ERR_NOMEM)
                wrong++;
            if (st == GELOS_OK) {
                gelos_take_free(&t);
                done = alloc_count <= k; /* no allocation failed: all paths covered */
            } else if (st != GELOS_ERR_NOMEM) {
                wrong++;
            }
            gelos_motive_free(m);
        }
        CHECK_MSG(done, "input %d: never succeeded", which);
    }
    fail_at = -1;
    gelos_set_allocator(NULL);
    CHECK_MSG(wrong == 0, "%d failures were not GELOS_ERR_NOMEM", wrong);
    free(out.p);
    free(legacy.p);
}

/* ---- the writer's layout ------------------------------------------------- */

static void test_writer_layout(void)
{
    gelos_take a;
    gelos_motive_write_opts o = {0};
    buf out;
    char *l;
    CHECK(gelos_take_alloc(&a, 2, 3, 1) == GELOS_OK);
    a.rate = 100;
    gelos_take_set_str(&a.name, "laugh");
    gelos_take_set_marker_name(&a, 0, "Face:LipUpper");
    gelos_take_set_marker_name(&a, 1, "Head:Marker1");
    gelos_take_set_marker_name(&a, 2, "Head:Marker2");
    {
        double q[4] = {1, 0, 0, 0}, p[3] = {100, 1500, -20}, x[3] = {1.5, 1600, 30};
        gelos_take_set_head(&a, 0, q, p);
        gelos_take_set_sample(&a, 0, 0, x, GELOS_SAMPLE_OBSERVED);
        gelos_take_set_sample(&a, 0, 1, x, GELOS_SAMPLE_OBSERVED);
    }
    o.meters = 1;
    o.crlf = 1;
    o.n_rigid_body_markers = 2;
    o.capture_start = "2019-09-18 04.30.02.695 下午";
    out = write_to_mem(&a, &o);
    l = out.p;
    CHECK(strncmp(l,
                  "Format Version,1.23,Take Name,laugh,Take Notes,,Capture Frame Rate,100.000000,"
                  "Export Frame Rate,100.000000,Capture Start Time,2019-09-18 04.30.02.695 下午,"
                  "Total Frames in Take,2,Total Exported Frames,2,Rotation Type,Quaternion,"
                  "Length Units,Meters,Coordinate Space,Global\r\n\r\n",
                  strlen("Format Version,1.23,Take Name,laugh,Take Notes,,Capture Frame Rate,"
                         "100.000000,Export Frame Rate,100.000000,Capture Start Time,"
                         "2019-09-18 04.30.02.695 下午,Total Frames in Take,2,Total Exported "
                         "Frames,2,Rotation Type,Quaternion,Length Units,Meters,Coordinate "
                         "Space,Global\r\n\r\n")) == 0);
    CHECK(strstr(l, "\r\n,Type,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,"
                    "Rigid Body,Rigid Body,Rigid Body Marker,Rigid Body Marker,Rigid Body Marker,"
                    "Rigid Body Marker,Rigid Body Marker,Rigid Body Marker,Rigid Body Marker,"
                    "Rigid Body Marker,Marker,Marker,Marker\r\n"));
    CHECK(strstr(l, "\r\n,Name,Head,Head,Head,Head,Head,Head,Head,Head,Head:Marker1,Head:Marker1,"
                    "Head:Marker1,Head:Marker1,Head:Marker2,Head:Marker2,Head:Marker2,"
                    "Head:Marker2,Face:LipUpper,Face:LipUpper,Face:LipUpper\r\n"));
    CHECK(strstr(l, "\r\n,,Rotation,Rotation,Rotation,Rotation,Position,Position,Position,"
                    "Mean Marker Error,Position,Position,Position,Marker Quality,Position,"
                    "Position,Position,Marker Quality,Position,Position,Position\r\n"
                    "Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,,X,Y,Z,,X,Y,Z,,X,Y,Z\r\n"));
    CHECK(strstr(l, "\r\n0,0.000000,0.000000,0.000000,0.000000,1.000000,0.100000,1.500000,"
                    "-0.020000,,0.001500,1.600000,0.030000,1.000000,,,,,0.001500,1.600000,"
                    "0.030000\r\n1,0.010000,,,,,,,,,,,,,,,,,,,\r\n"));
    save_seed("layout.csv", out.p, out.n);
    free(out.p);
    gelos_take_free(&a);
}

int main(void)
{
    int skipped = 0;
    {
        char probe[1024];
        if (!tu_shared_data("optitrack/SOURCES.md", probe, sizeof probe))
            skipped = 1;
    }
    if (!skipped) {
        test_markers_enabled();
        test_headeronly();
        test_pathviewr();
        test_legacy();
    }
    test_round_trip();
    test_variants();
    test_euler();
    test_start_times();
    test_corrupt();
    test_writer_layout();
    test_alloc_failures();
    if (skipped && tu_failures == 0) {
        printf("test_motive: %d checks passed; real-file tests skipped\n", tu_checks);
        return TU_SKIP;
    }
    return tu_finish("test_motive");
}
