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
                                          const double *occ, const double *sum,
                                          const double *sumsq, const double *floor,
                                          const gelos_hts_qset *qs, const gelos_cluster_opts *o,
                                          gelos_tree *tree, int32_t *leaf_of,
                                          gelos_cluster_info *info, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
