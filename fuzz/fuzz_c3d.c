/* libFuzzer target for the C3D reader: memory door, then the take
 * conversion, then free; the same bytes again with a point scale given,
 * its sign taken from the first byte (integer or float words whatever the
 * file says). Seeds: any C3D files (c3d.org samples, test_captures --seeds). */
#include <stddef.h>
#include <stdint.h>

#include "gelos_c3d.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_c3d *c = NULL;
    gelos_diag d;
    gelos_diag_init(&d);
    if (gelos_c3d_read_mem(data, size, "fuzz.c3d", &c, &d) == GELOS_OK) {
        gelos_take t;
        if (gelos_c3d_to_take(c, &t, &d) == GELOS_OK)
            gelos_take_free(&t);
        gelos_c3d_free(c);
    }
    {
        gelos_c3d_read_opts o;
        o.point_scale = size && (data[0] & 1) ? 0.0551 : -0.5;
        gelos_diag_init(&d);
        c = NULL;
        if (gelos_c3d_read_mem_opts(data, size, "fuzz.c3d", &o, &c, &d) == GELOS_OK) {
            gelos_take t;
            if (gelos_c3d_to_take(c, &t, &d) == GELOS_OK)
                gelos_take_free(&t);
            gelos_c3d_free(c);
        }
    }
    return 0;
}
