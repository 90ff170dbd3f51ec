/* libFuzzer target: HTK parameter (.cmp) files through its reader's memory door, then free. */
#include <stdint.h>
#include <string.h>

#include "gelos_htkparam.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_htkparam x;
    gelos_diag d;
    memset(&x, 0, sizeof x);
    gelos_diag_init(&d);
    if (gelos_htkparam_read_mem(data, size, "fuzz", &x, &d) == GELOS_OK)
        gelos_htkparam_free(&x);
    return 0;
}
