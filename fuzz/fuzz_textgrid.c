/* libFuzzer target: Praat TextGrid files (long and short text, UTF-8 and UTF-16) through its
 * reader's memory door, then free. */
#include <stdint.h>
#include <string.h>

#include "gelos_textgrid.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_textgrid x;
    gelos_diag d;
    memset(&x, 0, sizeof x);
    gelos_diag_init(&d);
    if (gelos_textgrid_read_mem(data, size, "fuzz", &x, &d) == GELOS_OK)
        gelos_textgrid_free(&x);
    return 0;
}
