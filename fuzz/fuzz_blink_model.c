/* libFuzzer target: blink model files through their reader's memory door. */
#include <stdint.h>
#include <string.h>

#include "gelos_hmm.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_blink_model m;
    gelos_diag d;
    gelos_diag_init(&d);
    if (gelos_blink_model_read_mem(data, size, "fuzz", &m, &d) == GELOS_OK)
        gelos_blink_model_free(&m);
    return 0;
}
