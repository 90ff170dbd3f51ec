/* json_echo FILE...: read each file with gelos's JSON reader and print one
 * line per file on stdout:
 *
 *   ok<TAB><the tree written back compact>
 *   error<TAB><the diagnostic, path:line:column: message>
 *   mismatch<TAB><the compact text>   (the pretty layout did not read back
 *                                      to the same compact text)
 *
 * The compact text holds no LF (the writer escapes it), so lines separate
 * documents. Used by tests/json_python_check.py. Exit 0 unless a usage or
 * write error occurred. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_json.h"

/* v written through the writer into a fresh buffer (free with free()), NULL
 * when the writer failed. */
static char *written(const gelos_jvalue *v, int pretty, size_t *n)
{
    char *text;
    return gelos_jvalue_write_mem(v, pretty, &text, n) == GELOS_OK ? text : NULL;
}

/* Pretty text read back and written compact again equals `compact`. */
static int pretty_agrees(const gelos_jvalue *v, const char *compact, size_t n)
{
    size_t pn = 0, cn = 0;
    char *pretty = written(v, 1, &pn), *again = NULL;
    gelos_jvalue back;
    gelos_diag d;
    int same = 0;
    gelos_diag_init(&d);
    if (pretty && gelos_jvalue_read_mem(pretty, pn, "pretty", &back, &d) == GELOS_OK) {
        again = written(&back, 0, &cn);
        same = again && cn == n && memcmp(again, compact, n) == 0;
        gelos_jvalue_free(&back);
    }
    gelos_free(again);
    gelos_free(pretty);
    return same;
}

int main(int argc, char **argv)
{
    int i;
    if (argc < 2) {
        fprintf(stderr, "usage: json_echo FILE...\n");
        return 2;
    }
    for (i = 1; i < argc; i++) {
        gelos_jvalue v;
        gelos_diag d;
        char msg[2048];
        gelos_diag_init(&d);
        if (gelos_jvalue_read_path(argv[i], &v, &d) != GELOS_OK) {
            gelos_diag_format(&d, msg, sizeof msg);
            printf("error\t%s\n", msg);
        } else {
            size_t n = 0;
            char *compact = written(&v, 0, &n);
            if (!compact) {
                printf("error\t%s: the tree read could not be written\n", argv[i]);
            } else {
                fputs(pretty_agrees(&v, compact, n) ? "ok\t" : "mismatch\t", stdout);
                fwrite(compact, 1, n, stdout);
                fputc('\n', stdout);
                gelos_free(compact);
            }
            gelos_jvalue_free(&v);
        }
    }
    return fflush(stdout) == 0 && !ferror(stdout) ? 0 : 1;
}
