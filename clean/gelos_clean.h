/* gelos — clean: gap detection and filling, spikes, marker swaps, the
 * neutral face and head normalisation.
 *
 * The filling policy (gelos_fill_take with GELOS_FILL_AUTO), per marker and
 * per gap (a run of missing samples of one marker):
 *  1. frames where every modelled face marker is missing ("face lost") stay
 *     missing and are flagged REVIEW; they cut the gaps that cross them;
 *  2. a gap longer than opts.max_gap_s stays missing, flagged REVIEW;
 *  3. a gap of at most opts.short_gap frames with observed samples on both
 *     sides is filled by a cubic spline (not-a-knot) through the samples
 *     around it;
 *  4. every other gap is solved together with the gaps that overlap it in
 *     time (a "window": all markers missing in it together). The unknowns
 *     are the window's missing samples; the residuals (Ceres, robust loss)
 *     are (a) agreement with a low-rank Gaussian model of the face learned
 *     from complete frames — its conditional estimate given what is visible
 *     in each frame, corrected by its error next to the gap, (b) distances
 *     to the marker's quasi-rigid neighbours staying within the range seen
 *     in complete frames, (c) 2nd and 3rd differences, chained into the
 *     observed frames on both sides (one side for a gap at the start or end
 *     of the take). The starting guess is a donor fill: the k nearest
 *     complete frames (FLANN) in the space of the markers visible
 *     throughout the window;
 *  5. markers missing in most frames are not modelled: only step 3 applies
 *     to them, the rest stays missing and flagged REVIEW.
 * Every value filled is flagged FILLED (spike repairs also keep SPIKE).
 * The same input and options give the same bytes (one solver thread,
 * deterministic neighbour search, takes cleaned independently).
 *
 * Corpus layout read and written by gelos_clean_corpus:
 *   CORPUS/takes/<utt>.c3d       canonical takes (ingest): face markers in
 *                                the head frame, head pose, session
 *   CORPUS/clean/<utt>.c3d       face = deltas from the session's neutral
 *                                face; head translation minus the neutral
 *                                frame's; Euler rotations multiplied by the
 *                                corpus's rotation scale (not re-centred);
 *                                every flag
 *   CORPUS/clean/neutral.json    per session: neutral source take and frame,
 *                                neutral face (mm), neutral head position,
 *                                head rotation scale
 *   CORPUS/clean/report.json     gaps per take and marker, histogram of gap
 *   CORPUS/clean/report.txt      lengths, filled/left counts, spikes, swaps,
 *                                takes flagged for review
 */
#ifndef GELOS_CLEAN_H
#define GELOS_CLEAN_H

#include "gelos_take.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- options --------------------------------------------------------------- */

typedef enum gelos_fill_method {
    GELOS_FILL_AUTO = 0, /* the policy above */
    GELOS_FILL_LINEAR,   /* straight line between the two observed neighbours */
    GELOS_FILL_CUBIC,    /* not-a-knot cubic spline through the samples around the gap */
    GELOS_FILL_DONOR,    /* FLANN donor frames alone, offset to meet the observed ends */
    GELOS_FILL_MODEL     /* low-rank conditional estimate alone (no solve) */
} gelos_fill_method;

typedef struct gelos_clean_opts {
    double max_gap_s;                  /* longer gaps stay missing; default 2.0 s */
    size_t short_gap;                  /* gaps up to this many frames: cubic spline; default 4 */
    size_t spline_context;             /* samples each side the spline is fitted to; default 10 */
    double review_missing;             /* take flagged for review above this fraction of
                                        * missing face samples before filling; default 0.2 */
    double review_left;                /* ... or above this fraction left missing; default 0.01 */
    double model_variance;             /* variance share the low-rank model keeps; default 0.9999 */
    size_t model_max_rank;             /* default 60 */
    double model_min_present;          /* a marker present in fewer frames than this share
                                        * is not modelled; default 0.25 */
    size_t donor_k;                    /* nearest complete frames averaged; default 6 */
    size_t donor_markers;              /* visible markers nearest the gap in the search
                                        * space; default 10 */
    size_t donor_pool;                 /* complete frames kept for the search; default 6000 */
    size_t rigid_neighbours;           /* quasi-rigid neighbours per marker; default 3 */
    double w_model, w_rigid, w_smooth; /* residual weights; defaults 1, 1, 1 */
    double huber;            /* robust loss scale, in model standard deviations; default 3 */
    int max_iterations;      /* solver iterations per window; default 30 */
    int detect_spikes;       /* default 1 */
    double spike_sigma;      /* threshold in robust standard deviations; default 8 */
    double spike_min_mm;     /* and at least this jump; default 3 mm */
    size_t spike_max_len;    /* longest spike, frames; default 3 (a blink is longer) */
    int detect_swaps;        /* default 1 */
    double swap_min_mm;      /* least jump of a swap onset; default 3 mm */
    size_t swap_min_len;     /* shortest swap run, frames; default 2 */
    const char *neutral;     /* NULL: automatic; else "SESSION=UTT:FRAME[,SESSION=UTT:FRAME...]" */
    double neutral_window_s; /* length of the quiet stretch sought; default 0.5 s */
    int normalize;           /* corpus: subtract the neutral, scale rotations; default 1 */
    unsigned threads;        /* corpus: worker threads; 0 = 2 */
} gelos_clean_opts;

GELOS_API void gelos_clean_opts_default(gelos_clean_opts *o);
/* The options that change the output as one line of text (recorded in
 * clean/inputs.json): a fresh string (gelos_free), NULL when out of memory. */
GELOS_API char *gelos_clean_opts_text(const gelos_clean_opts *o);

/* ---- gaps ------------------------------------------------------------------- */

/* Histogram bins of gap lengths (frames): 1, 2-4, 5-9, 10-24, 25-49, 50-99,
 * 100-199, 200-499, 500+. */
#define GELOS_GAP_BINS 9
GELOS_API const char *gelos_gap_bin_label(size_t bin);
GELOS_API size_t gelos_gap_bin(size_t length);

typedef struct gelos_gap {
    size_t marker;
    size_t first, len; /* frames [first, first + len) */
} gelos_gap;

/* Every run of missing samples of every marker, ordered by marker then
 * frame. *gaps is allocated (free with gelos_free), NULL when there is none. */
GELOS_API gelos_status gelos_gaps_find(const gelos_take *t, gelos_gap **gaps, size_t *n_gaps,
                                       gelos_diag *d);

/* ---- filling ---------------------------------------------------------------- */

typedef struct gelos_fill_stats {
    size_t n_gaps;               /* gaps before filling */
    size_t n_missing;            /* missing samples before filling */
    size_t n_filled;             /* samples filled */
    size_t n_filled_spline;      /*   by the spline (short gaps) */
    size_t n_filled_solve;       /*   by the window solve (or the method asked for) */
    size_t n_left;               /* samples still missing */
    size_t n_left_long;          /*   in gaps longer than the maximum */
    size_t n_left_face_lost;     /*   in frames with the whole face lost */
    size_t n_left_other;         /*   unmodelled markers, no context */
    size_t n_windows;            /* windows solved */
    size_t hist[GELOS_GAP_BINS]; /* gap lengths before filling */
    double solve_seconds;        /* time in the window solves */
} gelos_fill_stats;

/* Low-rank face model, rigid-neighbour ranges and donor frames learned from
 * complete frames: opaque, shareable read-only between threads. */
typedef struct gelos_face_model gelos_face_model;

/* Learn a model from the complete frames of `takes` (same markers, same
 * coordinate frame). A marker present in fewer than opts.model_min_present
 * of the frames is left out of the model. Fails with GELOS_ERR_NUMERIC and a
 * message naming the takes when fewer than 2 complete frames exist. */
GELOS_API gelos_status gelos_face_model_learn(const gelos_take *const *takes, size_t n_takes,
                                              const gelos_clean_opts *o, gelos_face_model **out,
                                              gelos_diag *d);
GELOS_API void gelos_face_model_free(gelos_face_model *m);
/* Rank kept and complete frames the model was learned from. */
GELOS_API size_t gelos_face_model_rank(const gelos_face_model *m);
GELOS_API size_t gelos_face_model_frames(const gelos_face_model *m);

/* Fill the gaps of `t` in place with `method` (AUTO: the policy), using
 * `model`, or, when NULL, a model learned from `t` itself. Only missing
 * samples change; each gets FILLED added to its flags (REVIEW on those left
 * missing by the policy). `stats` may be NULL.
 * Errors: GELOS_ERR_NUMERIC "no complete frame" when a model is needed and
 * `t` has fewer than 2 complete frames; GELOS_ERR_INVALID on a take whose
 * arrays disagree; GELOS_ERR_DEPENDENCY when the solver fails. */
GELOS_API gelos_status gelos_fill_take(gelos_take *t, const gelos_clean_opts *o,
                                       gelos_fill_method method, const gelos_face_model *model,
                                       gelos_fill_stats *stats, gelos_diag *d);

/* ---- spikes and swaps ------------------------------------------------------- */

typedef struct gelos_artefact_hit {
    size_t marker, marker2; /* marker2: the other marker of a swap, else = marker */
    size_t first, len;      /* frames */
    double magnitude;       /* mm: spike jump, or mean swapped distance */
} gelos_artefact_hit;

typedef struct gelos_artefact_list {
    size_t n, cap;
    gelos_artefact_hit *v; /* owned; release with gelos_artefact_list_free */
} gelos_artefact_list;

GELOS_API void gelos_artefact_list_free(gelos_artefact_list *l);

/* Marker swaps: two neighbouring markers (the 6 nearest in the model's mean
 * face) that trade labels. The first swapped frame is found by assigning
 * the two observed positions to the two positions predicted from the
 * frames before (constant velocity), the last by the same from the frames
 * after; the run between them (at most 2 s) is kept when `model` also finds
 * it more likely exchanged. Repaired in place (the samples exchanged back,
 * flagged SWAP) and appended to `found`. */
GELOS_API gelos_status gelos_swaps_repair(gelos_take *t, const gelos_face_model *model,
                                          const gelos_clean_opts *o, gelos_artefact_list *found,
                                          gelos_diag *d);

/* Spikes: runs of 1..opts.spike_max_len samples of one marker that leave a
 * cubic through the samples around them by more than
 * max(spike_sigma * robust scale of that marker, spike_min_mm). The samples
 * are removed (missing, flagged SPIKE) for the filler to replace, and
 * appended to `found`. */
GELOS_API gelos_status gelos_spikes_remove(gelos_take *t, const gelos_clean_opts *o,
                                           gelos_artefact_list *found, gelos_diag *d);

/* ---- one take --------------------------------------------------------------- */

typedef struct gelos_clean_take_report {
    gelos_fill_stats fill;
    gelos_artefact_list spikes;
    gelos_artefact_list swaps;
    double missing_before; /* share of modelled face samples */
    double missing_after;
    int review; /* 1 when the take needs a human look */
    char review_reason[160];
} gelos_clean_take_report;

GELOS_API void gelos_clean_take_report_free(gelos_clean_take_report *r);

/* Repair one take in place: swaps, then spikes, then gaps (the policy),
 * with `model` or a model learned from the take (NULL). Sets the take's
 * metadata "clean.review" when it needs review. `r` may be NULL; when
 * given it is overwritten and must be released with
 * gelos_clean_take_report_free. Neutral subtraction is a corpus step
 * (gelos_clean_corpus). Errors as gelos_fill_take. */
GELOS_API gelos_status gelos_clean_take(gelos_take *t, const gelos_clean_opts *o,
                                        const gelos_face_model *model, gelos_clean_take_report *r,
                                        gelos_diag *d);

/* ---- neutral face and head normalisation ------------------------------------ */

typedef struct gelos_neutral {
    char *session; /* owned */
    char *take;    /* owned: utterance holding the neutral frame */
    long frame;
    int automatic; /* 1 when chosen by gelos, 0 when given */
    size_t n_markers;
    double *face;       /* [n_markers][3] mm, owned */
    double head_pos[3]; /* mm */
    double score;       /* automatic: deformation + motion of the stretch, mm */
} gelos_neutral;

GELOS_API void gelos_neutral_free(gelos_neutral *n);

/* Subtract `n`'s face from every present face sample and its head position
 * from the head translations; multiply the Euler rotations by rot_scale
 * (kept through the quaternion, so every angle must stay in range:
 * GELOS_ERR_RANGE otherwise). Sets metadata clean.face = "delta",
 * clean.rotation_scale. */
GELOS_API gelos_status gelos_clean_normalize_take(gelos_take *t, const gelos_neutral *n,
                                                  double rot_scale, gelos_diag *d);

/* ---- the corpus --------------------------------------------------------------- */

typedef struct gelos_clean_summary {
    size_t n_takes, n_sessions;
    size_t n_frames;
    size_t n_samples, n_missing, n_filled, n_left;
    size_t n_spikes, n_swaps;
    size_t n_review;
    double rot_scale;
    double seconds; /* wall-clock time of the whole call */
} gelos_clean_summary;

/* Clean every CORPUS/takes/<utt>.c3d into CORPUS/clean/ (layout at the top of
 * this file): per session a model is learned from the complete frames of
 * all its takes (after swap and spike repair), every take repaired with it,
 * the session's neutral chosen (opts.neutral or automatic), and, with
 * opts.normalize, every take normalised. Takes are processed by
 * opts.threads workers; the output does not depend on their number.
 * `progress` and `summary` may be NULL. Stops at the first failure, naming
 * the take. */
GELOS_API gelos_status gelos_clean_corpus(const char *corpus_dir, const gelos_clean_opts *o,
                                          gelos_progress_fn progress, void *ud,
                                          gelos_clean_summary *summary, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
