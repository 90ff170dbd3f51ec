/* libFuzzer target: QTM TSV bytes through the memory door to a take. */
#include <stdint.h>
#include <stdio.h>

#include "gelos_qtm.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_diag d;
    gelos_take t;
    char msg[2048];

    gelos_diag_init(&d);
    if (gelos_qtm_read_mem(data, size, "fuzz.tsv", &t, &d) == GELOS_OK) {
        /* a take that reads is a valid take, or says why not */
        gelos_take_validate_range(&t, 1e300, &d);
        gelos_take_free(&t);
    }
    gelos_diag_format(&d, msg, sizeof msg);
    return 0;
}
