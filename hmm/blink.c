/* Eye blinks (paper section 6): detected on the eyelid opening, modelled
 * by a generic shape and kernel density estimates of the delays between
 * blinks and of their durations, and added to generated eyelids. */
#include <math.h>
#include <string.h>

#include "gelos_hmm.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- opening ------------------------------------------------------------- */

gelos_status gelos_blink_opening(const gelos_take *t, double *open, gelos_diag *d)
{
    static const char *const names[2][2] = {{"EyelidUpperL", "EyelidLowerL"},
                                            {"EyelidUpperR", "EyelidLowerR"}};
    long m[2][2];
    size_t f, e, k;
    int eyes = 0;
    for (e = 0; e < 2; e++) {
        for (k = 0; k < 2; k++)
            m[e][k] = gelos_take_find_marker(t, names[e][k]);
        eyes += m[e][0] >= 0 && m[e][1] >= 0;
    }
    if (!eyes)
        return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, "", 0, 0, -1,
                              "take %s: no eyelid markers (EyelidUpperL/EyelidLowerL or "
                              "EyelidUpperR/EyelidLowerR)",
                              t->name ? t->name : "?");
    for (f = 0; f < t->n_frames; f++) {
        double sum = 0;
        int seen = 0;
        for (e = 0; e < 2; e++) {
            size_t u, l, j;
            double dd = 0;
            if (m[e][0] < 0 || m[e][1] < 0)
                continue;
            u = f * t->n_markers + (size_t)m[e][0];
            l = f * t->n_markers + (size_t)m[e][1];
            if (!t->mask[u] || !t->mask[l])
                continue;
            for (j = 0; j < 3; j++) {
                double v = t->xyz[3 * u + j] - t->xyz[3 * l + j];
                dd += v * v;
            }
            sum += sqrt(dd);
            seen++;
        }
        open[f] = seen ? sum / seen : NAN;
    }
    return GELOS_OK;
}

/* ---- detection ----------------------------------------------------------- */

void gelos_blink_detect_opts_default(gelos_blink_detect_opts *o)
{
    o->window_s = 1.0;
    o->close = 0.5;
    o->edge = 0.95;
    o->min_s = 0.05;
    o->max_s = 0.6;
}

/* Median of the finite values of v[lo, hi) into buf; NaN when none. */
static double window_median(const double *v, size_t lo, size_t hi, double *buf)
{
    size_t i, m = 0;
    for (i = lo; i < hi; i++)
        if (isfinite(v[i]))
            buf[m++] = v[i];
    if (!m)
        return NAN;
    gelos_sort_doubles(buf, m);
    return m % 2 ? buf[m / 2] : 0.5 * (buf[m / 2 - 1] + buf[m / 2]);
}

gelos_status gelos_blink_detect(const double *open, size_t n, double rate,
                                const gelos_blink_detect_opts *o, gelos_blink **out,
                                size_t *n_out)
{
    gelos_blink_detect_opts def;
    double *level = NULL, *buf = NULL;
    gelos_blink *b = NULL;
    size_t half, f, cap = 0, nb = 0, step, minf, maxf;
    gelos_status st = GELOS_OK;
    *out = NULL;
    *n_out = 0;
    if (!o) {
        gelos_blink_detect_opts_default(&def);
        o = &def;
    }
    if (n == 0)
        return GELOS_OK;
    if (!(rate > 0))
        return GELOS_ERR_INVALID;
    half = (size_t)(0.5 * o->window_s * rate);
    minf = (size_t)ceil(o->min_s * rate);
    maxf = (size_t)floor(o->max_s * rate);
    /* the open level, a running median evaluated every few frames and held
     * in between (the eyes are open most of the time, so blinks hardly
     * move it) */
    step = half / 8 ? half / 8 : 1;
    level = gelos_mallocarray(n, sizeof *level);
    buf = gelos_mallocarray(2 * half + 2, sizeof *buf);
    if (!level || !buf) {
        st = GELOS_ERR_NOMEM;
        goto done;
    }
    for (f = 0; f < n; f += step) {
        size_t lo = f > half ? f - half : 0, hi = f + half + 1 < n ? f + half + 1 : n, g;
        double med = window_median(open, lo, hi, buf);
        for (g = f; g < f + step && g < n; g++)
            level[g] = med;
    }
    for (f = 0; f < n;) {
        size_t s, e, lo;
        double lv = level[f];
        if (!(isfinite(open[f]) && isfinite(lv) && lv > 0 && open[f] < o->close * lv)) {
            f++;
            continue;
        }
        /* grow to where the opening is back above edge * level */
        s = f;
        while (s > 0 && isfinite(open[s - 1]) && open[s - 1] < o->edge * level[s - 1])
            s--;
        e = f + 1;
        while (e < n && isfinite(open[e]) && open[e] < o->edge * level[e])
            e++;
        lo = nb ? b[nb - 1].start + b[nb - 1].len : 0;
        if (s < lo)
            s = lo;
        if (e - s >= minf && e - s <= maxf) {
            if (nb == cap) {
                size_t nc = cap ? 2 * cap : 16;
                gelos_blink *nbuf = gelos_reallocarray(b, nc, sizeof *nbuf);
                if (!nbuf) {
                    st = GELOS_ERR_NOMEM;
                    goto done;
                }
                b = nbuf;
                cap = nc;
            }
            b[nb].start = s;
            b[nb].len = e - s;
            nb++;
        }
        f = e;
    }
done:
    gelos_free(level);
    gelos_free(buf);
    if (st) {
        gelos_free(b);
        return st;
    }
    *out = b;
    *n_out = nb;
    return GELOS_OK;
}

/* ---- densities ----------------------------------------------------------- */

double gelos_kde_bandwidth(const double *v, size_t n)
{
    double mean = 0, ss = 0;
    size_t i;
    if (n < 2)
        return NAN;
    for (i = 0; i < n; i++)
        mean += v[i];
    mean /= (double)n;
    for (i = 0; i < n; i++)
        ss += (v[i] - mean) * (v[i] - mean);
    return sqrt(ss / (double)(n - 1)) * pow(0.75 * (double)n, -0.2);
}

double gelos_kde_pdf(const double *v, size_t n, double bw, double x)
{
    double s = 0;
    size_t i;
    if (n == 0 || !(bw > 0))
        return NAN;
    for (i = 0; i < n; i++) {
        double z = (x - v[i]) / bw;
        s += exp(-0.5 * z * z);
    }
    return s / ((double)n * bw * sqrt(2 * M_PI));
}

/* ---- the model ----------------------------------------------------------- */

void gelos_blink_model_free(gelos_blink_model *m)
{
    if (!m)
        return;
    gelos_free(m->shape);
    gelos_free(m->delay);
    gelos_free(m->dur);
    memset(m, 0, sizeof *m);
}

/* v sampled at position x in [0, n - 1], linearly. */
static double lerp_at(const double *v, size_t n, double x)
{
    size_t i = (size_t)x;
    double a;
    if (n == 1 || x <= 0)
        return v[0];
    if (i >= n - 1)
        return v[n - 1];
    a = x - (double)i;
    return (1 - a) * v[i] + a * v[i + 1];
}

gelos_status gelos_blink_model_fit(const double *const *open, const size_t *len,
                                   const gelos_blink *const *blinks, const size_t *nb,
                                   size_t n_takes, double rate, gelos_blink_model *m,
                                   gelos_diag *d)
{
    size_t i, j, k, total = 0, delays = 0, used = 0;
    double mean_len = 0, lo = INFINITY, hi = -INFINITY;
    memset(m, 0, sizeof *m);
    for (i = 0; i < n_takes; i++) {
        total += nb[i];
        delays += nb[i] ? nb[i] - 1 : 0;
        for (j = 0; j < nb[i]; j++)
            mean_len += (double)blinks[i][j].len;
    }
    if (total < 2 || delays < 2 || !(rate > 0))
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "a blink model needs at least 2 blinks and 2 delays between "
                              "blinks of one take, found %zu blinks and %zu delays",
                              total, delays);
    m->rate = rate;
    m->shape_len = (size_t)llround(mean_len / (double)total);
    if (m->shape_len < 2)
        m->shape_len = 2;
    m->shape = gelos_calloc(m->shape_len, sizeof *m->shape);
    m->delay = gelos_mallocarray(delays, sizeof *m->delay);
    m->dur = gelos_mallocarray(total, sizeof *m->dur);
    if (!m->shape || !m->delay || !m->dur) {
        gelos_blink_model_free(m);
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    }
    for (i = 0; i < n_takes; i++)
        for (j = 0; j < nb[i]; j++) {
            const gelos_blink *b = &blinks[i][j];
            double a, z, base;
            int ok = 1;
            m->dur[m->n_dur++] = (double)b->len / rate;
            if (j > 0)
                m->delay[m->n_delay++] = (double)(b->start - blinks[i][j - 1].start) / rate;
            if (b->start + b->len > len[i] || b->len < 2)
                continue;
            for (k = 0; k < b->len && ok; k++)
                ok = isfinite(open[i][b->start + k]);
            if (!ok)
                continue;
            /* each blink resampled to the mean length, as its opening
             * relative to the level at its ends */
            a = open[i][b->start];
            z = open[i][b->start + b->len - 1];
            base = 0.5 * (a + z);
            if (!(base > 0))
                continue;
            for (k = 0; k < m->shape_len; k++) {
                double x = (double)k * (double)(b->len - 1) / (double)(m->shape_len - 1);
                m->shape[k] += lerp_at(open[i] + b->start, b->len, x) / base;
            }
            used++;
        }
    if (!used) {
        gelos_blink_model_free(m);
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "no blink with a complete opening to build the shape from");
    }
    /* the mean shape, scaled to [0, 1] */
    for (k = 0; k < m->shape_len; k++) {
        m->shape[k] /= (double)used;
        if (m->shape[k] < lo)
            lo = m->shape[k];
        if (m->shape[k] > hi)
            hi = m->shape[k];
    }
    for (k = 0; k < m->shape_len; k++)
        m->shape[k] = hi > lo ? (m->shape[k] - lo) / (hi - lo) : 1.0;
    m->delay_bw = gelos_kde_bandwidth(m->delay, m->n_delay);
    m->dur_bw = gelos_kde_bandwidth(m->dur, m->n_dur);
    if (!(m->delay_bw > 0))
        m->delay_bw = 1e-3;
    if (!(m->dur_bw > 0))
        m->dur_bw = 1e-3;
    return GELOS_OK;
}

/* ---- planning and adding ------------------------------------------------- */

typedef struct blink_rng {
    uint64_t s;
} blink_rng;

static uint64_t rng_next(blink_rng *r)
{
    uint64_t z = (r->s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static double rng_unit(blink_rng *r) { return ((double)(rng_next(r) >> 11) + 0.5) * 0x1.0p-53; }

/* A draw from the density: a kernel centre chosen uniformly, plus a normal
 * deviate of the bandwidth; negative draws are drawn again. */
static double kde_draw(const double *v, size_t n, double bw, blink_rng *r)
{
    int tries;
    for (tries = 0; tries < 1000; tries++) {
        size_t i = (size_t)(rng_unit(r) * (double)n);
        double g = sqrt(-2 * log(rng_unit(r))) * cos(2 * M_PI * rng_unit(r));
        double x = v[i < n ? i : n - 1] + bw * g;
        if (x > 0)
            return x;
    }
    return v[0];
}

gelos_status gelos_blink_plan(const gelos_blink_model *m, size_t n, uint64_t seed,
                              gelos_blink **out, size_t *n_out)
{
    blink_rng r;
    gelos_blink *b = NULL;
    size_t cap = 0, nb = 0;
    double t = 0;
    *out = NULL;
    *n_out = 0;
    if (!m->n_delay || !m->n_dur || !(m->rate > 0))
        return GELOS_ERR_INVALID;
    r.s = seed;
    for (;;) {
        size_t start, len;
        t += kde_draw(m->delay, m->n_delay, m->delay_bw, &r);
        start = (size_t)llround(t * m->rate);
        len = (size_t)llround(kde_draw(m->dur, m->n_dur, m->dur_bw, &r) * m->rate);
        if (len < 2)
            len = 2;
        if (start + len > n)
            break;
        if (nb && start < b[nb - 1].start + b[nb - 1].len)
            continue; /* overlapping the previous one */
        if (nb == cap) {
            size_t nc = cap ? 2 * cap : 16;
            gelos_blink *nbuf = gelos_reallocarray(b, nc, sizeof *nbuf);
            if (!nbuf) {
                gelos_free(b);
                return GELOS_ERR_NOMEM;
            }
            b = nbuf;
            cap = nc;
        }
        b[nb].start = start;
        b[nb].len = len;
        nb++;
    }
    *out = b;
    *n_out = nb;
    return GELOS_OK;
}

void gelos_blink_apply(const gelos_blink_model *m, const gelos_blink *b, size_t nb,
                       double *upper, const double *lower, size_t n, size_t stride)
{
    size_t i, k, j;
    for (i = 0; i < nb; i++)
        for (k = 0; k < b[i].len && b[i].start + k < n; k++) {
            size_t f = b[i].start + k;
            double x = b[i].len > 1 ? (double)k * (double)(m->shape_len - 1) / (double)(b[i].len - 1)
                                    : 0.0;
            double s = lerp_at(m->shape, m->shape_len, x);
            for (j = 0; j < 3; j++)
                upper[f * stride + j] = lower[f * stride + j] +
                                        s * (upper[f * stride + j] - lower[f * stride + j]);
        }
}
