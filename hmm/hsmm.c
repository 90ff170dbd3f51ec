/* The HSMM of one label: forward-backward over explicit state durations
 * (Yu and Kobayashi 2003; the semi-Markov form HTS trains), in log
 * arithmetic. Formulas in gelos_hsmm.h.
 *
 * Layout: alpha[s][t] (t = 0..L) is the log weight of states 0..s covering
 * frames [0, t) with state s ending at t; beta[s][t] that of states
 * s+1..S-1 covering [t, L) given state s ended at t; c[s][t] the sum of
 * e[s][0..t), so a state's frames [a, b) weigh c[s][b] - c[s][a]. */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "gelos_hsmm.h"
#include "gelos_numeric.h"

#define LOG_2PI 1.8378770664093454836

size_t gelos_hsmm_dmax(double dur_mean, double dur_var)
{
    double m = dur_mean + 10.0 * sqrt(dur_var > 0 ? dur_var : 0);
    if (!(m < 1e7))
        m = 1e7;
    m = ceil(m);
    return m < 5 ? 5 : (size_t)m;
}

void gelos_hsmm_log_gauss(const double *mean, const double *var, size_t S, size_t dim,
                          const float *obs, size_t stride, size_t n, double *e)
{
    for (size_t s = 0; s < S; s++) {
        const double *m = mean + s * dim, *v = var + s * dim;
        double k0 = 0;
        for (size_t k = 0; k < dim; k++)
            k0 += LOG_2PI + log(v[k]);
        for (size_t t = 0; t < n; t++) {
            const float *o = obs + t * stride;
            double q = 0;
            for (size_t k = 0; k < dim; k++) {
                double x = (double)o[k] - m[k];
                q += x * x / v[k];
            }
            e[s * n + t] = -0.5 * (k0 + q);
        }
    }
}

static double dur_logp(double d, double mean, double var)
{
    double x = d - mean;
    return -0.5 * (LOG_2PI + log(var) + x * x / var);
}

/* log(sum_d exp(a[step * d] + b[d])) for d = 1..n, step -1 (a points one
 * past the newest term: a[-1] pairs with b[1]) or +1. tmp[n] is work
 * space. -inf when every term is. Terms below e^-40 of the largest are
 * dropped (gelos_exp_nonpos), which changes no sum in double precision. */
static double log_sum(const double *a, ptrdiff_t step, const double *b, size_t n, double *tmp)
{
    double m = -INFINITY, sum = 0;
    for (size_t d = 1; d <= n; d++) {
        double x = a[step * (ptrdiff_t)d] + b[d];
        tmp[d - 1] = x;
        m = x > m ? x : m;
    }
    if (m == -INFINITY)
        return m;
    for (size_t i = 0; i < n; i++)
        tmp[i] = gelos_exp_nonpos(tmp[i] - m);
    for (size_t i = 0; i < n; i++)
        sum += tmp[i];
    return m + log(sum);
}

/* Durations state s may take when it ends at t (forward) inside [0, L):
 * states 0..s-1 need s frames before it. */
static size_t dlo_fwd(size_t s, size_t t, size_t dmax)
{
    size_t room = t - s; /* t >= s + 1 */
    return room < dmax ? room : dmax;
}

/* at[t'] = (weight of states 0..s-1 ending at t') - c[s][t'], the part of a
 * forward term that depends on the state's start only. */
static void fwd_base(const double *alpha, const double *cs, size_t s, size_t W, double *at)
{
    for (size_t t = 0; t < W; t++) {
        double prev = s ? alpha[(s - 1) * W + t] : (t == 0 ? 0.0 : -INFINITY);
        at[t] = prev - cs[t];
    }
}

/* The arrays of one forward-backward pass (layout at the top of the file),
 * lp[s][d] the log duration probability of state s (d = 0..dmx), tmp, diff
 * and at work space; dmx the longest duration any state may take. */
typedef struct fb_work {
    size_t S, L, W, dmx, cells;
    const size_t *dmax;
    double *alpha, *beta, *c, *lp, *tmp, *diff, *at;
} fb_work;

/* The longest duration any state may take (at most L) in *dmx, or
 * GELOS_ERR_INVALID when the arguments cannot make a segmentation: no
 * state or frames, fewer frames than states, a state with no duration or
 * no positive variance, durations that cannot cover L. */
static gelos_status fb_check(size_t S, size_t L, const double *dur_mean, const double *dur_var,
                             const size_t *dmax, size_t *dmx)
{
    size_t dsum = 0;
    *dmx = 0;
    if (S == 0 || L == 0 || L < S)
        return GELOS_ERR_INVALID;
    for (size_t s = 0; s < S; s++) {
        if (dmax[s] == 0 || !(dur_var[s] > 0) || !isfinite(dur_mean[s]))
            return GELOS_ERR_INVALID;
        dsum += dmax[s] < L ? dmax[s] : L;
        if (dmax[s] > *dmx)
            *dmx = dmax[s];
    }
    if (dsum < L)
        return GELOS_ERR_INVALID;
    if (*dmx > L)
        *dmx = L;
    return GELOS_OK;
}

/* c[s][t] (the cumulative emission sums) and lp[s][d] (-inf beyond
 * dmax[s] and at d = 0). */
static void fb_tables(fb_work *w, const double *e, const double *dur_mean, const double *dur_var)
{
    size_t W = w->W, L = w->L, dmx = w->dmx;
    for (size_t s = 0; s < w->S; s++) {
        double *cs = w->c + s * W;
        cs[0] = 0;
        for (size_t t = 0; t < L; t++)
            cs[t + 1] = cs[t] + e[s * L + t];
        w->lp[s * (dmx + 1)] = -INFINITY;
        for (size_t d = 1; d <= dmx; d++)
            w->lp[s * (dmx + 1) + d] =
                d <= w->dmax[s] ? dur_logp((double)d, dur_mean[s], dur_var[s]) : -INFINITY;
    }
}

/* forward: state s ends at t, s + 1 <= t <= L - (S - 1 - s); returns the
 * log likelihood alpha[S-1][L]. */
static double fb_forward(fb_work *w)
{
    size_t S = w->S, L = w->L, W = w->W, dmx = w->dmx;
    for (size_t s = 0; s < S; s++) {
        const double *cs = w->c + s * W, *ls = w->lp + s * (dmx + 1);
        double *as = w->alpha + s * W;
        size_t dm = w->dmax[s] < dmx ? w->dmax[s] : dmx;
        fwd_base(w->alpha, cs, s, W, w->at);
        for (size_t t = 0; t < W; t++)
            as[t] = -INFINITY;
        for (size_t t = s + 1; t + (S - 1 - s) <= L; t++)
            as[t] = cs[t] + log_sum(w->at + t, -1, ls, dlo_fwd(s, t, dm), w->tmp);
    }
    return w->alpha[(S - 1) * W + L];
}

/* backward: beta[S-1][L] = 0; beta[s][t] over state s + 1 starting at t */
static void fb_backward(fb_work *w)
{
    size_t S = w->S, L = w->L, W = w->W, dmx = w->dmx;
    double *beta = w->beta, *at = w->at;
    for (size_t i = 0; i < w->cells; i++)
        beta[i] = -INFINITY;
    beta[(S - 1) * W + L] = 0;
    for (size_t s = S - 1; s-- > 0;) {
        const size_t n = s + 1; /* the next state */
        const double *cn = w->c + n * W, *ln = w->lp + n * (dmx + 1), *bn = beta + n * W;
        size_t dm = w->dmax[n] < dmx ? w->dmax[n] : dmx;
        for (size_t t = 0; t < W; t++)
            at[t] = cn[t] + bn[t];
        for (size_t t = s + 1; t + (S - 1 - s) <= L; t++) {
            size_t k = L - t < dm ? L - t : dm;
            beta[s * W + t] = log_sum(at + t, 1, ln, k, w->tmp) - cn[t];
        }
    }
}

/* posteriors of (state s, duration d, end t), given the log likelihood
 * ll: summed over t into dpost[s][d-1] (d <= dcap) and, through the
 * difference array diff, over the frames each covers into gamma[s][t];
 * either may be NULL. */
static void fb_posteriors(fb_work *w, double ll, double *gamma, double *dpost, size_t dcap)
{
    size_t S = w->S, L = w->L, W = w->W, dmx = w->dmx;
    double *at = w->at, *diff = w->diff, *tmp = w->tmp;
    if (dpost)
        memset(dpost, 0, S * dcap * sizeof *dpost);
    for (size_t s = 0; s < S; s++) {
        const double *cs = w->c + s * W, *ls = w->lp + s * (dmx + 1), *bs = w->beta + s * W;
        size_t dm = w->dmax[s] < dmx ? w->dmax[s] : dmx;
        double *dp = dpost ? dpost + s * dcap : NULL;
        fwd_base(w->alpha, cs, s, W, at);
        memset(diff, 0, W * sizeof *diff);
        for (size_t t = s + 1; t + (S - 1 - s) <= L; t++) {
            size_t dn = dlo_fwd(s, t, dm), dk;
            double k = cs[t] + bs[t] - ll, tot = 0;
            const double *a = at + t;
            if (bs[t] == -INFINITY)
                continue;
            for (size_t d = 1; d <= dn; d++)
                tmp[d - 1] = gelos_exp_nonpos(a[-(ptrdiff_t)d] + ls[d] + k);
            for (size_t d = 1; d <= dn; d++) {
                tot += tmp[d - 1];
                diff[t - d] += tmp[d - 1];
            }
            diff[t] -= tot;
            dk = dn < dcap ? dn : dcap;
            if (dp)
                for (size_t d = 1; d <= dk; d++)
                    dp[d - 1] += tmp[d - 1];
        }
        if (gamma) {
            double run = 0;
            for (size_t t = 0; t < L; t++) {
                run += diff[t];
                gamma[s * L + t] = run < 0 ? 0 : run;
            }
        }
    }
}

/* The stages: the arguments checked, the tables (fb_tables), forward,
 * backward, posteriors. */
gelos_status gelos_hsmm_segment_fb(const double *e, size_t S, size_t L, const double *dur_mean,
                                   const double *dur_var, const size_t *dmax, double *gamma,
                                   double *dpost, size_t dcap, double *loglik)
{
    gelos_status st;
    fb_work w;
    double ll;

    memset(&w, 0, sizeof w);
    if ((st = fb_check(S, L, dur_mean, dur_var, dmax, &w.dmx)) != GELOS_OK)
        return st;
    w.S = S;
    w.L = L;
    w.W = L + 1;
    w.dmax = dmax;
    if (gelos_mul_overflow(S, w.W, &w.cells))
        return GELOS_ERR_OVERFLOW;
    st = GELOS_ERR_NOMEM;
    w.alpha = gelos_mallocarray(w.cells, sizeof *w.alpha);
    w.beta = gelos_mallocarray(w.cells, sizeof *w.beta);
    w.c = gelos_mallocarray(w.cells, sizeof *w.c);
    w.lp = gelos_mallocarray(S * (w.dmx + 1), sizeof *w.lp);
    w.tmp = gelos_mallocarray(w.dmx + 1, sizeof *w.tmp);
    w.diff = gelos_mallocarray(w.W, sizeof *w.diff);
    w.at = gelos_mallocarray(w.W, sizeof *w.at);
    if (!w.alpha || !w.beta || !w.c || !w.lp || !w.tmp || !w.diff || !w.at)
        goto fail;
    fb_tables(&w, e, dur_mean, dur_var);
    ll = fb_forward(&w);
    if (!isfinite(ll)) {
        st = GELOS_ERR_NUMERIC;
        goto fail;
    }
    fb_backward(&w);
    fb_posteriors(&w, ll, gamma, dpost, dcap);
    *loglik = ll;
    st = GELOS_OK;
fail:
    gelos_free(w.alpha);
    gelos_free(w.beta);
    gelos_free(w.c);
    gelos_free(w.lp);
    gelos_free(w.tmp);
    gelos_free(w.diff);
    gelos_free(w.at);
    return st;
}
