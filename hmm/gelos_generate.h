/* gelos — hmm: generation from a voice, as hts_engine API 1.10 generates
 * (HTS_engine.c, HTS_sstream.c, HTS_pstream.c, HTS_gstream.c), so that
 * gelos_generate is a drop-in for hts_engine's parameter generation.
 *
 * Four public stages, each filling more of one plain struct (gelos_gen) so
 * that every intermediate result can be read:
 *
 *   gelos_gen_states     labels -> per label and state the duration pdf,
 *                        per stream and state the pdf (decision trees), the
 *                        GV pdf of the first label and the GV switches
 *                        (GV_OFF_CONTEXT)
 *   gelos_gen_durations  state durations, frames: hts_engine's rules
 *   gelos_gen_frames     per stream the frames of the parameter sequence
 *                        (MSD: those whose state's weight exceeds the
 *                        threshold) with their means and inverse variances
 *   gelos_gen_params     MLPG per stream (gelos_mlpg_* stages), then the
 *                        global-variance iterations where GV is on
 *
 * gelos_generate runs the four. gelos_gen_free releases what they filled.
 *
 * Durations (gelos_gen_durations), as HTS_SStreamSet_create:
 *  - default: each state max(1, floor(mean + 0.5));
 *  - a total (opts.total_frames, or the sum of the means / opts.speed when
 *    speed != 1): the maximum-likelihood durations under that total,
 *    d_i = floor(mu_i + rho sigma_i^2 + 0.5) (at least 1) with
 *    rho = (T - sum mu) / sum sigma^2, then one frame at a time added to (or
 *    taken from a state longer than 1) the state whose
 *    |rho - (d_i +- 1 - mu_i) / sigma_i^2| is smallest (the first of equals)
 *    until the total is T = floor(total + 0.5);
 *  - label times (opts.label_times, hts_engine -vp): each label that has an
 *    end time gets the same rule with T its end frame minus the frames
 *    already placed (rounded as above), over its own states and those of
 *    the untimed labels before it; a label whose time came from the next
 *    label's start counts as timed.
 * Unlike hts_engine, which warns and gives every state one frame, a total
 * shorter than the states it covers is GELOS_ERR_RANGE.
 *
 * Parameters (gelos_gen_frames, gelos_gen_params): a dynamic window whose
 * reach leaves the sequence, or for an MSD stream touches an unvoiced
 * frame, is given inverse variance 0 at that frame; inverse variances are
 * 1/var with hts_engine's guards (HTS_finv: 0 for |var| >= 1e19, 1e38 for
 * 0 <= var <= 1e-19). GV (Toda and Tokuda 2007, as HTS_pstream.c): per
 * dimension the MLPG trajectory is first scaled about its mean to the GV
 * mean (gv_weight x the pdf's mean), then 5 Newton-like steps (step 0.1;
 * from the second step on x0.5 when the objective grew, x1.2 when it
 * fell) over the frames whose state has GV on; frames of GV_OFF_CONTEXT
 * labels are left out of the variance and never moved.
 */
#ifndef GELOS_GENERATE_H
#define GELOS_GENERATE_H

#include "gelos_core.h"
#include "gelos_hmm.h"
#include "gelos_htk.h"
#include "gelos_voice.h"

#ifdef __cplusplus
extern "C" {
#endif

/* hts_engine's value of an unvoiced frame in -of output (HTS_NODATA). */
#define GELOS_GEN_UNVOICED (-1.0e10)

typedef struct gelos_gen_opts {
    int use_gv;           /* 1 (default): GV on the streams whose voice has it; 0: off */
    double gv_weight;     /* the GV mean is scaled by it (hts_engine -jm, -jf); default 1 */
    double msd_threshold; /* a state is voiced when its MSD weight exceeds it; default 0.5 */
    double speed;         /* default 1; otherwise the total is sum of means / speed (-r) */
    size_t total_frames;  /* 0 (default): none; else the total length, frames */
    int label_times;      /* 1: the labels' end times place the states (-vp); default 0 */
} gelos_gen_opts;

GELOS_API void gelos_gen_opts_default(gelos_gen_opts *o);

/* One stream's generation. Arrays over states are [n_labels * n_states],
 * state s of label l at l * n_states + s. */
typedef struct gelos_gen_stream {
    size_t vector_length; /* statics per frame */
    size_t n_windows;
    size_t width; /* vector_length * n_windows: one pdf's means */
    int is_msd;
    gelos_windows win;
    /* stage 1 */
    int32_t *pdf;       /* [states]: 0-based leaf of the state's tree */
    double *mean, *var; /* [states][width], the .cmp layout (statics, deltas, ...) */
    double *msd;        /* [states] MSD weight; NULL when not MSD */
    int use_gv;         /* GV on for this stream */
    int32_t gv_pdf;     /* the GV leaf of the first label, -1 without GV */
    double *gv_mean,
        *gv_var; /* [vector_length]; the pdf's values (gv_var is used as a precision) */
    unsigned char *gv_switch; /* [states]: 0 for a GV_OFF_CONTEXT label; NULL without GV */
    /* stage 3 */
    unsigned char *voiced; /* [n_frames]: 1 when the frame is in the sequence (always, non-MSD) */
    size_t n_seq;          /* frames in the sequence */
    double *frame_mean, *frame_ivar; /* [n_seq][width]; ivar 0 where a window is not used */
    unsigned char *frame_gv;         /* [n_seq]: GV applies there; NULL without GV */
    size_t n_gv;                     /* frames with frame_gv set */
    /* stage 4 */
    double *par; /* [n_seq][vector_length] generated statics */
} gelos_gen_stream;

typedef struct gelos_gen {
    size_t n_labels, n_states; /* states per label (the voice's NUM_STATES) */
    size_t n_streams;
    /* stage 1 */
    int32_t *dur_pdf;           /* [n_labels] leaf of the duration tree */
    double *dur_mean, *dur_var; /* [states], frames */
    /* stage 2 */
    size_t *dur; /* [states] frames */
    size_t n_frames;
    gelos_gen_stream *streams; /* [n_streams] */
} gelos_gen;

/* Empty result (no allocation). */
GELOS_API void gelos_gen_init(gelos_gen *g);
/* Release everything and empty the struct; NULL accepted. */
GELOS_API void gelos_gen_free(gelos_gen *g);

/* Frames of label l: the sum of its states' durations (after stage 2). */
GELOS_API size_t gelos_gen_label_frames(const gelos_gen *g, size_t l);

/* Stage 1. `g` is overwritten (gelos_gen_free first if it held a result).
 * lab: the labels (their times are read only by stage 2). Errors:
 * GELOS_ERR_INVALID for no labels or an empty label, GELOS_ERR_NOT_FOUND
 * when a label reaches no leaf of a tree (d names the label, its line, the
 * stream and the state), GELOS_ERR_NOMEM. On failure g is left empty. */
GELOS_API gelos_status gelos_gen_states(const gelos_voice *v, const gelos_htk_lab *lab,
                                        const gelos_gen_opts *o, gelos_gen *g, gelos_diag *d);

/* Stage 2: g->dur and g->n_frames. lab must be the labels of stage 1 (for
 * their times with o->label_times); v gives the frame rate. Errors:
 * GELOS_ERR_RANGE when a total or a label's length is shorter than its
 * states (d names the label), GELOS_ERR_INVALID when label times are asked
 * for and the labels have none, or go backwards. */
GELOS_API gelos_status gelos_gen_durations(const gelos_voice *v, const gelos_htk_lab *lab,
                                           const gelos_gen_opts *o, gelos_gen *g, gelos_diag *d);

/* The duration rule with a total, on its own: dur[n] from mean[n] and
 * var[n] so that they sum to floor(total + 0.5). GELOS_ERR_RANGE when that
 * is less than n (dur then holds n ones, as hts_engine's). */
GELOS_API gelos_status gelos_gen_dur_total(const double *mean, const double *var, size_t n,
                                           double total, size_t *dur);

/* Stage 3: per stream voiced, n_seq, frame_mean, frame_ivar, frame_gv. */
GELOS_API gelos_status gelos_gen_frames(const gelos_gen_opts *o, gelos_gen *g, gelos_diag *d);

/* Stage 4: per stream par. GELOS_ERR_NUMERIC (d names the stream and
 * dimension) when the normal equations are singular. */
GELOS_API gelos_status gelos_gen_params(const gelos_gen_opts *o, gelos_gen *g, gelos_diag *d);

/* The GV iterations on one dimension q of a stream after its MLPG: par is
 * [T][dim], updated in place; frame_mean and frame_ivar as in stage 3;
 * gv[T] the frames GV applies to (n_gv of them, > 0); gv_mean the target
 * variance (already weighted), gv_prec the GV precision. Work space:
 * wuw[T][gelos_mlpg_band(w) + 1], wum[T], grad[T]. */
GELOS_API void gelos_gen_gv(const gelos_windows *w, const double *frame_mean,
                            const double *frame_ivar, size_t T, size_t dim, size_t q,
                            const unsigned char *gv, size_t n_gv, double gv_mean, double gv_prec,
                            double *par, double *wuw, double *wum, double *grad);

/* The four stages (o NULL: defaults). On failure g is left empty. */
GELOS_API gelos_status gelos_generate(const gelos_voice *v, const gelos_htk_lab *lab,
                                      const gelos_gen_opts *o, gelos_gen *g, gelos_diag *d);

/* Writers, as /usr/bin/hts_engine writes them. Durations (-od): per label
 * "start end label" in 100 ns units (frames times FRAME_PERIOD x 1e7 /
 * SAMPLING_FREQUENCY, truncated). Stream s (-om, -of, -ol): every frame's
 * statics as native float32, unvoiced MSD frames as GELOS_GEN_UNVOICED.
 * The path variants are atomic. */
GELOS_API gelos_status gelos_gen_write_durations(FILE *f, const gelos_voice *v,
                                                 const gelos_htk_lab *lab, const gelos_gen *g,
                                                 gelos_diag *d);
GELOS_API gelos_status gelos_gen_write_durations_path(const char *path, const gelos_voice *v,
                                                      const gelos_htk_lab *lab, const gelos_gen *g,
                                                      gelos_diag *d);
GELOS_API gelos_status gelos_gen_write_stream(FILE *f, const gelos_gen *g, size_t s, gelos_diag *d);
GELOS_API gelos_status gelos_gen_write_stream_path(const char *path, const gelos_gen *g, size_t s,
                                                   gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
