/* gelos — marker sets: which captured markers are the face and which the
 * head, and the labels capture software gives them.
 *
 * A marker-set file is UTF-8 text, one statement per line, '#' to the end
 * of a line is a comment, words are separated by blanks:
 *
 *   markerset NAME                  the set's name (first statement)
 *   rigid_body NAME                 Motive rigid body that carries the head pose
 *   face NAME [ALIAS ...]           a face marker, in model order
 *   head NAME [ALIAS ...] [@ X Y Z] a head marker; optional position (mm)
 *                                   in the head frame
 *
 * A capture label matches a marker when it equals the marker's NAME or one
 * of its ALIASes, ignoring ASCII case, either whole or after the last ':'
 * (Motive and Vicon prefix labels with an asset or subject name:
 * "Face:LipUpper", "boite:gauche_ext"). An ALIAS may hold the wildcards '*'
 * (any run) and '?' (one byte): "*LipUpper", "section10-2".
 *
 * gelos ships two sets (ingest/markersets/): "avlasyn33", the paper's 33
 * face markers plus a 4-marker headband (the sample corpus uses it), and
 * "arena-facial", the NaturalPoint ARENA facial template (31 face markers,
 * 6 head markers) of the C3D sample Facial-Sing.
 */
#ifndef GELOS_MARKERSET_H
#define GELOS_MARKERSET_H

#include "gelos_take.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gelos_marker_def {
    char *name;
    size_t n_alias;
    char **alias;
    int has_ref; /* head markers: ref holds the head-frame position */
    double ref[3];
} gelos_marker_def;

typedef struct gelos_markerset {
    char *name;
    char *rigid_body; /* NULL: the first rigid body of a Motive file */
    size_t n_face;
    gelos_marker_def *face;
    size_t n_head;
    gelos_marker_def *head;
} gelos_markerset;

/* Parse a marker-set file (three doors). Errors give line:column. */
GELOS_API gelos_status gelos_markerset_read_path(const char *path, gelos_markerset *ms,
                                                 gelos_diag *d);
GELOS_API gelos_status gelos_markerset_read_file(FILE *f, const char *name, gelos_markerset *ms,
                                                 gelos_diag *d);
GELOS_API gelos_status gelos_markerset_read_mem(const void *data, size_t n, const char *name,
                                                gelos_markerset *ms, gelos_diag *d);
/* One of the shipped sets by name ("avlasyn33", "arena-facial"), or a path. */
GELOS_API gelos_status gelos_markerset_load(const char *name_or_path, gelos_markerset *ms,
                                            gelos_diag *d);
/* Text of a shipped set, or NULL. */
GELOS_API const char *gelos_markerset_builtin(const char *name);
GELOS_API void gelos_markerset_free(gelos_markerset *ms);

/* 1 when `label` matches marker `def` (rules above). */
GELOS_API int gelos_markerset_match(const gelos_marker_def *def, const char *label);

/* Map a take's markers onto the set: face_idx[i] / head_idx[j] receive the
 * take's marker index of face marker i / head marker j (arrays of n_face /
 * n_head entries), -1 when absent. A face marker matched by no label, or
 * matched twice, is an error that lists every such marker and the labels
 * left unmapped. Missing head markers are allowed (head_idx -1) — the head
 * pose may come from a rigid body. */
GELOS_API gelos_status gelos_markerset_map(const gelos_markerset *ms, const gelos_take *t,
                                           long *face_idx, long *head_idx, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
