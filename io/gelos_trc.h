/* gelos — TRC marker files ("PathFileType 4 (X/Y/Z)"), the text format of
 * Motion Analysis Cortex that OpenSim, BTK and pyomeca read and write.
 * Reader and writer; spec and the quirks of real files in io/trc.c.
 *
 * The reader gives a take directly (markers in mm, lab frame as written:
 * no axis is swapped), the header's key/values as metadata "trc.<Key>". */
#ifndef GELOS_TRC_H
#define GELOS_TRC_H

#include "gelos_take.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Read a TRC file as a take: one frame per data row (the rows are counted;
 * the header's NumFrames is only checked, with a warning when it differs),
 * rate = DataRate (else CameraRate), start time = the first row's Time,
 * Units mm / cm / m converted to mm, an empty or blank cell a missing
 * sample, every present sample flagged OBSERVED. Marker names are trimmed
 * of leading and trailing blanks. `t` is overwritten.
 * Errors: GELOS_ERR_FORMAT (with path:line:col, what was expected and
 * found), GELOS_ERR_UNSUPPORTED (PathFileType other than 4, unknown Units),
 * GELOS_ERR_TRUNCATED, GELOS_ERR_NOMEM, GELOS_ERR_NOT_FOUND / GELOS_ERR_IO
 * from the path door. */
GELOS_API gelos_status gelos_trc_read_path(const char *path, gelos_take *t, gelos_diag *d);
GELOS_API gelos_status gelos_trc_read_file(FILE *f, const char *name, gelos_take *t, gelos_diag *d);
GELOS_API gelos_status gelos_trc_read_mem(const void *data, size_t n, const char *name,
                                          gelos_take *t, gelos_diag *d);

typedef struct gelos_trc_write_opts {
    int meters;            /* 1: Units "m"; 0: "mm" */
    const char *file_name; /* 4th cell of line 1, default "gelos" */
    int crlf;              /* 1: CRLF line ends (Cortex); 0: LF */
} gelos_trc_write_opts;

/* Write the markers of `t` (lab frame; head pose, flags and events are not
 * part of TRC) tab-separated: Frame# from 1, Time = start time + i / rate,
 * coordinates as the shortest text that reads back exactly, an empty cell
 * for every missing coordinate. NULL opts = defaults. A marker name holding
 * a tab, CR or LF is GELOS_ERR_INVALID. The path variant writes atomically. */
GELOS_API gelos_status gelos_trc_write_take_path(const char *path, const gelos_take *t,
                                                 const gelos_trc_write_opts *o, gelos_diag *d);
GELOS_API gelos_status gelos_trc_write_take_file(FILE *f, const gelos_take *t,
                                                 const gelos_trc_write_opts *o, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
