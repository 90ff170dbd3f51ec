/* gelos — ELAN annotation files (EAF 3.0). Spec: io/eaf.c.
 *
 * An EAF document links media files and holds tiers of annotations whose
 * times come from a shared table of time slots (milliseconds). gelos
 * writes time-aligned tiers of one linguistic type and reads what it
 * writes and what ELAN saves: TIME_ORDER/TIME_SLOT (slots without a value
 * are placed between their valued neighbours), TIER with
 * ALIGNABLE_ANNOTATION and REF_ANNOTATION (a reference takes its
 * parent's times), MEDIA_DESCRIPTOR. Everything else ELAN writes
 * (linguistic types, constraints, vocabularies, properties) is skipped.
 *
 * gelos_eaf is a plain struct the caller owns; build one with
 * gelos_eaf_init / _add_media / _add_tier / _add_annotation and release it
 * with gelos_eaf_free.
 */
#ifndef GELOS_EAF_H
#define GELOS_EAF_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gelos_eaf_annotation {
    char *id;     /* ANNOTATION_ID, owned ("" when built; the writer numbers them) */
    double start; /* seconds */
    double end;   /* seconds */
    char *value;  /* owned UTF-8 */
} gelos_eaf_annotation;

typedef struct gelos_eaf_tier {
    char *id;     /* TIER_ID, owned */
    char *parent; /* PARENT_REF or NULL, owned */
    size_t n, cap;
    gelos_eaf_annotation *a; /* owned, in time order */
} gelos_eaf_tier;

typedef struct gelos_eaf_media {
    char *url;      /* MEDIA_URL (file:///...), owned */
    char *mime;     /* MIME_TYPE, owned */
    char *relative; /* RELATIVE_MEDIA_URL or NULL, owned */
} gelos_eaf_media;

typedef struct gelos_eaf {
    char *author; /* owned; "" by default */
    char *date;   /* xsd:dateTime, owned; the writer uses 1970-01-01T00:00:00+00:00 when NULL */
    size_t n_media;
    gelos_eaf_media *media;
    size_t n_tiers, cap;
    gelos_eaf_tier *tiers;
    size_t n_slots; /* read: time slots in the file (information) */
} gelos_eaf;

GELOS_API void gelos_eaf_init(gelos_eaf *e);
GELOS_API void gelos_eaf_free(gelos_eaf *e);

/* Link a media file: `path` is made a file:// URL (percent-encoded; it
 * should be absolute), `relative` (may be NULL) is written as
 * RELATIVE_MEDIA_URL as given ("./s1_u001.wav"). mime NULL = "audio/x-wav". */
GELOS_API gelos_status gelos_eaf_add_media(gelos_eaf *e, const char *path, const char *mime,
                                           const char *relative);
GELOS_API gelos_status gelos_eaf_add_tier(gelos_eaf *e, const char *id, size_t *index);
/* Annotation [start, end) seconds, start >= 0, end > start, not before the
 * previous annotation's end (GELOS_ERR_INVALID otherwise). */
GELOS_API gelos_status gelos_eaf_add_annotation(gelos_eaf *e, size_t tier, double start, double end,
                                                const char *value);
GELOS_API long gelos_eaf_find_tier(const gelos_eaf *e, const char *id);

/* The three doors. A small XML reader (elements, attributes in either
 * quote, character and entity references, comments, CDATA, processing
 * instructions; no DTD entities). Errors give line:column:
 * GELOS_ERR_FORMAT for malformed XML, a root that is not
 * ANNOTATION_DOCUMENT, an annotation naming an unknown time slot or
 * annotation; GELOS_ERR_UNSUPPORTED for TIME_UNITS other than
 * milliseconds. `e` is overwritten; on failure it is left empty.
 * Annotations keep the file's order within a tier. */
GELOS_API gelos_status gelos_eaf_read_src(gelos_src *s, gelos_eaf *e, gelos_diag *d);
GELOS_API gelos_status gelos_eaf_read_path(const char *path, gelos_eaf *e, gelos_diag *d);
GELOS_API gelos_status gelos_eaf_read_file(FILE *f, const char *name, gelos_eaf *e, gelos_diag *d);
GELOS_API gelos_status gelos_eaf_read_mem(const void *data, size_t n, const char *name,
                                          gelos_eaf *e, gelos_diag *d);

/* Write EAF 3.0 (the element order of EAFv3.0.xsd): times rounded to whole
 * milliseconds, one time slot per distinct time in increasing order,
 * annotations numbered a1, a2, ... The path variant writes atomically. */
GELOS_API gelos_status gelos_eaf_write_file(FILE *f, const gelos_eaf *e, gelos_diag *d);
GELOS_API gelos_status gelos_eaf_write_path(const char *path, const gelos_eaf *e, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
