/* Cubic spline interpolation with not-a-knot end conditions, the default of
 * scipy.interpolate.CubicSpline (and of MATLAB's spline), so that the short
 * gap filler can be checked against an implementation gelos did not write.
 *
 * Second-derivative form: with h_i = x_{i+1} - x_i and M_i = S''(x_i),
 *   h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1}
 *       = 6 ((y_{i+1} - y_i) / h_i - (y_i - y_{i-1}) / h_{i-1}),  0 < i < n-1
 * and not-a-knot: S''' continuous at x_1 and x_{n-2},
 *   h_1 M_0 - (h_0 + h_1) M_1 + h_0 M_2 = 0 (and its mirror at the end).
 * The point counts here are small (two short runs of samples), so the
 * system is solved densely with partial pivoting (gelos_la_solve).
 */
#include <math.h>
#include <string.h>

#include "clean_internal.h"

#define SPLINE_MAX 64

int cl_spline_eval(const double *xs, const double *ys, size_t n, const double *xq, size_t nq,
                   double *yq, double *work)
{
    double a[SPLINE_MAX * SPLINE_MAX], mm[SPLINE_MAX];
    size_t i, q;
    (void)work;
    if (n < 2 || n > SPLINE_MAX)
        return -1;
    if (n == 2) {
        for (q = 0; q < nq; q++) {
            double u = (xq[q] - xs[0]) / (xs[1] - xs[0]);
            yq[q] = ys[0] + u * (ys[1] - ys[0]);
        }
        return 0;
    }
    if (n == 3) {
        /* the parabola through the three points (Newton form) */
        double d01 = (ys[1] - ys[0]) / (xs[1] - xs[0]), d12 = (ys[2] - ys[1]) / (xs[2] - xs[1]);
        double d012 = (d12 - d01) / (xs[2] - xs[0]);
        for (q = 0; q < nq; q++)
            yq[q] = ys[0] + d01 * (xq[q] - xs[0]) + d012 * (xq[q] - xs[0]) * (xq[q] - xs[1]);
        return 0;
    }
    memset(a, 0, n * n * sizeof *a);
    {
        double h0 = xs[1] - xs[0], h1 = xs[2] - xs[1];
        double hb = xs[n - 2] - xs[n - 3], hl = xs[n - 1] - xs[n - 2];
        a[0] = h1;
        a[1] = -(h0 + h1);
        a[2] = h0;
        mm[0] = 0;
        for (i = 1; i + 1 < n; i++) {
            double hp = xs[i] - xs[i - 1], hn = xs[i + 1] - xs[i];
            a[i * n + i - 1] = hp;
            a[i * n + i] = 2 * (hp + hn);
            a[i * n + i + 1] = hn;
            mm[i] = 6 * ((ys[i + 1] - ys[i]) / hn - (ys[i] - ys[i - 1]) / hp);
        }
        a[(n - 1) * n + n - 3] = hl;
        a[(n - 1) * n + n - 2] = -(hb + hl);
        a[(n - 1) * n + n - 1] = hb;
        mm[n - 1] = 0;
    }
    if (gelos_la_solve(a, mm, n, 1e-300))
        return -1;
    for (q = 0; q < nq; q++) {
        double x = xq[q], h, u, v;
        size_t k = 0;
        while (k + 2 < n && x > xs[k + 1])
            k++;
        h = xs[k + 1] - xs[k];
        u = (xs[k + 1] - x) / h;
        v = (x - xs[k]) / h;
        yq[q] = u * ys[k] + v * ys[k + 1] +
                ((u * u * u - u) * mm[k] + (v * v * v - v) * mm[k + 1]) * h * h / 6.0;
    }
    return 0;
}
