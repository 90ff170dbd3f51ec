/* gelos — hmm: laughter generation from a trained corpus (Çakmak & Dutoit,
 * sections 4.2, 5 and 6): a face sequence such as A-B-A becomes face
 * marker trajectories, head motion and eye blinks.
 *
 * Public stages, each callable alone:
 *
 *   gelos_laugh_models_load   CORPUS/models/{face,head}/voice.gelos, the PCA
 *                             models of CORPUS/segment/, CORPUS/clean/neutral.json,
 *                             CORPUS/models/blinks.json (optional)
 *   gelos_laugh_face_parse    "A-B-A" -> face classes
 *   gelos_laugh_face_labels   classes (+ times) -> face full-context labels
 *   gelos_laugh_head_labels   the face's classes and generated lengths ->
 *                             head full-context labels with times: N
 *                             oscillation units per B at the head model's
 *                             duration means, from the B's onset (as
 *                             annotate found them in the corpus), neutral
 *                             units around them
 *   gelos_laugh_head_ramps    the head's state durations -> the neutral's
 *                             states next to a laugh long enough to carry
 *                             the head into and out of it
 *   gelos_laugh_synthesize    generated face and head PCs -> takes: inverse
 *                             PCA, head rotations un-scaled, the session's
 *                             neutral face and head position added back,
 *                             blinks written into the upper eyelids, the
 *                             face carried by the head into the lab frame
 *
 * gelos_laugh_generate runs them with gelos_generate (hmm/gelos_generate.h)
 * for the face and the head; the face's durations follow the request (the
 * model's means, a total length, hts_engine's -r speed, or label times),
 * the head's are always imposed as label times (-vp): its laughs are
 * placed by the face's B segments.
 *
 * Head PC1: annotate orients it along head pitch before training (the
 * sign is in CORPUS/hts/report.json, "head_sign"), so the head model's
 * PC1 is sign x the PCA's; synthesis multiplies it back. Without the
 * report the sign is that of PC1's pitch loading, which is the same: the
 * covariance of PC1 with pitch over the frames the PCA was fitted on is
 * its variance times that loading (divided by the pitch scale).
 */
#ifndef GELOS_LAUGH_H
#define GELOS_LAUGH_H

#include "gelos_core.h"
#include "gelos_generate.h"
#include "gelos_hmm.h"
#include "gelos_htk.h"
#include "gelos_neutral.h"
#include "gelos_pca.h"
#include "gelos_take.h"
#include "gelos_voice.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Everything generation reads from a corpus. Plain struct; release with
 * gelos_laugh_models_free. */
typedef struct gelos_laugh_models {
    gelos_voice face, head;
    gelos_pca_model pca_face, pca_head;
    gelos_neutral_file neutral;
    int has_blinks;
    gelos_blink_model blinks;
    int head_sign; /* +1 / -1 applied to the head model's PC1 */
} gelos_laugh_models;

GELOS_API void gelos_laugh_models_init(gelos_laugh_models *m);
GELOS_API void gelos_laugh_models_free(gelos_laugh_models *m);

/* Load from a corpus folder. GELOS_ERR_NOT_FOUND naming the file when a
 * part is missing (models/face/voice.gelos, models/head/voice.gelos,
 * segment/pca_face.txt, segment/pca_head.txt, clean/neutral.json; the
 * blink model is optional), the readers' errors for a broken one, and
 * GELOS_ERR_INVALID when the parts disagree (a voice with more PCs than its
 * PCA model, face dimensions other than 3 per neutral marker or named
 * differently, a head model of other than 6 dimensions, voices at
 * different frame rates). `m` is overwritten and left empty on failure. */
GELOS_API gelos_status gelos_laugh_models_load(const char *corpus_dir, gelos_laugh_models *m,
                                               gelos_diag *d);

/* Face classes of a sequence "A-B-A" (classes A, B, C separated by '-',
 * blanks around them allowed): *cls a fresh array of *n (gelos_free).
 * GELOS_ERR_INVALID naming the position of an unknown class or an empty
 * sequence. */
GELOS_API gelos_status gelos_laugh_face_parse(const char *seq, int **cls, size_t *n, gelos_diag *d);

/* Face full-context labels of cls[n] into `lab` (overwritten). With
 * `times` (NULL: none), a label file of n segments whose labels are the
 * same classes (mono A/B/C or full-context L-C+R): their times are copied.
 * GELOS_ERR_INVALID when its length or a class differ (d names the line). */
GELOS_API gelos_status gelos_laugh_face_labels(const int *cls, size_t n, const gelos_htk_lab *times,
                                               gelos_htk_lab *lab, gelos_diag *d);

/* Head labels for a face of face_cls[n_face] whose labels last
 * face_frames[n_face] frames, into `lab` (overwritten) with times at the
 * head voice's frame rate:
 *  - without `given`: a neutral unit over every stretch of non-B labels,
 *    n_osc oscillation units over every B label (n_osc 0: as many as the
 *    model's mean oscillation fits, at least 1); N >= 5 labelled as the
 *    corpus labels them (@P_5);
 *  - with `given` (mono neutral/osc or full-context head labels): used
 *    as they are; with times on every label those are the times (their end
 *    must be the face's end), without times the oscillation runs are placed
 *    into the B labels in order, which must match (a neutral unit per
 *    non-B stretch, at least one osc per B).
 * Placement, as annotate labelled the corpus (its units start about where
 * the face's B does and stop well before its end; the B does not bound
 * them): a B's oscillations last their model length (each state its
 * duration mean, rounded, at least a frame) from the B's onset on. When
 * that is longer than the B they are centred on it and reach up to 0.15 s
 * into the neutral on either side (half of a neutral between two laughs
 * each, leaving it its states), and only past that are they squeezed
 * together to fit (rounded at the cumulated boundaries, at least one frame
 * per state). A B at the start or the end of the sequence, with no
 * neutral on that side, is filled from that side. Errors:
 * GELOS_ERR_FORMAT naming a given label that is neither; GELOS_ERR_INVALID
 * for given units that do not match the face; GELOS_ERR_RANGE when a B or a
 * neutral stretch is shorter than its units' states. */
GELOS_API gelos_status gelos_laugh_head_labels(const gelos_voice *head, const int *face_cls,
                                               const size_t *face_frames, size_t n_face,
                                               unsigned n_osc, const gelos_htk_lab *given,
                                               gelos_htk_lab *lab, gelos_diag *d);

/* Between gelos_gen_durations and gelos_gen_frames of the head, before
 * gelos_laugh_head_warp. The states of a neutral label that carry PC1
 * into a following laugh (its last ones) or out of a preceding one (its
 * first ones) are those, from that edge inwards, whose Δ mean is more than
 * one standard deviation from 0, all of one sign. When their Δ means times
 * their frames fall short of the step between the statics they join (the
 * state past them, the oscillation's edge state), they are lengthened by
 * that ratio, up to leaving the label's other states a frame each, and
 * those share the rest as gelos_gen_durations shares a label's frames.
 *
 * Why: with too short a ramp MLPG starts the return early and the
 * minimum where the last oscillation meets the neutral (or the first one
 * its neutral) is smoothed away. On a corpus whose tree gives the neutral
 * one model before and after laughs (the 12-take fixture: x^x-neutral+osc
 * and osc^osc-neutral+x share every leaf) the ramp states' durations
 * blend the fall into a laugh with the flat end of a take: 12.7 frames at
 * -1.2 per frame for a step of 39.6 there. lab: the labels of the state
 * stage. Only g->dur changes; label lengths stay. GELOS_ERR_INVALID
 * without the duration stage, GELOS_ERR_NOMEM. */
GELOS_API gelos_status gelos_laugh_head_ramps(const gelos_htk_lab *lab, gelos_gen *g,
                                              gelos_diag *d);

/* Between gelos_gen_durations and gelos_gen_frames of the head: an
 * oscillation stretched to k times its mean length (to fill its B) gets
 * the model's dynamic features time-warped by k: Δ means / k, Δ² means /
 * k² (their variances / k², / k⁴), so MLPG draws the model's oscillation
 * slowed down rather than the fast one held at each state, whose slopes
 * fight the statics and add minima (measured on the sample corpus: a
 * single oscillation over a 4 s laugh showed 2). Other labels are left
 * alone. lab: the labels of the state stage. */
GELOS_API gelos_status gelos_laugh_head_warp(const gelos_htk_lab *lab, gelos_gen *g, gelos_diag *d);

/* Takes from generated face and head parameters (stream 0 of each, the
 * same n_frames; its statics are the first components of the PCA
 * models): world (lab frame: face = R(head) (neutral +
 * face) + head position) and, when head_frame is not NULL, the same face
 * in the head frame (both carry the head pose). `session` names the
 * neutral (NULL: the first). Blinks b[nb] (may be 0) are written into the
 * upper eyelids with m->blinks. Takes are overwritten. Errors:
 * GELOS_ERR_INVALID for lengths that differ, GELOS_ERR_NOT_FOUND for an
 * unknown session or blinks asked for without a model or eyelid markers,
 * GELOS_ERR_NOMEM. */
GELOS_API gelos_status gelos_laugh_synthesize(const gelos_laugh_models *m, const gelos_gen *face,
                                              const gelos_gen *head, const char *session,
                                              const gelos_blink *b, size_t nb, gelos_take *world,
                                              gelos_take *head_frame, gelos_diag *d);

typedef struct gelos_laugh_opts {
    unsigned n_osc;                  /* per laugh; 0: from the model (see above) */
    const gelos_htk_lab *head;       /* head labels instead of n_osc, or NULL */
    double duration_s;               /* > 0: total length (maximum-likelihood durations) */
    double speed;                    /* as hts_engine -r; default 1 */
    const gelos_htk_lab *face_times; /* the face labels' times (-vp), or NULL */
    int blinks;                      /* default 1 (when the corpus has a blink model) */
    int use_gv;                      /* default 1 */
    uint64_t seed;                   /* blink draw; default 1 */
    const char *session;             /* neutral face; NULL: the first session */
    int head_frame;                  /* also fill out->head_take; default 0 */
} gelos_laugh_opts;

GELOS_API void gelos_laugh_opts_default(gelos_laugh_opts *o);

/* Everything one generation made. Release with gelos_laugh_free. */
typedef struct gelos_laugh {
    gelos_htk_lab face_lab, head_lab; /* full-context labels with their times */
    gelos_gen face, head;             /* the generation stages' results */
    gelos_blink *blinks;              /* [n_blinks] */
    size_t n_blinks;
    gelos_take take;      /* lab frame */
    gelos_take head_take; /* head frame (opts.head_frame) */
} gelos_laugh;

GELOS_API void gelos_laugh_init(gelos_laugh *g);
GELOS_API void gelos_laugh_free(gelos_laugh *g);

/* The stages for the face sequence `seq`. opts.blinks with no blink model
 * is GELOS_ERR_NOT_FOUND; a total shorter than the face's states
 * GELOS_ERR_RANGE; the other errors as the stages'. On failure `out` is
 * left empty. */
GELOS_API gelos_status gelos_laugh_generate(const gelos_laugh_models *m, const char *seq,
                                            const gelos_laugh_opts *o, gelos_laugh *out,
                                            gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
