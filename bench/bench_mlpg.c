/* MLPG: gelos_mlpg on a long random stream of per-frame Gaussians (a
 * random walk of means, log-normal variances, the default windows), timed
 * over the best of 5 runs; the same stream is written as SPTK mlpg input
 * (float, means then variances per frame) and gelos's result as float, so
 * bench_mlpg.sh can time SPTK and compare.
 * Usage: bench_mlpg FRAMES DIM OUT_DIR */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "gelos_hmm.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static uint64_t rng = 0x853c49e6748fea9bULL;
static double uniform(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return ((double)(rng >> 11) + 0.5) * 0x1.0p-53;
}
static double gauss(void)
{
    return sqrt(-2 * log(uniform())) * cos(6.283185307179586 * uniform());
}

int main(int argc, char **argv)
{
    size_t T, dim, t, k, nw = 3;
    double *mean, *var, *ivar, *out, best = INFINITY, walk[64] = {0};
    gelos_windows w;
    gelos_diag d;
    char path[1024];
    FILE *f;
    int run;
    if (argc != 4) {
        fprintf(stderr, "usage: bench_mlpg FRAMES DIM OUT_DIR\n");
        return 2;
    }
    T = (size_t)strtoul(argv[1], NULL, 10);
    dim = (size_t)strtoul(argv[2], NULL, 10);
    if (T == 0 || dim == 0 || dim * nw > 64)
        return 2;
    mean = malloc(T * nw * dim * sizeof *mean);
    var = malloc(T * nw * dim * sizeof *var);
    ivar = malloc(T * nw * dim * sizeof *ivar);
    out = malloc(T * dim * sizeof *out);
    if (!mean || !var || !ivar || !out)
        return 1;
    for (t = 0; t < T; t++)
        for (k = 0; k < nw * dim; k++) {
            walk[k] += 0.2 * gauss();
            /* what SPTK reads is float: use the float values on both sides */
            mean[t * nw * dim + k] = (float)walk[k];
            var[t * nw * dim + k] = (float)exp(0.5 * gauss());
            ivar[t * nw * dim + k] = 1.0 / var[t * nw * dim + k];
        }
    gelos_windows_default(&w);
    gelos_diag_init(&d);
    for (run = 0; run < 5; run++) {
        double t0 = now_s();
        if (gelos_mlpg(&w, mean, ivar, T, dim, out, &d)) {
            fprintf(stderr, "bench_mlpg: %s\n", d.message);
            return 1;
        }
        if (now_s() - t0 < best)
            best = now_s() - t0;
    }
    snprintf(path, sizeof path, "%s/sptk_in.f32", argv[3]);
    if (!(f = fopen(path, "wb")))
        return 1;
    for (t = 0; t < T; t++) {
        for (k = 0; k < nw * dim; k++) {
            float x = (float)mean[t * nw * dim + k];
            fwrite(&x, sizeof x, 1, f);
        }
        for (k = 0; k < nw * dim; k++) {
            float x = (float)var[t * nw * dim + k];
            fwrite(&x, sizeof x, 1, f);
        }
    }
    fclose(f);
    snprintf(path, sizeof path, "%s/gelos_out.f32", argv[3]);
    if (!(f = fopen(path, "wb")))
        return 1;
    for (t = 0; t < T * dim; t++) {
        float x = (float)out[t];
        fwrite(&x, sizeof x, 1, f);
    }
    fclose(f);
    printf("gelos_mlpg: %zu frames x %zu dims: %.4f s (best of 5)\n", T, dim, best);
    free(mean);
    free(var);
    free(ivar);
    free(out);
    return 0;
}
