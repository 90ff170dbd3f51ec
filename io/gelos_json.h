/* gelos — a small streaming JSON writer for manifests and reports.
 *
 * Usage: gelos_json_init(&j, f, 1); gelos_json_begin_object(&j, NULL);
 * gelos_json_str(&j, "name", "s1_u001"); ... gelos_json_end_object(&j);
 * then gelos_json_finish(&j) tells whether every write succeeded. Keys are
 * given inside objects and NULL inside arrays. Non-finite numbers are
 * written as null (JSON has no NaN).
 */
#ifndef GELOS_JSON_H
#define GELOS_JSON_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GELOS_JSON_MAX_DEPTH 32

typedef struct gelos_json {
    FILE *f;
    int pretty;
    int depth;
    int err;                            /* a write failed or nesting was wrong */
    unsigned char n_items[GELOS_JSON_MAX_DEPTH]; /* 0 = nothing written yet at this depth */
} gelos_json;

GELOS_API void gelos_json_init(gelos_json *j, FILE *f, int pretty);
GELOS_API void gelos_json_begin_object(gelos_json *j, const char *key);
GELOS_API void gelos_json_end_object(gelos_json *j);
GELOS_API void gelos_json_begin_array(gelos_json *j, const char *key);
GELOS_API void gelos_json_end_array(gelos_json *j);
GELOS_API void gelos_json_str(gelos_json *j, const char *key, const char *value); /* NULL -> null */
GELOS_API void gelos_json_num(gelos_json *j, const char *key, double value);      /* %.17g */
GELOS_API void gelos_json_numf(gelos_json *j, const char *key, double value, int digits);
GELOS_API void gelos_json_int(gelos_json *j, const char *key, long long value);
GELOS_API void gelos_json_bool(gelos_json *j, const char *key, int value);
GELOS_API void gelos_json_null(gelos_json *j, const char *key);
/* GELOS_OK when all writes succeeded and every object/array was closed. */
GELOS_API gelos_status gelos_json_finish(gelos_json *j);

/* Finish the document written to the atomic file `af` (opened for `path`)
 * and commit it; on any failure remove it and report "cannot write <what>".
 * af is released in every case. */
GELOS_API gelos_status gelos_json_commit(gelos_json *j, gelos_afile *af, const char *path,
                                         const char *what, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
