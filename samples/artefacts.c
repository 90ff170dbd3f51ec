/* What an optical capture system does to clean trajectories.
 *
 * Applied in this order to a copy of the clean take (lab frame):
 *  1. sensor noise: Gaussian, the session's sigma (0.1-0.3 mm) on every
 *     coordinate of every marker; the rigid-body pose jitters by 0.05 mm and
 *     0.02 degrees (not listed: it is below any detector's threshold);
 *  2. swaps (~1 utterance in 8): two neighbouring markers trade identities
 *     for 5-60 frames, as when a labeller mixes up close markers;
 *  3. dropouts: markers of the lips and mouth corners while the mouth is
 *     wide open, eyelids while they squint — occlusion by the lips and
 *     cheeks — lasting 1-200 frames (lognormal, median ~14), and short
 *     scattered ones (1-8 frames) on any face marker anywhere;
 *  4. whole face lost (~1 utterance in 10): every face marker missing for
 *     1-12 frames (a hand in front of the face); the headband stays;
 *  5. spikes (Poisson, mean 0.6 per utterance): a 5-30 mm jump of one marker
 *     for 1-3 frames, only where the marker is present.
 * Nothing but noise touches the 11 frames around a session's neutral
 * frame. Dropouts of one marker never overlap, so the missing cells of the
 * observed take are exactly the union of the dropout and face-lost records.
 */
#include <math.h>
#include <string.h>

#include "synth_internal.h"

const char *synth_art_kind_name(synth_art_kind k)
{
    switch (k) {
    case ART_NOISE:
        return "noise";
    case ART_DROPOUT:
        return "dropout";
    case ART_SPIKE:
        return "spike";
    case ART_SWAP:
        return "swap";
    case ART_FACE_LOST:
        return "face_lost";
    }
    return "?";
}

void synth_artefacts_free(synth_artefacts *A)
{
    if (!A)
        return;
    gelos_free(A->a);
    memset(A, 0, sizeof *A);
}

static gelos_status push(synth_artefacts *A, synth_art_kind kind, int m1, int m2, size_t first,
                         size_t len, double mag)
{
    if (A->n == A->cap) {
        synth_artefact *na = gelos_grow(A->a, &A->cap, A->cap + 1, sizeof *na, 32);
        if (!na)
            return GELOS_ERR_NOMEM;
        A->a = na;
    }
    A->a[A->n].kind = kind;
    A->a[A->n].m1 = m1;
    A->a[A->n].m2 = m2;
    A->a[A->n].first = first;
    A->a[A->n].len = len;
    A->a[A->n].magnitude = mag;
    A->n++;
    return GELOS_OK;
}

/* face marker indices (face_model.c order) */
enum {
    EYE_UL = 8,
    EYE_LL = 9,
    EYE_UR = 10,
    EYE_LR = 11,
    NOSTRIL_L = 16,
    CHEEK_R = 19,
    NASOLAB_L = 20,
    NASOLAB_R = 21,
    LIP_UL = 22,
    LIP_U = 23,
    LIP_UR = 24,
    CORNER_L = 25,
    CORNER_R = 26,
    LIP_LL = 27,
    LIP_L = 28,
    LIP_LR = 29,
    CHIN = 31,
    BROW_IL = 2,
    BROW_ML = 3
};

static const int swap_pairs[][2] = {
    {LIP_LL, LIP_L},      {LIP_L, LIP_LR},   {LIP_UL, LIP_U},    {CORNER_L, LIP_LL},
    {EYE_UL, EYE_LL},     {EYE_UR, EYE_LR},  {BROW_IL, BROW_ML}, {NOSTRIL_L, NASOLAB_L},
    {CHEEK_R, NASOLAB_R}, {CORNER_R, LIP_UR}};

static const int lip_markers[] = {LIP_UL, LIP_U, LIP_UR, CORNER_L, CORNER_R,
                                  LIP_LL, LIP_L, LIP_LR, CHIN};
static const int lid_markers[] = {EYE_UL, EYE_LL, EYE_UR, EYE_LR};

static int near_neutral(const synth_utt *u, size_t first, size_t len)
{
    long nf = u->neutral_frame;
    return nf >= 0 && (long)(first + len) > nf - 5 && (long)first <= nf + 5;
}

/* Start a dropout of marker m at `first`, at most `len` frames, stopping
 * before any sample that is already missing. */
static gelos_status dropout(gelos_take *obs, synth_artefacts *A, const synth_utt *u, int m,
                            size_t first, size_t len)
{
    size_t f, n = obs->n_frames, got = 0;
    if (first >= n || near_neutral(u, first, len))
        return GELOS_OK;
    if (first + len > n)
        len = n - first;
    for (f = first; f < first + len; f++) {
        if (!obs->mask[f * obs->n_markers + (size_t)m])
            break;
        got++;
    }
    if (got == 0)
        return GELOS_OK;
    if (u->neutral_frame >= 0 && first < (size_t)u->neutral_frame &&
        first + got > (size_t)u->neutral_frame - 5)
        got = (size_t)u->neutral_frame - 5 - first;
    if (got == 0)
        return GELOS_OK;
    for (f = first; f < first + got; f++)
        gelos_take_clear_sample(obs, f, (size_t)m);
    return push(A, ART_DROPOUT, m, -1, first, got, 0.0);
}

static size_t dropout_len(synth_rng *r)
{
    double l = synth_rng_lognormal(r, 25.0, 1.0);
    return (size_t)synth_clamp(floor(l), 1.0, 200.0);
}

/* What a capture system knows of a take: no blinks (events), none of the
 * generator's metadata and no neutral frame. */
static void strip_metadata(gelos_take *obs)
{
    size_t k;
    for (k = 0; k < obs->n_events; k++) {
        gelos_free(obs->events[k].label);
        gelos_free(obs->events[k].context);
    }
    gelos_free(obs->events);
    obs->events = NULL;
    obs->n_events = 0;
    for (k = 0; k < obs->n_meta; k++) {
        gelos_free(obs->meta[k].key);
        gelos_free(obs->meta[k].value);
    }
    gelos_free(obs->meta);
    obs->meta = NULL;
    obs->n_meta = 0;
    obs->neutral_frame = -1;
}

/* 1. noise: the session's sigma on every marker coordinate, 0.05 mm and
 * 0.02 degrees on the rigid-body pose; every sample flagged observed. */
static gelos_status add_noise(const synth_session *ss, const gelos_take *clean, gelos_take *obs,
                              synth_artefacts *A, synth_rng *r)
{
    size_t n = clean->n_frames, nm = clean->n_markers, f, m, k;
    for (f = 0; f < n; f++) {
        double q[4], pos[3], dq[4], qq[4], e[3];
        for (m = 0; m < nm; m++) {
            double *x = gelos_take_xyz(obs, f, m);
            for (k = 0; k < 3; k++)
                x[k] += ss->noise_mm * synth_rng_normal(r);
            obs->flags[f * nm + m] = GELOS_SAMPLE_OBSERVED;
        }
        for (k = 0; k < 3; k++) {
            pos[k] = clean->head_pos[f * 3 + k] + 0.05 * synth_rng_normal(r);
            e[k] = 0.02 * synth_rng_normal(r);
        }
        gelos_euler_to_quat(e, dq);
        memcpy(q, clean->head_quat + f * 4, sizeof q);
        gelos_quat_mul(q, dq, qq);
        gelos_take_set_head(obs, f, qq, pos);
    }
    return push(A, ART_NOISE, -1, -1, 0, n, ss->noise_mm);
}

/* 2. swaps: in ~1 utterance in 8, one neighbouring pair of swap_pairs
 * trades places for 5-60 frames; the record's magnitude is their mean
 * distance. */
static gelos_status add_swap(const synth_utt *u, gelos_take *obs, synth_artefacts *A, synth_rng *r)
{
    size_t n = obs->n_frames, f, k;
    if (synth_rng_uniform(r) < 0.125 && n > 80) {
        size_t which = synth_rng_below(r, sizeof swap_pairs / sizeof swap_pairs[0]);
        int a = swap_pairs[which][0], b = swap_pairs[which][1];
        size_t len = 5 + synth_rng_below(r, 56), first = synth_rng_below(r, n - len);
        double dist = 0;
        if (!near_neutral(u, first, len)) {
            for (f = first; f < first + len; f++) {
                double *xa = gelos_take_xyz(obs, f, (size_t)a),
                       *xb = gelos_take_xyz(obs, f, (size_t)b);
                double t[3], dd = 0;
                memcpy(t, xa, sizeof t);
                memcpy(xa, xb, sizeof t);
                memcpy(xb, t, sizeof t);
                for (k = 0; k < 3; k++)
                    dd += (xa[k] - xb[k]) * (xa[k] - xb[k]);
                dist += sqrt(dd);
            }
            return push(A, ART_SWAP, a, b, first, len, dist / (double)len);
        }
    }
    return GELOS_OK;
}

/* 3. dropouts: lips while the jaw latent is open, lids while the smile
 * latents squint (occlusion while laughing), and scattered short ones on
 * any face marker. */
static gelos_status add_dropouts(const synth_utt *u, const synth_latents *L, gelos_take *obs,
                                 synth_artefacts *A, synth_rng *r)
{
    size_t n = obs->n_frames, f, k;
    gelos_status st;
    for (f = 0; f < n; f++) {
        const double *lat = &L->lat[f * LAT_COUNT];
        double open = synth_clamp((lat[LAT_JAW] - 0.7) / 0.5, 0.0, 1.0);
        double squint =
            synth_clamp((0.5 * (lat[LAT_SMILE_L] + lat[LAT_SMILE_R]) - 0.8) / 0.3, 0.0, 1.0);
        if (open > 0)
            for (k = 0; k < sizeof lip_markers / sizeof lip_markers[0]; k++)
                if (synth_rng_uniform(r) < 0.0025 * open) {
                    st = dropout(obs, A, u, lip_markers[k], f, dropout_len(r));
                    if (st != GELOS_OK)
                        return st;
                }
        if (squint > 0)
            for (k = 0; k < sizeof lid_markers / sizeof lid_markers[0]; k++)
                if (synth_rng_uniform(r) < 0.0015 * squint) {
                    st = dropout(obs, A, u, lid_markers[k], f, dropout_len(r));
                    if (st != GELOS_OK)
                        return st;
                }
        if (synth_rng_uniform(r) < 0.0006) {
            int mm = (int)synth_rng_below(r, (size_t)GELOS_SYNTH_N_FACE);
            st = dropout(obs, A, u, mm, f, 1 + synth_rng_below(r, 8));
            if (st != GELOS_OK)
                return st;
        }
    }
    return GELOS_OK;
}

/* 4. whole face lost: in ~1 utterance in 10, every face marker missing for
 * 1-12 frames. */
static gelos_status lose_face(const synth_utt *u, gelos_take *obs, synth_artefacts *A, synth_rng *r)
{
    size_t n = obs->n_frames, f, m;
    if (synth_rng_uniform(r) < 0.1 && n > 30) {
        size_t len = 1 + synth_rng_below(r, 12), first = synth_rng_below(r, n - len);
        if (!near_neutral(u, first, len)) {
            for (f = first; f < first + len; f++)
                for (m = 0; m < (size_t)GELOS_SYNTH_N_FACE; m++)
                    gelos_take_clear_sample(obs, f, m);
            return push(A, ART_FACE_LOST, -1, -1, first, len, 0.0);
        }
    }
    return GELOS_OK;
}

/* 5. spikes: a Poisson count (mean 0.6, at most 10) of 5-30 mm jumps of
 * one face marker for 1-3 frames, kept only where the marker is present
 * throughout. */
static gelos_status add_spikes(const synth_utt *u, gelos_take *obs, synth_artefacts *A,
                               synth_rng *r)
{
    size_t n = obs->n_frames, nm = obs->n_markers, f, k;
    double lambda = 0.6, pk = exp(-lambda), cum = pk, x = synth_rng_uniform(r);
    unsigned count = 0;
    gelos_status st;
    while (x > cum && count < 10) {
        count++;
        pk *= lambda / count;
        cum += pk;
    }
    while (count--) {
        int mm = (int)synth_rng_below(r, (size_t)GELOS_SYNTH_N_FACE);
        size_t len = 1 + synth_rng_below(r, 3), first = synth_rng_below(r, n > len ? n - len : 1);
        double dir[3], nrm, mag = synth_rng_range(r, 5.0, 30.0);
        int ok = !near_neutral(u, first, len) && first + len <= n;
        do {
            for (k = 0; k < 3; k++)
                dir[k] = synth_rng_normal(r);
            nrm = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
        } while (nrm < 1e-6);
        for (f = first; ok && f < first + len; f++)
            if (!obs->mask[f * nm + (size_t)mm])
                ok = 0;
        if (!ok)
            continue;
        for (f = first; f < first + len; f++) {
            double *xx = gelos_take_xyz(obs, f, (size_t)mm);
            for (k = 0; k < 3; k++)
                xx[k] += mag * dir[k] / nrm;
        }
        st = push(A, ART_SPIKE, mm, -1, first, len, mag);
        if (st != GELOS_OK)
            return st;
    }
    return GELOS_OK;
}

/* The stages in the order the file's opening comment lists, all drawing
 * from one random stream per utterance. */
gelos_status synth_observe(const synth_plan *p, size_t ui, const synth_latents *L,
                           const gelos_take *clean, gelos_take *obs, synth_artefacts *A)
{
    const synth_utt *u = &p->utt[ui];
    const synth_session *ss = &p->sess[u->session - 1];
    synth_rng r;
    gelos_status st;

    memset(A, 0, sizeof *A);
    st = gelos_take_copy(obs, clean);
    if (st != GELOS_OK)
        return st;
    strip_metadata(obs);
    synth_rng_seed(&r, p->opts.seed, u->stream + 0x5A5A0000ull);
    if ((st = add_noise(ss, clean, obs, A, &r)) != GELOS_OK ||
        (st = add_swap(u, obs, A, &r)) != GELOS_OK ||
        (st = add_dropouts(u, L, obs, A, &r)) != GELOS_OK ||
        (st = lose_face(u, obs, A, &r)) != GELOS_OK || (st = add_spikes(u, obs, A, &r)) != GELOS_OK)
        return st;
    return GELOS_OK;
}
