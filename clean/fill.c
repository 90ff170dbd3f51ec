/* Gap detection and filling: the policy of gelos_clean.h.
 *
 * A gap (a run of missing samples of one marker) is cut at face-lost
 * frames into pieces. Pieces are classified (leave / spline / solve); the
 * spline pieces are computed from the take as it came in, then written;
 * the solve pieces are grouped into windows of pieces overlapping in time,
 * and each window is solved on its own (cs_solve_window), from a start the
 * donor frames give.
 *
 * The model's conditional estimate is corrected near the gap by its own
 * error on the observed side(s): at the frames next to a piece the marker
 * is seen, the estimate from the markers visible in the gap is compared
 * with it, and that error is carried into the gap — interpolated between
 * the two sides, or decaying with a time constant of FILL_TAU_S from the one
 * side of an edge gap. The donor fill gets the same correction.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ceres_adapter.h"
#include "clean_internal.h"

#define FILL_TAU_S 0.3 /* decay of a one-sided correction */
#define FILL_BORDER 3  /* observed frames averaged for a border error */
#define FILL_CONTEXT 3 /* observed frames each side in a window (3rd differences) */
#define SPLINE_SIDE_MAX 32
#define FILL_W_FLOOR 0.05 /* least trust in a distant visible marker */

void gelos_clean_opts_default(gelos_clean_opts *o)
{
    memset(o, 0, sizeof *o);
    o->max_gap_s = 2.0;
    o->short_gap = 4;
    o->spline_context = 10;
    o->review_missing = 0.2;
    o->review_left = 0.01;
    o->model_variance = 0.9999;
    o->model_max_rank = 60;
    o->model_min_present = 0.25;
    o->donor_k = 6;
    o->donor_markers = 10;
    o->donor_pool = 6000;
    o->rigid_neighbours = 3;
    o->w_model = 1.0;
    o->w_rigid = 1.0;
    o->w_smooth = 1.0;
    o->huber = 3.0;
    o->max_iterations = 30;
    o->detect_spikes = 1;
    o->spike_sigma = 8.0;
    o->spike_min_mm = 3.0;
    o->spike_max_len = 3;
    o->detect_swaps = 1;
    o->swap_min_mm = 3.0;
    o->swap_min_len = 2;
    o->neutral = NULL;
    o->neutral_window_s = 0.5;
    o->normalize = 1;
    o->threads = 0;
}

char *gelos_clean_opts_text(const gelos_clean_opts *o)
{
    /* every option but the thread count, which does not change the output */
    return gelos_asprintf(
        "max_gap_s=%.17g short_gap=%zu spline_context=%zu review_missing=%.17g "
        "review_left=%.17g model_variance=%.17g model_max_rank=%zu model_min_present=%.17g "
        "donor_k=%zu donor_markers=%zu donor_pool=%zu rigid_neighbours=%zu w_model=%.17g "
        "w_rigid=%.17g w_smooth=%.17g huber=%.17g max_iterations=%d detect_spikes=%d "
        "spike_sigma=%.17g spike_min_mm=%.17g spike_max_len=%zu detect_swaps=%d "
        "swap_min_mm=%.17g swap_min_len=%zu neutral=%s neutral_window_s=%.17g normalize=%d",
        o->max_gap_s, o->short_gap, o->spline_context, o->review_missing, o->review_left,
        o->model_variance, o->model_max_rank, o->model_min_present, o->donor_k, o->donor_markers,
        o->donor_pool, o->rigid_neighbours, o->w_model, o->w_rigid, o->w_smooth, o->huber,
        o->max_iterations, o->detect_spikes, o->spike_sigma, o->spike_min_mm, o->spike_max_len,
        o->detect_swaps, o->swap_min_mm, o->swap_min_len, o->neutral ? o->neutral : "auto",
        o->neutral_window_s, o->normalize);
}

gelos_status cl_prov_begin(const char *corpus_dir, const gelos_clean_opts *o, gelos_prov **p,
                           gelos_diag *d)
{
    char *text = gelos_clean_opts_text(o);
    gelos_status st =
        text ? gelos_prov_begin(corpus_dir, "clean", text, p, d)
             : gelos_diag_set(d, GELOS_ERR_NOMEM, corpus_dir, 0, 0, -1, "out of memory");
    gelos_free(text);
    return st;
}

static const char *const bin_labels[GELOS_GAP_BINS] = {
    "1", "2-4", "5-9", "10-24", "25-49", "50-99", "100-199", "200-499", "500+"};

const char *gelos_gap_bin_label(size_t bin)
{
    return bin < GELOS_GAP_BINS ? bin_labels[bin] : "?";
}

size_t gelos_gap_bin(size_t len)
{
    static const size_t lim[GELOS_GAP_BINS - 1] = {1, 4, 9, 24, 49, 99, 199, 499};
    size_t b;
    for (b = 0; b < GELOS_GAP_BINS - 1; b++)
        if (len <= lim[b])
            return b;
    return GELOS_GAP_BINS - 1;
}

static gelos_status check_take(const gelos_take *t, gelos_diag *d)
{
    if (!t || (t->n_frames && t->n_markers && (!t->xyz || !t->mask || !t->flags)))
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "the take has no sample arrays");
    return GELOS_OK;
}

gelos_status gelos_gaps_find(const gelos_take *t, gelos_gap **gaps, size_t *n_gaps, gelos_diag *d)
{
    size_t m, f, n = 0, cap = 0;
    gelos_gap *v = NULL;
    gelos_status st;
    if (!gaps || !n_gaps)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "gelos_gaps_find: NULL argument");
    *gaps = NULL;
    *n_gaps = 0;
    if ((st = check_take(t, d)) != GELOS_OK)
        return st;
    for (m = 0; m < t->n_markers; m++) {
        f = 0;
        while (f < t->n_frames) {
            size_t g0;
            if (t->mask[cl_idx(t, f, m)]) {
                f++;
                continue;
            }
            g0 = f;
            while (f < t->n_frames && !t->mask[cl_idx(t, f, m)])
                f++;
            if (n == cap) {
                gelos_gap *nv = gelos_grow(v, &cap, cap + 1, sizeof *nv, 64);
                if (!nv) {
                    gelos_free(v);
                    return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
                }
                v = nv;
            }
            v[n].marker = m;
            v[n].first = g0;
            v[n].len = f - g0;
            n++;
        }
    }
    *gaps = v;
    *n_gaps = n;
    return GELOS_OK;
}

/* ---- pieces ------------------------------------------------------------------ */

enum { P_LEAVE_LONG, P_LEAVE_OTHER, P_SPLINE, P_SOLVE, P_LINEAR, P_HOLD };

typedef struct piece {
    size_t m, a, b;  /* marker, frames [a, b) */
    int left, right; /* observed sample at a-1 / b */
    int kind;
} piece;

typedef struct piece_list {
    size_t n, cap;
    piece *v;
} piece_list;

static int push_piece(piece_list *l, size_t m, size_t a, size_t b, int left, int right, int kind)
{
    if (l->n == l->cap) {
        piece *nv = gelos_grow(l->v, &l->cap, l->cap + 1, sizeof *nv, 64);
        if (!nv)
            return -1;
        l->v = nv;
    }
    l->v[l->n].m = m;
    l->v[l->n].a = a;
    l->v[l->n].b = b;
    l->v[l->n].left = left;
    l->v[l->n].right = right;
    l->v[l->n].kind = kind;
    l->n++;
    return 0;
}

static void write_sample(gelos_take *t, size_t f, size_t m, const double p[3])
{
    size_t i = cl_idx(t, f, m);
    unsigned fl = (unsigned)(t->flags[i] & (GELOS_SAMPLE_SPIKE | GELOS_SAMPLE_SWAP));
    gelos_take_set_sample(t, f, m, p, fl | GELOS_SAMPLE_FILLED);
}

/* Spline / linear / hold values of one piece into out[(b-a)][3], from the
 * observed samples around it (mask0: the mask before any filling). */
static int interp_piece(const gelos_take *t, const uint8_t *mask0, const piece *p, int kind,
                        size_t side_max, double *out)
{
    double xs[2 * SPLINE_SIDE_MAX], ys[2 * SPLINE_SIDE_MAX], xq[1];
    size_t n = 0, f, c, q, nl = 0, len = p->b - p->a;
    if (side_max > SPLINE_SIDE_MAX)
        side_max = SPLINE_SIDE_MAX;
    if (side_max < 1)
        side_max = 1;
    if (kind == P_HOLD || !p->left || !p->right) {
        size_t src = p->left ? p->a - 1 : p->b;
        for (q = 0; q < len; q++)
            memcpy(out + q * 3, gelos_take_xyz(t, src, p->m), 3 * sizeof *out);
        return 0;
    }
    if (kind == P_LINEAR)
        side_max = 1;
    /* xs: frames before (ascending), then after */
    for (f = p->a; f-- > 0 && nl < side_max && mask0[cl_idx(t, f, p->m)];)
        nl++;
    for (q = 0; q < nl; q++)
        xs[q] = (double)(p->a - nl + q);
    n = nl;
    for (f = p->b; f < t->n_frames && n - nl < side_max && mask0[cl_idx(t, f, p->m)]; f++)
        xs[n++] = (double)f;
    for (c = 0; c < 3; c++) {
        for (q = 0; q < n; q++)
            ys[q] = gelos_take_xyz(t, (size_t)xs[q], p->m)[c];
        for (q = 0; q < len; q++) {
            xq[0] = (double)(p->a + q);
            if (cl_spline_eval(xs, ys, n, xq, 1, out + q * 3 + c, NULL))
                return -1;
        }
    }
    return 0;
}

/* ---- windows ------------------------------------------------------------------- */

typedef struct fill_ctx {
    gelos_take *t;
    const gelos_clean_opts *o;
    const gelos_face_model *m;
    cl_donor_cache *cache;
    gelos_fill_method method;
    double *work;           /* k*k + 5k + dim */
    double *xm, *rec, *var; /* [dim], [dim], [n_mod] */
    uint8_t *vis;           /* [n_mod] */
    uint8_t *vis_prev;      /* [n_mod], in vis's block: the set work's factor is of */
    uint8_t *var_ok;        /* [n_mod], in vis's block: var[s] is of that factor */
    uint8_t *miss;          /* [n_mod] */
    double *wv;             /* [n_mod] */
} fill_ctx;

/* Visible set of frame f in model slots, as `vis`; with `except` (NULL or
 * [n_markers]) set samples counted as not visible. Returns their count. */
static size_t frame_vis(const fill_ctx *c, size_t f, const uint8_t *also_missing_frame,
                        uint8_t *vis, double *x)
{
    const gelos_take *t = c->t;
    size_t s, n = 0;
    for (s = 0; s < c->m->n_mod; s++) {
        size_t mk = c->m->mod[s];
        vis[s] = t->mask[cl_idx(t, f, mk)] != 0;
        if (vis[s] && also_missing_frame)
            vis[s] = also_missing_frame[s];
        if (vis[s]) {
            memcpy(x + s * 3, gelos_take_xyz(t, f, mk), 3 * sizeof *x);
            n++;
        } else {
            x[s * 3] = x[s * 3 + 1] = x[s * 3 + 2] = 0;
        }
    }
    return n;
}

/* Error of the estimate of marker slot s at the observed frames next to a
 * piece, conditioned on the markers visible in the piece's border frame g. */
static int border_error(fill_ctx *c, size_t s, size_t g, long dir, double err[3])
{
    const gelos_take *t = c->t;
    size_t mk = c->m->mod[s], q, k, got = 0;
    uint8_t gap_vis[1024];
    long f;
    int have = 0;
    err[0] = err[1] = err[2] = 0;
    if (c->m->n_mod > sizeof gap_vis)
        return 0;
    for (k = 0; k < c->m->n_mod; k++)
        gap_vis[k] = t->mask[cl_idx(t, g, c->m->mod[k])] != 0;
    gap_vis[s] = 0;
    for (q = 1, f = (long)g + dir; q <= FILL_BORDER && f >= 0 && (size_t)f < t->n_frames;
         q++, f += dir) {
        int same;
        if (!t->mask[cl_idx(t, (size_t)f, mk)])
            break;
        if (frame_vis(c, (size_t)f, gap_vis, c->vis, c->xm) == 0)
            break;
        /* frames with the visible set of the one before share its weights
         * and factor (a failed one ended the loop) */
        same = have && memcmp(c->vis, c->vis_prev, c->m->n_mod) == 0;
        if (!same) {
            for (k = 0; k < c->m->n_mod; k++)
                c->miss[k] = !c->vis[k];
            cl_model_weights(c->m, c->miss, FILL_W_FLOOR, c->wv);
            memcpy(c->vis_prev, c->vis, c->m->n_mod);
            have = 1;
        }
        if (cl_model_posterior_r(c->m, c->xm, c->vis, c->wv, same, c->rec, c->work))
            break;
        for (k = 0; k < 3; k++)
            err[k] += gelos_take_xyz(t, (size_t)f, mk)[k] - c->rec[s * 3 + k];
        got++;
    }
    if (!got)
        return 0;
    for (k = 0; k < 3; k++)
        err[k] /= (double)got;
    return 1;
}

/* Weight of the left/right border error at frame f of piece p. */
static void correction_weights(const piece *p, size_t f, double rate, int has_l, int has_r,
                               double *wl, double *wr)
{
    double tau = FILL_TAU_S * rate;
    *wl = *wr = 0;
    if (has_l && has_r) {
        double u = (double)(f - p->a + 1) / (double)(p->b - p->a + 1);
        *wl = 1 - u;
        *wr = u;
    } else if (has_l) {
        *wl = exp(-(double)(f - p->a + 1) / tau);
    } else if (has_r) {
        *wr = exp(-(double)(p->b - f) / tau);
    }
}

typedef struct window {
    size_t w0, w1;   /* frames of the pieces [w0, w1) */
    size_t f0, f1;   /* with context */
    size_t n_loc;    /* local markers */
    size_t loc[256]; /* take marker of each local marker */
    size_t n_unk_mk; /* the first n_unk_mk local markers have unknowns */
} window;

static long loc_of(const window *w, size_t mk)
{
    size_t i;
    for (i = 0; i < w->n_loc; i++)
        if (w->loc[i] == mk)
            return (long)i;
    return -1;
}

/* What a window's stages hand on, each array over the window's frames
 * [f0, f1) and local markers: T x L samples. */
typedef struct window_data {
    size_t T, L;
    double *x;      /* [T][L][3]: observed samples, then start values, then the fill */
    double *target; /* [T][L][3]: the model's estimate, corrected at the borders */
    double *tw;     /* [T][L]: the weight of target */
    double *donor;  /* [T][L][3]: the donor frames' estimate, NaN where none */
    uint8_t *state; /* [T][L]: CS_FIXED (observed), CS_UNKNOWN (to fill) or 0 */
    int have_donor; /* donor was computed */
} window_data;

static void window_data_free(window_data *wd)
{
    gelos_free(wd->x);
    gelos_free(wd->target);
    gelos_free(wd->donor);
    gelos_free(wd->tw);
    gelos_free(wd->state);
}

/* The window of the pieces pcs[n_pcs]: their frames [w0, w1), FILL_CONTEXT
 * frames of context on each side, the markers with unknowns first and,
 * for GELOS_FILL_AUTO, their quasi-rigid neighbours as fixed context. */
static gelos_status window_extent(const fill_ctx *c, const piece *pcs, size_t n_pcs, window *w,
                                  gelos_diag *d)
{
    const gelos_face_model *m = c->m;
    size_t i, q;
    memset(w, 0, sizeof *w);
    w->w0 = pcs[0].a;
    w->w1 = pcs[0].b;
    for (i = 0; i < n_pcs; i++) {
        if (pcs[i].a < w->w0)
            w->w0 = pcs[i].a;
        if (pcs[i].b > w->w1)
            w->w1 = pcs[i].b;
        if (loc_of(w, pcs[i].m) < 0) {
            if (w->n_loc == sizeof w->loc / sizeof w->loc[0])
                return gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, "", 0, 0, -1,
                                      "more than %zu markers missing together at frame %zu",
                                      w->n_loc, pcs[i].a);
            w->loc[w->n_loc++] = pcs[i].m;
        }
    }
    w->n_unk_mk = w->n_loc;
    if (c->method == GELOS_FILL_AUTO)
        for (i = 0; i < w->n_unk_mk; i++) {
            long sl = m->slot[w->loc[i]];
            size_t nn = c->o->rigid_neighbours < m->n_nb ? c->o->rigid_neighbours : m->n_nb;
            for (q = 0; q < nn; q++) {
                size_t mk = m->mod[m->nb[(size_t)sl * m->n_nb + q]];
                if (loc_of(w, mk) < 0 && w->n_loc < sizeof w->loc / sizeof w->loc[0])
                    w->loc[w->n_loc++] = mk;
            }
        }
    w->f0 = w->w0 >= FILL_CONTEXT ? w->w0 - FILL_CONTEXT : 0;
    w->f1 = w->w1 + FILL_CONTEXT <= c->t->n_frames ? w->w1 + FILL_CONTEXT : c->t->n_frames;
    return GELOS_OK;
}

/* wd's arrays for the window, with the observed samples (CS_FIXED, into
 * x) and the pieces' samples (CS_UNKNOWN). */
static gelos_status window_samples(const fill_ctx *c, const window *w, const piece *pcs,
                                   size_t n_pcs, window_data *wd, gelos_diag *d)
{
    const gelos_take *t = c->t;
    size_t f, i, T = w->f1 - w->f0, L = w->n_loc;
    memset(wd, 0, sizeof *wd);
    wd->T = T;
    wd->L = L;
    wd->x = gelos_calloc(T * L * 3, sizeof *wd->x);
    wd->target = gelos_calloc(T * L * 3, sizeof *wd->target);
    wd->donor = gelos_calloc(T * L * 3, sizeof *wd->donor);
    wd->tw = gelos_calloc(T * L, sizeof *wd->tw);
    wd->state = gelos_calloc(T * L, sizeof *wd->state);
    if (!wd->x || !wd->target || !wd->tw || !wd->state || !wd->donor)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory for a gap window");
    for (f = 0; f < T; f++)
        for (i = 0; i < L; i++) {
            size_t mk = w->loc[i];
            if (t->mask[cl_idx(t, w->f0 + f, mk)]) {
                wd->state[f * L + i] = CS_FIXED;
                memcpy(wd->x + (f * L + i) * 3, gelos_take_xyz(t, w->f0 + f, mk),
                       3 * sizeof *wd->x);
            }
        }
    for (i = 0; i < n_pcs; i++)
        for (f = pcs[i].a; f < pcs[i].b; f++)
            wd->state[(f - w->f0) * L + (size_t)loc_of(w, pcs[i].m)] = CS_UNKNOWN;
    return GELOS_OK;
}

/* The model's estimate (target) and its weight (tw) of every unknown
 * sample, given the markers visible in its frame. Frames in a row with the
 * same visible set (a gap's) share the weights, the factor of the
 * posterior and the variances, each computed once and only for the slots
 * with unknowns. */
static void window_model_targets(fill_ctx *c, const window *w, window_data *wd)
{
    const gelos_face_model *m = c->m;
    size_t f, i, s, L = wd->L;
    int have = 0, rc = 0;
    for (f = w->w0; f < w->w1; f++) {
        int any = 0, same;
        for (i = 0; i < w->n_unk_mk; i++)
            any |= wd->state[(f - w->f0) * L + i] == CS_UNKNOWN;
        if (!any)
            continue;
        frame_vis(c, f, NULL, c->vis, c->xm);
        same = have && memcmp(c->vis, c->vis_prev, m->n_mod) == 0;
        if (!same) {
            for (s = 0; s < m->n_mod; s++)
                c->miss[s] = !c->vis[s];
            cl_model_weights(m, c->miss, FILL_W_FLOOR, c->wv);
            memcpy(c->vis_prev, c->vis, m->n_mod);
            memset(c->var_ok, 0, m->n_mod);
            have = 1;
        }
        if (!same || !rc)
            rc = cl_model_posterior_r(m, c->xm, c->vis, c->wv, same, c->rec, c->work);
        if (rc) {
            /* nothing visible: the mean face (cannot happen after the
             * face-lost cut, kept for safety) */
            memcpy(c->rec, m->mean, m->dim * sizeof *c->rec);
            for (s = 0; s < m->n_mod; s++)
                c->var[s] = 1e6;
            memset(c->var_ok, 1, m->n_mod);
        }
        for (i = 0; i < w->n_unk_mk; i++) {
            size_t sl;
            if (wd->state[(f - w->f0) * L + i] != CS_UNKNOWN)
                continue;
            sl = (size_t)m->slot[w->loc[i]];
            if (!c->var_ok[sl]) {
                c->var[sl] = cl_model_slot_var(m, sl, c->work);
                c->var_ok[sl] = 1;
            }
            memcpy(wd->target + ((f - w->f0) * L + i) * 3, c->rec + sl * 3, 3 * sizeof *wd->target);
            wd->tw[(f - w->f0) * L + i] = c->o->w_model / sqrt(c->var[sl]);
        }
    }
}

/* The donor search markers: up to donor_markers (at most 32) model slots
 * visible throughout [w0, w1), nearest (by mean position) to a marker with
 * unknowns, in slot order. Returns their count. */
static size_t donor_search_markers(const fill_ctx *c, const window *w, size_t search[32])
{
    const gelos_take *t = c->t;
    const gelos_face_model *m = c->m;
    size_t cand[1024], n_cand = 0, n_search = 0, s, f, i, k, q;
    size_t lim = c->o->donor_markers ? c->o->donor_markers : 10;
    double dist_c[1024];
    for (s = 0; s < m->n_mod && n_cand < 1024; s++) {
        size_t mk = m->mod[s];
        int ok = 1;
        double best = HUGE_VAL;
        for (f = w->w0; f < w->w1 && ok; f++)
            ok = t->mask[cl_idx(t, f, mk)] != 0;
        if (!ok)
            continue;
        for (i = 0; i < w->n_unk_mk; i++) {
            size_t su = (size_t)m->slot[w->loc[i]];
            double dd = 0;
            for (k = 0; k < 3; k++) {
                double e = m->mean[s * 3 + k] - m->mean[su * 3 + k];
                dd += e * e;
            }
            if (dd < best)
                best = dd;
        }
        cand[n_cand] = s;
        dist_c[n_cand++] = best;
    }
    if (lim > 32)
        lim = 32;
    while (n_search < lim && n_search < n_cand) {
        size_t bi = 0;
        for (i = 1; i < n_cand; i++)
            if (dist_c[i] < dist_c[bi])
                bi = i;
        search[n_search++] = cand[bi];
        dist_c[bi] = HUGE_VAL;
    }
    /* sorted so the cache key does not depend on distances */
    for (i = 1; i < n_search; i++)
        for (q = i; q > 0 && search[q - 1] > search[q]; q--) {
            size_t tmp = search[q];
            search[q] = search[q - 1];
            search[q - 1] = tmp;
        }
    return n_search;
}

/* donor[f][i] for the window's frames whose search markers are all seen:
 * the inverse-distance mean of the nk nearest pool frames' marker i, the
 * neighbours found for the search markers' positions (rows r of idx and
 * dist2 are frames qf0 + r). */
static void donor_average(const fill_ctx *c, const window *w, const size_t *search, size_t n_search,
                          size_t qf0, size_t qf1, size_t nk, const int *idx, const float *dist2,
                          window_data *wd)
{
    const gelos_take *t = c->t;
    const gelos_face_model *m = c->m;
    size_t f, q, i, k, L = wd->L;
    for (f = qf0; f < qf1; f++) {
        size_t r = f - qf0;
        double wsum = 0;
        int row_ok = 1;
        for (q = 0; q < n_search; q++)
            if (!t->mask[cl_idx(t, f, m->mod[search[q]])])
                row_ok = 0;
        if (!row_ok || f < w->f0 || f >= w->f1)
            continue;
        for (i = 0; i < w->n_unk_mk; i++) {
            size_t sl = (size_t)m->slot[w->loc[i]];
            double acc[3] = {0, 0, 0};
            double *dv = wd->donor + ((f - w->f0) * L + i) * 3;
            wsum = 0;
            for (q = 0; q < nk; q++) {
                int id = idx[r * nk + q];
                double wt;
                if (id < 0 || (size_t)id >= m->n_pool)
                    continue;
                wt = 1.0 / (sqrt((double)dist2[r * nk + q]) + 1e-3);
                for (k = 0; k < 3; k++)
                    acc[k] += wt * (double)m->pool[(size_t)id * m->dim + sl * 3 + k];
                wsum += wt;
            }
            for (k = 0; k < 3; k++)
                dv[k] = wsum > 0 ? acc[k] / wsum : NAN;
        }
    }
}

/* The donor estimate (wd->donor, wd->have_donor): the pool frames nearest
 * to the search markers' positions in the frames [w0 - 1, w1 + 1). */
static gelos_status window_donors(fill_ctx *c, const window *w, window_data *wd, gelos_diag *d)
{
    const gelos_take *t = c->t;
    const gelos_face_model *m = c->m;
    size_t search[32], n_search, nk = c->o->donor_k ? c->o->donor_k : 6, f, q, k, nq;
    size_t qf0 = w->w0 > 0 ? w->w0 - 1 : 0, qf1 = w->w1 < t->n_frames ? w->w1 + 1 : w->w1;
    float *qry = NULL, *dist2 = NULL;
    int *idx = NULL;
    gelos_status st = GELOS_OK;
    n_search = donor_search_markers(c, w, search);
    if (n_search == 0 || m->n_pool < nk)
        return GELOS_OK;
    nq = qf1 - qf0;
    qry = gelos_mallocarray(nq, 3 * n_search * sizeof *qry);
    idx = gelos_mallocarray(nq, nk * sizeof *idx);
    dist2 = gelos_mallocarray(nq, nk * sizeof *dist2);
    if (!qry || !idx || !dist2) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto done;
    }
    for (f = qf0; f < qf1; f++)
        for (q = 0; q < n_search; q++) {
            size_t mk = m->mod[search[q]];
            /* a border frame may lack a search marker: its row is searched
             * with the first gap frame's values and its result ignored in
             * donor_average */
            const double *p = gelos_take_xyz(t, t->mask[cl_idx(t, f, mk)] ? f : w->w0, mk);
            for (k = 0; k < 3; k++)
                qry[((f - qf0) * n_search + q) * 3 + k] = (float)p[k];
        }
    st = cl_donor_knn(c->cache, m, search, n_search, qry, nq, nk, idx, dist2, d);
    if (st)
        goto done;
    wd->have_donor = 1;
    donor_average(c, w, search, n_search, qf0, qf1, nk, idx, dist2, wd);
done:
    gelos_free(qry);
    gelos_free(idx);
    gelos_free(dist2);
    return st;
}

/* The donor's error at the observed sample next to piece p on side dir
 * (-1 left, +1 right) into e[3]; 0 when there is none. */
static int donor_border_error(const fill_ctx *c, const window *w, const window_data *wd,
                              const piece *p, size_t li, int dir, double e[3])
{
    const gelos_take *t = c->t;
    size_t g, k;
    const double *dv;
    if (!wd->have_donor)
        return 0;
    if (dir < 0) {
        if (!p->left || !(p->a - 1 >= w->f0))
            return 0;
        g = p->a - 1;
    } else {
        if (!p->right || !(p->b < w->f1))
            return 0;
        g = p->b;
    }
    dv = wd->donor + ((g - w->f0) * wd->L + li) * 3;
    if (!(dv[0] == dv[0]))
        return 0;
    for (k = 0; k < 3; k++)
        e[k] = gelos_take_xyz(t, g, p->m)[k] - dv[k];
    return 1;
}

/* Each piece's model estimate and donor fill shifted by their errors at
 * the observed samples on either side, fading in from the borders
 * (correction_weights). */
static void window_border_corrections(fill_ctx *c, const window *w, const piece *pcs, size_t n_pcs,
                                      window_data *wd)
{
    const gelos_take *t = c->t;
    const gelos_face_model *m = c->m;
    size_t i, f, k, L = wd->L;
    for (i = 0; i < n_pcs; i++) {
        const piece *p = &pcs[i];
        size_t li = (size_t)loc_of(w, p->m), sl = (size_t)m->slot[p->m];
        double el[3] = {0, 0, 0}, er[3] = {0, 0, 0}, dl[3] = {0, 0, 0}, dr[3] = {0, 0, 0};
        int hl = p->left && border_error(c, sl, p->a, -1, el);
        int hr = p->right && border_error(c, sl, p->b - 1, +1, er);
        int dhl = donor_border_error(c, w, wd, p, li, -1, dl);
        int dhr = donor_border_error(c, w, wd, p, li, +1, dr);
        for (f = p->a; f < p->b; f++) {
            double wl, wr;
            double *tg = wd->target + ((f - w->f0) * L + li) * 3;
            double *dv = wd->donor + ((f - w->f0) * L + li) * 3;
            correction_weights(p, f, t->rate, hl, hr, &wl, &wr);
            for (k = 0; k < 3; k++)
                tg[k] += wl * (hl ? el[k] : 0) + wr * (hr ? er[k] : 0);
            if (wd->have_donor && dv[0] == dv[0]) {
                correction_weights(p, f, t->rate, dhl, dhr, &wl, &wr);
                for (k = 0; k < 3; k++)
                    dv[k] += wl * dl[k] + wr * dr[k];
            }
        }
    }
}

/* Start values of the unknowns in x: the donor fill where the method uses
 * it and has it, the corrected model estimate otherwise. */
static void window_start_values(const fill_ctx *c, const window *w, window_data *wd)
{
    size_t f, i, L = wd->L;
    int use_donor =
        c->method == GELOS_FILL_DONOR || (c->method == GELOS_FILL_AUTO && wd->have_donor);
    for (f = w->w0; f < w->w1; f++)
        for (i = 0; i < w->n_unk_mk; i++) {
            size_t j = (f - w->f0) * L + i;
            const double *from;
            if (wd->state[j] != CS_UNKNOWN)
                continue;
            from = use_donor && wd->have_donor && wd->donor[j * 3] == wd->donor[j * 3]
                       ? wd->donor + j * 3
                       : wd->target + j * 3;
            memcpy(wd->x + j * 3, from, 3 * sizeof *wd->x);
        }
}

/* The rigid-distance pairs between a marker with unknowns and its
 * neighbours in the window, into *pairs (the caller frees it). */
static gelos_status window_pairs(const fill_ctx *c, const window *w, cs_pair **pairs,
                                 size_t *n_pairs)
{
    const gelos_face_model *m = c->m;
    const gelos_clean_opts *o = c->o;
    size_t i, q, n = 0;
    cs_pair *v;
    *pairs = NULL;
    *n_pairs = 0;
    if (!(m->n_nb > 0 && o->w_rigid > 0))
        return GELOS_OK;
    v = gelos_calloc(w->n_unk_mk * CL_MAX_NEIGHBOURS + 1, sizeof *v);
    if (!v)
        return GELOS_ERR_NOMEM;
    for (i = 0; i < w->n_unk_mk; i++) {
        size_t sl = (size_t)m->slot[w->loc[i]];
        size_t nn = o->rigid_neighbours < m->n_nb ? o->rigid_neighbours : m->n_nb;
        for (q = 0; q < nn; q++) {
            long lb = loc_of(w, m->mod[m->nb[sl * m->n_nb + q]]);
            if (lb < 0)
                continue;
            v[n].a = i;
            v[n].b = (size_t)lb;
            v[n].lo = m->nb_lo[sl * m->n_nb + q];
            v[n].hi = m->nb_hi[sl * m->n_nb + q];
            v[n].weight = o->w_rigid / sqrt(m->sigma2);
            n++;
        }
    }
    *pairs = v;
    *n_pairs = n;
    return GELOS_OK;
}

/* GELOS_FILL_AUTO: the robust least-squares solve (Ceres) of the window
 * from the start values, against the targets, smoothness and rigid pairs. */
static gelos_status window_solve(const fill_ctx *c, const window *w, window_data *wd,
                                 gelos_fill_stats *stats, gelos_diag *d)
{
    const gelos_face_model *m = c->m;
    const gelos_clean_opts *o = c->o;
    clock_t c0 = clock();
    cs_window cw;
    cs_pair *pairs = NULL;
    size_t n_pairs = 0;
    char err[512];
    gelos_status st = window_pairs(c, w, &pairs, &n_pairs);
    if (st)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    memset(&cw, 0, sizeof cw);
    cw.n_frames = wd->T;
    cw.n_markers = wd->L;
    cw.x = wd->x;
    cw.state = wd->state;
    cw.target = wd->target;
    cw.target_w = wd->tw;
    cw.huber = o->huber;
    cw.w_d2 = 0.25 * o->w_smooth / m->d2_rms;
    cw.w_d3 = o->w_smooth / m->d3_rms;
    cw.n_pairs = n_pairs;
    cw.pairs = pairs;
    cw.max_iterations = o->max_iterations;
    st = cs_solve_window(&cw, err, sizeof err);
    gelos_free(pairs);
    if (st)
        return gelos_diag_set(d, st, "", 0, 0, -1, "gap window at frames %zu-%zu: %s", w->w0,
                              w->w1 - 1, err);
    if (stats)
        stats->solve_seconds += (double)(clock() - c0) / CLOCKS_PER_SEC;
    return GELOS_OK;
}

/* The unknowns of x written into the take (flagged filled); a non-finite
 * one is an error and stops the writing there. */
static gelos_status window_write(fill_ctx *c, const window *w, const window_data *wd,
                                 gelos_fill_stats *stats, gelos_diag *d)
{
    size_t f, i, L = wd->L;
    const double *x = wd->x;
    for (f = w->w0; f < w->w1; f++)
        for (i = 0; i < w->n_unk_mk; i++) {
            size_t j = (f - w->f0) * L + i;
            if (wd->state[j] != CS_UNKNOWN)
                continue;
            if (!(isfinite(x[j * 3]) && isfinite(x[j * 3 + 1]) && isfinite(x[j * 3 + 2])))
                return gelos_diag_set(d, GELOS_ERR_NUMERIC, "", 0, 0, -1,
                                      "non-finite fill at frame %zu, marker %zu", f, w->loc[i]);
            write_sample(c->t, f, w->loc[i], x + j * 3);
            if (stats) {
                stats->n_filled++;
                stats->n_filled_solve++;
            }
        }
    if (stats)
        stats->n_windows++;
    return GELOS_OK;
}

/* One window of pieces filled: its extent and samples, the model's
 * estimate, the donor frames' (unless GELOS_FILL_MODEL), both corrected at
 * the borders, start values, the solve (GELOS_FILL_AUTO), the result
 * written. */
static gelos_status solve_window(fill_ctx *c, const piece *pcs, size_t n_pcs,
                                 gelos_fill_stats *stats, gelos_diag *d)
{
    window w;
    window_data wd;
    gelos_status st;
    memset(&wd, 0, sizeof wd);
    if ((st = window_extent(c, pcs, n_pcs, &w, d)))
        return st;
    if ((st = window_samples(c, &w, pcs, n_pcs, &wd, d)))
        goto done;
    window_model_targets(c, &w, &wd);
    if (c->method != GELOS_FILL_MODEL && (st = window_donors(c, &w, &wd, d)))
        goto done;
    window_border_corrections(c, &w, pcs, n_pcs, &wd);
    window_start_values(c, &w, &wd);
    if (c->method == GELOS_FILL_AUTO && (st = window_solve(c, &w, &wd, stats, d)))
        goto done;
    st = window_write(c, &w, &wd, stats, d);
done:
    window_data_free(&wd);
    return st;
}

static int cmp_piece_start(const void *a, const void *b)
{
    const piece *x = a, *y = b;
    if (x->a != y->a)
        return x->a < y->a ? -1 : 1;
    if (x->m != y->m)
        return x->m < y->m ? -1 : 1;
    return 0;
}

/* Complete frames wanted of a marker subset before falling back: enough for
 * a covariance of a few dimensions, and no more than a quarter of the take. */
#define FALLBACK_FRAMES_MAX 100

/* The names of the first four markers with so[m] set, quoted, into
 * names[size] (", ..." after them); returns how many are set. */
static size_t spline_only_names(const gelos_take *t, const uint8_t *so, char *names, size_t size)
{
    size_t m, n_out = 0;
    names[0] = '\0';
    for (m = 0; m < t->n_markers; m++)
        if (so[m]) {
            size_t len = strlen(names);
            if (n_out < 4 && len + 40 < size)
                gelos_snprintf_c(names + len, size - len, "%s\"%.32s\"", n_out ? ", " : "",
                                 t->marker_names && t->marker_names[m] ? t->marker_names[m] : "?");
            else if (n_out == 4 && len + 6 < size)
                gelos_snprintf_c(names + len, size - len, ", ...");
            n_out++;
        }
    return n_out;
}

/* The model of `t`'s own complete frames. When too few frames have every
 * candidate marker (a marker lost for half the take, another for the other
 * half), markers are kept from the most present down, each only if the
 * frames complete with it stay at least max(2, min(100, frames / 4)); the
 * markers so left out get *spline_only[m] = 1 (their gaps are filled by the
 * spline through the samples around them) and a warning names them. With
 * no subset learnable, every marker is spline only and *out stays NULL. */
static gelos_status learn_or_fall_back(const gelos_take *t, const gelos_clean_opts *o,
                                       gelos_face_model **out, uint8_t **spline_only, gelos_diag *d)
{
    const gelos_take *one = t;
    gelos_diag ld;
    size_t M = t->n_markers, F = t->n_frames, m, f, k, n_out = 0, n_complete, want, n_all = 0;
    size_t *present = NULL, *order = NULL;
    uint8_t *use = NULL, *complete = NULL, *so = NULL;
    gelos_status st;
    char names[200];

    *out = NULL;
    *spline_only = NULL;
    gelos_diag_init(&ld);
    st = gelos_face_model_learn(&one, 1, o, out, &ld);
    if (st != GELOS_ERR_NUMERIC) {
        if (st)
            gelos_diag_set(d, st, ld.path, ld.line, ld.column, ld.offset, "%s", ld.message);
        return st;
    }
    present = gelos_calloc(M + 1, sizeof *present);
    order = gelos_calloc(M + 1, sizeof *order);
    use = gelos_calloc(M + 1, 1);
    so = gelos_calloc(M + 1, 1);
    complete = gelos_mallocarray(F + 1, 1);
    if (!present || !order || !use || !so || !complete) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto done;
    }
    for (f = 0; f < F; f++)
        for (m = 0; m < M; m++)
            present[m] += t->mask[cl_idx(t, f, m)] != 0;
    /* most present first (insertion sort: marker counts are small) */
    for (m = 0; m < M; m++) {
        k = m;
        while (k > 0 && present[order[k - 1]] < present[m]) {
            order[k] = order[k - 1];
            k--;
        }
        order[k] = m;
    }
    want = F / 4 < FALLBACK_FRAMES_MAX ? F / 4 : FALLBACK_FRAMES_MAX;
    if (want < 2)
        want = 2;
    for (f = 0; f < F; f++) {
        int all = 1;
        for (m = 0; m < M && all; m++)
            if (present[m] && (double)present[m] >= o->model_min_present * (double)F)
                all = t->mask[cl_idx(t, f, m)] != 0;
        n_all += (size_t)all;
    }
    memset(complete, 1, F);
    n_complete = F;
    for (k = 0; k < M; k++) {
        size_t mk = order[k], n_with = 0;
        if (!present[mk] || (double)present[mk] < o->model_min_present * (double)F)
            continue; /* not modelled anyway: the policy's short splines apply */
        for (f = 0; f < F; f++)
            n_with += complete[f] && t->mask[cl_idx(t, f, mk)];
        if (n_with >= want) {
            use[mk] = 1;
            for (f = 0; f < F; f++)
                complete[f] = complete[f] && t->mask[cl_idx(t, f, mk)];
            n_complete = n_with;
        } else {
            so[mk] = 1;
        }
    }
    n_out = spline_only_names(t, so, names, sizeof names);
    gelos_diag_init(&ld);
    st = n_complete >= 2 ? cl_model_learn_use(&one, 1, o, use, out, &ld) : GELOS_ERR_NUMERIC;
    if (st == GELOS_ERR_NUMERIC) {
        /* nothing learnable: every marker by spline */
        for (m = 0; m < M; m++)
            so[m] = present[m] > 0;
        gelos_diag_warn(d,
                        "%s: too few frames with markers present for the marker model; "
                        "every marker's gaps filled by spline instead",
                        t->name ? t->name : "take");
        st = GELOS_OK;
    } else if (st) {
        gelos_diag_set(d, st, ld.path, ld.line, ld.column, ld.offset, "%s", ld.message);
        goto done;
    } else {
        gelos_diag_warn(d,
                        "%s: %zu frames with every marker, too few for the marker model; "
                        "%zu marker%s (%s) filled by spline instead, the rest modelled "
                        "from %zu frames",
                        t->name ? t->name : "take", n_all, n_out, n_out == 1 ? "" : "s", names,
                        n_complete);
    }
    *spline_only = so;
    so = NULL;
done:
    gelos_free(present);
    gelos_free(order);
    gelos_free(use);
    gelos_free(so);
    gelos_free(complete);
    return st;
}

/* ---- the whole take, stage by stage --------------------------------------------- */

/* lost[f] = 1 for the frames where no marker (no modelled one, with a
 * model) is seen: the face is lost there and nothing is filled. */
static void fill_lost_frames(const gelos_take *t, const gelos_face_model *model, uint8_t *lost)
{
    size_t f, s;
    for (f = 0; f < t->n_frames; f++) {
        int any = 0;
        if (model) {
            for (s = 0; s < model->n_mod && !any; s++)
                any = t->mask[cl_idx(t, f, model->mod[s])] != 0;
        } else {
            for (s = 0; s < t->n_markers && !any; s++)
                any = t->mask[cl_idx(t, f, s)] != 0;
        }
        lost[f] = !any;
    }
}

/* How to fill a piece [a, b) of a gap of g_len samples: left/right say
 * whether the samples next to it were seen. */
static int piece_kind(const gelos_clean_opts *o, gelos_fill_method method, size_t g_len,
                      size_t max_gap, size_t a, size_t b, int left, int right, int modelled,
                      int spline_only)
{
    if (g_len > max_gap)
        return P_LEAVE_LONG;
    if (!left && !right)
        return P_LEAVE_OTHER;
    if (method == GELOS_FILL_LINEAR)
        return left && right ? P_LINEAR : P_HOLD;
    if (method == GELOS_FILL_CUBIC)
        return left && right ? P_SPLINE : P_HOLD;
    if (method == GELOS_FILL_AUTO && b - a <= o->short_gap && left && right)
        return P_SPLINE;
    if (modelled)
        return P_SOLVE;
    if (spline_only && left && right)
        return P_SPLINE;
    return P_LEAVE_OTHER;
}

/* The gaps cut into pieces at the face-lost frames (those samples flagged
 * for review and counted), each piece classified into pl. */
static gelos_status fill_classify(gelos_take *t, const gelos_clean_opts *o,
                                  gelos_fill_method method, const gelos_face_model *model,
                                  const gelos_gap *gaps, size_t n_gaps, const uint8_t *lost,
                                  const uint8_t *mask0, const uint8_t *spline_only, size_t max_gap,
                                  piece_list *pl, gelos_fill_stats *stats)
{
    size_t i;
    for (i = 0; i < n_gaps; i++) {
        const gelos_gap *g = &gaps[i];
        int modelled = model && model->slot[g->marker] >= 0;
        int so = spline_only && spline_only[g->marker];
        size_t a = g->first, end = g->first + g->len;
        while (a < end) {
            size_t b;
            int left, right;
            if (lost[a]) {
                stats->n_left_face_lost++;
                t->flags[cl_idx(t, a, g->marker)] |= GELOS_SAMPLE_REVIEW;
                a++;
                continue;
            }
            for (b = a; b < end && !lost[b]; b++)
                ;
            left = a > 0 && mask0[cl_idx(t, a - 1, g->marker)];
            right = b < t->n_frames && mask0[cl_idx(t, b, g->marker)];
            if (push_piece(pl, g->marker, a, b, left, right,
                           piece_kind(o, method, g->len, max_gap, a, b, left, right, modelled, so)))
                return GELOS_ERR_NOMEM;
            a = b;
        }
    }
    return GELOS_OK;
}

static int is_interpolated(const piece *p)
{
    return p->kind == P_SPLINE || p->kind == P_LINEAR || p->kind == P_HOLD;
}

/* The spline, linear and hold pieces, all computed from the incoming
 * samples (mask0) before any is written. */
static gelos_status fill_interpolated(gelos_take *t, const gelos_clean_opts *o,
                                      gelos_fill_method method, const piece_list *pl,
                                      const uint8_t *mask0, gelos_fill_stats *stats, gelos_diag *d)
{
    size_t total = 0, off = 0, i, f;
    double *buf;
    for (i = 0; i < pl->n; i++)
        if (is_interpolated(&pl->v[i]))
            total += pl->v[i].b - pl->v[i].a;
    if (!total)
        return GELOS_OK;
    buf = gelos_mallocarray(total, 3 * sizeof *buf);
    if (!buf)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory filling gaps");
    for (i = 0; i < pl->n; i++) {
        const piece *p = &pl->v[i];
        if (!is_interpolated(p))
            continue;
        if (interp_piece(t, mask0, p, p->kind, o->spline_context, buf + off * 3)) {
            gelos_free(buf);
            return gelos_diag_set(d, GELOS_ERR_NUMERIC, "", 0, 0, -1,
                                  "spline failed for marker %zu at frame %zu", p->m, p->a);
        }
        off += p->b - p->a;
    }
    off = 0;
    for (i = 0; i < pl->n; i++) {
        const piece *p = &pl->v[i];
        if (!is_interpolated(p))
            continue;
        for (f = p->a; f < p->b; f++, off++) {
            write_sample(t, f, p->m, buf + off * 3);
            stats->n_filled++;
            if (method == GELOS_FILL_AUTO)
                stats->n_filled_spline++;
            else
                stats->n_filled_solve++;
        }
    }
    gelos_free(buf);
    return GELOS_OK;
}

/* The solve context's scratch arrays for `model`. */
static gelos_status fill_ctx_open(fill_ctx *c, gelos_take *t, const gelos_clean_opts *o,
                                  gelos_fill_method method, const gelos_face_model *model,
                                  cl_donor_cache *cache)
{
    c->t = t;
    c->o = o;
    c->m = model;
    c->cache = cache;
    c->method = method;
    c->work = gelos_mallocarray(model->rank * model->rank + 5 * model->rank + model->dim + 4,
                                sizeof *c->work);
    c->xm = gelos_mallocarray(model->dim, sizeof *c->xm);
    c->rec = gelos_mallocarray(model->dim, sizeof *c->rec);
    c->var = gelos_mallocarray(model->n_mod, sizeof *c->var);
    c->vis = gelos_mallocarray(model->n_mod, 3);
    c->vis_prev = c->vis ? c->vis + model->n_mod : NULL;
    c->var_ok = c->vis ? c->vis + 2 * model->n_mod : NULL;
    c->miss = gelos_mallocarray(model->n_mod, 1);
    c->wv = gelos_mallocarray(model->n_mod, sizeof *c->wv);
    if (!c->work || !c->xm || !c->rec || !c->var || !c->vis || !c->miss || !c->wv)
        return GELOS_ERR_NOMEM;
    return GELOS_OK;
}

static void fill_ctx_close(fill_ctx *c)
{
    gelos_free(c->work);
    gelos_free(c->xm);
    gelos_free(c->rec);
    gelos_free(c->var);
    gelos_free(c->vis);
    gelos_free(c->miss);
    gelos_free(c->wv);
}

/* The solve pieces, compacted to the front of pl and sorted by start,
 * filled a window of overlapping pieces at a time. With no cache given,
 * one is made for the take (*own_cache, freed by the caller). */
static gelos_status fill_windows(gelos_take *t, const gelos_clean_opts *o, gelos_fill_method method,
                                 const gelos_face_model *model, cl_donor_cache *cache,
                                 cl_donor_cache **own_cache, piece_list *pl, fill_ctx *c,
                                 gelos_fill_stats *stats, gelos_diag *d)
{
    piece *sv = pl->v;
    size_t n_sv = 0, i, j;
    gelos_status st;
    for (i = 0; i < pl->n; i++)
        if (pl->v[i].kind == P_SOLVE)
            pl->v[n_sv++] = pl->v[i];
    /* the leave kinds are counted before the list is compacted */
    gelos_sort(sv, n_sv, sizeof *sv, cmp_piece_start);
    if (!n_sv)
        return GELOS_OK;
    if (!cache) {
        if (cl_donor_cache_new(own_cache) != GELOS_OK)
            return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory filling gaps");
        cache = *own_cache;
    }
    if (fill_ctx_open(c, t, o, method, model, cache))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory filling gaps");
    for (i = 0; i < n_sv; i = j) {
        size_t end = sv[i].b;
        for (j = i + 1; j < n_sv && sv[j].a < end; j++)
            if (sv[j].b > end)
                end = sv[j].b;
        if ((st = solve_window(c, sv + i, j - i, stats, d)))
            return st;
    }
    return GELOS_OK;
}

/* What is left missing: flagged for review and counted as too long or
 * other (the face-lost samples were counted by fill_classify). */
static void fill_count_left(gelos_take *t, const gelos_gap *gaps, size_t n_gaps,
                            const uint8_t *lost, size_t max_gap, gelos_fill_stats *stats)
{
    size_t i, f;
    for (i = 0; i < n_gaps; i++) {
        const gelos_gap *g = &gaps[i];
        for (f = g->first; f < g->first + g->len; f++) {
            size_t ix = cl_idx(t, f, g->marker);
            if (t->mask[ix])
                continue;
            t->flags[ix] |= GELOS_SAMPLE_REVIEW;
            if (lost[f])
                continue;
            if (g->len > max_gap)
                stats->n_left_long++;
            else
                stats->n_left_other++;
        }
    }
    stats->n_left = stats->n_missing - stats->n_filled;
}

gelos_status cl_fill(gelos_take *t, const gelos_clean_opts *o, gelos_fill_method method,
                     const gelos_face_model *model, cl_donor_cache *cache, gelos_fill_stats *stats,
                     gelos_diag *d)
{
    gelos_clean_opts def;
    gelos_fill_stats local;
    gelos_face_model *own = NULL;
    cl_donor_cache *own_cache = NULL;
    gelos_gap *gaps = NULL;
    size_t n_gaps = 0, i, max_gap;
    uint8_t *lost = NULL, *mask0 = NULL, *spline_only = NULL;
    piece_list pl = {0, 0, NULL};
    fill_ctx c;
    gelos_status st;

    memset(&c, 0, sizeof c);
    if (!o) {
        gelos_clean_opts_default(&def);
        o = &def;
    }
    if (!stats)
        stats = &local;
    memset(stats, 0, sizeof *stats);
    if ((st = check_take(t, d)) != GELOS_OK)
        return st;
    if (!(t->rate > 0))
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "the take has no frame rate");
    if ((st = gelos_gaps_find(t, &gaps, &n_gaps, d)) != GELOS_OK)
        return st;
    stats->n_gaps = n_gaps;
    for (i = 0; i < n_gaps; i++) {
        stats->n_missing += gaps[i].len;
        stats->hist[gelos_gap_bin(gaps[i].len)]++;
    }
    if (n_gaps == 0)
        goto done;

    if ((method == GELOS_FILL_AUTO || method == GELOS_FILL_DONOR || method == GELOS_FILL_MODEL) &&
        !model) {
        if ((st = learn_or_fall_back(t, o, &own, &spline_only, d)) != GELOS_OK)
            goto done;
        model = own;
    }
    if (model && model->n_markers != t->n_markers) {
        st = gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                            "the marker model has %zu markers, the take %zu", model->n_markers,
                            t->n_markers);
        goto done;
    }
    /* rounded: a rate read back from a float is not exactly 100 */
    max_gap = (size_t)floor(o->max_gap_s * t->rate + 0.5);
    lost = gelos_calloc(t->n_frames, 1);
    mask0 = gelos_mallocarray(t->n_frames * t->n_markers, 1);
    if (!lost || !mask0)
        goto nomem;
    memcpy(mask0, t->mask, t->n_frames * t->n_markers);
    fill_lost_frames(t, model, lost);
    if (fill_classify(t, o, method, model, gaps, n_gaps, lost, mask0, spline_only, max_gap, &pl,
                      stats))
        goto nomem;
    if ((st = fill_interpolated(t, o, method, &pl, mask0, stats, d)) ||
        (st = fill_windows(t, o, method, model, cache, &own_cache, &pl, &c, stats, d)))
        goto done;
    fill_count_left(t, gaps, n_gaps, lost, max_gap, stats);
    goto done;
nomem:
    st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory filling gaps");
done:
    fill_ctx_close(&c);
    gelos_free(pl.v);
    gelos_free(lost);
    gelos_free(mask0);
    gelos_free(spline_only);
    gelos_free(gaps);
    gelos_face_model_free(own);
    cl_donor_cache_free(own_cache);
    return st;
}

gelos_status gelos_fill_take(gelos_take *t, const gelos_clean_opts *o, gelos_fill_method method,
                             const gelos_face_model *model, gelos_fill_stats *stats, gelos_diag *d)
{
    return cl_fill(t, o, method, model, NULL, stats, d);
}
