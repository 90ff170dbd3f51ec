/* Spikes and marker swaps.
 *
 * Spikes. A spike is a run of 1..L samples of one marker displaced from
 * where the motion around it puts them. For a candidate run [t0, t0+len),
 * a cubic is fitted (least squares, per axis) to up to 4 samples on each
 * side and the run's samples are compared with it; the run's deviation is
 * the smallest of its samples' (every sample of a spike is off, so a run
 * longer than the spike is not). Of the lengths 1..L at one start, the one
 * with the largest deviation is the candidate: shorter runs have a spiked
 * sample in their context, longer ones a clean sample inside. The threshold
 * is max(spike_sigma * robust scale, spike_min_mm), the scale being 1.4826
 * times the median deviation of single samples of that marker (noise and
 * the unpredictability of its motion). Only starts next to a large 2nd
 * difference are examined, which keeps the search linear.
 *
 * Swaps. Two neighbouring markers that trade labels jump, at the first
 * frame of the swap, each to where the other was heading: assigned against
 * their constant-velocity predictions from the frames before, the exchanged
 * labelling costs far less than the given one (an "event": exchanged cost
 * below a fifth of the given one, which is at least 2 swap_min_mm^2). The
 * last swapped frame is the same event seen from the frames after it. A
 * run between the two, at least swap_min_len frames and at most 2 s long,
 * that the face model also finds more likely exchanged, is exchanged back
 * and flagged SWAP.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "clean_internal.h"

#define SPIKE_SIDE 4
#define SWAP_NEAR 6

void gelos_artefact_list_free(gelos_artefact_list *l)
{
    if (!l)
        return;
    gelos_free(l->v);
    memset(l, 0, sizeof *l);
}

gelos_status cl_artefact_push(gelos_artefact_list *l, size_t m1, size_t m2, size_t first,
                              size_t len, double mag)
{
    if (l->n == l->cap) {
        gelos_artefact_hit *nv = gelos_grow(l->v, &l->cap, l->cap + 1, sizeof *nv, 16);
        if (!nv)
            return GELOS_ERR_NOMEM;
        l->v = nv;
    }
    l->v[l->n].marker = m1;
    l->v[l->n].marker2 = m2;
    l->v[l->n].first = first;
    l->v[l->n].len = len;
    l->v[l->n].magnitude = mag;
    l->n++;
    return GELOS_OK;
}

/* ---- spikes -------------------------------------------------------------------- */

/* The normal equations of a least-squares polynomial depend on the sample
 * times relative to the query only, and a spike search asks the same few
 * patterns (a full context of SPIKE_SIDE a side around each run sample)
 * again and again: each pattern's elimination is kept, keyed by those
 * offsets, and applied to each axis's right-hand side. */
#define FIT_SLOTS 64
typedef struct fit_entry {
    int used, ok;
    size_t n, p;
    long u[2 * SPIKE_SIDE];
    double pw[2 * SPIKE_SIDE][4]; /* powers of each offset */
    double lu[16];
    size_t piv[4];
} fit_entry;

typedef struct fit_cache {
    fit_entry e[FIT_SLOTS];
} fit_cache;

/* The entry for offsets u[n] (the normal equations built and eliminated
 * as gelos_la_solve would on a miss). */
static const fit_entry *fit_lookup(fit_cache *fc, const long *u, size_t n)
{
    size_t deg = n >= 6 ? 3 : (n >= 4 ? 2 : (n >= 2 ? 1 : 0)), p = deg + 1, i, j, q;
    unsigned long h = n;
    fit_entry *e;
    for (q = 0; q < n; q++)
        h = h * 31u + (unsigned long)(u[q] + 64);
    e = &fc->e[h % FIT_SLOTS];
    if (e->used && e->n == n && memcmp(e->u, u, n * sizeof *u) == 0)
        return e;
    e->used = 1;
    e->n = n;
    e->p = p;
    memcpy(e->u, u, n * sizeof *u);
    memset(e->lu, 0, sizeof e->lu);
    for (q = 0; q < n; q++) {
        double *pw = e->pw[q];
        pw[0] = 1;
        for (i = 1; i < p; i++)
            pw[i] = pw[i - 1] * (double)u[q];
        for (i = 0; i < p; i++)
            for (j = 0; j < p; j++)
                e->lu[i * p + j] += pw[i] * pw[j];
    }
    e->ok = gelos_la_lu(e->lu, p, 1e-12, e->piv) == GELOS_OK;
    return e;
}

/* Least-squares polynomial of degree <= 3 through (ts, ys[c]), evaluated
 * at tq, for the three axes c (NAN where singular). Degree drops with
 * fewer points. ts and tq are frame numbers, so their differences are
 * exact. */
static void poly_fit_eval3(fit_cache *fc, const double *ts, double (*ys)[2 * SPIKE_SIDE], size_t n,
                           double tq, double out[3])
{
    long u[2 * SPIKE_SIDE];
    const fit_entry *e;
    double b[12];
    size_t q, i, c;
    for (q = 0; q < n; q++)
        u[q] = (long)(ts[q] - tq);
    e = fit_lookup(fc, u, n);
    if (!e->ok) {
        out[0] = out[1] = out[2] = NAN;
        return;
    }
    for (c = 0; c < 3; c++)
        for (i = 0; i < e->p; i++) {
            double v = 0;
            for (q = 0; q < n; q++)
                v += e->pw[q][i] * ys[c][q];
            b[c * e->p + i] = v;
        }
    gelos_la_lu_solve_m(e->lu, e->piv, e->p, b, 3);
    /* the constant term is the value at tq */
    for (c = 0; c < 3; c++)
        out[c] = b[c * e->p];
}

/* Deviation of the run [t0, t0+len) of marker m from the cubic through its
 * context: the smallest sample deviation, or -1 when the context is too
 * thin (fewer than 2 samples on a side) or a run sample is missing. */
static double run_deviation(const gelos_take *t, const uint8_t *bad, fit_cache *fc, size_t m,
                            size_t t0, size_t len, double *mag)
{
    double ts[2 * SPIKE_SIDE], ys[3][2 * SPIKE_SIDE], best = HUGE_VAL, sum = 0;
    size_t n = 0, nl = 0, nr = 0, i, c;
    long f;
    if (t0 + len > t->n_frames)
        return -1;
    for (i = 0; i < len; i++)
        if (!t->mask[cl_idx(t, t0 + i, m)])
            return -1;
    for (f = (long)t0 - 1; f >= 0 && nl < SPIKE_SIDE; f--) {
        size_t ix = cl_idx(t, (size_t)f, m);
        if (!t->mask[ix] || bad[ix])
            break;
        ts[n] = (double)f;
        for (c = 0; c < 3; c++)
            ys[c][n] = gelos_take_xyz(t, (size_t)f, m)[c];
        n++;
        nl++;
    }
    for (f = (long)(t0 + len); (size_t)f < t->n_frames && nr < SPIKE_SIDE; f++) {
        size_t ix = cl_idx(t, (size_t)f, m);
        if (!t->mask[ix] || bad[ix])
            break;
        ts[n] = (double)f;
        for (c = 0; c < 3; c++)
            ys[c][n] = gelos_take_xyz(t, (size_t)f, m)[c];
        n++;
        nr++;
    }
    if (nl < 2 || nr < 2)
        return -1;
    for (i = 0; i < len; i++) {
        double e2 = 0, pr[3];
        poly_fit_eval3(fc, ts, ys, n, (double)(t0 + i), pr);
        for (c = 0; c < 3; c++) {
            double e = gelos_take_xyz(t, t0 + i, m)[c] - pr[c];
            if (pr[c] != pr[c])
                return -1;
            e2 += e * e;
        }
        e2 = sqrt(e2);
        sum += e2;
        if (e2 < best)
            best = e2;
    }
    if (mag)
        *mag = sum / (double)len;
    return best;
}

static double accel(const gelos_take *t, size_t m, size_t f)
{
    const double *a, *b, *c;
    double s = 0;
    size_t k;
    if (f == 0 || f + 1 >= t->n_frames || !t->mask[cl_idx(t, f - 1, m)] ||
        !t->mask[cl_idx(t, f, m)] || !t->mask[cl_idx(t, f + 1, m)])
        return 0;
    a = gelos_take_xyz(t, f - 1, m);
    b = gelos_take_xyz(t, f, m);
    c = gelos_take_xyz(t, f + 1, m);
    for (k = 0; k < 3; k++) {
        double v = a[k] - 2 * b[k] + c[k];
        s += v * v;
    }
    return sqrt(s);
}

gelos_status gelos_spikes_remove(gelos_take *t, const gelos_clean_opts *o,
                                 gelos_artefact_list *found, gelos_diag *d)
{
    gelos_clean_opts def;
    uint8_t *bad = NULL;
    double *devs = NULL;
    fit_cache *fc = NULL;
    size_t m, f, n_dev, L;
    gelos_status st = GELOS_OK;
    if (!o) {
        gelos_clean_opts_default(&def);
        o = &def;
    }
    if (!t || !found)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "gelos_spikes_remove: NULL argument");
    if (t->n_frames < 2 * SPIKE_SIDE + 1 || t->n_markers == 0)
        return GELOS_OK;
    L = o->spike_max_len ? o->spike_max_len : 5;
    bad = gelos_calloc(t->n_frames * t->n_markers, 1);
    devs = gelos_mallocarray(t->n_frames, sizeof *devs);
    fc = gelos_calloc(1, sizeof *fc);
    if (!bad || !devs || !fc) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto done;
    }
    for (m = 0; m < t->n_markers; m++) {
        double scale, thr;
        /* robust scale from single-sample deviations (every 3rd frame) */
        n_dev = 0;
        for (f = SPIKE_SIDE; f + SPIKE_SIDE < t->n_frames; f += 3) {
            double dv = run_deviation(t, bad, fc, m, f, 1, NULL);
            if (dv >= 0)
                devs[n_dev++] = dv;
        }
        if (n_dev < 10)
            continue;
        scale = 1.4826 * gelos_la_kth_smallest(devs, n_dev, n_dev / 2);
        thr = o->spike_sigma * scale;
        if (thr < o->spike_min_mm)
            thr = o->spike_min_mm;
        for (f = 2; f + 2 < t->n_frames; f++) {
            size_t len, best_len = 0, start, best_start = f;
            double best = -1, mag = 0, best_mag = 0;
            if (accel(t, m, f - 1) < 0.5 * thr && accel(t, m, f) < 0.5 * thr)
                continue;
            /* the onset may be a frame or more later than the first large
             * 2nd difference: every start up to L frames on competes */
            for (start = f; start <= f + L && start < t->n_frames; start++)
                for (len = 1; len <= L; len++) {
                    double dv = run_deviation(t, bad, fc, m, start, len, &mag);
                    if (dv > best) {
                        best = dv;
                        best_len = len;
                        best_start = start;
                        best_mag = mag;
                    }
                }
            if (best > thr) {
                size_t q;
                for (q = 0; q < best_len; q++) {
                    size_t ix = cl_idx(t, best_start + q, m);
                    bad[ix] = 1;
                    gelos_take_clear_sample(t, best_start + q, m);
                    t->flags[ix] = GELOS_SAMPLE_SPIKE;
                }
                if ((st = cl_artefact_push(found, m, m, best_start, best_len, best_mag)) !=
                    GELOS_OK) {
                    st = gelos_diag_set(d, st, "", 0, 0, -1, "out of memory");
                    goto done;
                }
                f = best_start + best_len;
            }
        }
    }
done:
    gelos_free(bad);
    gelos_free(devs);
    gelos_free(fc);
    return st;
}

/* ---- swaps --------------------------------------------------------------------- */

static void swap_slots(double *x, size_t a, size_t b)
{
    size_t k;
    for (k = 0; k < 3; k++) {
        double tmp = x[a * 3 + k];
        x[a * 3 + k] = x[b * 3 + k];
        x[b * 3 + k] = tmp;
    }
}

static void swap_samples(gelos_take *t, size_t f, size_t a, size_t b)
{
    size_t ia = cl_idx(t, f, a), ib = cl_idx(t, f, b), k;
    double *pa = gelos_take_xyz(t, f, a), *pb = gelos_take_xyz(t, f, b);
    uint8_t mk, fl;
    for (k = 0; k < 3; k++) {
        double tmp = pa[k];
        pa[k] = pb[k];
        pb[k] = tmp;
    }
    mk = t->mask[ia];
    t->mask[ia] = t->mask[ib];
    t->mask[ib] = mk;
    fl = t->flags[ia];
    t->flags[ia] = t->flags[ib];
    t->flags[ib] = fl;
    if (t->mask[ia])
        t->flags[ia] |= GELOS_SAMPLE_SWAP;
    if (t->mask[ib])
        t->flags[ib] |= GELOS_SAMPLE_SWAP;
}

/* Constant-velocity prediction of marker m at frame f from its last two
 * samples before f (within SWAP_LOOKBACK frames); 0 when there are none. */
#define SWAP_LOOKBACK 10
static int predict(const gelos_take *t, size_t m, size_t f, long dir, double p[3])
{
    long l1 = -1, l2 = -1, g;
    size_t k;
    for (g = (long)f - dir; g >= 0 && (size_t)g < t->n_frames && labs(g - (long)f) <= SWAP_LOOKBACK;
         g -= dir) {
        if (!t->mask[cl_idx(t, (size_t)g, m)])
            continue;
        if (l1 < 0) {
            l1 = g;
        } else {
            l2 = g;
            break;
        }
    }
    if (l1 < 0 || l2 < 0)
        return 0;
    for (k = 0; k < 3; k++) {
        double a = gelos_take_xyz(t, (size_t)l1, m)[k], b = gelos_take_xyz(t, (size_t)l2, m)[k];
        p[k] = a + (a - b) * (double)((long)f - l1) / (double)(l1 - l2);
    }
    return 1;
}

static double d2(const double *a, const double *b)
{
    return (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
           (a[2] - b[2]) * (a[2] - b[2]);
}

/* 1 when, at frame f, markers a and b are better assigned exchanged than
 * as labelled, against their predictions from the frames before (dir +1)
 * or after (dir -1). */
static int swap_event(const gelos_take *t, size_t a, size_t b, size_t f, long dir,
                      const gelos_clean_opts *o)
{
    double pa[3], pb[3], c_id, c_sw;
    const double *xa, *xb;
    if (!t->mask[cl_idx(t, f, a)] || !t->mask[cl_idx(t, f, b)])
        return 0;
    if (!predict(t, a, f, dir, pa) || !predict(t, b, f, dir, pb))
        return 0;
    xa = gelos_take_xyz(t, f, a);
    xb = gelos_take_xyz(t, f, b);
    c_id = d2(xa, pa) + d2(xb, pb);
    c_sw = d2(xa, pb) + d2(xb, pa);
    return c_id > 2.0 * o->swap_min_mm * o->swap_min_mm && c_sw < 0.2 * c_id;
}

/* Model cost of frames [f0, f1) with markers a, b as they are (swapped 0)
 * or exchanged (1). */
static double run_cost(const gelos_take *t, const gelos_face_model *m, size_t f0, size_t f1,
                       size_t sa, size_t sb, int swapped, double *x, double *rec, uint8_t *vis,
                       double *work)
{
    size_t f, s;
    double c = 0;
    for (f = f0; f < f1; f++) {
        size_t n_vis = 0;
        for (s = 0; s < m->n_mod; s++) {
            size_t mk = m->mod[s];
            vis[s] = t->mask[cl_idx(t, f, mk)] != 0;
            if (vis[s]) {
                memcpy(x + s * 3, gelos_take_xyz(t, f, mk), 3 * sizeof *x);
                n_vis++;
            } else {
                x[s * 3] = x[s * 3 + 1] = x[s * 3 + 2] = 0;
            }
        }
        if (!n_vis)
            continue;
        if (swapped) {
            uint8_t v = vis[sa];
            swap_slots(x, sa, sb);
            vis[sa] = vis[sb];
            vis[sb] = v;
        }
        c += cl_model_cost(m, x, vis, rec, work);
    }
    return c;
}

/* The SWAP_NEAR slots nearest each slot in the mean face (near[S][SWAP_NEAR],
 * nearest first; fewer than SWAP_NEAR others repeat the first): the pairs a
 * labeller can mix up. */
static void swap_neighbours(const gelos_face_model *m, size_t *near)
{
    size_t S = m->n_mod, s, r, k;
    for (s = 0; s < S; s++) {
        double dd[SWAP_NEAR];
        size_t n = 0;
        for (r = 0; r < S; r++) {
            double e = 0;
            size_t pos;
            if (r == s)
                continue;
            for (k = 0; k < 3; k++) {
                double v = m->mean[s * 3 + k] - m->mean[r * 3 + k];
                e += v * v;
            }
            if (n < SWAP_NEAR)
                n++;
            else if (e >= dd[SWAP_NEAR - 1])
                continue;
            for (pos = n - 1; pos > 0 && dd[pos - 1] > e; pos--) {
                dd[pos] = dd[pos - 1];
                near[s * SWAP_NEAR + pos] = near[s * SWAP_NEAR + pos - 1];
            }
            dd[pos] = e;
            near[s * SWAP_NEAR + pos] = r;
        }
        for (; n < SWAP_NEAR; n++)
            near[s * SWAP_NEAR + n] = near[s * SWAP_NEAR];
    }
}

/* The swap back of markers a and b after the swap event at frame f: one
 * past the last frame still exchanged, seen from the correctly labelled
 * frames after it, within max_len frames and while both are seen; 0 when
 * there is none. */
static size_t swap_end(const gelos_take *t, size_t a, size_t b, size_t f, size_t max_len,
                       const gelos_clean_opts *o)
{
    size_t g;
    for (g = f; g < t->n_frames && g < f + max_len; g++) {
        if (!t->mask[cl_idx(t, g, a)] || !t->mask[cl_idx(t, g, b)])
            break;
        if (swap_event(t, a, b, g, -1, o))
            return g + 1;
    }
    return 0;
}

/* Markers a and b exchanged back over [f, end), the swap recorded with the
 * mean distance between them where both are seen. */
static gelos_status swap_undo(gelos_take *t, size_t a, size_t b, size_t f, size_t end,
                              gelos_artefact_list *found)
{
    size_t g, n_d = 0;
    double dist = 0;
    for (g = f; g < end; g++) {
        if (t->mask[cl_idx(t, g, a)] && t->mask[cl_idx(t, g, b)]) {
            dist += sqrt(d2(gelos_take_xyz(t, g, a), gelos_take_xyz(t, g, b)));
            n_d++;
        }
        swap_samples(t, g, a, b);
    }
    return cl_artefact_push(found, a < b ? a : b, a < b ? b : a, f, end - f,
                            n_d ? dist / (double)n_d : 0.0);
}

typedef struct swap_scratch {
    double *x, *rec, *work; /* [dim], [dim], k*k + 2k + 4 */
    uint8_t *vis;           /* [n_mod] */
} swap_scratch;

/* Every swap of the markers of slots s and sb, from the first frames on,
 * that the face model also reads as exchanged, exchanged back. */
static gelos_status swap_pair(gelos_take *t, const gelos_face_model *m, const gelos_clean_opts *o,
                              size_t s, size_t sb, swap_scratch *w, gelos_artefact_list *found)
{
    size_t a = m->mod[s], b = m->mod[sb], f = 2, end, max_len = (size_t)(2.0 * t->rate);
    gelos_status st;
    while (f < t->n_frames) {
        double c0, c1;
        if (!swap_event(t, a, b, f, +1, o) || !(end = swap_end(t, a, b, f, max_len, o))) {
            f++;
            continue;
        }
        if (end - f < o->swap_min_len) {
            f = end;
            continue;
        }
        /* the model must agree that the exchange is the better reading */
        c0 = run_cost(t, m, f, end, s, sb, 0, w->x, w->rec, w->vis, w->work);
        c1 = run_cost(t, m, f, end, s, sb, 1, w->x, w->rec, w->vis, w->work);
        if (!(c1 < c0)) {
            f++;
            continue;
        }
        if ((st = swap_undo(t, a, b, f, end, found)) != GELOS_OK)
            return st;
        f = end;
    }
    return GELOS_OK;
}

gelos_status gelos_swaps_repair(gelos_take *t, const gelos_face_model *model,
                                const gelos_clean_opts *o, gelos_artefact_list *found,
                                gelos_diag *d)
{
    gelos_clean_opts def;
    const gelos_face_model *m = model;
    size_t S, s, r, q, *near = NULL;
    swap_scratch w = {NULL, NULL, NULL, NULL};
    gelos_status st = GELOS_OK;
    if (!o) {
        gelos_clean_opts_default(&def);
        o = &def;
    }
    if (!t || !m || !found)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "gelos_swaps_repair: NULL argument");
    if (m->n_markers != t->n_markers)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "the face model has %zu markers, the take %zu", m->n_markers,
                              t->n_markers);
    S = m->n_mod;
    if (S < 3 || t->n_frames < 4)
        return GELOS_OK;
    near = gelos_mallocarray(S * SWAP_NEAR, sizeof *near);
    w.x = gelos_mallocarray(m->dim, sizeof *w.x);
    w.rec = gelos_mallocarray(m->dim, sizeof *w.rec);
    w.work = gelos_mallocarray(m->rank * m->rank + 2 * m->rank + 4, sizeof *w.work);
    w.vis = gelos_mallocarray(S, 1);
    if (!near || !w.x || !w.rec || !w.work || !w.vis) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto done;
    }
    swap_neighbours(m, near);
    for (s = 0; s < S && !st; s++)
        for (r = 0; r < SWAP_NEAR && !st; r++) {
            size_t sb = near[s * SWAP_NEAR + r];
            int dup = 0;
            if (sb <= s)
                continue; /* each unordered pair once */
            for (q = 0; q < r; q++)
                dup |= near[s * SWAP_NEAR + q] == sb;
            if (!dup && (st = swap_pair(t, m, o, s, sb, &w, found)) != GELOS_OK)
                st = gelos_diag_set(d, st, "", 0, 0, -1, "out of memory");
        }
done:
    gelos_free(near);
    gelos_free(w.x);
    gelos_free(w.rec);
    gelos_free(w.work);
    gelos_free(w.vis);
    return st;
}
