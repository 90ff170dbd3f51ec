/* libFuzzer target: HTS question files through their reader's memory door;
 * what reads is written back out and read again, and every question is
 * asked of a label; a set that writes must read back as as many questions. */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L /* open_memstream */
#endif
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_hts.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_hts_qset qs, back;
    gelos_diag d;
    size_t i;
    gelos_diag_init(&d);
    if (gelos_hts_qset_read_mem(data, size, "fuzz", &qs, &d) != GELOS_OK)
        return 0;
    for (i = 0; i < qs.n; i++)
        (void)gelos_hts_question_match(&qs.q[i], "x^A-B+A=x@1_2");
    {
        char *buf = NULL;
        size_t n = 0;
        FILE *f = open_memstream(&buf, &n);
        if (f) {
            gelos_status st = gelos_hts_qset_write_file(f, &qs, &d);
            fclose(f);
            if (st == GELOS_OK) {
                if (gelos_hts_qset_read_mem(buf, n, "back", &back, &d) != GELOS_OK ||
                    back.n != qs.n) {
                    fprintf(stderr, "fuzz_hts_question: %zu questions written, read back: %s\n",
                            qs.n, d.message);
                    __builtin_trap();
                }
                gelos_hts_qset_free(&back);
            }
            free(buf);
        }
    }
    gelos_hts_qset_free(&qs);
    return 0;
}
