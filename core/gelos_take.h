/* gelos — the take: one utterance of marker trajectories and head pose.
 *
 * A plain struct the caller owns (allocate with gelos_take_alloc, release
 * with gelos_take_free). Every stage reads and writes takes.
 *
 * Coordinates are millimetres, stored flat as xyz[(frame * n_markers +
 * marker) * 3 + axis]. A sample without a value is NaN in all three axes and
 * 0 in `mask`; `flags` tells where a value came from.
 *
 * Frames of reference (`coords`):
 *  - GELOS_COORDS_LAB: as captured, in the capture volume, converted to the
 *    gelos lab frame: right-handed, Y up, millimetres.
 *  - GELOS_COORDS_HEAD: in the head frame, so rigid head motion is removed:
 *    origin at the head rigid body's origin, X towards the subject's left,
 *    Y up, Z forward (out of the face). Right-handed.
 *
 * Head pose: the rigid transform from the head frame to the lab frame,
 * p_lab = R(q) p_head + t. `head_quat` is the unit quaternion (w, x, y, z),
 * `head_pos` is t in mm, and `head_euler` holds the three Euler angles the
 * paper models, in degrees, with R = Ry(yaw) * Rx(pitch) * Rz(roll)
 * (intrinsic Y-X'-Z''): yaw about Y (head turns to the subject's left is
 * positive), pitch about X (a nod forward is positive, so a backward tilt is
 * negative), roll about Z. Pitch is kept in [-90, 90].
 */
#ifndef GELOS_TAKE_H
#define GELOS_TAKE_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum gelos_sample_flag {
    GELOS_SAMPLE_OBSERVED = 1u << 0, /* value measured by the capture system */
    GELOS_SAMPLE_FILLED = 1u << 1,   /* value invented by gap filling */
    GELOS_SAMPLE_SPIKE = 1u << 2,    /* value replaced after a spike */
    GELOS_SAMPLE_SWAP = 1u << 3,     /* value moved back after a marker swap */
    GELOS_SAMPLE_REVIEW = 1u << 4    /* a stage asks for a human look here */
} gelos_sample_flag;

typedef enum gelos_coords { GELOS_COORDS_LAB = 0, GELOS_COORDS_HEAD = 1 } gelos_coords;

/* A point event in a take: a blink, a C3D event, an annotator's mark. */
typedef struct gelos_event {
    char *label;     /* e.g. "blink", "RHS" */
    char *context;   /* e.g. "Left", or "" */
    double time;     /* seconds from the first frame */
    double duration; /* seconds, 0 for an instant */
} gelos_event;

typedef struct gelos_meta {
    char *key;
    char *value;
} gelos_meta;

typedef struct gelos_take {
    char *name;          /* utterance id, e.g. "s1_u003"; owned */
    char *session;       /* recording-session id, "" if unknown; owned */
    char *audio_path;    /* synchronised WAV, NULL if none; owned */
    double rate;         /* frames per second, > 0 */
    double start_time;   /* seconds of frame 0 in the source file */
    gelos_coords coords; /* frame of reference of xyz */
    size_t n_frames;
    size_t n_markers;
    char **marker_names; /* n_markers owned strings */
    double *xyz;         /* [n_frames][n_markers][3] mm, NaN when missing */
    uint8_t *mask;       /* [n_frames][n_markers] 1 when xyz holds a value */
    uint8_t *flags;      /* [n_frames][n_markers] gelos_sample_flag bits */
    int has_head;        /* head_* arrays present */
    double *head_pos;    /* [n_frames][3] mm */
    double *head_quat;   /* [n_frames][4] w, x, y, z */
    double *head_euler;  /* [n_frames][3] yaw, pitch, roll in degrees */
    uint8_t *head_mask;  /* [n_frames] 1 when the pose is known */
    long neutral_frame;  /* frame of the neutral face, -1 if not chosen */
    size_t n_events;
    gelos_event *events; /* owned */
    size_t n_meta;
    gelos_meta *meta; /* owned key/value pairs, keys unique */
} gelos_take;

/* Allocate the arrays of an empty take: every sample missing (NaN, mask 0,
 * flags 0), head poses unknown, names NULL, rate 0. `t` is overwritten
 * (it must not hold anything). On failure nothing stays allocated. */
GELOS_API gelos_status gelos_take_alloc(gelos_take *t, size_t n_frames, size_t n_markers,
                                        int with_head);

/* Release everything the take holds and zero it. NULL is accepted. */
GELOS_API void gelos_take_free(gelos_take *t);

/* Deep copy; dst is overwritten. */
GELOS_API gelos_status gelos_take_copy(gelos_take *dst, const gelos_take *src);

/* Replace a string member (`*field` = copy of value; value may be NULL). */
GELOS_API gelos_status gelos_take_set_str(char **field, const char *value);
GELOS_API gelos_status gelos_take_set_marker_name(gelos_take *t, size_t marker, const char *name);
/* Index of the marker named `name`, or -1. */
GELOS_API long gelos_take_find_marker(const gelos_take *t, const char *name);

/* Set (add or replace) a metadata value; get returns NULL when absent. */
GELOS_API gelos_status gelos_take_set_meta(gelos_take *t, const char *key, const char *value);
GELOS_API const char *gelos_take_get_meta(const gelos_take *t, const char *key);

GELOS_API gelos_status gelos_take_add_event(gelos_take *t, const char *label, const char *context,
                                            double time, double duration);

/* Store a sample: value, mask 1, flags. */
GELOS_API void gelos_take_set_sample(gelos_take *t, size_t frame, size_t marker, const double p[3],
                                     unsigned flags);
/* Mark a sample missing: NaN, mask 0, flags 0. */
GELOS_API void gelos_take_clear_sample(gelos_take *t, size_t frame, size_t marker);

/* Set the head pose of a frame from a quaternion (normalised here) and a
 * translation; the Euler angles are derived. */
GELOS_API void gelos_take_set_head(gelos_take *t, size_t frame, const double q[4],
                                   const double pos[3]);

/* Check every invariant: positive finite rate; names present and unique;
 * mask agrees with NaN-ness; present values finite and within 10 m; flags
 * only on present samples (or FILLED/REVIEW bits on missing ones); unit
 * quaternions agreeing with the Euler angles; neutral frame in range; events
 * inside the take. The diagnostic names the first broken one. */
GELOS_API gelos_status gelos_take_validate(const gelos_take *t, gelos_diag *d);
/* gelos_take_validate with another bound on |coordinate| (mm) than its 1e4
 * (10 m); INFINITY checks only that coordinates are finite. */
GELOS_API gelos_status gelos_take_validate_range(const gelos_take *t, double max_mm, gelos_diag *d);

/* Number of missing samples in the take (all markers). */
GELOS_API size_t gelos_take_count_missing(const gelos_take *t);

static inline double *gelos_take_xyz(const gelos_take *t, size_t frame, size_t marker)
{
    return t->xyz + (frame * t->n_markers + marker) * 3;
}

/* ---- rotations (conventions above) -------------------------------------- */

GELOS_API void gelos_quat_normalize(double q[4]);
/* q (w,x,y,z) -> yaw, pitch, roll in degrees. */
GELOS_API void gelos_quat_to_euler(const double q[4], double euler_deg[3]);
GELOS_API void gelos_euler_to_quat(const double euler_deg[3], double q[4]);
/* Row-major 3x3 rotation matrix of q. */
GELOS_API void gelos_quat_to_matrix(const double q[4], double r[9]);
/* Unit quaternion of a rotation matrix (w >= 0). */
GELOS_API void gelos_matrix_to_quat(const double r[9], double q[4]);
/* out = q1 * q2 (apply q2 then q1). */
GELOS_API void gelos_quat_mul(const double q1[4], const double q2[4], double out[4]);
/* Rotate v by q. */
GELOS_API void gelos_quat_rotate(const double q[4], const double v[3], double out[3]);

#ifdef __cplusplus
}
#endif
#endif
