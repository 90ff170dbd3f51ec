/* C3D reader on the real files of ../shared/data/c3d: every value that
 * SOURCES.md states (from the BTK, py-c3d, c3dio and ezc3d test suites, or
 * observed) is asserted here. Exits 77 when the folder is absent. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_c3d.h"
#include "testutil.h"

static char g_dir[1024];

static gelos_c3d *load(const char *file, gelos_diag *d)
{
    char path[1400];
    gelos_c3d *c = NULL;
    gelos_diag_init(d);
    snprintf(path, sizeof path, "%s/%s", g_dir, file);
    CHECK_OK(gelos_c3d_read_path(path, &c, d), d);
    return c;
}

static const float *pt(const gelos_c3d *c, size_t frame, size_t point)
{
    return c->points + (frame * c->n_points + point) * 4;
}

static double an(const gelos_c3d *c, size_t frame, size_t sample, size_t ch)
{
    return c->analog[(frame * c->analog_per_frame + sample) * c->n_analog + ch];
}

static int streq_param(const gelos_c3d *c, const char *g, const char *n, size_t i, const char *want)
{
    char buf[256];
    const gelos_c3d_param *p = gelos_c3d_find_param(c, g, n);
    if (!p || gelos_c3d_param_str(p, i, buf, sizeof buf) != 0) {
        fprintf(stderr, "  %s:%s[%zu] missing\n", g, n, i);
        return 0;
    }
    if (strcmp(buf, want) != 0) {
        fprintf(stderr, "  %s:%s[%zu] = \"%s\", want \"%s\"\n", g, n, i, buf, want);
        return 0;
    }
    return 1;
}

static size_t count_invalid(const gelos_c3d *c, size_t point)
{
    size_t f, n = 0;
    for (f = 0; f < c->n_frames; f++)
        n += pt(c, f, point)[3] < 0;
    return n;
}

static long label_index(const gelos_c3d *c, const char *lab)
{
    size_t i;
    for (i = 0; i < c->n_points; i++)
        if (strcmp(c->point_labels[i], lab) == 0)
            return (long)i;
    return -1;
}

/* Take of a file: converted, valid, with the same invalid-sample count. */
static void check_take(const gelos_c3d *c, const char *file, size_t want_missing)
{
    gelos_take t;
    gelos_diag d;
    gelos_diag_init(&d);
    CHECK_OK(gelos_c3d_to_take(c, &t, &d), &d);
    if (t.xyz == NULL)
        return;
    CHECK_MSG(gelos_take_count_missing(&t) == want_missing, "%s: %zu missing, want %zu", file,
              gelos_take_count_missing(&t), want_missing);
    gelos_diag_init(&d);
    CHECK_OK(gelos_take_validate(&t, &d), &d);
    gelos_take_free(&t);
}

/* ---- Sample01: six processor/format variants of one trial --------------- */

static void test_sample01(void)
{
    static const char *const files[6] = {"s01_Eb015pi.c3d", "s01_Eb015pr.c3d", "s01_Eb015si.c3d",
                                         "s01_Eb015sr.c3d", "s01_Eb015vi.c3d", "s01_Eb015vr.c3d"};
    static const int procs[6] = {84, 84, 86, 86, 85, 85};
    static const double f0[3][5] = {{248.583, 226.833, 37.417, 1.333, 62},
                                    {212.667, 218.333, 88.917, 2.083, 63},
                                    {243.583, 160.417, 38.083, 1.75, 54}};
    gelos_c3d *ref = NULL;
    size_t k, i, f;
    for (k = 0; k < 6; k++) {
        gelos_diag d;
        gelos_c3d *c = load(files[k], &d);
        const gelos_c3d_param *lab, *off, *sc;
        if (!c)
            continue;
        CHECK((int)c->processor == procs[k]);
        CHECK(c->float_data == (int)(k % 2));
        CHECK_NEAR(c->point_rate, 50, 0);
        CHECK(c->n_points == 26);
        CHECK_NEAR(c->analog_rate, 200, 0);
        CHECK(c->n_analog == 16);
        CHECK(c->analog_per_frame == 4);
        CHECK(c->n_frames == 450 && c->first_frame == 1);
        CHECK(c->header.first_frame == 1 && c->header.last_frame == 450);
        CHECK(c->header.max_gap == 10);
        CHECK(strcmp(c->point_labels[0], "RFT1") == 0);
        CHECK(strcmp(c->point_descriptions[9], "DISTAL FOOT") == 0);
        CHECK(strcmp(c->analog_labels[15], "CH16") == 0);
        CHECK(strcmp(c->analog_descriptions[2], "FORCE Z-COMP 1") == 0);
        CHECK_NEAR(pt(c, 8, 0)[0], 250.4166, 1e-4);
        CHECK_NEAR(pt(c, 16, 17)[0], 285, 1e-4);
        CHECK_NEAR(pt(c, 16, 17)[1], 222.4166, 1e-4);
        CHECK_NEAR(pt(c, 16, 17)[2], 564.4166, 1e-4);
        CHECK_NEAR(pt(c, 0, 0)[3], 1.3333, 1e-4);
        CHECK_NEAR(pt(c, 20, 14)[3], 1.91667, 1e-4);
        CHECK_NEAR(an(c, 0, 0, 0), -26.6599, 1e-3);
        CHECK_NEAR(an(c, 0, 1, 0), -25.8, 1e-3);
        for (i = 0; i < 3; i++) {
            CHECK_NEAR(pt(c, 0, i)[0], f0[i][0], 1e-3);
            CHECK_NEAR(pt(c, 0, i)[1], f0[i][1], 1e-3);
            CHECK_NEAR(pt(c, 0, i)[2], f0[i][2], 1e-3);
            CHECK_NEAR(pt(c, 0, i)[3], f0[i][3], 1e-3);
            CHECK(c->cameras[i] == (uint8_t)f0[i][4]);
        }
        /* raw 2110: (raw - OFFSET) x SCALE x GEN_SCALE = -26.66 */
        off = gelos_c3d_find_param(c, "ANALOG", "OFFSET");
        sc = gelos_c3d_find_param(c, "ANALOG", "SCALE");
        CHECK(off && sc);
        if (off && sc)
            CHECK_NEAR((2110 - gelos_c3d_param_num(off, 0)) * gelos_c3d_param_num(sc, 0) *
                           c->analog_gen_scale,
                       -26.66, 1e-3);
        if (!c->float_data)
            CHECK_NEAR(an(c, 0, 0, 0),
                       (2110 - c->analog_offset[0]) * c->analog_scale[0] * c->analog_gen_scale,
                       1e-9);
        lab = gelos_c3d_find_param(c, "POINT", "LABELS");
        CHECK(lab && lab->n_dims == 2 && lab->dims[1] == 48);
        CHECK(c->header.n_events == 3);
        CHECK(strcmp(c->header.event_labels[0], "RIC ") == 0);
        CHECK(strcmp(c->header.event_labels[1], "RHS ") == 0);
        CHECK(strcmp(c->header.event_labels[2], "RTO ") == 0);
        CHECK_NEAR(c->header.event_times[0], 2.72, 1e-5);
        CHECK_NEAR(c->header.event_times[1], 5.40, 1e-5);
        CHECK_NEAR(c->header.event_times[2], 7.32, 1e-5);
        {
            gelos_take t;
            gelos_diag_init(&d);
            CHECK_OK(gelos_c3d_to_take(c, &t, &d), &d);
            CHECK(t.n_events == 3);
            if (t.n_events == 3) {
                CHECK(strcmp(t.events[0].label, "RIC") == 0);
                CHECK(strcmp(t.events[2].label, "RTO") == 0);
                CHECK_NEAR(t.events[1].time, 5.40, 1e-5);
            }
            CHECK_NEAR(t.rate, 50, 0);
            CHECK_NEAR(t.start_time, 0, 0);
            gelos_take_free(&t);
        }
        check_take(c, files[k], 226);
        if (!ref) {
            ref = c;
            continue;
        }
        /* Same data in every variant: points to float rounding, cameras and
         * validity exactly, analog to rounding. */
        {
            size_t bad_pt = 0, bad_cam = 0, bad_an = 0, n = ref->n_frames * ref->n_points;
            for (i = 0; i < n; i++) {
                size_t a;
                for (a = 0; a < 4; a++)
                    bad_pt += fabsf(ref->points[4 * i + a] - c->points[4 * i + a]) > 1e-3f;
                bad_cam += ref->cameras[i] != c->cameras[i];
            }
            for (f = 0; f < ref->n_frames * 4 * 16; f++)
                bad_an += fabs(ref->analog[f] - c->analog[f]) > 1e-3;
            CHECK_MSG(bad_pt == 0 && bad_cam == 0 && bad_an == 0,
                      "%s differs from %s: %zu point values, %zu cameras, %zu analog", files[k],
                      files[0], bad_pt, bad_cam, bad_an);
        }
        gelos_c3d_free(c);
    }
    gelos_c3d_free(ref);
}

/* ---- Sample02: Vicon 370 in four variants, header events ----------------- */

static void test_sample02(void)
{
    static const char *const files[4] = {"s02_pc_int.c3d", "s02_dec_int.c3d", "s02_dec_real.c3d",
                                         "s02_sgi_int.c3d"};
    static const char *const ev[9] = {"RHS", "STRT", "RMS", "LHS", "RTO",
                                      "LMS", "STOP", "LTO", "EOF"};
    static const double evt[9] = {0.38, 0.68, 0.72, 0.84, 0.92, 1.16, 1.20, 1.40, 1.76};
    gelos_c3d *ref = NULL;
    size_t k, i;
    for (k = 0; k < 4; k++) {
        gelos_diag d;
        gelos_c3d *c = load(files[k], &d);
        size_t nev = k == 1 ? 8 : 9;
        if (!c)
            continue;
        CHECK(c->header.param_block == 2);
        CHECK(c->n_points == 36 && c->n_analog == 16);
        CHECK(c->first_frame == 1 && c->n_frames == 89);
        CHECK(c->header.first_frame == 1 && c->header.last_frame == 89);
        CHECK_NEAR(c->point_rate, 50, 0);
        CHECK_NEAR(c->analog_rate, 200, 0);
        CHECK_NEAR(fabs(c->point_scale), 0.28, 0.005);
        CHECK(c->header.data_start == 13);
        CHECK(c->header.max_gap == 10);
        CHECK(c->header.n_events == nev);
        for (i = 0; i < nev && i < c->header.n_events; i++) {
            char lab[5];
            size_t n = 4;
            memcpy(lab, c->header.event_labels[i], 5);
            while (n && lab[n - 1] == ' ')
                lab[--n] = '\0';
            CHECK_MSG(strcmp(lab, ev[i]) == 0, "%s event %zu: \"%s\"", files[k], i, lab);
            CHECK_NEAR(c->header.event_times[i], evt[i], 1e-5);
        }
        for (i = 0; i < 3; i++) {
            CHECK(pt(c, 0, i)[3] == -1.0f);
            CHECK(c->cameras[i] == 255);
        }
        if (k == 3) {
            /* the garbage 'next' of the last parameter is reported, not followed */
            int seen = 0;
            unsigned w;
            for (w = 0; w < d.n_warn && w < GELOS_DIAG_MAX_WARN; w++)
                seen |= strstr(d.warn[w], "'next'") != NULL;
            CHECK(seen);
            CHECK(gelos_c3d_find_param(c, "POINT", "LABELS") != NULL);
        }
        check_take(c, files[k], 228);
        if (!ref) {
            ref = c;
            continue;
        }
        {
            /* The DEC files differ from pc_int by one integer unit (|SCALE|)
             * in some coordinates: rounding when the files were converted. */
            size_t bad = 0, n = ref->n_frames * ref->n_points;
            for (i = 0; i < n; i++)
                bad += fabsf(ref->points[4 * i] - c->points[4 * i]) > 0.282f ||
                       fabsf(ref->points[4 * i + 1] - c->points[4 * i + 1]) > 0.282f ||
                       fabsf(ref->points[4 * i + 2] - c->points[4 * i + 2]) > 0.282f ||
                       (ref->points[4 * i + 3] < 0) != (c->points[4 * i + 3] < 0);
            CHECK_MSG(bad == 0, "%s: %zu samples differ from %s", files[k], bad, files[0]);
        }
        gelos_c3d_free(c);
    }
    gelos_c3d_free(ref);
}

/* ---- Sample03: non-zero start frame, EVENT group ------------------------- */

static void test_sample03(void)
{
    gelos_diag d;
    gelos_c3d *c = load("s03_gait-pig-nz.c3d", &d);
    const gelos_c3d_param *s, *e;
    gelos_take t;
    if (!c)
        return;
    CHECK(c->processor == GELOS_C3D_INTEL && c->float_data);
    CHECK(c->n_points == 85);
    CHECK(c->header.first_frame == 300 && c->header.last_frame == 600);
    CHECK(c->n_frames == 301 && c->first_frame == 300);
    CHECK_NEAR(c->point_rate, 120, 0);
    CHECK(c->n_analog == 18);
    CHECK_NEAR(c->analog_rate, 1800, 0);
    s = gelos_c3d_find_param(c, "TRIAL", "ACTUAL_START_FIELD");
    e = gelos_c3d_find_param(c, "TRIAL", "ACTUAL_END_FIELD");
    CHECK(s && e && s->n_elems == 2 && e->n_elems == 2);
    CHECK(gelos_c3d_param_num(s, 0) == 300 && gelos_c3d_param_num(s, 1) == 0);
    CHECK(gelos_c3d_param_num(e, 0) == 600 && gelos_c3d_param_num(e, 1) == 0);
    CHECK(c->n_events == 7);
    if (c->n_events == 7) {
        CHECK(strcmp(c->events[0].label, "Foot Strike") == 0);
        CHECK(strcmp(c->events[0].context, "Right") == 0);
    }
    gelos_diag_init(&d);
    CHECK_OK(gelos_c3d_to_take(c, &t, &d), &d);
    if (t.xyz) {
        size_t i;
        CHECK_NEAR(t.start_time, 299.0 / 120.0, 1e-12);
        CHECK(t.n_events == 7);
        for (i = 0; i < t.n_events && i < c->n_events; i++)
            CHECK_NEAR(t.events[i].time, c->events[i].time - 299.0 / 120.0, 1e-9);
        gelos_diag_init(&d);
        CHECK_OK(gelos_take_validate(&t, &d), &d);
    }
    gelos_take_free(&t);
    gelos_c3d_free(c);
}

/* ---- Sample07: 16-bit analog, no valid 3D data -------------------------- */

static void test_sample07(void)
{
    gelos_diag d;
    gelos_c3d *c = load("s07_16bitanalog.c3d", &d);
    size_t i, zero = 0, valid = 0, cam = 0, n;
    if (!c)
        return;
    CHECK(c->processor == GELOS_C3D_INTEL && c->float_data);
    CHECK(c->n_points == 27 && c->n_frames == 237);
    CHECK_NEAR(c->point_rate, 60, 0);
    CHECK(c->n_analog == 40);
    CHECK_NEAR(c->analog_rate, 600, 0);
    n = c->n_frames * c->n_points;
    /* every point is 0,0,0 with the 4th word 65535.0: positive, so valid */
    for (i = 0; i < n; i++) {
        zero += c->points[4 * i] == 0 && c->points[4 * i + 1] == 0 && c->points[4 * i + 2] == 0;
        valid += c->points[4 * i + 3] >= 0;
        cam += c->cameras[i] == 255;
    }
    CHECK(zero == n && valid == n && cam == n);
    CHECK_NEAR(c->points[3], 255 * fabs(c->point_scale), 1e-5);
    check_take(c, "s07", 0);
    gelos_c3d_free(c);
}

/* ---- Sample08: header pointers honoured --------------------------------- */

static void test_sample08(void)
{
    static const char *const files[2] = {"s08_TESTBPI.c3d", "s08_TESTDPI.c3d"};
    static const int pblock[2] = {11, 7};
    gelos_diag d;
    gelos_c3d *ref = load("s01_Eb015pi.c3d", &d);
    size_t k;
    for (k = 0; k < 2; k++) {
        gelos_c3d *c = load(files[k], &d);
        if (!c)
            continue;
        CHECK(c->header.param_block == pblock[k]);
        CHECK(c->header.data_start == 20);
        CHECK(c->n_points == 26 && c->n_analog == 16);
        CHECK_NEAR(c->point_rate, 50, 0);
        CHECK_NEAR(c->analog_rate, 200, 0);
        CHECK(c->n_frames == 450 && c->first_frame == 1);
        CHECK(c->analog_per_frame == 4);
        CHECK_NEAR(c->point_scale, 0.08, 0.005);
        CHECK(c->header.max_gap == 10);
        if (ref && ref->n_frames == c->n_frames)
            CHECK(memcmp(ref->points, c->points, sizeof(float) * 4 * 26 * 450) == 0 &&
                  memcmp(ref->cameras, c->cameras, 26 * 450) == 0);
        check_take(c, files[k], 226);
        gelos_c3d_free(c);
    }
    gelos_c3d_free(ref);
}

/* ---- Sample16: SIMI, metres, every residual -1 -------------------------- */

static void test_sample16(void)
{
    gelos_diag d;
    gelos_c3d *c = load("s16_basketball.c3d", &d);
    gelos_take t;
    size_t i, w, warned = 0;
    if (!c)
        return;
    CHECK(c->n_points == 22 && c->n_frames == 34);
    CHECK_NEAR(c->point_rate, 25, 1e-5); /* stored as 25.0000019 */
    CHECK(c->n_analog == 0);
    CHECK(c->point_scale == -1.0);
    CHECK(c->point_units == NULL);
    for (i = 0; i < c->n_points; i++)
        CHECK(count_invalid(c, i) == c->n_frames);
    CHECK(strcmp(c->point_labels[0], "2000") == 0);
    gelos_diag_init(&d);
    CHECK_OK(gelos_c3d_to_take(c, &t, &d), &d);
    for (w = 0; w < d.n_warn && w < GELOS_DIAG_MAX_WARN; w++)
        warned += strstr(d.warn[w], "UNITS") != NULL;
    CHECK(warned == 1);
    if (t.xyz)
        CHECK(gelos_take_count_missing(&t) == 22 * 34);
    gelos_take_free(&t);
    gelos_c3d_free(c);
}

/* ---- Sample29: NaturalPoint ARENA facial capture ------------------------ */

static void test_sample29(void)
{
    static const char *const pts[] = {"section3-1", "section4-1",  "section4-2", "section5-1",
                                      "section6-1", "section13-2", "Unlabeled1"};
    static const size_t nbad[] = {33, 42, 110, 254, 257, 55, 2965};
    gelos_diag d;
    gelos_c3d *c = load("s29_Facial-Sing.c3d", &d);
    size_t i, f, total_bad = 0, nonzero_res = 0;
    long r1, s143, un;
    gelos_take t;
    if (!c)
        return;
    CHECK(c->n_points == 38 && c->n_frames == 3000);
    CHECK_NEAR(c->point_rate, 100, 0);
    CHECK(c->point_scale == -1.0);
    CHECK(c->header.data_start == 12);
    CHECK(c->n_analog == 0 && c->n_groups == 1);
    CHECK(gelos_c3d_find_group(c, "ANALOG") == NULL);
    CHECK(gelos_c3d_find_group(c, "FORCE_PLATFORM") == NULL);
    for (i = 0; i < 6; i++) {
        char want[16];
        snprintf(want, sizeof want, "root-%zu", i + 1);
        CHECK(strcmp(c->point_labels[i], want) == 0);
    }
    CHECK(strcmp(c->point_labels[6], "section1-1") == 0);
    CHECK(strcmp(c->point_labels[36], "section14-3") == 0);
    CHECK(strcmp(c->point_labels[37], "Unlabeled1") == 0);
    r1 = label_index(c, "root-1");
    s143 = label_index(c, "section14-3");
    un = label_index(c, "Unlabeled1");
    CHECK(r1 == 0 && s143 == 36 && un == 37);
    if (r1 >= 0 && s143 >= 0 && un >= 0) {
        CHECK_NEAR(pt(c, 0, 0)[0], 114.795, 1e-3);
        CHECK_NEAR(pt(c, 0, 0)[1], -183.467, 1e-3);
        CHECK_NEAR(pt(c, 0, 0)[2], 1101.279, 1e-3);
        CHECK_NEAR(pt(c, 0, 1)[0], -120.501, 1e-3);
        CHECK_NEAR(pt(c, 0, 1)[1], -190.718, 1e-3);
        CHECK_NEAR(pt(c, 0, 1)[2], 1096.018, 1e-3);
        CHECK_NEAR(pt(c, 0, 36)[0], -20.571, 1e-3);
        CHECK_NEAR(pt(c, 0, 36)[1], -264.361, 1e-3);
        CHECK_NEAR(pt(c, 0, 36)[2], 919.794, 1e-3);
        CHECK(pt(c, 0, 37)[3] == -1.0f);
        CHECK_NEAR(pt(c, 2999, 0)[0], 97.9466, 1e-4);
        CHECK_NEAR(pt(c, 2999, 0)[1], -200.6867, 1e-4);
        CHECK_NEAR(pt(c, 2999, 0)[2], 1076.8225, 1e-4);
    }
    for (i = 0; i < 7; i++) {
        long k = label_index(c, pts[i]);
        CHECK_MSG(k >= 0 && count_invalid(c, (size_t)k) == nbad[i], "%s: %zu invalid", pts[i],
                  k >= 0 ? count_invalid(c, (size_t)k) : 0);
    }
    for (i = 0; i < c->n_points; i++)
        total_bad += count_invalid(c, i);
    CHECK(total_bad == 3716);
    for (f = 0; f < c->n_frames * c->n_points; f++) {
        float r = c->points[4 * f + 3];
        nonzero_res += r >= 0 && r != 0.0f;
        if (r < 0) /* dropouts are written as 0,0,0 */
            nonzero_res += c->points[4 * f] != 0 || c->points[4 * f + 1] != 0;
    }
    CHECK(nonzero_res == 0);
    gelos_diag_init(&d);
    CHECK_OK(gelos_c3d_to_take(c, &t, &d), &d);
    if (t.xyz) {
        CHECK(t.n_markers == 38 && t.n_frames == 3000);
        CHECK(gelos_take_count_missing(&t) == 3716);
        CHECK(isnan(gelos_take_xyz(&t, 0, 37)[0]) && t.mask[37] == 0);
        CHECK(t.mask[0] == 1 && t.flags[0] == GELOS_SAMPLE_OBSERVED);
        CHECK_NEAR(gelos_take_xyz(&t, 0, 0)[0], 114.795, 1e-3);
        CHECK(strcmp(t.marker_names[37], "Unlabeled1") == 0);
        CHECK(t.name && strcmp(t.name, "s29_Facial-Sing") == 0);
        gelos_diag_init(&d);
        CHECK_OK(gelos_take_validate(&t, &d), &d);
    }
    gelos_take_free(&t);
    gelos_c3d_free(c);
}

/* ---- ezc3d's Vicon.c3d --------------------------------------------------- */

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void test_vicon(void)
{
    gelos_diag d;
    gelos_c3d *c = load("ezc3d_Vicon.c3d", &d);
    const gelos_c3d_param *p;
    size_t i, n, nv = 0, nnan = 0;
    double sum = 0, *vals;
    gelos_take t;
    if (!c)
        return;
    CHECK(c->header.key == 80);
    CHECK(c->header.event_key == 12345);
    CHECK(c->n_points == 51 && c->header.n_points == 51);
    CHECK(c->header.max_gap == 0);
    CHECK_NEAR(c->point_scale, -0.01, 1e-9);
    CHECK_NEAR(c->point_rate, 100, 0);
    CHECK(c->header.n_analog == 760 && c->header.analog_per_frame == 20);
    CHECK(c->n_analog == 38 && c->analog_per_frame == 20);
    CHECK(c->header.n_events == 0);
    CHECK(c->header.first_frame == 1 && c->header.last_frame == 580);
    CHECK(c->n_frames == 580 && c->first_frame == 1);
    CHECK(c->n_groups == 9);
    CHECK_NEAR(c->analog_rate, 2000, 0);
    p = gelos_c3d_find_param(c, "FORCE_PLATFORM", "USED");
    CHECK(p && gelos_c3d_param_num(p, 0) == 0);
    CHECK(streq_param(c, "MANUFACTURER", "COMPANY", 0, "Vicon"));
    CHECK(streq_param(c, "MANUFACTURER", "SOFTWARE", 0, "Vicon Nexus"));
    CHECK(streq_param(c, "MANUFACTURER", "VERSION_LABEL", 0, "2.4.0.91647h"));
    CHECK(strcmp(c->point_labels[0], "boite:gauche_ext") == 0);
    CHECK(pt(c, 0, 0)[0] == 44.16278839111328f);
    CHECK(pt(c, 579, 50)[2] == 99.682586669921875f);
    CHECK(c->n_events == 0);
    n = c->n_frames * c->n_points;
    vals = malloc(sizeof *vals * n * 4);
    for (i = 0; vals && i < n; i++) {
        const float *q = c->points + 4 * i;
        if (q[3] < 0) {
            nnan += 3;
        } else {
            sum += (double)q[0] + q[1] + q[2];
            vals[nv++] = q[0];
            vals[nv++] = q[1];
            vals[nv++] = q[2];
        }
        vals[nv++] = 1.0; /* ezc3d's homogeneous 4th row counts in its nanmean */
    }
    CHECK_NEAR(sum, 42506014.918278672, 1e-6);
    CHECK(nnan == 915);
    if (vals) {
        double mean = 0;
        for (i = 0; i < nv; i++)
            mean += vals[i];
        mean /= (double)nv;
        CHECK_NEAR(mean, 362.2979849093196, 1e-9);
        qsort(vals, nv, sizeof *vals, cmp_double);
        CHECK(nv % 2 == 1);
        CHECK_NEAR(vals[nv / 2], 337.7519226074219, 0);
    }
    free(vals);
    gelos_diag_init(&d);
    CHECK_OK(gelos_c3d_to_take(c, &t, &d), &d);
    if (t.xyz) {
        size_t k, nan3 = 0;
        for (k = 0; k < t.n_frames * t.n_markers * 3; k++)
            nan3 += isnan(t.xyz[k]) != 0;
        CHECK(nan3 == 915);
    }
    gelos_take_free(&t);
    gelos_c3d_free(c);
}

/* ---- ezc3d's Qualisys.c3d ------------------------------------------------ */

static void test_qualisys(void)
{
    gelos_diag d;
    gelos_c3d *c = load("ezc3d_Qualisys.c3d", &d);
    const gelos_c3d_param *p;
    size_t i;
    if (!c)
        return;
    CHECK(c->n_points == 55);
    CHECK(c->header.max_gap == 10);
    CHECK_NEAR(c->point_scale, -0.0762322545, 1e-9);
    CHECK_NEAR(c->point_rate, 200, 0);
    CHECK(c->header.n_analog == 690 && c->analog_per_frame == 10 && c->n_analog == 69);
    CHECK(c->header.n_events == 0);
    for (i = 0; i < GELOS_C3D_HEADER_EVENTS; i++)
        CHECK(c->header.event_display[i] == 1); /* the words are 257 = 0x0101 */
    CHECK(c->header.first_frame == 705 && c->header.last_frame == 1044);
    CHECK(c->n_frames == 340 && c->first_frame == 705);
    CHECK(c->n_frames * c->analog_per_frame == 3400);
    CHECK(c->n_groups == 7);
    CHECK_NEAR(c->analog_rate, 2000, 0);
    p = gelos_c3d_find_param(c, "FORCE_PLATFORM", "USED");
    CHECK(p && gelos_c3d_param_num(p, 0) == 2);
    p = gelos_c3d_find_param(c, "FORCE_PLATFORM", "CORNERS");
    CHECK(p && p->n_elems == 24);
    p = gelos_c3d_find_param(c, "FORCE_PLATFORM", "ORIGIN");
    CHECK(p && p->n_elems == 6);
    p = gelos_c3d_find_param(c, "FORCE_PLATFORM", "CHANNEL");
    CHECK(p && p->n_elems == 12);
    if (p && p->n_elems == 12) {
        /* ezc3d's platform 0 force[0] is the plate force rotated into the lab
         * frame; a rotation keeps its norm, which the analog channels give. */
        double want = sqrt(0.13992118835449219 * 0.13992118835449219 +
                           0.046148300170898438 * 0.046148300170898438 +
                           0.18352508544921872 * 0.18352508544921872);
        double f2 = 0;
        for (i = 0; i < 3; i++) {
            double ch = gelos_c3d_param_num(p, i) - 1;
            double v = an(c, 0, 0, (size_t)ch);
            f2 += v * v;
        }
        CHECK_NEAR(sqrt(f2), want, 1e-6);
    }
    p = gelos_c3d_find_param(c, "MANUFACTURER", "VERSION");
    CHECK(p && p->n_elems == 3 && gelos_c3d_param_num(p, 0) == 2 &&
          gelos_c3d_param_num(p, 1) == 17 && gelos_c3d_param_num(p, 2) == 3720);
    check_take(c, "Qualisys", 0);
    gelos_c3d_free(c);
}

/* Every file: the three doors agree, and the take validates. */
static void test_doors(void)
{
    static const char *const files[] = {
        "ezc3d_Qualisys.c3d",  "ezc3d_Vicon.c3d",     "s01_Eb015pi.c3d", "s01_Eb015pr.c3d",
        "s01_Eb015si.c3d",     "s01_Eb015sr.c3d",     "s01_Eb015vi.c3d", "s01_Eb015vr.c3d",
        "s02_dec_int.c3d",     "s02_dec_real.c3d",    "s02_pc_int.c3d",  "s02_sgi_int.c3d",
        "s03_gait-pig-nz.c3d", "s07_16bitanalog.c3d", "s08_TESTBPI.c3d", "s08_TESTDPI.c3d",
        "s16_basketball.c3d",  "s29_Facial-Sing.c3d"};
    size_t k;
    for (k = 0; k < sizeof files / sizeof files[0]; k++) {
        char path[1400];
        gelos_diag d;
        gelos_c3d *a = NULL, *b = NULL, *m = NULL;
        FILE *f;
        unsigned char *buf = NULL;
        long n;
        snprintf(path, sizeof path, "%s/%s", g_dir, files[k]);
        gelos_diag_init(&d);
        CHECK_OK(gelos_c3d_read_path(path, &a, &d), &d);
        f = fopen(path, "rb");
        CHECK(f != NULL);
        if (!f || !a) {
            if (f)
                fclose(f);
            gelos_c3d_free(a);
            continue;
        }
        gelos_diag_init(&d);
        CHECK_OK(gelos_c3d_read_file(f, files[k], &b, &d), &d);
        fseek(f, 0, SEEK_END);
        n = ftell(f);
        fseek(f, 0, SEEK_SET);
        buf = malloc((size_t)n);
        CHECK(buf && fread(buf, 1, (size_t)n, f) == (size_t)n);
        fclose(f);
        gelos_diag_init(&d);
        CHECK_OK(gelos_c3d_read_mem(buf, (size_t)n, files[k], &m, &d), &d);
        if (b && m) {
            size_t np = a->n_frames * a->n_points;
            CHECK(b->n_frames == a->n_frames && m->n_frames == a->n_frames);
            CHECK(memcmp(a->points, b->points, np * 16) == 0);
            CHECK(memcmp(a->points, m->points, np * 16) == 0);
            CHECK(memcmp(a->analog, m->analog,
                         a->n_frames * a->analog_per_frame * a->n_analog * sizeof(double)) == 0);
            CHECK(a->n_groups == m->n_groups);
        }
        {
            gelos_take t;
            gelos_diag_init(&d);
            CHECK_OK(gelos_c3d_to_take(a, &t, &d), &d);
            gelos_diag_init(&d);
            if (t.xyz)
                CHECK_OK(gelos_take_validate(&t, &d), &d);
            gelos_take_free(&t);
        }
        gelos_c3d_free(a);
        gelos_c3d_free(b);
        gelos_c3d_free(m);
        free(buf);
    }
}

int main(void)
{
    char buf[1024];
    if (!tu_shared_data("c3d/SOURCES.md", buf, sizeof buf))
        return TU_SKIP;
    snprintf(g_dir, sizeof g_dir, "%s/c3d", GELOS_SHARED_DATA);
    test_sample01();
    test_sample02();
    test_sample03();
    test_sample07();
    test_sample08();
    test_sample16();
    test_sample29();
    test_vicon();
    test_qualisys();
    test_doors();
    return tu_finish("test_c3d");
}
