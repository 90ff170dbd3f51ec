/* gelos — clean: internal interfaces shared by the files of clean/.
 * Not installed. */
#ifndef GELOS_CLEAN_INTERNAL_H
#define GELOS_CLEAN_INTERNAL_H

#include "gelos_clean.h"
#include "gelos_linalg.h"
#include "gelos_provenance.h"

#define CL_MAX_NEIGHBOURS 8

/* The face model (gelos_face_model). Model order: the modelled markers,
 * in take order; dimension D = 3 * n_mod. */
struct gelos_face_model {
    size_t n_markers; /* markers of the takes it was learned from */
    size_t n_mod;     /* markers modelled */
    size_t *mod;      /* [n_mod] take index of each modelled marker */
    long *slot;       /* [n_markers] position in model order, -1 if not modelled */
    size_t dim;       /* 3 * n_mod */
    size_t rank;      /* k */
    double *mean;     /* [dim] */
    double *w;        /* [dim][k] unit eigenvectors, row-major */
    double *lam;      /* [k] latent variances (eigenvalue - sigma2) */
    double sigma2;    /* isotropic residual variance, mm^2 */
    size_t n_frames;  /* complete frames learned from */
    /* quasi-rigid neighbours, per modelled slot */
    size_t n_nb;
    size_t *nb;            /* [n_mod][n_nb] slots */
    double *nb_lo, *nb_hi; /* [n_mod][n_nb] mm */
    /* smoothness scales (RMS of the 2nd / 3rd differences of observed runs) */
    double d2_rms, d3_rms;
    /* length scale of local trust: 0.35 x the median inter-marker distance */
    double local_h;
    /* donor frames */
    size_t n_pool;
    float *pool; /* [n_pool][dim] */
};

/* Posterior of the latent z given the samples of `x` (model order, [dim])
 * with vis[slot] != 0: z = (W_V'W_V + s2 L^-1)^-1 W_V'(x_V - mu_V).
 * Writes the reconstruction rec[dim] = mu + W z; when var is not NULL,
 * var[slot] = mean posterior variance of that marker's coordinates
 * (s2 included). `work` holds k*k + 2k doubles, k*k + 5k with var.
 * Returns 0, or -1 when the system is singular (no visible sample). */
int cl_model_posterior(const gelos_face_model *m, const double *x, const uint8_t *vis, double *rec,
                       double *var, double *work);
/* The same with per-slot weights wv (NULL: all 1) on the visible samples:
 * a weight w divides that sample's noise variance by w, so markers near the
 * gap are trusted more than distant ones (as the distance weighting of
 * Gloersen & Federolf 2016 does for its regression). */
int cl_model_posterior_w(const gelos_face_model *m, const double *x, const uint8_t *vis,
                         const double *wv, double *rec, double *var, double *work);
/* cl_model_posterior_w without the variances, the factor of A left in
 * work[0..k*k) (k*k + 2k doubles). With reuse != 0 the factor is taken
 * from work as the call before left it, which must have succeeded with the
 * same vis and wv (A depends on nothing else): the frames of one gap share
 * it. The same bits as without. */
int cl_model_posterior_r(const gelos_face_model *m, const double *x, const uint8_t *vis,
                         const double *wv, int reuse, double *rec, double *work);
/* After a successful cl_model_posterior_r: the variance var[s] of
 * cl_model_posterior_w for slot s alone (work holds k*k + 5k doubles). */
double cl_model_slot_var(const gelos_face_model *m, size_t s, double *work);
/* Weights of the visible slots for the slots with miss[s] != 0: exp(-d^2 /
 * (2 local_h^2)), d the distance in the mean face to the nearest missing
 * slot, at least `floor`. */
void cl_model_weights(const gelos_face_model *m, const uint8_t *miss, double floor, double *wv);

/* Sum over visible coordinates of (x - rec)^2 / sigma2 plus the latent
 * prior z'L^-1 z: the frame's cost under the model (swap detection). */
double cl_model_cost(const gelos_face_model *m, const double *x, const uint8_t *vis, double *rec,
                     double *work);

/* Donor search cache (FLANN indexes keyed by the set of search markers);
 * one per thread. */
typedef struct cl_donor_cache cl_donor_cache;
gelos_status cl_donor_cache_new(cl_donor_cache **out);
void cl_donor_cache_free(cl_donor_cache *c);

/* For each of the n_q query rows (q: [n_q][3 * n_search] floats holding the
 * search slots' coordinates), the k nearest pool frames of model `m` in the
 * space of slots `search` (n_search of them): idx [n_q][k], dist2 [n_q][k].
 * The index is built once per distinct search set and kept in `c`. */
gelos_status cl_donor_knn(cl_donor_cache *c, const gelos_face_model *m, const size_t *search,
                          size_t n_search, const float *q, size_t n_q, size_t k, int *idx,
                          float *dist2, gelos_diag *d);

/* gelos_face_model_learn with only the markers with use[m] != 0 (NULL: all)
 * candidates for the model. */
gelos_status cl_model_learn_use(const gelos_take *const *takes, size_t n_takes,
                                const gelos_clean_opts *o, const uint8_t *use,
                                gelos_face_model **out, gelos_diag *d);

/* Fill with a model and a cache; gelos_fill_take wraps it. */
gelos_status cl_fill(gelos_take *t, const gelos_clean_opts *o, gelos_fill_method method,
                     const gelos_face_model *model, cl_donor_cache *cache, gelos_fill_stats *stats,
                     gelos_diag *d);

/* Cubic spline through (xs[i], ys[i]), i < n, xs increasing, with
 * scipy.interpolate.CubicSpline's default ("not-a-knot") end conditions:
 * n = 2 a line, n = 3 the parabola. Evaluated at the nq points xq into yq.
 * `work` is unused (may be NULL). Returns 0, -1 when n < 2 or n > 64. */
int cl_spline_eval(const double *xs, const double *ys, size_t n, const double *xq, size_t nq,
                   double *yq, double *work);

gelos_status cl_artefact_push(gelos_artefact_list *l, size_t m1, size_t m2, size_t first,
                              size_t len, double mag);

static inline size_t cl_idx(const gelos_take *t, size_t f, size_t m)
{
    return f * t->n_markers + m;
}

/* Start clean's record of its inputs (gelos_provenance.h) with the text of
 * its options. */
gelos_status cl_prov_begin(const char *corpus_dir, const gelos_clean_opts *o, gelos_prov **p,
                           gelos_diag *d);

#endif
