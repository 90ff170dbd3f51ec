/* libFuzzer target: TRC bytes through the memory door to a take, and a
 * take that reads back out through the writer. */
#include <stdint.h>
#include <stdio.h>

#include "gelos_trc.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_diag d;
    gelos_take t;
    char msg[2048];

    gelos_diag_init(&d);
    if (gelos_trc_read_mem(data, size, "fuzz.trc", &t, &d) == GELOS_OK) {
        FILE *sink = fopen("/dev/null", "wb");
        if (sink) {
            gelos_trc_write_take_file(sink, &t, NULL, &d);
            fclose(sink);
        }
        gelos_take_free(&t);
    }
    gelos_diag_format(&d, msg, sizeof msg);
    return 0;
}
