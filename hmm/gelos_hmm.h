/* gelos — hmm: parameter generation from HSMM state statistics.
 *
 * Generation (paper section 4.3) turns per-frame Gaussians over static and
 * dynamic features (the means and variances of the states a label
 * sequence visits) into a smooth trajectory: maximum-likelihood parameter
 * generation (MLPG). For each static dimension it solves
 *
 *     (W' U^-1 W) c = W' U^-1 mu
 *
 * where W stacks the windows (static, delta, delta-delta) of every frame,
 * mu and U^-1 are the frames' means and inverse variances and c is the
 * trajectory. W' U^-1 W is banded, so the stages are those of hts_engine's
 * parameter generation, each callable on its own:
 *
 *   gelos_mlpg_normal_eq   W' U^-1 W (band) and W' U^-1 mu of one dimension
 *   gelos_mlpg_ldl         its LDL' factorisation, in place
 *   gelos_mlpg_solve_ldl   forward and backward substitution
 *   gelos_mlpg             all dimensions of a stream, in the .cmp layout
 *
 * Boundaries, as hts_engine: at frame t a dynamic window that would reach
 * outside [0, T) is not used (its inverse variance counts as 0), so the
 * first and last frames are shaped by the statics and the windows that fit.
 */
#ifndef GELOS_HMM_H
#define GELOS_HMM_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GELOS_MAX_WINDOWS 3     /* static, delta, delta-delta */
#define GELOS_MAX_WIN_HALF 4    /* a window spans at most 2 * 4 + 1 frames */

/* Dynamic-feature windows: window w multiplies frame t + k by
 * coef[w][GELOS_MAX_WIN_HALF + k] for k in [-half[w], half[w]]. Window 0
 * is the static one (coefficient 1). Plain struct. */
typedef struct gelos_windows {
    size_t n;                                           /* 1..GELOS_MAX_WINDOWS */
    int half[GELOS_MAX_WINDOWS];
    double coef[GELOS_MAX_WINDOWS][2 * GELOS_MAX_WIN_HALF + 1];
} gelos_windows;

/* The windows gelos annotate writes (win/pc.win1..3) and computes its
 * cmp features with: 1; -0.5 0 0.5; 1 -2 1. */
GELOS_API void gelos_windows_default(gelos_windows *w);

/* Set window i from n coefficients centred on the frame (n odd, at most
 * 2 * GELOS_MAX_WIN_HALF + 1), as read from an HTS .win file; i == w->n
 * appends. GELOS_ERR_INVALID otherwise (d says why). */
GELOS_API gelos_status gelos_windows_set(gelos_windows *w, size_t i, const double *coef, size_t n,
                                         gelos_diag *d);

/* Half bandwidth of W' U^-1 W for these windows: 2 * max half. */
GELOS_API size_t gelos_mlpg_band(const gelos_windows *w);

/* Normal equations of one static dimension over T frames. mean and ivar
 * hold frame t's value for window k at [t * stride + k * kstride] (for the
 * .cmp layout of dim dimensions: stride = n_win * dim, kstride = dim, and
 * the arrays offset by the dimension). ivar are inverse variances (0: no
 * constraint). wuw[T][band + 1]: row t holds (W' U^-1 W)[t][t + j] for
 * j = 0..band; wum[T]. */
GELOS_API void gelos_mlpg_normal_eq(const gelos_windows *w, const double *mean,
                                    const double *ivar, size_t T, size_t stride, size_t kstride,
                                    double *wuw, double *wum);

/* LDL' factorisation of the band matrix wuw[T][band + 1] in place: the
 * diagonal becomes D, the rest L' (unit diagonal implied).
 * GELOS_ERR_NUMERIC when a pivot is not positive (a frame without any
 * constraint, or every inverse variance 0 there). */
GELOS_API gelos_status gelos_mlpg_ldl(double *wuw, size_t T, size_t band);

/* Solve L D L' c = wum with the factorised band: c[T] (may alias wum). */
GELOS_API void gelos_mlpg_solve_ldl(const double *wuw, size_t T, size_t band, const double *wum,
                                    double *c);

/* MLPG of a stream of dim static dimensions over T frames: mean and ivar
 * are [T][n_win * dim] in the .cmp layout (the statics of every dimension,
 * then their deltas, then their delta-deltas); out[T][dim]. Work space is
 * allocated here. GELOS_ERR_NUMERIC (d names the dimension) when the
 * normal equations are singular. */
GELOS_API gelos_status gelos_mlpg(const gelos_windows *w, const double *mean, const double *ivar,
                                  size_t T, size_t dim, double *out, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
