/* libFuzzer target: marker-set files through the memory reader, then a
 * label match against every marker (the glob matcher). */
#include <stdint.h>
#include <string.h>

#include "gelos_markerset.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_markerset ms;
    gelos_diag d;
    size_t i;
    gelos_diag_init(&d);
    if (gelos_markerset_read_mem((const char *)data, size, "fuzz", &ms, &d) != GELOS_OK)
        return 0;
    for (i = 0; i < ms.n_face; i++)
        gelos_markerset_match(&ms.face[i], "Subject:section10-2");
    gelos_markerset_free(&ms);
    return 0;
}
