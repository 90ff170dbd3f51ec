/* gelos — head pose from head markers, and canonical takes in the head
 * frame (see gelos_take.h for the frames and rotation conventions). */
#ifndef GELOS_HEADPOSE_H
#define GELOS_HEADPOSE_H

#include "gelos_markerset.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GELOS_HEADPOSE_MAX_MARKERS 32
/* Within this distance of where the fit puts it (mm) a head marker is
 * never an outlier. */
#define GELOS_HEADPOSE_TOL_MM 3.0

/* Least-squares rigid transform with dst_i ≈ R src_i + t over the points
 * with use[i] != 0 (use may be NULL: all). src and dst are [n][3]; r is
 * row-major 3x3; *rms (may be NULL) the RMS residual in input units.
 * GELOS_ERR_NUMERIC with fewer than 3 usable or collinear points. */
GELOS_API gelos_status gelos_rigid_fit(const double *src, const double *dst, const uint8_t *use,
                                       size_t n, double r[9], double t[3], double *rms);

/* The same, robust to one bad point in a single frame: when, with 4 or
 * more points, the worst residual of the fit of all of them exceeds tol_mm,
 * every fit leaving one point out is tried, and the tightest one whose
 * residuals are all within tol_mm while it predicts the point left out
 * beyond tol_mm is kept; *dropped is the point left out, or -1. A fit of
 * all the points within tol_mm is kept as it is. For the frames of a take
 * use gelos_headpose_fit_take, which measures the markers' own
 * non-rigidity and holds a choice over a run of frames.
 * n <= GELOS_HEADPOSE_MAX_MARKERS. */
GELOS_API gelos_status gelos_rigid_fit_robust(const double *src, const double *dst,
                                              const uint8_t *valid, size_t n, double tol_mm,
                                              double r[9], double t[3], double *rms, long *dropped);

/* When head markers are left out of a take's fit. Skin- or headband-mounted
 * markers are never perfectly rigid, so a frame's fit of all of them is bad
 * only when a residual exceeds max(floor_mm, scale_k x the set's median
 * residual over the take); one marker (or, with 5 or more, two) is then
 * left out when that brings every other marker within the same bound and
 * the others put it beyond `decisive` times the bound: it is off by far
 * more than the set's own wobble. */
typedef struct gelos_headpose_opts {
    double floor_mm;    /* default GELOS_HEADPOSE_TOL_MM */
    double scale_k;     /* default 4 */
    double decisive;    /* default 3 */
    size_t hold_frames; /* a run of exclusion ends once the markers have fit again
                           for this many frames; shorter good stretches inside it
                           keep the exclusion (default 10) */
} gelos_headpose_opts;

GELOS_API void gelos_headpose_opts_default(gelos_headpose_opts *o);

/* Frames [first, first + length) fitted without the head markers of
 * `markers` (bit j: marker j). */
typedef struct gelos_headpose_run {
    size_t first, length;
    uint32_t markers;
} gelos_headpose_run;

typedef struct gelos_headpose_stats {
    size_t n_solved;           /* frames whose pose was solved from head markers */
    size_t n_lost;             /* frames without a pose (their face samples are missing) */
    size_t n_dropped_marker;   /* frames where head markers were left out */
    double rms_sum, rms_max;   /* fit residuals, mm */
    double residual_median_mm; /* the set's own non-rigidity: median marker residual
                                  of the fit of all markers over the take */
    double threshold_mm;       /* a residual beyond this makes a frame's fit bad */
    size_t n_left_out[GELOS_HEADPOSE_MAX_MARKERS]; /* frames each marker was left out */
    size_t n_runs;
    gelos_headpose_run *runs; /* owned: gelos_headpose_stats_free */
} gelos_headpose_stats;

/* Frees the runs and empties *s; s may be NULL. */
GELOS_API void gelos_headpose_stats_free(gelos_headpose_stats *s);

/* Head pose in every frame of a take from n head markers: `ref` [n][3]
 * their head-frame positions, `obs` [n_frames][n][3] their lab positions,
 * `valid` [n_frames][n] which are seen. First the plain fit of all the seen
 * markers in every frame; the median of its marker residuals over the take
 * says how rigid the set is; frames whose fit is bad by the rule of
 * gelos_headpose_opts get markers left out, and a choice holds over a run
 * of frames (another starts only when another choice is decisive, a run ends
 * only after opts.hold_frames good frames), so the pose does not jump
 * between subsets from one frame to the next.
 * Out, per frame: r [n_frames][9] (row-major), t [n_frames][3], rms
 * [n_frames] (may be NULL), have [n_frames] (0: fewer than 3 usable
 * markers, no pose), left_out [n_frames] (may be NULL; bit j: marker j).
 * `o` NULL means the defaults; `stats` (may be NULL) is overwritten, owns
 * its runs, and is left empty on error. GELOS_ERR_RANGE when
 * n > GELOS_HEADPOSE_MAX_MARKERS, GELOS_ERR_NOMEM. */
GELOS_API gelos_status gelos_headpose_fit_take(const double *ref, size_t n, const double *obs,
                                               const uint8_t *valid, size_t n_frames,
                                               const gelos_headpose_opts *o, double *r, double *t,
                                               double *rms, uint8_t *have, uint32_t *left_out,
                                               gelos_headpose_stats *stats);

/* The canonical take of a raw capture: the set's face markers in its order,
 * in the head frame, with the head pose per frame — from the file's rigid
 * body when it has one (its local axes are the head frame: a Motive rigid
 * body created on a subject facing +Z, Y up), else solved from the head
 * markers. Their head-frame positions come from the marker set, or are set
 * at the first frame that shows them all: origin at their centroid, Y the
 * lab's vertical (the take's "lab_up" metadata, e.g. "+Z", else the axis the
 * head is furthest along), Z forward towards the face markers, X = Y x Z.
 * The head pose is then given in the capture's lab turned to match that
 * frame (Y up, the subject facing +Z at that first frame), so a Z-up Vicon
 * or ARENA lab and a Y-up Motive lab give comparable Euler angles, and a
 * head held as at the start has angles near zero. Frames without a
 * pose keep their face samples missing. The head markers are fitted by
 * gelos_headpose_fit_take with its defaults. `out` is overwritten; `stats` may
 * be NULL, else it is overwritten and owns its runs (gelos_headpose_stats_free;
 * left empty on error). Errors list the markers that could not be found. */
GELOS_API gelos_status gelos_ingest_canonical(const gelos_markerset *ms, const gelos_take *raw,
                                              gelos_take *out, gelos_headpose_stats *stats,
                                              gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
