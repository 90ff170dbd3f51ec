/* gelos — PCA model files (reader and writer). Format: io/pca_model.c.
 *
 * A PCA model is what `gelos segment` fits on the face (3 values per face
 * marker) or the head (3 translations + 3 rotations) and what every later
 * stage and generation use to go between data and principal components:
 *
 *   pc = components * ((x * scale) - mean)        analysis
 *   x  = (mean + components^T * pc) / scale       synthesis
 *
 * `scale` is applied to the raw values first (the head's rotations are
 * scaled so their range matches the translations'; 1 everywhere else), so
 * the model is self-contained. A gelos_pca_model is a plain struct the
 * caller owns; release it with gelos_pca_model_free.
 */
#ifndef GELOS_PCA_H
#define GELOS_PCA_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gelos_pca_model {
    char *kind;            /* "face", "head" or another word; owned */
    size_t dim;            /* input dimensions */
    size_t n_comp;         /* components stored, 1..dim */
    size_t n_frames;       /* frames the model was fitted on */
    double total_variance; /* sum of the variances of all dim components */
    char **names;          /* [dim] dimension names ("ForeheadL.x", "head.yaw"); owned */
    double *scale;         /* [dim] applied to raw values before the mean */
    double *mean;          /* [dim] mean of the scaled values */
    double *variance;      /* [n_comp] component variances (ddof 1), descending */
    double *components;    /* [n_comp][dim] unit-norm rows */
} gelos_pca_model;

/* Allocate a model of `dim` dimensions and `n_comp` components: names
 * "d1".."dN", scale 1, everything else 0. `m` is overwritten. */
GELOS_API gelos_status gelos_pca_model_alloc(gelos_pca_model *m, const char *kind, size_t dim,
                                             size_t n_comp);
/* Release and zero. NULL is accepted. */
GELOS_API void gelos_pca_model_free(gelos_pca_model *m);

/* Project one raw vector x[dim] onto the first k components (k <= n_comp):
 * pc[k]. */
GELOS_API void gelos_pca_model_project(const gelos_pca_model *m, const double *x, size_t k,
                                       double *pc);
/* Raw vector x[dim] from the first k component values pc[k]. */
GELOS_API void gelos_pca_model_reconstruct(const gelos_pca_model *m, const double *pc, size_t k,
                                           double *x);

/* Check the invariants: dim, n_comp in range, finite values, positive
 * scales, unit rows, variances descending and non-negative. */
GELOS_API gelos_status gelos_pca_model_validate(const gelos_pca_model *m, gelos_diag *d);

/* The three doors. Errors give line:column and what was expected. `m` is
 * overwritten; on failure it is left empty. */
GELOS_API gelos_status gelos_pca_model_read_src(gelos_src *s, gelos_pca_model *m, gelos_diag *d);
GELOS_API gelos_status gelos_pca_model_read_path(const char *path, gelos_pca_model *m,
                                                 gelos_diag *d);
GELOS_API gelos_status gelos_pca_model_read_file(FILE *f, const char *name, gelos_pca_model *m,
                                                 gelos_diag *d);
GELOS_API gelos_status gelos_pca_model_read_mem(const void *data, size_t n, const char *name,
                                                gelos_pca_model *m, gelos_diag *d);

/* Write the model (values with 17 significant digits, so it reads back
 * bit for bit). The path variant writes atomically. */
GELOS_API gelos_status gelos_pca_model_write_file(FILE *f, const gelos_pca_model *m, gelos_diag *d);
GELOS_API gelos_status gelos_pca_model_write_path(const char *path, const gelos_pca_model *m,
                                                  gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
