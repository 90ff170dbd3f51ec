/* One label's HSMM forward-backward on a problem given as a file, for
 * tests/hsmm_check.py. IN holds little-endian doubles: S, L, then
 * e[S][L], dur_mean[S], dur_var[S], dmax[S]; OUT receives the
 * log-likelihood, gamma[S][L] and dpost[S][L] (durations 1..L).
 * Usage: hsmm_tool IN OUT */
#include <stdio.h>
#include <stdlib.h>

#include "gelos_hsmm.h"

int main(int argc, char **argv)
{
    FILE *f;
    double hdr[2], *in, *gamma, *dpost, ll;
    size_t S, L, n, dmax[64];
    gelos_status st;

    if (argc != 3) {
        fprintf(stderr, "usage: hsmm_tool IN OUT\n");
        return 2;
    }
    f = fopen(argv[1], "rb");
    if (!f || fread(hdr, sizeof hdr[0], 2, f) != 2) {
        fprintf(stderr, "hsmm_tool: cannot read %s\n", argv[1]);
        return 1;
    }
    S = (size_t)hdr[0];
    L = (size_t)hdr[1];
    if (S == 0 || S > 64 || L == 0 || L > 4096) {
        fprintf(stderr, "hsmm_tool: bad sizes S=%zu L=%zu\n", S, L);
        return 1;
    }
    n = S * L + 3 * S;
    in = malloc(n * sizeof *in);
    gamma = malloc(S * L * sizeof *gamma);
    dpost = malloc(S * L * sizeof *dpost);
    if (!in || !gamma || !dpost || fread(in, sizeof *in, n, f) != n) {
        fprintf(stderr, "hsmm_tool: cannot read the problem\n");
        return 1;
    }
    fclose(f);
    for (size_t s = 0; s < S; s++)
        dmax[s] = (size_t)in[S * L + 2 * S + s];
    st = gelos_hsmm_segment_fb(in, S, L, in + S * L, in + S * L + S, dmax, gamma, dpost, L, &ll);
    if (st != GELOS_OK) {
        fprintf(stderr, "hsmm_tool: %s\n", gelos_status_str(st));
        return 1;
    }
    f = fopen(argv[2], "wb");
    if (!f || fwrite(&ll, sizeof ll, 1, f) != 1 ||
        fwrite(gamma, sizeof *gamma, S * L, f) != S * L ||
        fwrite(dpost, sizeof *dpost, S * L, f) != S * L || fclose(f)) {
        fprintf(stderr, "hsmm_tool: cannot write %s\n", argv[2]);
        return 1;
    }
    free(in);
    free(gamma);
    free(dpost);
    return 0;
}
