/* Objective scores of generated trajectories (see gelos_eval.h). */
#include <math.h>
#include <stdlib.h>

#include "gelos_eval.h"

double gelos_eval_marker_rmse(const double *a, const double *b, size_t n, size_t m, size_t stride,
                              double *per_marker)
{
    double sum = 0;
    size_t k, t, q;
    if (!n || !m)
        return 0;
    for (k = 0; k < m; k++) {
        double se = 0, r;
        for (t = 0; t < n; t++)
            for (q = 0; q < 3; q++) {
                double e = a[t * stride + 3 * k + q] - b[t * stride + 3 * k + q];
                se += e * e;
            }
        r = sqrt(se / (double)n);
        if (per_marker)
            per_marker[k] = r;
        sum += r;
    }
    return sum / (double)m;
}

double gelos_eval_corr(const double *x, const double *y, size_t n, size_t stride)
{
    double mx = 0, my = 0, sxy = 0, sxx = 0, syy = 0;
    size_t i;
    if (n < 2)
        return 0;
    for (i = 0; i < n; i++) {
        mx += x[i * stride];
        my += y[i * stride];
    }
    mx /= (double)n;
    my /= (double)n;
    for (i = 0; i < n; i++) {
        double a = x[i * stride] - mx, b = y[i * stride] - my;
        sxy += a * b;
        sxx += a * a;
        syy += b * b;
    }
    /* a still signal (the still-head baseline) is float noise about its
     * mean at best: no correlation rather than an accident of rounding */
    if (!(sxx > 1e-12 * (double)n) || !(syy > 1e-12 * (double)n))
        return 0;
    return sxy / sqrt(sxx * syy);
}

double gelos_eval_var(const double *x, size_t n, size_t stride)
{
    double m = 0, s = 0;
    size_t i;
    if (!n)
        return 0;
    for (i = 0; i < n; i++)
        m += x[i * stride];
    m /= (double)n;
    for (i = 0; i < n; i++)
        s += (x[i * stride] - m) * (x[i * stride] - m);
    return s / (double)n;
}

static uint64_t splitmix64(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* numpy.percentile's default (linear) on sorted v[n] */
static double percentile(const double *v, size_t n, double p)
{
    double h = p / 100.0 * (double)(n - 1);
    size_t i = (size_t)floor(h);
    if (i + 1 >= n)
        return v[n - 1];
    return v[i] + (h - (double)i) * (v[i + 1] - v[i]);
}

gelos_status gelos_eval_bootstrap(const double *x, size_t n, size_t n_resamples, uint64_t seed,
                                  double *mean, double *lo, double *hi)
{
    double *means, s = 0;
    uint64_t state = seed;
    size_t r, i;
    *mean = *lo = *hi = 0;
    if (!n_resamples)
        return GELOS_ERR_INVALID;
    if (!n)
        return GELOS_OK;
    for (i = 0; i < n; i++)
        s += x[i];
    *mean = s / (double)n;
    if (!(means = gelos_mallocarray(n_resamples, sizeof *means)))
        return GELOS_ERR_NOMEM;
    for (r = 0; r < n_resamples; r++) {
        double sr = 0;
        for (i = 0; i < n; i++)
            sr += x[splitmix64(&state) % n];
        means[r] = sr / (double)n;
    }
    qsort(means, n_resamples, sizeof *means, cmp_double);
    *lo = percentile(means, n_resamples, 2.5);
    *hi = percentile(means, n_resamples, 97.5);
    gelos_free(means);
    return GELOS_OK;
}
