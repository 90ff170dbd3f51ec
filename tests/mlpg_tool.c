/* MLPG on matrices given as files, for tests/mlpg_check.py: reads
 * MEAN and IVAR (T x n_win*dim little-endian doubles, no header) and writes
 * the trajectory (T x dim doubles) to OUT, with gelos's default windows.
 * Usage: mlpg_tool T DIM MEAN IVAR OUT */
#include <stdio.h>
#include <stdlib.h>

#include "gelos_hmm.h"

static double *load(const char *path, size_t n)
{
    FILE *f = fopen(path, "rb");
    double *x = malloc(n * sizeof *x);
    if (!f || !x || fread(x, sizeof *x, n, f) != n) {
        fprintf(stderr, "mlpg_tool: cannot read %zu doubles from %s\n", n, path);
        exit(1);
    }
    fclose(f);
    return x;
}

int main(int argc, char **argv)
{
    gelos_windows w;
    gelos_diag d;
    size_t T, dim;
    double *mean, *ivar, *out;
    FILE *f;
    if (argc != 6) {
        fprintf(stderr, "usage: mlpg_tool T DIM MEAN IVAR OUT\n");
        return 2;
    }
    T = (size_t)strtoul(argv[1], NULL, 10);
    dim = (size_t)strtoul(argv[2], NULL, 10);
    gelos_windows_default(&w);
    gelos_diag_init(&d);
    mean = load(argv[3], T * 3 * dim);
    ivar = load(argv[4], T * 3 * dim);
    out = malloc(T * dim * sizeof *out);
    if (!out || gelos_mlpg(&w, mean, ivar, T, dim, out, &d)) {
        fprintf(stderr, "mlpg_tool: %s\n", d.message);
        return 1;
    }
    f = fopen(argv[5], "wb");
    if (!f || fwrite(out, sizeof *out, T * dim, f) != T * dim || fclose(f)) {
        fprintf(stderr, "mlpg_tool: cannot write %s\n", argv[5]);
        return 1;
    }
    free(mean);
    free(ivar);
    free(out);
    return 0;
}
