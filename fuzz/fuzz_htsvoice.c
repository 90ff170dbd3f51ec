/* libFuzzer target: .htsvoice files through their reader's memory door,
 * then the .htsvoice writer (to a temporary file) of what was accepted. */
#include <stdint.h>
#include <string.h>

#include "gelos_voice.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_voice v;
    gelos_diag d;
    gelos_diag_init(&d);
    if (gelos_htsvoice_read_mem(data, size, "fuzz", &v, &d) == GELOS_OK) {
        FILE *f = tmpfile();
        if (f) {
            (void)gelos_htsvoice_write_file(f, &v, 1, &d);
            fclose(f);
        }
    }
    gelos_voice_free(&v);
    return 0;
}
