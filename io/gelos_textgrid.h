/* gelos — Praat TextGrid files. Spec: io/textgrid.c.
 *
 * A TextGrid holds tiers over one time domain [xmin, xmax] (seconds):
 * interval tiers (consecutive labelled intervals covering the domain) and
 * point tiers (Praat's "TextTier": labelled instants). gelos writes the
 * long text format, UTF-8 without a byte order mark, and reads the long and
 * short text formats in UTF-8 (with or without BOM) and UTF-16 with a BOM
 * (what Praat writes when a label is not ASCII).
 *
 * gelos_textgrid is a plain struct the caller owns; build one with
 * gelos_textgrid_init / _add_tier / _add_interval / _add_point and release it
 * with gelos_textgrid_free.
 */
#ifndef GELOS_TEXTGRID_H
#define GELOS_TEXTGRID_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gelos_tg_item {
    double xmin, xmax; /* interval; for a point xmin == xmax == its time */
    char *text;        /* owned UTF-8, may be "" */
} gelos_tg_item;

typedef struct gelos_tg_tier {
    char *name;   /* owned */
    int is_point; /* 1: TextTier (points), 0: IntervalTier */
    double xmin, xmax;
    size_t n, cap;
    gelos_tg_item *items; /* owned, in time order */
} gelos_tg_tier;

typedef struct gelos_textgrid {
    double xmin, xmax;
    size_t n_tiers, cap;
    gelos_tg_tier *tiers; /* owned */
} gelos_textgrid;

/* Empty grid over [xmin, xmax] (no allocation). */
GELOS_API void gelos_textgrid_init(gelos_textgrid *tg, double xmin, double xmax);
/* Release everything and zero the struct. NULL is accepted. */
GELOS_API void gelos_textgrid_free(gelos_textgrid *tg);

/* Append an empty tier named `name` spanning the grid's domain; *index
 * (may be NULL) receives its position. */
GELOS_API gelos_status gelos_textgrid_add_tier(gelos_textgrid *tg, const char *name, int is_point,
                                               size_t *index);
/* Append an interval / a point to tier `tier` (text copied; NULL = "").
 * GELOS_ERR_INVALID when the tier kind differs, xmin >= xmax, or the item
 * does not start where the previous one ends (intervals) / is earlier than
 * the previous point. */
GELOS_API gelos_status gelos_textgrid_add_interval(gelos_textgrid *tg, size_t tier, double xmin,
                                                   double xmax, const char *text);
GELOS_API gelos_status gelos_textgrid_add_point(gelos_textgrid *tg, size_t tier, double time,
                                                const char *text);

/* Index of the first tier named `name`, or -1. */
GELOS_API long gelos_textgrid_find_tier(const gelos_textgrid *tg, const char *name);

/* Check what Praat requires: finite domain with xmin < xmax, each tier
 * inside the grid; intervals contiguous from the tier's xmin to its xmax,
 * each of positive length; points inside the tier in increasing time. */
GELOS_API gelos_status gelos_textgrid_validate(const gelos_textgrid *tg, gelos_diag *d);

/* The three doors. Errors give line:column of the offending token (in
 * the UTF-8 text after any UTF-16 conversion) with what was expected:
 * GELOS_ERR_FORMAT for a file that is not a text TextGrid or breaks its
 * grammar, GELOS_ERR_TRUNCATED when it ends early, GELOS_ERR_UNSUPPORTED
 * for Praat's binary format. Structural problems (gaps between intervals)
 * are reported by gelos_textgrid_validate, which the readers call.
 * `tg` is overwritten; on failure it is left empty. */
GELOS_API gelos_status gelos_textgrid_read_src(gelos_src *s, gelos_textgrid *tg, gelos_diag *d);
GELOS_API gelos_status gelos_textgrid_read_path(const char *path, gelos_textgrid *tg,
                                                gelos_diag *d);
GELOS_API gelos_status gelos_textgrid_read_file(FILE *f, const char *name, gelos_textgrid *tg,
                                                gelos_diag *d);
GELOS_API gelos_status gelos_textgrid_read_mem(const void *data, size_t n, const char *name,
                                               gelos_textgrid *tg, gelos_diag *d);

/* Write the long text format (Praat's "Save as text file"), numbers with
 * up to 17 significant digits so they read back exactly. The grid is
 * validated first. The path variant writes atomically. */
GELOS_API gelos_status gelos_textgrid_write_file(FILE *f, const gelos_textgrid *tg, gelos_diag *d);
GELOS_API gelos_status gelos_textgrid_write_path(const char *path, const gelos_textgrid *tg,
                                                 gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
