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

gelos_status gelos_headpose_fit_take(const double *ref, size_t n, const double *obs,
                                     const uint8_t *valid, size_t n_frames,
                                     const gelos_headpose_opts *o, double *r, double *t,
                                     double *rms, uint8_t *have, uint32_t *left_out,
                                     gelos_headpose_stats *stats)
{
    gelos_headpose_opts def;
    gelos_headpose_stats hs;
    double *pool = NULL, *worst = NULL, *rms_all = NULL;
    uint32_t *cand = NULL, *lo = NULL, held = 0;
    size_t f, j, n_pool = 0, good = 0, pending = 0, nn;
    gelos_status st = GELOS_OK;
    memset(&hs, 0, sizeof hs);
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
    pool = gelos_mallocarray(nn ? nn : 1, sizeof *pool);
    worst = gelos_mallocarray(n_frames ? n_frames : 1, sizeof *worst);
    rms_all = gelos_mallocarray(n_frames ? n_frames : 1, sizeof *rms_all);
    cand = gelos_calloc(n_frames ? n_frames : 1, sizeof *cand);
    lo = gelos_calloc(n_frames ? n_frames : 1, sizeof *lo);
    if (!pool || !worst || !rms_all || !cand || !lo) {
        st = GELOS_ERR_NOMEM;
        goto done;
    }
    /* 1. The plain fit of every frame, and how far each marker is from it:
     * over the take, the median residual is the set's own non-rigidity. */
    for (f = 0; f < n_frames; f++) {
        const uint8_t *v = valid + f * n;
        const double *p = obs + f * n * 3;
        size_t k = 0;
        for (j = 0; j < n; j++)
            k += v[j] != 0;
        have[f] =
            k >= 3 && gelos_rigid_fit(ref, p, v, n, r + f * 9, t + f * 3, &rms_all[f]) == GELOS_OK;
        worst[f] = 0;
        if (!have[f])
            continue;
        for (j = 0; j < n; j++) {
            double e;
            if (!v[j])
                continue;
            e = residual(ref + j * 3, p + j * 3, r + f * 9, t + f * 3);
            worst[f] = fmax(worst[f], e);
            if (k >= 4) /* three points are fitted too closely to tell */
                pool[n_pool++] = e;
        }
    }
    hs.residual_median_mm = median_of(pool, n_pool);
    hs.threshold_mm = fmax(o->floor_mm, o->scale_k * hs.residual_median_mm);
    /* 2. Frames whose fit is bad, and the markers that would mend it. */
    for (f = 0; f < n_frames; f++) {
        const uint8_t *v = valid + f * n;
        size_t k = 0;
        for (j = 0; j < n; j++)
            k += v[j] != 0;
        if (have[f] && k >= 4 && worst[f] > hs.threshold_mm)
            cand[f] = bad_markers(ref, obs + f * n * 3, v, n, k, hs.threshold_mm, o->decisive);
    }
    /* 3. Runs: an exclusion starts at a bad frame and holds while the same
     * markers still fit without them; good stretches shorter than
     * hold_frames between its bad frames keep it, a longer one ends it at
     * its last bad frame. */
    for (f = 0; f < n_frames; f++) {
        if (!have[f])
            continue;
        if (cand[f] && held && cand[f] != held &&
            still_fits_without(ref, obs + f * n * 3, valid + f * n, n, held, hs.threshold_mm))
            cand[f] = held;
        if (cand[f]) {
            if (cand[f] == held)
                for (; pending < f; pending++)
                    lo[pending] = have[pending] ? held : 0;
            held = cand[f];
            lo[f] = held;
            pending = f + 1;
            good = 0;
        } else if (held && ++good >= o->hold_frames) {
            held = 0;
        }
    }
    /* 4. The chosen frames are fitted without their markers. */
    for (f = 0; f < n_frames; f++) {
        double w, pr;
        if (lo[f] && fit_without(ref, obs + f * n * 3, valid + f * n, n, lo[f], r + f * 9,
                                 t + f * 3, &rms_all[f], &w, &pr) != GELOS_OK) {
            /* too few markers left: the plain fit stands */
            lo[f] = 0;
            gelos_rigid_fit(ref, obs + f * n * 3, valid + f * n, n, r + f * 9, t + f * 3,
                            &rms_all[f]);
        }
        if (!have[f])
            continue;
        hs.n_solved++;
        hs.rms_sum += rms_all[f];
        hs.rms_max = fmax(hs.rms_max, rms_all[f]);
        if (rms)
            rms[f] = rms_all[f];
        if (!lo[f])
            continue;
        hs.n_dropped_marker++;
        for (j = 0; j < n; j++)
            hs.n_left_out[j] += (lo[f] >> j) & 1u;
        if (f == 0 || lo[f - 1] != lo[f])
            hs.n_runs++;
    }
    hs.n_lost = n_frames - hs.n_solved;
    if (hs.n_runs) {
        size_t i = 0;
        hs.runs = gelos_calloc(hs.n_runs, sizeof *hs.runs);
        if (!hs.runs) {
            st = GELOS_ERR_NOMEM;
            goto done;
        }
        for (f = 0; f < n_frames; f++) {
            if (!lo[f])
                continue;
            if (f == 0 || lo[f - 1] != lo[f]) {
                hs.runs[i].first = f;
                hs.runs[i].markers = lo[f];
                i++;
            }
            hs.runs[i - 1].length++;
        }
    }
    if (left_out)
        memcpy(left_out, lo, n_frames * sizeof *lo);
done:
    gelos_free(pool);
    gelos_free(worst);
    gelos_free(rms_all);
    gelos_free(cand);
    gelos_free(lo);
    if (st == GELOS_OK && stats)
        *stats = hs;
    else
        gelos_headpose_stats_free(&hs);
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

gelos_status gelos_ingest_canonical(const gelos_markerset *ms, const gelos_take *raw,
                                    gelos_take *out, gelos_headpose_stats *stats, gelos_diag *d)
{
    long *face_idx = NULL, *head_idx = NULL;
    double *ref = NULL, *obs = NULL, *fit_r = NULL, *fit_t = NULL;
    uint8_t *valid = NULL, *fit_have = NULL;
    size_t i, f, j, n_head_seen = 0, nh = ms->n_head ? ms->n_head : 1,
                    nf = raw->n_frames ? raw->n_frames : 1;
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
    if (!from_rigid_body) {
        size_t nfh;
        if (n_head_seen < 3) {
            st = gelos_diag_set(
                d, GELOS_ERR_NOT_FOUND, raw->name, 0, 0, -1,
                "no head pose: the file has no rigid body and only %zu of the %zu head "
                "markers of marker set '%s' (at least 3 are needed)",
                n_head_seen, ms->n_head, ms->name);
            goto fail;
        }
        st = head_reference(ms, raw, head_idx, face_idx, ref, level, d);
        if (st)
            goto fail;
        /* the whole take at once: which markers to trust is a take-level choice */
        if (gelos_mul_overflow(nf, nh, &nfh)) {
            st = gelos_diag_set(d, GELOS_ERR_NOMEM, raw->name, 0, 0, -1, "out of memory");
            goto fail;
        }
        obs = gelos_mallocarray(nfh, 3 * sizeof *obs);
        valid = gelos_calloc(nfh, sizeof *valid);
        fit_r = gelos_mallocarray(nf, 9 * sizeof *fit_r);
        fit_t = gelos_mallocarray(nf, 3 * sizeof *fit_t);
        fit_have = gelos_calloc(nf, sizeof *fit_have);
        if (!obs || !valid || !fit_r || !fit_t || !fit_have) {
            st = gelos_diag_set(d, GELOS_ERR_NOMEM, raw->name, 0, 0, -1, "out of memory");
            goto fail;
        }
        for (f = 0; f < raw->n_frames; f++)
            for (j = 0; j < ms->n_head; j++) {
                size_t k = f * ms->n_head + j;
                valid[k] = head_idx[j] >= 0 && raw->mask[f * raw->n_markers + (size_t)head_idx[j]];
                if (valid[k])
                    memcpy(obs + k * 3, gelos_take_xyz(raw, f, (size_t)head_idx[j]),
                           3 * sizeof(double));
            }
        st = gelos_headpose_fit_take(ref, ms->n_head, obs, valid, raw->n_frames, NULL, fit_r, fit_t,
                                     NULL, fit_have, NULL, &hs);
        if (st) {
            gelos_diag_set(d, st, raw->name, 0, 0, -1, "%s",
                           st == GELOS_ERR_NOMEM ? "out of memory" : "head pose fit failed");
            goto fail;
        }
    }
    st = gelos_take_alloc(out, raw->n_frames, ms->n_face, 1);
    if (st) {
        gelos_diag_set(d, st, raw->name, 0, 0, -1, "out of memory");
        goto fail;
    }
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

    for (f = 0; f < raw->n_frames; f++) {
        double r[9], t[3], q[4];
        int have = 0;
        if (from_rigid_body) {
            if (raw->head_mask[f]) {
                memcpy(q, raw->head_quat + f * 4, sizeof q);
                memcpy(t, raw->head_pos + f * 3, sizeof t);
                gelos_quat_to_matrix(q, r);
                have = 1;
            }
        } else if (fit_have[f]) {
            memcpy(r, fit_r + f * 9, sizeof r);
            memcpy(t, fit_t + f * 3, sizeof t);
            gelos_matrix_to_quat(r, q);
            have = 1;
        }
        if (!have) {
            if (from_rigid_body)
                hs.n_lost++;
            continue; /* pose unknown: the face cannot be put in the head frame */
        }
        {
            /* pose in the levelled lab: R' = L R, t' = L t */
            double rl[9], tl[3];
            int a, b;
            for (a = 0; a < 3; a++) {
                tl[a] = level[a * 3] * t[0] + level[a * 3 + 1] * t[1] + level[a * 3 + 2] * t[2];
                for (b = 0; b < 3; b++)
                    rl[a * 3 + b] = level[a * 3] * r[b] + level[a * 3 + 1] * r[3 + b] +
                                    level[a * 3 + 2] * r[6 + b];
            }
            gelos_matrix_to_quat(rl, q);
            gelos_take_set_head(out, f, q, tl);
        }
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
            /* p_head = R^T (p_lab - t) */
            ph[0] = r[0] * v[0] + r[3] * v[1] + r[6] * v[2];
            ph[1] = r[1] * v[0] + r[4] * v[1] + r[7] * v[2];
            ph[2] = r[2] * v[0] + r[5] * v[1] + r[8] * v[2];
            gelos_take_set_sample(out, f, i, ph,
                                  raw->flags[k] ? raw->flags[k] : GELOS_SAMPLE_OBSERVED);
        }
    }
    if (stats)
        *stats = hs;
    else
        gelos_headpose_stats_free(&hs);
    st = GELOS_OK;
    goto done;
nomem:
    st = gelos_diag_set(d, GELOS_ERR_NOMEM, raw->name, 0, 0, -1, "out of memory");
fail:
    gelos_take_free(out);
    gelos_headpose_stats_free(&hs);
done:
    gelos_free(face_idx);
    gelos_free(head_idx);
    gelos_free(ref);
    gelos_free(obs);
    gelos_free(valid);
    gelos_free(fit_r);
    gelos_free(fit_t);
    gelos_free(fit_have);
    return st;
}
