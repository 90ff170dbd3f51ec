/* gelos — corpus: the corpus as the stages share it (DESIGN: what two
 * stages share lives below them). segment writes face labels and the test
 * split; annotate, eval and the other readers of a segmented corpus load
 * the same matrices, runs and split from here rather than from segment:
 *
 *   gelos_corpus_load          CORPUS/clean or takes -> face/head matrices
 *   gelos_pca_fit / _scores    matrix -> gelos_pca_model (io/gelos_pca.h)
 *   gelos_pca_rmse, _marker_std  the paper's Eq. (1) and Fig. 8 measures
 *   gelos_head_rotation_scale  the paper's head scaling
 *   gelos_seg_runs / _sequence / _to_lab / _from_lab  classes <-> runs <-> labels
 *   gelos_seq_category         "A-B-A" -> a row of the paper's Table 2
 *   gelos_corpus_draw_split    the held-out test takes (section 4.1)
 */
#ifndef GELOS_CORPUS_H
#define GELOS_CORPUS_H

#include "gelos_htk.h"
#include "gelos_pca.h"
#include "gelos_take.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- data: the corpus as matrices ---------------------------------------- */

/* Where face and head values come from. */
typedef enum gelos_corpus_source {
    GELOS_CORPUS_SOURCE_AUTO = 0,  /* clean/ when it holds takes, else takes/ */
    GELOS_CORPUS_SOURCE_CLEAN = 1, /* CORPUS/clean/: neutral already removed */
    GELOS_CORPUS_SOURCE_TAKES = 2  /* CORPUS/takes/: neutral removed here */
} gelos_corpus_source;

/* Every frame of every take, concatenated in take order. Plain struct the
 * caller owns; release with gelos_corpus_data_free. */
typedef struct gelos_corpus_data {
    size_t n_takes;
    char **names;        /* [n_takes] utterance ids */
    char **sessions;     /* [n_takes] session ids */
    double *rates;       /* [n_takes] frames per second */
    size_t *offset;      /* [n_takes + 1] first frame of each take; offset[n_takes] = n */
    size_t n;            /* frames */
    size_t n_markers;    /* face markers */
    char **marker_names; /* [n_markers] */
    size_t face_dim;     /* 3 * n_markers */
    double *face;        /* [n][face_dim] mm, deltas from the session's neutral face */
    double *head;        /* [n][6] tx, ty, tz (mm, minus the neutral's), yaw, pitch, roll (deg) */
    double *neutral;     /* [n_markers][3] mean neutral face (head frame, mm), for pictures */
    size_t n_filled;     /* face samples that were missing and interpolated here */
    int from_clean;      /* 1 when read from clean/ */
} gelos_corpus_data;

GELOS_API void gelos_corpus_data_free(gelos_corpus_data *sd);

/* Matrices of `n` canonical takes (face markers in the head frame, head
 * pose). The neutral face of each session is the frame a take of that
 * session names (neutral_frame >= 0), else the per-coordinate median of the
 * session's frames. Missing samples are interpolated linearly in time
 * within their take (held at the ends; the neutral when a marker is never
 * seen) and counted in n_filled. All takes must have the same face
 * markers. `sd` is overwritten. */
GELOS_API gelos_status gelos_corpus_data_from_takes(const gelos_take *takes, size_t n,
                                                    int neutral_removed, gelos_corpus_data *sd,
                                                    gelos_diag *d);

/* Load CORPUS/clean/ or CORPUS/takes/ (every .c3d, sorted by name; with
 * `subset` only the takes named there). */
GELOS_API gelos_status gelos_corpus_load(const char *corpus_dir, gelos_corpus_source source,
                                         const char *const *subset, size_t n_subset,
                                         gelos_progress_fn progress, void *ud,
                                         gelos_corpus_data *sd, gelos_diag *d);

/* ---- PCA --------------------------------------------------------------- */

/* Principal components of the n x dim row-major matrix X (rows with
 * use[i] == 0 left out; use may be NULL): every column multiplied by
 * scale[j] (NULL: 1), centred, covariance with 1/(n-1) by a BLAS rank-k
 * update, eigen-decomposition by LAPACK dsyevr, components in decreasing
 * variance, each pointing from the origin of the data (the neutral face of
 * neutral-removed data) towards their mean, so deformation scores positive
 * (the largest loading positive when the mean is orthogonal to it). All dim
 * components are kept. `m` is overwritten (kind copied, names "d1".."dN"). */
GELOS_API gelos_status gelos_pca_fit(const double *X, size_t n, size_t dim, const uint8_t *use,
                                     const double *scale, const char *kind, gelos_pca_model *m,
                                     gelos_diag *d);

/* Scores of the first k components for every row: pc[n][k] (dgemm). */
GELOS_API gelos_status gelos_pca_scores(const gelos_pca_model *m, const double *X, size_t n,
                                        size_t k, double *pc);

/* RMSE(k) of paper Eq. (1) for k = 0..kmax by reconstructing X with the
 * first k components: rmse[kmax + 1], in the units of X. */
GELOS_API gelos_status gelos_pca_rmse(const gelos_pca_model *m, const double *X, size_t n,
                                      size_t kmax, double *rmse);

/* Paper Fig. 8: reconstruct with component c alone (x = mean + s_c v_c,
 * unscaled), take the norm of each marker's 3 values at every frame and
 * its standard deviation over frames: std_out[dim / 3]. dim must be a
 * multiple of 3. */
GELOS_API gelos_status gelos_pca_marker_std(const gelos_pca_model *m, const double *X, size_t n,
                                            size_t c, double *std_out);
/* The same from scores the caller has: pc[n][k] (gelos_pca_scores), c < k. */
GELOS_API gelos_status gelos_pca_marker_std_scores(const gelos_pca_model *m, const double *pc,
                                                   size_t n, size_t k, size_t c, double *std_out);

/* The paper's head scaling: rotations (columns 3..5) multiplied by
 * (largest max-min range of the translations) / (largest range of the
 * rotations). scale[6] receives 1, 1, 1, s, s, s. */
GELOS_API void gelos_head_rotation_scale(const double *head, size_t n, double scale[6]);

/* ---- classes and runs ------------------------------------------------- */

enum { GELOS_CLASS_A = 0, GELOS_CLASS_B = 1, GELOS_CLASS_C = 2, GELOS_N_CLASSES = 3 };
GELOS_API const char *gelos_class_name(int cls); /* "A", "B", "C" */

typedef struct gelos_seg_run {
    uint8_t cls;
    size_t start, end; /* frames [start, end) */
} gelos_seg_run;

/* Runs of equal classes: up to max runs into runs[]; returns how many
 * runs there are (may exceed max). */
GELOS_API size_t gelos_seg_runs(const uint8_t *cls, size_t n, gelos_seg_run *runs, size_t max);
/* "A-B-A" of a frame class sequence into buf (cut at n - 1 bytes). */
GELOS_API void gelos_seg_sequence(const uint8_t *cls, size_t n, char *buf, size_t size);
/* HTK label file of the runs at `rate` frames per second. */
GELOS_API gelos_status gelos_seg_to_lab(const uint8_t *cls, size_t n, double rate,
                                        gelos_htk_lab *lab);
/* Frame classes from an HTK label file (labels A, B, C; a frame belongs
 * to the segment holding its centre; frames outside every segment take
 * the nearest one). cls[n]. */
GELOS_API gelos_status gelos_seg_from_lab(const gelos_htk_lab *lab, double rate, uint8_t *cls,
                                          size_t n, gelos_diag *d);

/* Paper Table 2 rows. */
enum { GELOS_SEQ_A = 0, GELOS_SEQ_ABA, GELOS_SEQ_C, GELOS_SEQ_CBC, GELOS_SEQ_OTHER, GELOS_N_SEQ };
GELOS_API int gelos_seq_category(const char *seq);
GELOS_API const char *gelos_seq_category_name(int cat); /* "A", "A-B-A", ..., "other" */

/* ---- the test split ---------------------------------------------------- */

/* The test split (paper section 4.1: 19 takes kept out of training):
 * n_test takes drawn with `seed` among those whose sequence seqs[i] is
 * A-B-A or C-B-C, but never more than the paper's share of them (19 of
 * 147, rounded down; one when there are 2 to 7), so a small corpus keeps
 * laughs to train on: Fisher-Yates over the candidates in take order with
 * a splitmix64 stream, the first ones kept. test[n] receives 1 for a test take, *n_drawn how many.
 */
GELOS_API gelos_status gelos_corpus_draw_split(const char *const *seqs, size_t n, size_t n_test,
                                               uint64_t seed, uint8_t *test, size_t *n_drawn);

#ifdef __cplusplus
}
#endif
#endif
