/* Head pose and the head frame.
 *
 * The pose of a frame is the rigid transform taking the head markers'
 * reference positions (head frame) onto their observed lab positions,
 * solved in the least-squares sense (Kabsch: SVD of the 3x3 cross-covariance
 * with LAPACK, a reflection corrected through det). One marker knocked off
 * its place (a swap, a reflection mistaken for a marker) must not tilt the
 * head, but skin- and headband-mounted markers are never quite rigid
 * either: leaving out, frame by frame, whichever marker the others predict
 * a few millimetres off made the fitted subset switch from frame to frame
 * and the head turn by up to 10 degrees between frames where the plain fit
 * turns by less than one. So a take is fitted as a whole: the plain fit of
 * every frame first, the set's own non-rigidity from its residuals over the
 * take, markers left out only of frames where one is off by several times
 * that, and that choice held over a run of frames.
 */
#include <lapacke.h>
#include <math.h>
#include <string.h>

#include "gelos_headpose.h"
#include "gelos_markerset.h"

static double det3(const double m[9])
{
    return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
           m[2] * (m[3] * m[7] - m[4] * m[6]);
}

gelos_status gelos_rigid_fit(const double *src, const double *dst, const uint8_t *use, size_t n,
                             double r[9], double t[3], double *rms)
{
    double cs[3] = {0, 0, 0}, cd[3] = {0, 0, 0}, h[9] = {0}, s[3], u[9], vt[9], superb[2];
    double v[9], d, e2 = 0;
    size_t i, k = 0;
    int a, b;
    lapack_int info;
    for (i = 0; i < n; i++) {
        if (use && !use[i])
            continue;
        for (a = 0; a < 3; a++) {
            cs[a] += src[i * 3 + a];
            cd[a] += dst[i * 3 + a];
        }
        k++;
    }
    if (k < 3)
        return GELOS_ERR_NUMERIC;
    for (a = 0; a < 3; a++) {
        cs[a] /= (double)k;
        cd[a] /= (double)k;
    }
    for (i = 0; i < n; i++) {
        if (use && !use[i])
            continue;
        for (a = 0; a < 3; a++)
            for (b = 0; b < 3; b++)
                h[a * 3 + b] += (src[i * 3 + a] - cs[a]) * (dst[i * 3 + b] - cd[b]);
    }
    /* H = U S V^T (row-major) */
    info = LAPACKE_dgesvd(LAPACK_ROW_MAJOR, 'A', 'A', 3, 3, h, 3, s, u, 3, vt, 3, superb);
    if (info != 0)
        return GELOS_ERR_NUMERIC;
    /* collinear (or coincident) points leave a rotation about their line free */
    if (!(s[1] > 1e-9 * (s[0] > 1 ? s[0] : 1)))
        return GELOS_ERR_NUMERIC;
    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++)
            v[a * 3 + b] = vt[b * 3 + a];
    /* R = V diag(1, 1, d) U^T, d = sign(det(V U^T)) */
    {
        double vu[9];
        for (a = 0; a < 3; a++)
            for (b = 0; b < 3; b++)
                vu[a * 3 + b] = v[a * 3 + 0] * u[b * 3 + 0] + v[a * 3 + 1] * u[b * 3 + 1] +
                                v[a * 3 + 2] * u[b * 3 + 2];
        d = det3(vu) < 0 ? -1.0 : 1.0;
    }
    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++)
            r[a * 3 + b] = v[a * 3 + 0] * u[b * 3 + 0] + v[a * 3 + 1] * u[b * 3 + 1] +
                           d * v[a * 3 + 2] * u[b * 3 + 2];
    for (a = 0; a < 3; a++)
        t[a] = cd[a] - (r[a * 3] * cs[0] + r[a * 3 + 1] * cs[1] + r[a * 3 + 2] * cs[2]);
    if (rms) {
        for (i = 0; i < n; i++) {
            if (use && !use[i])
                continue;
            for (a = 0; a < 3; a++) {
                double p = r[a * 3] * src[i * 3] + r[a * 3 + 1] * src[i * 3 + 1] +
                           r[a * 3 + 2] * src[i * 3 + 2] + t[a] - dst[i * 3 + a];
                e2 += p * p;
            }
        }
        *rms = sqrt(e2 / (double)k);
    }
    return GELOS_OK;
}

static double worst_residual(const double *src, const double *dst, const uint8_t *use, size_t n,
                             const double r[9], const double t[3], size_t *which)
{
    size_t i;
    double worst = -1;
    int a;
    for (i = 0; i < n; i++) {
        double e2 = 0;
        if (use && !use[i])
            continue;
        for (a = 0; a < 3; a++) {
            double p = r[a * 3] * src[i * 3] + r[a * 3 + 1] * src[i * 3 + 1] +
                       r[a * 3 + 2] * src[i * 3 + 2] + t[a] - dst[i * 3 + a];
            e2 += p * p;
        }
        if (e2 > worst) {
            worst = e2;
            *which = i;
        }
    }
    return worst < 0 ? 0 : sqrt(worst);
}

gelos_status gelos_rigid_fit_robust(const double *src, const double *dst, const uint8_t *valid,
                                    size_t n, double tol_mm, double r[9], double t[3], double *rms,
                                    long *dropped)
{
    uint8_t use[GELOS_HEADPOSE_MAX_MARKERS] = {0};
    size_t i, j, k = 0, which = 0;
    double best_rms;
    gelos_status st;
    if (n > GELOS_HEADPOSE_MAX_MARKERS)
        return GELOS_ERR_RANGE;
    for (i = 0; i < n; i++) {
        use[i] = valid ? valid[i] : 1;
        k += use[i];
    }
    *dropped = -1;
    st = gelos_rigid_fit(src, dst, use, n, r, t, &best_rms);
    if (st)
        return st;
    /* A fit of all of them within tol_mm is kept: leaving out a point the
     * others happen to predict a little worse only trades one wobble for
     * another, and makes the pose jump between subsets. When the fit is bad,
     * each point is predicted from the others (the rotation of the full fit
     * absorbs part of a bad point's error): among the points predicted
     * beyond tol_mm while the others agree within it, the one whose removal
     * leaves the tightest fit is left out. */
    if (k >= 4 && worst_residual(src, dst, use, n, r, t, &which) > tol_mm) {
        double r2[9], t2[3], rms2, br[9], bt[3], b_rms = 0;
        long b_j = -1;
        for (j = 0; j < n; j++) {
            double pred;
            uint8_t one[GELOS_HEADPOSE_MAX_MARKERS] = {0};
            if (!use[j])
                continue;
            use[j] = 0;
            if (gelos_rigid_fit(src, dst, use, n, r2, t2, &rms2) == GELOS_OK &&
                worst_residual(src, dst, use, n, r2, t2, &which) <= tol_mm) {
                one[j] = 1;
                pred = worst_residual(src, dst, one, n, r2, t2, &which);
                if (pred > tol_mm && (b_j < 0 || rms2 < b_rms)) {
                    memcpy(br, r2, sizeof br);
                    memcpy(bt, t2, sizeof bt);
                    b_rms = rms2;
                    b_j = (long)j;
                }
            }
            use[j] = 1;
        }
        if (b_j >= 0) {
            memcpy(r, br, sizeof br);
            memcpy(t, bt, sizeof bt);
            best_rms = b_rms;
            *dropped = b_j;
        }
    }
    if (rms)
        *rms = best_rms;
    return GELOS_OK;
}

/* ---- the frames of a take ------------------------------------------------ */

void gelos_headpose_opts_default(gelos_headpose_opts *o)
{
    o->floor_mm = GELOS_HEADPOSE_TOL_MM;
    o->scale_k = 4.0;
    o->decisive = 3.0;
    o->hold_frames = 10;
}

void gelos_headpose_stats_free(gelos_headpose_stats *s)
{
    if (!s)
        return;
    gelos_free(s->runs);
    memset(s, 0, sizeof *s);
}

static double residual(const double src[3], const double dst[3], const double r[9],
                       const double t[3])
{
    double e2 = 0;
    int a;
    for (a = 0; a < 3; a++) {
        double p =
            r[a * 3] * src[0] + r[a * 3 + 1] * src[1] + r[a * 3 + 2] * src[2] + t[a] - dst[a];
        e2 += p * p;
    }
    return sqrt(e2);
}

/* The fit of the seen markers outside `out`; *worst is their largest
 * residual, *pred the smallest distance at which it puts a seen marker of
 * `out` (HUGE_VAL when out holds none). */
static gelos_status fit_without(const double *ref, const double *obs, const uint8_t *valid,
                                size_t n, uint32_t out, double r[9], double t[3], double *rms,
                                double *worst, double *pred)
{
    uint8_t use[GELOS_HEADPOSE_MAX_MARKERS] = {0};
    size_t j;
    gelos_status st;
    for (j = 0; j < n; j++)
        use[j] = valid[j] && !((out >> j) & 1u);
    st = gelos_rigid_fit(ref, obs, use, n, r, t, rms);
    if (st)
        return st;
    *worst = 0;
    *pred = HUGE_VAL;
    for (j = 0; j < n; j++) {
        double e;
        if (!valid[j])
            continue;
        e = residual(ref + j * 3, obs + j * 3, r, t);
        if (use[j])
            *worst = fmax(*worst, e);
        else
            *pred = fmin(*pred, e);
    }
    return GELOS_OK;
}

/* The markers to leave out of a frame whose fit of all k seen markers is
 * bad, or 0 when no choice is decisive: one marker, else (k >= 5, so that
 * three remain) two, such that the others all fit within thr and put each
 * marker left out beyond decisive x thr; the tightest such fit wins. */
static uint32_t bad_markers(const double *ref, const double *obs, const uint8_t *valid, size_t n,
                            size_t k, double thr, double decisive)
{
    uint32_t best = 0;
    double best_rms = HUGE_VAL, r[9], t[3], rms, worst, pred;
    size_t a, b, pass;
    for (pass = 1; pass <= 2 && !best; pass++) {
        if (pass == 2 && k < 5)
            break;
        for (a = 0; a < n; a++) {
            if (!valid[a])
                continue;
            for (b = pass == 1 ? a : a + 1; b < (pass == 1 ? a + 1 : n); b++) {
                uint32_t out = (1u << a) | (1u << b);
                if (!valid[b] ||
                    fit_without(ref, obs, valid, n, out, r, t, &rms, &worst, &pred) != GELOS_OK)
                    continue;
                if (worst <= thr && pred > decisive * thr && rms < best_rms) {
                    best = out;
                    best_rms = rms;
                }
            }
        }
    }
    return best;
}

/* Whether the markers of `out` can stay left out of a frame: the others
 * still fit within thr without them. */
static int still_fits_without(const double *ref, const double *obs, const uint8_t *valid, size_t n,
                              uint32_t out, double thr)
{
    double r[9], t[3], rms, worst, pred;
    return fit_without(ref, obs, valid, n, out, r, t, &rms, &worst, &pred) == GELOS_OK &&
           worst <= thr;
}

static double median_of(double *v, size_t n)
{
    if (n == 0)
        return 0;
    gelos_sort_doubles(v, n);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* The fit of a whole take, stage by stage (gelos_headpose_fit_take): the
 * caller's inputs and outputs, the work arrays and the statistics so far. */
typedef struct take_fit {
    const double *ref, *obs; /* [n][3], [n_frames][n][3] */
    const uint8_t *valid;    /* [n_frames][n] */
    size_t n, n_frames;
    const gelos_headpose_opts *o;
    double *r, *t; /* [n_frames][9], [n_frames][3] */
    uint8_t *have; /* [n_frames] */
    double *pool;  /* [n_frames][n] marker residuals of frames of 4 markers or more */
    size_t n_pool;
    double *worst;   /* [n_frames] largest marker residual of the plain fit */
    double *rms_all; /* [n_frames] */
    uint32_t *cand;  /* [n_frames] markers that would mend a bad frame */
    uint32_t *lo;    /* [n_frames] markers left out */
    gelos_headpose_stats hs;
} take_fit;

/* Seen markers of frame f. */
static size_t seen_in(const take_fit *w, size_t f)
{
    const uint8_t *v = w->valid + f * w->n;
    size_t j, k = 0;
    for (j = 0; j < w->n; j++)
        k += v[j] != 0;
    return k;
}

/* 1. The plain fit of every frame, and how far each marker is from it:
 * over the take, the median residual is the set's own non-rigidity, which
 * with the options sets the threshold of a bad fit. */
static void fit_plain(take_fit *w)
{
    size_t f, j, n = w->n;
    for (f = 0; f < w->n_frames; f++) {
        const uint8_t *v = w->valid + f * n;
        const double *p = w->obs + f * n * 3;
        size_t k = seen_in(w, f);
        w->have[f] = k >= 3 && gelos_rigid_fit(w->ref, p, v, n, w->r + f * 9, w->t + f * 3,
                                               &w->rms_all[f]) == GELOS_OK;
        w->worst[f] = 0;
        if (!w->have[f])
            continue;
        for (j = 0; j < n; j++) {
            double e;
            if (!v[j])
                continue;
            e = residual(w->ref + j * 3, p + j * 3, w->r + f * 9, w->t + f * 3);
            w->worst[f] = fmax(w->worst[f], e);
            if (k >= 4) /* three points are fitted too closely to tell */
                w->pool[w->n_pool++] = e;
        }
    }
    w->hs.residual_median_mm = median_of(w->pool, w->n_pool);
    w->hs.threshold_mm = fmax(w->o->floor_mm, w->o->scale_k * w->hs.residual_median_mm);
}

/* 2. Frames whose fit is bad, and the markers that would mend it. */
static void find_bad(take_fit *w)
{
    size_t f, n = w->n;
    for (f = 0; f < w->n_frames; f++) {
        size_t k = seen_in(w, f);
        if (w->have[f] && k >= 4 && w->worst[f] > w->hs.threshold_mm)
            w->cand[f] = bad_markers(w->ref, w->obs + f * n * 3, w->valid + f * n, n, k,
                                     w->hs.threshold_mm, w->o->decisive);
    }
}

/* 3. Runs: an exclusion starts at a bad frame and holds while the same
 * markers still fit without them; good stretches shorter than hold_frames
 * between its bad frames keep it, a longer one ends it at its last bad
 * frame. */
static void hold_runs(take_fit *w)
{
    uint32_t held = 0;
    size_t f, good = 0, pending = 0, n = w->n;
    for (f = 0; f < w->n_frames; f++) {
        if (!w->have[f])
            continue;
        if (w->cand[f] && held && w->cand[f] != held &&
            still_fits_without(w->ref, w->obs + f * n * 3, w->valid + f * n, n, held,
                               w->hs.threshold_mm))
            w->cand[f] = held;
        if (w->cand[f]) {
            if (w->cand[f] == held)
                for (; pending < f; pending++)
                    w->lo[pending] = w->have[pending] ? held : 0;
            held = w->cand[f];
            w->lo[f] = held;
            pending = f + 1;
            good = 0;
        } else if (held && ++good >= w->o->hold_frames) {
            held = 0;
        }
    }
}

/* 4. The chosen frames are fitted without their markers (a frame left with
 * too few keeps its plain fit); the residuals go to rms (may be NULL) and
 * the counts of solved frames, left-out markers and runs to the stats. */
static void refit_left_out(take_fit *w, double *rms)
{
    size_t f, j, n = w->n;
    gelos_headpose_stats *hs = &w->hs;
    uint32_t *lo = w->lo;
    for (f = 0; f < w->n_frames; f++) {
        double wst, pr;
        if (lo[f] &&
            fit_without(w->ref, w->obs + f * n * 3, w->valid + f * n, n, lo[f], w->r + f * 9,
                        w->t + f * 3, &w->rms_all[f], &wst, &pr) != GELOS_OK) {
            /* too few markers left: the plain fit stands */
            lo[f] = 0;
            gelos_rigid_fit(w->ref, w->obs + f * n * 3, w->valid + f * n, n, w->r + f * 9,
                            w->t + f * 3, &w->rms_all[f]);
        }
        if (!w->have[f])
            continue;
        hs->n_solved++;
        hs->rms_sum += w->rms_all[f];
        hs->rms_max = fmax(hs->rms_max, w->rms_all[f]);
        if (rms)
            rms[f] = w->rms_all[f];
        if (!lo[f])
            continue;
        hs->n_dropped_marker++;
        for (j = 0; j < n; j++)
            hs->n_left_out[j] += (lo[f] >> j) & 1u;
        if (f == 0 || lo[f - 1] != lo[f])
            hs->n_runs++;
    }
    hs->n_lost = w->n_frames - hs->n_solved;
}

/* The runs of frames with the same markers left out, hs->n_runs of them,
 * into hs->runs (fresh). GELOS_ERR_NOMEM. */
static gelos_status collect_runs(take_fit *w)
{
    gelos_headpose_stats *hs = &w->hs;
    size_t f, i = 0;
    if (!hs->n_runs)
        return GELOS_OK;
    if (!(hs->runs = gelos_calloc(hs->n_runs, sizeof *hs->runs)))
        return GELOS_ERR_NOMEM;
    for (f = 0; f < w->n_frames; f++) {
        if (!w->lo[f])
            continue;
        if (f == 0 || w->lo[f - 1] != w->lo[f]) {
            hs->runs[i].first = f;
            hs->runs[i].markers = w->lo[f];
            i++;
        }
        hs->runs[i - 1].length++;
    }
    return GELOS_OK;
}

gelos_status gelos_headpose_fit_take(const double *ref, size_t n, const double *obs,
                                     const uint8_t *valid, size_t n_frames,
                                     const gelos_headpose_opts *o, double *r, double *t,
                                     double *rms, uint8_t *have, uint32_t *left_out,
                                     gelos_headpose_stats *stats)
{
    gelos_headpose_opts def;
    take_fit w;
    size_t nn, nf = n_frames ? n_frames : 1;
    gelos_status st = GELOS_OK;
    memset(&w, 0, sizeof w);
    if (stats)
        memset(stats, 0, sizeof *stats);
    if (!o) {
        gelos_headpose_opts_default(&def);
        o = &def;
    }
    if (n > GELOS_HEADPOSE_MAX_MARKERS)
        return GELOS_ERR_RANGE;
    if (gelos_mul_overflow(n_frames, n, &nn))
        return GELOS_ERR_NOMEM;
    w.ref = ref;
    w.obs = obs;
    w.valid = valid;
    w.n = n;
    w.n_frames = n_frames;
    w.o = o;
    w.r = r;
    w.t = t;
    w.have = have;
    w.pool = gelos_mallocarray(nn ? nn : 1, sizeof *w.pool);
    w.worst = gelos_mallocarray(nf, sizeof *w.worst);
    w.rms_all = gelos_mallocarray(nf, sizeof *w.rms_all);
    w.cand = gelos_calloc(nf, sizeof *w.cand);
    w.lo = gelos_calloc(nf, sizeof *w.lo);
    if (!w.pool || !w.worst || !w.rms_all || !w.cand || !w.lo) {
        st = GELOS_ERR_NOMEM;
        goto done;
    }
    fit_plain(&w);
    find_bad(&w);
    hold_runs(&w);
    refit_left_out(&w, rms);
    if ((st = collect_runs(&w)) != GELOS_OK)
        goto done;
    if (left_out)
        memcpy(left_out, w.lo, n_frames * sizeof *w.lo);
done:
    gelos_free(w.pool);
    gelos_free(w.worst);
    gelos_free(w.rms_all);
    gelos_free(w.cand);
    gelos_free(w.lo);
    if (st == GELOS_OK && stats)
        *stats = w.hs;
    else
        gelos_headpose_stats_free(&w.hs);
    return st;
}

/* The lab's vertical axis: the take's "lab_up" metadata ("+Y", "-Z", ...)
 * when a reader or the user set it, else the axis along which the head
 * markers lie furthest from the origin on average — capture volumes put
 * their origin on the floor, so a head is metres up and a few decimetres
 * aside. axis 0..2, sign +1/-1. */
static void lab_up(const gelos_take *raw, const long *head_idx, size_t n_head, int *axis,
                   double *sign)
{
    const char *m = gelos_take_get_meta(raw, "lab_up");
    double sum[3] = {0, 0, 0};
    size_t f, j, n = 0;
    int a;
    if (m && (m[0] == '+' || m[0] == '-') && m[1] >= 'X' && m[1] <= 'Z' && !m[2]) {
        *axis = m[1] - 'X';
        *sign = m[0] == '-' ? -1.0 : 1.0;
        return;
    }
    for (f = 0; f < raw->n_frames; f += 10)
        for (j = 0; j < n_head; j++) {
            size_t k;
            if (head_idx[j] < 0)
                continue;
            k = f * raw->n_markers + (size_t)head_idx[j];
            if (!raw->mask[k])
                continue;
            for (a = 0; a < 3; a++)
                sum[a] += raw->xyz[k * 3 + a];
            n++;
        }
    *axis = 1;
    for (a = 0; a < 3; a++)
        if (fabs(sum[a]) > fabs(sum[*axis]))
            *axis = a;
    *sign = sum[*axis] < 0 ? -1.0 : 1.0;
    (void)n;
}

static void cross(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

static int normalize(double v[3])
{
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (!(n > 1e-9))
        return -1;
    v[0] /= n;
    v[1] /= n;
    v[2] /= n;
    return 0;
}

/* Reference positions of the head markers in the head frame: from the
 * marker set when it gives them all; else from the first frame where every
 * head marker is seen: origin at their centroid, Y along the lab's up axis,
 * Z forward (the horizontal direction from the head markers' centroid to
 * the visible face markers' centroid), X = Y x Z (the subject's left). */
static gelos_status head_reference(const gelos_markerset *ms, const gelos_take *raw,
                                   const long *head_idx, const long *face_idx, double *ref,
                                   double level[9], gelos_diag *d)
{
    size_t j, f, i;
    int all_ref = 1, up_axis;
    double up_sign;
    for (j = 0; j < ms->n_head; j++)
        all_ref &= ms->head[j].has_ref;
    if (all_ref) {
        for (j = 0; j < ms->n_head; j++)
            memcpy(ref + j * 3, ms->head[j].ref, 3 * sizeof(double));
        return GELOS_OK;
    }
    lab_up(raw, head_idx, ms->n_head, &up_axis, &up_sign);
    /* left as the identity when the set gives the positions: its lab is gelos's */
    for (f = 0; f < raw->n_frames; f++) {
        double c[3] = {0, 0, 0}, fc[3] = {0, 0, 0}, x[3], y[3] = {0, 0, 0}, z[3];
        size_t nf = 0;
        int ok = 1, a;
        for (j = 0; j < ms->n_head && ok; j++)
            ok = head_idx[j] >= 0 && raw->mask[f * raw->n_markers + (size_t)head_idx[j]];
        if (!ok)
            continue;
        for (j = 0; j < ms->n_head; j++) {
            const double *p = gelos_take_xyz(raw, f, (size_t)head_idx[j]);
            for (a = 0; a < 3; a++)
                c[a] += p[a] / (double)ms->n_head;
        }
        for (i = 0; i < ms->n_face; i++) {
            size_t k = f * raw->n_markers + (size_t)face_idx[i];
            if (!raw->mask[k])
                continue;
            for (a = 0; a < 3; a++)
                fc[a] += raw->xyz[k * 3 + a];
            nf++;
        }
        if (nf == 0)
            continue;
        y[up_axis] = up_sign;
        for (a = 0; a < 3; a++)
            z[a] = fc[a] / (double)nf - c[a];
        z[up_axis] = 0; /* forward is horizontal */
        if (normalize(z) != 0)
            continue;
        cross(y, z, x);
        /* rows of `level`: the level, facing-forward frame in lab axes */
        memcpy(level, x, sizeof x);
        memcpy(level + 3, y, sizeof y);
        memcpy(level + 6, z, sizeof z);
        /* ref_j = [x y z]^T (p_j - c) */
        for (j = 0; j < ms->n_head; j++) {
            const double *p = gelos_take_xyz(raw, f, (size_t)head_idx[j]);
            double v[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
            ref[j * 3] = x[0] * v[0] + x[1] * v[1] + x[2] * v[2];
            ref[j * 3 + 1] = y[0] * v[0] + y[1] * v[1] + y[2] * v[2];
            ref[j * 3 + 2] = z[0] * v[0] + z[1] * v[1] + z[2] * v[2];
        }
        return GELOS_OK;
    }
    return gelos_diag_set(
        d, GELOS_ERR_NOT_FOUND, raw->name, 0, 0, -1,
        "no frame shows every head marker together with the face, so the head "
        "frame cannot be set (give their positions in the marker set with '@ X Y Z')");
}

/* The head pose of every frame solved from the head markers (the file has
 * no rigid body), all the take at once since which markers to trust is a
 * take-level choice: the reference positions into ref [n_head][3] and the
 * levelling turn into level, the poses into fresh *fit_r [n_frames][9],
 * *fit_t [n_frames][3] and *fit_have [n_frames] (the caller frees them, on
 * failure too), the fit's statistics into *hs. At least 3 head markers
 * must be in the file. */
static gelos_status solve_from_markers(const gelos_markerset *ms, const gelos_take *raw,
                                       const long *head_idx, const long *face_idx,
                                       size_t n_head_seen, double *ref, double level[9],
                                       double **fit_r, double **fit_t, uint8_t **fit_have,
                                       gelos_headpose_stats *hs, gelos_diag *d)
{
    double *obs = NULL;
    uint8_t *valid = NULL;
    size_t f, j, nfh, nh = ms->n_head ? ms->n_head : 1, nf = raw->n_frames ? raw->n_frames : 1;
    gelos_status st;
    if (n_head_seen < 3)
        return gelos_diag_set(
            d, GELOS_ERR_NOT_FOUND, raw->name, 0, 0, -1,
            "no head pose: the file has no rigid body and only %zu of the %zu head "
            "markers of marker set '%s' (at least 3 are needed)",
            n_head_seen, ms->n_head, ms->name);
    if ((st = head_reference(ms, raw, head_idx, face_idx, ref, level, d)))
        return st;
    if (gelos_mul_overflow(nf, nh, &nfh))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, raw->name, 0, 0, -1, "out of memory");
    obs = gelos_mallocarray(nfh, 3 * sizeof *obs);
    valid = gelos_calloc(nfh, sizeof *valid);
    *fit_r = gelos_mallocarray(nf, 9 * sizeof **fit_r);
    *fit_t = gelos_mallocarray(nf, 3 * sizeof **fit_t);
    *fit_have = gelos_calloc(nf, sizeof **fit_have);
    if (!obs || !valid || !*fit_r || !*fit_t || !*fit_have) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, raw->name, 0, 0, -1, "out of memory");
        goto done;
    }
    for (f = 0; f < raw->n_frames; f++)
        for (j = 0; j < ms->n_head; j++) {
            size_t k = f * ms->n_head + j;
            valid[k] = head_idx[j] >= 0 && raw->mask[f * raw->n_markers + (size_t)head_idx[j]];
            if (valid[k])
                memcpy(obs + k * 3, gelos_take_xyz(raw, f, (size_t)head_idx[j]),
                       3 * sizeof(double));
        }
    st = gelos_headpose_fit_take(ref, ms->n_head, obs, valid, raw->n_frames, NULL, *fit_r, *fit_t,
                                 NULL, *fit_have, NULL, hs);
    if (st)
        gelos_diag_set(d, st, raw->name, 0, 0, -1, "%s",
                       st == GELOS_ERR_NOMEM ? "out of memory" : "head pose fit failed");
done:
    gelos_free(obs);
    gelos_free(valid);
    return st;
}

/* The canonical take's arrays (the set's face markers, a head pose) and
 * what it keeps of the raw take: rate, start, neutral frame, names,
 * events and metadata, with "markerset" and "head_pose" added.
 * GELOS_ERR_NOMEM (said in d); out is the caller's to free either way. */
static gelos_status canonical_take(const gelos_markerset *ms, const gelos_take *raw,
                                   int from_rigid_body, gelos_take *out, gelos_diag *d)
{
    size_t i;
    gelos_status st = gelos_take_alloc(out, raw->n_frames, ms->n_face, 1);
    if (st)
        return gelos_diag_set(d, st, raw->name, 0, 0, -1, "out of memory");
    out->rate = raw->rate;
    out->start_time = raw->start_time;
    out->coords = GELOS_COORDS_HEAD;
    out->neutral_frame = raw->neutral_frame;
    if (gelos_take_set_str(&out->name, raw->name) ||
        gelos_take_set_str(&out->session, raw->session) ||
        gelos_take_set_str(&out->audio_path, raw->audio_path))
        goto nomem;
    for (i = 0; i < ms->n_face; i++)
        if (gelos_take_set_marker_name(out, i, ms->face[i].name))
            goto nomem;
    for (i = 0; i < raw->n_events; i++)
        if (gelos_take_add_event(out, raw->events[i].label, raw->events[i].context,
                                 raw->events[i].time, raw->events[i].duration))
            goto nomem;
    for (i = 0; i < raw->n_meta; i++)
        if (gelos_take_set_meta(out, raw->meta[i].key, raw->meta[i].value))
            goto nomem;
    if (gelos_take_set_meta(out, "markerset", ms->name) ||
        gelos_take_set_meta(out, "head_pose", from_rigid_body ? "rigid body" : "head markers"))
        goto nomem;
    return GELOS_OK;
nomem:
    return gelos_diag_set(d, GELOS_ERR_NOMEM, raw->name, 0, 0, -1, "out of memory");
}

/* Frame f's head pose in the lab, r (row-major) and t: the rigid body's
 * when the file has one (fit_* NULL), else the markers' fit. 0 when it is
 * not known. */
static int frame_pose(const gelos_take *raw, size_t f, const double *fit_r, const double *fit_t,
                      const uint8_t *fit_have, double r[9], double t[3])
{
    double q[4];
    if (!fit_have) {
        if (!raw->head_mask[f])
            return 0;
        memcpy(q, raw->head_quat + f * 4, sizeof q);
        memcpy(t, raw->head_pos + f * 3, 3 * sizeof *t);
        gelos_quat_to_matrix(q, r);
        return 1;
    }
    if (!fit_have[f])
        return 0;
    memcpy(r, fit_r + f * 9, 9 * sizeof *r);
    memcpy(t, fit_t + f * 3, 3 * sizeof *t);
    return 1;
}

/* Frame f of the canonical take from pose (r, t) in the lab: the head pose
 * in the levelled lab, R' = L R, t' = L t, and each seen face marker in
 * the head frame, p_head = R^T (p_lab - t), with its flags (observed when
 * the raw take has none). */
static void put_frame(const gelos_markerset *ms, const gelos_take *raw, const long *face_idx,
                      const double level[9], size_t f, const double r[9], const double t[3],
                      gelos_take *out)
{
    double rl[9], tl[3], q[4];
    size_t i;
    int a, b;
    for (a = 0; a < 3; a++) {
        tl[a] = level[a * 3] * t[0] + level[a * 3 + 1] * t[1] + level[a * 3 + 2] * t[2];
        for (b = 0; b < 3; b++)
            rl[a * 3 + b] =
                level[a * 3] * r[b] + level[a * 3 + 1] * r[3 + b] + level[a * 3 + 2] * r[6 + b];
    }
    gelos_matrix_to_quat(rl, q);
    gelos_take_set_head(out, f, q, tl);
    for (i = 0; i < ms->n_face; i++) {
        size_t k = f * raw->n_markers + (size_t)face_idx[i];
        const double *p;
        double v[3], ph[3];
        if (!raw->mask[k])
            continue;
        p = raw->xyz + k * 3;
        v[0] = p[0] - t[0];
        v[1] = p[1] - t[1];
        v[2] = p[2] - t[2];
        ph[0] = r[0] * v[0] + r[3] * v[1] + r[6] * v[2];
        ph[1] = r[1] * v[0] + r[4] * v[1] + r[7] * v[2];
        ph[2] = r[2] * v[0] + r[5] * v[1] + r[8] * v[2];
        gelos_take_set_sample(out, f, i, ph, raw->flags[k] ? raw->flags[k] : GELOS_SAMPLE_OBSERVED);
    }
}

gelos_status gelos_ingest_canonical(const gelos_markerset *ms, const gelos_take *raw,
                                    gelos_take *out, gelos_headpose_stats *stats, gelos_diag *d)
{
    long *face_idx = NULL, *head_idx = NULL;
    double *ref = NULL, *fit_r = NULL, *fit_t = NULL;
    uint8_t *fit_have = NULL;
    size_t f, j, n_head_seen = 0, nh = ms->n_head ? ms->n_head : 1;
    gelos_status st;
    gelos_headpose_stats hs;
    int from_rigid_body;
    /* The capture's lab turned so that Y is up and the subject faces +Z at
     * the reference frame (the identity when the lab already is gelos's). */
    double level[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    memset(out, 0, sizeof *out);
    memset(&hs, 0, sizeof hs);
    if (stats)
        memset(stats, 0, sizeof *stats);
    if (ms->n_head > GELOS_HEADPOSE_MAX_MARKERS)
        return gelos_diag_set(d, GELOS_ERR_RANGE, ms->name, 0, 0, -1,
                              "%zu head markers; at most %d are supported", ms->n_head,
                              GELOS_HEADPOSE_MAX_MARKERS);
    face_idx = gelos_calloc(ms->n_face, sizeof *face_idx);
    head_idx = gelos_calloc(nh, sizeof *head_idx);
    ref = gelos_calloc(nh * 3, sizeof *ref);
    if (!face_idx || !head_idx || !ref) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, raw->name, 0, 0, -1, "out of memory");
        goto fail;
    }
    st = gelos_markerset_map(ms, raw, face_idx, head_idx, d);
    if (st)
        goto fail;
    for (j = 0; j < ms->n_head; j++)
        n_head_seen += head_idx[j] >= 0;
    from_rigid_body = raw->has_head;
    if (!from_rigid_body && (st = solve_from_markers(ms, raw, head_idx, face_idx, n_head_seen, ref,
                                                     level, &fit_r, &fit_t, &fit_have, &hs, d)))
        goto fail;
    if ((st = canonical_take(ms, raw, from_rigid_body, out, d)))
        goto fail;
    for (f = 0; f < raw->n_frames; f++) {
        double r[9], t[3];
        if (!frame_pose(raw, f, fit_r, fit_t, fit_have, r, t)) {
            if (from_rigid_body)
                hs.n_lost++;
            continue; /* pose unknown: the face cannot be put in the head frame */
        }
        put_frame(ms, raw, face_idx, level, f, r, t, out);
    }
    if (stats)
        *stats = hs;
    else
        gelos_headpose_stats_free(&hs);
    st = GELOS_OK;
    goto done;
fail:
    gelos_take_free(out);
    gelos_headpose_stats_free(&hs);
done:
    gelos_free(face_idx);
    gelos_free(head_idx);
    gelos_free(ref);
    gelos_free(fit_r);
    gelos_free(fit_t);
    gelos_free(fit_have);
    return st;
}
