/* libFuzzer target: Motive CSV bytes through the memory door, to a take,
 * and back out through the writer; and read again without the wide row
 * step (AVX-512), which must give the same rows, bits, counts and message
 * (else abort). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_motive.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int same_bytes(const void *a, const void *b, size_t n)
{
    return n == 0 || memcmp(a, b, n) == 0;
}

static int same_rows(const gelos_motive *a, const gelos_motive *b)
{
    if (!a || !b)
        return !a == !b;
    return a->n_frames == b->n_frames && a->n_columns == b->n_columns && a->n_empty == b->n_empty &&
           same_bytes(a->frame, b->frame, a->n_frames * sizeof *a->frame) &&
           same_bytes(a->time, b->time, a->n_frames * sizeof *a->time) &&
           same_bytes(a->data, b->data, a->n_frames * a->n_columns * sizeof *a->data);
}

/* The portable row loop on the same bytes. */
static void check_portable(const uint8_t *data, size_t size, gelos_status st, const gelos_motive *m,
                           const gelos_diag *d)
{
    gelos_motive_read_opts o = {1, 1};
    gelos_motive *m2 = NULL;
    gelos_diag d2;
    gelos_status st2;
    gelos_diag_init(&d2);
    st2 = gelos_motive_read_mem_opts(data, size, "fuzz.csv", &o, &m2, &d2);
    if (st2 != st || d2.line != d->line || d2.column != d->column ||
        strcmp(d2.message, d->message) != 0 || d2.n_warn != d->n_warn || !same_rows(m, m2)) {
        fprintf(stderr,
                "fuzz_motive: the wide and the portable row loops differ: %d/%d '%s' / '%s'\n", st,
                st2, d->message, d2.message);
        abort();
    }
    gelos_motive_free(m2);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_motive *m = NULL;
    gelos_diag d;
    gelos_take t;
    char msg[2048];

    gelos_status st;

    gelos_diag_init(&d);
    st = gelos_motive_read_mem(data, size, "fuzz.csv", &m, &d);
    check_portable(data, size, st, m, &d);
    if (st == GELOS_OK) {
        if (gelos_motive_to_take(m, NULL, &t, &d) == GELOS_OK) {
            /* a take that reads must also write */
            FILE *sink = fopen("/dev/null", "wb");
            if (sink) {
                gelos_motive_write_take_file(sink, &t, NULL, &d);
                fclose(sink);
            }
            gelos_take_free(&t);
        }
    }
    gelos_diag_format(&d, msg, sizeof msg);
    gelos_motive_free(m);
    return 0;
}
