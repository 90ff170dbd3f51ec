/* Dense solves and factorisations (gelos_linalg.h). The matrices of the
 * callers are small (a cubic fit's 4 x 4 normal equations, a spline's
 * tridiagonal-plus-corners system of at most 64 points, a PPCA posterior
 * of rank <= 40, GMM covariances of 2 to 64 dimensions), so these are the
 * textbook loops, kept free of LAPACK: a LAPACK call from the GMM's EM
 * threads can wake the BLAS's thread pool to spin against them. */
#include <math.h>

#include "gelos_linalg.h"

gelos_status gelos_la_solve(double *a, double *b, size_t n, double tiny)
{
    size_t i, j, r, p;
    for (j = 0; j < n; j++) {
        p = j;
        for (r = j + 1; r < n; r++)
            if (fabs(a[r * n + j]) > fabs(a[p * n + j]))
                p = r;
        if (fabs(a[p * n + j]) < tiny)
            return GELOS_ERR_NUMERIC;
        if (p != j) {
            for (i = 0; i < n; i++) {
                double t = a[j * n + i];
                a[j * n + i] = a[p * n + i];
                a[p * n + i] = t;
            }
            {
                double t = b[j];
                b[j] = b[p];
                b[p] = t;
            }
        }
        for (r = j + 1; r < n; r++) {
            double f = a[r * n + j] / a[j * n + j];
            /* a zero below the pivot (a spline's band, a fit's odd sums
             * of a symmetric context) leaves its row as it is */
            if (f == 0)
                continue;
            for (i = j; i < n; i++)
                a[r * n + i] -= f * a[j * n + i];
            b[r] -= f * b[j];
        }
    }
    for (j = n; j-- > 0;) {
        double v = b[j];
        for (i = j + 1; i < n; i++)
            v -= a[j * n + i] * b[i];
        b[j] = v / a[j * n + j];
    }
    return GELOS_OK;
}

gelos_status gelos_la_lu(double *a, size_t n, double tiny, size_t *piv)
{
    size_t i, j, r, p;
    for (j = 0; j < n; j++) {
        p = j;
        for (r = j + 1; r < n; r++)
            if (fabs(a[r * n + j]) > fabs(a[p * n + j]))
                p = r;
        if (fabs(a[p * n + j]) < tiny)
            return GELOS_ERR_NUMERIC;
        piv[j] = p;
        if (p != j)
            for (i = 0; i < n; i++) {
                double t = a[j * n + i];
                a[j * n + i] = a[p * n + i];
                a[p * n + i] = t;
            }
        for (r = j + 1; r < n; r++) {
            double f = a[r * n + j] / a[j * n + j];
            if (f != 0)
                for (i = j + 1; i < n; i++)
                    a[r * n + i] -= f * a[j * n + i];
            /* below the diagonal gelos_la_solve leaves what no later step
             * reads; the multiplier takes its place */
            a[r * n + j] = f;
        }
    }
    return GELOS_OK;
}

void gelos_la_lu_solve_m(const double *lu, const size_t *piv, size_t n, double *b, size_t m)
{
    size_t i, j, r, k;
    /* a row swapped at step j holds values no step before it moved, so
     * the swaps may all come first */
    for (j = 0; j < n; j++)
        if (piv[j] != j)
            for (k = 0; k < m; k++) {
                double t = b[k * n + j];
                b[k * n + j] = b[k * n + piv[j]];
                b[k * n + piv[j]] = t;
            }
    for (j = 0; j < n; j++)
        for (r = j + 1; r < n; r++) {
            double f = lu[r * n + j];
            if (f != 0)
                for (k = 0; k < m; k++)
                    b[k * n + r] -= f * b[k * n + j];
        }
    for (j = n; j-- > 0;)
        for (k = 0; k < m; k++) {
            double v = b[k * n + j], *bk = b + k * n;
            for (i = j + 1; i < n; i++)
                v -= lu[j * n + i] * bk[i];
            bk[j] = v / lu[j * n + j];
        }
}

void gelos_la_lu_solve(const double *lu, const size_t *piv, size_t n, double *b)
{
    gelos_la_lu_solve_m(lu, piv, n, b, 1);
}

gelos_status gelos_la_cholesky(const double *S, size_t n, double *L)
{
    size_t i, j, q;
    for (i = 0; i < n; i++) {
        for (j = 0; j <= i; j++) {
            double v = S[i * n + j];
            for (q = 0; q < j; q++)
                v -= L[i * n + q] * L[j * n + q];
            if (i == j) {
                if (!(v > 0))
                    return GELOS_ERR_NUMERIC;
                L[i * n + i] = sqrt(v);
            } else {
                L[i * n + j] = v / L[j * n + j];
            }
        }
        for (j = i + 1; j < n; j++)
            L[i * n + j] = 0;
    }
    return GELOS_OK;
}

void gelos_la_forward(const double *L, size_t n, double *b)
{
    size_t i, p;
    for (i = 0; i < n; i++) {
        double v = b[i];
        for (p = 0; p < i; p++)
            v -= L[i * n + p] * b[p];
        b[i] = v / L[i * n + i];
    }
}

void gelos_la_backward_t(const double *L, size_t n, double *b)
{
    size_t i, p;
    for (i = n; i-- > 0;) {
        double v = b[i];
        for (p = i + 1; p < n; p++)
            v -= L[p * n + i] * b[p];
        b[i] = v / L[i * n + i];
    }
}

void gelos_la_chol_solve(const double *L, size_t n, double *b)
{
    gelos_la_forward(L, n, b);
    gelos_la_backward_t(L, n, b);
}

void gelos_la_chol_solve3(const double *L, size_t n, double *b)
{
    double *b0 = b, *b1 = b + n, *b2 = b + 2 * n;
    size_t i, p;
    for (i = 0; i < n; i++) {
        double v0 = b0[i], v1 = b1[i], v2 = b2[i], l;
        for (p = 0; p < i; p++) {
            l = L[i * n + p];
            v0 -= l * b0[p];
            v1 -= l * b1[p];
            v2 -= l * b2[p];
        }
        l = L[i * n + i];
        b0[i] = v0 / l;
        b1[i] = v1 / l;
        b2[i] = v2 / l;
    }
    for (i = n; i-- > 0;) {
        double v0 = b0[i], v1 = b1[i], v2 = b2[i], l;
        for (p = i + 1; p < n; p++) {
            l = L[p * n + i];
            v0 -= l * b0[p];
            v1 -= l * b1[p];
            v2 -= l * b2[p];
        }
        l = L[i * n + i];
        b0[i] = v0 / l;
        b1[i] = v1 / l;
        b2[i] = v2 / l;
    }
}

/* Wirth's selection: partition around v[k] until k is between the parts. */
double gelos_la_kth_smallest(double *v, size_t n, size_t k)
{
    long l = 0, r = (long)n - 1, kk = (long)k;
    while (l < r) {
        double x = v[kk];
        long i = l, j = r;
        do {
            while (v[i] < x)
                i++;
            while (x < v[j])
                j--;
            if (i <= j) {
                double tmp = v[i];
                v[i] = v[j];
                v[j] = tmp;
                i++;
                j--;
            }
        } while (i <= j);
        if (j < kk)
            l = i;
        if (kk < i)
            r = j;
    }
    return v[kk];
}
