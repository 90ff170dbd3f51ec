/* PCA by eigen-decomposition of the covariance matrix (paper section 3).
 *
 * The covariance is accumulated block by block of centred rows, so no
 * centred copy of the whole corpus is made; LAPACK's dsyevr (MRRR) gives
 * every eigenpair. scikit-learn's PCA takes the SVD of the centred data
 * instead; its explained_variance_ are the same eigenvalues
 * (tests/segment_sklearn.py checks it).
 *
 * The result is the same bytes on any number of cores: the covariance sum
 * and the eigen solve are numeric/'s (gelos_la_cov_add, gelos_la_sym_eig),
 * in a fixed order with the BLAS held to one thread. */
#include <cblas.h>
#include <math.h>
#include <string.h>

#include "gelos_corpus.h"
#include "gelos_linalg.h"

#define BLOCK_ROWS 4096

/* Rows [r0, r0 + nr) of X, scaled and centred, into Y[nr][dim]; rows with
 * use == 0 are skipped. Returns how many rows were written. */
static size_t centred_block(const double *X, size_t r0, size_t nr, size_t dim, const uint8_t *use,
                            const double *scale, const double *mean, double *Y)
{
    size_t i, j, m = 0;
    for (i = r0; i < r0 + nr; i++) {
        const double *x = X + i * dim;
        double *y = Y + m * dim;
        if (use && !use[i])
            continue;
        for (j = 0; j < dim; j++)
            y[j] = x[j] * (scale ? scale[j] : 1.0) - mean[j];
        m++;
    }
    return m;
}

gelos_status gelos_pca_fit(const double *X, size_t n, size_t dim, const uint8_t *use,
                           const double *scale, const char *kind, gelos_pca_model *m, gelos_diag *d)
{
    double *cov = NULL, *Y = NULL, *w = NULL, *z = NULL;
    int info = 0;
    size_t i, j, nu = 0, r0, nb;
    gelos_status st;

    memset(m, 0, sizeof *m);
    if (dim == 0 || dim > 20000)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "PCA of %zu dimensions", dim);
    for (i = 0; i < n; i++)
        nu += !use || use[i];
    if (nu < 2)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "PCA needs at least 2 frames, got %zu", nu);
    st = gelos_pca_model_alloc(m, kind, dim, dim);
    if (st)
        return gelos_diag_set(d, st, "", 0, 0, -1, "out of memory");
    m->n_frames = nu;
    cov = gelos_calloc(dim * dim, sizeof *cov);
    Y = gelos_mallocarray((size_t)BLOCK_ROWS * dim, sizeof *Y);
    w = gelos_mallocarray(dim, sizeof *w);
    z = gelos_mallocarray(dim * dim, sizeof *z);
    if (!cov || !Y || !w || !z) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto fail;
    }
    for (j = 0; j < dim; j++)
        m->scale[j] = scale ? scale[j] : 1.0;
    /* mean (Kahan-free two-pass: the sums are of moderate size) */
    for (i = 0; i < n; i++) {
        if (use && !use[i])
            continue;
        for (j = 0; j < dim; j++)
            m->mean[j] += X[i * dim + j] * m->scale[j];
    }
    for (j = 0; j < dim; j++)
        m->mean[j] /= (double)nu;
    for (j = 0; j < dim; j++)
        if (!isfinite(m->mean[j])) {
            st = gelos_diag_set(d, GELOS_ERR_NUMERIC, "", 0, 0, -1,
                                "PCA: column %zu holds a non-finite value", j + 1);
            goto fail;
        }
    for (r0 = 0; r0 < n; r0 += BLOCK_ROWS) {
        size_t nr = n - r0 < BLOCK_ROWS ? n - r0 : BLOCK_ROWS;
        nb = centred_block(X, r0, nr, dim, use, m->scale, m->mean, Y);
        gelos_la_cov_add(cov, Y, nb, dim);
    }
    gelos_la_cov_finish(cov, dim, nu);

    st = gelos_la_sym_eig(cov, dim, w, z, &info);
    if (st) {
        if (st == GELOS_ERR_NOMEM)
            st = gelos_diag_set(d, st, "", 0, 0, -1, "out of memory");
        else
            st = gelos_diag_set(d, st, "", 0, 0, -1,
                                "LAPACK dsyevr failed (info %d, %zu dimensions)", info, dim);
        goto fail;
    }
    /* ascending -> descending; columns of z are the eigenvectors */
    m->total_variance = 0;
    for (i = 0; i < dim; i++) {
        size_t src = dim - 1 - i, big = 0;
        double *row = m->components + i * dim;
        double v = w[src] < 0 ? 0.0 : w[src]; /* round-off below zero */
        double along = 0, mnorm = 0;
        m->variance[i] = v;
        m->total_variance += v;
        for (j = 0; j < dim; j++) {
            row[j] = z[j * dim + src];
            if (fabs(row[j]) > fabs(row[big]))
                big = j;
            along += row[j] * m->mean[j];
            mnorm += m->mean[j] * m->mean[j];
        }
        /* Sign: the data are deltas from a reference (the neutral face), so
         * the component points from the reference towards the mean of the
         * data: positive scores are deformation, the reference scores
         * negative. When the mean lies (almost) on the component's null
         * space, the largest loading is made positive instead. */
        if (fabs(along) > 1e-9 * sqrt(mnorm) && fabs(along) > 1e-12) {
            if (along < 0)
                for (j = 0; j < dim; j++)
                    row[j] = -row[j];
        } else if (row[big] < 0) {
            for (j = 0; j < dim; j++)
                row[j] = -row[j];
        }
    }
    st = GELOS_OK;
    goto done;
fail:
    gelos_pca_model_free(m);
done:
    gelos_free(cov);
    gelos_free(Y);
    gelos_free(w);
    gelos_free(z);
    return st;
}

gelos_status gelos_pca_scores(const gelos_pca_model *m, const double *X, size_t n, size_t k,
                              double *pc)
{
    double *Y;
    size_t r0, dim = m->dim;
    if (k == 0 || k > m->n_comp)
        return GELOS_ERR_INVALID;
    Y = gelos_mallocarray((size_t)BLOCK_ROWS * dim, sizeof *Y);
    if (!Y)
        return GELOS_ERR_NOMEM;
    for (r0 = 0; r0 < n; r0 += BLOCK_ROWS) {
        size_t nr = n - r0 < BLOCK_ROWS ? n - r0 : BLOCK_ROWS;
        centred_block(X, r0, nr, dim, NULL, m->scale, m->mean, Y);
        /* pc[r0..][k] = Y (nr x dim) * components^T (dim x k) */
        cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasTrans, (int)nr, (int)k, (int)dim, 1.0, Y,
                    (int)dim, m->components, (int)dim, 0.0, pc + r0 * k, (int)k);
    }
    gelos_free(Y);
    return GELOS_OK;
}

/* Sum of squares of y[len] in 8 interleaved partial sums: one running
 * sum would wait on each addition's latency, and the compiler may not
 * reorder a floating-point sum itself. */
static double sum_squares(const double *y, size_t len)
{
    double part[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    size_t i, j;
    for (i = 0; i + 8 <= len; i += 8)
        for (j = 0; j < 8; j++)
            part[j] += y[i + j] * y[i + j];
    for (; i < len; i++)
        part[0] += y[i] * y[i];
    return ((part[0] + part[1]) + (part[2] + part[3])) +
           ((part[4] + part[5]) + (part[6] + part[7]));
}

/* Rows per block of gelos_pca_rmse: its residual is swept up to kmax + 1
 * times, so the block should stay in a core's L2 cache (512 x 99 doubles:
 * 400 KB). */
#define RMSE_BLOCK_ROWS 512

/* Below this fraction of the total squared error, RMSE(k) is computed from
 * the residual itself rather than by the Pythagorean identity. */
#define RMSE_EXACT_BELOW 1e-6

/* Squared residuals of reconstructing X with k = 0..kmax components,
 * summed: ss[kmax + 1]. With unit scales the components are orthonormal in
 * the units of X, so a row's residual with k components is |y|^2 minus
 * the squares of its first k scores (one pass); with exact, or other
 * scales, the residual is built and measured for every k (kmax + 1
 * passes). */
static gelos_status rmse_sums(const gelos_pca_model *m, const double *X, size_t n, size_t kmax,
                              int exact, double *ss)
{
    double *Y = NULL, *S = NULL, *inv = NULL, *row = NULL;
    size_t r0, i, j, k, dim = m->dim;
    int unit = 1;
    gelos_status st = GELOS_OK;
    Y = gelos_mallocarray((size_t)RMSE_BLOCK_ROWS * dim, sizeof *Y);
    S = gelos_mallocarray((size_t)RMSE_BLOCK_ROWS * (kmax ? kmax : 1), sizeof *S);
    inv = gelos_mallocarray(dim, sizeof *inv);
    row = gelos_mallocarray(dim, sizeof *row);
    if (!Y || !S || !inv || !row) {
        st = GELOS_ERR_NOMEM;
        goto done;
    }
    for (j = 0; j < dim; j++) {
        inv[j] = 1.0 / m->scale[j];
        unit &= m->scale[j] == 1.0;
    }
    memset(ss, 0, (kmax + 1) * sizeof *ss);
    for (r0 = 0; r0 < n; r0 += RMSE_BLOCK_ROWS) {
        size_t nr = n - r0 < RMSE_BLOCK_ROWS ? n - r0 : RMSE_BLOCK_ROWS;
        centred_block(X, r0, nr, dim, NULL, m->scale, m->mean, Y);
        if (kmax)
            cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasTrans, (int)nr, (int)kmax, (int)dim, 1.0,
                        Y, (int)dim, m->components, (int)dim, 0.0, S, (int)kmax);
        if (unit && !exact) {
            for (i = 0; i < nr; i++) {
                double left = sum_squares(Y + i * dim, dim);
                ss[0] += left;
                for (k = 1; k <= kmax; k++) {
                    double sc = S[i * kmax + (k - 1)];
                    left -= sc * sc;
                    ss[k] += left;
                }
            }
            continue;
        }
        /* Y becomes the residual of reconstructing with k components; the
         * error is measured in the units of X (unscaled) */
        for (k = 0; k <= kmax; k++) {
            double acc = 0;
            if (k > 0) {
                const double *v = m->components + (k - 1) * dim;
                for (i = 0; i < nr; i++) {
                    double sc = S[i * kmax + (k - 1)];
                    double *y = Y + i * dim;
                    for (j = 0; j < dim; j++)
                        y[j] -= sc * v[j];
                }
            }
            if (unit) {
                acc = sum_squares(Y, nr * dim);
            } else {
                for (i = 0; i < nr; i++) {
                    for (j = 0; j < dim; j++)
                        row[j] = Y[i * dim + j] * inv[j];
                    acc += sum_squares(row, dim);
                }
            }
            ss[k] += acc;
        }
    }
done:
    gelos_free(Y);
    gelos_free(S);
    gelos_free(inv);
    gelos_free(row);
    return st;
}

gelos_status gelos_pca_rmse(const gelos_pca_model *m, const double *X, size_t n, size_t kmax,
                            double *rmse)
{
    double *ss;
    size_t k;
    gelos_status st;
    if (kmax > m->n_comp || n == 0)
        return GELOS_ERR_INVALID;
    if (!(ss = gelos_calloc(kmax + 1, sizeof *ss)))
        return GELOS_ERR_NOMEM;
    st = rmse_sums(m, X, n, kmax, 0, ss);
    /* the identity subtracts: where little is left, its rounding (about
     * 1e-16 of the total) would show, so those k are measured */
    if (!st)
        for (k = 1; k <= kmax; k++)
            if (ss[k] < RMSE_EXACT_BELOW * ss[0]) {
                st = rmse_sums(m, X, n, kmax, 1, ss);
                break;
            }
    for (k = 0; !st && k <= kmax; k++)
        rmse[k] = sqrt((ss[k] > 0 ? ss[k] : 0) / ((double)m->dim * (double)n));
    gelos_free(ss);
    return st;
}

gelos_status gelos_pca_marker_std_scores(const gelos_pca_model *m, const double *pc, size_t n,
                                         size_t k, size_t c, double *std_out)
{
    double *sum = NULL, *sum2 = NULL, *base = NULL, *dir = NULL;
    size_t i, j, q, dim = m->dim, nm = dim / 3;
    gelos_status st = GELOS_OK;
    if (dim % 3 || c >= m->n_comp || c >= k || n == 0)
        return GELOS_ERR_INVALID;
    sum = gelos_calloc(nm, sizeof *sum);
    sum2 = gelos_calloc(nm, sizeof *sum2);
    base = gelos_mallocarray(dim, sizeof *base);
    dir = gelos_mallocarray(dim, sizeof *dir);
    if (!sum || !sum2 || !base || !dir) {
        st = GELOS_ERR_NOMEM;
        goto done;
    }
    /* the reconstruction (mean + s v) / scale as base + s dir */
    for (j = 0; j < dim; j++) {
        base[j] = m->mean[j] / m->scale[j];
        dir[j] = m->components[c * dim + j] / m->scale[j];
    }
    for (i = 0; i < n; i++) {
        const double s = pc[i * k + c];
        for (q = 0; q < nm; q++) {
            const double r0 = base[3 * q] + s * dir[3 * q];
            const double r1 = base[3 * q + 1] + s * dir[3 * q + 1];
            const double r2 = base[3 * q + 2] + s * dir[3 * q + 2];
            double nn = sqrt(r0 * r0 + r1 * r1 + r2 * r2);
            sum[q] += nn;
            sum2[q] += nn * nn;
        }
    }
    for (q = 0; q < nm; q++) {
        double mu = sum[q] / (double)n, var = sum2[q] / (double)n - mu * mu;
        std_out[q] = var > 0 ? sqrt(var) : 0.0;
    }
done:
    gelos_free(sum);
    gelos_free(sum2);
    gelos_free(base);
    gelos_free(dir);
    return st;
}

gelos_status gelos_pca_marker_std(const gelos_pca_model *m, const double *X, size_t n, size_t c,
                                  double *std_out)
{
    double *pc;
    gelos_status st;
    if (m->dim % 3 || c >= m->n_comp || n == 0)
        return GELOS_ERR_INVALID;
    if (!(pc = gelos_mallocarray(n, (c + 1) * sizeof *pc)))
        return GELOS_ERR_NOMEM;
    st = gelos_pca_scores(m, X, n, c + 1, pc);
    if (!st)
        st = gelos_pca_marker_std_scores(m, pc, n, c + 1, c, std_out);
    gelos_free(pc);
    return st;
}

void gelos_head_rotation_scale(const double *head, size_t n, double scale[6])
{
    double lo[6], hi[6], rt = 0, rr = 0;
    size_t i, j;
    for (j = 0; j < 6; j++) {
        lo[j] = INFINITY;
        hi[j] = -INFINITY;
    }
    for (i = 0; i < n; i++)
        for (j = 0; j < 6; j++) {
            double v = head[i * 6 + j];
            if (!isfinite(v))
                continue;
            if (v < lo[j])
                lo[j] = v;
            if (v > hi[j])
                hi[j] = v;
        }
    for (j = 0; j < 3; j++) {
        if (hi[j] - lo[j] > rt)
            rt = hi[j] - lo[j];
        if (hi[j + 3] - lo[j + 3] > rr)
            rr = hi[j + 3] - lo[j + 3];
    }
    for (j = 0; j < 3; j++) {
        scale[j] = 1.0;
        scale[j + 3] = rt > 0 && rr > 0 ? rt / rr : 1.0;
    }
}
