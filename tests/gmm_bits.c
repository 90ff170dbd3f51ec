/* Prints every bit of GMM fits (weights, means, covariances, lower bound,
 * iterations, kept restart) as hexadecimal floats, for fits on the same
 * data with 1, 2, 3 and 8 threads, and says whether this CPU runs the AVX2
 * clone of the EM loop. gmm_bits_check.sh compares the lines across the
 * thread counts and between this program built as usual and built with
 * GELOS_NO_CLONES (segment/gmm.c compiled into it without the clone).
 * usage: gmm_bits */
#include <math.h>
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#include <stdio.h>
#include <stdlib.h>

#include "gelos_segment.h"
#include "testutil.h"

static uint64_t z = 0x9e3779b97f4a7c15ull;

static double unif(void)
{
    return tu_xorshift64_mid(&z);
}

static double nrand(void)
{
    return sqrt(-2 * log(unif())) * cos(2 * M_PI * unif());
}

/* n points of `dim` dimensions from three overlapping, correlated blobs
 * (the face PC1-PC2 of a corpus look like this: a tight neutral blob, a
 * wide laugh blob, a shaky one between) */
static double *blobs(size_t n, size_t dim)
{
    static const double mu[3][3] = {{0, 0, 0}, {6, 2, -1}, {1.5, 3, 2}};
    static const double sd[3] = {0.4, 2.0, 0.9};
    double *X = malloc(n * dim * sizeof *X);
    size_t i, j;
    if (!X)
        return NULL;
    for (i = 0; i < n; i++) {
        size_t c = (i * 7919u) % 10 < 5 ? 0 : (i * 7919u) % 10 < 8 ? 1 : 2;
        double a = nrand();
        for (j = 0; j < dim; j++)
            X[i * dim + j] = mu[c][j] + sd[c] * (0.6 * a + 0.8 * nrand());
    }
    return X;
}

static void print_gmm(const char *what, unsigned threads, const gelos_gmm *g)
{
    size_t i;
    printf("%s threads %u: iter %u init %u converged %d lb %a w", what, threads, g->n_iter,
           g->best_init, g->converged, g->lower_bound);
    for (i = 0; i < g->k; i++)
        printf(" %a", g->weights[i]);
    printf(" mu");
    for (i = 0; i < g->k * g->dim; i++)
        printf(" %a", g->means[i]);
    printf(" cov");
    for (i = 0; i < g->k * g->dim * g->dim; i++)
        printf(" %a", g->covs[i]);
    printf("\n");
}

int main(void)
{
    static const unsigned threads[] = {1, 2, 3, 8};
    static const struct {
        const char *name;
        size_t n, dim, k;
    } cases[] = {{"2d-k3", 50003, 2, 3}, {"2d-k4", 30001, 2, 4}, {"3d-k3", 20011, 3, 3}};
    size_t c, t;
    int rc = 0;
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    __builtin_cpu_init();
    printf("# cpu avx2 %d\n", __builtin_cpu_supports("avx2") ? 1 : 0);
#else
    printf("# cpu avx2 0\n");
#endif
    for (c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        double *X = blobs(cases[c].n, cases[c].dim);
        if (!X)
            return 1;
        for (t = 0; t < sizeof threads / sizeof threads[0]; t++) {
            gelos_gmm_opts o;
            gelos_gmm g;
            gelos_diag d;
            gelos_diag_init(&d);
            gelos_gmm_opts_default(&o);
            o.k = cases[c].k;
            o.n_init = 8;
            o.threads = threads[t];
            o.seed = 7;
            if (gelos_gmm_fit(X, cases[c].n, cases[c].dim, &o, &g, &d) != GELOS_OK) {
                printf("FAIL %s threads %u: %s\n", cases[c].name, threads[t], d.message);
                rc = 1;
                continue;
            }
            print_gmm(cases[c].name, threads[t], &g);
            gelos_gmm_free(&g);
        }
        free(X);
    }
    return rc;
}
