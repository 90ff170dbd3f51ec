/* gelos — hmm: objective scores of generated trajectories against the
 * original ones (the measurements behind `gelos eval`, the objective side
 * of Çakmak & Dutoit's Table 4 comparison).
 *
 * Each stage is one equation over plain arrays:
 *
 *   gelos_eval_marker_rmse   per-marker RMSE of 3-D trajectories, mm
 *   gelos_eval_corr          Pearson correlation of two strided signals
 *   gelos_eval_var           variance (ddof 0) of a strided signal
 *   gelos_eval_bootstrap     mean over items and its percentile interval
 *
 * Combining them with generation and annotate's oscillation detector is
 * the CLI's job (cli/cmd_eval.c): hmm does not include peer stages.
 */
#ifndef GELOS_EVAL_H
#define GELOS_EVAL_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Per-marker RMSE of a[n][m][3] against b (same layout), rows `stride`
 * doubles apart (>= 3 m): per_marker[m] (may be NULL) receives
 * sqrt(mean over frames of |a - b|^2) for each marker; returns their mean
 * over markers, 0 for n or m 0. */
GELOS_API double gelos_eval_marker_rmse(const double *a, const double *b, size_t n, size_t m,
                                        size_t stride, double *per_marker);

/* Pearson correlation of x[i * stride] and y[i * stride], i < n. A signal
 * without variance has no direction to agree with: 0 (never NaN). */
GELOS_API double gelos_eval_corr(const double *x, const double *y, size_t n, size_t stride);

/* Variance (1/n) of x[i * stride], i < n; 0 for n 0. */
GELOS_API double gelos_eval_var(const double *x, size_t n, size_t stride);

/* Mean of x[n] and its bootstrap percentile interval: n_resamples draws of
 * n items with replacement (a splitmix64 stream from `seed`, so the same
 * seed gives the same interval), the 2.5th and 97.5th percentiles of the
 * draws' means into *lo, *hi (the percentiles linearly interpolated, as
 * numpy.percentile). With n 0 all three are 0; NaN items are not allowed.
 * GELOS_ERR_NOMEM; GELOS_ERR_INVALID for n_resamples 0. */
GELOS_API gelos_status gelos_eval_bootstrap(const double *x, size_t n, size_t n_resamples,
                                            uint64_t seed, double *mean, double *lo, double *hi);

#ifdef __cplusplus
}
#endif
#endif
