/* One take: repair (swaps, spikes, gaps), the neutral face of a set of
 * takes, and normalisation (paper §3: the neutral face is subtracted from
 * the face markers and the head translations, not from the rotations; the
 * rotations are scaled once so their range matches the translations'). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "clean_internal.h"
#include "gelos_text.h"

void gelos_clean_take_report_free(gelos_clean_take_report *r)
{
    if (!r)
        return;
    gelos_artefact_list_free(&r->spikes);
    gelos_artefact_list_free(&r->swaps);
    memset(r, 0, sizeof *r);
}

void gelos_neutral_free(gelos_neutral *n)
{
    if (!n)
        return;
    gelos_free(n->session);
    gelos_free(n->take);
    gelos_free(n->face);
    memset(n, 0, sizeof *n);
}

static double missing_share(const gelos_take *t, const gelos_face_model *m)
{
    size_t f, s, n = 0, miss = 0;
    for (f = 0; f < t->n_frames; f++)
        for (s = 0; s < (m ? m->n_mod : t->n_markers); s++) {
            size_t mk = m ? m->mod[s] : s;
            n++;
            miss += !t->mask[cl_idx(t, f, mk)];
        }
    return n ? (double)miss / (double)n : 0.0;
}

gelos_status gelos_clean_take(gelos_take *t, const gelos_clean_opts *o,
                              const gelos_face_model *model, gelos_clean_take_report *r,
                              gelos_diag *d)
{
    gelos_clean_opts def;
    gelos_clean_take_report local;
    gelos_face_model *own = NULL;
    gelos_status st;
    size_t i;
    if (!o) {
        gelos_clean_opts_default(&def);
        o = &def;
    }
    if (!r)
        r = &local;
    memset(r, 0, sizeof *r);
    if (!t)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "gelos_clean_take: NULL take");
    if (gelos_take_count_missing(t) == 0 && !o->detect_spikes && !o->detect_swaps)
        goto done_ok;
    if (!model) {
        const gelos_take *one = t;
        st = gelos_face_model_learn(&one, 1, o, &own, d);
        if (st)
            goto fail;
        model = own;
    }
    r->missing_before = missing_share(t, model);
    if (o->detect_swaps && (st = gelos_swaps_repair(t, model, o, &r->swaps, d)) != GELOS_OK)
        goto fail;
    if (o->detect_spikes && (st = gelos_spikes_remove(t, o, &r->spikes, d)) != GELOS_OK)
        goto fail;
    if (own && (r->swaps.n || r->spikes.n)) {
        /* learn again from the repaired frames */
        const gelos_take *one = t;
        gelos_face_model_free(own);
        own = NULL;
        st = gelos_face_model_learn(&one, 1, o, &own, d);
        if (st)
            goto fail;
        model = own;
    }
    st = cl_fill(t, o, GELOS_FILL_AUTO, model, NULL, &r->fill, d);
    if (st)
        goto fail;
    /* a spike that could not be refilled is a missing sample to review */
    for (i = 0; i < t->n_frames * t->n_markers; i++)
        if (!t->mask[i] && (t->flags[i] & GELOS_SAMPLE_SPIKE))
            t->flags[i] = GELOS_SAMPLE_REVIEW;
    r->missing_after = missing_share(t, model);
    if (r->missing_before > o->review_missing) {
        r->review = 1;
        gelos_snprintf_c(r->review_reason, sizeof r->review_reason,
                         "%.1f%% of the face samples were missing", 100.0 * r->missing_before);
    } else if (r->missing_after > o->review_left) {
        r->review = 1;
        gelos_snprintf_c(r->review_reason, sizeof r->review_reason,
                         "%.1f%% of the face samples are still missing", 100.0 * r->missing_after);
    }
    if (r->review && gelos_take_set_meta(t, "clean.review", r->review_reason) != GELOS_OK) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto fail;
    }
done_ok:
    gelos_face_model_free(own);
    if (r == &local)
        gelos_clean_take_report_free(r);
    return GELOS_OK;
fail:
    gelos_face_model_free(own);
    gelos_clean_take_report_free(r);
    return st;
}

gelos_status gelos_clean_normalize_take(gelos_take *t, const gelos_neutral *n, double rot_scale,
                                        gelos_diag *d)
{
    size_t f, m, k;
    char buf[64];
    if (!t || !n || !n->face || n->n_markers != t->n_markers)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "the neutral face does not match the take's markers");
    if (!(rot_scale > 0) || !isfinite(rot_scale))
        return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1, "rotation scale %g", rot_scale);
    if (t->has_head)
        for (f = 0; f < t->n_frames; f++) {
            const double *e = t->head_euler + f * 3;
            if (!t->head_mask[f])
                continue;
            if (fabs(e[1] * rot_scale) >= 90.0 || fabs(e[0] * rot_scale) > 180.0 ||
                fabs(e[2] * rot_scale) > 180.0)
                return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1,
                                      "take %s frame %zu: the head rotation (%.1f, %.1f, %.1f) "
                                      "scaled by %.3f leaves the Euler range",
                                      t->name ? t->name : "", f, e[0], e[1], e[2], rot_scale);
        }
    for (f = 0; f < t->n_frames; f++)
        for (m = 0; m < t->n_markers; m++) {
            double *p;
            if (!t->mask[cl_idx(t, f, m)])
                continue;
            p = gelos_take_xyz(t, f, m);
            for (k = 0; k < 3; k++)
                p[k] -= n->face[m * 3 + k];
        }
    if (t->has_head)
        for (f = 0; f < t->n_frames; f++) {
            double e[3], q[4], pos[3];
            if (!t->head_mask[f])
                continue;
            for (k = 0; k < 3; k++) {
                e[k] = t->head_euler[f * 3 + k] * rot_scale;
                pos[k] = t->head_pos[f * 3 + k] - n->head_pos[k];
            }
            gelos_euler_to_quat(e, q);
            gelos_take_set_head(t, f, q, pos);
        }
    gelos_fmt_double_g(buf, sizeof buf, rot_scale, 17);
    if (gelos_take_set_meta(t, "clean.face", "delta") != GELOS_OK ||
        gelos_take_set_meta(t, "clean.rotation_scale", buf) != GELOS_OK ||
        gelos_take_set_meta(t, "clean.neutral_session", n->session ? n->session : "") != GELOS_OK)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    return GELOS_OK;
}
