/* libFuzzer target: the C3D patch writer of gelos fill (io/c3d_patch.c).
 * Bytes through the reader's memory door and gelos_c3d_to_take; then
 *  1. the take as read patched back: the very same bytes;
 *  2. every missing sample given a value and patched: the same number of
 *     bytes, which read again into a take of the same frames and markers
 *     with every sample the input held unchanged (a value that does not fit
 *     a file of 16-bit words may be refused with GELOS_ERR_RANGE, a sample
 *     whose record lies in the header or the parameters with
 *     GELOS_ERR_FORMAT).
 * A broken invariant aborts, so it counts as a crash. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_c3d.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int same_sample(const double *a, const double *b)
{
    int k;
    for (k = 0; k < 3; k++)
        if (!(a[k] == b[k]) && !(isnan(a[k]) && isnan(b[k])))
            return 0;
    return 1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_c3d *c = NULL, *c2 = NULL;
    gelos_diag d;
    gelos_take t, t0, t2;
    unsigned char *out = NULL;
    size_t out_n = 0, f, k;
    gelos_status st;

    gelos_diag_init(&d);
    memset(&t, 0, sizeof t);
    memset(&t0, 0, sizeof t0);
    memset(&t2, 0, sizeof t2);
    if (gelos_c3d_read_mem(data, size, "fuzz.c3d", &c, &d) != GELOS_OK)
        return 0;
    if (gelos_c3d_to_take(c, &t, &d) != GELOS_OK || gelos_c3d_to_take(c, &t0, &d) != GELOS_OK)
        goto done;
    st = gelos_c3d_patch_mem(data, size, "fuzz.c3d", NULL, &t, &out, &out_n, NULL, &d);
    if (st == GELOS_ERR_NOMEM)
        goto done;
    if (st != GELOS_OK || out_n != size || (size && memcmp(out, data, size) != 0))
        abort();
    gelos_free(out);
    out = NULL;
    for (f = 0; f < t.n_frames; f++)
        for (k = 0; k < t.n_markers; k++)
            if (!t.mask[f * t.n_markers + k]) {
                const double p[3] = {1.25 + (double)(k % 7), -2.5e-3 * (double)(f % 100), 0.5};
                gelos_take_set_sample(&t, f, k, p, GELOS_SAMPLE_FILLED);
            }
    gelos_diag_init(&d);
    st = gelos_c3d_patch_mem(data, size, "fuzz.c3d", NULL, &t, &out, &out_n, NULL, &d);
    if (st == GELOS_ERR_NOMEM || st == GELOS_ERR_RANGE || st == GELOS_ERR_FORMAT)
        goto done; /* refused: a value beyond 16-bit words, a data section over the parameters */
    if (st != GELOS_OK || out_n != size) {
        if (getenv("FUZZ_DEBUG"))
            fprintf(stderr, "patch: status %d, %zu bytes of %zu: %s\n", (int)st, out_n, size,
                    d.message);
        abort();
    }
    gelos_diag_init(&d);
    st = gelos_c3d_read_mem(out, out_n, "patched.c3d", &c2, &d);
    if (st == GELOS_ERR_NOMEM)
        goto done;
    if (st != GELOS_OK) {
        if (getenv("FUZZ_DEBUG"))
            fprintf(stderr, "patched file: status %d: %s\n", (int)st, d.message);
        abort();
    }
    st = gelos_c3d_to_take(c2, &t2, &d);
    if (st == GELOS_ERR_NOMEM)
        goto done;
    if (st != GELOS_OK || t2.n_frames != t0.n_frames || t2.n_markers != t0.n_markers)
        abort();
    for (f = 0; f < t0.n_frames; f++)
        for (k = 0; k < t0.n_markers; k++)
            if (t0.mask[f * t0.n_markers + k] &&
                (!t2.mask[f * t0.n_markers + k] ||
                 !same_sample(gelos_take_xyz(&t0, f, k), gelos_take_xyz(&t2, f, k))))
                abort();
done:
    gelos_free(out);
    gelos_take_free(&t2);
    gelos_take_free(&t0);
    gelos_take_free(&t);
    gelos_c3d_free(c2);
    gelos_c3d_free(c);
    return 0;
}
