/* gelos — C3D files (reader and writer). Spec and vendor quirks: io/c3d.c.
 *
 * The reader mirrors the format: header, parameter groups, point and analog
 * data (gelos_c3d). gelos_c3d_to_take() turns it into a take; the writer
 * writes a take as an Intel-float C3D that other readers (ezc3d, Mokka,
 * btk, Vicon) open.
 *
 * Everything in a gelos_c3d is decoded to host byte order and host floats
 * (DEC/VAX floats and big-endian files included). The struct is owned by
 * the caller and released with gelos_c3d_free().
 */
#ifndef GELOS_C3D_H
#define GELOS_C3D_H

#include "gelos_take.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Processor type: byte 4 of the parameter section header. */
typedef enum gelos_c3d_processor {
    GELOS_C3D_INTEL = 84, /* little-endian integers, IEEE floats */
    GELOS_C3D_DEC = 85,   /* little-endian integers, VAX F-floats */
    GELOS_C3D_MIPS = 86   /* big-endian integers and IEEE floats (SGI) */
} gelos_c3d_processor;

/* Parameter data type: the signed byte before the dimensions. */
typedef enum gelos_c3d_type {
    GELOS_C3D_CHAR = -1,
    GELOS_C3D_BYTE = 1,
    GELOS_C3D_INT16 = 2,
    GELOS_C3D_FLOAT = 4
} gelos_c3d_type;

#define GELOS_C3D_HEADER_EVENTS 18

/* The 512-byte header block. Word n (1-based, 16-bit) starts at byte
 * 2 * (n - 1); the byte order is the file's (known only from the parameter
 * section's processor byte). */
typedef struct gelos_c3d_header {
    uint8_t param_block;        /* byte 1: first block of the parameters (1-based) */
    uint8_t key;                /* byte 2: always 0x50 */
    uint16_t n_points;          /* word 2: 3D points per frame */
    uint16_t n_analog;          /* word 3: analog samples per 3D frame, all channels */
    uint16_t first_frame;       /* word 4: first frame number (1-based) */
    uint16_t last_frame;        /* word 5: last frame number */
    uint16_t max_gap;           /* word 6: maximum interpolation gap, frames */
    float scale;                /* words 7-8: POINT:SCALE; < 0 means float data */
    uint16_t data_start;        /* word 9: first block of the data (1-based) */
    uint16_t analog_per_frame;  /* word 10: samples of each analog channel per frame */
    float frame_rate;           /* words 11-12: 3D frame rate, Hz */
    uint16_t label_range_key;   /* word 148: 12345 when a label/range section exists */
    uint16_t label_range_block; /* word 149: its first block */
    uint16_t event_key;         /* word 150: 12345 when event labels are 4 characters */
    uint16_t n_events;          /* word 151: header events used (0..18) */
    float event_times[GELOS_C3D_HEADER_EVENTS];     /* words 153-188: seconds */
    uint8_t event_display[GELOS_C3D_HEADER_EVENTS]; /* words 189-197: 1 = shown */
    char event_labels[GELOS_C3D_HEADER_EVENTS][5];  /* words 199-234, NUL-terminated */
} gelos_c3d_header;

typedef struct gelos_c3d_param {
    char *name;        /* as stored (upper case by convention) */
    char *description; /* "" when none */
    int group_id;      /* id of the owning group, > 0 */
    int locked;        /* the name length was stored negative */
    gelos_c3d_type type;
    size_t n_dims;  /* 0 for a scalar */
    size_t *dims;   /* n_dims sizes (NULL when 0); CHAR: dims[0] = string length */
    size_t n_elems; /* product of dims, 1 for a scalar */
    /* n_elems values in host form: char (with one NUL added after the
     * last), uint8_t, int16_t or float. Integer counts that the format
     * reads unsigned (USED, FRAMES, DATA_START) are kept as stored: cast the
     * int16_t to uint16_t. */
    void *data;
    uint64_t offset; /* byte offset of the record in the file */
} gelos_c3d_param;

typedef struct gelos_c3d_group {
    char *name;
    char *description;
    int id; /* > 0 (stored negative in the file) */
    int locked;
    uint64_t offset; /* byte offset of the record, 0 when the file never defined it */
    size_t n_params;
    gelos_c3d_param *params; /* in file order */
} gelos_c3d_group;

/* One entry of the EVENT group. */
typedef struct gelos_c3d_event {
    char *label;       /* EVENT:LABELS */
    char *context;     /* EVENT:CONTEXTS, "" when absent */
    char *description; /* EVENT:DESCRIPTIONS, "" when absent */
    double time;       /* EVENT:TIMES minutes * 60 + seconds, from the trial start */
    int icon_id;       /* EVENT:ICON_IDS, 0 when absent */
    int generic_flag;  /* EVENT:GENERIC_FLAGS, 0 when absent */
} gelos_c3d_event;

struct gelos_c3d {
    char *name; /* source name (the path) used in diagnostics */
    gelos_c3d_header header;
    gelos_c3d_processor processor;
    uint8_t param_blocks;  /* byte 3 of the parameter section header */
    uint64_t param_offset; /* first byte of the parameter section */
    uint64_t param_end;    /* just past it: its declared blocks or the records read,
                              whichever reach further */
    int float_data;        /* 1 when POINT:SCALE < 0 */

    size_t n_groups;
    gelos_c3d_group *groups; /* every group and parameter, in file order */

    /* Points, reconciled from the header and the POINT/TRIAL parameters. */
    size_t n_points;
    size_t n_frames;           /* frames read: fewer than declared when the data
                                * section is short, 0 when frames hold no data */
    size_t n_frames_declared;  /* what the file says */
    uint32_t first_frame;      /* 1-based number of frame 0 */
    double point_rate;         /* Hz */
    double point_scale;        /* the scale the data were read with (see
                                * point_scale_from); < 0 means float data */
    int point_scale_from;      /* gelos_c3d_scale_from */
    char *point_units;         /* POINT:UNITS, NULL when absent */
    char **point_labels;       /* n_points, LABELS + LABELS2 + ..., "" when absent */
    char **point_descriptions; /* n_points, "" when absent */
    /* [n_frames][n_points][4]: x, y, z as stored (scaled to POINT:UNITS),
     * residual scaled by |POINT:SCALE|; residual -1 marks an invalid sample
     * (its coordinates are kept as stored). */
    float *points;
    uint8_t *cameras; /* [n_frames][n_points] camera bit mask */

    /* Analog. */
    size_t n_analog;            /* channels (ANALOG:USED) */
    size_t analog_per_frame;    /* samples of each channel per 3D frame */
    double analog_rate;         /* Hz */
    int analog_unsigned;        /* ANALOG:FORMAT "UNSIGNED" */
    double analog_gen_scale;    /* ANALOG:GEN_SCALE, 1 when absent */
    double *analog_scale;       /* n_analog, ANALOG:SCALE, 1 when absent */
    double *analog_offset;      /* n_analog, ANALOG:OFFSET, 0 when absent */
    char **analog_labels;       /* n_analog, "" when absent */
    char **analog_descriptions; /* n_analog */
    char **analog_units;        /* n_analog */
    /* [n_frames][analog_per_frame][n_analog]: (raw - OFFSET) * SCALE * GEN_SCALE */
    double *analog;

    /* EVENT group (header events are in `header`). */
    size_t n_events;
    gelos_c3d_event *events;
};

typedef struct gelos_c3d gelos_c3d;

/* Where gelos_c3d.point_scale came from. Header words 7-8 and POINT:SCALE
 * should agree; real files do not always (ezc3d reads the parameter, btk
 * keeps the header), so when they differ the reader weighs the data: the
 * word size the data section's length fits (sign), and, for integer data,
 * whether either scale puts the coordinates beyond 10 m in POINT:UNITS;
 * with no evidence either way the header wins. Always with a warning. */
typedef enum gelos_c3d_scale_from {
    GELOS_C3D_SCALE_PARAMETER = 0,  /* POINT:SCALE, the header agreeing */
    GELOS_C3D_SCALE_HEADER,         /* header words 7-8 (no POINT:SCALE, or it lost) */
    GELOS_C3D_SCALE_EVIDENCE_PARAM, /* POINT:SCALE, the header disagreeing */
    GELOS_C3D_SCALE_CALLER          /* gelos_c3d_read_opts.point_scale */
} gelos_c3d_scale_from;

/* Reader options; all-zero (or a NULL pointer) reads the file as it says. */
typedef struct gelos_c3d_read_opts {
    double point_scale; /* != 0: read the data with this scale (its sign chooses
                         * integer > 0 or float < 0 words), whatever header and
                         * POINT:SCALE say */
} gelos_c3d_read_opts;

/* The three doors. *out is NULL on failure; the diagnostic gives the byte
 * offset and what was expected and found. Non-fatal oddities (a data
 * section shorter than POINT:FRAMES, a garbage 'next' pointer on the last
 * parameter, disagreeing header and parameters) are warnings in d. */
GELOS_API gelos_status gelos_c3d_read_path(const char *path, gelos_c3d **out, gelos_diag *d);
GELOS_API gelos_status gelos_c3d_read_file(FILE *f, const char *name, gelos_c3d **out,
                                           gelos_diag *d);
GELOS_API gelos_status gelos_c3d_read_mem(const void *data, size_t n, const char *name,
                                          gelos_c3d **out, gelos_diag *d);
/* Read from an open source (the three doors above share this). */
GELOS_API gelos_status gelos_c3d_read_src(gelos_src *s, gelos_c3d **out, gelos_diag *d);
/* The same with options (NULL = none). Refused with GELOS_ERR_RANGE and the
 * byte of the value: a scale that is not finite or beyond +-1000 (a 16-bit
 * word times 1000 is 32 km), a frame rate outside 0.001 .. 1e6 Hz. */
GELOS_API gelos_status gelos_c3d_read_src_opts(gelos_src *s, const gelos_c3d_read_opts *o,
                                               gelos_c3d **out, gelos_diag *d);
GELOS_API gelos_status gelos_c3d_read_path_opts(const char *path, const gelos_c3d_read_opts *o,
                                                gelos_c3d **out, gelos_diag *d);
GELOS_API gelos_status gelos_c3d_read_mem_opts(const void *data, size_t n, const char *name,
                                               const gelos_c3d_read_opts *o, gelos_c3d **out,
                                               gelos_diag *d);
GELOS_API void gelos_c3d_free(gelos_c3d *c);

/* Group by name (ASCII case-insensitive), or NULL. */
GELOS_API const gelos_c3d_group *gelos_c3d_find_group(const gelos_c3d *c, const char *group);
/* Parameter GROUP:NAME, or NULL. */
GELOS_API const gelos_c3d_param *gelos_c3d_find_param(const gelos_c3d *c, const char *group,
                                                      const char *name);
/* Element i of a numeric parameter as a double (int16 signed), NaN when
 * out of range or CHAR. */
GELOS_API double gelos_c3d_param_num(const gelos_c3d_param *p, size_t i);
/* String i of a CHAR parameter (dims[0] characters each), blanks trimmed,
 * into buf (always NUL-terminated when n > 0). Returns 0, or -1 when i is
 * out of range or p is not CHAR (buf then holds ""). */
GELOS_API int gelos_c3d_param_str(const gelos_c3d_param *p, size_t i, char *buf, size_t n);

/* Points of the file as a take in the lab frame (mm, NaN for invalid
 * samples), events copied. `t` is overwritten. */
GELOS_API gelos_status gelos_c3d_to_take(const gelos_c3d *c, gelos_take *t, gelos_diag *d);

/* Write `t` as C3D (Intel, float, residual -1 for missing samples) with its
 * marker names, rate, units "mm", events and gelos's own group (flags, head
 * pose, session, neutral frame, metadata) so a take reads back identically.
 * The path variant writes atomically. */
GELOS_API gelos_status gelos_c3d_write_take_path(const char *path, const gelos_take *t,
                                                 gelos_diag *d);
GELOS_API gelos_status gelos_c3d_write_take_file(FILE *f, const gelos_take *t, gelos_diag *d);

/* ---- patching (io/c3d_patch.c) ------------------------------------------
 * The original file with only its missing samples filled: what gelos fill
 * writes for a C3D. */

typedef struct gelos_c3d_patch_stats {
    size_t n_missing; /* samples of the frames read that the file marks invalid */
    size_t n_written; /* of them given a value */
} gelos_c3d_patch_stats;

/* Copy the C3D `data` (n bytes, read with options `o`, NULL = none) into a
 * fresh buffer of the same size (*out, *out_n; free with gelos_free) in
 * which the point record (x, y, z, residual/camera word) of every sample
 * the file marks invalid and `t` holds is overwritten with t's value in
 * the file's encoding (processor type, float or scaled int16, POINT:UNITS),
 * residual word 0 (a calculated point). Every other byte is copied: header,
 * parameters, analog data, events. `t` is the take gelos_c3d_to_take()
 * makes of the file (same points and frames, observed samples unchanged).
 * `stats` may be NULL. Errors: GELOS_ERR_FORMAT (with the byte) when a
 * sample to fill lies in the header or the parameter section (a DATA_START
 * pointing there); GELOS_ERR_INVALID when `t` is not this
 * file's take; GELOS_ERR_RANGE (with the byte) when a value does not fit
 * the file's 16-bit words; the reader's errors; GELOS_ERR_NOMEM. */
GELOS_API gelos_status gelos_c3d_patch_mem(const void *data, size_t n, const char *name,
                                           const gelos_c3d_read_opts *o, const gelos_take *t,
                                           unsigned char **out, size_t *out_n,
                                           gelos_c3d_patch_stats *stats, gelos_diag *d);
/* The same from the file `in_path` into `out_path`, written atomically (may
 * be in_path itself: the input is read whole first). */
GELOS_API gelos_status gelos_c3d_patch_path(const char *in_path, const gelos_c3d_read_opts *o,
                                            const gelos_take *t, const char *out_path,
                                            gelos_c3d_patch_stats *stats, gelos_diag *d);

/* Read a C3D straight into a take (read + to_take). */
GELOS_API gelos_status gelos_c3d_load_take(const char *path, gelos_take *t, gelos_diag *d);
GELOS_API gelos_status gelos_c3d_load_take_opts(const char *path, const gelos_c3d_read_opts *o,
                                                gelos_take *t, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
