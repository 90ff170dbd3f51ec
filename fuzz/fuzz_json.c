/* libFuzzer target: JSON bytes through the reader's memory door; a tree
 * that reads is written back compact and pretty, and each text must read
 * again and write to the same bytes (the reader's promise that what gelos
 * writes reads back unchanged). A broken promise aborts. */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L /* open_memstream */
#endif
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_json.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static char *written(const gelos_jvalue *v, int pretty, size_t *n)
{
    char *text;
    return gelos_jvalue_write_mem(v, pretty, &text, n) == GELOS_OK ? text : NULL;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gelos_jvalue v, back;
    gelos_diag d;
    char msg[2048];
    int pretty;

    gelos_diag_init(&d);
    if (gelos_jvalue_read_mem(data, size, "fuzz.json", &v, &d) != GELOS_OK) {
        gelos_diag_format(&d, msg, sizeof msg);
        return 0;
    }
    for (pretty = 0; pretty < 2; pretty++) {
        size_t n1 = 0, n2 = 0;
        char *first = written(&v, pretty, &n1), *second = NULL;
        if (!first)
            abort(); /* a tree read is never too deep to write */
        if (gelos_jvalue_read_mem(first, n1, "written.json", &back, &d) != GELOS_OK)
            abort();
        second = written(&back, pretty, &n2);
        if (!second || n1 != n2 || memcmp(first, second, n1) != 0)
            abort();
        gelos_jvalue_free(&back);
        gelos_free(first);
        gelos_free(second);
    }
    gelos_jvalue_free(&v);
    return 0;
}
