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

/* ---- the covariance, row block by row block ----------------------------
 *
 * The accumulator sees the rows in corpus order, a take at a time, and
 * keeps the blocks of BLOCK_ROWS corpus rows (counting the rows left out)
 * that one call over the whole matrix would make, so the sums — the mean's
 * row by row, the covariance's four rows at a time within a block — are
 * the same operations in the same order, and the model the same bytes. */
struct gelos_pca_acc {
    size_t dim, n_used;
    size_t rows;   /* rows seen in the covariance pass */
    size_t nb;     /* centred rows waiting in Y */
    int have_mean; /* the mean pass is over */
    double *scale; /* [dim] */
    double *sum;   /* [dim] the mean's sums, then the mean */
    double *cov;   /* [dim][dim] upper triangle */
    double *Y;     /* [BLOCK_ROWS][dim] */
};

void gelos_pca_acc_free(gelos_pca_acc *a)
{
    if (!a)
        return;
    gelos_free(a->scale);
    gelos_free(a->sum);
    gelos_free(a->cov);
    gelos_free(a->Y);
    gelos_free(a);
}

gelos_status gelos_pca_acc_new(size_t dim, const double *scale, gelos_pca_acc **out)
{
    gelos_pca_acc *a;
    size_t j;
    *out = NULL;
    if (dim == 0 || dim > 20000)
        return GELOS_ERR_INVALID;
    if (!(a = gelos_calloc(1, sizeof *a)))
        return GELOS_ERR_NOMEM;
    a->dim = dim;
    a->scale = gelos_mallocarray(dim, sizeof *a->scale);
    a->sum = gelos_calloc(dim, sizeof *a->sum);
    a->cov = gelos_calloc(dim * dim, sizeof *a->cov);
    a->Y = gelos_mallocarray((size_t)BLOCK_ROWS * dim, sizeof *a->Y);
    if (!a->scale || !a->sum || !a->cov || !a->Y) {
        gelos_pca_acc_free(a);
        return GELOS_ERR_NOMEM;
    }
    for (j = 0; j < dim; j++)
        a->scale[j] = scale ? scale[j] : 1.0;
    *out = a;
    return GELOS_OK;
}

void gelos_pca_acc_mean(gelos_pca_acc *a, const double *X, size_t n, const uint8_t *use)
{
    size_t i, j, dim = a->dim;
    for (i = 0; i < n; i++) {
        if (use && !use[i])
            continue;
        for (j = 0; j < dim; j++)
            a->sum[j] += X[i * dim + j] * a->scale[j];
        a->n_used++;
    }
}

/* The mean pass ends: sums -> mean. */
static gelos_status acc_mean_done(gelos_pca_acc *a, gelos_diag *d)
{
    size_t j;
    if (a->have_mean)
        return GELOS_OK;
    if (a->n_used < 2)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "PCA needs at least 2 frames, got %zu", a->n_used);
    for (j = 0; j < a->dim; j++)
        a->sum[j] /= (double)a->n_used;
    for (j = 0; j < a->dim; j++)
        if (!isfinite(a->sum[j]))
            return gelos_diag_set(d, GELOS_ERR_NUMERIC, "", 0, 0, -1,
                                  "PCA: column %zu holds a non-finite value", j + 1);
    a->have_mean = 1;
    return GELOS_OK;
}

gelos_status gelos_pca_acc_cov(gelos_pca_acc *a, const double *X, size_t n, const uint8_t *use,
                               gelos_diag *d)
{
    size_t i, j, dim = a->dim;
    gelos_status st = acc_mean_done(a, d);
    if (st)
        return st;
    for (i = 0; i < n; i++) {
        if (!use || use[i]) {
            const double *x = X + i * dim;
            double *y = a->Y + a->nb * dim;
            for (j = 0; j < dim; j++)
                y[j] = x[j] * a->scale[j] - a->sum[j];
            a->nb++;
        }
        if (++a->rows % BLOCK_ROWS == 0) {
            gelos_la_cov_add(a->cov, a->Y, a->nb, dim);
            a->nb = 0;
        }
    }
    return GELOS_OK;
}

/* Eigenpairs of the covariance into m (allocated): components in
 * decreasing variance, signs as gelos_pca_fit says. */
static gelos_status acc_eigen(gelos_pca_acc *a, gelos_pca_model *m, gelos_diag *d)
{
    size_t i, j, dim = a->dim;
    double *w = gelos_mallocarray(dim, sizeof *w), *z = gelos_mallocarray(dim * dim, sizeof *z);
    int info = 0;
    gelos_status st;
    if (!w || !z) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto done;
    }
    st = gelos_la_sym_eig(a->cov, dim, w, z, &info);
    if (st) {
        if (st == GELOS_ERR_NOMEM)
            st = gelos_diag_set(d, st, "", 0, 0, -1, "out of memory");
        else
            st = gelos_diag_set(d, st, "", 0, 0, -1,
                                "LAPACK dsyevr failed (info %d, %zu dimensions)", info, dim);
        goto done;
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
done:
    gelos_free(w);
    gelos_free(z);
    return st;
}

gelos_status gelos_pca_acc_fit(gelos_pca_acc *a, const char *kind, gelos_pca_model *m,
                               gelos_diag *d)
{
    gelos_status st;
    memset(m, 0, sizeof *m);
    if ((st = acc_mean_done(a, d)))
        return st;
    if (a->nb) {
        gelos_la_cov_add(a->cov, a->Y, a->nb, a->dim);
        a->nb = 0;
    }
    if ((st = gelos_pca_model_alloc(m, kind, a->dim, a->dim)))
        return gelos_diag_set(d, st, "", 0, 0, -1, "out of memory");
    m->n_frames = a->n_used;
    memcpy(m->scale, a->scale, a->dim * sizeof *m->scale);
    memcpy(m->mean, a->sum, a->dim * sizeof *m->mean);
    gelos_la_cov_finish(a->cov, a->dim, a->n_used);
    if ((st = acc_eigen(a, m, d)))
        gelos_pca_model_free(m);
    return st;
}

gelos_status gelos_pca_fit(const double *X, size_t n, size_t dim, const uint8_t *use,
                           const double *scale, const char *kind, gelos_pca_model *m, gelos_diag *d)
{
    gelos_pca_acc *a = NULL;
    size_t i, nu = 0;
    gelos_status st;
    memset(m, 0, sizeof *m);
    if (dim == 0 || dim > 20000)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "PCA of %zu dimensions", dim);
    for (i = 0; i < n; i++)
        nu += !use || use[i];
    if (nu < 2)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "PCA needs at least 2 frames, got %zu", nu);
    if (gelos_pca_acc_new(dim, scale, &a))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    gelos_pca_acc_mean(a, X, n, use);
    st = gelos_pca_acc_cov(a, X, n, use, d);
    if (!st)
        st = gelos_pca_acc_fit(a, kind, m, d);
    gelos_pca_acc_free(a);
    return st;
}

/* ---- scores, row block by row block ---------------------------------- */

struct gelos_pca_proj {
    const gelos_pca_model *m;
    size_t k, rows, nb; /* rows seen; centred rows waiting in Y */
    double *Y;          /* [BLOCK_ROWS][dim] */
    double *pc;         /* the caller's [rows][k] */
};

gelos_status gelos_pca_proj_new(const gelos_pca_model *m, size_t k, double *pc,
                                gelos_pca_proj **out)
{
    gelos_pca_proj *p;
    *out = NULL;
    if (k == 0 || k > m->n_comp)
        return GELOS_ERR_INVALID;
    if (!(p = gelos_calloc(1, sizeof *p)))
        return GELOS_ERR_NOMEM;
    if (!(p->Y = gelos_mallocarray((size_t)BLOCK_ROWS * m->dim, sizeof *p->Y))) {
        gelos_free(p);
        return GELOS_ERR_NOMEM;
    }
    p->m = m;
    p->k = k;
    p->pc = pc;
    *out = p;
    return GELOS_OK;
}

/* The waiting block's scores: pc[r0..][k] = Y (nb x dim) * components^T. */
static void proj_flush(gelos_pca_proj *p)
{
    size_t dim = p->m->dim;
    if (p->nb)
        cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasTrans, (int)p->nb, (int)p->k, (int)dim, 1.0,
                    p->Y, (int)dim, p->m->components, (int)dim, 0.0,
                    p->pc + (p->rows - p->nb) * p->k, (int)p->k);
    p->nb = 0;
}

void gelos_pca_proj_add(gelos_pca_proj *p, const double *X, size_t n)
{
    size_t i, j, dim = p->m->dim;
    const double *sc = p->m->scale, *mu = p->m->mean;
    for (i = 0; i < n; i++) {
        const double *x = X + i * dim;
        double *y = p->Y + p->nb * dim;
        for (j = 0; j < dim; j++)
            y[j] = x[j] * sc[j] - mu[j];
        p->nb++;
        if (++p->rows % BLOCK_ROWS == 0)
            proj_flush(p);
    }
}

void gelos_pca_proj_free(gelos_pca_proj *p)
{
    if (!p)
        return;
    proj_flush(p);
    gelos_free(p->Y);
    gelos_free(p);
}

gelos_status gelos_pca_scores(const gelos_pca_model *m, const double *X, size_t n, size_t k,
                              double *pc)
{
    gelos_pca_proj *p;
    gelos_status st = gelos_pca_proj_new(m, k, pc, &p);
    if (st)
        return st;
    gelos_pca_proj_add(p, X, n);
    gelos_pca_proj_free(p);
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

/* RMSE(k) in blocks of RMSE_BLOCK_ROWS rows, kept across the calls as
 * for the covariance, so the sums are those of one call over the matrix.
 * With unit scales the components are orthonormal in the units of X, so a
 * row's residual with k components is |y|^2 minus the squares of its first
 * k scores (one pass); with exact, or other scales, the residual is built
 * and measured for every k (kmax + 1 sweeps of each block). */
struct gelos_pca_rmse_acc {
    const gelos_pca_model *m;
    size_t kmax, rows, nb;
    int unit, exact;
    double *Y;   /* [RMSE_BLOCK_ROWS][dim] centred rows */
    double *S;   /* [RMSE_BLOCK_ROWS][kmax] their scores */
    double *inv; /* [dim] 1 / scale */
    double *row; /* [dim] scratch */
    double *ss;  /* [kmax + 1] squared residuals summed */
};

void gelos_pca_rmse_acc_free(gelos_pca_rmse_acc *a)
{
    if (!a)
        return;
    gelos_free(a->Y);
    gelos_free(a->S);
    gelos_free(a->inv);
    gelos_free(a->row);
    gelos_free(a->ss);
    gelos_free(a);
}

gelos_status gelos_pca_rmse_acc_new(const gelos_pca_model *m, size_t kmax, gelos_pca_rmse_acc **out)
{
    gelos_pca_rmse_acc *a;
    size_t j, dim = m->dim;
    *out = NULL;
    if (kmax > m->n_comp)
        return GELOS_ERR_INVALID;
    if (!(a = gelos_calloc(1, sizeof *a)))
        return GELOS_ERR_NOMEM;
    a->m = m;
    a->kmax = kmax;
    a->Y = gelos_mallocarray((size_t)RMSE_BLOCK_ROWS * dim, sizeof *a->Y);
    a->S = gelos_mallocarray((size_t)RMSE_BLOCK_ROWS * (kmax ? kmax : 1), sizeof *a->S);
    a->inv = gelos_mallocarray(dim, sizeof *a->inv);
    a->row = gelos_mallocarray(dim, sizeof *a->row);
    a->ss = gelos_calloc(kmax + 1, sizeof *a->ss);
    if (!a->Y || !a->S || !a->inv || !a->row || !a->ss) {
        gelos_pca_rmse_acc_free(a);
        return GELOS_ERR_NOMEM;
    }
    a->unit = 1;
    for (j = 0; j < dim; j++) {
        a->inv[j] = 1.0 / m->scale[j];
        a->unit &= m->scale[j] == 1.0;
    }
    *out = a;
    return GELOS_OK;
}

/* The residual's squares of every k, measured (Y is overwritten). */
static void rmse_block_exact(gelos_pca_rmse_acc *a, size_t nr)
{
    const gelos_pca_model *m = a->m;
    size_t i, j, k, dim = m->dim, kmax = a->kmax;
    double *Y = a->Y;
    /* Y becomes the residual of reconstructing with k components; the
     * error is measured in the units of X (unscaled) */
    for (k = 0; k <= kmax; k++) {
        double acc = 0;
        if (k > 0) {
            const double *v = m->components + (k - 1) * dim;
            for (i = 0; i < nr; i++) {
                double sc = a->S[i * kmax + (k - 1)];
                double *y = Y + i * dim;
                for (j = 0; j < dim; j++)
                    y[j] -= sc * v[j];
            }
        }
        if (a->unit) {
            acc = sum_squares(Y, nr * dim);
        } else {
            for (i = 0; i < nr; i++) {
                for (j = 0; j < dim; j++)
                    a->row[j] = Y[i * dim + j] * a->inv[j];
                acc += sum_squares(a->row, dim);
            }
        }
        a->ss[k] += acc;
    }
}

static void rmse_flush(gelos_pca_rmse_acc *a)
{
    const gelos_pca_model *m = a->m;
    size_t i, k, nr = a->nb, dim = m->dim, kmax = a->kmax;
    if (nr == 0)
        return;
    a->nb = 0;
    if (kmax)
        cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasTrans, (int)nr, (int)kmax, (int)dim, 1.0,
                    a->Y, (int)dim, m->components, (int)dim, 0.0, a->S, (int)kmax);
    if (!a->unit || a->exact) {
        rmse_block_exact(a, nr);
        return;
    }
    for (i = 0; i < nr; i++) {
        double left = sum_squares(a->Y + i * dim, dim);
        a->ss[0] += left;
        for (k = 1; k <= kmax; k++) {
            double sc = a->S[i * kmax + (k - 1)];
            left -= sc * sc;
            a->ss[k] += left;
        }
    }
}

void gelos_pca_rmse_acc_add(gelos_pca_rmse_acc *a, const double *X, size_t n)
{
    const gelos_pca_model *m = a->m;
    size_t i, j, dim = m->dim;
    for (i = 0; i < n; i++) {
        const double *x = X + i * dim;
        double *y = a->Y + a->nb * dim;
        for (j = 0; j < dim; j++)
            y[j] = x[j] * m->scale[j] - m->mean[j];
        a->rows++;
        if (++a->nb == RMSE_BLOCK_ROWS)
            rmse_flush(a);
    }
}

int gelos_pca_rmse_acc_finish(gelos_pca_rmse_acc *a, double *rmse)
{
    size_t k, kmax = a->kmax;
    rmse_flush(a);
    /* the identity subtracts: where little is left, its rounding (about
     * 1e-16 of the total) would show, so those k are measured (other
     * scales measured them already) */
    for (k = 1; !a->exact && a->unit && k <= kmax; k++)
        if (a->ss[k] < RMSE_EXACT_BELOW * a->ss[0]) {
            a->exact = 1;
            a->rows = 0;
            memset(a->ss, 0, (kmax + 1) * sizeof *a->ss);
            return 1;
        }
    for (k = 0; k <= kmax; k++)
        rmse[k] = sqrt((a->ss[k] > 0 ? a->ss[k] : 0) / ((double)a->m->dim * (double)a->rows));
    return 0;
}

gelos_status gelos_pca_rmse(const gelos_pca_model *m, const double *X, size_t n, size_t kmax,
                            double *rmse)
{
    gelos_pca_rmse_acc *a;
    gelos_status st;
    if (kmax > m->n_comp || n == 0)
        return GELOS_ERR_INVALID;
    if ((st = gelos_pca_rmse_acc_new(m, kmax, &a)))
        return st;
    do
        gelos_pca_rmse_acc_add(a, X, n);
    while (gelos_pca_rmse_acc_finish(a, rmse));
    gelos_pca_rmse_acc_free(a);
    return GELOS_OK;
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

void gelos_head_range_init(double range[12])
{
    size_t j;
    for (j = 0; j < 6; j++) {
        range[j] = INFINITY;
        range[6 + j] = -INFINITY;
    }
}

void gelos_head_range_add(double range[12], const double *head, size_t n)
{
    size_t i, j;
    for (i = 0; i < n; i++)
        for (j = 0; j < 6; j++) {
            double v = head[i * 6 + j];
            if (!isfinite(v))
                continue;
            if (v < range[j])
                range[j] = v;
            if (v > range[6 + j])
                range[6 + j] = v;
        }
}

void gelos_head_range_scale(const double range[12], double scale[6])
{
    const double *lo = range, *hi = range + 6;
    double rt = 0, rr = 0;
    size_t j;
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

void gelos_head_rotation_scale(const double *head, size_t n, double scale[6])
{
    double range[12];
    gelos_head_range_init(range);
    gelos_head_range_add(range, head, n);
    gelos_head_range_scale(range, scale);
}
