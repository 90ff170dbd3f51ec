/* hmm/: windows and MLPG. The solution against numpy and SPTK is checked
 * by mlpg_check.py; here the exact cases and the errors. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_hmm.h"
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

int main(void)
{
    test_windows();
    test_exact();
    test_edges_and_errors();
    return tu_finish("test_hmm");
}
