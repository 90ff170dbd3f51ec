/* The GMM alone on a matrix gelos segment --dump wrote (pc12.f64):
 * wall time of gelos_gmm_fit and, per restart, its iterations and final
 * lower bound. Usage: bench_gmm PC12.f64 [RESTARTS [THREADS [TOL]]] */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gelos_segment.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double *load(const char *path, size_t *rows, size_t *cols)
{
    unsigned char hdr[24];
    double *x;
    uint64_t r = 0, c = 0;
    int i;
    FILE *f = fopen(path, "rb");
    if (!f || fread(hdr, 1, 24, f) != 24 || memcmp(hdr, "GELOSMAT", 8)) {
        fprintf(stderr, "bench_gmm: %s: not a GELOSMAT matrix\n", path);
        exit(1);
    }
    for (i = 7; i >= 0; i--) {
        r = r << 8 | hdr[8 + i];
        c = c << 8 | hdr[16 + i];
    }
    x = malloc(r * c * sizeof *x);
    if (!x || fread(x, sizeof *x, r * c, f) != r * c) {
        fprintf(stderr, "bench_gmm: %s: short file\n", path);
        exit(1);
    }
    fclose(f);
    *rows = r;
    *cols = c;
    return x;
}

int main(int argc, char **argv)
{
    size_t n, dim;
    gelos_gmm_opts o;
    gelos_gmm g;
    gelos_diag d;
    double t0, t_all;
    unsigned i, total_iter = 0;
    double *X;
    if (argc < 2) {
        fprintf(stderr, "usage: bench_gmm PC12.f64 [RESTARTS [THREADS [TOL]]]\n");
        return 2;
    }
    X = load(argv[1], &n, &dim);
    gelos_gmm_opts_default(&o);
    if (argc > 2)
        o.n_init = (unsigned)atoi(argv[2]);
    if (argc > 3)
        o.threads = (unsigned)atoi(argv[3]);
    if (argc > 4)
        o.tol = atof(argv[4]);
    gelos_diag_init(&d);
    t0 = now_s();
    if (gelos_gmm_fit(X, n, dim, &o, &g, &d)) {
        fprintf(stderr, "bench_gmm: %s\n", d.message);
        return 1;
    }
    t_all = now_s() - t0;
    printf(
        "fit: %u restarts, %u threads: %.3f s, kept restart %u, lower bound %.12f, %u iterations\n",
        o.n_init, o.threads, t_all, g.best_init + 1, g.lower_bound, g.n_iter);
    gelos_gmm_free(&g);
    /* each restart alone, one thread */
    for (i = 0; i < o.n_init; i++) {
        gelos_gmm_opts one = o;
        one.n_init = 1;
        one.threads = 1;
        one.seed = o.seed + 0x9e37ULL * i; /* the seed restart i uses */
        t0 = now_s();
        if (gelos_gmm_fit(X, n, dim, &one, &g, &d))
            return 1;
        printf("restart %2u: %3u iterations, %.3f s, lower bound %.12f\n", i + 1, g.n_iter,
               now_s() - t0, g.lower_bound);
        total_iter += g.n_iter;
        gelos_gmm_free(&g);
    }
    printf("total %u iterations on %zu frames: %.2f ns per frame-iteration (parallel fit)\n",
           total_iter, n, 1e9 * t_all / ((double)total_iter * (double)n));
    free(X);
    return 0;
}
