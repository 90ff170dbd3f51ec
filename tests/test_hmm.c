/* hmm/: windows and MLPG. The solution against numpy and SPTK is checked
 * by mlpg_check.py; here the exact cases and the errors. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_hmm.h"
#include "gelos_hts.h"
#include "testutil.h"

static void test_windows(void)
{
    gelos_windows w;
    gelos_diag d;
    const double five[5] = {0.2, -0.1, 0, 0.1, -0.2}, even[2] = {1, 2};
    double many[11] = {0};
    gelos_diag_init(&d);
    gelos_windows_default(&w);
    CHECK(w.n == 3 && w.half[0] == 0 && w.half[1] == 1 && w.half[2] == 1);
    CHECK(w.coef[1][GELOS_MAX_WIN_HALF - 1] == -0.5 && w.coef[2][GELOS_MAX_WIN_HALF] == -2.0);
    CHECK(gelos_mlpg_band(&w) == 2);
    CHECK_OK(gelos_windows_set(&w, 1, five, 5, &d), &d);
    CHECK(w.half[1] == 2 && gelos_mlpg_band(&w) == 4 && w.n == 3);
    CHECK(w.coef[1][GELOS_MAX_WIN_HALF + 2] == -0.2);
    CHECK(gelos_windows_set(&w, 1, even, 2, &d) == GELOS_ERR_INVALID);
    CHECK(strstr(d.message, "odd") != NULL);
    CHECK(gelos_windows_set(&w, 1, many, 11, &d) == GELOS_ERR_INVALID);
    CHECK(gelos_windows_set(&w, 3, five, 5, &d) == GELOS_ERR_INVALID);
    w.n = 1;
    CHECK(gelos_windows_set(&w, 2, five, 5, &d) == GELOS_ERR_INVALID); /* a gap */
}

/* Features computed from a trajectory are matched exactly by it, so MLPG
 * must return that trajectory, whatever the variances. */
static void test_exact(void)
{
    enum { T = 257, DIM = 3 };
    gelos_windows w;
    gelos_diag d;
    double *x = malloc(T * DIM * sizeof *x), *mean = malloc(T * 3 * DIM * sizeof *mean);
    double *ivar = malloc(T * 3 * DIM * sizeof *ivar), *out = malloc(T * DIM * sizeof *out);
    double worst = 0;
    size_t t, q, k;
    gelos_diag_init(&d);
    gelos_windows_default(&w);
    for (t = 0; t < T; t++)
        for (q = 0; q < DIM; q++)
            x[t * DIM + q] = sin(0.05 * (double)t * (double)(q + 1)) + 0.01 * (double)t;
    for (t = 0; t < T; t++)
        for (q = 0; q < DIM; q++) {
            double prev = x[(t ? t - 1 : 0) * DIM + q], next = x[(t + 1 < T ? t + 1 : t) * DIM + q];
            double cur = x[t * DIM + q];
            mean[t * 3 * DIM + q] = cur;
            mean[t * 3 * DIM + DIM + q] = 0.5 * (next - prev);
            mean[t * 3 * DIM + 2 * DIM + q] = next - 2 * cur + prev;
            for (k = 0; k < 3; k++)
                ivar[t * 3 * DIM + k * DIM + q] = 1.0 / (0.01 + 0.3 * (double)((t * 7 + k) % 5));
        }
    CHECK_OK(gelos_mlpg(&w, mean, ivar, T, DIM, out, &d), &d);
    for (t = 0; t < T * DIM; t++)
        if (fabs(out[t] - x[t]) > worst)
            worst = fabs(out[t] - x[t]);
    CHECK_MSG(worst < 1e-10, "largest difference %.3g", worst);
    /* without the statics' pull (static inverse variance tiny), the
     * dynamics alone still give it back up to its level */
    for (t = 0; t < T; t++)
        for (q = 0; q < DIM; q++)
            ivar[t * 3 * DIM + q] = 1e-6;
    CHECK_OK(gelos_mlpg(&w, mean, ivar, T, DIM, out, &d), &d);
    worst = 0;
    for (t = 0; t < T * DIM; t++)
        if (fabs(out[t] - x[t]) > worst)
            worst = fabs(out[t] - x[t]);
    CHECK_MSG(worst < 1e-6, "largest difference %.3g", worst);
    free(x);
    free(mean);
    free(ivar);
    free(out);
}

/* One frame and two frames: only the static window fits; the answer is the
 * static mean. A frame with no constraint at all is singular. */
static void test_edges_and_errors(void)
{
    gelos_windows w;
    gelos_diag d;
    double mean[6] = {3.0, 9.0, 9.0, -1.0, 9.0, 9.0}, ivar[6] = {2.0, 1.0, 1.0, 4.0, 1.0, 1.0};
    double out[2], wuw[2 * 3], wum[2];
    gelos_diag_init(&d);
    gelos_windows_default(&w);
    CHECK_OK(gelos_mlpg(&w, mean, ivar, 1, 1, out, &d), &d);
    CHECK(out[0] == 3.0);
    CHECK_OK(gelos_mlpg(&w, mean, ivar, 2, 1, out, &d), &d);
    CHECK(out[0] == 3.0 && out[1] == -1.0);
    gelos_mlpg_normal_eq(&w, mean, ivar, 2, 3, 1, wuw, wum);
    CHECK(wuw[0] == 2.0 && wuw[1] == 0.0 && wuw[3] == 4.0 && wum[0] == 6.0);
    ivar[3] = 0; /* frame 2 unconstrained */
    CHECK(gelos_mlpg(&w, mean, ivar, 2, 1, out, &d) == GELOS_ERR_NUMERIC);
    CHECK(strstr(d.message, "dimension 1") != NULL);
    CHECK(gelos_mlpg(&w, mean, ivar, 0, 1, out, &d) == GELOS_ERR_INVALID);
}

/* HTS window files: written with the fewest exact digits, read back, and
 * bad ones refused with their line and column. */
static void test_win_files(void)
{
    const double d1[3] = {-0.5, 0.0, 0.5}, third[3] = {1.0 / 3, -2.0 / 3, 1e-300};
    double c[9];
    size_t n;
    char path[512];
    gelos_windows w, def;
    gelos_diag d;
    FILE *f;
    char text[128];
    static const struct {
        const char *text;
        unsigned long line, col;
        const char *why;
    } bad[] = {
        {"", 1, 1, "number of coefficients"},
        {"2 -1 1\n", 1, 1, "odd"},
        {"3 -0.5 0\n", 2, 1, "coefficient 3 of 3"},
        {"3 -0.5 x 0.5\n", 1, 8, "coefficient 2 of 3 as a number"},
        {"3 -0.5 0 0.5\n\n 7\n", 3, 2, "end of the file"},
        {"11 0 0 0 0 0 0 0 0 0 0 0\n", 1, 1, "up to 9"},
        {"-3 1 2 3\n", 1, 1, "odd"},
    };
    size_t i;
    gelos_diag_init(&d);
    snprintf(path, sizeof path, "%s/pc.win2", GELOS_TEST_TMP);
    CHECK_OK(gelos_hts_win_write_path(path, d1, 3, &d), &d);
    f = fopen(path, "rb");
    n = f ? fread(text, 1, sizeof text - 1, f) : 0;
    text[n] = 0;
    if (f)
        fclose(f);
    CHECK_MSG(strcmp(text, "3 -0.5 0 0.5\n") == 0, "'%s'", text);
    CHECK_OK(gelos_hts_win_read_path(path, c, 9, &n, &d), &d);
    CHECK(n == 3 && c[0] == -0.5 && c[1] == 0 && c[2] == 0.5);
    gelos_windows_default(&def);
    w = def;
    CHECK_OK(gelos_windows_set(&w, 1, c, n, &d), &d);
    CHECK(memcmp(&w, &def, sizeof w) == 0);
    CHECK_OK(gelos_hts_win_write_path(path, third, 3, &d), &d);
    CHECK_OK(gelos_hts_win_read_path(path, c, 9, &n, &d), &d);
    CHECK(n == 3 && c[0] == 1.0 / 3 && c[1] == -2.0 / 3 && c[2] == 1e-300);
    CHECK_OK(gelos_hts_win_read_mem("\xef\xbb\xbf 1\r\n  1.0 \r\n", 15, "m.win", c, 9, &n, &d), &d);
    CHECK(n == 1 && c[0] == 1.0);
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        gelos_status st =
            gelos_hts_win_read_mem(bad[i].text, strlen(bad[i].text), "b.win", c, 9, &n, &d);
        CHECK_MSG(st == GELOS_ERR_FORMAT && n == 0, "case %zu: status %d", i, (int)st);
        CHECK_MSG(d.line == bad[i].line && d.column == bad[i].col, "case %zu: %lu:%lu %s", i,
                  d.line, d.column, d.message);
        CHECK_MSG(strstr(d.message, bad[i].why) != NULL, "case %zu: %s", i, d.message);
    }
    CHECK(gelos_hts_win_read_path("/nonexistent/x.win", c, 9, &n, &d) == GELOS_ERR_NOT_FOUND);
}

/* Blinks on a made-up opening: two dips are found where they are, a model
 * fitted on them reproduces their shape, plans are seeded, and applying a
 * blink closes the eye at the shape's zero. */
static void test_blinks(void)
{
    enum { N = 1000 };
    double open[N], upper[N * 3], lower[N * 3];
    const double *op[1] = {open};
    size_t len[1] = {N}, nb, np1, np2, f, k;
    gelos_blink *b = NULL, *p1 = NULL, *p2 = NULL;
    const gelos_blink *bl[1];
    gelos_blink_model m;
    gelos_diag d;
    static const size_t starts[3] = {200, 480, 800};
    gelos_diag_init(&d);
    for (f = 0; f < N; f++)
        open[f] = 10.0 + 0.01 * sin(0.3 * (double)f);
    for (k = 0; k < 3; k++)
        for (f = 0; f < 16; f++) /* a V: shut at frame 8 */
            open[starts[k] + f] = 10.0 * fabs((double)f - 7.5) / 8.0;
    open[600] = NAN;
    CHECK(gelos_blink_detect(open, N, 100.0, NULL, &b, &nb) == GELOS_OK);
    CHECK_MSG(nb == 3, "%zu blinks", nb);
    for (k = 0; k < nb && k < 3; k++)
        CHECK_MSG(b[k].start >= starts[k] && b[k].start <= starts[k] + 1 && b[k].len >= 14 &&
                      b[k].len <= 16,
                  "blink %zu at %zu for %zu", k, b[k].start, b[k].len);
    bl[0] = b;
    CHECK_OK(gelos_blink_model_fit(op, len, bl, &nb, 1, 100.0, &m, &d), &d);
    CHECK(m.n_delay == 2 && m.n_dur == 3 && m.shape_len >= 14 && m.shape_len <= 16);
    CHECK(m.shape[0] > 0.8 && m.shape[m.shape_len - 1] > 0.8);
    CHECK(m.shape[m.shape_len / 2] < 0.2 || m.shape[m.shape_len / 2 - 1] < 0.2);
    CHECK(gelos_blink_plan(&m, 6000, 5, &p1, &np1) == GELOS_OK && np1 > 5);
    CHECK(gelos_blink_plan(&m, 6000, 5, &p2, &np2) == GELOS_OK && np2 == np1);
    CHECK(p1 && p2 && memcmp(p1, p2, np1 * sizeof *p1) == 0);
    for (k = 1; k < np1; k++)
        CHECK(p1[k].start >= p1[k - 1].start + p1[k - 1].len);
    for (f = 0; f < N; f++) {
        upper[3 * f] = 1;
        upper[3 * f + 1] = 12;
        upper[3 * f + 2] = 0;
        lower[3 * f] = 1;
        lower[3 * f + 1] = 2;
        lower[3 * f + 2] = 0;
    }
    {
        gelos_blink one = {100, m.shape_len};
        size_t zero = 0;
        for (k = 1; k < m.shape_len; k++)
            if (m.shape[k] < m.shape[zero])
                zero = k;
        gelos_blink_apply(&m, &one, 1, upper, lower, N, 3);
        CHECK_NEAR(upper[3 * (100 + zero) + 1], 2.0, 1e-12);
        CHECK_NEAR(upper[3 * 99 + 1], 12.0, 0);
        CHECK(upper[3 * 100 + 1] > 9.0);
    }
    gelos_blink_model_free(&m);
    gelos_blink_model_free(NULL);
    nb = 1;
    CHECK(gelos_blink_model_fit(op, len, bl, &nb, 1, 100.0, &m, &d) == GELOS_ERR_INVALID);
    gelos_free(b);
    gelos_free(p1);
    gelos_free(p2);
}

/* The blink model file: exact round trip; bad files named by line. */
static void test_blink_file(void)
{
    double shape[4] = {1.0, 0.1, 0.0, 0.9}, delay[3] = {2.5, 3.25, 0.1 + 0.2}, dur[2] = {0.15, 0.2};
    double w[3] = {0.25, 0.5, 0.25};
    double onset[2] = {0.5, 1.25}, ow[2] = {0.75, 0.25};
    gelos_blink_model m = {.rate = 100.0,
                           .shape_len = 4,
                           .shape = shape,
                           .n_delay = 3,
                           .delay = delay,
                           .delay_w = w,
                           .delay_bw = 0.6,
                           .n_onset = 2,
                           .onset = onset,
                           .onset_w = ow,
                           .onset_bw = 0.2,
                           .n_dur = 2,
                           .dur = dur,
                           .dur_bw = 0.01},
                      r;
    char path[512];
    gelos_diag d;
    static const struct {
        const char *text;
        unsigned long line;
        const char *why;
    } bad[] = {
        {"[1]", 1, "object"},
        {"{\"stage\": \"segment\"}", 1, "stage"},
        {"{\"stage\": \"blinks\",\n\"rate\": -1}", 2, "rate"},
        {"{\"stage\": \"blinks\", \"rate\": 100,\n\"shape\": [1]}", 2, "shape"},
        {"{\"stage\": \"blinks\", \"rate\": 100, \"shape\": [1, 0],\n\"delays_s\": [1, -2]}", 2,
         "delays_s"},
        {"{\"stage\": \"blinks\", \"rate\": 100, \"shape\": [1, 0], \"delays_s\": [1],\n"
         "\"delay_bandwidth_s\": 0.5, \"durations_s\": [0.2]}",
         1, "duration_bandwidth_s"},
        {"{\"stage\": \"blinks\",", 1, "expected"},
        {"{\"stage\": \"blinks\", \"rate\": 100, \"shape\": [1, 0], \"delays_s\": [1, 2],\n"
         "\"delay_bandwidth_s\": 0.5, \"durations_s\": [0.2], \"duration_bandwidth_s\": 0.1,\n"
         "\"delay_weights\": [1]}",
         3, "one per value"},
        {"{\"stage\": \"blinks\", \"rate\": 100, \"shape\": [1, 0], \"delays_s\": [1, 2],\n"
         "\"delay_bandwidth_s\": 0.5, \"durations_s\": [0.2], \"duration_bandwidth_s\": 0.1,\n"
         "\"delay_weights\": [1,\n0]}",
         4, "positive"},
        {"{\"stage\": \"blinks\", \"rate\": 100, \"shape\": [1, 0], \"delays_s\": [1, 2],\n"
         "\"delay_bandwidth_s\": 0.5, \"durations_s\": [0.2], \"duration_bandwidth_s\": 0.1,\n"
         "\"onsets_s\": [1]}",
         1, "onset_bandwidth_s"},
    };
    size_t i;
    gelos_diag_init(&d);
    snprintf(path, sizeof path, "%s/blinks.json", GELOS_TEST_TMP);
    CHECK_OK(gelos_blink_model_write_path(path, &m, &d), &d);
    CHECK_OK(gelos_blink_model_read_path(path, &r, &d), &d);
    CHECK(r.rate == 100.0 && r.shape_len == 4 && r.n_delay == 3 && r.n_dur == 2);
    CHECK(memcmp(r.shape, shape, sizeof shape) == 0 && memcmp(r.delay, delay, sizeof delay) == 0);
    CHECK(memcmp(r.dur, dur, sizeof dur) == 0 && r.delay_bw == 0.6 && r.dur_bw == 0.01);
    CHECK(r.delay_w && memcmp(r.delay_w, w, sizeof w) == 0);
    CHECK(r.n_onset == 2 && r.onset_bw == 0.2 && memcmp(r.onset, onset, sizeof onset) == 0 &&
          r.onset_w && memcmp(r.onset_w, ow, sizeof ow) == 0);
    gelos_blink_model_free(&r);
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        gelos_status st =
            gelos_blink_model_read_mem(bad[i].text, strlen(bad[i].text), "b.json", &r, &d);
        CHECK_MSG(st == GELOS_ERR_FORMAT, "case %zu: status %d", i, (int)st);
        CHECK_MSG(d.line == bad[i].line, "case %zu: line %lu: %s", i, d.line, d.message);
        CHECK_MSG(strstr(d.message, bad[i].why) != NULL, "case %zu: %s", i, d.message);
        CHECK(r.shape == NULL && r.delay == NULL);
    }
}

int main(void)
{
    test_windows();
    test_exact();
    test_edges_and_errors();
    test_win_files();
    test_blinks();
    test_blink_file();
    return tu_finish("test_hmm");
}
