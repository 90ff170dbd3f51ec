/* Covariance in a fixed order and the symmetric eigen-decomposition
 * (gelos_linalg.h): the two halves of a PCA, shared by corpus/'s PCA and
 * clean/'s marker model.
 *
 * The result is the same bytes on any number of cores: a threaded BLAS sums
 * in an order that depends on its thread count (OpenBLAS's dsyrk and the
 * dsymv inside dsyevr's reduction; pca_face.txt differed in 98 % of its
 * numbers, up to 1.1e-8 relative, between one core and two), so the
 * covariance is summed here in a fixed order, and the eigen solve runs with
 * the BLAS held to one thread. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <lapacke.h>
#include <stdint.h>

#include "gelos_linalg.h"

void gelos_la_cov_add(double *cov, const double *Y, size_t nb, size_t dim)
{
    size_t r = 0, i, j;
    for (; r + 4 <= nb; r += 4) {
        const double *y0 = Y + r * dim, *y1 = y0 + dim, *y2 = y1 + dim, *y3 = y2 + dim;
        for (i = 0; i < dim; i++) {
            double a0 = y0[i], a1 = y1[i], a2 = y2[i], a3 = y3[i];
            double *c = cov + i * dim;
            for (j = i; j < dim; j++)
                c[j] += (a0 * y0[j] + a1 * y1[j]) + (a2 * y2[j] + a3 * y3[j]);
        }
    }
    for (; r < nb; r++) {
        const double *y = Y + r * dim;
        for (i = 0; i < dim; i++) {
            double a = y[i];
            double *c = cov + i * dim;
            for (j = i; j < dim; j++)
                c[j] += a * y[j];
        }
    }
}

void gelos_la_cov_finish(double *cov, size_t dim, size_t n)
{
    size_t i, j;
    for (i = 0; i < dim; i++)
        for (j = i; j < dim; j++)
            cov[i * dim + j] /= (double)(n - 1);
}

/* OpenBLAS's thread count, reached by name so that another BLAS (which
 * has no such call, and no threads to hold) links as well. */
typedef void (*set_threads_fn)(int);
typedef int (*get_threads_fn)(void);

/* Hold the BLAS to one thread; returns the count to give back (0: none). */
static int blas_one_thread(void)
{
    set_threads_fn set = (set_threads_fn)(uintptr_t)dlsym(RTLD_DEFAULT, "openblas_set_num_threads");
    get_threads_fn get = (get_threads_fn)(uintptr_t)dlsym(RTLD_DEFAULT, "openblas_get_num_threads");
    int was;
    if (!set || !get)
        return 0;
    was = get();
    if (was > 1)
        set(1);
    return was > 1 ? was : 0;
}

static void blas_threads_back(int was)
{
    set_threads_fn set = (set_threads_fn)(uintptr_t)dlsym(RTLD_DEFAULT, "openblas_set_num_threads");
    if (was > 0 && set)
        set(was);
}

gelos_status gelos_la_sym_eig(double *cov, size_t dim, double *w, double *z, int *info)
{
    lapack_int *isuppz, found = 0, rc;
    int threads;
    if (info)
        *info = 0;
    isuppz = gelos_mallocarray(2 * (dim ? dim : 1), sizeof *isuppz);
    if (!isuppz)
        return GELOS_ERR_NOMEM;
    threads = blas_one_thread();
    rc = LAPACKE_dsyevr(LAPACK_ROW_MAJOR, 'V', 'A', 'U', (lapack_int)dim, cov, (lapack_int)dim, 0.0,
                        0.0, 0, 0, 0.0, &found, w, z, (lapack_int)dim, isuppz);
    blas_threads_back(threads);
    gelos_free(isuppz);
    if (info)
        *info = (int)rc;
    if (rc == LAPACK_WORK_MEMORY_ERROR || rc == LAPACK_TRANSPOSE_MEMORY_ERROR)
        return GELOS_ERR_NOMEM;
    return rc != 0 || (size_t)found != dim ? GELOS_ERR_DEPENDENCY : GELOS_OK;
}
