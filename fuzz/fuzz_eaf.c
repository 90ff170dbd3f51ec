/* libFuzzer target: ELAN EAF files through its reader's memory door, then free. */
#include <stdint.h>
#include <string.h>

#include "gelos_eaf.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_eaf x;
    gelos_diag d;
    memset(&x, 0, sizeof x);
    gelos_diag_init(&d);
    if (gelos_eaf_read_mem(data, size, "fuzz", &x, &d) == GELOS_OK)
        gelos_eaf_free(&x);
    return 0;
}
