/* Tests of the generic column reader (io/columns.c): the fixtures in
 * tests/fixtures (Name_x with NA in metres, Name.X tab-separated with NaN
 * and empty cells), the header patterns, the options text, the three doors
 * and corrupt input. */
#include <math.h>

#include "gelos_columns.h"
#include "testutil.h"

static gelos_status read_text(const char *text, const char *spec, gelos_take *t, gelos_diag *d)
{
    gelos_columns_opts o;
    gelos_status st = gelos_columns_opts_parse(spec, &o, d);
    if (st) {
        memset(t, 0, sizeof *t);
        return st;
    }
    return gelos_columns_read_mem(text, strlen(text), "cols.csv", &o, t, d);
}

static void test_fixture_csv(void)
{
    gelos_take t;
    gelos_diag d;
    gelos_columns_opts o;
    gelos_diag_init(&d);
    CHECK_OK(gelos_columns_opts_parse("rate=120, units=m, missing=NA", &o, &d), &d);
    CHECK(o.rate == 120 && o.unit_mm == 1000 && strcmp(o.missing, "NA") == 0);
    CHECK_OK(
        gelos_columns_read_path(GELOS_SOURCE_DIR "/tests/fixtures/laugh_s2_u016.csv", &o, &t, &d),
        &d);
    if (!t.n_frames)
        return;
    CHECK(t.rate == 120 && t.n_frames == 12 && t.n_markers == 5);
    CHECK(d.n_warn == 0);
    CHECK(strcmp(t.marker_names[0], "Face_LipUpper") == 0);
    CHECK(strcmp(t.marker_names[4], "Face_CheekL") == 0);
    CHECK(gelos_take_count_missing(&t) == 4);
    CHECK(!t.mask[4 * 5 + 1] && !t.mask[5 * 5 + 1] && !t.mask[6 * 5 + 1] && !t.mask[9 * 5 + 4]);
    /* the same values the TRC and QTM fixtures hold in mm */
    CHECK_NEAR(gelos_take_xyz(&t, 0, 0)[1], 1612.4, 1e-9);
    CHECK_NEAR(gelos_take_xyz(&t, 11, 4)[0], -41.043, 1e-9);
    CHECK_NEAR(gelos_take_xyz(&t, 11, 4)[2], 55.729, 1e-9);
    gelos_take_free(&t);
    /* without a rate, the time column's steps give it */
    gelos_columns_opts_default(&o);
    o.unit_mm = 1000;
    CHECK_OK(
        gelos_columns_read_path(GELOS_SOURCE_DIR "/tests/fixtures/laugh_s2_u016.csv", &o, &t, &d),
        &d);
    CHECK_NEAR(t.rate, 120, 0.01);
    gelos_take_free(&t);
}

static void test_fixture_txt(void)
{
    gelos_take t;
    gelos_diag d;
    gelos_columns_opts o;
    FILE *f;
    gelos_diag_init(&d);
    gelos_columns_opts_default(&o);
    o.rate = 60;
    o.unit_mm = 1000;
    f = fopen(GELOS_SOURCE_DIR "/tests/fixtures/laugh_s2_u017.txt", "rb");
    CHECK(f != NULL);
    if (!f)
        return;
    CHECK_OK(gelos_columns_read_file(f, "laugh_s2_u017.txt", &o, &t, &d), &d);
    fclose(f);
    if (!t.n_frames)
        return;
    CHECK(t.n_frames == 4 && t.n_markers == 2 && t.rate == 60);
    CHECK(strcmp(t.marker_names[0], "Brow.L") == 0 && strcmp(t.marker_names[1], "Chin") == 0);
    CHECK(gelos_take_count_missing(&t) == 2); /* NaN row 2, empty cells row 4 */
    CHECK(!t.mask[1 * 2 + 1] && !t.mask[3 * 2 + 0]);
    CHECK_NEAR(gelos_take_xyz(&t, 2, 1)[1], 1533.8, 1e-9);
    CHECK(d.n_warn == 1 && strstr(d.warn[0], "1 columns are neither")); /* quality */
    gelos_take_free(&t);
}

static void test_patterns(void)
{
    gelos_take t;
    gelos_diag d;
    gelos_diag_init(&d);
    /* "Name X" with semicolons; a start time from the time column */
    CHECK_OK(read_text("time;Jaw X;Jaw Y;Jaw Z\n2.5;1;2;3\n2.6;4;5;6\n", "rate=10", &t, &d), &d);
    CHECK(t.n_markers == 1 && strcmp(t.marker_names[0], "Jaw") == 0);
    CHECK(t.start_time == 2.5 && t.rate == 10);
    CHECK(gelos_take_xyz(&t, 1, 0)[2] == 6);
    gelos_take_free(&t);
    /* a missing token of one's own; a partial triplet is missing with a warning */
    gelos_diag_init(&d);
    CHECK_OK(read_text("a_x,a_y,a_z,b_x,b_y,b_z\n1,2,3,-,-,-\n1,2,-,4,5,6\n", "rate=100,missing=-",
                       &t, &d),
             &d);
    CHECK(gelos_take_count_missing(&t) == 2);
    CHECK(d.n_warn == 1);
    gelos_take_free(&t);
    /* the same name twice */
    CHECK_OK(read_text("a_x,a_y,a_z,a_x,a_y,a_z\n1,2,3,4,5,6\n", "rate=1", &t, &d), &d);
    CHECK(strcmp(t.marker_names[1], "a (2)") == 0);
    gelos_take_free(&t);
    /* R quotes its names */
    CHECK_OK(read_text("\"t\",\"m.x\",\"m.y\",\"m.z\"\n0,1,2,3\n0.5,1,2,3\n", "", &t, &d), &d);
    CHECK(t.rate == 2 && t.n_markers == 1);
    gelos_take_free(&t);
}

static void expect(const char *text, const char *spec, gelos_status want, unsigned long line,
                   unsigned long col, const char *needle)
{
    gelos_take t;
    gelos_diag d;
    gelos_status st;
    gelos_diag_init(&d);
    st = read_text(text, spec, &t, &d);
    CHECK_MSG(st == want, "status %s for: %s", gelos_status_str(st), text);
    CHECK_MSG(d.line == line && (col == 0 || d.column == col), "at %lu:%lu, expected %lu:%lu (%s)",
              d.line, d.column, line, col, d.message);
    CHECK_MSG(strstr(d.message, needle) != NULL, "message \"%s\" lacks \"%s\"", d.message, needle);
    gelos_take_free(&t);
}

static void test_corrupt(void)
{
    expect("", "", GELOS_ERR_TRUNCATED, 0, 0, "empty file");
    expect("frame,time,jaw\n1,0,3\n", "", GELOS_ERR_FORMAT, 1, 1, "Name_x");
    expect("a_x,a_y,a_z\n1,2,3\n", "", GELOS_ERR_FORMAT, 0, 0, "frame rate");
    expect("a_x,a_y,a_z\n1,2,3\n1,2.2.2,3\n", "rate=1", GELOS_ERR_FORMAT, 3, 3, "'a'");
    expect("a_x,a_y,a_z\n1,2,\"3\n", "rate=1", GELOS_ERR_FORMAT, 2, 0, "closing quote");
    expect("a_x,a_y,a_z\n", "rate=0", GELOS_ERR_FORMAT, 0, 1, "rate=");
    expect("a_x,a_y,a_z\n", "rate=1,units=inch", GELOS_ERR_FORMAT, 0, 8, "units=");
    expect("a_x,a_y,a_z\n", "speed=1", GELOS_ERR_FORMAT, 0, 1, "expected rate, units");
    expect("a_x,a_y,a_z\n", "rate", GELOS_ERR_FORMAT, 0, 1, "key=value");
    expect("a_x,a_y,a_z\n", "rate=1", GELOS_ERR_FORMAT, 0, 0, "at least one frame");
}

int main(void)
{
    test_fixture_csv();
    test_fixture_txt();
    test_patterns();
    test_corrupt();
    return tu_finish("test_columns");
}
