/* gelos — marker data published as plain columns (reader): one header line
 * of column names, then one line of numbers per frame, as pandas, R, MATLAB
 * and many face-capture data sets write them:
 *
 *   frame,time,LipUpper_x,LipUpper_y,LipUpper_z,...      (Name_x)
 *   Frame  Time  LipUpper.X  LipUpper.Y  LipUpper.Z ...  (Name.X)
 *   time;LipUpper X;LipUpper Y;LipUpper Z                (Name X)
 *
 * Units, rate and the missing-value token are not in such files, so they
 * come from options (gelos_columns_opts, or the text form that the CLI's
 * --columns takes, see gelos_columns_opts_parse). Details in
 * io/columns.c. */
#ifndef GELOS_COLUMNS_H
#define GELOS_COLUMNS_H

#include "gelos_take.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gelos_columns_opts {
    double rate;          /* frames per second; 0: from the time column's steps */
    double unit_mm;       /* millimetres per file unit (1 mm, 10 cm, 1000 m) */
    char missing[32];     /* a missing value besides an empty cell and NaN */
    char delim;           /* ',', '\t', ';'; 0: the header line's (tab, else ';'
                           * if it has no comma, else ',') */
    char time_column[64]; /* the time column's name; "": "time", "t", "time (s)",
                           * ... (any name starting with "time"), case ignored */
} gelos_columns_opts;

/* Defaults: rate from the time column, mm, "NA", delimiter and time column
 * found in the header. */
GELOS_API void gelos_columns_opts_default(gelos_columns_opts *o);

/* Options from text, comma-separated key=value items, the defaults for
 * what is not given:
 *   rate=HZ  units=mm|cm|m  missing=TOKEN  delim=comma|tab|semicolon
 *   time=COLUMN
 * e.g. "rate=120,units=m,missing=NA". "" gives the defaults.
 * Errors: GELOS_ERR_FORMAT naming the item (d->column is its position). */
GELOS_API gelos_status gelos_columns_opts_parse(const char *spec, gelos_columns_opts *o,
                                                gelos_diag *d);

/* Read a column file as a take. A coordinate column's name is
 * <marker><sep><axis> with sep '_', '.' or ' ' and axis x/y/z or X/Y/Z; X,
 * Y and Z of a marker must be adjacent in that order. A column named frame
 * (or frame#) is skipped; the time column gives the start time and, without
 * opts->rate, the rate (1 / the median step); other columns are ignored
 * with a warning. Lines starting with '#' and blank lines are skipped. An
 * empty cell, NaN or opts->missing is missing; a sample is present only
 * when its three axes are. NULL opts = defaults. `t` is overwritten.
 * Errors: GELOS_ERR_FORMAT with path:line:col (no coordinate columns, a
 * cell that is not a number, no rate); GELOS_ERR_NOMEM; the path door's
 * GELOS_ERR_NOT_FOUND / GELOS_ERR_IO. */
GELOS_API gelos_status gelos_columns_read_path(const char *path, const gelos_columns_opts *o,
                                               gelos_take *t, gelos_diag *d);
GELOS_API gelos_status gelos_columns_read_file(FILE *f, const char *name,
                                               const gelos_columns_opts *o, gelos_take *t,
                                               gelos_diag *d);
GELOS_API gelos_status gelos_columns_read_mem(const void *data, size_t n, const char *name,
                                              const gelos_columns_opts *o, gelos_take *t,
                                              gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
