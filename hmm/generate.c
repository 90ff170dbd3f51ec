/* Generation from a voice in hts_engine API 1.10's stages: state
 * sequence, durations, per-frame pdfs, parameters (MLPG and GV). The rules
 * and where they come from are in gelos_generate.h; the code is gelos's
 * own, written against the behaviour of HTS_sstream.c and HTS_pstream.c and
 * checked against /usr/bin/hts_engine (tests/gen_slt.sh). */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "gelos_generate.h"

/* HTS_pstream.c's GV constants */
#define GV_STEP_INIT 0.1
#define GV_STEP_DEC 0.5
#define GV_STEP_INC 1.2
#define GV_ITERATIONS 5

void gelos_gen_opts_default(gelos_gen_opts *o)
{
    memset(o, 0, sizeof *o);
    o->use_gv = 1;
    o->gv_weight = 1.0;
    o->msd_threshold = 0.5;
    o->speed = 1.0;
}

void gelos_gen_init(gelos_gen *g)
{
    memset(g, 0, sizeof *g);
}

static void stream_free(gelos_gen_stream *s)
{
    gelos_free(s->pdf);
    gelos_free(s->mean);
    gelos_free(s->var);
    gelos_free(s->msd);
    gelos_free(s->gv_mean);
    gelos_free(s->gv_var);
    gelos_free(s->gv_switch);
    gelos_free(s->voiced);
    gelos_free(s->frame_mean);
    gelos_free(s->frame_ivar);
    gelos_free(s->frame_gv);
    gelos_free(s->par);
}

void gelos_gen_free(gelos_gen *g)
{
    size_t s;
    if (!g)
        return;
    for (s = 0; g->streams && s < g->n_streams; s++)
        stream_free(&g->streams[s]);
    gelos_free(g->streams);
    gelos_free(g->dur_pdf);
    gelos_free(g->dur_mean);
    gelos_free(g->dur_var);
    gelos_free(g->dur);
    gelos_gen_init(g);
}

size_t gelos_gen_label_frames(const gelos_gen *g, size_t l)
{
    size_t j, n = 0;
    for (j = 0; g->dur && j < g->n_states; j++)
        n += g->dur[l * g->n_states + j];
    return n;
}

/* 1/var with HTS_finv's guards: huge variances constrain nothing, tiny
 * ones are capped instead of overflowing. */
static double finv(double x)
{
    if (x >= 1.0e19 || x <= -1.0e19)
        return 0.0;
    if (x <= 1.0e-19 && x >= 0)
        return 1.0e38;
    if (x >= -1.0e-19 && x < 0)
        return -1.0e38;
    return 1.0 / x;
}

/* ---- stage 1: trees ------------------------------------------------------ */

/* state: 1-based, 0 for the duration and GV trees */
static gelos_status no_leaf(gelos_diag *d, size_t l, const char *label, const char *what,
                            size_t state)
{
    char st[48] = "";
    if (state)
        snprintf(st, sizeof st, " of state %zu", state);
    return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, "", 0, 0, -1,
                          "label %zu (\"%.160s\"): no leaf of the %s tree%s matches it "
                          "(a malformed tree)",
                          l + 1, label, what, st);
}

static int gv_off(const gelos_voice *v, const char *label)
{
    size_t i;
    for (i = 0; i < v->n_gv_off; i++)
        if (gelos_hts_pattern_match(v->gv_off[i], label))
            return 1;
    return 0;
}

static gelos_status stream_states(const gelos_voice *v, const gelos_vstream *vs,
                                  const gelos_htk_lab *lab, const gelos_gen_opts *o,
                                  gelos_gen_stream *gs, gelos_diag *d)
{
    size_t ns = v->n_states, n = lab->n * ns, l, j, k, psz = gelos_vstream_pdf_size(vs);
    gelos_status st;
    gs->vector_length = vs->vector_length;
    gs->n_windows = vs->n_windows;
    gs->width = vs->vector_length * vs->n_windows;
    gs->is_msd = vs->is_msd;
    gs->gv_pdf = -1;
    memset(&gs->win, 0, sizeof gs->win);
    for (k = 0; k < vs->n_windows; k++)
        if ((st = gelos_windows_set(&gs->win, k, vs->win[k], vs->win_len[k], d))) {
            gelos_diag_prefix(d, "stream %s: ", vs->name);
            return st;
        }
    gs->pdf = gelos_mallocarray(n, sizeof *gs->pdf);
    gs->mean = gelos_mallocarray(n, gs->width * sizeof *gs->mean);
    gs->var = gelos_mallocarray(n, gs->width * sizeof *gs->var);
    if (!gs->pdf || !gs->mean || !gs->var ||
        (vs->is_msd && !(gs->msd = gelos_mallocarray(n, sizeof *gs->msd))))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    for (l = 0; l < lab->n; l++)
        for (j = 0; j < ns; j++) {
            size_t x = l * ns + j;
            const double *p;
            int32_t leaf = gelos_tree_lookup(&vs->trees[j], &v->questions, lab->segs[l].label);
            if (leaf < 0)
                return no_leaf(d, l, lab->segs[l].label, vs->name, j + 1);
            gs->pdf[x] = leaf;
            p = vs->pdf[j] + (size_t)leaf * psz;
            memcpy(gs->mean + x * gs->width, p, gs->width * sizeof *p);
            memcpy(gs->var + x * gs->width, p + gs->width, gs->width * sizeof *p);
            if (vs->is_msd)
                gs->msd[x] = p[2 * gs->width];
        }
    gs->use_gv = o->use_gv && vs->use_gv;
    if (gs->use_gv) {
        size_t L = vs->vector_length;
        const double *p;
        int32_t leaf = gelos_tree_lookup(&vs->gv_tree, &v->questions, lab->segs[0].label);
        if (leaf < 0)
            return no_leaf(d, 0, lab->segs[0].label, "GV", 0);
        gs->gv_pdf = leaf;
        gs->gv_mean = gelos_mallocarray(L, sizeof *gs->gv_mean);
        gs->gv_var = gelos_mallocarray(L, sizeof *gs->gv_var);
        gs->gv_switch = gelos_mallocarray(n, 1);
        if (!gs->gv_mean || !gs->gv_var || !gs->gv_switch)
            return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        p = vs->gv_pdf + (size_t)leaf * 2 * L;
        memcpy(gs->gv_mean, p, L * sizeof *p);
        memcpy(gs->gv_var, p + L, L * sizeof *p);
        for (l = 0; l < lab->n; l++)
            memset(gs->gv_switch + l * ns, !gv_off(v, lab->segs[l].label), ns);
    }
    return GELOS_OK;
}

gelos_status gelos_gen_states(const gelos_voice *v, const gelos_htk_lab *lab,
                              const gelos_gen_opts *o, gelos_gen *g, gelos_diag *d)
{
    gelos_gen_opts def;
    size_t ns = v->n_states, n, l, s;
    gelos_status st = GELOS_OK;
    gelos_gen_init(g);
    if (!o) {
        gelos_gen_opts_default(&def);
        o = &def;
    }
    if (!lab || lab->n == 0)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "no labels to generate from");
    if (ns == 0 || v->n_streams == 0)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "a voice with %zu states and %zu streams", ns, v->n_streams);
    if (gelos_mul_overflow(lab->n, ns, &n))
        return gelos_diag_set(d, GELOS_ERR_OVERFLOW, "", 0, 0, -1, "%zu labels", lab->n);
    for (l = 0; l < lab->n; l++)
        if (!lab->segs[l].label || !lab->segs[l].label[0])
            return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "label %zu is empty", l + 1);
    g->n_labels = lab->n;
    g->n_states = ns;
    g->dur_pdf = gelos_mallocarray(lab->n, sizeof *g->dur_pdf);
    g->dur_mean = gelos_mallocarray(n, sizeof *g->dur_mean);
    g->dur_var = gelos_mallocarray(n, sizeof *g->dur_var);
    g->streams = gelos_calloc(v->n_streams, sizeof *g->streams);
    if (!g->dur_pdf || !g->dur_mean || !g->dur_var || !g->streams) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto fail;
    }
    g->n_streams = v->n_streams;
    for (l = 0; l < lab->n; l++) {
        int32_t leaf = gelos_tree_lookup(&v->dur_tree, &v->questions, lab->segs[l].label);
        const double *p;
        if (leaf < 0) {
            st = no_leaf(d, l, lab->segs[l].label, "duration", 0);
            goto fail;
        }
        g->dur_pdf[l] = leaf;
        p = v->dur_pdf + (size_t)leaf * 2 * ns;
        memcpy(g->dur_mean + l * ns, p, ns * sizeof *p);
        memcpy(g->dur_var + l * ns, p + ns, ns * sizeof *p);
    }
    for (s = 0; s < v->n_streams; s++)
        if ((st = stream_states(v, &v->streams[s], lab, o, &g->streams[s], d)))
            goto fail;
    return GELOS_OK;
fail:
    gelos_gen_free(g);
    return st;
}

/* ---- stage 2: durations -------------------------------------------------- */

static size_t round_frames(double x)
{
    return x + 0.5 < 1.0 ? 1 : (size_t)(x + 0.5);
}

gelos_status gelos_gen_dur_total(const double *mean, const double *var, size_t n, double total,
                                 size_t *dur)
{
    size_t target = round_frames(total), sum = 0, i;
    double sm = 0, sv = 0, rho;
    if (target <= n) {
        for (i = 0; i < n; i++)
            dur[i] = 1;
        return target < n ? GELOS_ERR_RANGE : GELOS_OK;
    }
    for (i = 0; i < n; i++) {
        sm += mean[i];
        sv += var[i];
    }
    rho = ((double)target - sm) / sv;
    for (i = 0; i < n; i++) {
        dur[i] = round_frames(mean[i] + rho * var[i]);
        sum += dur[i];
    }
    /* the ML durations rounded one by one miss the total by a few frames:
     * move one frame at a time where the state's own rho is closest */
    while (sum != target) {
        int grow = target > sum;
        size_t best = n;
        double bd = 0;
        for (i = 0; i < n; i++) {
            double dd;
            if (!grow && dur[i] <= 1)
                continue;
            dd = fabs(rho - ((double)dur[i] + (grow ? 1.0 : -1.0) - mean[i]) / var[i]);
            if (best == n || bd > dd) {
                best = i;
                bd = dd;
            }
        }
        dur[best] += grow ? 1 : (size_t)-1;
        sum += grow ? 1 : (size_t)-1;
    }
    return GELOS_OK;
}

/* The end frame of each label, -1 when it has none: HTS_Label's times
 * (100 ns x SAMPLING_FREQUENCY / (FRAME_PERIOD x 1e7)), an untimed end
 * taken from the next label's start. */
static gelos_status label_ends(const gelos_voice *v, const gelos_htk_lab *lab, double *end,
                               gelos_diag *d)
{
    double rate = (double)v->sampling_frequency / ((double)v->frame_period * 1e7);
    size_t l, timed = 0;
    for (l = 0; l < lab->n; l++) {
        const gelos_htk_seg *s = &lab->segs[l];
        end[l] = s->end >= 0 ? rate * (double)s->end : -1.0;
        if (end[l] < 0 && l + 1 < lab->n && lab->segs[l + 1].start >= 0)
            end[l] = rate * (double)lab->segs[l + 1].start;
        timed += end[l] >= 0;
    }
    if (!timed)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "label times asked for, but no label has a time");
    return GELOS_OK;
}

static gelos_status too_short(gelos_diag *d, const char *what, size_t frames, size_t states)
{
    return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1,
                          "%s: %zu frames for %zu states (each needs at least one)", what, frames,
                          states);
}

static gelos_status durations_timed(const gelos_voice *v, const gelos_htk_lab *lab, gelos_gen *g,
                                    gelos_diag *d)
{
    size_t ns = g->n_states, placed = 0, first = 0, l;
    double *end = gelos_mallocarray(lab->n, sizeof *end);
    gelos_status st;
    if (!end)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    if ((st = label_ends(v, lab, end, d)))
        goto done;
    for (l = 0; l < lab->n; l++) {
        size_t n = (l + 1) * ns - first, j, sum = 0;
        if (end[l] >= 0) {
            double len = end[l] - (double)placed;
            if (gelos_gen_dur_total(g->dur_mean + first, g->dur_var + first, n, len,
                                    g->dur + first)) {
                char what[256];
                snprintf(what, sizeof what, "label %zu (\"%.160s\") ends at frame %.0f", l + 1,
                         lab->segs[l].label, end[l]);
                st = too_short(d, what, len > 0 ? round_frames(len) : 0, n);
                goto done;
            }
        } else if (l + 1 == lab->n) {
            /* as hts_engine: an untimed tail gets the default durations */
            gelos_diag_warn(d, "the last label has no time: its states take their mean "
                               "durations");
            for (j = 0; j < n; j++)
                g->dur[first + j] = round_frames(g->dur_mean[first + j]);
        } else {
            continue;
        }
        for (j = 0; j < n; j++)
            sum += g->dur[first + j];
        placed += sum;
        first = (l + 1) * ns;
    }
done:
    gelos_free(end);
    return st;
}

gelos_status gelos_gen_durations(const gelos_voice *v, const gelos_htk_lab *lab,
                                 const gelos_gen_opts *o, gelos_gen *g, gelos_diag *d)
{
    gelos_gen_opts def;
    size_t n = g->n_labels * g->n_states, i;
    gelos_status st = GELOS_OK;
    if (!o) {
        gelos_gen_opts_default(&def);
        o = &def;
    }
    if (!lab || lab->n != g->n_labels || !g->dur_mean)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "durations need the labels of the state stage");
    if (!o->label_times && !o->total_frames && !(o->speed > 0))
        return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1,
                              "speed %g: expected a positive factor", o->speed);
    gelos_free(g->dur);
    g->n_frames = 0;
    if (!(g->dur = gelos_mallocarray(n, sizeof *g->dur)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    if (o->label_times) {
        st = durations_timed(v, lab, g, d);
    } else if (o->total_frames || o->speed != 1.0) {
        double total = (double)o->total_frames;
        if (!o->total_frames) {
            for (total = 0, i = 0; i < n; i++)
                total += g->dur_mean[i];
            total /= o->speed;
        }
        if (gelos_gen_dur_total(g->dur_mean, g->dur_var, n, total, g->dur))
            st = too_short(d, o->total_frames ? "the total length" : "the length at this speed",
                           round_frames(total), n);
    } else {
        for (i = 0; i < n; i++)
            g->dur[i] = round_frames(g->dur_mean[i]);
    }
    if (st) {
        gelos_free(g->dur);
        g->dur = NULL;
        return st;
    }
    for (g->n_frames = 0, i = 0; i < n; i++)
        g->n_frames += g->dur[i];
    return GELOS_OK;
}

/* ---- stage 3: per-frame pdfs --------------------------------------------- */

static gelos_status stream_frames(const gelos_gen *g, const gelos_gen_opts *o, gelos_gen_stream *gs,
                                  gelos_diag *d)
{
    size_t n = g->n_labels * g->n_states, T = g->n_frames, x, f, t, k, q, j;
    const size_t W = gs->width, L = gs->vector_length;
    unsigned char *v = gs->voiced = gelos_mallocarray(T ? T : 1, 1);
    if (!v)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    for (f = 0, x = 0; x < n; x++) {
        unsigned char on = !gs->is_msd || gs->msd[x] > o->msd_threshold;
        memset(v + f, on, g->dur[x]);
        f += g->dur[x];
    }
    for (gs->n_seq = 0, f = 0; f < T; f++)
        gs->n_seq += v[f];
    if (gs->n_seq == 0)
        return GELOS_OK;
    gs->frame_mean = gelos_mallocarray(gs->n_seq, W * sizeof *gs->frame_mean);
    gs->frame_ivar = gelos_mallocarray(gs->n_seq, W * sizeof *gs->frame_ivar);
    if (!gs->frame_mean || !gs->frame_ivar ||
        (gs->use_gv && !(gs->frame_gv = gelos_mallocarray(gs->n_seq, 1))))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    gs->n_gv = 0;
    for (f = 0, t = 0, x = 0; x < n; x++)
        for (j = 0; j < g->dur[x]; j++, f++) {
            if (!v[f])
                continue;
            memcpy(gs->frame_mean + t * W, gs->mean + x * W, W * sizeof *gs->mean);
            for (k = 0; k < gs->n_windows; k++) {
                ptrdiff_t h = gs->win.half[k], a, at;
                int used = 1;
                /* a window reaching past either end or into an unvoiced
                 * frame does not constrain this one (the static always does) */
                for (a = -h; a <= h && k > 0; a++) {
                    at = (ptrdiff_t)f + a;
                    if (at < 0 || at >= (ptrdiff_t)T || !v[at])
                        used = 0;
                }
                for (q = 0; q < L; q++)
                    gs->frame_ivar[t * W + k * L + q] =
                        used ? finv(gs->var[x * W + k * L + q]) : 0.0;
            }
            if (gs->use_gv) {
                gs->frame_gv[t] = gs->gv_switch[x];
                gs->n_gv += gs->gv_switch[x];
            }
            t++;
        }
    return GELOS_OK;
}

gelos_status gelos_gen_frames(const gelos_gen_opts *o, gelos_gen *g, gelos_diag *d)
{
    gelos_gen_opts def;
    size_t s;
    gelos_status st;
    if (!o) {
        gelos_gen_opts_default(&def);
        o = &def;
    }
    if (!g->dur)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "per-frame pdfs need the durations first");
    for (s = 0; s < g->n_streams; s++) {
        gelos_gen_stream *gs = &g->streams[s];
        gelos_free(gs->voiced);
        gelos_free(gs->frame_mean);
        gelos_free(gs->frame_ivar);
        gelos_free(gs->frame_gv);
        gs->voiced = gs->frame_gv = NULL;
        gs->frame_mean = gs->frame_ivar = NULL;
        if ((st = stream_frames(g, o, gs, d)))
            return st;
    }
    return GELOS_OK;
}

/* ---- stage 4: MLPG and GV ------------------------------------------------ */

/* Mean and variance of dimension q over the GV frames. */
static void gv_stats(const double *par, size_t T, size_t dim, size_t q, const unsigned char *gv,
                     size_t n_gv, double *mean, double *var)
{
    size_t t;
    double m = 0, s = 0;
    for (t = 0; t < T; t++)
        if (gv[t])
            m += par[t * dim + q];
    m /= (double)n_gv;
    for (t = 0; t < T; t++)
        if (gv[t])
            s += (par[t * dim + q] - m) * (par[t * dim + q] - m);
    *mean = m;
    *var = s / (double)n_gv;
}

/* One GV step's direction into grad (the gradient of the HMM and GV
 * log-likelihoods, scaled by the inverse of an approximate Hessian
 * diagonal), and the objective to minimise. */
static double gv_direction(const double *wuw, const double *wum, size_t T, size_t band,
                           size_t n_win, size_t dim, size_t q, const unsigned char *gv, size_t n_gv,
                           double gv_mean, double gv_prec, const double *par, double *grad)
{
    const double w = 1.0 / ((double)n_win * (double)T), fT = (double)T;
    double mean, var, dv, gvobj, hmmobj = 0;
    size_t t, i, bw = band + 1;
    gv_stats(par, T, dim, q, gv, n_gv, &mean, &var);
    gvobj = -0.5 * var * gv_prec * (var - 2.0 * gv_mean);
    dv = -2.0 * gv_prec * (var - gv_mean) / fT;
    for (t = 0; t < T; t++) { /* (W' U^-1 W) c, from the upper band */
        double r = wuw[t * bw] * par[t * dim + q];
        for (i = 1; i <= band; i++) {
            if (t + i < T)
                r += wuw[t * bw + i] * par[(t + i) * dim + q];
            if (t >= i)
                r += wuw[(t - i) * bw + i] * par[(t - i) * dim + q];
        }
        grad[t] = r;
    }
    for (t = 0; t < T; t++) {
        double c = par[t * dim + q], dc = c - mean, h, num;
        hmmobj += w * c * (wum[t] - 0.5 * grad[t]);
        h = -w * wuw[t * bw] -
            2.0 / (fT * fT) * ((fT - 1.0) * gv_prec * (var - gv_mean) + 2.0 * gv_prec * dc * dc);
        num = w * (wum[t] - grad[t]);
        if (gv[t])
            num += dv * dc;
        grad[t] = num / h;
    }
    return -(hmmobj + gvobj);
}

void gelos_gen_gv(const gelos_windows *w, const double *frame_mean, const double *frame_ivar,
                  size_t T, size_t dim, size_t q, const unsigned char *gv, size_t n_gv,
                  double gv_mean, double gv_prec, double *par, double *wuw, double *wum,
                  double *grad)
{
    size_t band = gelos_mlpg_band(w), t;
    double mean, var, ratio, step = GV_STEP_INIT, prev = 0;
    int it;
    if (n_gv == 0)
        return;
    /* start from the trajectory scaled to the GV mean */
    gv_stats(par, T, dim, q, gv, n_gv, &mean, &var);
    ratio = sqrt(gv_mean / var);
    for (t = 0; t < T; t++)
        if (gv[t])
            par[t * dim + q] = ratio * (par[t * dim + q] - mean) + mean;
    gelos_mlpg_normal_eq(w, frame_mean + q, frame_ivar + q, T, w->n * dim, dim, wuw, wum);
    for (it = 0; it < GV_ITERATIONS; it++) {
        double obj =
            gv_direction(wuw, wum, T, band, w->n, dim, q, gv, n_gv, gv_mean, gv_prec, par, grad);
        /* the step adapts from the second iteration on (hts_engine 1.10;
         * earlier versions compared the first objective with 1e10 too) */
        if (it > 0 && obj > prev)
            step *= GV_STEP_DEC;
        if (it > 0 && obj < prev)
            step *= GV_STEP_INC;
        for (t = 0; t < T; t++)
            if (gv[t])
                par[t * dim + q] += step * grad[t];
        prev = obj;
    }
}

static gelos_status stream_params(size_t s, const gelos_gen_opts *o, gelos_gen_stream *gs,
                                  gelos_diag *d)
{
    size_t T = gs->n_seq, L = gs->vector_length, band = gelos_mlpg_band(&gs->win), q, t;
    double *wuw = NULL, *wum = NULL, *grad = NULL;
    gelos_status st = GELOS_OK;
    if (T == 0)
        return GELOS_OK;
    gs->par = gelos_mallocarray(T, L * sizeof *gs->par);
    wuw = gelos_mallocarray(T, (band + 1) * sizeof *wuw);
    wum = gelos_mallocarray(T, sizeof *wum);
    grad = gelos_mallocarray(T, sizeof *grad);
    if (!gs->par || !wuw || !wum || !grad) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto done;
    }
    for (q = 0; q < L; q++) {
        gelos_mlpg_normal_eq(&gs->win, gs->frame_mean + q, gs->frame_ivar + q, T, gs->n_windows * L,
                             L, wuw, wum);
        if (gelos_mlpg_ldl(wuw, T, band)) {
            st = gelos_diag_set(d, GELOS_ERR_NUMERIC, "", 0, 0, -1,
                                "stream %zu, dimension %zu: the normal equations are singular", s,
                                q + 1);
            goto done;
        }
        gelos_mlpg_solve_ldl(wuw, T, band, wum, wum);
        for (t = 0; t < T; t++)
            gs->par[t * L + q] = wum[t];
        if (gs->use_gv && gs->n_gv > 0)
            gelos_gen_gv(&gs->win, gs->frame_mean, gs->frame_ivar, T, L, q, gs->frame_gv, gs->n_gv,
                         gs->gv_mean[q] * o->gv_weight, gs->gv_var[q], gs->par, wuw, wum, grad);
    }
done:
    gelos_free(wuw);
    gelos_free(wum);
    gelos_free(grad);
    return st;
}

gelos_status gelos_gen_params(const gelos_gen_opts *o, gelos_gen *g, gelos_diag *d)
{
    gelos_gen_opts def;
    size_t s;
    gelos_status st;
    if (!o) {
        gelos_gen_opts_default(&def);
        o = &def;
    }
    for (s = 0; s < g->n_streams; s++) {
        gelos_gen_stream *gs = &g->streams[s];
        if (!gs->voiced)
            return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                  "parameters need the per-frame pdfs first");
        gelos_free(gs->par);
        gs->par = NULL;
        if ((st = stream_params(s, o, gs, d)))
            return st;
    }
    return GELOS_OK;
}

gelos_status gelos_generate(const gelos_voice *v, const gelos_htk_lab *lab, const gelos_gen_opts *o,
                            gelos_gen *g, gelos_diag *d)
{
    gelos_status st;
    if ((st = gelos_gen_states(v, lab, o, g, d)))
        return st;
    if ((st = gelos_gen_durations(v, lab, o, g, d)) || (st = gelos_gen_frames(o, g, d)) ||
        (st = gelos_gen_params(o, g, d)))
        gelos_gen_free(g);
    return st;
}

/* ---- output -------------------------------------------------------------- */

gelos_status gelos_gen_write_durations(FILE *f, const gelos_voice *v, const gelos_htk_lab *lab,
                                       const gelos_gen *g, gelos_diag *d)
{
    double rate = (double)v->frame_period * 1.0e7 / (double)v->sampling_frequency;
    size_t l, frame = 0;
    if (!g->dur || lab->n != g->n_labels)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "no durations to write");
    for (l = 0; l < g->n_labels; l++) {
        size_t n = gelos_gen_label_frames(g, l);
        /* hts_engine truncates frames x rate to an integer */
        if (fprintf(f, "%lu %lu %s\n", (unsigned long)((double)frame * rate),
                    (unsigned long)((double)(frame + n) * rate), lab->segs[l].label) < 0)
            return gelos_diag_set(d, GELOS_ERR_IO, "", 0, 0, -1, "write failed");
        frame += n;
    }
    return GELOS_OK;
}

typedef struct dur_ctx {
    const gelos_voice *v;
    const gelos_htk_lab *lab;
    const gelos_gen *g;
} dur_ctx;

static gelos_status write_dur_fn(FILE *f, const void *ctx, gelos_diag *d)
{
    const dur_ctx *c = ctx;
    return gelos_gen_write_durations(f, c->v, c->lab, c->g, d);
}

gelos_status gelos_gen_write_durations_path(const char *path, const gelos_voice *v,
                                            const gelos_htk_lab *lab, const gelos_gen *g,
                                            gelos_diag *d)
{
    dur_ctx c = {v, lab, g};
    return gelos_write_atomic(path, write_dur_fn, &c, d);
}

gelos_status gelos_gen_write_stream(FILE *f, const gelos_gen *g, size_t s, gelos_diag *d)
{
    const gelos_gen_stream *gs;
    size_t t, k, q;
    if (s >= g->n_streams)
        return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1,
                              "stream %zu: the voice has streams 0 to %zu", s,
                              g->n_streams ? g->n_streams - 1 : 0);
    gs = &g->streams[s];
    if (!gs->voiced || (gs->n_seq && !gs->par))
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "stream %zu: no parameters to write", s);
    for (t = 0, k = 0; t < g->n_frames; t++) {
        for (q = 0; q < gs->vector_length; q++) {
            float x =
                (float)(gs->voiced[t] ? gs->par[k * gs->vector_length + q] : GELOS_GEN_UNVOICED);
            if (fwrite(&x, sizeof x, 1, f) != 1)
                return gelos_diag_set(d, GELOS_ERR_IO, "", 0, 0, -1, "write failed");
        }
        k += gs->voiced[t];
    }
    return GELOS_OK;
}

typedef struct stream_ctx {
    const gelos_gen *g;
    size_t s;
} stream_ctx;

static gelos_status write_stream_fn(FILE *f, const void *ctx, gelos_diag *d)
{
    const stream_ctx *c = ctx;
    return gelos_gen_write_stream(f, c->g, c->s, d);
}

gelos_status gelos_gen_write_stream_path(const char *path, const gelos_gen *g, size_t s,
                                         gelos_diag *d)
{
    stream_ctx c = {g, s};
    return gelos_write_atomic(path, write_stream_fn, &c, d);
}
