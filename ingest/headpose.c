/* Head pose and the head frame.
 *
 * The pose of a frame is the rigid transform taking the head markers'
 * reference positions (head frame) onto their observed lab positions,
 * solved in the least-squares sense (Kabsch: SVD of the 3x3 cross-covariance
 * with LAPACK, a reflection corrected through det). One marker knocked off
 * its place (a swap, a reflection mistaken for a marker) must not tilt the
 * head: with 4 or more markers, when the worst residual exceeds the
 * tolerance, each marker is left out in turn and the best fit kept.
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
                                    size_t n, double tol_mm, double r[9], double t[3],
                                    double *rms, long *dropped)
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
    /* A bad marker can hide in a fit of all of them (the rotation absorbs
     * part of its error), so each one is predicted from the others. Among
     * the markers predicted beyond tol_mm while the others agree within it,
     * the one whose removal leaves the tightest fit is left out (with four
     * markers, leaving out a good one can also leave a fit within tol_mm). */
    if (k >= 4) {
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

/* The lab's vertical axis: the take's "lab_up" metadata ("+Y", "-Z", ...)
 * when a reader or the user set it, else the axis along which the head
 * markers lie furthest from the origin on average — capture volumes put
 * their origin on the floor, so a head is metres up and a few decimetres
 * aside. axis 0..2, sign +1/-1. */
static void lab_up(const gelos_take *raw, const long *head_idx, size_t n_head, int *axis, double *sign)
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
    return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, raw->name, 0, 0, -1,
                          "no frame shows every head marker together with the face, so the head "
                          "frame cannot be set (give their positions in the marker set with '@ X Y Z')");
}

gelos_status gelos_ingest_canonical(const gelos_markerset *ms, const gelos_take *raw,
                                    gelos_take *out, gelos_headpose_stats *stats, gelos_diag *d)
{
    long *face_idx = NULL, *head_idx = NULL;
    double *ref = NULL, *obs = NULL;
    uint8_t valid[GELOS_HEADPOSE_MAX_MARKERS];
    size_t i, f, j, n_head_seen = 0;
    gelos_status st;
    gelos_headpose_stats hs;
    int from_rigid_body;
    /* The capture's lab turned so that Y is up and the subject faces +Z at
     * the reference frame (the identity when the lab already is gelos's). */
    double level[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    memset(out, 0, sizeof *out);
    memset(&hs, 0, sizeof hs);
    if (ms->n_head > GELOS_HEADPOSE_MAX_MARKERS)
        return gelos_diag_set(d, GELOS_ERR_RANGE, ms->name, 0, 0, -1,
                              "%zu head markers; at most %d are supported", ms->n_head,
                              GELOS_HEADPOSE_MAX_MARKERS);
    face_idx = gelos_calloc(ms->n_face, sizeof *face_idx);
    head_idx = gelos_calloc(ms->n_head ? ms->n_head : 1, sizeof *head_idx);
    ref = gelos_calloc(ms->n_head ? ms->n_head * 3 : 1, sizeof *ref);
    obs = gelos_calloc(ms->n_head ? ms->n_head * 3 : 1, sizeof *obs);
    if (!face_idx || !head_idx || !ref || !obs) {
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
        if (n_head_seen < 3) {
            st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, raw->name, 0, 0, -1,
                                "no head pose: the file has no rigid body and only %zu of the %zu head "
                                "markers of marker set '%s' (at least 3 are needed)",
                                n_head_seen, ms->n_head, ms->name);
            goto fail;
        }
        st = head_reference(ms, raw, head_idx, face_idx, ref, level, d);
        if (st)
            goto fail;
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
    if (gelos_take_set_str(&out->name, raw->name) || gelos_take_set_str(&out->session, raw->session) ||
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
        double r[9], t[3], q[4], rms = 0;
        long dropped = -1;
        int have = 0;
        if (from_rigid_body) {
            if (raw->head_mask[f]) {
                memcpy(q, raw->head_quat + f * 4, sizeof q);
                memcpy(t, raw->head_pos + f * 3, sizeof t);
                gelos_quat_to_matrix(q, r);
                have = 1;
            }
        } else {
            size_t k = 0;
            for (j = 0; j < ms->n_head; j++) {
                valid[j] = head_idx[j] >= 0 && raw->mask[f * raw->n_markers + (size_t)head_idx[j]];
                if (valid[j])
                    memcpy(obs + j * 3, gelos_take_xyz(raw, f, (size_t)head_idx[j]), 3 * sizeof(double));
                k += valid[j];
            }
            if (k >= 3 && gelos_rigid_fit_robust(ref, obs, valid, ms->n_head, GELOS_HEADPOSE_TOL_MM, r,
                                                 t, &rms, &dropped) == GELOS_OK) {
                gelos_matrix_to_quat(r, q);
                have = 1;
                hs.n_solved++;
                hs.rms_sum += rms;
                if (rms > hs.rms_max)
                    hs.rms_max = rms;
                hs.n_dropped_marker += dropped >= 0;
            }
        }
        if (!have) {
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
            gelos_take_set_sample(out, f, i, ph, raw->flags[k] ? raw->flags[k] : GELOS_SAMPLE_OBSERVED);
        }
    }
    if (stats)
        *stats = hs;
    gelos_free(face_idx);
    gelos_free(head_idx);
    gelos_free(ref);
    gelos_free(obs);
    return GELOS_OK;
nomem:
    st = gelos_diag_set(d, GELOS_ERR_NOMEM, raw->name, 0, 0, -1, "out of memory");
fail:
    gelos_take_free(out);
    gelos_free(face_idx);
    gelos_free(head_idx);
    gelos_free(ref);
    gelos_free(obs);
    return st;
}
