/* gelos — Qualisys Track Manager's TSV export of 3D marker data (reader).
 * Spec and the quirks of real files in io/qtm_tsv.c.
 *
 * QTM TSV is an export, not an interchange format: gelos reads it and
 * writes C3D, Motive CSV or TRC instead. */
#ifndef GELOS_QTM_H
#define GELOS_QTM_H

#include "gelos_take.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Read a QTM TSV 3D export as a take: the KEY<TAB>value header
 * (NO_OF_FRAMES, FREQUENCY, NO_OF_MARKERS, MARKER_NAMES, ...), with or
 * without the Frame/Time column-header row and columns; one frame per data
 * row, rate = FREQUENCY, start time = the first Time (0 without a Time
 * column), coordinates in mm (QTM's unit for 3D data; the file does not
 * say). A marker whose X, Y and Z are all empty, or all exactly 0 (how QTM
 * writes an unmeasured marker), is missing. EVENT lines become events.
 * Header key/values (except the name lists) are kept as metadata
 * "qtm.<KEY>". `t` is overwritten.
 * Errors: GELOS_ERR_FORMAT with path:line:col; GELOS_ERR_UNSUPPORTED for
 * an export without 3D data (DATA_INCLUDED 6D, 2D); GELOS_ERR_TRUNCATED;
 * GELOS_ERR_NOMEM; the path door's GELOS_ERR_NOT_FOUND / GELOS_ERR_IO. */
GELOS_API gelos_status gelos_qtm_read_path(const char *path, gelos_take *t, gelos_diag *d);
GELOS_API gelos_status gelos_qtm_read_file(FILE *f, const char *name, gelos_take *t, gelos_diag *d);
GELOS_API gelos_status gelos_qtm_read_mem(const void *data, size_t n, const char *name,
                                          gelos_take *t, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
