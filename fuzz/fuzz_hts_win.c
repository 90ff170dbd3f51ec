/* libFuzzer target: HTS window files through their reader's memory door. */
#include <stdint.h>
#include <string.h>

#include "gelos_hts.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    double c[9];
    size_t n;
    gelos_diag d;
    gelos_diag_init(&d);
    (void)gelos_hts_win_read_mem(data, size, "fuzz", c, 9, &n, &d);
    return 0;
}
