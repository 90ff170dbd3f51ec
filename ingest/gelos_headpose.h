/* gelos — head pose from head markers, and canonical takes in the head
 * frame (see gelos_take.h for the frames and rotation conventions). */
#ifndef GELOS_HEADPOSE_H
#define GELOS_HEADPOSE_H

#include "gelos_markerset.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GELOS_HEADPOSE_MAX_MARKERS 32
/* A head marker further than this from where the fit puts it (mm) is an
 * outlier to leave out when the others agree. */
#define GELOS_HEADPOSE_TOL_MM 3.0

/* Least-squares rigid transform with dst_i ≈ R src_i + t over the points
 * with use[i] != 0 (use may be NULL: all). src and dst are [n][3]; r is
 * row-major 3x3; *rms (may be NULL) the RMS residual in input units.
 * GELOS_ERR_NUMERIC with fewer than 3 usable or collinear points. */
GELOS_API gelos_status gelos_rigid_fit(const double *src, const double *dst, const uint8_t *use,
                                       size_t n, double r[9], double t[3], double *rms);

/* The same, robust to one bad point: when, with 4 or more points, the worst
 * residual exceeds tol_mm, every fit leaving one point out is tried and the
 * best one whose residuals are all within tol_mm kept; *dropped is the point
 * left out, or -1. n <= GELOS_HEADPOSE_MAX_MARKERS. */
GELOS_API gelos_status gelos_rigid_fit_robust(const double *src, const double *dst,
                                              const uint8_t *valid, size_t n, double tol_mm,
                                              double r[9], double t[3], double *rms,
                                              long *dropped);

typedef struct gelos_headpose_stats {
    size_t n_solved;        /* frames whose pose was solved from head markers */
    size_t n_lost;          /* frames without a pose (their face samples are missing) */
    size_t n_dropped_marker;/* frames where one head marker was left out */
    double rms_sum, rms_max;/* fit residuals, mm */
} gelos_headpose_stats;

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
 * pose keep their face samples missing. `out` is overwritten; `stats` may
 * be NULL. Errors list the markers that could not be found. */
GELOS_API gelos_status gelos_ingest_canonical(const gelos_markerset *ms, const gelos_take *raw,
                                              gelos_take *out, gelos_headpose_stats *stats,
                                              gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
