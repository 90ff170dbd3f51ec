/* Tests of the TRC reader and writer (io/trc.c): the real files of
 * ../shared/data/trc with the values their SOURCES.md states, the fixture
 * in tests/fixtures, round trips through the writer, the three doors and
 * corrupt input. */
#include <math.h>

#include "gelos_trc.h"
#include "testutil.h"

static size_t missing_in(const gelos_take *t, size_t m)
{
    size_t f, n = 0;
    for (f = 0; f < t->n_frames; f++)
        n += !t->mask[f * t->n_markers + m];
    return n;
}

/* Two takes hold the same markers: names, rate, start, every coordinate
 * bit for bit (missing in the same places). */
static int same_markers(const gelos_take *a, const gelos_take *b, double tol)
{
    size_t i, m;
    if (a->n_frames != b->n_frames || a->n_markers != b->n_markers ||
        fabs(a->rate - b->rate) > 1e-12 || fabs(a->start_time - b->start_time) > 1e-12)
        return 0;
    for (m = 0; m < a->n_markers; m++)
        if (strcmp(a->marker_names[m], b->marker_names[m]) != 0)
            return 0;
    for (i = 0; i < a->n_frames * a->n_markers; i++) {
        if (a->mask[i] != b->mask[i])
            return 0;
        if (a->mask[i]) {
            size_t k;
            for (k = 0; k < 3; k++) {
                double x = a->xyz[3 * i + k], y = b->xyz[3 * i + k];
                if (tol == 0 ? x != y : fabs(x - y) > tol)
                    return 0;
            }
        }
    }
    return 1;
}

/* Write t to a temporary file and read it back through the FILE* door. */
static void round_trip(const gelos_take *t, const gelos_trc_write_opts *o, double tol)
{
    gelos_take b;
    gelos_diag d;
    FILE *f = tmpfile();
    gelos_diag_init(&d);
    CHECK(f != NULL);
    if (!f)
        return;
    CHECK_OK(gelos_trc_write_take_file(f, t, o, &d), &d);
    rewind(f);
    CHECK_OK(gelos_trc_read_file(f, "roundtrip.trc", &b, &d), &d);
    CHECK_MSG(same_markers(t, &b, tol), "written and read back differ");
    CHECK(d.n_warn == 0);
    fclose(f);
    gelos_take_free(&b);
}

static void test_knee(const char *path)
{
    gelos_take t;
    gelos_diag d;
    size_t m;
    gelos_diag_init(&d);
    CHECK_OK(gelos_trc_read_path(path, &t, &d), &d);
    if (!t.n_frames)
        return;
    CHECK(t.rate == 200);
    CHECK(t.n_markers == 71);
    CHECK(t.n_frames == 200);
    CHECK(t.start_time == 0);
    CHECK(d.n_warn == 0);
    CHECK(gelos_take_count_missing(&t) == 3462);
    CHECK(strcmp(t.marker_names[0], "genou1_ NewMarker") == 0); /* inner space kept */
    CHECK(strcmp(t.marker_names[3], "genou1_NewMarker3") == 0); /* ends trimmed */
    CHECK(strcmp(t.marker_names[57], "*Unnamed_58") == 0);
    CHECK(strcmp(gelos_take_get_meta(&t, "trc.Units"), "mm") == 0);
    CHECK(strcmp(gelos_take_get_meta(&t, "trc.DataRate"), "200.00") == 0);
    CHECK_NEAR(gelos_take_xyz(&t, 0, 0)[0], 256.84422, 1e-9);
    CHECK_NEAR(gelos_take_xyz(&t, 0, 0)[1], 113.24970, 1e-9);
    CHECK_NEAR(gelos_take_xyz(&t, 0, 0)[2], 121.77992, 1e-9);
    CHECK_NEAR(gelos_take_xyz(&t, 199, 0)[0], 241.51562, 1e-9);
    CHECK_NEAR(gelos_take_xyz(&t, 199, 0)[1], 151.95946, 1e-9);
    CHECK_NEAR(gelos_take_xyz(&t, 199, 0)[2], 115.26236, 1e-9);
    /* BTK's KneeWithOcclusion: point 1, frame 83 (0-based) */
    CHECK_NEAR(gelos_take_xyz(&t, 83, 1)[0], 301.65476, 1e-9);
    CHECK(!t.mask[82 * t.n_markers + 70]);
    for (m = 0; m < 71; m++) {
        size_t want = 0, k = m + 1;
        if (k == 51 || k == 52 || k == 53 || k == 55 || k == 57 || k >= 60)
            want = 200;
        else if (k == 39 || k == 46)
            want = 18;
        else if (k == 45)
            want = 24;
        else if (k == 58 || k == 59)
            want = 1;
        CHECK_MSG(missing_in(&t, m) == want, "marker %zu: %zu missing, expected %zu", k,
                  missing_in(&t, m), want);
    }
    CHECK_OK(gelos_take_validate(&t, &d), &d);
    /* read, written, read again: equal */
    round_trip(&t, NULL, 0);
    gelos_take_free(&t);
}

static void test_pyomeca(const char *path)
{
    gelos_take t;
    gelos_diag d;
    size_t f, m, k;
    double sum = 0;
    int same = 1;
    gelos_diag_init(&d);
    CHECK_OK(gelos_trc_read_path(path, &t, &d), &d);
    if (!t.n_frames)
        return;
    CHECK(t.rate == 100);
    CHECK(t.n_markers == 51);
    CHECK(t.n_frames == 93); /* the header says 652 */
    CHECK(d.n_warn == 1 && strstr(d.warn[0], "NumFrames says 652") != NULL);
    CHECK(gelos_take_count_missing(&t) == 0);
    CHECK(strcmp(t.marker_names[0], "ASISl") == 0);
    CHECK(strcmp(gelos_take_get_meta(&t, "trc.OrigDataStartFrame"), "0") == 0);
    CHECK(gelos_take_xyz(&t, 0, 0)[0] == 733.7041);
    CHECK(gelos_take_xyz(&t, 0, 0)[1] == 80.9832);
    CHECK(gelos_take_xyz(&t, 0, 0)[2] == 191.8668);
    CHECK(gelos_take_xyz(&t, 92, 0)[0] == 723.4233);
    CHECK(gelos_take_xyz(&t, 92, 0)[1] == 78.9537);
    CHECK(gelos_take_xyz(&t, 92, 0)[2] == 191.5159);
    for (f = 0; f < t.n_frames; f++)
        for (m = 0; m < t.n_markers; m++)
            for (k = 0; k < 3; k++)
                sum += gelos_take_xyz(&t, f, m)[k];
    /* pyomeca's sum 6067310.8811 less the row of ones (51 x 93) */
    CHECK_NEAR(sum, 6062567.8811, 1e-4);
    CHECK(strcmp(t.marker_names[4], "STER") == 0 && strcmp(t.marker_names[6], "STERr") == 0);
    for (f = 0; f < t.n_frames; f++)
        for (k = 0; k < 3; k++)
            same &= gelos_take_xyz(&t, f, 4)[k] == gelos_take_xyz(&t, f, 6)[k];
    CHECK(same);
    round_trip(&t, NULL, 0);
    gelos_take_free(&t);
}

static void test_fixture(void)
{
    gelos_take t, m;
    gelos_diag d;
    FILE *f;
    char *buf;
    long n;
    gelos_diag_init(&d);
    CHECK_OK(gelos_trc_read_path(GELOS_SOURCE_DIR "/tests/fixtures/laugh_s2_u014.trc", &t, &d), &d);
    if (!t.n_frames)
        return;
    CHECK(t.rate == 120 && t.n_frames == 12 && t.n_markers == 5);
    CHECK(strcmp(t.marker_names[2], "Face_MouthCornerL") == 0);
    CHECK(gelos_take_count_missing(&t) == 4);
    CHECK(!t.mask[4 * 5 + 1] && !t.mask[6 * 5 + 1] && !t.mask[9 * 5 + 4]);
    CHECK(gelos_take_xyz(&t, 0, 0)[1] == 1612.4);
    CHECK(gelos_take_xyz(&t, 11, 4)[2] == 55.729);
    /* the memory door reads the same */
    f = fopen(GELOS_SOURCE_DIR "/tests/fixtures/laugh_s2_u014.trc", "rb");
    CHECK(f != NULL);
    if (f) {
        fseek(f, 0, SEEK_END);
        n = ftell(f);
        rewind(f);
        buf = malloc((size_t)n);
        CHECK(fread(buf, 1, (size_t)n, f) == (size_t)n);
        fclose(f);
        CHECK_OK(gelos_trc_read_mem(buf, (size_t)n, "mem.trc", &m, &d), &d);
        CHECK(same_markers(&t, &m, 0));
        gelos_take_free(&m);
        free(buf);
    }
    round_trip(&t, NULL, 0);
    gelos_take_free(&t);
}

static void test_synthetic_round_trip(void)
{
    gelos_take t;
    gelos_trc_write_opts o;
    gelos_diag d;
    size_t f, m;
    char path[512];
    gelos_take b;
    gelos_diag_init(&d);
    CHECK_OK(gelos_take_alloc(&t, 40, 3, 0), &d);
    t.rate = 119.88;
    t.start_time = 1.5;
    gelos_take_set_marker_name(&t, 0, "Face_JawTip");
    gelos_take_set_marker_name(&t, 1, "Face Brow L");
    gelos_take_set_marker_name(&t, 2, "Face_NoseTip");
    for (f = 0; f < 40; f++)
        for (m = 0; m < 3; m++) {
            double p[3];
            if ((f + m) % 11 == 3)
                continue;
            p[0] = 0.1 * (double)f + 1.0 / 3.0 * (double)m;
            p[1] = 1600 - 1e-7 * (double)f;
            p[2] = -2.5e-3 * (double)(f * m);
            gelos_take_set_sample(&t, f, m, p, GELOS_SAMPLE_OBSERVED);
        }
    round_trip(&t, NULL, 0);
    memset(&o, 0, sizeof o);
    o.crlf = 1;
    round_trip(&t, &o, 0);
    o.meters = 1; /* x / 1000 * 1000 may move the last bit */
    round_trip(&t, &o, 1e-9);
    /* the path door writes atomically and reads back equal */
    snprintf(path, sizeof path, "%s/trc_roundtrip.trc", GELOS_TEST_TMP);
    CHECK_OK(gelos_trc_write_take_path(path, &t, NULL, &d), &d);
    CHECK_OK(gelos_trc_read_path(path, &b, &d), &d);
    CHECK(same_markers(&t, &b, 0));
    gelos_take_free(&b);
    /* a name the format cannot hold */
    gelos_take_set_marker_name(&t, 1, "tab\there");
    {
        FILE *sink = tmpfile();
        CHECK(gelos_trc_write_take_file(sink, &t, NULL, &d) == GELOS_ERR_INVALID);
        fclose(sink);
    }
    gelos_take_free(&t);
}

static void expect_error(const char *text, gelos_status want, unsigned long line, unsigned long col,
                         const char *needle)
{
    gelos_take t;
    gelos_diag d;
    gelos_status st;
    gelos_diag_init(&d);
    st = gelos_trc_read_mem(text, strlen(text), "bad.trc", &t, &d);
    CHECK_MSG(st == want, "status %s for: %s", gelos_status_str(st), text);
    CHECK_MSG(d.line == line && (col == 0 || d.column == col), "at %lu:%lu, expected %lu:%lu (%s)",
              d.line, d.column, line, col, d.message);
    CHECK_MSG(strstr(d.message, needle) != NULL, "message \"%s\" lacks \"%s\"", d.message, needle);
    gelos_take_free(&t);
}

#define HEAD                                                                                       \
    "PathFileType\t4\t(X/Y/Z)\tx.trc\n"                                                            \
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"       \
    "OrigNumFrames\n"

static void test_corrupt(void)
{
    expect_error("", GELOS_ERR_TRUNCATED, 0, 0, "empty");
    expect_error("frame,time,a_x\n", GELOS_ERR_FORMAT, 1, 1, "PathFileType");
    expect_error("PathFileType\t3\t(X/Y/Z)\n", GELOS_ERR_UNSUPPORTED, 1, 0, "PathFileType 4");
    expect_error(HEAD "100\t100\t1\t1\tinch\t100\t1\t1\n", GELOS_ERR_UNSUPPORTED, 3, 13, "Units");
    expect_error(HEAD "fast\t100\t1\t1\tmm\t100\t1\t1\n", GELOS_ERR_FORMAT, 3, 1, "DataRate");
    expect_error(HEAD "100\t100\t1\t1\tmm\t100\t1\t1\n", GELOS_ERR_TRUNCATED, 4, 1, "names row");
    expect_error(HEAD "100\t100\t1\t1\tmm\t100\t1\t1\nFrame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n\n"
                      "1\t0\t1.0\t2.0\t3.O\n",
                 GELOS_ERR_FORMAT, 7, 13, "Z1 of 'A'");
    expect_error(HEAD "100\t100\t1\t1\tmm\t100\t1\t1\nFrame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n\n"
                      "1\tnow\t1\t2\t3\n",
                 GELOS_ERR_FORMAT, 7, 3, "time");
    expect_error(HEAD "100\t100\t1\t1\tmm\t100\t1\t1\nFrame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n\n",
                 GELOS_ERR_FORMAT, 0, 0, "at least one frame");
}

int main(void)
{
    char p1[1024], p2[1024];
    int skipped = 0;
    test_fixture();
    test_synthetic_round_trip();
    test_corrupt();
    if (tu_shared_data("trc/btkdata_Knee.trc", p1, sizeof p1) &&
        tu_shared_data("trc/pyomeca_markers.trc", p2, sizeof p2)) {
        test_knee(p1);
        test_pyomeca(p2);
    } else {
        skipped = 1;
    }
    if (skipped && tu_failures == 0) {
        printf("test_trc: %d checks passed; real-file tests skipped\n", tu_checks);
        return TU_SKIP;
    }
    return tu_finish("test_trc");
}
