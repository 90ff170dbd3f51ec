/* gelos — hmm: hidden semi-Markov models of laughter, their training and
 * their clustering (paper section 5; the recipe of the HTS 2.3 demo).
 *
 * A model is a left-to-right HSMM without skips: S emitting states, each
 * with a diagonal Gaussian over one stream of static + dynamic features and
 * a Gaussian state-duration density. Context-dependent models share their
 * parameters through decision trees (one per state, one for the
 * durations), grown by the minimum description length criterion. The
 * trained result is a gelos_voice (io/gelos_voice.h).
 *
 * Stages, each callable alone:
 *   gelos_cluster_tree       context statistics -> MDL decision tree
 *   gelos_hsmm_segment_fb    one label's frames, its states' densities ->
 *                            likelihood, state occupancies, duration posteriors
 *   gelos_train_corpus       the whole recipe on CORPUS/hts/<stream>/
 */
#ifndef GELOS_HSMM_H
#define GELOS_HSMM_H

#include "gelos_core.h"
#include "gelos_hts.h"
#include "gelos_voice.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- decision-tree clustering (hmm/cluster.c) ----------------------------
 *
 * Items are the context-dependent models of one state (or their duration
 * models): item i has the full-context label labels[i], the occupancy
 * occ[i] (frames, or occurrences for durations) and the first- and
 * second-order sums of the data it was given, sum[i * dim + k] and
 * sumsq[i * dim + k] (sums of o and of o^2 weighted by the occupancy).
 *
 * A node's statistics are the sums of its items'; its Gaussian has the
 * maximum-likelihood diagonal variance sumsq/occ - (sum/occ)^2, raised to
 * floor[k] when below. Starting from the root (every item), a leaf is split
 * by the question that gains most likelihood,
 *
 *   gain = 1/2 [occ_p ln|S_p| - occ_yes ln|S_yes| - occ_no ln|S_no|],
 *
 * when gain > mdl_factor * K * ln(occ_root), K = 2 * dim (a mean and a
 * variance per dimension), and each child keeps an occupancy of at least
 * min_occ. (Shinoda and Watanabe's description length counts K/2 per leaf:
 * their criterion is mdl_factor = 0.5.) Leaves are split best gain first
 * until no split passes; ties go to the lower question index. Leaves are
 * numbered depth first, NO before YES, so the tree and its numbering depend
 * only on the data. */

typedef struct gelos_cluster_opts {
    double mdl_factor; /* alpha, default 1 */
    double min_occ;    /* least occupancy of a leaf, default 10 (HTS: 5 for durations) */
} gelos_cluster_opts;

GELOS_API void gelos_cluster_opts_default(gelos_cluster_opts *o);

/* What a clustering found, for the training log. */
typedef struct gelos_cluster_info {
    size_t n_leaves;
    double occ_root;
    double log_lik_root; /* log-likelihood of the data under the root Gaussian */
    double log_lik;      /* under the leaves' Gaussians */
} gelos_cluster_info;

/* Grow a tree over n items of dimension dim with the questions qs. `tree`
 * is overwritten (free with gelos_tree_free); leaf_of[n] receives each
 * item's 0-based leaf (pdf) index; info may be NULL; o NULL means the
 * defaults. Items with occ 0 follow the questions without weighing on any
 * split. GELOS_ERR_INVALID (d says why) when n or dim is 0, every
 * occupancy is 0, a sum is not finite or an occupancy negative, a floor[k]
 * is not positive and finite, or an option is negative or not finite;
 * GELOS_ERR_NOMEM. On failure `tree` is left empty. */
GELOS_API gelos_status gelos_cluster_tree(const char *const *labels, size_t n, size_t dim,
                                          const double *occ, const double *sum, const double *sumsq,
                                          const double *floor, const gelos_hts_qset *qs,
                                          const gelos_cluster_opts *o, gelos_tree *tree,
                                          int32_t *leaf_of, gelos_cluster_info *info,
                                          gelos_diag *d);

/* ---- one label's frames (hmm/hsmm.c) ---------------------------------------
 *
 * A label covers L frames that its S states share in order, each state at
 * least one frame and at most dmax[s] frames (no skips). With e[s * L + t]
 * the log density of frame t under state s and state s's duration density
 * N(d; dur_mean[s], dur_var[s]) (the Gaussian density at integer d, as HTS
 * uses it), a segmentation d_0 + ... + d_{S-1} = L has weight
 *
 *   prod_s N(d_s; mu_s, v_s) prod_{t in state s} exp(e[s][t]),
 *
 * and the label's log-likelihood is the log of their sum. Forward-backward
 * over explicit durations, in log arithmetic, gives it and the posteriors:
 *   gamma[s * L + t]  probability that frame t is in state s;
 *   dpost[s * dcap + d - 1]  probability that state s lasts d frames
 *                            (d = 1..dcap; durations beyond dcap are not stored).
 * Cost O(L sum_s dmax[s]). GELOS_ERR_INVALID when S or L is 0, L < S or
 * sum dmax < L (no segmentation fits); GELOS_ERR_NUMERIC when no
 * segmentation has a finite weight; GELOS_ERR_NOMEM. gamma and dpost may
 * be NULL. */
GELOS_API gelos_status gelos_hsmm_segment_fb(const double *e, size_t S, size_t L,
                                             const double *dur_mean, const double *dur_var,
                                             const size_t *dmax, double *gamma, double *dpost,
                                             size_t dcap, double *loglik);

/* Log density of n frames under S diagonal Gaussians: e[s * n + t] =
 * log N(obs[t * stride .. + dim]; mean[s * dim ..], var[s * dim ..]). */
GELOS_API void gelos_hsmm_log_gauss(const double *mean, const double *var, size_t S, size_t dim,
                                    const float *obs, size_t stride, size_t n, double *e);

/* The longest duration a state is given: max(5, mean + 10 sd) frames
 * (HTS's MAXSTDDEVCOEF 10 and MINDUR 5), rounded up. */
GELOS_API size_t gelos_hsmm_dmax(double dur_mean, double dur_var);

/* ---- training (hmm/train.c) -------------------------------------------------
 *
 * The recipe of the HTS 2.3 demo (Training.pl), on data in memory:
 *
 *   global      mean and variance of every feature; variance floors
 *               var_floor x the global variance (durations: var_floor x the
 *               variance of the initial state durations, at least 0.01 frame^2)
 *   init        per class (mono label), segmental k-means as HInit: states
 *               cut uniformly, then Viterbi re-alignment until it stops
 *               changing (at most init_iter passes); duration means and
 *               variances from the alignment
 *   rest        HSMM Baum-Welch of the monophones, as HRest (rest_iter passes)
 *   embedded    n_reest HSMM re-estimations of the monophones
 *   clone       every full-context label a copy of its monophone; one
 *               statistics pass without floors
 *   cluster     one MDL tree per state and one for the durations
 *               (gelos_cluster_tree; min_occ and min_dur_occ)
 *   tied        n_reest re-estimations of the clustered models
 *   (second pass, as the demo: untie, statistics, re-cluster, n_reest
 *   re-estimations)
 *
 * Each state's longest duration is max(5, mu + 10 sd) frames of the model
 * an E-step uses, never less than an earlier E-step allowed that label
 * (so the segmentations summed over only grow and no EM pass lowers the
 * likelihood).
 *
 * Each label's frames are given by its times: a label's states share
 * exactly its frames (the segmentation of gelos segment and annotate is the
 * definition of the classes), so an embedded re-estimation is the sum over
 * labels of gelos_hsmm_segment_fb. An HSMM has no transition
 * probabilities: the state-duration densities take their place.
 *
 * Statistics are kept per label occurrence and summed in corpus order, so
 * the model does not depend on the number of threads, nor on how the takes
 * are spread over processes: a process computes the records of its takes
 * (`mine`), and `reduce` (when set) sums the record buffers of every
 * process in place (MPI_Allreduce: the other processes' records are 0). */

typedef struct gelos_train_seg {
    size_t start, end;  /* frames [start, end) of the take */
    const char *mono;   /* class: the mono label */
    const char *full;   /* full-context label */
    unsigned long line; /* line in its label file, for messages (0: unknown) */
} gelos_train_seg;

typedef struct gelos_train_take {
    const char *name;
    size_t n_frames;
    const float *obs; /* [n_frames][dim] */
    size_t n_seg;
    const gelos_train_seg *seg; /* in time order, covering [0, n_frames) */
} gelos_train_take;

typedef struct gelos_train_data {
    const char *stream; /* "face", "head" */
    double rate;        /* frames per second */
    size_t dim;         /* features per frame: statics x windows */
    size_t n_windows;
    size_t win_len[GELOS_VOICE_MAX_WINDOWS];
    double win[GELOS_VOICE_MAX_WINDOWS][GELOS_VOICE_MAX_WIN_LEN];
    const gelos_hts_qset *qs;
    size_t n_takes;
    const gelos_train_take *takes;
} gelos_train_data;

typedef int (*gelos_train_reduce_fn)(void *ud, double *buf, size_t n);

typedef struct gelos_train_opts {
    size_t n_states;                 /* emitting states, default 5 */
    double mdl_factor;               /* 0 (default): the stream's, gelos_train_mdl_default */
    size_t n_reest;                  /* re-estimations per stage, default 5 */
    size_t init_iter;                /* HInit passes at most, default 20 */
    size_t rest_iter;                /* HRest passes, default 5 */
    double var_floor;                /* default 0.01 */
    double min_occ;                  /* default 10 */
    double min_dur_occ;              /* default 5 */
    int second_pass;                 /* untie, re-cluster, re-estimate: default 1 */
    size_t jobs;                     /* threads, default 1 */
    const uint8_t *mine;             /* takes this process computes (NULL: all, or by shard) */
    size_t shard_index, shard_count; /* without mine: take i is this process's when
                                        i % shard_count == shard_index (count 0: all) */
    gelos_train_reduce_fn reduce;
    void *reduce_ud;
    gelos_progress_fn progress;
    void *progress_ud;
    /* takes only scored, never trained on: the log gets their
       log-likelihood per frame under the monophones and the final models */
    const gelos_train_data *heldout;
} gelos_train_opts;

GELOS_API void gelos_train_opts_default(gelos_train_opts *o);

/* The MDL factor a stream trains with by default: 1 (HTS's) for the face;
 * 4 for the head, whose slow, strongly correlated frames make alpha = 1
 * grow trees that fit the training takes and lose on held-out ones (full
 * synthetic corpus, seed 1, held-out log-likelihood per frame: monophones
 * -1.257, alpha 1 -1.348, 2 -1.271, 4 -1.109, 6 -1.085, 8 -1.116; the face
 * is best at 1: -15.921 against -15.944 at 0.5 and -15.933 at 2). */
GELOS_API double gelos_train_mdl_default(const char *stream);

/* One line of the training log: the log-likelihood per frame of the data
 * under the model an E-step used. */
typedef struct gelos_train_iter {
    char stage[16]; /* "init", "rest", "embedded", "clone", "tied", "clone2", "tied2" */
    unsigned iter;  /* 1-based within the stage */
    double ll_per_frame;
} gelos_train_iter;

typedef struct gelos_train_tree {
    unsigned pass;  /* 1 or 2 */
    char name[16];  /* "state2".."stateN+1" (HTS numbering), "duration" */
    size_t n_items; /* contexts */
    gelos_cluster_info info;
} gelos_train_tree;

typedef struct gelos_train_log {
    size_t n_iter, cap_iter;
    gelos_train_iter *iter;
    size_t n_tree, cap_tree;
    gelos_train_tree *tree;
    double seconds[8]; /* global, init, rest, embedded, cluster 1, tied, cluster 2, tied 2 */
    size_t n_frames, n_labels, n_contexts, n_classes;
    int has_heldout;
    size_t heldout_frames;
    double heldout_ll_mono, heldout_ll; /* per frame */
} gelos_train_log;

GELOS_API void gelos_train_log_free(gelos_train_log *log);

/* Train on `data` with options o (NULL: defaults). `voice` is overwritten
 * with the clustered models (one stream named data->stream, its trees,
 * pdfs and the duration tree and pdfs; free with gelos_voice_free); `log`
 * (may be NULL) receives the log. Errors (d names the take and label line):
 * GELOS_ERR_INVALID for a label shorter than the states, a class without
 * training frames, non-finite features, labels that do not cover their
 * take; GELOS_ERR_NUMERIC; GELOS_ERR_NOMEM. */
GELOS_API gelos_status gelos_train(const gelos_train_data *data, const gelos_train_opts *o,
                                   gelos_voice *voice, gelos_train_log *log, gelos_diag *d);

/* The corpus stage: CORPUS/hts/<stream>/ (as gelos annotate writes it:
 * scp/train.scp, cmp/, labels/{full,mono}/, questions/, win/, manifest.json)
 * trained into CORPUS/models/<stream>/:
 *   voice.gelos     the models (gelos_voice_write_path)
 *   trees.inf       the questions, the state trees and the duration tree, as HTS writes them
 *   contexts.txt    every context of lists/full_all.list with its duration and state pdfs
 *   log.txt, log.json  the training log
 * and, with htsvoice set, CORPUS/models/<stream>.htsvoice (padded with a
 * constant second stream so /usr/bin/hts_engine runs it). The folder is
 * written in full under a temporary name and then put in place, so a
 * failed run leaves the old models as they were. The takes of
 * manifest.json's test_split are never trained on; those of scp/test.scp
 * are scored as held-out data. o->n_states 0 takes the count of the
 * corpus's hts manifest. */
typedef struct gelos_train_corpus_summary {
    char stream[16];
    size_t n_states, dim, n_train, n_heldout, n_all_contexts;
    gelos_train_log log; /* release with gelos_train_log_free */
    size_t leaves[33];   /* per state tree, then the duration tree */
    double seconds;
    char out_dir[512];
    /* sharded runs */
    int done;      /* the models are written */
    size_t pass;   /* the pass accumulated or merged, 1-based */
    char next[16]; /* the next pass's name ("done" when done) and iteration */
    unsigned next_iter;
    size_t n_stats_takes; /* takes whose records were written or merged */
} gelos_train_corpus_summary;

/* How gelos_train_corpus runs. All zero: train in this process and write
 * the models. Sharded (HERest -p style), pass by pass: `accumulate` names
 * an scp file of the takes of one shard, whose records for the next pass
 * are written to `stats`; `merge` lists the stats files of every shard of
 * a pass: they are checked (same corpus, stream and pass; every take once)
 * and summed, the pass is kept in CORPUS/models/.<stream>.passes/ and run,
 * and once the last pass is merged the models are written as a plain run
 * writes them (byte for byte the same) and the passes folder is removed.
 * Each accumulate or merge replays the kept passes first (their M-steps
 * and clustering, no E-step). no_write: train without writing anything
 * (the MPI driver's ranks other than 0). */
typedef struct gelos_train_corpus_run {
    int htsvoice;
    int no_write;
    const char *accumulate;
    const char *stats;
    const char *const *merge;
    size_t n_merge;
} gelos_train_corpus_run;

GELOS_API gelos_status gelos_train_corpus(const char *corpus, const char *stream,
                                          const gelos_train_opts *o,
                                          const gelos_train_corpus_run *run,
                                          gelos_train_corpus_summary *s, gelos_diag *d);

/* The recipe pass by pass, for drivers that spread the takes over
 * processes or machines (gelos train --accumulate / --merge, the MPI
 * driver). gelos_train is
 *
 *   new; while (!done) { accumulate; update; } result; free
 *
 * A pass's records are doubles per take: gelos_trainer_records gives take
 * i's slice of the current pass (filled by accumulate for the takes of
 * o->mine, zero for the others, or written by the caller); update runs
 * what follows the pass (M-step, floors, clustering) from the complete
 * records and moves to the next. Records summed over processes in any
 * order give the same model, since every take's records come from one
 * process only. */
typedef struct gelos_trainer gelos_trainer;

GELOS_API gelos_status gelos_trainer_new(gelos_trainer **out, const gelos_train_data *data,
                                         const gelos_train_opts *o, gelos_diag *d);
GELOS_API void gelos_trainer_free(gelos_trainer *t);
GELOS_API int gelos_trainer_done(const gelos_trainer *t);
/* Name of the next pass ("global", "uniform", "init", "rest", "embedded",
 * "clone", "tied", "clone2", "tied2"; "done") and its 1-based iteration. */
GELOS_API const char *gelos_trainer_pass(const gelos_trainer *t, unsigned *iter);
/* Take i's records of the current pass: *n doubles (NULL, 0 when done). */
GELOS_API double *gelos_trainer_records(gelos_trainer *t, size_t take, size_t *n);
GELOS_API gelos_status gelos_trainer_accumulate(gelos_trainer *t, gelos_diag *d);
GELOS_API gelos_status gelos_trainer_update(gelos_trainer *t, gelos_diag *d);
/* When done: the voice and the log (moved out; free both). */
GELOS_API gelos_status gelos_trainer_result(gelos_trainer *t, gelos_voice *voice,
                                            gelos_train_log *log, gelos_diag *d);

/* Log-likelihood per frame of takes under a voice's first stream (labels
 * through the trees, durations bounded as in training): for the held-out
 * takes. */
GELOS_API gelos_status gelos_voice_loglik(const gelos_voice *v, const gelos_train_data *data,
                                          double *ll_per_frame, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
