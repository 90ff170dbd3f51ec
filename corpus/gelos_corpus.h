/* gelos — corpus: the corpus as the stages share it (DESIGN: what two
 * stages share lives below them). segment writes face labels and the test
 * split; annotate, eval and the other readers of a segmented corpus load
 * the same matrices, runs and split from here rather than from segment:
 *
 *   gelos_corpus_load          CORPUS/clean or takes -> face/head matrices
 *   gelos_corpus_stream_*      the same rows a take at a time, in passes
 *   gelos_pca_acc_* / _proj_* / _rmse_acc_*  PCA fit, scores, RMSE fed that way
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

/* ---- the corpus take by take ------------------------------------------ */

/* A corpus read a take at a time, in passes, so a stage holds one take's
 * rows rather than the corpus: each take's rows are those
 * gelos_corpus_load puts in its matrices (the same values, gaps filled,
 * the neutral removed), handed over in corpus order. Opaque; open with
 * gelos_corpus_stream_open, release with gelos_corpus_stream_close
 * (accepts NULL). */
typedef struct gelos_corpus_stream gelos_corpus_stream;

/* One take of a pass. The rows are the stream's, valid until the next
 * call on it. */
typedef struct gelos_corpus_take {
    size_t index;        /* take number, in corpus order */
    size_t first;        /* its first frame in the corpus (offset[index]) */
    size_t n;            /* frames */
    const char *name;    /* utterance id */
    const char *session; /* session id */
    double rate;         /* frames per second */
    const double *face;  /* [n][face_dim] as gelos_corpus_data.face */
    const double *head;  /* [n][6] as gelos_corpus_data.head */
} gelos_corpus_take;

/* Opens CORPUS/clean/ or CORPUS/takes/ as gelos_corpus_load does (the
 * same errors: NOT_FOUND for no takes or a subset name the folder does not
 * hold). From takes/ the sessions' neutral faces are found here, one
 * session in memory at a time (a pass over the takes, then one over each
 * session's). progress is called during the first pass. */
GELOS_API gelos_status gelos_corpus_stream_open(const char *corpus_dir, gelos_corpus_source source,
                                                const char *const *subset, size_t n_subset,
                                                gelos_progress_fn progress, void *ud,
                                                gelos_corpus_stream **out, gelos_diag *d);
/* The next take of the pass into *t (*got = 1), or the end of the pass
 * (*got = 0; the next call starts the pass again only after
 * gelos_corpus_stream_rewind). Errors as gelos_corpus_load's, naming the
 * take's file; STALE when a take changed its frame count between passes. */
GELOS_API gelos_status gelos_corpus_stream_next(gelos_corpus_stream *s, gelos_corpus_take *t,
                                                int *got, gelos_diag *d);
/* Start another pass; INVALID before the first pass has ended. */
GELOS_API gelos_status gelos_corpus_stream_rewind(gelos_corpus_stream *s);
/* How many takes a pass hands over. */
GELOS_API size_t gelos_corpus_stream_takes(const gelos_corpus_stream *s);
/* The corpus's index once a pass has ended: every field of a
 * gelos_corpus_data but face and head, which hold the last take read, not
 * the corpus. Borrowed, valid until the stream is closed. */
GELOS_API const gelos_corpus_data *gelos_corpus_stream_index(const gelos_corpus_stream *s);
GELOS_API void gelos_corpus_stream_close(gelos_corpus_stream *s);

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

/* The same fit from rows handed over a take at a time, in two passes
 * (the mean, then the covariance), each over the rows in corpus order:
 * the model is the same bytes as gelos_pca_fit's over the whole matrix.
 * use[n] marks the rows fitted on (NULL: all); rows left out still count
 * for the blocks the sums go in. Opaque; gelos_pca_acc_free accepts NULL.
 *   gelos_pca_acc_new   dim, scale[dim] (NULL: 1); NOMEM, INVALID (dim)
 *   gelos_pca_acc_mean  the first pass
 *   gelos_pca_acc_cov   the second (its first call ends the first: INVALID
 *                       under 2 rows, NUMERIC for a non-finite column)
 *   gelos_pca_acc_fit   the model (`m` overwritten), as gelos_pca_fit */
typedef struct gelos_pca_acc gelos_pca_acc;
GELOS_API gelos_status gelos_pca_acc_new(size_t dim, const double *scale, gelos_pca_acc **out);
GELOS_API void gelos_pca_acc_mean(gelos_pca_acc *a, const double *X, size_t n, const uint8_t *use);
GELOS_API gelos_status gelos_pca_acc_cov(gelos_pca_acc *a, const double *X, size_t n,
                                         const uint8_t *use, gelos_diag *d);
GELOS_API gelos_status gelos_pca_acc_fit(gelos_pca_acc *a, const char *kind, gelos_pca_model *m,
                                         gelos_diag *d);
GELOS_API void gelos_pca_acc_free(gelos_pca_acc *a);

/* Scores of the first k components for every row: pc[n][k] (dgemm). */
GELOS_API gelos_status gelos_pca_scores(const gelos_pca_model *m, const double *X, size_t n,
                                        size_t k, double *pc);

/* gelos_pca_scores over rows handed over a take at a time: the scores of
 * the r-th row added go to pc[r][k] (the caller's array, as long as every
 * row added), in the same blocks as one call over the matrix, so the same
 * bytes. The last rows' scores are written by gelos_pca_proj_free, so `m`
 * and pc must outlive the projector (free it before them, on an error
 * path too). gelos_pca_proj_new: INVALID (k), NOMEM. */
typedef struct gelos_pca_proj gelos_pca_proj;
GELOS_API gelos_status gelos_pca_proj_new(const gelos_pca_model *m, size_t k, double *pc,
                                          gelos_pca_proj **out);
GELOS_API void gelos_pca_proj_add(gelos_pca_proj *p, const double *X, size_t n);
GELOS_API void gelos_pca_proj_free(gelos_pca_proj *p);

/* RMSE(k) of paper Eq. (1) for k = 0..kmax by reconstructing X with the
 * first k components: rmse[kmax + 1], in the units of X. */
GELOS_API gelos_status gelos_pca_rmse(const gelos_pca_model *m, const double *X, size_t n,
                                      size_t kmax, double *rmse);

/* gelos_pca_rmse over rows handed over a take at a time, the same bytes:
 * add every row, then gelos_pca_rmse_acc_finish writes rmse[kmax + 1] and
 * returns 0, or returns 1 when the residuals are so small that they must
 * be measured rather than derived: then the same rows are added again and
 * finish called again. `m` must outlive the accumulator. _new: INVALID
 * (kmax > n_comp), NOMEM; _free accepts NULL. */
typedef struct gelos_pca_rmse_acc gelos_pca_rmse_acc;
GELOS_API gelos_status gelos_pca_rmse_acc_new(const gelos_pca_model *m, size_t kmax,
                                              gelos_pca_rmse_acc **out);
GELOS_API void gelos_pca_rmse_acc_add(gelos_pca_rmse_acc *a, const double *X, size_t n);
GELOS_API int gelos_pca_rmse_acc_finish(gelos_pca_rmse_acc *a, double *rmse);
GELOS_API void gelos_pca_rmse_acc_free(gelos_pca_rmse_acc *a);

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

/* The same from rows handed over a take at a time: range[12] (the lowest
 * and highest finite value of each column) started by _init, widened by
 * _add, made the scale by _scale. */
GELOS_API void gelos_head_range_init(double range[12]);
GELOS_API void gelos_head_range_add(double range[12], const double *head, size_t n);
GELOS_API void gelos_head_range_scale(const double range[12], double scale[6]);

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
