/* gelos — OptiTrack Motive CSV exports (reader and writer). Spec and
 * version quirks: io/motive_csv.c.
 *
 * The reader mirrors the export: the key/value first line, the column
 * description rows (Type / Name / ID / Parent / axis), rigid bodies, rigid
 * body markers, markers and bones (gelos_motive). gelos_motive_to_take()
 * turns it into a take; the writer writes a take in the format-1.23 layout.
 */
#ifndef GELOS_MOTIVE_H
#define GELOS_MOTIVE_H

#include "gelos_take.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What a column holds, from the Type row. */
typedef enum gelos_motive_kind {
    GELOS_MOTIVE_RIGID_BODY = 0,    /* "Rigid Body": rotation, position, mean marker error */
    GELOS_MOTIVE_RIGID_BODY_MARKER, /* "Rigid Body Marker": solved position, marker quality */
    GELOS_MOTIVE_MARKER,            /* "Marker": labelled or "Unlabeled N" measured position */
    GELOS_MOTIVE_BONE,              /* "Bone": skeleton segment pose */
    GELOS_MOTIVE_BONE_MARKER,       /* "Bone Marker": solved skeleton marker position */
    GELOS_MOTIVE_OTHER              /* a Type gelos does not know; kept, not interpreted */
} gelos_motive_kind;

/* "Rotation Type": quaternion, or Euler angles in degrees applied in the
 * named order about the moving axes (XYZ: R = Rx * Ry * Rz). */
typedef enum gelos_motive_rotation {
    GELOS_MOTIVE_ROT_QUATERNION = 0,
    GELOS_MOTIVE_ROT_XYZ,
    GELOS_MOTIVE_ROT_XZY,
    GELOS_MOTIVE_ROT_YXZ,
    GELOS_MOTIVE_ROT_YZX,
    GELOS_MOTIVE_ROT_ZXY,
    GELOS_MOTIVE_ROT_ZYX
} gelos_motive_rotation;

/* What a column measures, from the row above "Frame,Time". */
typedef enum gelos_motive_quantity {
    GELOS_MOTIVE_Q_ROTATION = 0,
    GELOS_MOTIVE_Q_POSITION,
    GELOS_MOTIVE_Q_MEAN_ERROR, /* "Mean Marker Error" (a length, so in mm here) */
    GELOS_MOTIVE_Q_QUALITY,    /* "Marker Quality", 0..1 */
    GELOS_MOTIVE_Q_OTHER
} gelos_motive_quantity;

typedef struct gelos_motive_column {
    size_t asset; /* index into gelos_motive.assets */
    gelos_motive_quantity quantity;
    char axis; /* 'X', 'Y', 'Z', 'W', or 0 */
} gelos_motive_column;

/* One rigid body, marker or bone: the consecutive columns that share Type,
 * Name and ID. Column indices count data columns (0 = the first after
 * Frame and Time); -1 when absent. */
typedef struct gelos_motive_asset {
    gelos_motive_kind kind;
    char *type;      /* Type row text, e.g. "Rigid Body" */
    char *name;      /* e.g. "Head", "Head:Marker1", "Unlabeled 1036" */
    char *id;        /* ID row text ("" if none), e.g. "1A2A8F984BAAD11EE" */
    char *parent;    /* Parent row text ("" if none) */
    int unlabeled;   /* a Marker named "Unlabeled ..." (legacy: "Marker-N") */
    long rot[4];     /* rotation X, Y, Z, W (W absent for Euler angles) */
    long pos[3];     /* position X, Y, Z */
    long mean_error; /* Mean Marker Error */
    long quality;    /* Marker Quality */
    size_t first_column;
    size_t n_columns;
    size_t n_present; /* frames with a complete position */
} gelos_motive_asset;

/* A Motive CSV export as read: plain data owned by the caller, released
 * with gelos_motive_free(). */
typedef struct gelos_motive {
    int legacy;            /* 1: the pre-1.2 row format ("info,version,1.1") */
    double format_version; /* 1.23, 1.1, ...; 0 if not given */
    size_t n_header;
    gelos_meta *header;       /* first-line key/value pairs in file order
                               * (legacy: info rows and handedness) */
    char *take_name;          /* "" when absent */
    double capture_rate;      /* "Capture Frame Rate", 0 when absent */
    double export_rate;       /* "Export Frame Rate", 0 when absent (legacy:
                               * estimated from the time stamps) */
    long capture_start_frame; /* -1 when absent */
    long total_frames;        /* "Total Frames in Take", -1 when absent */
    long total_exported;      /* "Total Exported Frames" (legacy framecount), -1 */
    gelos_motive_rotation rotation;
    double unit_mm;             /* millimetres per file length unit (1000 for Meters) */
    char capture_start_iso[32]; /* Capture Start Time as "2023-11-28T22:27:58.765"
                                 * (24 h clock, localised AM/PM resolved), "" when
                                 * absent or not understood */
    int local;                  /* "Coordinate Space" Local */
    size_t n_assets;
    gelos_motive_asset *assets;
    size_t n_columns; /* data columns after Frame and Time */
    gelos_motive_column *columns;
    size_t n_frames; /* data rows */
    long *frame;     /* [n_frames] the Frame column */
    double *time;    /* [n_frames] the Time column as written (rounded) */
    double *data;    /* [n_frames][n_columns]; lengths in mm, rotations as
                      * written (quaternion or degrees); NaN = empty cell */
    size_t n_empty;  /* empty data cells (dropouts) */
} gelos_motive;

/* Data cell (frame row, column). */
static inline double gelos_motive_value(const gelos_motive *m, size_t row, size_t column)
{
    return m->data[row * m->n_columns + column];
}

/* Index of the first asset of `kind` named `name` (exact), or -1. */
GELOS_API long gelos_motive_find_asset(const gelos_motive *m, gelos_motive_kind kind,
                                       const char *name);

/* The frame rate to_take uses: Export Frame Rate, else Capture Frame Rate,
 * else one estimated from the Frame and Time columns; 0 if none. */
GELOS_API double gelos_motive_rate(const gelos_motive *m);

GELOS_API gelos_status gelos_motive_read_path(const char *path, gelos_motive **out, gelos_diag *d);
GELOS_API gelos_status gelos_motive_read_file(FILE *f, const char *name, gelos_motive **out,
                                              gelos_diag *d);
GELOS_API gelos_status gelos_motive_read_mem(const void *data, size_t n, const char *name,
                                             gelos_motive **out, gelos_diag *d);
GELOS_API void gelos_motive_free(gelos_motive *m);

/* How to read. */
typedef struct gelos_motive_read_opts {
    unsigned threads; /* threads reading the data rows of a large file (parts of at least
                       * 256 KiB each): 0 = one per CPU this process may run on (at most 8),
                       * 1 = the calling thread only. The result, warnings and errors
                       * included, does not depend on it. */
    int no_wide;      /* 1: read the data rows without the CPU's wide vector instructions
                       * (AVX-512), as a CPU without them does; the result is the same
                       * (for comparisons and tests). */
} gelos_motive_read_opts;

/* The three doors with options; NULL opts = defaults (the calls above). */
GELOS_API gelos_status gelos_motive_read_path_opts(const char *path,
                                                   const gelos_motive_read_opts *o,
                                                   gelos_motive **out, gelos_diag *d);
GELOS_API gelos_status gelos_motive_read_file_opts(FILE *f, const char *name,
                                                   const gelos_motive_read_opts *o,
                                                   gelos_motive **out, gelos_diag *d);
GELOS_API gelos_status gelos_motive_read_mem_opts(const void *data, size_t n, const char *name,
                                                  const gelos_motive_read_opts *o,
                                                  gelos_motive **out, gelos_diag *d);

/* Markers (labelled markers first, then rigid-body markers) as a take in
 * the lab frame in mm; the first rigid body (or the one named `rigid_body`,
 * if not NULL) as the head pose. `t` is overwritten.
 *
 * Details: labelled Marker columns, then Rigid Body Markers, then Bone
 * Markers, then the "Unlabeled" markers that hold at least one sample (an
 * unlabeled marker without data says nothing; one with data may still be
 * relabelled by ingest). A name used twice gets " (2)", " (3)", ... The
 * take spans the Frame numbers from the first to the last row: missing
 * frame numbers become missing frames. rate = gelos_motive_rate(), start
 * time = first frame number / rate, every present sample flagged OBSERVED,
 * header key/values as metadata (plus "gelos.capture_start" = the ISO
 * capture start time and "gelos.head_rigid_body"), name = Take Name.
 * Errors: GELOS_ERR_FORMAT no frame rate; GELOS_ERR_RANGE frame numbers
 * that jump so far the take would be mostly invented; GELOS_ERR_NOT_FOUND
 * `rigid_body` absent; GELOS_ERR_NOMEM. */
GELOS_API gelos_status gelos_motive_to_take(const gelos_motive *m, const char *rigid_body,
                                            gelos_take *t, gelos_diag *d);

typedef struct gelos_motive_write_opts {
    const char *rigid_body_name; /* name of the head rigid body, default "Head" */
    int meters;                  /* 1: Length Units "Meters" (Motive's default), 0: mm */
    const char *take_name;       /* "Take Name", default t->name */
    const char *capture_start;   /* "Capture Start Time", default a fixed date */
    size_t n_rigid_body_markers; /* the last n markers of t are the rigid body's markers */
    int crlf;                    /* 1: CRLF line ends; 0: LF, as in NMotive's exports */
} gelos_motive_write_opts;

/* Write `t` (lab frame) as a Motive format-1.23 CSV: rigid body (quaternion
 * rotation, position, mean marker error), its markers, then the labelled
 * markers; an empty cell for every missing sample. NULL opts = defaults.
 * The path variant writes atomically. */
GELOS_API gelos_status gelos_motive_write_take_path(const char *path, const gelos_take *t,
                                                    const gelos_motive_write_opts *o,
                                                    gelos_diag *d);
GELOS_API gelos_status gelos_motive_write_take_file(FILE *f, const gelos_take *t,
                                                    const gelos_motive_write_opts *o,
                                                    gelos_diag *d);

/* ---- patching (io/motive_patch.c) ----------------------------------------
 * The original file with only its missing marker cells filled: what gelos
 * fill writes for a Motive CSV. */

typedef struct gelos_motive_patch_stats {
    size_t n_missing; /* marker samples (Marker columns, rows of the file) missing */
    size_t n_written; /* of them given a value */
    size_t n_cells;   /* cells replaced */
} gelos_motive_patch_stats;

/* Copy the Motive CSV `data` (n bytes) into a fresh buffer (*out, *out_n;
 * free with gelos_free) with the empty or NaN X, Y, Z cells of its "Marker"
 * columns replaced by the values `t` holds for them, every other byte as it
 * was (rigid bodies, rigid-body and bone markers, IDs, units, line ends,
 * frame-number jumps). `t` is the take gelos_motive_to_take() makes of the
 * file (same markers and frames, observed samples unchanged), some missing
 * samples since given values; its flags are not looked at. Numbers are
 * written in the style of their column (io/motive_patch.c). `stats` may be
 * NULL. Errors: GELOS_ERR_INVALID when `t` is not this file's take; the
 * reader's errors; GELOS_ERR_FORMAT with the line when the scanner does
 * not find the rows the reader read; GELOS_ERR_NOMEM. *out is NULL on
 * failure. */
GELOS_API gelos_status gelos_motive_patch_mem(const void *data, size_t n, const char *name,
                                              const gelos_take *t, unsigned char **out,
                                              size_t *out_n, gelos_motive_patch_stats *stats,
                                              gelos_diag *d);
/* The same from the file `in_path` into `out_path`, written atomically (may
 * be in_path itself: the input is read whole first). */
GELOS_API gelos_status gelos_motive_patch_path(const char *in_path, const gelos_take *t,
                                               const char *out_path,
                                               gelos_motive_patch_stats *stats, gelos_diag *d);

/* Read straight into a take (read + to_take with the first rigid body). */
GELOS_API gelos_status gelos_motive_load_take(const char *path, gelos_take *t, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
