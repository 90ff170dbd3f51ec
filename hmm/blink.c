/* Eye blinks (paper section 6): detected on the eyelid opening, modelled
 * by a generic shape and kernel density estimates of the delays between
 * blinks and of their durations, and added to generated eyelids. */
#include <math.h>
#include <string.h>

#include "gelos_hmm.h"
#include "gelos_linalg.h"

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

/* Median of the finite values of v[lo, hi) into buf; NaN when none. The
 * middle values by selection: those a sort would give. */
static double window_median(const double *v, size_t lo, size_t hi, double *buf)
{
    size_t i, m = 0;
    double upper, lower;
    for (i = lo; i < hi; i++)
        if (isfinite(v[i]))
            buf[m++] = v[i];
    if (!m)
        return NAN;
    upper = gelos_la_kth_smallest(buf, m, m / 2);
    if (m % 2)
        return upper;
    /* the selection leaves buf[0, m/2) at most upper: the lower middle
     * is their largest */
    lower = buf[0];
    for (i = 1; i < m / 2; i++)
        if (buf[i] > lower)
            lower = buf[i];
    return 0.5 * (lower + upper);
}

gelos_status gelos_blink_detect(const double *open, size_t n, double rate,
                                const gelos_blink_detect_opts *o, gelos_blink **out, size_t *n_out)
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
                gelos_blink *nbuf = gelos_grow(b, &cap, cap + 1, sizeof *nbuf, 16);
                if (!nbuf) {
                    st = GELOS_ERR_NOMEM;
                    goto done;
                }
                b = nbuf;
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

double gelos_kde_bandwidth(const double *v, const double *w, size_t n)
{
    double sw = 0, sw2 = 0, mean = 0, ss = 0, neff;
    size_t i;
    if (n < 2)
        return NAN;
    for (i = 0; i < n; i++) {
        double wi = w ? w[i] : 1.0;
        sw += wi;
        mean += wi * v[i];
    }
    mean /= sw;
    for (i = 0; i < n; i++) {
        double wi = (w ? w[i] : 1.0) / sw;
        sw2 += wi * wi;
        ss += wi * (v[i] - mean) * (v[i] - mean);
    }
    if (!(sw2 < 1))
        return NAN;
    neff = 1.0 / sw2;
    return sqrt(ss / (1.0 - sw2)) * pow(0.75 * neff, -0.2);
}

double gelos_kde_pdf(const double *v, const double *w, size_t n, double bw, double x)
{
    double s = 0, sw = 0;
    size_t i;
    if (n == 0 || !(bw > 0))
        return NAN;
    for (i = 0; i < n; i++) {
        double z = (x - v[i]) / bw, wi = w ? w[i] : 1.0;
        s += wi * exp(-0.5 * z * z);
        sw += wi;
    }
    return s / (sw * bw * sqrt(2 * M_PI));
}

/* ---- the model ----------------------------------------------------------- */

void gelos_blink_model_free(gelos_blink_model *m)
{
    if (!m)
        return;
    gelos_free(m->shape);
    gelos_free(m->delay);
    gelos_free(m->delay_w);
    gelos_free(m->onset);
    gelos_free(m->onset_w);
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

/* The weight of a delay of x s among takes of len[] frames: the inverse of
 * the odds that it fits whole in one of them, sum over takes of (L - x). */
static double delay_weight(double x, const size_t *len, size_t n_takes, double rate)
{
    double s = 0;
    size_t t;
    for (t = 0; t < n_takes; t++) {
        double room = (double)len[t] / rate - x;
        if (room > 0)
            s += room;
    }
    return 1.0 / (s > 1.0 / rate ? s : 1.0 / rate);
}

/* The weight of an onset of x s: the inverse of the number of takes longer
 * than x (where it could be seen). */
static double onset_weight(double x, const size_t *len, size_t n_takes, double rate)
{
    size_t t, c = 0;
    for (t = 0; t < n_takes; t++)
        c += (double)len[t] / rate > x;
    return 1.0 / (double)(c ? c : 1);
}

/* The mean of the blinks' openings over their open level, each resampled
 * to m->shape_len frames, into m->shape; how many blinks it averages. */
static size_t shape_sum(const double *const *open, const size_t *len,
                        const gelos_blink *const *blinks, const size_t *nb, size_t n_takes,
                        double rate, double *buf, gelos_blink_model *m)
{
    const size_t half = (size_t)(0.5 * rate);
    size_t i, j, k, used = 0;
    for (i = 0; i < n_takes; i++)
        for (j = 0; j < nb[i]; j++) {
            const gelos_blink *b = &blinks[i][j];
            size_t lo, hi;
            double level;
            int ok = 1;
            if (b->start + b->len > len[i] || b->len < 2)
                continue;
            for (k = 0; k < b->len && ok; k++)
                ok = isfinite(open[i][b->start + k]);
            lo = b->start > half ? b->start - half : 0;
            hi = b->start + b->len + half < len[i] ? b->start + b->len + half : len[i];
            level = window_median(open[i], lo, hi, buf);
            if (!ok || !(level > 0))
                continue;
            for (k = 0; k < m->shape_len; k++) {
                double x = (double)k * (double)(b->len - 1) / (double)(m->shape_len - 1);
                m->shape[k] += lerp_at(open[i] + b->start, b->len, x) / level;
            }
            used++;
        }
    return used;
}

/* The logarithm of a delay or onset; an onset of 0 s (a blink from the
 * first frame) counts as 5 ms. */
static double log_s(double v)
{
    return log(v > 0 ? v : 0.005);
}

/* Silverman's bandwidth of the logarithms of v[n] (all > 0 or NaN). */
static double log_bandwidth(const double *v, const double *w, size_t n)
{
    double *l = n ? gelos_mallocarray(n, sizeof *l) : NULL, bw;
    size_t i;
    if (!l)
        return NAN;
    for (i = 0; i < n; i++)
        l[i] = log_s(v[i]);
    bw = gelos_kde_bandwidth(l, w, n);
    gelos_free(l);
    return bw;
}

gelos_status gelos_blink_model_fit(const double *const *open, const size_t *len,
                                   const gelos_blink *const *blinks, const size_t *nb,
                                   size_t n_takes, double rate, gelos_blink_model *m, gelos_diag *d)
{
    size_t i, j, k, total = 0, delays = 0, used, longest = 0;
    double mean_len = 0, lo = INFINITY, sw = 0, so = 0, *buf = NULL;
    memset(m, 0, sizeof *m);
    for (i = 0; i < n_takes; i++) {
        total += nb[i];
        delays += nb[i] ? nb[i] - 1 : 0;
        for (j = 0; j < nb[i]; j++) {
            mean_len += (double)blinks[i][j].len;
            if (blinks[i][j].len > longest)
                longest = blinks[i][j].len;
        }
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
    m->delay_w = gelos_mallocarray(delays, sizeof *m->delay_w);
    m->onset = gelos_mallocarray(n_takes, sizeof *m->onset);
    m->onset_w = gelos_mallocarray(n_takes, sizeof *m->onset_w);
    m->dur = gelos_mallocarray(total, sizeof *m->dur);
    buf = gelos_mallocarray(longest + 2 * (size_t)(0.5 * rate) + 2, sizeof *buf);
    if (!m->shape || !m->delay || !m->delay_w || !m->onset || !m->onset_w || !m->dur || !buf) {
        gelos_free(buf);
        gelos_blink_model_free(m);
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    }
    for (i = 0; i < n_takes; i++) {
        if (nb[i]) {
            double x = (double)blinks[i][0].start / rate;
            m->onset_w[m->n_onset] = onset_weight(x, len, n_takes, rate);
            so += m->onset_w[m->n_onset];
            m->onset[m->n_onset++] = x;
        }
        for (j = 0; j < nb[i]; j++) {
            m->dur[m->n_dur++] = (double)blinks[i][j].len / rate;
            if (j > 0) {
                double x = (double)(blinks[i][j].start - blinks[i][j - 1].start) / rate;
                m->delay_w[m->n_delay] = delay_weight(x, len, n_takes, rate);
                sw += m->delay_w[m->n_delay];
                m->delay[m->n_delay++] = x;
            }
        }
    }
    for (k = 0; k < m->n_delay; k++)
        m->delay_w[k] /= sw;
    for (k = 0; k < m->n_onset; k++)
        m->onset_w[k] /= so;
    used = shape_sum(open, len, blinks, nb, n_takes, rate, buf, m);
    gelos_free(buf);
    if (!used) {
        gelos_blink_model_free(m);
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "no blink with a complete opening to build the shape from");
    }
    /* the mean shape, its lowest point moved to 0 with the open level kept at 1 */
    for (k = 0; k < m->shape_len; k++) {
        m->shape[k] /= (double)used;
        if (m->shape[k] < lo)
            lo = m->shape[k];
    }
    for (k = 0; k < m->shape_len; k++) {
        double v = lo < 1 ? (m->shape[k] - lo) / (1 - lo) : 1.0;
        m->shape[k] = v < 0 ? 0 : v > 1 ? 1 : v;
    }
    m->delay_log = 1;
    m->delay_bw = log_bandwidth(m->delay, m->delay_w, m->n_delay);
    m->onset_bw = log_bandwidth(m->onset, m->onset_w, m->n_onset);
    m->dur_bw = gelos_kde_bandwidth(m->dur, NULL, m->n_dur);
    if (!(m->delay_bw > 0))
        m->delay_bw = 1e-3;
    if (!(m->onset_bw > 0))
        m->onset_bw = 1e-3;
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

static double rng_unit(blink_rng *r)
{
    return ((double)(rng_next(r) >> 11) + 0.5) * 0x1.0p-53;
}

/* A kernel centre: uniform over n, or by the cumulative weights cdf[n]
 * (cdf[n - 1] = 1) when given. */
static size_t pick_centre(const double *cdf, size_t n, blink_rng *r)
{
    double u = rng_unit(r);
    size_t lo = 0, hi = n - 1;
    if (!cdf) {
        size_t i = (size_t)(u * (double)n);
        return i < n ? i : n - 1;
    }
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (cdf[mid] < u)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

/* A draw from the density: a kernel centre, plus a normal deviate of the
 * bandwidth; negative draws are drawn again. */
static double kde_draw(const double *v, const double *cdf, size_t n, double bw, int in_log,
                       blink_rng *r)
{
    int tries;
    for (tries = 0; tries < 1000; tries++) {
        size_t i = pick_centre(cdf, n, r);
        double g = sqrt(-2 * log(rng_unit(r))) * cos(2 * M_PI * rng_unit(r));
        double x = in_log ? exp(log_s(v[i]) + bw * g) : v[i] + bw * g;
        if (x > 0)
            return x;
    }
    return v[0];
}

/* Where a renewal process already running at time 0 has its first event:
 * a delay drawn in proportion to its length (by rejection against the
 * longest one the density reaches), times a uniform phase. */
static double first_event(const double *v, const double *cdf, size_t n, double bw, int in_log,
                          blink_rng *r)
{
    double top = 0, x = 0;
    size_t i;
    int tries;
    for (i = 0; i < n; i++)
        if (v[i] > top)
            top = v[i];
    top = in_log ? top * exp(6 * bw) : top + 6 * bw;
    for (tries = 0; tries < 10000; tries++) {
        x = kde_draw(v, cdf, n, bw, in_log, r);
        if (rng_unit(r) * top < x)
            break;
    }
    return rng_unit(r) * x;
}

double gelos_blink_density(const gelos_blink_model *m, char which, double x)
{
    const double *v = which == 'd' ? m->delay : which == 'o' ? m->onset : m->dur;
    const double *w = which == 'd' ? m->delay_w : which == 'o' ? m->onset_w : NULL;
    size_t n = which == 'd' ? m->n_delay : which == 'o' ? m->n_onset : m->n_dur, i;
    double bw = which == 'd' ? m->delay_bw : which == 'o' ? m->onset_bw : m->dur_bw, s = 0, sw = 0;
    if ((which != 'd' && which != 'o' && which != 'l') || !n || !(bw > 0))
        return NAN;
    if (which == 'l' || !m->delay_log)
        return gelos_kde_pdf(v, w, n, bw, x);
    if (!(x > 0))
        return 0;
    for (i = 0; i < n; i++) {
        double z = (log(x) - log_s(v[i])) / bw, wi = w ? w[i] : 1.0;
        s += wi * exp(-0.5 * z * z);
        sw += wi;
    }
    return s / (sw * bw * sqrt(2 * M_PI) * x);
}

/* The running sums of w[n], scaled to end at 1 exactly; NULL without memory. */
static double *cumulative(const double *w, size_t n)
{
    double *c = gelos_mallocarray(n, sizeof *c), s = 0;
    size_t i;
    if (!c)
        return NULL;
    for (i = 0; i < n; i++)
        c[i] = (s += w[i]);
    for (i = 0; i < n; i++)
        c[i] /= s;
    c[n - 1] = 1.0;
    return c;
}

gelos_status gelos_blink_plan(const gelos_blink_model *m, size_t n, uint64_t seed,
                              gelos_blink **out, size_t *n_out)
{
    blink_rng r;
    gelos_blink *b = NULL;
    double *cdf = NULL, *ocdf = NULL;
    size_t cap = 0, nb = 0;
    double t;
    *out = NULL;
    *n_out = 0;
    if (!m->n_delay || !m->n_dur || !(m->rate > 0))
        return GELOS_ERR_INVALID;
    if ((m->delay_w && !(cdf = cumulative(m->delay_w, m->n_delay))) ||
        (m->n_onset && m->onset_w && !(ocdf = cumulative(m->onset_w, m->n_onset)))) {
        gelos_free(cdf);
        return GELOS_ERR_NOMEM;
    }
    r.s = seed;
    if (m->n_onset)
        t = kde_draw(m->onset, ocdf, m->n_onset, m->onset_bw, m->delay_log, &r);
    else
        t = first_event(m->delay, cdf, m->n_delay, m->delay_bw, m->delay_log, &r);
    gelos_free(ocdf);
    for (;; t += kde_draw(m->delay, cdf, m->n_delay, m->delay_bw, m->delay_log, &r)) {
        size_t start = (size_t)llround(t * m->rate);
        size_t len = (size_t)llround(kde_draw(m->dur, NULL, m->n_dur, m->dur_bw, 0, &r) * m->rate);
        if (len < 2)
            len = 2;
        if (start + len > n)
            break;
        if (nb && start < b[nb - 1].start + b[nb - 1].len)
            continue; /* overlapping the previous one */
        if (nb == cap) {
            gelos_blink *nbuf = gelos_grow(b, &cap, cap + 1, sizeof *nbuf, 16);
            if (!nbuf) {
                gelos_free(b);
                gelos_free(cdf);
                return GELOS_ERR_NOMEM;
            }
            b = nbuf;
        }
        b[nb].start = start;
        b[nb].len = len;
        nb++;
    }
    gelos_free(cdf);
    *out = b;
    *n_out = nb;
    return GELOS_OK;
}

void gelos_blink_apply(const gelos_blink_model *m, const gelos_blink *b, size_t nb, double *upper,
                       const double *lower, size_t n, size_t stride)
{
    size_t i, k, j;
    for (i = 0; i < nb; i++)
        for (k = 0; k < b[i].len && b[i].start + k < n; k++) {
            size_t f = b[i].start + k;
            double x = b[i].len > 1
                           ? (double)k * (double)(m->shape_len - 1) / (double)(b[i].len - 1)
                           : 0.0;
            double s = lerp_at(m->shape, m->shape_len, x);
            for (j = 0; j < 3; j++)
                upper[f * stride + j] =
                    lower[f * stride + j] + s * (upper[f * stride + j] - lower[f * stride + j]);
        }
}
