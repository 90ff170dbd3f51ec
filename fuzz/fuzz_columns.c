/* libFuzzer target: generic column bytes through the memory door to a
 * take. The first line of the input, when it starts with "#!", is taken as
 * the options text (gelos_columns_opts_parse), so the fuzzer explores the
 * options too. */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "gelos_columns.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_diag d;
    gelos_take t;
    gelos_columns_opts o;
    char msg[2048], spec[256];

    gelos_diag_init(&d);
    gelos_columns_opts_default(&o);
    if (size > 2 && data[0] == '#' && data[1] == '!') {
        const uint8_t *nl = memchr(data, '\n', size);
        size_t n = nl ? (size_t)(nl - data) - 2 : size - 2;
        if (n >= sizeof spec)
            n = sizeof spec - 1;
        memcpy(spec, data + 2, n);
        spec[n] = 0;
        if (gelos_columns_opts_parse(spec, &o, &d) != GELOS_OK)
            gelos_columns_opts_default(&o);
    }
    if (gelos_columns_read_mem(data, size, "fuzz.csv", &o, &t, &d) == GELOS_OK) {
        gelos_take_validate_range(&t, 1e300, &d);
        gelos_take_free(&t);
    }
    gelos_diag_format(&d, msg, sizeof msg);
    return 0;
}
