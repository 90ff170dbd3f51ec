/* libFuzzer target: neutral-face files (clean/neutral.json) through their
 * reader's memory door. */
#include <stdint.h>
#include <string.h>

#include "gelos_neutral.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_neutral_file f;
    gelos_diag d;
    gelos_diag_init(&d);
    if (gelos_neutral_file_read_mem(data, size, "fuzz", &f, &d) == GELOS_OK)
        gelos_neutral_file_free(&f);
    return 0;
}
