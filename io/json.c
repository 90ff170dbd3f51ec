/* A streaming JSON writer (RFC 8259 output): strings escaped, control
 * characters as \u00XX, invalid UTF-8 passed through byte for byte is the
 * caller's business (gelos only writes names it read or made). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "gelos_json.h"

void gelos_json_init(gelos_json *j, FILE *f, int pretty)
{
    memset(j, 0, sizeof *j);
    j->f = f;
    j->pretty = pretty;
}

static void put_indent(gelos_json *j)
{
    int i;
    if (!j->pretty)
        return;
    fputc('\n', j->f);
    for (i = 0; i < j->depth; i++)
        fputs("  ", j->f);
}

static void put_string(gelos_json *j, const char *s)
{
    const unsigned char *p = (const unsigned char *)s;
    fputc('"', j->f);
    for (; *p; p++) {
        switch (*p) {
        case '"':
            fputs("\\\"", j->f);
            break;
        case '\\':
            fputs("\\\\", j->f);
            break;
        case '\n':
            fputs("\\n", j->f);
            break;
        case '\r':
            fputs("\\r", j->f);
            break;
        case '\t':
            fputs("\\t", j->f);
            break;
        default:
            if (*p < 0x20)
                fprintf(j->f, "\\u%04x", *p);
            else
                fputc(*p, j->f);
        }
    }
    fputc('"', j->f);
}

/* Separator, indentation and key before a value. */
static void begin_value(gelos_json *j, const char *key)
{
    if (j->depth > 0) {
        if (j->n_items[j->depth])
            fputc(',', j->f);
        j->n_items[j->depth] = 1;
        put_indent(j);
    }
    if (key) {
        put_string(j, key);
        fputs(j->pretty ? ": " : ":", j->f);
    }
}

static void open_(gelos_json *j, const char *key, char c)
{
    begin_value(j, key);
    fputc(c, j->f);
    if (j->depth + 1 >= GELOS_JSON_MAX_DEPTH) {
        j->err = 1;
        return;
    }
    j->depth++;
    j->n_items[j->depth] = 0;
}

static void close_(gelos_json *j, char c)
{
    int had = j->n_items[j->depth];
    if (j->depth == 0) {
        j->err = 1;
        return;
    }
    j->depth--;
    if (had)
        put_indent(j);
    fputc(c, j->f);
    if (j->depth == 0 && j->pretty)
        fputc('\n', j->f);
}

void gelos_json_begin_object(gelos_json *j, const char *key) { open_(j, key, '{'); }
void gelos_json_end_object(gelos_json *j) { close_(j, '}'); }
void gelos_json_begin_array(gelos_json *j, const char *key) { open_(j, key, '['); }
void gelos_json_end_array(gelos_json *j) { close_(j, ']'); }

void gelos_json_str(gelos_json *j, const char *key, const char *value)
{
    begin_value(j, key);
    if (value)
        put_string(j, value);
    else
        fputs("null", j->f);
}

void gelos_json_numf(gelos_json *j, const char *key, double value, int digits)
{
    begin_value(j, key);
    if (!isfinite(value))
        fputs("null", j->f);
    else if (value == floor(value) && fabs(value) < 1e15)
        fprintf(j->f, "%.0f", value);
    else
        fprintf(j->f, "%.*g", digits, value);
}

void gelos_json_num(gelos_json *j, const char *key, double value) { gelos_json_numf(j, key, value, 17); }

void gelos_json_int(gelos_json *j, const char *key, long long value)
{
    begin_value(j, key);
    fprintf(j->f, "%lld", value);
}

void gelos_json_bool(gelos_json *j, const char *key, int value)
{
    begin_value(j, key);
    fputs(value ? "true" : "false", j->f);
}

void gelos_json_null(gelos_json *j, const char *key)
{
    begin_value(j, key);
    fputs("null", j->f);
}

gelos_status gelos_json_commit(gelos_json *j, gelos_afile *af, const char *path, const char *what,
                               gelos_diag *d)
{
    gelos_status st = gelos_json_finish(j);
    if (st) {
        gelos_afile_abort(af);
        return gelos_diag_set(d, st, path, 0, 0, -1, "cannot write %s", what);
    }
    return gelos_afile_commit(af, d);
}

gelos_status gelos_json_finish(gelos_json *j)
{
    if (j->err || j->depth != 0)
        return GELOS_ERR_INVALID;
    if (fflush(j->f) != 0 || ferror(j->f))
        return GELOS_ERR_IO;
    return GELOS_OK;
}
