/* libFuzzer target: Motive CSV bytes through the memory door, to a take,
 * and back out through the writer. */
#include <stdint.h>
#include <stdio.h>

#include "gelos_motive.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_motive *m = NULL;
    gelos_diag d;
    gelos_take t;
    char msg[2048];

    gelos_diag_init(&d);
    if (gelos_motive_read_mem(data, size, "fuzz.csv", &m, &d) == GELOS_OK) {
        if (gelos_motive_to_take(m, NULL, &t, &d) == GELOS_OK) {
            /* a take that reads must also write */
            FILE *sink = fopen("/dev/null", "wb");
            if (sink) {
                gelos_motive_write_take_file(sink, &t, NULL, &d);
                fclose(sink);
            }
            gelos_take_free(&t);
        }
    }
    gelos_diag_format(&d, msg, sizeof msg);
    gelos_motive_free(m);
    return 0;
}
