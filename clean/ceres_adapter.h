/* gelos — clean: the C interface of the Ceres adapter (ceres_adapter.cc,
 * the only file that includes Ceres). Internal to clean/.
 *
 * One call solves one gap window: a block of frames x markers whose
 * samples are unknown (to solve), fixed (observed context) or absent. */
#ifndef GELOS_CERES_ADAPTER_H
#define GELOS_CERES_ADAPTER_H

#include <stddef.h>
#include <stdint.h>

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { CS_ABSENT = 0, CS_FIXED = 1, CS_UNKNOWN = 2 };

/* Distance between local markers a and b kept within [lo, hi] mm. */
typedef struct cs_pair {
    size_t a, b;
    double lo, hi;
    double weight; /* 1 / mm */
} cs_pair;

typedef struct cs_window {
    size_t n_frames;        /* T, context frames included */
    size_t n_markers;       /* local markers */
    double *x;              /* [T][n_markers][3]: start values in, solution out */
    const uint8_t *state;   /* [T][n_markers]: CS_ABSENT / CS_FIXED / CS_UNKNOWN */
    const double *target;   /* [T][n_markers][3]: model estimate for unknowns */
    const double *target_w; /* [T][n_markers]: 1 / standard deviation of the estimate */
    double huber;           /* robust loss scale for the model residual (normalised units) */
    double w_d2, w_d3;      /* 1 / scale of 2nd and 3rd differences (mm) */
    size_t n_pairs;
    const cs_pair *pairs;
    int max_iterations;
    /* out */
    int iterations;
    double initial_cost, final_cost;
} cs_window;

/* Solve in place. On failure returns a status and writes a message into
 * err (n bytes). Never prints; Ceres's logging is kept quiet. */
gelos_status cs_solve_window(cs_window *w, char *err, size_t n);

#ifdef __cplusplus
}
#endif
#endif
