/* gelos — hmm: parameter generation from HSMM state statistics, and eye
 * blinks.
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
#include "gelos_figure.h"
#include "gelos_take.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GELOS_MAX_WINDOWS 3  /* static, delta, delta-delta */
#define GELOS_MAX_WIN_HALF 4 /* a window spans at most 2 * 4 + 1 frames */

/* Dynamic-feature windows: window w multiplies frame t + k by
 * coef[w][GELOS_MAX_WIN_HALF + k] for k in [-half[w], half[w]]. Window 0
 * is the static one (coefficient 1). Plain struct. */
typedef struct gelos_windows {
    size_t n; /* 1..GELOS_MAX_WINDOWS */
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
GELOS_API void gelos_mlpg_normal_eq(const gelos_windows *w, const double *mean, const double *ivar,
                                    size_t T, size_t stride, size_t kstride, double *wuw,
                                    double *wum);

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

/* ---- eye blinks (paper section 6) ----------------------------------------
 *
 * Blinks are added after generation, on the eyelids: a generic blink shape
 * (the mean of the corpus's blinks, resampled to their mean length and
 * scaled to [0, 1]: the factor applied to the distance between upper and
 * lower eyelid), blink times from the distribution of the delays between
 * blinks and blink lengths from the distribution of their durations, both
 * Gaussian kernel density estimates of the corpus's values.
 *
 *   gelos_blink_opening    take -> eyelid opening per frame
 *   gelos_blink_detect     opening -> blinks
 *   gelos_blink_model_fit  the takes' openings and blinks -> model
 *   gelos_blink_plan       model, length, seed -> blinks to add
 *   gelos_blink_apply      blinks -> the upper eyelid markers moved
 */

/* One blink: frames [start, start + len). */
typedef struct gelos_blink {
    size_t start, len;
} gelos_blink;

/* The eyelid opening of every frame, mm: the mean over the eyes whose two
 * markers are seen of |upper - lower|, NaN when neither eye is. The eyes
 * are the markers EyelidUpperL/EyelidLowerL and EyelidUpperR/EyelidLowerR
 * (the avlasyn33 names); GELOS_ERR_NOT_FOUND when a take has neither
 * pair. open[t->n_frames]. */
GELOS_API gelos_status gelos_blink_opening(const gelos_take *t, double *open, gelos_diag *d);

typedef struct gelos_blink_detect_opts {
    double window_s;     /* the open level: median opening over this window, default 1 s */
    double close;        /* a blink closes the eye below this share of the level, default 0.5 */
    double edge;         /* and runs while the opening is below this share, default 0.95 */
    double min_s, max_s; /* blink length bounds, default 0.05 and 0.6 s */
} gelos_blink_detect_opts;

GELOS_API void gelos_blink_detect_opts_default(gelos_blink_detect_opts *o);

/* Blinks of an opening signal at `rate` frames per second (o NULL:
 * defaults). *out is a fresh array of *n_out blinks in time order (free
 * with gelos_free; NULL when none). NaN frames never belong to a blink. */
GELOS_API gelos_status gelos_blink_detect(const double *open, size_t n, double rate,
                                          const gelos_blink_detect_opts *o, gelos_blink **out,
                                          size_t *n_out);

/* Gaussian kernel density estimate of n values v with weights w (NULL:
 * all equal; otherwise positive, any scale): the bandwidth of Silverman's
 * rule as scipy.stats.gaussian_kde(v, bw_method='silverman', weights=w)
 * computes it, (3 n_eff / 4)^(-1/5) times the weighted standard deviation
 * (n_eff = (sum w)^2 / sum w^2; with equal weights n and the sample
 * standard deviation), and the density at x. NaN when it is undefined
 * (fewer than 2 values, zero spread). */
GELOS_API double gelos_kde_bandwidth(const double *v, const double *w, size_t n);
GELOS_API double gelos_kde_pdf(const double *v, const double *w, size_t n, double bw, double x);

/* Blink model. Plain struct; release with gelos_blink_model_free. */
typedef struct gelos_blink_model {
    double rate;      /* frames per second */
    size_t shape_len; /* frames of the generic blink */
    double *shape;    /* [shape_len] factor on the opening: 1 the eye's open level
                         (the detector's), 0 shut; the ends a little below 1 */
    size_t n_delay;   /* delays between successive blinks of a take, s */
    double *delay;
    double *delay_w; /* [n_delay] their weights, summing to 1 (NULL: equal): a delay
                        of x s fits whole in a take of L s with odds (L - x), so long
                        delays are under-seen in short takes; the weight undoes that */
    double delay_bw;
    int delay_log;  /* the delay and onset kernels are normal in log seconds (their
                       bandwidths too): delays are positive and skewed; 0 in files
                       of gelos 0.1, whose kernels are in seconds */
    size_t n_onset; /* a take's start to its first blink, s (0: none known; the
                       first blink then as in a process already running) */
    double *onset;
    double *onset_w; /* [n_onset] their weights, summing to 1: an onset of x s is
                        seen only in takes longer than x, the weight undoes that */
    double onset_bw;
    size_t n_dur; /* blink durations, s */
    double *dur;
    double dur_bw;
} gelos_blink_model;

GELOS_API void gelos_blink_model_free(gelos_blink_model *m);

/* Fit on n_takes takes: open[i][len[i]] and their blinks blinks[i][nb[i]],
 * all at `rate`. The shape is the mean of the blinks' openings over the
 * open level around each (the median over 1 s, as the detector's), each
 * resampled to the mean length, then scaled so its lowest point is 0 and
 * the open level stays 1 (paper Fig. 13; so a blink added over len frames
 * is found again by the detector as len frames). The delays and onsets are
 * weighted against the takes' lengths (delay_w, onset_w), their kernels
 * log-normal (delay_log). GELOS_ERR_INVALID (d says why) with
 * fewer than 2 blinks or fewer than 2 delays. `m` is overwritten. */
GELOS_API gelos_status gelos_blink_model_fit(const double *const *open, const size_t *len,
                                             const gelos_blink *const *blinks, const size_t *nb,
                                             size_t n_takes, double rate, gelos_blink_model *m,
                                             gelos_diag *d);

/* The model's density of delays (which 'd') at x s: 'd' delays, 'o' onsets,
 * 'l' durations; NaN for a density the model does not have. */
GELOS_API double gelos_blink_density(const gelos_blink_model *m, char which, double x);

/* Blinks for n frames: the first at an onset drawn from the model's onset
 * density (without one, as in a renewal process already running when
 * frame 0 starts: a delay drawn in proportion to its length, times a
 * uniform phase), then delays and durations drawn from the model's
 * densities (positive draws only); deterministic for a seed. *out fresh
 * (gelos_free), *n_out blinks. */
GELOS_API gelos_status gelos_blink_plan(const gelos_blink_model *m, size_t n, uint64_t seed,
                                        gelos_blink **out, size_t *n_out);

/* Add the blinks to upper-eyelid trajectories: at frame f of a blink the
 * upper marker moves to lower + s (upper - lower), s the generic shape
 * resampled (linearly) to the blink's length. upper and lower are
 * [n][3] with rows `stride` doubles apart (3 for packed arrays). */
GELOS_API void gelos_blink_apply(const gelos_blink_model *m, const gelos_blink *b, size_t nb,
                                 double *upper, const double *lower, size_t n, size_t stride);

/* The model file, JSON:
 *   {"generator": "gelos 0.1.0", "stage": "blinks", "rate": 100,
 *    "shape": [...], "delays_s": [...], "delay_weights": [...],
 *    "delay_bandwidth_s": b, "delay_kernels": "log", "onsets_s": [...],
 *    "onset_weights": [...], "onset_bandwidth_s": b, "durations_s": [...],
 *    "duration_bandwidth_s": b}
 * "delay_kernels" is "log" (delay_log) or absent (kernels in seconds).
 * The weights are optional (absent: equal weights); when present they have
 * one positive number per value, and the reader scales them to sum 1. The
 * onsets are optional as a group (files of gelos 0.1 have none).
 * Written atomically; numbers with 17 digits, so a model reads back
 * exactly. The reader names path:line:col of a missing or wrong member. */
GELOS_API gelos_status gelos_blink_model_write_path(const char *path, const gelos_blink_model *m,
                                                    gelos_diag *d);
GELOS_API gelos_status gelos_blink_model_read_src(gelos_src *s, gelos_blink_model *m,
                                                  gelos_diag *d);
GELOS_API gelos_status gelos_blink_model_read_path(const char *path, gelos_blink_model *m,
                                                   gelos_diag *d);
GELOS_API gelos_status gelos_blink_model_read_file(FILE *f, const char *name, gelos_blink_model *m,
                                                   gelos_diag *d);
GELOS_API gelos_status gelos_blink_model_read_mem(const void *data, size_t n, const char *name,
                                                  gelos_blink_model *m, gelos_diag *d);

/* The model as a picture (the paper's Figs. 13-15, one panel each): the
 * generic blink shape, and the delays and durations as histograms under
 * their fitted densities. `f` is overwritten (gelos_figure_free it in
 * every case); draw it with render's gelos_figure_write_png.
 * GELOS_ERR_INVALID for a model without a shape or with fewer than 2
 * delays or durations, GELOS_ERR_NOMEM. */
GELOS_API gelos_status gelos_blink_model_figure(const gelos_blink_model *m, gelos_figure *f);

/* The corpus stage: every CORPUS/takes/<utt>.c3d (absolute positions;
 * clean/ holds deltas from the neutral face), blinks detected, the model
 * fitted and written to CORPUS/models/blinks.json, with a report in
 * CORPUS/models/blinks.txt. With truth_dir, the detection is scored
 * against truth_dir/blinks.csv (utterance,onset_frame,frames,...; a true
 * blink is found when a detected one starts within 5 frames of it). */
typedef struct gelos_blink_corpus_summary {
    size_t n_takes, n_frames, n_blinks;
    double mean_delay_s, mean_duration_s;
    size_t shape_len;
    int scored;
    size_t n_true, n_found_true;                                   /* with truth */
    double precision, recall, mean_onset_error, mean_length_error; /* frames */
} gelos_blink_corpus_summary;

GELOS_API gelos_status gelos_blink_corpus(const char *corpus_dir, const gelos_blink_detect_opts *o,
                                          const char *truth_dir, gelos_blink_corpus_summary *s,
                                          gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
