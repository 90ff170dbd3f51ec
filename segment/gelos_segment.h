/* gelos — segment: PCA of face and head, GMM clustering of the face into
 * the classes A (neutral), B (laugh) and C ("shaky" neutral), label files,
 * sequence statistics and the test split (Çakmak & Dutoit, sections 3 and
 * 4.1).
 *
 * Numerics come as stages that can be called one by one, each with its
 * intermediate result in a plain struct; the corpus matrices, PCA, runs and
 * the test split that later stages share are in corpus/gelos_corpus.h:
 *
 *   gelos_corpus_load           takes -> face/head matrices (neutral removed)
 *   gelos_pca_fit               matrix -> gelos_pca_model (io/gelos_pca.h)
 *   gelos_gmm_fit               PC1-PC2 -> Gaussian mixture (k-means++, EM)
 *   gelos_gmm_log_joint         log w_k N(x | mu_k, S_k) per frame
 *   gelos_gmm_map_classes       components -> A/B/C
 *   gelos_seg_viterbi           frame classes with a switching penalty
 *   gelos_seg_min_duration      no run shorter than a minimum
 *   gelos_seg_runs / _sequence  runs of frames -> "A-B-A"
 *
 * and one corpus-level call, gelos_segment_corpus, that runs them all and
 * writes CORPUS/segment/.
 */
#ifndef GELOS_SEGMENT_H
#define GELOS_SEGMENT_H

#include "gelos_corpus.h"
#include "gelos_figure.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- GMM ----------------------------------------------------------------- */

typedef struct gelos_gmm_opts {
    size_t k;          /* components, default 3 */
    unsigned n_init;   /* restarts, default 10; the best lower bound is kept */
    unsigned max_iter; /* EM iterations per restart, default 500 */
    double tol;        /* stop when the mean log-likelihood gains less, default 1e-6 */
    double reg_covar;  /* added to covariance diagonals, default 1e-6 */
    uint64_t seed;     /* default 1 */
    unsigned threads;  /* restarts run in parallel; 0 = one per core (default) */
} gelos_gmm_opts;

#define GELOS_GMM_MAX_THREADS 16

GELOS_API void gelos_gmm_opts_default(gelos_gmm_opts *o);

/* A fitted mixture with full covariances. Plain struct; release with
 * gelos_gmm_free. */
typedef struct gelos_gmm {
    size_t k, dim;
    double *weights;    /* [k] */
    double *means;      /* [k][dim] */
    double *covs;       /* [k][dim][dim] */
    double *chol;       /* [k][dim][dim] lower Cholesky factors of covs */
    double lower_bound; /* mean log-likelihood per frame of the kept fit */
    unsigned n_iter;    /* EM iterations of the kept fit */
    int converged;
    unsigned best_init; /* restart that was kept, 0-based */
    unsigned all_iter;  /* EM iterations of every restart, summed (the fit's cost) */
} gelos_gmm;

GELOS_API void gelos_gmm_free(gelos_gmm *g);

/* k-means++ seeding as scikit-learn does it (2 + floor(ln k) candidates
 * per centre, the one lowering the potential most kept): centres[k][dim]. */
GELOS_API gelos_status gelos_kmeanspp(const double *X, size_t n, size_t dim, size_t k,
                                      uint64_t seed, double *centres);

/* Fit on X[n][dim]: per restart, k-means++ centres with covariance
 * reg_covar * I and equal weights (scikit-learn's 'k-means++' start), then
 * EM to tol. Deterministic for a given seed, whatever the number of
 * threads. `g` is overwritten. */
GELOS_API gelos_status gelos_gmm_fit(const double *X, size_t n, size_t dim, const gelos_gmm_opts *o,
                                     gelos_gmm *g, gelos_diag *d);

/* log(w_k) + log N(x_i | mu_k, S_k): out[n][k]. */
GELOS_API void gelos_gmm_log_joint(const gelos_gmm *g, const double *X, size_t n, double *out);

/* Posteriors from log joints, in place, per row (log-sum-exp); returns the
 * mean log-likelihood. */
GELOS_API double gelos_gmm_posteriors(double *logp, size_t n, size_t k);

/* Bhattacharyya distance between components a and b:
 * D = (mu_a - mu_b)^T S^-1 (mu_a - mu_b) / 8 + ln(det S / sqrt(det S_a det S_b)) / 2
 * with S = (S_a + S_b) / 2; exp(-D) is the overlap coefficient of the two
 * densities (1 for identical ones). dim <= 64; NAN when a factorisation
 * fails. */
GELOS_API double gelos_gmm_bhattacharyya(const gelos_gmm *g, size_t a, size_t b);

/* ---- classes ------------------------------------------------------------- */

/* Name 3 components: B = the mean furthest from `neutral` (the PC1-PC2
 * point of the neutral face); of the other two, A = the smaller
 * generalised variance (covariance determinant), C = the other.
 * cls_of[k] receives the class of component k. */
GELOS_API gelos_status gelos_gmm_map_classes(const gelos_gmm *g, const double *neutral,
                                             int cls_of[3]);

/* Name k >= 2 components (the refined segmentation's rule): A = the
 * smallest covariance determinant; C = every other component within whose
 * 2.5-sd ellipse A's mean lies ("near A in mean, more variance"); B = the
 * rest. cls_of[k]. */
GELOS_API gelos_status gelos_gmm_map_classes_near(const gelos_gmm *g, int *cls_of);

/* Class scores from component log joints: score[n][3] = log-sum-exp of
 * joint[n][k] over the components of each class (-1e300 for a class with
 * no component). */
GELOS_API void gelos_gmm_class_scores(const double *joint, size_t n, size_t k, const int *cls_of,
                                      double *score);

/* Most probable class path with a penalty (nats) for every change of
 * class: maximises sum_t score[t][cls_t] - penalty * #changes. score is
 * [n][3] (log joints per class). path[n]. */
GELOS_API gelos_status gelos_seg_viterbi(const double *score, size_t n, double penalty,
                                         uint8_t *path);
/* The same with a penalty for each change of class: penalty[9], row-major
 * penalty[from * 3 + to] (the diagonal is not used). */
GELOS_API gelos_status gelos_seg_viterbi_pairs(const double *score, size_t n, const double *penalty,
                                               uint8_t *path);

/* Minimum run length: repeatedly the shortest run under min_frames is
 * given to the neighbour whose class scores it best (score [n][3] of log
 * joints, NULL: the longer neighbour), until none is left or the take is one
 * run. */
GELOS_API void gelos_seg_min_duration(uint8_t *cls, size_t n, const double *score,
                                      size_t min_frames);

/* ---- scoring against ground truth ----------------------------------------- */

typedef struct gelos_segment_score_result {
    size_t n_takes;   /* takes scored (present in both folders) */
    size_t n_missing; /* takes of the labels folder with no truth file */
    size_t n_frames;
    size_t n_frames_agree;
    size_t n_seq_correct;     /* takes whose class sequence equals the truth's */
    double frame_agreement;   /* n_frames_agree / n_frames */
    double sequence_accuracy; /* n_seq_correct / n_takes */
    size_t confusion[3][3];   /* [truth][found] frames */
} gelos_segment_score_result;

/* Compare frame classes cls[n] with a truth label list: adds to r. */
GELOS_API gelos_status gelos_segment_score_take(const uint8_t *cls, size_t n, double rate,
                                                const gelos_htk_lab *truth,
                                                gelos_segment_score_result *r, gelos_diag *d);
/* Every <utt>.face.lab of labels_dir against truth_dir/<utt>.face.lab, at
 * `rate` frames per second. */
GELOS_API gelos_status gelos_segment_score(const char *labels_dir, const char *truth_dir,
                                           double rate, gelos_segment_score_result *r,
                                           gelos_diag *d);

/* ---- the corpus stage --------------------------------------------------- */

typedef enum gelos_smoothing {
    GELOS_SMOOTH_NONE = 0,    /* the paper: frame-wise GMM classes */
    GELOS_SMOOTH_VITERBI = 1, /* best path with a switching penalty */
    GELOS_SMOOTH_REFINED = 2  /* a GMM of refine_k components named by
                               * gelos_gmm_map_classes_near, then Viterbi */
} gelos_smoothing;

typedef struct gelos_segment_opts {
    gelos_corpus_source source;
    const char *const *subset; /* fit PCA and GMM on these takes only (NULL: all) */
    size_t n_subset;
    gelos_gmm_opts gmm;
    gelos_smoothing smoothing; /* default refined */
    double switch_penalty;     /* nats per class change, default 300 */
    double neutral_penalty;    /* nats per change between A and C in the refined
                                * labels, default 3000: both are neutral poses, and the
                                * paper's sequences (A-B-A, C-B-C, ...) change between
                                * them only across a laugh */
    double min_duration;       /* seconds, default 0.3 (0: no minimum) */
    size_t refine_k;           /* components of the refined GMM, default 4 (0: off); it
                                * is fitted like gmm but with at most 3 restarts,
                                * 200 iterations and tol >= 1e-4 */
    /* Review flags. A take is flagged when its sequence is unusual (not one
     * neutral class alternating with B, as A, A-B-A, C-B-C-B-C, and seen
     * fewer than rare_count times in the corpus) or when one of its
     * refined A or C runs is unsure: its mean log-likelihood ratio of A to
     * C below flag_margin nats per frame. On the full synthetic corpus
     * these defaults flag about 1 take in 7 and catch nearly every wrong
     * sequence (bench/README.md). */
    size_t rare_count;             /* default 10 */
    double flag_margin;            /* nats per frame, default 3 */
    double uncertain_posterior;    /* for the report: a frame is uncertain below this GMM
                                    * posterior, default 0.9 */
    size_t n_test;                 /* takes of the test split, default 19 */
    uint64_t split_seed;           /* default 1 */
    int pictures;                  /* describe the pictures, default 1 */
    gelos_figure_sink figure_sink; /* draws them (render's gelos_figure_sink_png writes
                                    * PNGs); NULL, the default: no pictures */
    void *figure_ud;
    const char *truth_dir; /* score against DIR/<utt>.face.lab when set */
    const char *dump_dir;  /* write the matrices (see gelos_segment_dump) when set */
} gelos_segment_opts;

GELOS_API void gelos_segment_opts_default(gelos_segment_opts *o);

/* One way of turning GMM classes into labels, scored when truth is given. */
typedef struct gelos_segment_variant_score {
    const char *name; /* "gmm", "gmm+min", "viterbi", "viterbi+min", "refined" */
    double frame_agreement;
    double sequence_accuracy;
    size_t n_seq_correct;
} gelos_segment_variant_score;

typedef struct gelos_segment_summary {
    size_t n_takes, n_frames, face_dim;
    double face_cumvar[10]; /* cumulative explained variance, PCs 1..10 */
    double head_cumvar[6];
    double head_rot_scale;
    double rmse_face[11]; /* RMSE(0..10), mm */
    double gmm_lower_bound;
    unsigned gmm_iter;
    int cls_of[3]; /* class of each GMM component */
    size_t seq_count[GELOS_N_SEQ];
    size_t n_flagged;
    size_t n_test;
    int scored; /* truth was given */
    gelos_segment_variant_score variants[5];
    int chosen_variant; /* the variant written to labels/ */
    double seconds_load, seconds_pca, seconds_gmm, seconds_label, seconds_report;
    double seconds_refine;                  /* the refined GMM's fit, part of seconds_label */
    unsigned gmm_all_iter, refine_all_iter; /* EM iterations over all restarts */
} gelos_segment_summary;

/* Run the stage on a corpus folder and write CORPUS/segment/:
 *   pca_face.txt, pca_head.txt   models (io/gelos_pca.h)
 *   labels/<utt>.face.lab        face classes (HTK labels, 100 ns units)
 *   report.json, report.txt      variance tables, RMSE, GMM, Table 2,
 *                                flagged takes, scores against truth
 *   *.png                        the pictures listed in report.txt, as figures
 *                                handed to o->figure_sink (none without one)
 * and records the test split (gelos_corpus_draw_split) as "test_split" in
 * CORPUS/manifest.json (io/gelos_manifest.h); a corpus without a manifest
 * gets a warning in `d` instead. `summary` and `progress` may be NULL. */
GELOS_API gelos_status gelos_segment_corpus(const char *corpus_dir, const gelos_segment_opts *o,
                                            gelos_progress_fn progress, void *ud,
                                            gelos_segment_summary *summary, gelos_diag *d);

/* Matrix dump, for comparisons with other tools: a file of
 * "GELOSMAT" (8 bytes), rows and cols as little-endian uint64, then
 * rows * cols little-endian IEEE doubles, row-major. */
GELOS_API gelos_status gelos_segment_dump(const char *path, const double *X, size_t rows,
                                          size_t cols, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
