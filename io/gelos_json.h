/* gelos — JSON: a small streaming writer for manifests and reports, and a
 * reader that gives a document as a tree (to read a manifest, change a
 * member and write it back).
 *
 * Writer usage: gelos_json_init(&j, f, 1); gelos_json_begin_object(&j, NULL);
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
    int err;                                     /* a write failed or nesting was wrong */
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

/* ---- reading: a document as a tree ---------------------------------------
 *
 * RFC 8259, strictly: one value (any type) with optional whitespace around
 * it; no comments, trailing commas, single quotes, NaN or Infinity. A UTF-8
 * byte-order mark at the very start is skipped. Strings must be valid UTF-8
 * (no overlong forms, no surrogates); escapes, \u surrogate pairs
 * included, are decoded to UTF-8 (a lone surrogate escape is an error).
 * Duplicate keys in one object are an error, and so is U+0000 in a key
 * (keys are NUL-terminated). Nesting deeper than
 * GELOS_JSON_MAX_DEPTH - 1 is an error, so every tree read can be written
 * back. Errors name path:line:column, what was expected and what was found.
 */

typedef enum gelos_jtype {
    GELOS_JSON_NULL = 0,
    GELOS_JSON_FALSE,
    GELOS_JSON_TRUE,
    GELOS_JSON_NUMBER,
    GELOS_JSON_STRING,
    GELOS_JSON_ARRAY,
    GELOS_JSON_OBJECT
} gelos_jtype;

/* One value. Plain struct; the tree below a root is released by
 * gelos_jvalue_free on the root. */
typedef struct gelos_jvalue {
    gelos_jtype type;
    double num;                 /* NUMBER */
    char *text;                 /* NUMBER: its text as read (NULL for one made by
                                 * gelos_jvalue_number), written back unchanged;
                                 * STRING: the decoded bytes, NUL-terminated */
    size_t len;                 /* STRING: bytes in text (an escaped NUL is kept) */
    size_t n;                   /* ARRAY, OBJECT: members */
    struct gelos_jvalue *items; /* ARRAY, OBJECT: [n] */
    char **keys;                /* OBJECT: [n] decoded keys, NUL-terminated */
    unsigned long line, column; /* where the value starts (1-based; 0 if made) */
} gelos_jvalue;

/* Parse the whole of `src` into `v` (overwritten). On error `v` is left
 * empty (GELOS_JSON_NULL) and `d` says where. GELOS_ERR_FORMAT for bad
 * input, GELOS_ERR_NOMEM, GELOS_ERR_IO. */
GELOS_API gelos_status gelos_jvalue_read(gelos_src *src, gelos_jvalue *v, gelos_diag *d);
GELOS_API gelos_status gelos_jvalue_read_path(const char *path, gelos_jvalue *v, gelos_diag *d);
GELOS_API gelos_status gelos_jvalue_read_mem(const void *data, size_t n, const char *name,
                                             gelos_jvalue *v, gelos_diag *d);

/* The common form of a reader of a JSON-based file (neutral face, blink
 * model, ...): the document of source s parsed, then checked and turned
 * into `out` by from_tree(root, name, out, d) (name the source's, for the
 * messages); the tree is freed here either way. GELOS_JSON_READER below
 * writes a reader's source door and its three doors (GELOS_READER_DOORS,
 * gelos_core.h) over it in one line. */
typedef gelos_status (*gelos_json_tree_fn)(const gelos_jvalue *root, const char *name, void *out,
                                           gelos_diag *d);
GELOS_API gelos_status gelos_json_read_tree(gelos_src *s, gelos_json_tree_fn from_tree, void *out,
                                            gelos_diag *d);

/* A JSON-based reader written once, from its from_tree(root, name, x, d)
 * (x a `type *`, filled in from the document's tree) and its release
 * free_fn(x): defines PREFIX_read_src(s, x, d) and, through
 * GELOS_READER_DOORS, PREFIX_read_path, _read_file and _read_mem. Each
 * zeroes *x and, on any failure, releases what from_tree had filled in; a
 * GELOS_ERR_NOMEM from from_tree is reported as "out of memory" under the
 * source's name. For use in the reader's .c file (it needs <string.h>);
 * the contracts are the reader's, in its header. */
#define GELOS_JSON_READER(prefix, type, from_tree, free_fn)                                        \
    static gelos_status prefix##_json_tree(const gelos_jvalue *root, const char *name, void *out,  \
                                           gelos_diag *d)                                          \
    {                                                                                              \
        gelos_status st = from_tree(root, name, (type *)out, d);                                   \
        if (st == GELOS_ERR_NOMEM)                                                                 \
            gelos_diag_set(d, st, name, 0, 0, -1, "out of memory");                                \
        return st;                                                                                 \
    }                                                                                              \
    static gelos_status prefix##_json_read(gelos_src *s, void *out, gelos_diag *d)                 \
    {                                                                                              \
        gelos_status st = gelos_json_read_tree(s, prefix##_json_tree, out, d);                     \
        if (st)                                                                                    \
            free_fn((type *)out);                                                                  \
        return st;                                                                                 \
    }                                                                                              \
    gelos_status prefix##_read_src(gelos_src *s, type *x, gelos_diag *d)                           \
    {                                                                                              \
        memset(x, 0, sizeof *x);                                                                   \
        return prefix##_json_read(s, x, d);                                                        \
    }                                                                                              \
    GELOS_READER_DOORS(prefix, type, prefix##_json_read)

/* Release everything below v and make it NULL-typed. NULL is accepted. */
GELOS_API void gelos_jvalue_free(gelos_jvalue *v);

/* The member `key` of an object; NULL when obj is not an object or has no
 * such member. */
GELOS_API const gelos_jvalue *gelos_jvalue_get(const gelos_jvalue *obj, const char *key);
GELOS_API gelos_jvalue *gelos_jvalue_get_mut(gelos_jvalue *obj, const char *key);

/* Building values: an empty value of a type; a copy of a NUL-terminated
 * string; a number (written like gelos_json_num). */
GELOS_API void gelos_jvalue_init(gelos_jvalue *v, gelos_jtype type);
GELOS_API gelos_status gelos_jvalue_string(gelos_jvalue *v, const char *s);
GELOS_API void gelos_jvalue_number(gelos_jvalue *v, double x);
/* Append *val to an array, or set obj[key] = *val (replacing an existing
 * member in place, else appending). Both take over val's content and leave
 * *val NULL-typed; on failure (GELOS_ERR_NOMEM, GELOS_ERR_INVALID for the
 * wrong type) *val is released. */
GELOS_API gelos_status gelos_jvalue_push(gelos_jvalue *arr, gelos_jvalue *val);
GELOS_API gelos_status gelos_jvalue_set(gelos_jvalue *obj, const char *key, gelos_jvalue *val);
/* Remove obj[key] if present; returns 1 if it was. */
GELOS_API int gelos_jvalue_remove(gelos_jvalue *obj, const char *key);

/* Write a tree through the writer (key as for the other writer calls).
 * Numbers read keep their text, so reading and writing back a document
 * gelos wrote with the same `pretty` gives the same bytes. */
GELOS_API void gelos_json_value(gelos_json *j, const char *key, const gelos_jvalue *v);

/* The document v as text: *text a fresh NUL-terminated buffer of *n bytes
 * (gelos_free), written by gelos_json_value with `pretty`. GELOS_ERR_NOMEM,
 * GELOS_ERR_INVALID when the tree cannot be written (too deep). */
GELOS_API gelos_status gelos_jvalue_write_mem(const gelos_jvalue *v, int pretty, char **text,
                                              size_t *n);

#ifdef __cplusplus
}
#endif
#endif
