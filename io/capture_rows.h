/* gelos — the rows of a plain-column capture (TRC, QTM TSV, generic
 * columns) and their conversion to a take. Internal to io/: each of those
 * readers parses its own header, stores one row per frame here, and hands
 * the rows to capture_rows_to_take, so the three agree on what a missing
 * sample, a marker name and the start time are. */
#ifndef GELOS_CAPTURE_ROWS_H
#define GELOS_CAPTURE_ROWS_H

#include "gelos_take.h"
#include "gelos_text.h"

typedef struct capture_rows {
    size_t n_markers;
    char **names; /* [n_markers] owned, as written (trimmed later) */
    size_t n_rows, cap;
    double *xyz;      /* [n_rows][n_markers][3] in file units, NaN when missing */
    double *time;     /* [n_rows] seconds as written, NaN when the file has none */
    size_t n_partial; /* samples with one or two of X, Y, Z empty (made missing) */
} capture_rows;

/* Empty rows for n_markers markers with NULL names. GELOS_ERR_NOMEM,
 * GELOS_ERR_OVERFLOW. */
gelos_status capture_rows_init(capture_rows *r, size_t n_markers);
void capture_rows_free(capture_rows *r);

/* Append a row (all NaN) and return its coordinates, or NULL when out of
 * memory. *time is set to NaN. */
double *capture_rows_add(capture_rows *r);

/* A cell as a coordinate: blank (empty or spaces only) or equal to
 * `missing` (may be NULL) gives NaN and 0; a number gives it and 0; anything
 * else GELOS_TEXT_SYNTAX / GELOS_TEXT_RANGE. */
int capture_cell_value(gelos_span cell, const char *missing, double *out);

/* The take of the rows: coordinates times unit_mm, a sample present only
 * when its three axes are; names trimmed of blanks, an empty one becoming
 * "Marker N" and a repeated one getting " (2)", " (3)", ...; rate `rate`;
 * start time the first row's time (0 without a time column). `t` is
 * overwritten. GELOS_ERR_FORMAT no rows or a rate that is not positive,
 * GELOS_ERR_NOMEM. */
gelos_status capture_rows_to_take(const capture_rows *r, double rate, double unit_mm,
                                  const char *path, gelos_take *t, gelos_diag *d);

/* The rate implied by a time column: the median step between rows, 0 when
 * there is no usable time column. */
double capture_rows_rate_from_time(const capture_rows *r);

/* The cells of one line split at `delim`, without quoting (none of these
 * formats quotes; a name may hold a '"'). Spans point into the line. */
typedef struct capture_cells {
    gelos_span *v;
    size_t n, cap;
} capture_cells;

/* Split [line, line + len) into c (reused between lines). GELOS_ERR_NOMEM. */
gelos_status capture_split(capture_cells *c, const char *line, size_t len, char delim);
void capture_cells_free(capture_cells *c);

/* 1 when every cell is blank (an empty line, or separators only). */
int capture_cells_blank(const capture_cells *c);

/* Line by line through a source, as the TRC and QTM readers read: the
 * current line, its 1-based number and (with split_delim set) its cells. */
typedef struct capture_lines {
    gelos_src *src;
    gelos_diag *d;
    const char *name;
    const char *line;
    size_t len;
    unsigned long line_no;
    char split_delim; /* 0: lines are not split by capture_next_line */
    capture_cells cells;
} capture_lines;

/* 1 a line read (and split when split_delim is set), 0 the end of input,
 * -1 a read or memory failure, reported in r->d and *st. */
int capture_next_line(capture_lines *r, gelos_status *st);

/* 1-based column of a cell of the current line. */
unsigned long capture_col(const capture_lines *r, gelos_span cell);

/* The three doors of a take reader over one gelos_read_fn, `fn`, which reads
 * into the gelos_take * it is handed: defines PREFIX_read_path, _read_file
 * and _read_mem, each clearing the take first. */
#define CAPTURE_TAKE_DOORS(prefix, fn) GELOS_READER_DOORS(prefix, gelos_take, fn)

#endif
