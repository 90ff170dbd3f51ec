/* Gaussian mixtures with full covariances, fitted by EM from k-means++
 * starts (paper section 4.1: 3 clusters on face PC1-PC2).
 *
 * The procedure follows scikit-learn's GaussianMixture(init_params=
 * 'k-means++') so the two can be compared on the same matrix: each start
 * puts one component on each k-means++ centre with covariance reg_covar*I;
 * EM runs until the mean log-likelihood gains less than tol; of n_init
 * starts the one with the best final lower bound is kept. The random
 * numbers differ (xoshiro256** here), so the starts differ, but the kept
 * optimum is the same on well-separated data. */
#include <float.h>
#include <math.h>
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#include <pthread.h>
#include <string.h>
#include <unistd.h>

#include "gelos_linalg.h"
#include "gelos_numeric.h"
#include "gelos_segment.h"
#include "segment_internal.h"

/* ---- random numbers: xoshiro256** seeded through splitmix64 ------------- */

typedef struct rng {
    uint64_t s[4];
} rng;

static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static void rng_seed(rng *r, uint64_t seed, uint64_t stream)
{
    uint64_t x = seed ^ (stream * 0xd1342543de82ef95ULL);
    int i;
    for (i = 0; i < 4; i++)
        r->s[i] = splitmix64(&x);
}

static uint64_t rotl(uint64_t x, int k)
{
    return (x << k) | (x >> (64 - k));
}

static uint64_t rng_next(rng *r)
{
    uint64_t *s = r->s, res = rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return res;
}

static double rng_uniform(rng *r)
{
    return (double)(rng_next(r) >> 11) * 0x1.0p-53;
}

/* ---- k-means++ ----------------------------------------------------------- */

static double sqdist(const double *a, const double *b, size_t dim)
{
    double s = 0;
    size_t j;
    for (j = 0; j < dim; j++) {
        double e = a[j] - b[j];
        s += e * e;
    }
    return s;
}

/* Index i with cum[i-1] <= v < cum[i] (cum ascending), clipped to n - 1. */
static size_t search_cum(const double *cum, size_t n, double v)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (cum[mid] <= v)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < n ? lo : n - 1;
}

static size_t kmeanspp_trials(size_t k)
{
    return 2 + (size_t)floor(log((double)k));
}

/* Doubles of work space kmeanspp_in needs. */
static size_t kmeanspp_work_size(size_t n, size_t k)
{
    return n * (2 + kmeanspp_trials(k));
}

/* gelos_kmeanspp in the caller's work space (kmeanspp_work_size doubles),
 * so that restarts do not map and unmap large blocks, whose TLB shootdowns
 * stall the other restart threads. */
static void kmeanspp_in(const double *X, size_t n, size_t dim, size_t k, uint64_t seed,
                        double *centres, double *work)
{
    double *closest = work, *cum = work + n, *cand_d = work + 2 * n, pot = 0;
    size_t trials = kmeanspp_trials(k), c, i, t;
    rng r;
    rng_seed(&r, seed, 0x6b6d70707070ULL);
    i = (size_t)(rng_uniform(&r) * (double)n);
    if (i >= n)
        i = n - 1;
    memcpy(centres, X + i * dim, dim * sizeof *X);
    for (i = 0; i < n; i++) {
        closest[i] = sqdist(X + i * dim, centres, dim);
        pot += closest[i];
    }
    for (c = 1; c < k; c++) {
        double acc = 0, best_pot = INFINITY;
        size_t best = 0, cand[16];
        for (i = 0; i < n; i++) {
            acc += closest[i];
            cum[i] = acc;
        }
        for (t = 0; t < trials && t < 16; t++)
            cand[t] = search_cum(cum, n, rng_uniform(&r) * pot);
        for (t = 0; t < trials && t < 16; t++) {
            double p = 0;
            for (i = 0; i < n; i++) {
                double dd = sqdist(X + i * dim, X + cand[t] * dim, dim);
                cand_d[t * n + i] = dd < closest[i] ? dd : closest[i];
                p += cand_d[t * n + i];
            }
            if (p < best_pot) {
                best_pot = p;
                best = t;
            }
        }
        memcpy(centres + c * dim, X + cand[best] * dim, dim * sizeof *X);
        memcpy(closest, cand_d + best * n, n * sizeof *closest);
        pot = best_pot;
    }
}

gelos_status gelos_kmeanspp(const double *X, size_t n, size_t dim, size_t k, uint64_t seed,
                            double *centres)
{
    double *work;
    if (n < k || k == 0)
        return GELOS_ERR_INVALID;
    if (!(work = gelos_mallocarray(kmeanspp_work_size(n, k), sizeof *work)))
        return GELOS_ERR_NOMEM;
    kmeanspp_in(X, n, dim, k, seed, centres, work);
    gelos_free(work);
    return GELOS_OK;
}

/* ---- the mixture --------------------------------------------------------- */

void gelos_gmm_opts_default(gelos_gmm_opts *o)
{
    o->k = 3;
    o->n_init = 10;
    o->max_iter = 500;
    o->tol = 1e-6;
    o->reg_covar = 1e-6;
    o->seed = 1;
    o->threads = 0;
}

void gelos_gmm_free(gelos_gmm *g)
{
    if (!g)
        return;
    gelos_free(g->weights);
    gelos_free(g->means);
    gelos_free(g->covs);
    gelos_free(g->chol);
    memset(g, 0, sizeof *g);
}

static gelos_status gmm_alloc(gelos_gmm *g, size_t k, size_t dim)
{
    memset(g, 0, sizeof *g);
    g->k = k;
    g->dim = dim;
    g->weights = gelos_calloc(k, sizeof *g->weights);
    g->means = gelos_calloc(k * dim, sizeof *g->means);
    g->covs = gelos_calloc(k * dim * dim, sizeof *g->covs);
    g->chol = gelos_calloc(k * dim * dim, sizeof *g->chol);
    if (!g->weights || !g->means || !g->covs || !g->chol) {
        gelos_gmm_free(g);
        return GELOS_ERR_NOMEM;
    }
    return GELOS_OK;
}

static void gmm_copy(gelos_gmm *dst, const gelos_gmm *src)
{
    size_t k = src->k, dim = src->dim;
    memcpy(dst->weights, src->weights, k * sizeof *dst->weights);
    memcpy(dst->means, src->means, k * dim * sizeof *dst->means);
    memcpy(dst->covs, src->covs, k * dim * dim * sizeof *dst->covs);
    memcpy(dst->chol, src->chol, k * dim * dim * sizeof *dst->chol);
    dst->lower_bound = src->lower_bound;
    dst->n_iter = src->n_iter;
    dst->converged = src->converged;
}

/* Every covariance's factor. The matrices are at most 64 x 64 and usually
 * 2 x 2, and a LAPACK call here can wake the BLAS's thread pool to spin
 * against the EM's own restart threads. */
static gelos_status gmm_factor(gelos_gmm *g)
{
    size_t c, dd = g->dim * g->dim;
    for (c = 0; c < g->k; c++)
        if (gelos_la_cholesky(g->covs + c * dd, g->dim, g->chol + c * dd))
            return GELOS_ERR_NUMERIC;
    return GELOS_OK;
}

void gelos_gmm_log_joint(const gelos_gmm *g, const double *X, size_t n, double *out)
{
    size_t c, i, j, dim = g->dim, k = g->k;
    double y[64];
    const double log2pi = log(2.0 * M_PI);
    for (c = 0; c < k; c++) {
        const double *L = g->chol + c * dim * dim, *mu = g->means + c * dim;
        double logdet = 0, base;
        for (j = 0; j < dim; j++)
            logdet += log(L[j * dim + j]);
        base = log(g->weights[c]) - 0.5 * (double)dim * log2pi - logdet;
        if (dim == 2) {
            /* the segmentation's case, unrolled */
            double l00 = L[0], l10 = L[2], l11 = L[3];
            for (i = 0; i < n; i++) {
                double a = (X[2 * i] - mu[0]) / l00;
                double b = (X[2 * i + 1] - mu[1] - l10 * a) / l11;
                out[i * k + c] = base - 0.5 * (a * a + b * b);
            }
            continue;
        }
        for (i = 0; i < n; i++) {
            const double *x = X + i * dim;
            double m2 = 0;
            /* y = L^-1 (x - mu); a fitted mixture has dim <= 64 */
            if (dim > 64) {
                out[i * k + c] = NAN;
                continue;
            }
            for (j = 0; j < dim; j++)
                y[j] = x[j] - mu[j];
            gelos_la_forward(L, dim, y);
            for (j = 0; j < dim; j++)
                m2 += y[j] * y[j];
            out[i * k + c] = base - 0.5 * m2;
        }
    }
}

double gelos_gmm_posteriors(double *logp, size_t n, size_t k)
{
    size_t i, c;
    double total = 0;
    for (i = 0; i < n; i++) {
        double *r = logp + i * k, mx = r[0], s = 0, lse;
        for (c = 1; c < k; c++)
            if (r[c] > mx)
                mx = r[c];
        for (c = 0; c < k; c++)
            s += exp(r[c] - mx);
        lse = mx + log(s);
        total += lse;
        for (c = 0; c < k; c++)
            r[c] = exp(r[c] - lse);
    }
    return total / (double)n;
}

/* ---- the E-step of two-dimensional data ----------------------------------
 *
 * The segmentation fits 3 (and 4) components on PC1-PC2 of every frame of
 * the corpus, hundreds of thousands of frames, tens of iterations, ten
 * restarts: this loop is the stage's running time. It works on blocks of
 * frames in arrays per component, so the compiler can vectorise each step,
 * and uses an exp of its own that has no branches. */

#define EM_BLOCK 256 /* frames per block; a multiple of 32 */
#define EM_FAST_K 8  /* components the blocked path handles */

/* x86-64 machines with AVX2 get a clone of the block loop 4 doubles wide
 * (exp_nonpos is inlined into each); the results are the same bits, since
 * no FMA is used and every reduction keeps its order. */
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(GELOS_NO_CLONES)
#define EM_CLONES __attribute__((target_clones("avx2", "default")))
#define EM_INLINE static inline __attribute__((always_inline))
#else
#define EM_CLONES
#define EM_INLINE static inline
#endif

/* The branch-free e^x of core/gelos_numeric.h, inlined into each clone. */
#define exp_nonpos gelos_exp_nonpos

double seg_exp_nonpos(double x)
{
    return exp_nonpos(x);
}

typedef struct em2d {
    size_t k;
    double base[EM_FAST_K];                /* log w - log(2 pi) - log det L */
    double mu0[EM_FAST_K], mu1[EM_FAST_K]; /* means */
    double il00[EM_FAST_K], l10[EM_FAST_K],
        il11[EM_FAST_K]; /* Cholesky factor, diagonal inverted */
} em2d;

/* nb <= EM_BLOCK frames of X[nb][2]: adds each component's r, r x0, r x1,
 * r x0^2, r x0 x1, r x1^2 to acc[c][0..5]; returns the frames' summed
 * log-likelihood. */
EM_CLONES
static double em_block_2d(const em2d *p, const double *X, size_t nb, double acc[][6])
{
    double x0[EM_BLOCK], x1[EM_BLOCK], mx[EM_BLOCK], sum[EM_BLOCK];
    double e[EM_FAST_K][EM_BLOCK];
    double total = 0;
    size_t c, i, j, k = p->k, nr = (nb + 3) & ~(size_t)3;
    for (i = 0; i < nb; i++) {
        x0[i] = X[2 * i];
        x1[i] = X[2 * i + 1];
        mx[i] = -INFINITY;
    }
    for (c = 0; c < k; c++) {
        const double b = p->base[c], m0 = p->mu0[c], m1 = p->mu1[c];
        const double a00 = p->il00[c], a10 = p->l10[c], a11 = p->il11[c];
        double *ec = e[c];
        for (i = 0; i < nb; i++) {
            double u = (x0[i] - m0) * a00;
            double w = (x1[i] - m1 - a10 * u) * a11;
            double v = b - 0.5 * (u * u + w * w);
            ec[i] = v;
            mx[i] = v > mx[i] ? v : mx[i];
        }
    }
    for (i = 0; i < nb; i++)
        sum[i] = 0;
    for (c = 0; c < k; c++) {
        double *ec = e[c];
        for (i = 0; i < nb; i++) {
            double t = exp_nonpos(ec[i] - mx[i]);
            ec[i] = t;
            sum[i] += t;
        }
    }
    for (i = 0; i < nb; i++)
        total += mx[i];
    /* one log per 32 frames: each sum is in [1, k], so a product of 32
     * stays below 8^32 = 2^96 */
    for (i = 0; i < nb; i += 32) {
        double prod = 1.0;
        for (j = i; j < i + 32 && j < nb; j++)
            prod *= sum[j];
        total += log(prod);
    }
    /* responsibilities; frames nb..nr-1 pad the block to whole lanes with
     * r = 0 */
    for (i = 0; i < nb; i++)
        sum[i] = 1.0 / sum[i];
    for (; i < nr; i++) {
        sum[i] = 0;
        x0[i] = x1[i] = 0;
        for (c = 0; c < k; c++)
            e[c][i] = 0;
    }
    for (c = 0; c < k; c++) {
        const double *ec = e[c];
        double s[6][4];
        memset(s, 0, sizeof s);
        for (i = 0; i < nr; i += 4)
            for (j = 0; j < 4; j++) {
                double r = ec[i + j] * sum[i + j];
                double r0 = r * x0[i + j], r1 = r * x1[i + j];
                s[0][j] += r;
                s[1][j] += r0;
                s[2][j] += r1;
                s[3][j] += r0 * x0[i + j];
                s[4][j] += r1 * x0[i + j];
                s[5][j] += r1 * x1[i + j];
            }
        for (j = 0; j < 6; j++)
            acc[c][j] += (s[j][0] + s[j][1]) + (s[j][2] + s[j][3]);
    }
    return total;
}

/* The M-step from the sufficient statistics stats[k][1 + dim + dim^2]
 * (sum of r, r x, the lower part of r x x^T): means, covariances (plus
 * reg on the diagonal), weights. */
static void m_step(gelos_gmm *g, const double *stats, size_t n, double reg)
{
    size_t c, a, b, dim = g->dim, k = g->k, per = 1 + dim + dim * dim;
    for (c = 0; c < k; c++) {
        const double *st = stats + c * per;
        double nk = st[0] + 10 * DBL_EPSILON, *mu = g->means + c * dim,
               *S = g->covs + c * dim * dim;
        for (a = 0; a < dim; a++)
            mu[a] = st[1 + a] / nk;
        for (a = 0; a < dim; a++) {
            for (b = 0; b <= a; b++) {
                S[a * dim + b] = st[1 + dim + a * dim + b] / nk - mu[a] * mu[b];
                S[b * dim + a] = S[a * dim + b];
            }
            S[a * dim + a] += reg;
        }
        g->weights[c] = nk / (double)n;
    }
    {
        double ws = 0;
        for (c = 0; c < k; c++)
            ws += g->weights[c];
        for (c = 0; c < k; c++)
            g->weights[c] /= ws;
    }
}

/* One EM iteration in a single pass over the data: the E-step's log
 * joints, log-sum-exp and responsibilities, accumulated straight into the
 * M-step's sufficient statistics (sum of r, r x, r x x^T), so nothing of
 * size n is stored. Returns the mean log-likelihood under the parameters
 * before the update (scikit-learn's lower_bound_), or -inf when a
 * covariance stops being positive definite. */
static double em_iteration(gelos_gmm *g, const double *X, size_t n, double reg, double *stats)
{
    size_t c, i, a, b, dim = g->dim, k = g->k, per = 1 + dim + dim * dim;
    double lp[64], base[64], total = 0;
    const double log2pi = log(2.0 * M_PI);
    memset(stats, 0, k * per * sizeof *stats);
    for (c = 0; c < k; c++) {
        const double *L = g->chol + c * dim * dim;
        double logdet = 0;
        for (a = 0; a < dim; a++)
            logdet += log(L[a * dim + a]);
        base[c] = log(g->weights[c]) - 0.5 * (double)dim * log2pi - logdet;
    }
    if (dim == 2 && k <= EM_FAST_K) {
        /* the segmentation's case, in blocks of frames */
        em2d p;
        size_t i0;
        double acc[EM_FAST_K][6];
        memset(acc, 0, sizeof acc);
        p.k = k;
        for (c = 0; c < k; c++) {
            const double *L = g->chol + c * 4;
            p.base[c] = base[c];
            p.mu0[c] = g->means[2 * c];
            p.mu1[c] = g->means[2 * c + 1];
            p.il00[c] = 1.0 / L[0];
            p.l10[c] = L[2];
            p.il11[c] = 1.0 / L[3];
        }
        for (i0 = 0; i0 < n; i0 += EM_BLOCK)
            total += em_block_2d(&p, X + 2 * i0, n - i0 < EM_BLOCK ? n - i0 : EM_BLOCK, acc);
        for (c = 0; c < k; c++) {
            double *st = stats + c * per; /* per = 7: r, r x (2), r x x^T (4, lower part used) */
            st[0] = acc[c][0];
            st[1] = acc[c][1];
            st[2] = acc[c][2];
            st[3] = acc[c][3];
            st[5] = acc[c][4];
            st[6] = acc[c][5];
        }
    } else {
        for (i = 0; i < n; i++) {
            const double *x = X + i * dim;
            double mx = -INFINITY, sum = 0, inv;
            for (c = 0; c < k; c++) {
                const double *L = g->chol + c * dim * dim, *mu = g->means + c * dim;
                double m2 = 0, y[64];
                for (a = 0; a < dim; a++) {
                    double v = x[a] - mu[a];
                    for (b = 0; b < a; b++)
                        v -= L[a * dim + b] * y[b];
                    y[a] = v / L[a * dim + a];
                    m2 += y[a] * y[a];
                }
                lp[c] = base[c] - 0.5 * m2;
                if (lp[c] > mx)
                    mx = lp[c];
            }
            for (c = 0; c < k; c++) {
                lp[c] = exp(lp[c] - mx);
                sum += lp[c];
            }
            total += mx + log(sum);
            inv = 1.0 / sum;
            for (c = 0; c < k; c++) {
                double r = lp[c] * inv, *st = stats + c * per;
                if (r == 0)
                    continue;
                st[0] += r;
                for (a = 0; a < dim; a++) {
                    double rx = r * x[a];
                    st[1 + a] += rx;
                    for (b = 0; b <= a; b++)
                        st[1 + dim + a * dim + b] += rx * x[b];
                }
            }
        }
    }
    m_step(g, stats, n, reg);
    if (gmm_factor(g))
        return -INFINITY;
    return total / (double)n;
}

/* The restarts are independent, so they run on worker threads; each
 * restart's result depends only on its seed, and the best is chosen in
 * restart order (ties to the earlier restart), so the fit is the same
 * whatever the number of threads. */
typedef struct fit_job {
    const double *X;
    size_t n, dim;
    const gelos_gmm_opts *o;
    unsigned first, step; /* restarts first, first + step, ... */
    gelos_gmm best;       /* the best of this worker's restarts */
    unsigned iters;       /* EM iterations of its restarts */
    int have;
    gelos_status st;
} fit_job;

static void *fit_worker(void *arg)
{
    fit_job *jb = arg;
    const gelos_gmm_opts *o = jb->o;
    size_t k = o->k, dim = jb->dim, c, j;
    gelos_gmm cur;
    double *work = NULL, *seed_work = NULL;
    unsigned init;
    jb->have = 0;
    jb->st = GELOS_OK;
    if (gmm_alloc(&cur, k, dim)) {
        jb->st = GELOS_ERR_NOMEM;
        return NULL;
    }
    if (gmm_alloc(&jb->best, k, dim) ||
        !(work = gelos_mallocarray(k * (1 + dim + dim * dim), sizeof *work)) ||
        !(seed_work = gelos_mallocarray(kmeanspp_work_size(jb->n, k), sizeof *seed_work))) {
        jb->st = GELOS_ERR_NOMEM;
        goto done;
    }
    for (init = jb->first; init < o->n_init; init += jb->step) {
        double lb = -INFINITY;
        unsigned it;
        kmeanspp_in(jb->X, jb->n, dim, k, o->seed + 0x9e37ULL * init, cur.means, seed_work);
        memset(cur.covs, 0, k * dim * dim * sizeof *cur.covs);
        for (c = 0; c < k; c++) {
            cur.weights[c] = 1.0 / (double)k;
            for (j = 0; j < dim; j++)
                cur.covs[c * dim * dim + j * dim + j] = o->reg_covar;
        }
        if (gmm_factor(&cur))
            continue;
        cur.converged = 0;
        cur.n_iter = 0;
        for (it = 1; it <= o->max_iter; it++) {
            double prev = lb;
            lb = em_iteration(&cur, jb->X, jb->n, o->reg_covar, work);
            jb->iters++;
            if (!isfinite(lb))
                break; /* a collapsed component: this start is lost */
            cur.n_iter = it;
            if (fabs(lb - prev) < o->tol) {
                cur.converged = 1;
                break;
            }
        }
        cur.lower_bound = lb;
        if (isfinite(lb) && (!jb->have || lb > jb->best.lower_bound)) {
            gmm_copy(&jb->best, &cur);
            jb->best.best_init = init;
            jb->have = 1;
        }
    }
done:
    gelos_free(work);
    gelos_free(seed_work);
    gelos_gmm_free(&cur);
    return NULL;
}

gelos_status gelos_gmm_fit(const double *X, size_t n, size_t dim, const gelos_gmm_opts *o,
                           gelos_gmm *g, gelos_diag *d)
{
    gelos_gmm_opts def;
    fit_job jobs[GELOS_GMM_MAX_THREADS];
    pthread_t tid[GELOS_GMM_MAX_THREADS];
    int started[GELOS_GMM_MAX_THREADS];
    unsigned nt, t, all_iter = 0;
    long ncpu;
    size_t k;
    gelos_status st = GELOS_OK;
    int have = 0;

    memset(g, 0, sizeof *g);
    if (!o) {
        gelos_gmm_opts_default(&def);
        o = &def;
    }
    k = o->k;
    if (k == 0 || k > 64 || dim == 0 || dim > 64 || n < k || o->n_init == 0 || o->max_iter == 0)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "GMM of %zu components in %zu dimensions on %zu frames", k, dim, n);
    ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    nt = o->threads ? o->threads : (ncpu > 0 ? (unsigned)ncpu : 1);
    if (nt > GELOS_GMM_MAX_THREADS)
        nt = GELOS_GMM_MAX_THREADS;
    if (nt > o->n_init)
        nt = o->n_init;
    memset(jobs, 0, sizeof jobs);
    for (t = 0; t < nt; t++) {
        jobs[t].X = X;
        jobs[t].n = n;
        jobs[t].dim = dim;
        jobs[t].o = o;
        jobs[t].first = t;
        jobs[t].step = nt;
        started[t] = t > 0 && pthread_create(&tid[t], NULL, fit_worker, &jobs[t]) == 0;
        if (t > 0 && !started[t])
            fit_worker(&jobs[t]); /* no thread: run it here */
    }
    fit_worker(&jobs[0]);
    for (t = 1; t < nt; t++)
        if (started[t])
            pthread_join(tid[t], NULL);
    for (t = 0; t < nt; t++) {
        unsigned iters = jobs[t].iters;
        if (jobs[t].st)
            st = jobs[t].st;
        if (jobs[t].have && (!have || jobs[t].best.lower_bound > g->lower_bound ||
                             (jobs[t].best.lower_bound == g->lower_bound &&
                              jobs[t].best.best_init < g->best_init))) {
            gelos_gmm_free(g);
            *g = jobs[t].best;
            memset(&jobs[t].best, 0, sizeof jobs[t].best);
            have = 1;
        }
        gelos_gmm_free(&jobs[t].best);
        all_iter += iters;
    }
    if (st) {
        gelos_gmm_free(g);
        return gelos_diag_set(d, st, "", 0, 0, -1, "out of memory");
    }
    if (!have) {
        gelos_gmm_free(g);
        return gelos_diag_set(d, GELOS_ERR_NUMERIC, "", 0, 0, -1,
                              "GMM: every start collapsed (a covariance not positive definite)");
    }
    g->all_iter = all_iter;
    return GELOS_OK;
}

double gelos_gmm_bhattacharyya(const gelos_gmm *g, size_t a, size_t b)
{
    size_t i, dim = g->dim, dd = dim * dim;
    double S[64 * 64], L[64 * 64], y[64], m2 = 0, logdet = 0, lda = 0, ldb = 0;
    if (dim > 64 || a >= g->k || b >= g->k)
        return NAN;
    for (i = 0; i < dd; i++)
        S[i] = 0.5 * (g->covs[a * dd + i] + g->covs[b * dd + i]);
    if (gelos_la_cholesky(S, dim, L))
        return NAN;
    for (i = 0; i < dim; i++)
        y[i] = g->means[a * dim + i] - g->means[b * dim + i];
    gelos_la_forward(L, dim, y);
    for (i = 0; i < dim; i++) {
        m2 += y[i] * y[i];
        logdet += 2 * log(L[i * dim + i]);
        lda += 2 * log(g->chol[a * dd + i * dim + i]);
        ldb += 2 * log(g->chol[b * dd + i * dim + i]);
    }
    return m2 / 8 + 0.5 * (logdet - 0.5 * (lda + ldb));
}
