/* libFuzzer target: HTS model lists through their reader's memory door. */
#include <stdint.h>
#include <string.h>

#include "gelos_hts.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char **names = NULL;
    size_t n = 0, i;
    gelos_diag d;
    gelos_diag_init(&d);
    if (gelos_hts_list_read_mem(data, size, "fuzz", &names, &n, &d) != GELOS_OK)
        return 0;
    for (i = 0; i < n; i++)
        gelos_free(names[i]);
    gelos_free(names);
    return 0;
}
