/* gelos — HTK label files and master label files. Spec: io/htk_label.c.
 *
 * A label file is one segment per line, "start end label", times in units
 * of 100 ns (HTK's convention: 10 ms frame = 100000). A label file is a
 * plain struct the caller owns (gelos_htk_lab); release with
 * gelos_htk_lab_free. Labels are arbitrary non-blank strings, so HTS
 * full-context labels ("x^A-B+C=y@...") pass through untouched.
 */
#ifndef GELOS_HTK_H
#define GELOS_HTK_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* HTK time units per second. */
#define GELOS_HTK_UNITS_PER_SECOND 10000000LL

typedef struct gelos_htk_seg {
    long long start; /* 100 ns units; -1 when the line gave no times */
    long long end;   /* 100 ns units; -1 when the line gave no times */
    char *label;     /* owned, non-empty, no blanks */
    double score;    /* optional 4th field, 0 when absent */
    int has_score;
    unsigned long line; /* 1-based line it was read from, 0 when not read */
} gelos_htk_seg;

typedef struct gelos_htk_lab {
    size_t n;
    size_t cap;
    gelos_htk_seg *segs; /* owned */
} gelos_htk_lab;

/* Empty label list (no allocation). */
GELOS_API void gelos_htk_lab_init(gelos_htk_lab *lab);
/* Release the segments and zero the struct. NULL is accepted. */
GELOS_API void gelos_htk_lab_free(gelos_htk_lab *lab);

/* Append a segment; `label` is copied and must be non-empty with no blank
 * (GELOS_ERR_INVALID otherwise), start <= end unless both are -1. */
GELOS_API gelos_status gelos_htk_lab_add(gelos_htk_lab *lab, long long start, long long end,
                                         const char *label);

/* The three doors. Lines are "label", "start end label" or "start end label
 * score" (extra auxiliary fields after the score are ignored, with a
 * warning); blank lines are skipped. Multi-level files ("///") are
 * GELOS_ERR_UNSUPPORTED. Errors give line:column of the offending field:
 * GELOS_ERR_FORMAT for a field that is not a number or times that go
 * backwards within a line, GELOS_ERR_RANGE for a negative time. `lab` is
 * overwritten; on failure it is left empty. */
GELOS_API gelos_status gelos_htk_lab_read_src(gelos_src *s, gelos_htk_lab *lab, gelos_diag *d);
GELOS_API gelos_status gelos_htk_lab_read_path(const char *path, gelos_htk_lab *lab, gelos_diag *d);
GELOS_API gelos_status gelos_htk_lab_read_file(FILE *f, const char *name, gelos_htk_lab *lab,
                                               gelos_diag *d);
GELOS_API gelos_status gelos_htk_lab_read_mem(const void *data, size_t n, const char *name,
                                              gelos_htk_lab *lab, gelos_diag *d);

/* Check that the segments of a file `name` tile a take of `end` (100 ns
 * units) as a label file of its frames must: every segment timed, each
 * starting where the one before ended (not before its start: unsorted; not
 * before its end: overlap; not after it: gap) and the first at 0, none
 * ending past `end`, within `tol` (100 ns units, e.g. half a frame) each;
 * and, when `allowed` (NULL-terminated) is given, every label one of them.
 * GELOS_ERR_FORMAT at name:line of the first segment that does not, saying
 * what was expected and found; GELOS_OK otherwise. */
GELOS_API gelos_status gelos_htk_lab_check_tiling(const gelos_htk_lab *lab, const char *name,
                                                  long long end, long long tol,
                                                  const char *const *allowed, gelos_diag *d);

/* Write one "start end label\n" line per segment (only "label\n" when the
 * segment has no times). The path variant writes atomically. */
GELOS_API gelos_status gelos_htk_lab_write_file(FILE *f, const gelos_htk_lab *lab, gelos_diag *d);
GELOS_API gelos_status gelos_htk_lab_write_path(const char *path, const gelos_htk_lab *lab,
                                                gelos_diag *d);

/* Write a master label file: "#!MLF!#", then for each entry a quoted
 * pattern line ("*" "/" "<name>.lab", quoted), its segments, and a "." line. names and
 * labs are arrays of n entries. */
GELOS_API gelos_status gelos_htk_mlf_write_file(FILE *f, const char *const *names,
                                                const gelos_htk_lab *labs, size_t n, gelos_diag *d);
GELOS_API gelos_status gelos_htk_mlf_write_path(const char *path, const char *const *names,
                                                const gelos_htk_lab *labs, size_t n, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
