/* gelos — the neutral-face file CORPUS/clean/neutral.json: what clean
 * removed from every take, so generation can add it back. Reader and
 * writer: io/neutral.c.
 *
 *   {"generator": "gelos clean",
 *    "head_rotation_scale": s,        clean Euler angles = angles x s
 *    "translation_range_mm": r_t, "rotation_range_deg": r_r,
 *    "note": "...",
 *    "sessions": [{"id": "s1", "take": "s1_u003", "frame": 411,
 *                  "automatic": true, "score_mm": 3.78 (automatic only),
 *                  "head_rotation_scale": s,
 *                  "head_position_mm": [x, y, z],
 *                  "face": [{"name": "ForeheadL", "position_mm": [x, y, z]}, ...]}, ...]}
 *
 * clean face = face - neutral face (head frame); clean head translation =
 * translation - neutral head position; clean Euler angles = angles x
 * head_rotation_scale (not re-centred). Positions are written with 9
 * significant digits (what clean has always written), the scales with 17.
 */
#ifndef GELOS_NEUTRAL_H
#define GELOS_NEUTRAL_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One session's neutral. The reader owns every pointer (released by
 * gelos_neutral_file_free); a writer's caller may lend its own. */
typedef struct gelos_neutral_session {
    char *id;   /* session id */
    char *take; /* utterance holding the neutral frame */
    long frame;
    int automatic; /* chosen by gelos (score_mm then meaningful) */
    double score_mm;
    double head_rotation_scale;
    double head_pos[3]; /* mm */
    size_t n_markers;
    char **names; /* [n_markers] face marker names */
    double *face; /* [n_markers][3] mm, head frame */
} gelos_neutral_session;

typedef struct gelos_neutral_file {
    double head_rotation_scale;
    double translation_range_mm, rotation_range_deg;
    size_t n_sessions;
    gelos_neutral_session *sessions; /* [n_sessions] */
} gelos_neutral_file;

/* Release what a reader filled and zero the struct; NULL accepted. */
GELOS_API void gelos_neutral_file_free(gelos_neutral_file *f);

/* The session named id (NULL or "": the first), or NULL. */
GELOS_API const gelos_neutral_session *gelos_neutral_file_session(const gelos_neutral_file *f,
                                                                  const char *id);

/* Write the file (format above). The path variant is atomic. */
GELOS_API gelos_status gelos_neutral_file_write_file(FILE *fp, const gelos_neutral_file *f,
                                                     gelos_diag *d);
GELOS_API gelos_status gelos_neutral_file_write_path(const char *path, const gelos_neutral_file *f,
                                                     gelos_diag *d);

/* The three doors. `f` is overwritten and left empty on failure; errors
 * name path:line:col of the member missing or wrong: a positive finite
 * head_rotation_scale, at least one session, every session with an id,
 * three finite head_position_mm, at least one face marker, each with a
 * name and three finite position_mm, and every session the same marker
 * names. */
GELOS_API gelos_status gelos_neutral_file_read_src(gelos_src *s, gelos_neutral_file *f,
                                                   gelos_diag *d);
GELOS_API gelos_status gelos_neutral_file_read_path(const char *path, gelos_neutral_file *f,
                                                    gelos_diag *d);
GELOS_API gelos_status gelos_neutral_file_read_file(FILE *fp, const char *name,
                                                    gelos_neutral_file *f, gelos_diag *d);
GELOS_API gelos_status gelos_neutral_file_read_mem(const void *data, size_t n, const char *name,
                                                   gelos_neutral_file *f, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
