/* gelos — core: status codes, diagnostics, allocation, byte sources and
 * atomic output files. Every other module builds on these.
 *
 * Conventions used by every public function of gelos:
 *  - the return value is a gelos_status; GELOS_OK is 0;
 *  - a `gelos_diag *` argument may be NULL; when given, it is filled on
 *    failure with where (path, line/column or byte offset) and what;
 *  - the library never prints, exits or aborts.
 */
#ifndef GELOS_CORE_H
#define GELOS_CORE_H

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__)
#define GELOS_API __attribute__((visibility("default")))
#define GELOS_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define GELOS_API
#define GELOS_PRINTF(a, b)
#endif

#define GELOS_VERSION_STRING "0.1.0"
GELOS_API const char *gelos_version(void);

/* ---- status ------------------------------------------------------------ */

typedef enum gelos_status {
    GELOS_OK = 0,
    GELOS_ERR_NOMEM,       /* an allocation failed */
    GELOS_ERR_OVERFLOW,    /* a size computation would overflow */
    GELOS_ERR_IO,          /* the operating system refused a read or write */
    GELOS_ERR_NOT_FOUND,   /* a file, marker, key or entry is absent */
    GELOS_ERR_FORMAT,      /* input does not follow its format */
    GELOS_ERR_TRUNCATED,   /* input ends before its format says it should */
    GELOS_ERR_UNSUPPORTED, /* valid input using a feature gelos does not handle */
    GELOS_ERR_RANGE,       /* a value lies outside what is allowed */
    GELOS_ERR_INVALID,     /* an argument or a data structure is inconsistent */
    GELOS_ERR_NUMERIC,     /* a numerical method failed (singular, non-finite) */
    GELOS_ERR_DEPENDENCY,  /* a third-party library reported a failure */
    GELOS_ERR_CANCELLED,   /* a progress callback asked to stop */
    GELOS_ERR_BUSY,        /* another process holds the corpus's writer lock */
    GELOS_ERR_STALE        /* an output was made from inputs that have changed since */
} gelos_status;

/* Number of codes, for tests that walk them all. */
#define GELOS_STATUS_COUNT 15

/* Short English text for a status; never NULL. An out-of-range value gives
 * "unknown status", which the status test treats as a failure. */
GELOS_API const char *gelos_status_str(gelos_status st);

/* ---- diagnostics --------------------------------------------------------
 * Where and why a call failed. Plain struct owned by the caller, no heap:
 * declare one on the stack, pass its address, print it with
 * gelos_diag_format(). Non-fatal oddities (a warning per call) are kept in
 * `warn`: the first GELOS_DIAG_MAX_WARN texts, and the total count. */

#define GELOS_DIAG_MAX_WARN 16

typedef struct gelos_diag {
    gelos_status status;
    char path[512];       /* file concerned, "" if none */
    unsigned long line;   /* 1-based line, 0 = not applicable */
    unsigned long column; /* 1-based column, 0 = not applicable */
    long long offset;     /* byte offset, -1 = not applicable */
    char message[1024];   /* what was expected and what was found */
    unsigned n_warn;      /* warnings issued (may exceed what is kept) */
    char warn[GELOS_DIAG_MAX_WARN][256];
    unsigned n_kept;                          /* distinct texts kept in warn[] */
    unsigned warn_times[GELOS_DIAG_MAX_WARN]; /* issues of each kept text */
} gelos_diag;

/* Empty diagnostic: status OK, no location, no warnings. NULL is accepted. */
GELOS_API void gelos_diag_init(gelos_diag *d);

/* Record a failure and return `st`, so readers can write
 *   return gelos_diag_set(d, GELOS_ERR_FORMAT, path, line, col, -1, "...");
 * Any of line/col may be 0 and offset -1 when unknown. NULL d is accepted. */
GELOS_API gelos_status gelos_diag_set(gelos_diag *d, gelos_status st, const char *path,
                                      unsigned long line, unsigned long column, long long offset,
                                      const char *fmt, ...) GELOS_PRINTF(7, 8);
GELOS_API gelos_status gelos_diag_vset(gelos_diag *d, gelos_status st, const char *path,
                                       unsigned long line, unsigned long column, long long offset,
                                       const char *fmt, va_list ap) GELOS_PRINTF(7, 0);

/* Prefix the existing message with context ("take s1_u03: "), keeping the
 * location. Used when a lower layer's error passes up through a higher one. */
GELOS_API void gelos_diag_prefix(gelos_diag *d, const char *fmt, ...) GELOS_PRINTF(2, 3);

/* Append a non-fatal warning. A text equal to one already kept counts as a
 * repeat of it (warn_times) rather than taking a new slot. */
GELOS_API void gelos_diag_warn(gelos_diag *d, const char *fmt, ...) GELOS_PRINTF(2, 3);

/* Copy the warnings of `from` into `to` (repeats added up, the count of
 * those that did not fit kept in n_warn). Either may be NULL. */
GELOS_API void gelos_diag_take_warnings(gelos_diag *to, const gelos_diag *from);

/* "path:line:col: message", "path: byte N: message" or "path: message" into
 * buf (always NUL-terminated when n > 0). Returns the length it needed. */
GELOS_API size_t gelos_diag_format(const gelos_diag *d, char *buf, size_t n);

/* ---- allocation ---------------------------------------------------------
 * Every allocation of gelos goes through one hook, so tests can make the
 * k-th allocation fail and check that nothing leaks or crashes. */

typedef struct gelos_allocator {
    void *(*malloc_fn)(size_t size, void *ud);
    void *(*realloc_fn)(void *ptr, size_t size, void *ud);
    void (*free_fn)(void *ptr, void *ud);
    void *ud;
} gelos_allocator;

/* Install `a` (copied) for the whole process; NULL restores malloc/free.
 * Not thread-safe: call before any other gelos function. */
GELOS_API void gelos_set_allocator(const gelos_allocator *a);

GELOS_API void *gelos_malloc(size_t size);
/* count*size bytes, zeroed; NULL on overflow or failure. */
GELOS_API void *gelos_calloc(size_t count, size_t size);
/* count*size bytes, not zeroed; NULL on overflow or failure. */
GELOS_API void *gelos_mallocarray(size_t count, size_t size);
/* Resize to count*size; on failure the old block is untouched and NULL returned. */
GELOS_API void *gelos_reallocarray(void *ptr, size_t count, size_t size);
/* Room for `need` elements of `size` bytes in the growable array v of
 * *cap elements: when need > *cap, v grows to max(first, 2 * *cap, need)
 * elements (doubling, so n pushes cost O(n)). Returns the array (moved or
 * not) with *cap updated, or NULL on overflow or failure with v and *cap
 * untouched; the caller keeps its own count. v may be NULL with *cap 0. */
GELOS_API void *gelos_grow(void *v, size_t *cap, size_t need, size_t size, size_t first);
GELOS_API void gelos_free(void *ptr);
GELOS_API char *gelos_strdup(const char *s);
GELOS_API char *gelos_strndup(const char *s, size_t n);
/* printf into a fresh string, NULL on failure. Formats in the C locale
 * like gelos_snprintf_c. */
GELOS_API char *gelos_asprintf(const char *fmt, ...) GELOS_PRINTF(1, 2);

/* printf in the C locale whatever setlocale() the host program made ('.' in
 * every %f, %g and %e; no other locale text), affecting no other thread: for
 * reports, titles and messages. A number meant to be read back goes through
 * gelos_fmt_double (gelos_text.h) instead. Return what vsnprintf / vfprintf
 * return. Diagnostics (gelos_diag_set and friends) are formatted this way. */
GELOS_API int gelos_vsnprintf_c(char *buf, size_t n, const char *fmt, va_list ap)
    GELOS_PRINTF(3, 0);
GELOS_API int gelos_snprintf_c(char *buf, size_t n, const char *fmt, ...) GELOS_PRINTF(3, 4);
GELOS_API int gelos_vfprintf_c(FILE *f, const char *fmt, va_list ap) GELOS_PRINTF(2, 0);
GELOS_API int gelos_fprintf_c(FILE *f, const char *fmt, ...) GELOS_PRINTF(2, 3);

/* a*b into *out; returns 1 on overflow (then *out is untouched), else 0. */
static inline int gelos_mul_overflow(size_t a, size_t b, size_t *out)
{
    if (a != 0 && b > SIZE_MAX / a)
        return 1;
    *out = a * b;
    return 0;
}

static inline int gelos_add_overflow(size_t a, size_t b, size_t *out)
{
    if (b > SIZE_MAX - a)
        return 1;
    *out = a + b;
    return 0;
}

/* qsort that accepts an empty array with a NULL base (qsort itself must
 * not be given NULL, even for zero elements). */
static inline void gelos_sort(void *base, size_t n, size_t size,
                              int (*cmp)(const void *, const void *))
{
    if (n > 1)
        qsort(base, n, size, cmp);
}

/* Ascending order of doubles (NaN are not expected: callers sort finite
 * values), for gelos_sort_doubles. */
static inline int gelos_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Sort v[n] ascending. */
static inline void gelos_sort_doubles(double *v, size_t n)
{
    gelos_sort(v, n, sizeof *v, gelos_cmp_double);
}

/* ---- byte sources: the three doors of every reader ----------------------
 * A reader takes a gelos_src and so reads a path, an open FILE* or a block
 * of memory through one code path. Sources are seekable; a FILE* that cannot
 * seek (a pipe) is read into memory first. */

typedef struct gelos_src gelos_src;

/* Open `path` for reading. Fails with GELOS_ERR_NOT_FOUND / GELOS_ERR_IO. */
GELOS_API gelos_status gelos_src_open_path(gelos_src **out, const char *path, gelos_diag *d);
/* Read from `f` (not closed by gelos_src_close). `name` is used in
 * diagnostics and may be NULL ("<stream>"). */
GELOS_API gelos_status gelos_src_open_file(gelos_src **out, FILE *f, const char *name,
                                           gelos_diag *d);
/* Read `n` bytes at `data`, which must outlive the source (not copied). */
GELOS_API gelos_status gelos_src_open_mem(gelos_src **out, const void *data, size_t n,
                                          const char *name, gelos_diag *d);
GELOS_API void gelos_src_close(gelos_src *s);

/* Read up to n bytes; returns how many were read (short at the end or on an
 * error; gelos_src_error() tells which). */
GELOS_API size_t gelos_src_read(gelos_src *s, void *buf, size_t n);
GELOS_API gelos_status gelos_src_seek(gelos_src *s, uint64_t offset);
GELOS_API uint64_t gelos_src_tell(const gelos_src *s);
/* Total size in bytes. */
GELOS_API uint64_t gelos_src_size(const gelos_src *s);
GELOS_API int gelos_src_error(const gelos_src *s);
GELOS_API const char *gelos_src_name(const gelos_src *s);
/* For memory sources and after a pipe was slurped: the whole content, or
 * NULL for file-backed sources. */
GELOS_API const unsigned char *gelos_src_data(const gelos_src *s);

/* Read one line (without its LF or CRLF) into a buffer owned by the source,
 * valid until the next call. Returns 1 and sets *line, *len; 0 at the end of
 * input; -1 on an allocation or read failure. A NUL inside a line is kept. */
GELOS_API int gelos_src_getline(gelos_src *s, const char **line, size_t *len);

/* The path, FILE* and memory doors of a reader written once over its
 * gelos_src function: `fn(src, out, d)` reads into `out`. The source is
 * opened (failures reported in d) and closed here; a reader's door is
 *
 *   gelos_status gelos_x_read_path(const char *path, gelos_x *x, gelos_diag *d)
 *   { gelos_x_init(x); return gelos_read_path(path, x_read_src, x, d); }
 *
 * with x_read_src a static adapter of the reader's own type. */
typedef gelos_status (*gelos_read_fn)(gelos_src *s, void *out, gelos_diag *d);
GELOS_API gelos_status gelos_read_path(const char *path, gelos_read_fn fn, void *out,
                                       gelos_diag *d);
GELOS_API gelos_status gelos_read_file(FILE *f, const char *name, gelos_read_fn fn, void *out,
                                       gelos_diag *d);
GELOS_API gelos_status gelos_read_mem(const void *data, size_t n, const char *name,
                                      gelos_read_fn fn, void *out, gelos_diag *d);

/* The three doors of a reader of `type` written once: defines
 * PREFIX_read_path(path, x, d), PREFIX_read_file(f, name, x, d) and
 * PREFIX_read_mem(data, n, name, x, d), each zeroing *x and running
 * fn(src, x, d) (a gelos_read_fn) on the opened source. For use in the
 * reader's .c file (it needs <string.h>); the doors' contracts are the
 * reader's, in its header. */
#define GELOS_READER_DOORS(prefix, type, fn)                                                       \
    gelos_status prefix##_read_path(const char *path, type *x, gelos_diag *d)                      \
    {                                                                                              \
        memset(x, 0, sizeof *x);                                                                   \
        return gelos_read_path(path, fn, x, d);                                                    \
    }                                                                                              \
    gelos_status prefix##_read_file(FILE *f, const char *name, type *x, gelos_diag *d)             \
    {                                                                                              \
        memset(x, 0, sizeof *x);                                                                   \
        return gelos_read_file(f, name, fn, x, d);                                                 \
    }                                                                                              \
    gelos_status prefix##_read_mem(const void *data, size_t n, const char *name, type *x,          \
                                   gelos_diag *d)                                                  \
    {                                                                                              \
        memset(x, 0, sizeof *x);                                                                   \
        return gelos_read_mem(data, n, name, fn, x, d);                                            \
    }

/* The three doors of a reader that takes options of `opts_type`, written
 * once: as GELOS_READER_DOORS, with the options after the source's own
 * arguments, PREFIX_read_path(path, o, x, d), PREFIX_read_file(f, name, o,
 * x, d) and PREFIX_read_mem(data, n, name, o, x, d), each zeroing *x and
 * running fn(src, o, x, d) on the opened source, `o` as given (NULL too:
 * fn picks the defaults). */
#define GELOS_READER_DOORS_OPTS(prefix, type, opts_type, fn)                                       \
    typedef struct prefix##_doors {                                                                \
        const opts_type *o;                                                                        \
        type *x;                                                                                   \
    } prefix##_doors;                                                                              \
    static gelos_status prefix##_doors_read(gelos_src *s, void *out, gelos_diag *d)                \
    {                                                                                              \
        prefix##_doors *a = out;                                                                   \
        return fn(s, a->o, a->x, d);                                                               \
    }                                                                                              \
    gelos_status prefix##_read_path(const char *path, const opts_type *o, type *x, gelos_diag *d)  \
    {                                                                                              \
        prefix##_doors a = {o, x};                                                                 \
        memset(x, 0, sizeof *x);                                                                   \
        return gelos_read_path(path, prefix##_doors_read, &a, d);                                  \
    }                                                                                              \
    gelos_status prefix##_read_file(FILE *f, const char *name, const opts_type *o, type *x,        \
                                    gelos_diag *d)                                                 \
    {                                                                                              \
        prefix##_doors a = {o, x};                                                                 \
        memset(x, 0, sizeof *x);                                                                   \
        return gelos_read_file(f, name, prefix##_doors_read, &a, d);                               \
    }                                                                                              \
    gelos_status prefix##_read_mem(const void *data, size_t n, const char *name,                   \
                                   const opts_type *o, type *x, gelos_diag *d)                     \
    {                                                                                              \
        prefix##_doors a = {o, x};                                                                 \
        memset(x, 0, sizeof *x);                                                                   \
        return gelos_read_mem(data, n, name, prefix##_doors_read, &a, d);                          \
    }

/* The rest of source s, whole, for readers that parse a buffer: *data and
 * *n point at it (into the source's memory, or into a fresh NUL-terminated
 * copy in *owned, which the caller frees with gelos_free; *owned is NULL
 * otherwise). GELOS_ERR_RANGE when it is longer than max bytes (`what`
 * names the file's kind in the message), GELOS_ERR_NOMEM, GELOS_ERR_IO. */
GELOS_API gelos_status gelos_src_whole(gelos_src *s, size_t max, const char *what,
                                       const unsigned char **data, size_t *n, unsigned char **owned,
                                       gelos_diag *d);

/* ---- atomic output ------------------------------------------------------
 * Every writer writes to "<path>.tmp-<pid>-XXXXXX" in the destination folder and
 * renames it over <path> only when everything succeeded, so a failed or
 * interrupted write never leaves a half-written file nor destroys the old
 * one. */

typedef struct gelos_afile gelos_afile;

GELOS_API gelos_status gelos_afile_open(gelos_afile **out, const char *path, gelos_diag *d);
/* The stream to write to; valid until commit or abort. */
GELOS_API FILE *gelos_afile_stream(gelos_afile *af);
/* Flush, sync, close and rename into place; frees af whatever happens. On
 * failure the temporary file is removed and the old file left intact. */
GELOS_API gelos_status gelos_afile_commit(gelos_afile *af, gelos_diag *d);
/* Close and remove the temporary file; frees af. NULL is accepted. */
GELOS_API void gelos_afile_abort(gelos_afile *af);

/* Run `fn` on the stream of an atomic file for `path` and commit it when
 * `fn` returns GELOS_OK; otherwise the temporary file is removed and fn's
 * status returned, with `path` as the diagnostic's file. Every writer's path
 * variant is this call around its FILE* variant. */
typedef gelos_status (*gelos_write_fn)(FILE *f, const void *ctx, gelos_diag *d);
GELOS_API gelos_status gelos_write_atomic(const char *path, gelos_write_fn fn, const void *ctx,
                                          gelos_diag *d);

/* GELOS_ERR_IO when `path` exists with no write permission for anyone
 * (chmod 444): renaming over it would replace it regardless, so a writer of
 * a file the user protects this way asks first. GELOS_OK otherwise. */
GELOS_API gelos_status gelos_afile_check_writable(const char *path, gelos_diag *d);

/* Write `n` bytes to `path` atomically. */
GELOS_API gelos_status gelos_write_file_atomic(const char *path, const void *data, size_t n,
                                               gelos_diag *d);

/* Create a folder and its parents (mkdir -p). */
GELOS_API gelos_status gelos_mkdirs(const char *path, gelos_diag *d);

/* The entries of folder `dir` whose names end in `suffix` (hidden ones,
 * starting with '.', left out), the suffix cut off, sorted bytewise:
 * *names is a fresh array of *n fresh strings (gelos_list_free). A folder
 * that does not exist holds nothing (GELOS_OK, *n = 0); GELOS_ERR_NOMEM. */
GELOS_API gelos_status gelos_list_names(const char *dir, const char *suffix, char ***names,
                                        size_t *n);
GELOS_API void gelos_list_free(char **names, size_t n);

/* The 64-bit FNV-1a hash of the bytes of file `path` (what the corpus
 * records of the files a stage read): GELOS_ERR_NOT_FOUND when there is no
 * such file, GELOS_ERR_IO on a read error (d says which). */
GELOS_API gelos_status gelos_file_fnv1a(const char *path, uint64_t *hash, gelos_diag *d);

/* ---- progress -----------------------------------------------------------
 * Long calls take an optional progress callback; returning non-zero cancels
 * the call with GELOS_ERR_CANCELLED. `done` <= `total`. */
typedef int (*gelos_progress_fn)(void *ud, const char *what, size_t done, size_t total);

#ifdef __cplusplus
}
#endif
#endif
