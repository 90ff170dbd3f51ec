/* libFuzzer target: the Motive CSV patch scanner (io/motive_patch.c).
 * Bytes through the reader's memory door and gelos_motive_to_take; then
 *  1. the take as read patched back: the very same bytes;
 *  2. every missing sample given a value and patched: the output reads
 *     again with the same rows and columns, every cell the input held
 *     unchanged.
 * A broken invariant aborts, so it counts as a crash. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_motive.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_motive *m = NULL, *m2 = NULL;
    gelos_diag d;
    gelos_take t;
    unsigned char *out = NULL;
    size_t out_n = 0, f, k, i;
    gelos_status st;

    gelos_diag_init(&d);
    memset(&t, 0, sizeof t);
    if (gelos_motive_read_mem(data, size, "fuzz.csv", &m, &d) != GELOS_OK)
        return 0;
    if (gelos_motive_to_take(m, NULL, &t, &d) != GELOS_OK)
        goto done;
    st = gelos_motive_patch_mem(data, size, "fuzz.csv", &t, &out, &out_n, NULL, &d);
    if (st == GELOS_ERR_NOMEM)
        goto done;
    if (st != GELOS_OK || out_n != size || (size && memcmp(out, data, size) != 0))
        abort();
    gelos_free(out);
    out = NULL;
    for (f = 0; f < t.n_frames; f++)
        for (k = 0; k < t.n_markers; k++)
            if (!t.mask[f * t.n_markers + k]) {
                const double p[3] = {1.25 + (double)k, -2.5e-3 * (double)f, 1e6};
                gelos_take_set_sample(&t, f, k, p, GELOS_SAMPLE_FILLED);
            }
    st = gelos_motive_patch_mem(data, size, "fuzz.csv", &t, &out, &out_n, NULL, &d);
    if (st == GELOS_ERR_NOMEM)
        goto done;
    if (st != GELOS_OK)
        abort();
    gelos_diag_init(&d);
    st = gelos_motive_read_mem(out, out_n, "patched.csv", &m2, &d);
    if (st == GELOS_ERR_NOMEM)
        goto done;
    if (st != GELOS_OK || m2->n_frames != m->n_frames || m2->n_columns != m->n_columns)
        abort();
    for (i = 0; i < m->n_frames * m->n_columns; i++)
        if (!isnan(m->data[i]) && !(m2->data[i] == m->data[i]))
            abort();
done:
    gelos_free(out);
    gelos_motive_free(m2);
    gelos_take_free(&t);
    gelos_motive_free(m);
    return 0;
}
