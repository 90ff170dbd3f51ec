/* Maximum-likelihood parameter generation (Tokuda et al. 2000), the
 * trajectory step of generation: per static dimension, the normal
 * equations of the windowed features, a banded LDL' factorisation, and
 * forward and backward substitution. Formulas in gelos_hmm.h. */
#include <string.h>

#include "gelos_hmm.h"

void gelos_windows_default(gelos_windows *w)
{
    static const double d1[3] = {-0.5, 0.0, 0.5}, d2[3] = {1.0, -2.0, 1.0}, s[1] = {1.0};
    memset(w, 0, sizeof *w);
    gelos_windows_set(w, 0, s, 1, NULL);
    gelos_windows_set(w, 1, d1, 3, NULL);
    gelos_windows_set(w, 2, d2, 3, NULL);
}

gelos_status gelos_windows_set(gelos_windows *w, size_t i, const double *coef, size_t n,
                               gelos_diag *d)
{
    size_t k;
    int h;
    if (i > w->n || i >= GELOS_MAX_WINDOWS)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "window %zu: at most %d windows, set in order", i + 1,
                              GELOS_MAX_WINDOWS);
    if (n == 0 || n % 2 == 0 || n > 2 * GELOS_MAX_WIN_HALF + 1)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "window %zu: expected an odd number of coefficients up to %d, "
                              "found %zu",
                              i + 1, 2 * GELOS_MAX_WIN_HALF + 1, n);
    h = (int)(n / 2);
    memset(w->coef[i], 0, sizeof w->coef[i]);
    for (k = 0; k < n; k++)
        w->coef[i][GELOS_MAX_WIN_HALF - h + (int)k] = coef[k];
    w->half[i] = h;
    if (i == w->n)
        w->n++;
    return GELOS_OK;
}

size_t gelos_mlpg_band(const gelos_windows *w)
{
    size_t i;
    int h = 0;
    for (i = 0; i < w->n; i++)
        if (w->half[i] > h)
            h = w->half[i];
    return 2 * (size_t)h;
}

void gelos_mlpg_normal_eq(const gelos_windows *w, const double *mean, const double *ivar, size_t T,
                          size_t stride, size_t kstride, double *wuw, double *wum)
{
    size_t band = gelos_mlpg_band(w), t, k;
    memset(wuw, 0, T * (band + 1) * sizeof *wuw);
    memset(wum, 0, T * sizeof *wum);
    for (t = 0; t < T; t++)
        for (k = 0; k < w->n; k++) {
            const int h = w->half[k];
            const double *c = w->coef[k] + GELOS_MAX_WIN_HALF;
            double iv = ivar[t * stride + k * kstride], mu = mean[t * stride + k * kstride];
            int a, b;
            /* a window reaching outside the sequence is not used there */
            if (iv == 0 || (size_t)h > t || t + (size_t)h >= T)
                continue;
            for (a = -h; a <= h; a++) {
                size_t row = t - (size_t)h + (size_t)(a + h); /* t + a */
                if (c[a] == 0)
                    continue;
                wum[row] += iv * mu * c[a];
                for (b = a; b <= h; b++)
                    wuw[row * (band + 1) + (size_t)(b - a)] += iv * c[a] * c[b];
            }
        }
}

gelos_status gelos_mlpg_ldl(double *wuw, size_t T, size_t band)
{
    size_t t, i, j, w = band + 1;
    for (t = 0; t < T; t++) {
        double *r = wuw + t * w;
        for (j = 1; j <= band && j <= t; j++) {
            const double *p = wuw + (t - j) * w;
            r[0] -= p[j] * p[j] * p[0];
        }
        if (!(r[0] > 0))
            return GELOS_ERR_NUMERIC;
        for (i = 1; i <= band; i++) {
            for (j = 1; i + j <= band && j <= t; j++) {
                const double *p = wuw + (t - j) * w;
                r[i] -= p[j] * p[i + j] * p[0];
            }
            r[i] /= r[0];
        }
    }
    return GELOS_OK;
}

void gelos_mlpg_solve_ldl(const double *wuw, size_t T, size_t band, const double *wum, double *c)
{
    size_t t, j, w = band + 1;
    /* L y = wum, then D z = y */
    for (t = 0; t < T; t++) {
        double y = wum[t];
        for (j = 1; j <= band && j <= t; j++)
            y -= wuw[(t - j) * w + j] * c[t - j];
        c[t] = y;
    }
    for (t = 0; t < T; t++)
        c[t] /= wuw[t * w];
    /* L' c = z, from the end */
    for (t = T; t-- > 0;) {
        double v = c[t];
        for (j = 1; j <= band && t + j < T; j++)
            v -= wuw[t * w + j] * c[t + j];
        c[t] = v;
    }
}

gelos_status gelos_mlpg(const gelos_windows *w, const double *mean, const double *ivar, size_t T,
                        size_t dim, double *out, gelos_diag *d)
{
    size_t band = gelos_mlpg_band(w), q, t;
    double *wuw, *wum;
    gelos_status st = GELOS_OK;
    if (T == 0 || dim == 0 || w->n == 0)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "MLPG of %zu frames, %zu dimensions, %zu windows", T, dim, w->n);
    wuw = gelos_mallocarray(T, (band + 1) * sizeof *wuw);
    wum = gelos_mallocarray(T, sizeof *wum);
    if (!wuw || !wum) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto done;
    }
    for (q = 0; q < dim && !st; q++) {
        gelos_mlpg_normal_eq(w, mean + q, ivar + q, T, w->n * dim, dim, wuw, wum);
        if (gelos_mlpg_ldl(wuw, T, band)) {
            st = gelos_diag_set(d, GELOS_ERR_NUMERIC, "", 0, 0, -1,
                                "MLPG of dimension %zu: the normal equations are singular "
                                "(a frame without a finite static variance?)",
                                q + 1);
            break;
        }
        gelos_mlpg_solve_ldl(wuw, T, band, wum, wum);
        for (t = 0; t < T; t++)
            out[t * dim + q] = wum[t];
    }
done:
    gelos_free(wuw);
    gelos_free(wum);
    return st;
}
