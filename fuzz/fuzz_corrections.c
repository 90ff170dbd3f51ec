/* libFuzzer target: the records of CORPUS/corrections/ and of
 * annotations/.gelos/ through their readers' memory doors: the same bytes
 * as a <utt>.meta (what reads is formatted and must read back equal), as
 * an export's .fnv record, and as a corrected <utt>.face.lab (HTK labels,
 * then the tiling check annotate applies to corrections). */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "gelos_annotate.h"
#include "gelos_htk.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int same_str(const char *a, const char *b)
{
    return (!a && !b) || (a && b && strcmp(a, b) == 0);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_annotate_meta m, back;
    gelos_annotate_record r;
    gelos_htk_lab lab;
    gelos_diag d;
    gelos_diag_init(&d);
    if (gelos_annotate_meta_read_mem(data, size, "fuzz.meta", &m, &d) == GELOS_OK) {
        char *text = gelos_annotate_meta_format(&m);
        if (text) {
            if (gelos_annotate_meta_read_mem(text, strlen(text), "back", &back, &d) != GELOS_OK ||
                strcmp(back.data_hash, m.data_hash) != 0 ||
                strcmp(back.source_hash, m.source_hash) != 0 ||
                !same_str(back.data_file, m.data_file) || !same_str(back.source, m.source) ||
                back.tiers != m.tiers) {
                fprintf(stderr, "fuzz_corrections: a .meta formatted does not read back: %s\n%s",
                        d.message, text);
                __builtin_trap();
            }
            gelos_annotate_meta_free(&back);
            gelos_free(text);
        }
        gelos_annotate_meta_free(&m);
    }
    (void)gelos_annotate_record_read_mem(data, size, "fuzz.fnv", &r, &d);
    memset(&lab, 0, sizeof lab);
    if (gelos_htk_lab_read_mem(data, size, "fuzz.face.lab", &lab, &d) == GELOS_OK) {
        static const char *const face[] = {"A", "B", "C", NULL};
        /* a 10 s take at 100 fps, half a frame of rounding */
        (void)gelos_htk_lab_check_tiling(&lab, "fuzz.face.lab", 100000000, 50000, face, &d);
        gelos_htk_lab_free(&lab);
    }
    return 0;
}
