/* Tests of the QTM TSV reader (io/qtm_tsv.c): the two real exports of
 * ../shared/data/qtm (newer and older layout) with the values their
 * SOURCES.md states, the fixture in tests/fixtures, the three doors and
 * corrupt input. */
#include <math.h>

#include "gelos_qtm.h"
#include "testutil.h"

static void check_xyz(const gelos_take *t, size_t f, size_t m, double x, double y, double z)
{
    const double *p = gelos_take_xyz(t, f, m);
    CHECK_MSG(p[0] == x && p[1] == y && p[2] == z, "frame %zu marker %zu: %.17g %.17g %.17g", f, m,
              p[0], p[1], p[2]);
}

static void test_reiv27(const char *path)
{
    gelos_take t;
    gelos_diag d;
    gelos_diag_init(&d);
    CHECK_OK(gelos_qtm_read_path(path, &t, &d), &d);
    if (!t.n_frames)
        return;
    CHECK(t.rate == 100);
    CHECK(t.n_frames == 2000);
    CHECK(t.n_markers == 16);
    CHECK(t.start_time == 0);
    CHECK(d.n_warn == 0);
    CHECK(gelos_take_count_missing(&t) == 0);
    CHECK(strcmp(t.marker_names[0], "New 0000") == 0);
    CHECK(strcmp(t.marker_names[15], "New 0015") == 0);
    CHECK(strcmp(gelos_take_get_meta(&t, "qtm.NO_OF_CAMERAS"), "10") == 0);
    CHECK(strcmp(gelos_take_get_meta(&t, "qtm.TIME_STAMP"),
                 "2026-01-19, 10:24:53.089\t2063941.29639670") == 0);
    check_xyz(&t, 0, 0, 522.431, -17.270, 1455.349);
    check_xyz(&t, 1999, 0, 400.945, 2.164, 1081.034);
    CHECK_OK(gelos_take_validate(&t, &d), &d);
    gelos_take_free(&t);
}

static void test_imusim(const char *path)
{
    gelos_take t;
    gelos_diag d;
    FILE *f;
    gelos_diag_init(&d);
    f = fopen(path, "rb");
    CHECK(f != NULL);
    if (!f)
        return;
    CHECK_OK(gelos_qtm_read_file(f, "stand_3D.tsv", &t, &d), &d);
    fclose(f);
    if (!t.n_frames)
        return;
    CHECK(t.rate == 256);
    CHECK(t.n_frames == 513);
    CHECK(t.n_markers == 14);
    CHECK(t.start_time == 0); /* no Time column */
    CHECK(d.n_warn == 0);
    CHECK(gelos_take_count_missing(&t) == 0);
    CHECK(strcmp(t.marker_names[0], "Hip") == 0);
    CHECK(strcmp(t.marker_names[2], "Knee Hinge") == 0);
    CHECK(strcmp(t.marker_names[5], "Upper Leg IMU - 1") == 0);
    check_xyz(&t, 0, 0, -804.935, 123.585, -978.146);
    check_xyz(&t, 512, 0, -808.676, 126.929, -978.674);
    gelos_take_free(&t);
}

static void test_fixture(void)
{
    gelos_take t;
    gelos_diag d;
    gelos_diag_init(&d);
    CHECK_OK(gelos_qtm_read_path(GELOS_SOURCE_DIR "/tests/fixtures/laugh_s2_u015.tsv", &t, &d), &d);
    if (!t.n_frames)
        return;
    CHECK(t.rate == 120 && t.n_frames == 12 && t.n_markers == 5);
    /* 0.000 0.000 0.000 is QTM's unmeasured marker */
    CHECK(gelos_take_count_missing(&t) == 4);
    CHECK(!t.mask[4 * 5 + 1] && !t.mask[9 * 5 + 4]);
    check_xyz(&t, 0, 0, 2.1, 1612.4, 88.5);
    check_xyz(&t, 11, 4, -41.043, 1629.113, 55.729);
    CHECK(t.n_events == 1 && strcmp(t.events[0].label, "laugh_onset") == 0);
    CHECK_NEAR(t.events[0].time, 0.01667, 1e-12);
    gelos_take_free(&t);
}

static void expect(const char *text, gelos_status want, unsigned long line, unsigned long col,
                   const char *needle)
{
    gelos_take t;
    gelos_diag d;
    gelos_status st;
    gelos_diag_init(&d);
    st = gelos_qtm_read_mem(text, strlen(text), "bad.tsv", &t, &d);
    CHECK_MSG(st == want, "status %s for: %s", gelos_status_str(st), text);
    CHECK_MSG(d.line == line && (col == 0 || d.column == col), "at %lu:%lu, expected %lu:%lu (%s)",
              d.line, d.column, line, col, d.message);
    CHECK_MSG(strstr(d.message, needle) != NULL, "message \"%s\" lacks \"%s\"", d.message, needle);
    gelos_take_free(&t);
}

static void test_variants_and_corrupt(void)
{
    gelos_take t;
    gelos_diag d;
    /* empty cells are missing too; a partial triplet is missing with a warning */
    const char *ok = "NO_OF_FRAMES\t2\nFREQUENCY\t50\nMARKER_NAMES\tA\tB\n"
                     "1\t2\t3\t\t\t\n4\t5\t6\t7\t\t9\n";
    gelos_diag_init(&d);
    CHECK_OK(gelos_qtm_read_mem(ok, strlen(ok), "ok.tsv", &t, &d), &d);
    CHECK(t.n_frames == 2 && t.rate == 50 && gelos_take_count_missing(&t) == 2);
    CHECK(d.n_warn == 1 && strstr(d.warn[0], "only some of X, Y, Z"));
    gelos_take_free(&t);
    expect("", GELOS_ERR_TRUNCATED, 1, 1, "MARKER_NAMES");
    expect("NO_OF_FRAMES\t1\nMARKER_NAMES\tA\n1\t2\t3\n", GELOS_ERR_FORMAT, 3, 1, "FREQUENCY");
    expect("FREQUENCY\tfast\n", GELOS_ERR_FORMAT, 1, 11, "FREQUENCY");
    expect("FREQUENCY\t100\nDATA_INCLUDED\t6D\n", GELOS_ERR_UNSUPPORTED, 2, 15, "3D");
    expect("FREQUENCY\t100\n1\t2\t3\n", GELOS_ERR_FORMAT, 2, 1, "MARKER_NAMES");
    expect("FREQUENCY\t100\nMARKER_NAMES\tA\n1\t2\tx3\n", GELOS_ERR_FORMAT, 3, 5, "Z of 'A'");
    expect("FREQUENCY\t100\nMARKER_NAMES\tA\nFrame\tTime\tB X\tB Y\tB Z\n", GELOS_ERR_FORMAT, 3, 12,
           "\"A X\"");
    expect("FREQUENCY\t100\nMARKER_NAMES\tA\nFrame\tTime\tA X\tA Y\tA Z\n1\tnow\t1\t2\t3\n",
           GELOS_ERR_FORMAT, 4, 3, "Time");
}

int main(void)
{
    char p1[1024], p2[1024];
    int skipped = 0;
    test_fixture();
    test_variants_and_corrupt();
    if (tu_shared_data("qtm/reiv27_Measurement2.tsv", p1, sizeof p1) &&
        tu_shared_data("qtm/imusim_stand_3D.tsv", p2, sizeof p2)) {
        test_reiv27(p1);
        test_imusim(p2);
    } else {
        skipped = 1;
    }
    if (skipped && tu_failures == 0) {
        printf("test_qtm: %d checks passed; real-file tests skipped\n", tu_checks);
        return TU_SKIP;
    }
    return tu_finish("test_qtm");
}
