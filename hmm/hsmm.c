/* The HSMM of one label: forward-backward over explicit state durations
 * (Yu and Kobayashi 2003; the semi-Markov form HTS trains), in log
 * arithmetic. Formulas in gelos_hsmm.h.
 *
 * Layout: alpha[s][t] (t = 0..L) is the log weight of states 0..s covering
 * frames [0, t) with state s ending at t; beta[s][t] that of states
 * s+1..S-1 covering [t, L) given state s ended at t; c[s][t] the sum of
 * e[s][0..t), so a state's frames [a, b) weigh c[s][b] - c[s][a]. */
#include <math.h>
#include <string.h>

#include "gelos_hsmm.h"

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

/* log(sum exp(x[i])) of n terms, -inf when all are. */
static double log_sum(const double *x, size_t n)
{
    double m = -INFINITY, s = 0;
    for (size_t i = 0; i < n; i++)
        if (x[i] > m)
            m = x[i];
    if (m == -INFINITY)
        return m;
    for (size_t i = 0; i < n; i++)
        s += exp(x[i] - m);
    return m + log(s);
}

/* Durations state s may take when it ends at t (forward) inside [0, L):
 * states 0..s-1 need s frames before it. */
static size_t dlo_fwd(size_t s, size_t t, size_t dmax)
{
    size_t room = t - s; /* t >= s + 1 */
    return room < dmax ? room : dmax;
}

gelos_status gelos_hsmm_segment_fb(const double *e, size_t S, size_t L, const double *dur_mean,
                                   const double *dur_var, const size_t *dmax, double *gamma,
                                   double *dpost, size_t dcap, double *loglik)
{
    gelos_status st = GELOS_ERR_NOMEM;
    size_t W = L + 1, dsum = 0, dmx = 0, cells;
    double *alpha = NULL, *beta = NULL, *c = NULL, *lp = NULL, *tmp = NULL, *diff = NULL, ll;

    if (S == 0 || L == 0 || L < S)
        return GELOS_ERR_INVALID;
    for (size_t s = 0; s < S; s++) {
        if (dmax[s] == 0 || !(dur_var[s] > 0) || !isfinite(dur_mean[s]))
            return GELOS_ERR_INVALID;
        dsum += dmax[s] < L ? dmax[s] : L;
        if (dmax[s] > dmx)
            dmx = dmax[s];
    }
    if (dsum < L)
        return GELOS_ERR_INVALID;
    if (dmx > L)
        dmx = L;
    if (gelos_mul_overflow(S, W, &cells))
        return GELOS_ERR_OVERFLOW;
    alpha = gelos_mallocarray(cells, sizeof *alpha);
    beta = gelos_mallocarray(cells, sizeof *beta);
    c = gelos_mallocarray(cells, sizeof *c);
    lp = gelos_mallocarray(S * (dmx + 1), sizeof *lp);
    tmp = gelos_mallocarray(dmx + 1, sizeof *tmp);
    diff = gelos_mallocarray(W, sizeof *diff);
    if (!alpha || !beta || !c || !lp || !tmp || !diff)
        goto fail;

    for (size_t s = 0; s < S; s++) {
        double *cs = c + s * W;
        cs[0] = 0;
        for (size_t t = 0; t < L; t++)
            cs[t + 1] = cs[t] + e[s * L + t];
        lp[s * (dmx + 1)] = -INFINITY;
        for (size_t d = 1; d <= dmx; d++)
            lp[s * (dmx + 1) + d] = d <= dmax[s] ? dur_logp((double)d, dur_mean[s], dur_var[s])
                                                 : -INFINITY;
    }

    /* forward: state s ends at t, s + 1 <= t <= L - (S - 1 - s) */
    for (size_t s = 0; s < S; s++) {
        const double *cs = c + s * W, *ls = lp + s * (dmx + 1);
        double *as = alpha + s * W;
        for (size_t t = 0; t < W; t++)
            as[t] = -INFINITY;
        for (size_t t = s + 1; t + (S - 1 - s) <= L; t++) {
            size_t dn = dlo_fwd(s, t, dmax[s] < dmx ? dmax[s] : dmx);
            for (size_t d = 1; d <= dn; d++) {
                double prev = s ? alpha[(s - 1) * W + t - d] : (t == d ? 0.0 : -INFINITY);
                tmp[d - 1] = prev + ls[d] + cs[t] - cs[t - d];
            }
            as[t] = log_sum(tmp, dn);
        }
    }
    ll = alpha[(S - 1) * W + L];
    if (!isfinite(ll)) {
        st = GELOS_ERR_NUMERIC;
        goto fail;
    }

    /* backward: beta[S-1][L] = 0; beta[s][t] over state s + 1 starting at t */
    for (size_t i = 0; i < cells; i++)
        beta[i] = -INFINITY;
    beta[(S - 1) * W + L] = 0;
    for (size_t s = S - 1; s-- > 0;) {
        const size_t n = s + 1; /* the next state */
        const double *cn = c + n * W, *ln = lp + n * (dmx + 1), *bn = beta + n * W;
        size_t dm = dmax[n] < dmx ? dmax[n] : dmx;
        for (size_t t = s + 1; t + (S - 1 - s) <= L; t++) {
            size_t k = 0;
            for (size_t d = 1; d <= dm && t + d <= L; d++)
                tmp[k++] = ln[d] + cn[t + d] - cn[t] + bn[t + d];
            beta[s * W + t] = log_sum(tmp, k);
        }
    }

    /* posteriors of (state s, duration d, end t) */
    if (dpost)
        memset(dpost, 0, S * dcap * sizeof *dpost);
    for (size_t s = 0; s < S; s++) {
        const double *cs = c + s * W, *ls = lp + s * (dmx + 1), *bs = beta + s * W;
        size_t dm = dmax[s] < dmx ? dmax[s] : dmx;
        memset(diff, 0, W * sizeof *diff);
        for (size_t t = s + 1; t + (S - 1 - s) <= L; t++) {
            size_t dn = dlo_fwd(s, t, dm);
            if (bs[t] == -INFINITY)
                continue;
            for (size_t d = 1; d <= dn; d++) {
                double prev = s ? alpha[(s - 1) * W + t - d] : (t == d ? 0.0 : -INFINITY);
                double p;
                if (prev == -INFINITY)
                    continue;
                p = exp(prev + ls[d] + cs[t] - cs[t - d] + bs[t] - ll);
                if (dpost && d <= dcap)
                    dpost[s * dcap + d - 1] += p;
                diff[t - d] += p;
                diff[t] -= p;
            }
        }
        if (gamma) {
            double run = 0;
            for (size_t t = 0; t < L; t++) {
                run += diff[t];
                gamma[s * L + t] = run < 0 ? 0 : run;
            }
        }
    }
    *loglik = ll;
    st = GELOS_OK;
fail:
    gelos_free(alpha);
    gelos_free(beta);
    gelos_free(c);
    gelos_free(lp);
    gelos_free(tmp);
    gelos_free(diff);
    return st;
}
