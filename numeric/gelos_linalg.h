/* gelos — numeric: the small dense linear algebra the stages share.
 *
 * Each call is one equation on row-major arrays the caller owns, so a
 * stage's numerics read as a short driver over them (STYLE habit 11) and
 * each is checked once, against numpy (tests/linalg_check.py):
 *   gelos_la_solve       A x = b, Gaussian elimination, partial pivoting
 *   gelos_la_lu          the same elimination kept, for many b of one A
 *   gelos_la_lu_solve    ... applied to one b (gelos_la_solve's bits)
 *   gelos_la_lu_solve_m  ... to m of them
 *   gelos_la_cholesky    S = L L' (lower), Cholesky-Banachiewicz
 *   gelos_la_forward     L y = b            (forward substitution)
 *   gelos_la_backward_t  L' x = y           (back substitution on L')
 *   gelos_la_chol_solve  L L' x = b         (the two above)
 *   gelos_la_chol_solve3 the same for three b at once (the same bits)
 *   gelos_la_cov_add     C += Y' Y          (upper triangle, fixed order)
 *   gelos_la_cov_finish  C /= n - 1         (upper triangle)
 *   gelos_la_sym_eig     C = Z diag(w) Z'   (LAPACK dsyevr, one BLAS thread)
 * None allocates except gelos_la_sym_eig (LAPACK's workspace and the
 * isuppz array, through gelos_malloc), none prints. */
#ifndef GELOS_LINALG_H
#define GELOS_LINALG_H

#include <stddef.h>

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Solve the n x n system a x = b by Gaussian elimination with partial
 * pivoting (rows swapped to the largest magnitude in the column). a[n*n]
 * is destroyed (its upper triangle holds U), b[n] is overwritten by x.
 * GELOS_ERR_NUMERIC, with a and b in an unspecified state, when a pivot's
 * magnitude is below `tiny` (the matrix is singular at that tolerance). */
GELOS_API gelos_status gelos_la_solve(double *a, double *b, size_t n, double tiny);

/* gelos_la_solve in two halves, for many right-hand sides of one matrix.
 * gelos_la_lu runs the same elimination on a[n*n] in place (U in its upper
 * triangle, each row's multipliers below the diagonal, moved with the row
 * when rows are swapped) and records the pivot row of each column in
 * piv[n]; GELOS_ERR_NUMERIC (a and piv then unspecified) where
 * gelos_la_solve reports it. gelos_la_lu_solve then overwrites b[n] with
 * x, the same bits gelos_la_solve gives for the same a and b: each element
 * of b sees the same operations in the same order. */
GELOS_API gelos_status gelos_la_lu(double *a, size_t n, double tiny, size_t *piv);
GELOS_API void gelos_la_lu_solve(const double *lu, const size_t *piv, size_t n, double *b);
/* gelos_la_lu_solve on each of the m right-hand sides b[m][n]. */
GELOS_API void gelos_la_lu_solve_m(const double *lu, const size_t *piv, size_t n, double *b,
                                   size_t m);

/* Lower Cholesky factor L of the symmetric positive-definite n x n matrix
 * S: only S's lower triangle (diagonal included) is read; L's upper
 * triangle is set to 0. L may be S (factored in place). GELOS_ERR_NUMERIC
 * when a pivot is not > 0 (S not positive definite, or NaN); L is then
 * partly written. */
GELOS_API gelos_status gelos_la_cholesky(const double *S, size_t n, double *L);

/* b[n] := L^-1 b for the lower-triangular L[n*n] (its upper part unread). */
GELOS_API void gelos_la_forward(const double *L, size_t n, double *b);

/* b[n] := L'^-1 b for the lower-triangular L[n*n]. */
GELOS_API void gelos_la_backward_t(const double *L, size_t n, double *b);

/* b[n] := (L L')^-1 b: forward then back substitution with the factor of
 * gelos_la_cholesky. */
GELOS_API void gelos_la_chol_solve(const double *L, size_t n, double *b);

/* gelos_la_chol_solve on b[0..n), b[n..2n) and b[2n..3n) at once, each
 * with the same operations in the same order, so the same bits; the three
 * independent chains keep the core busy where one waits on each step. */
GELOS_API void gelos_la_chol_solve3(const double *L, size_t n, double *b);

/* cov[dim*dim] (upper triangle, j >= i) += Y' Y for the nb x dim rows Y:
 * each element summed over the rows in their order, four rows at a time,
 * so the sum is the same bytes on any machine and any number of cores
 * (a threaded BLAS's dsyrk is not). The lower triangle is not touched. */
GELOS_API void gelos_la_cov_add(double *cov, const double *Y, size_t nb, size_t dim);

/* cov's upper triangle divided by n - 1 (n > 1 rows were added): the
 * unbiased covariance of centred rows. */
GELOS_API void gelos_la_cov_finish(double *cov, size_t dim, size_t n);

/* Every eigenpair of the symmetric dim x dim matrix cov (its upper
 * triangle read; the matrix is destroyed) by LAPACK's dsyevr (MRRR):
 * w[dim] ascending, z[dim*dim] row-major with eigenvector k in column k.
 * The BLAS is held to one thread for the call (OpenBLAS's dsymv in the
 * reduction sums in an order that depends on its thread count), so the
 * result does not depend on the machine's cores. GELOS_ERR_NOMEM, or
 * GELOS_ERR_DEPENDENCY when LAPACK fails or finds fewer than dim
 * eigenvalues (*info, when not NULL, gets LAPACK's info). */
GELOS_API gelos_status gelos_la_sym_eig(double *cov, size_t dim, double *w, double *z, int *info);

/* The k-th smallest of v[n] (k < n; no NaN), v reordered: the value
 * sorting would put at v[k], found without sorting. */
GELOS_API double gelos_la_kth_smallest(double *v, size_t n, size_t k);

#ifdef __cplusplus
}
#endif

#endif
