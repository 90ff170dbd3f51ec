/* gelos — HTS question files and model lists. Spec: io/hts_question.c.
 *
 * A question file (HHEd's and hts_engine's "QS" lines) names sets of
 * context-label patterns for decision-tree clustering:
 *
 *   QS "C-osc" { "*-osc+*" }
 *   QS "Num-Osc<=3" { "*@*_1","*@*_2","*@*_3" }
 *
 * A list file holds one model name (a mono or full-context label) per line.
 * Both are plain structs the caller owns.
 */
#ifndef GELOS_HTS_H
#define GELOS_HTS_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gelos_hts_question {
    char *name;      /* owned, no '"' nor blank */
    size_t n;        /* patterns */
    char **patterns; /* owned, no '"', ',', '}' nor blank */
} gelos_hts_question;

typedef struct gelos_hts_qset {
    size_t n, cap;
    gelos_hts_question *q; /* owned */
} gelos_hts_qset;

GELOS_API void gelos_hts_qset_init(gelos_hts_qset *qs);
GELOS_API void gelos_hts_qset_free(gelos_hts_qset *qs);
/* Append a question with n patterns (copied). GELOS_ERR_INVALID when a
 * name or pattern holds a character the parsers cannot take, or n == 0. */
GELOS_API gelos_status gelos_hts_qset_add(gelos_hts_qset *qs, const char *name,
                                          const char *const *patterns, size_t n);

/* 1 when `label` matches the HTK pattern: '*' any run of characters
 * (possibly empty), '?' exactly one, everything else itself. */
GELOS_API int gelos_hts_pattern_match(const char *pattern, const char *label);
/* 1 when any pattern of q matches. */
GELOS_API int gelos_hts_question_match(const gelos_hts_question *q, const char *label);

/* Read a question file: "QS name { pat, pat }" with name and patterns
 * quoted or not, blank lines and lines of other commands skipped, a
 * question may run over several lines. Errors give line:column.
 * `qs` is overwritten; on failure it is left empty. */
GELOS_API gelos_status gelos_hts_qset_read_src(gelos_src *s, gelos_hts_qset *qs, gelos_diag *d);
GELOS_API gelos_status gelos_hts_qset_read_path(const char *path, gelos_hts_qset *qs,
                                                gelos_diag *d);
GELOS_API gelos_status gelos_hts_qset_read_file(FILE *f, const char *name, gelos_hts_qset *qs,
                                                gelos_diag *d);
GELOS_API gelos_status gelos_hts_qset_read_mem(const void *data, size_t n, const char *name,
                                               gelos_hts_qset *qs, gelos_diag *d);
/* One line per question, `QS "name" { "p1","p2" }` (the form both HHEd and
 * hts_engine's tree parser take). The path variant writes atomically. */
GELOS_API gelos_status gelos_hts_qset_write_file(FILE *f, const gelos_hts_qset *qs, gelos_diag *d);
GELOS_API gelos_status gelos_hts_qset_write_path(const char *path, const gelos_hts_qset *qs,
                                                 gelos_diag *d);

/* Model lists: one non-blank name per line (duplicates are the caller's
 * business: HHEd wants each model once). */
GELOS_API gelos_status gelos_hts_list_write_path(const char *path, const char *const *names,
                                                 size_t n, gelos_diag *d);
/* Read a list: *names is a fresh array of *n fresh strings (free each and
 * the array with gelos_free); blank lines skipped. */
GELOS_API gelos_status gelos_hts_list_read_path(const char *path, char ***names, size_t *n,
                                                gelos_diag *d);
GELOS_API gelos_status gelos_hts_list_read_mem(const void *data, size_t size, const char *name,
                                               char ***names, size_t *n, gelos_diag *d);
GELOS_API gelos_status gelos_hts_list_read_file(FILE *f, const char *name, char ***names, size_t *n,
                                                gelos_diag *d);

/* HTS window file for dynamic features: "<n> c1 c2 ... cn" on one line
 * (as the HTS demo's data/win/mgc.win1, ...). */
GELOS_API gelos_status gelos_hts_win_write_path(const char *path, const double *coef, size_t n,
                                                gelos_diag *d);
/* Read a window file: up to `max` coefficients into coef, their count in
 * *n (odd, >= 1). GELOS_ERR_FORMAT with path:line:col when the count or a
 * coefficient is not a number, the count is even, above max or larger
 * than the numbers given, or anything follows them. */
GELOS_API gelos_status gelos_hts_win_read_src(gelos_src *src, double *coef, size_t max, size_t *n,
                                              gelos_diag *d);
GELOS_API gelos_status gelos_hts_win_read_path(const char *path, double *coef, size_t max,
                                               size_t *n, gelos_diag *d);
GELOS_API gelos_status gelos_hts_win_read_mem(const void *data, size_t size, const char *name,
                                              double *coef, size_t max, size_t *n, gelos_diag *d);
GELOS_API gelos_status gelos_hts_win_read_file(FILE *f, const char *name, double *coef, size_t max,
                                               size_t *n, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
