/* The low-rank face model: probabilistic PCA of complete frames.
 *
 * With x = mu + W z + e, z ~ N(0, L) (L diagonal), e ~ N(0, s2 I), the
 * conditional mean of the hidden coordinates given the visible ones is
 * mu_H + W_H z*, z* = (W_V'W_V + s2 L^-1)^-1 W_V'(x_V - mu_V) (Tipping &
 * Bishop 1999). W and L + s2 come from the eigen-decomposition of the
 * covariance of complete frames (gelos_la_sym_eig); s2 is the mean of the
 * eigenvalues left out.
 *
 * The model also keeps what the filler needs from the same frames: for
 * each marker its most rigid neighbours (smallest spread of distance) with
 * the range of that distance, the RMS of 2nd and 3rd differences of
 * observed runs (the smoothness scales), and a pool of donor frames.
 */
#include <math.h>
#include <string.h>

#include "clean_internal.h"

#define LEARN_CAP 20000u /* complete frames used for the covariance */
#define RIGID_CAP 4000u  /* frames used for distance ranges */
#define S2_FLOOR 1e-4    /* mm^2: the model is never more certain than this */
#define COV_BLOCK 1024u  /* centred rows per step of the covariance sum */

void gelos_face_model_free(gelos_face_model *m)
{
    if (!m)
        return;
    gelos_free(m->mod);
    gelos_free(m->slot);
    gelos_free(m->mean);
    gelos_free(m->w);
    gelos_free(m->lam);
    gelos_free(m->nb);
    gelos_free(m->nb_lo);
    gelos_free(m->nb_hi);
    gelos_free(m->pool);
    gelos_free(m);
}

size_t gelos_face_model_rank(const gelos_face_model *m)
{
    return m ? m->rank : 0;
}

size_t gelos_face_model_frames(const gelos_face_model *m)
{
    return m ? m->n_frames : 0;
}

/* A = W_V'W_V + s2 L^-1 factored into work[0..k*k), z into work[k*k..).
 * With `reuse`, work already holds the factor of A for this vis and wv
 * (a call before succeeded with them): only z is made. */
static int posterior_z(const gelos_face_model *m, const double *x, const uint8_t *vis,
                       const double *wv, int reuse, double *work)
{
    size_t k = m->rank, s, c, i, j, n_vis = 0;
    double *a = work, *z = work + k * k;
    int all;
    memset(z, 0, k * sizeof *z);
    for (s = 0; s < m->n_mod; s++)
        n_vis += vis[s] != 0;
    all = (n_vis == m->n_mod && !wv) || reuse;
    if (!all)
        memset(a, 0, k * k * sizeof *a);
    for (s = 0; s < m->n_mod; s++) {
        if (!vis[s])
            continue;
        for (c = 0; c < 3; c++) {
            const double *wr = m->w + (s * 3 + c) * k;
            double ws = wv ? wv[s] : 1.0;
            double r = ws * (x[s * 3 + c] - m->mean[s * 3 + c]);
            for (i = 0; i < k; i++)
                z[i] += wr[i] * r;
            if (!all)
                for (i = 0; i < k; i++)
                    for (j = 0; j <= i; j++)
                        a[i * k + j] += ws * wr[i] * wr[j];
        }
    }
    if (n_vis == 0)
        return -1;
    if (n_vis == m->n_mod) {
        /* every marker visible: W'W = I, so A is diagonal */
        if (!reuse)
            memset(a, 0, k * k * sizeof *a);
        for (i = 0; i < k; i++) {
            double aii = 1.0 + m->sigma2 / m->lam[i];
            if (!reuse)
                a[i * k + i] = sqrt(aii);
            z[i] /= aii;
        }
        return 0;
    }
    if (!reuse) {
        for (i = 0; i < k; i++)
            a[i * k + i] += m->sigma2 / m->lam[i];
        if (gelos_la_cholesky(a, k, a))
            return -1;
    }
    gelos_la_chol_solve(a, k, z);
    return 0;
}

int cl_model_posterior(const gelos_face_model *m, const double *x, const uint8_t *vis, double *rec,
                       double *var, double *work)
{
    return cl_model_posterior_w(m, x, vis, NULL, rec, var, work);
}

void cl_model_weights(const gelos_face_model *m, const uint8_t *miss, double floor, double *wv)
{
    size_t s, q, k;
    double h2 = 2.0 * m->local_h * m->local_h;
    for (s = 0; s < m->n_mod; s++) {
        double best = HUGE_VAL, w;
        for (q = 0; q < m->n_mod; q++) {
            double e = 0;
            if (!miss[q])
                continue;
            for (k = 0; k < 3; k++) {
                double v = m->mean[s * 3 + k] - m->mean[q * 3 + k];
                e += v * v;
            }
            if (e < best)
                best = e;
        }
        w = best < HUGE_VAL && h2 > 0 ? exp(-best / h2) : 1.0;
        wv[s] = w > floor ? w : floor;
    }
}

int cl_model_posterior_r(const gelos_face_model *m, const double *x, const uint8_t *vis,
                         const double *wv, int reuse, double *rec, double *work)
{
    size_t k = m->rank, d, i;
    double *z = work + k * k;
    if (k == 0) {
        memcpy(rec, m->mean, m->dim * sizeof *rec);
        return 0;
    }
    if (posterior_z(m, x, vis, wv, reuse, work))
        return -1;
    for (d = 0; d < m->dim; d++) {
        const double *wr = m->w + d * k;
        double v = m->mean[d];
        for (i = 0; i < k; i++)
            v += wr[i] * z[i];
        rec[d] = v;
    }
    return 0;
}

double cl_model_slot_var(const gelos_face_model *m, size_t s, double *work)
{
    size_t k = m->rank, c, i;
    double acc = 0, *y = work + k * k + 2 * k;
    if (k == 0)
        return m->sigma2;
    /* the slot's three rows of W through A^-1 together: the same bits as
     * one after the other */
    memcpy(y, m->w + s * 3 * k, 3 * k * sizeof *y);
    gelos_la_chol_solve3(work, k, y);
    for (c = 0; c < 3; c++) {
        const double *wr = m->w + (s * 3 + c) * k;
        double q = 0;
        for (i = 0; i < k; i++)
            q += wr[i] * y[c * k + i];
        acc += m->sigma2 * (1.0 + q);
    }
    return acc / 3.0;
}

int cl_model_posterior_w(const gelos_face_model *m, const double *x, const uint8_t *vis,
                         const double *wv, double *rec, double *var, double *work)
{
    size_t s;
    if (cl_model_posterior_r(m, x, vis, wv, 0, rec, work))
        return -1;
    if (var)
        for (s = 0; s < m->n_mod; s++)
            var[s] = cl_model_slot_var(m, s, work);
    return 0;
}

double cl_model_cost(const gelos_face_model *m, const double *x, const uint8_t *vis, double *rec,
                     double *work)
{
    size_t k = m->rank, s, c, i;
    double cost = 0, *z = work + k * k;
    if (cl_model_posterior(m, x, vis, rec, NULL, work))
        return HUGE_VAL;
    for (s = 0; s < m->n_mod; s++)
        if (vis[s])
            for (c = 0; c < 3; c++) {
                double r = x[s * 3 + c] - rec[s * 3 + c];
                cost += r * r / m->sigma2;
            }
    for (i = 0; i < k; i++)
        cost += z[i] * z[i] / m->lam[i];
    return cost;
}

static int frame_complete(const gelos_take *t, const gelos_face_model *m, size_t f)
{
    size_t s;
    for (s = 0; s < m->n_mod; s++)
        if (!t->mask[cl_idx(t, f, m->mod[s])])
            return 0;
    return 1;
}

/* Neighbours of each slot: the n_nb others with the smallest spread of
 * distance over the frames of x ([n][dim]), with its [min, max]. */
static gelos_status learn_neighbours(gelos_face_model *m, const double *x, size_t n)
{
    size_t S = m->n_mod, a, b, f, q, step = n > RIGID_CAP ? (n + RIGID_CAP - 1) / RIGID_CAP : 1;
    double *sd = NULL, *lo = NULL, *hi = NULL;
    gelos_status st = GELOS_ERR_NOMEM;
    m->n_nb = S > 1 ? (S - 1 < CL_MAX_NEIGHBOURS ? S - 1 : CL_MAX_NEIGHBOURS) : 0;
    if (m->n_nb == 0)
        return GELOS_OK;
    sd = gelos_calloc(S * S, sizeof *sd);
    lo = gelos_mallocarray(S * S, sizeof *lo);
    hi = gelos_mallocarray(S * S, sizeof *hi);
    m->nb = gelos_calloc(S * m->n_nb, sizeof *m->nb);
    m->nb_lo = gelos_calloc(S * m->n_nb, sizeof *m->nb_lo);
    m->nb_hi = gelos_calloc(S * m->n_nb, sizeof *m->nb_hi);
    if (!sd || !lo || !hi || !m->nb || !m->nb_lo || !m->nb_hi)
        goto fail;
    for (a = 0; a < S * S; a++) {
        lo[a] = HUGE_VAL;
        hi[a] = -HUGE_VAL;
    }
    {
        /* Welford per pair: mean in sd's lower triangle, M2 upper. */
        size_t cnt = 0;
        for (f = 0; f < n; f += step) {
            const double *xf = x + f * m->dim;
            cnt++;
            for (a = 0; a < S; a++)
                for (b = a + 1; b < S; b++) {
                    double dx = xf[a * 3] - xf[b * 3], dy = xf[a * 3 + 1] - xf[b * 3 + 1],
                           dz = xf[a * 3 + 2] - xf[b * 3 + 2];
                    double dist = sqrt(dx * dx + dy * dy + dz * dz);
                    double mean = sd[b * S + a], delta = dist - mean;
                    mean += delta / (double)cnt;
                    sd[b * S + a] = mean;
                    sd[a * S + b] += delta * (dist - mean);
                    if (dist < lo[a * S + b])
                        lo[a * S + b] = dist;
                    if (dist > hi[a * S + b])
                        hi[a * S + b] = dist;
                }
        }
        for (a = 0; a < S; a++)
            for (b = a + 1; b < S; b++) {
                double v = cnt > 1 ? sqrt(sd[a * S + b] / (double)(cnt - 1)) : 0.0;
                sd[a * S + b] = sd[b * S + a] = v;
                lo[b * S + a] = lo[a * S + b];
                hi[b * S + a] = hi[a * S + b];
            }
    }
    for (a = 0; a < S; a++) {
        /* selection of the n_nb smallest spreads; ties by index */
        uint8_t used[1024];
        size_t lim = S < sizeof used ? S : sizeof used;
        memset(used, 0, sizeof used);
        for (q = 0; q < m->n_nb; q++) {
            size_t best = S;
            for (b = 0; b < lim; b++)
                if (b != a && !used[b] && (best == S || sd[a * S + b] < sd[a * S + best]))
                    best = b;
            if (best == S)
                best = a == 0 ? 1 : 0;
            used[best] = 1;
            m->nb[a * m->n_nb + q] = best;
            /* half a millimetre of slack for what the frames did not show */
            m->nb_lo[a * m->n_nb + q] = lo[a * S + best] - 0.5;
            m->nb_hi[a * m->n_nb + q] = hi[a * S + best] + 0.5;
        }
    }
    st = GELOS_OK;
fail:
    gelos_free(sd);
    gelos_free(lo);
    gelos_free(hi);
    return st;
}

static void learn_smoothness(gelos_face_model *m, const gelos_take *const *takes, size_t n_takes)
{
    double s2 = 0, s3 = 0;
    size_t n2 = 0, n3 = 0, i, s, f, c;
    for (i = 0; i < n_takes; i++) {
        const gelos_take *t = takes[i];
        for (s = 0; s < m->n_mod; s++) {
            size_t mk = m->mod[s];
            for (f = 0; f + 3 < t->n_frames; f++) {
                const uint8_t *mask = t->mask;
                if (!mask[cl_idx(t, f, mk)] || !mask[cl_idx(t, f + 1, mk)] ||
                    !mask[cl_idx(t, f + 2, mk)])
                    continue;
                for (c = 0; c < 3; c++) {
                    double a = gelos_take_xyz(t, f, mk)[c], b = gelos_take_xyz(t, f + 1, mk)[c],
                           e = gelos_take_xyz(t, f + 2, mk)[c];
                    double v = a - 2 * b + e;
                    s2 += v * v;
                    n2++;
                    if (mask[cl_idx(t, f + 3, mk)]) {
                        double g = gelos_take_xyz(t, f + 3, mk)[c];
                        double w = -a + 3 * b - 3 * e + g;
                        s3 += w * w;
                        n3++;
                    }
                }
            }
        }
    }
    m->d2_rms = n2 ? sqrt(s2 / (double)n2) : 1.0;
    m->d3_rms = n3 ? sqrt(s3 / (double)n3) : 1.0;
    if (m->d2_rms < 1e-3)
        m->d2_rms = 1e-3;
    if (m->d3_rms < 1e-3)
        m->d3_rms = 1e-3;
}

gelos_status gelos_face_model_learn(const gelos_take *const *takes, size_t n_takes,
                                    const gelos_clean_opts *o, gelos_face_model **out,
                                    gelos_diag *d)
{
    return cl_model_learn_use(takes, n_takes, o, NULL, out, d);
}

/* ---- learning, stage by stage ------------------------------------------------- */

/* The modelled markers: those present in at least model_min_present of
 * all frames (and allowed by use[], when given), in take order, into
 * m->mod (model slot -> marker) and m->slot (marker -> slot or -1). */
static gelos_status model_choose_markers(gelos_face_model *m, const gelos_take *const *takes,
                                         size_t n_takes, const gelos_clean_opts *o,
                                         const uint8_t *use, gelos_diag *d)
{
    size_t M = m->n_markers, i, f, s, n_total = 0;
    size_t *present = gelos_calloc(M, sizeof *present);
    m->slot = gelos_mallocarray(M, sizeof *m->slot);
    m->mod = gelos_mallocarray(M, sizeof *m->mod);
    if (!present || !m->slot || !m->mod) {
        gelos_free(present);
        return GELOS_ERR_NOMEM;
    }
    for (i = 0; i < n_takes; i++) {
        const gelos_take *t = takes[i];
        n_total += t->n_frames;
        for (f = 0; f < t->n_frames; f++)
            for (s = 0; s < M; s++)
                present[s] += t->mask[cl_idx(t, f, s)] != 0;
    }
    for (s = 0; s < M; s++) {
        m->slot[s] = -1;
        if (n_total && (double)present[s] >= o->model_min_present * (double)n_total &&
            present[s] > 0 && (!use || use[s])) {
            m->slot[s] = (long)m->n_mod;
            m->mod[m->n_mod++] = s;
        }
    }
    gelos_free(present);
    if (m->n_mod == 0)
        return gelos_diag_set(d, GELOS_ERR_NUMERIC, "", 0, 0, -1,
                              "no marker is present in %.0f%% of the frames: nothing to model",
                              100.0 * o->model_min_present);
    m->dim = 3 * m->n_mod;
    return GELOS_OK;
}

/* The complete frames (every modelled marker present), every step-th of
 * them so at most LEARN_CAP are kept, as rows of *x[*n][dim] in the model's
 * marker order (the caller frees *x). */
static gelos_status model_complete_frames(const gelos_face_model *m, const gelos_take *const *takes,
                                          size_t n_takes, double **x, size_t *n, gelos_diag *d)
{
    size_t i, f, s, n_complete = 0, step, seen = 0, dim = m->dim, k = 0;
    double *rows;
    *x = NULL;
    *n = 0;
    for (i = 0; i < n_takes; i++)
        for (f = 0; f < takes[i]->n_frames; f++)
            n_complete += (size_t)frame_complete(takes[i], m, f);
    if (n_complete < 2)
        return gelos_diag_set(d, GELOS_ERR_NUMERIC, "", 0, 0, -1,
                              "no complete frame: %s%s has %zu frame%s with all %zu modelled "
                              "markers present (2 needed to learn the marker model)",
                              n_takes == 1 ? "take " : "these takes",
                              n_takes == 1 && takes[0]->name ? takes[0]->name : "", n_complete,
                              n_complete == 1 ? "" : "s", m->n_mod);
    step = (n_complete + LEARN_CAP - 1) / LEARN_CAP;
    if (step == 0)
        step = 1;
    rows = gelos_mallocarray(n_complete / step + 1, dim * sizeof *rows);
    if (!rows)
        return GELOS_ERR_NOMEM;
    for (i = 0; i < n_takes; i++) {
        const gelos_take *t = takes[i];
        for (f = 0; f < t->n_frames; f++) {
            if (!frame_complete(t, m, f))
                continue;
            if (seen++ % step)
                continue;
            for (s = 0; s < m->n_mod; s++)
                memcpy(rows + k * dim + s * 3, gelos_take_xyz(t, f, m->mod[s]), 3 * sizeof *rows);
            k++;
        }
    }
    *x = rows;
    *n = k;
    return GELOS_OK;
}

/* Mean and covariance of the rows x[n][dim], and its eigenpairs into
 * ev[dim] (ascending) and evec[dim*dim] (numeric/'s fixed-order sum and
 * one-thread eigen solve: the same model on any number of cores). */
static gelos_status model_covariance_eig(gelos_face_model *m, const double *x, size_t n, double *ev,
                                         double *evec, gelos_diag *d)
{
    size_t dim = m->dim, nb = n < COV_BLOCK ? n : COV_BLOCK, f, c, r0, r;
    double *cov = gelos_calloc(dim * dim, sizeof *cov), *y = gelos_mallocarray(nb, dim * sizeof *y);
    gelos_status st;
    m->mean = gelos_calloc(dim, sizeof *m->mean);
    if (!cov || !y || !m->mean) {
        gelos_free(cov);
        gelos_free(y);
        return GELOS_ERR_NOMEM;
    }
    for (f = 0; f < n; f++)
        for (c = 0; c < dim; c++)
            m->mean[c] += x[f * dim + c];
    for (c = 0; c < dim; c++)
        m->mean[c] /= (double)n;
    /* centred rows a block at a time into the sum */
    for (r0 = 0; r0 < n; r0 += nb) {
        size_t nr = n - r0 < nb ? n - r0 : nb;
        for (r = 0; r < nr; r++)
            for (c = 0; c < dim; c++)
                y[r * dim + c] = x[(r0 + r) * dim + c] - m->mean[c];
        gelos_la_cov_add(cov, y, nr, dim);
    }
    gelos_la_cov_finish(cov, dim, n);
    st = gelos_la_sym_eig(cov, dim, ev, evec, NULL);
    gelos_free(cov);
    gelos_free(y);
    if (st && st != GELOS_ERR_NOMEM)
        st = gelos_diag_set(d, GELOS_ERR_NUMERIC, "", 0, 0, -1,
                            "the eigen-decomposition of the marker covariance failed");
    return st;
}

/* The PPCA from the eigenpairs of model_covariance_eig (ascending): the
 * rank k (the largest eigenvalues up to model_variance of the total, at
 * most model_max_rank and n - 1, each above S2_FLOOR), sigma2 the mean of
 * the others, W[dim][k] the k leading eigenvectors, lam[k] their
 * eigenvalues less sigma2. */
static gelos_status model_ppca(gelos_face_model *m, const double *ev, const double *evec, size_t n,
                               const gelos_clean_opts *o)
{
    double total = 0, cum = 0, rest = 0;
    size_t dim = m->dim, max_k = o->model_max_rank ? o->model_max_rank : 40, k = 0, c, r;
    for (c = 0; c < dim; c++)
        total += ev[c] > 0 ? ev[c] : 0;
    if (max_k > n - 1)
        max_k = n - 1;
    if (max_k > dim)
        max_k = dim;
    while (k < max_k && (total <= 0 || cum < o->model_variance * total)) {
        double e = ev[dim - 1 - k];
        if (!(e > S2_FLOOR))
            break;
        cum += e;
        k++;
    }
    for (c = k; c < dim; c++)
        rest += ev[dim - 1 - c] > 0 ? ev[dim - 1 - c] : 0;
    m->sigma2 = dim > k ? rest / (double)(dim - k) : S2_FLOOR;
    if (m->sigma2 < S2_FLOOR)
        m->sigma2 = S2_FLOOR;
    m->rank = k;
    m->w = gelos_calloc(dim * (k ? k : 1), sizeof *m->w);
    m->lam = gelos_calloc(k ? k : 1, sizeof *m->lam);
    if (!m->w || !m->lam)
        return GELOS_ERR_NOMEM;
    for (r = 0; r < k; r++) {
        size_t col = dim - 1 - r;
        double l = ev[col] - m->sigma2;
        m->lam[r] = l > S2_FLOOR ? l : S2_FLOOR;
        for (c = 0; c < dim; c++)
            m->w[c * k + r] = evec[c * dim + col];
    }
    return GELOS_OK;
}

/* m->local_h: 0.35 times the median distance between the mean positions
 * of two modelled markers (the reach of a missing marker's influence in
 * cl_model_weights). */
static gelos_status model_local_scale(gelos_face_model *m)
{
    size_t a, b, c, nd = 0, S = m->n_mod, i2, j2;
    double *dd = gelos_mallocarray(S * S / 2 + 1, sizeof *dd);
    if (!dd)
        return GELOS_ERR_NOMEM;
    for (a = 0; a < S; a++)
        for (b = a + 1; b < S; b++) {
            double e = 0;
            for (c = 0; c < 3; c++) {
                double v = m->mean[a * 3 + c] - m->mean[b * 3 + c];
                e += v * v;
            }
            dd[nd++] = sqrt(e);
        }
    m->local_h = 0;
    if (nd) {
        /* a partial selection would do; the sets are small */
        for (i2 = 1; i2 < nd; i2++)
            for (j2 = i2; j2 > 0 && dd[j2 - 1] > dd[j2]; j2--) {
                double tmp = dd[j2];
                dd[j2] = dd[j2 - 1];
                dd[j2 - 1] = tmp;
            }
        m->local_h = 0.35 * dd[nd / 2];
    }
    gelos_free(dd);
    return GELOS_OK;
}

/* The donor pool: up to donor_pool (default 6000) of the rows x[n][dim],
 * evenly spaced, stored as floats. */
static gelos_status model_donor_pool(gelos_face_model *m, const double *x, size_t n,
                                     const gelos_clean_opts *o)
{
    size_t cap = o->donor_pool ? o->donor_pool : 6000, np = n < cap ? n : cap, p, c, dim = m->dim;
    m->pool = gelos_mallocarray(np, dim * sizeof *m->pool);
    if (!m->pool)
        return GELOS_ERR_NOMEM;
    for (p = 0; p < np; p++) {
        size_t src = (size_t)((double)p * (double)n / (double)np);
        for (c = 0; c < dim; c++)
            m->pool[p * dim + c] = (float)x[src * dim + c];
    }
    m->n_pool = np;
    return GELOS_OK;
}

gelos_status cl_model_learn_use(const gelos_take *const *takes, size_t n_takes,
                                const gelos_clean_opts *o, const uint8_t *use,
                                gelos_face_model **out, gelos_diag *d)
{
    gelos_clean_opts def;
    gelos_face_model *m = NULL;
    size_t M, i, n = 0;
    double *x = NULL, *ev = NULL, *evec = NULL;
    gelos_status st;

    if (!out || !takes || n_takes == 0 || !takes[0])
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "gelos_face_model_learn: no take given");
    *out = NULL;
    if (!o) {
        gelos_clean_opts_default(&def);
        o = &def;
    }
    M = takes[0]->n_markers;
    for (i = 0; i < n_takes; i++)
        if (!takes[i] || takes[i]->n_markers != M || (takes[i]->n_frames && !takes[i]->mask))
            return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                  "take %zu has %zu markers where the first has %zu", i,
                                  takes[i] ? takes[i]->n_markers : 0, M);
    if (M == 0)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "the take has no marker");

    m = gelos_calloc(1, sizeof *m);
    if (!m) {
        st = GELOS_ERR_NOMEM;
        goto fail;
    }
    m->n_markers = M;
    if ((st = model_choose_markers(m, takes, n_takes, o, use, d)) ||
        (st = model_complete_frames(m, takes, n_takes, &x, &n, d)))
        goto fail;
    m->n_frames = n;
    ev = gelos_mallocarray(m->dim, sizeof *ev);
    evec = gelos_mallocarray(m->dim * m->dim, sizeof *evec);
    if (!ev || !evec) {
        st = GELOS_ERR_NOMEM;
        goto fail;
    }
    if ((st = model_covariance_eig(m, x, n, ev, evec, d)) || (st = model_ppca(m, ev, evec, n, o)) ||
        (st = learn_neighbours(m, x, n)))
        goto fail;
    learn_smoothness(m, takes, n_takes);
    if ((st = model_local_scale(m)) || (st = model_donor_pool(m, x, n, o)))
        goto fail;
    gelos_free(x);
    gelos_free(ev);
    gelos_free(evec);
    *out = m;
    return GELOS_OK;
fail:
    if (st == GELOS_ERR_NOMEM)
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1,
                            "out of memory learning the marker model");
    gelos_free(x);
    gelos_free(ev);
    gelos_free(evec);
    gelos_face_model_free(m);
    return st;
}
