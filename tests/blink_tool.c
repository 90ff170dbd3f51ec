/* Blinks of C3D takes, for tests/blink_check.py:
 *   blink_tool detect TAKE.c3d...   one "name,start,frames" line per blink
 *   blink_tool model TAKE.c3d...    fits a model on the detected blinks and
 *                                   prints its delays, durations, bandwidths
 *                                   and densities on a grid, its shape, and
 *                                   a plan of 60 s */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_c3d.h"
#include "gelos_hmm.h"

int main(int argc, char **argv)
{
    int model, i;
    size_t n = (size_t)(argc > 2 ? argc - 2 : 0), k;
    double **open = calloc(n + 1, sizeof *open), rate = 100;
    size_t *len = calloc(n + 1, sizeof *len), *nb = calloc(n + 1, sizeof *nb);
    gelos_blink **bl = calloc(n + 1, sizeof *bl);
    gelos_diag d;
    if (argc < 3 || (strcmp(argv[1], "detect") && strcmp(argv[1], "model"))) {
        fprintf(stderr, "usage: blink_tool detect|model TAKE.c3d...\n");
        return 2;
    }
    model = strcmp(argv[1], "model") == 0;
    gelos_diag_init(&d);
    for (i = 2; i < argc; i++) {
        gelos_take t;
        size_t j = (size_t)(i - 2);
        if (gelos_c3d_load_take(argv[i], &t, &d) ||
            !(open[j] = malloc((t.n_frames + 1) * sizeof **open)) ||
            gelos_blink_opening(&t, open[j], &d) ||
            gelos_blink_detect(open[j], t.n_frames, t.rate, NULL, &bl[j], &nb[j])) {
            fprintf(stderr, "blink_tool: %s: %s\n", argv[i], d.message);
            return 1;
        }
        len[j] = t.n_frames;
        rate = t.rate;
        if (!model)
            for (k = 0; k < nb[j]; k++)
                printf("%s,%zu,%zu\n", t.name, bl[j][k].start, bl[j][k].len);
        gelos_take_free(&t);
    }
    if (model) {
        gelos_blink_model m;
        gelos_blink *plan;
        size_t np;
        if (gelos_blink_model_fit((const double *const *)open, len, (const gelos_blink *const *)bl,
                                  nb, n, rate, &m, &d)) {
            fprintf(stderr, "blink_tool: %s\n", d.message);
            return 1;
        }
        printf("delays");
        for (k = 0; k < m.n_delay; k++)
            printf(" %.17g", m.delay[k]);
        printf("\ndelay_weights");
        for (k = 0; k < m.n_delay; k++)
            printf(" %.17g", m.delay_w[k]);
        printf("\nlengths");
        for (k = 0; k < n; k++)
            printf(" %zu", len[k]);
        printf("\ndurations");
        for (k = 0; k < m.n_dur; k++)
            printf(" %.17g", m.dur[k]);
        printf("\nbandwidths %.17g %.17g\ndelay_pdf", m.delay_bw, m.dur_bw);
        for (k = 0; k <= 100; k++)
            printf(" %.17g", gelos_blink_density(&m, 'd', 0.1 * (double)k));
        printf("\ndur_pdf");
        for (k = 0; k <= 100; k++)
            printf(" %.17g", gelos_blink_density(&m, 'l', 0.005 * (double)k));
        printf("\nshape");
        for (k = 0; k < m.shape_len; k++)
            printf(" %.6f", m.shape[k]);
        if (gelos_blink_plan(&m, (size_t)(600 * rate), 1, &plan, &np))
            return 1;
        printf("\nplan");
        for (k = 0; k < np; k++)
            printf(" %zu:%zu", plan[k].start, plan[k].len);
        printf("\n");
        gelos_free(plan);
        gelos_blink_model_free(&m);
    }
    for (k = 0; k < n; k++) {
        free(open[k]);
        gelos_free(bl[k]);
    }
    free(open);
    free(len);
    free(nb);
    free(bl);
    return 0;
}
