/* gelos — live laughter over Modbus TCP (libmodbus behind it).
 *
 * A server (gelos_serve, opaque) publishes frames of a laugh at 100 frames/s
 * into Modbus registers and starts laughs when a client writes the control
 * registers. Where the frames come from is a plain callback struct
 * (gelos_serve_source): the take replayer below plays laughs cut from a
 * corpus's takes; the generator makes them from its trained models (see
 * "Writing a source").
 *
 * Three threads: the publisher wakes on absolute CLOCK_MONOTONIC deadlines
 * (clock_nanosleep) and copies the next prepared frame into the registers
 * under a mutex; the preparer acts on commands (a laugh's generation may
 * take longer than a frame) and keeps a few frames from the source queued
 * ahead, so the publisher never waits for the source (a frame it finds
 * missing is the last one again, counted late); the caller's thread runs
 * gelos_serve_run, a select() loop over the listening socket and
 * every client that hands complete requests to libmodbus's modbus_receive /
 * modbus_reply. Client sockets are non-blocking: a client that stops reading
 * is closed when its replies no longer fit in its socket buffer, and a
 * request is read only once all of its bytes have arrived, so no client can
 * stall another.
 *
 * ---- Register map (version 1) ---------------------------------------------
 * Every multi-register value is big-endian in both senses: the high word at
 * the lower address ("ABCD"), each word's high byte first, as Modbus sends
 * it. int16 / int32 are two's complement; int16 -32768 (0x8000) means
 * "missing" (a marker the source does not know in this frame); values beyond
 * an int16 saturate at +-32767 and set the frame's CLIPPED flag; int32
 * -2147483648 means a head translation the source does not know.
 *
 * Holding registers (control, read/write, function codes 03, 06, 16):
 *
 *   addr  type    unit / scale           meaning
 *   0     uint16  -                      command sequence number: the server
 *                                        acts on the command when a write
 *                                        changes it (write the parameters
 *                                        first, or all of 0-8 in one 16)
 *   1     uint16  -                      command: 0 none, 1 laugh, 2 stop
 *   2     uint16  count                  head oscillations, 0 = source's choice (0-50)
 *   3     uint16  ms                     duration, 0 = the laugh's own (0, 100-60000)
 *   4     uint16  0.01 (100 = x1)        speed, 0 = 1.0 (0, 25-400); duration wins
 *   5     uint16  -                      face-sequence preset: 0 any, 1 A-B-A, 2 C-B-C
 *   6     uint16  -                      eye blinks: 0 off, 1 on (starts at 1)
 *   7-8   uint32  -                      seed
 * A write of a value outside its range, or at an address >= 9, gets
 * exception 03 (illegal data value) or 02 (illegal data address) and
 * changes nothing.
 *
 * Input registers (read-only, function code 04; any write to them is
 * impossible in Modbus and a write at their addresses in the holding space
 * gets exception 02):
 *
 *   Status, 0-15:
 *   0     uint16  -        state: 0 neutral, 1 laughing
 *   1     uint16  -        acknowledged command: the sequence number the
 *                          server last acted on
 *   2-3   uint32  frames   frame counter of the frame now published (first 1)
 *   4-5   uint32  ms       time into the laugh, 0 when neutral
 *   6-7   uint32  ms       length of the current laugh, 0 when neutral
 *   8     uint16  -        result of the last command: 0 ok, 1 refused by
 *                          the source, 2 unknown command
 *   9     uint16  count    laughs started (wraps)
 *   10    uint16  count    markers n (<= 33)
 *   11    uint16  count    PCs k (<= 8)
 *   12    uint16  frames   ring length (32)
 *   13    uint16  regs     ring stride (128)
 *   14    uint16  Hz       frame rate (100)
 *   15    uint16  -        register map version (1)
 *
 *   Current frame, 100-221 (one read of 122 registers), and the ring of
 *   the last 32 frames, frame f at 1000 + 128 * (f mod 32), same layout:
 *   +0-1    uint32  frames   frame counter
 *   +2-3    uint32  us       publish time, CLOCK_MONOTONIC since the server
 *                            opened (wraps after 71 minutes)
 *   +4      uint16  bits     flags: 1 laughing, 2 clipped
 *   +5      uint16  frames   frame of the laugh (0 = its first), 0 when neutral
 *   +6-8    int16   0.01 deg head yaw, pitch, roll (gelos_take.h's Euler angles)
 *   +9-14   int32   0.01 mm  head translation x, y, z in world (lab) coordinates
 *   +15-113 int16   0.01 mm  markers 0..32 x, y, z in the head frame (slots
 *                            past n are 0)
 *   +114-121 int16  0.01     PCs 0..7 (slots past k are 0)
 *
 * The registers between the blocks (16-99, 222-999, +122-127 of a ring
 * slot) read 0. Input addresses past 5095, holding addresses past 8,
 * function codes other than 03, 04, 06 and 16, and counts of 0 or above 125
 * (read) or 123 (write) get exceptions 02, 01 and 03. Bytes that are not a
 * Modbus TCP frame (protocol id not 0, a length field that disagrees with
 * the function code) close the connection.
 */
#ifndef GELOS_SERVE_H
#define GELOS_SERVE_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GELOS_SERVE_MAX_MARKERS 33
#define GELOS_SERVE_MAX_PCS 8
#define GELOS_SERVE_RATE 100

/* Holding registers. */
enum {
    GELOS_SERVE_HR_SEQ = 0,
    GELOS_SERVE_HR_COMMAND = 1,
    GELOS_SERVE_HR_OSCILLATIONS = 2,
    GELOS_SERVE_HR_DURATION_MS = 3,
    GELOS_SERVE_HR_SPEED = 4,
    GELOS_SERVE_HR_PRESET = 5,
    GELOS_SERVE_HR_BLINKS = 6,
    GELOS_SERVE_HR_SEED = 7,
    GELOS_SERVE_HR_COUNT = 9
};

/* Input registers. */
enum {
    GELOS_SERVE_IR_STATE = 0,
    GELOS_SERVE_IR_ACK = 1,
    GELOS_SERVE_IR_FRAME = 2,
    GELOS_SERVE_IR_LAUGH_TIME_MS = 4,
    GELOS_SERVE_IR_LAUGH_LENGTH_MS = 6,
    GELOS_SERVE_IR_RESULT = 8,
    GELOS_SERVE_IR_LAUGHS = 9,
    GELOS_SERVE_IR_N_MARKERS = 10,
    GELOS_SERVE_IR_N_PCS = 11,
    GELOS_SERVE_IR_RING_LENGTH = 12,
    GELOS_SERVE_IR_RING_STRIDE = 13,
    GELOS_SERVE_IR_RATE = 14,
    GELOS_SERVE_IR_VERSION = 15,
    GELOS_SERVE_IR_STATUS_COUNT = 16,

    GELOS_SERVE_IR_CURRENT = 100,
    GELOS_SERVE_IR_RING = 1000,
    GELOS_SERVE_RING_LENGTH = 32,
    GELOS_SERVE_RING_STRIDE = 128,
    GELOS_SERVE_IR_COUNT = 1000 + 32 * 128
};

/* Offsets inside a frame record. */
enum {
    GELOS_SERVE_FR_COUNTER = 0,
    GELOS_SERVE_FR_TIME_US = 2,
    GELOS_SERVE_FR_FLAGS = 4,
    GELOS_SERVE_FR_LAUGH_FRAME = 5,
    GELOS_SERVE_FR_ROTATION = 6,
    GELOS_SERVE_FR_TRANSLATION = 9,
    GELOS_SERVE_FR_MARKERS = 15,
    GELOS_SERVE_FR_PCS = 15 + 3 * GELOS_SERVE_MAX_MARKERS,
    GELOS_SERVE_FRAME_REGS = 15 + 3 * GELOS_SERVE_MAX_MARKERS + GELOS_SERVE_MAX_PCS
};

enum { GELOS_SERVE_FLAG_LAUGHING = 1, GELOS_SERVE_FLAG_CLIPPED = 2 };
enum { GELOS_SERVE_CMD_NONE = 0, GELOS_SERVE_CMD_LAUGH = 1, GELOS_SERVE_CMD_STOP = 2 };
enum { GELOS_SERVE_RESULT_OK = 0, GELOS_SERVE_RESULT_REFUSED = 1, GELOS_SERVE_RESULT_UNKNOWN = 2 };
#define GELOS_SERVE_MISSING ((int16_t)-32768)

typedef enum gelos_serve_preset {
    GELOS_SERVE_PRESET_ANY = 0,
    GELOS_SERVE_PRESET_ABA = 1, /* neutral - laugh - neutral */
    GELOS_SERVE_PRESET_CBC = 2  /* shaky neutral - laugh - shaky neutral */
} gelos_serve_preset;

/* What a client asked for: the control registers, decoded. */
typedef struct gelos_serve_laugh {
    unsigned oscillations; /* head oscillations, 0 = the source chooses */
    double duration;       /* seconds, 0 = the laugh's own length */
    double speed;          /* playback rate, 1 = natural; ignored when duration > 0 */
    gelos_serve_preset preset;
    int blinks; /* 1 to add eye blinks */
    uint32_t seed;
} gelos_serve_laugh;

/* One frame as a source produces it (plain data). */
typedef struct gelos_serve_frame {
    double head_pos[3];                         /* mm, head origin in world coordinates */
    double head_euler[3];                       /* yaw, pitch, roll in degrees, as gelos_take.h */
    double markers[GELOS_SERVE_MAX_MARKERS][3]; /* mm in the head frame, NaN = missing */
    double pcs[GELOS_SERVE_MAX_PCS];
    int laughing;         /* 1 inside a laugh, 0 for neutral frames */
    uint32_t laugh_frame; /* frame of the laugh, 0 = its first */
} gelos_serve_frame;

/* ---- Writing a source ------------------------------------------------------
 * A source is a callback struct the caller fills; the server calls it from
 * its publisher thread only, so a source needs no locking of its own.
 *
 *  - start: a laugh with parameters `p` begins with the next frame pulled.
 *    Set *n_frames to its length (frames). Return GELOS_ERR_RANGE or
 *    GELOS_ERR_UNSUPPORTED (the command's result becomes "refused") to keep
 *    the current state. start runs between two publications, so a source
 *    whose laugh takes longer than a few ms to compute should compute it
 *    elsewhere and hand out neutral frames meanwhile.
 *  - pull: write 1..max frames into out[] (the block size is the source's
 *    choice) and set *n; after the laugh it gives neutral frames for ever.
 *    The server keeps about 5 frames ahead of real time.
 *  - stop: back to neutral frames now (may be NULL).
 *  - close: release ud (may be NULL); gelos_serve_close calls it.
 *
 * A generator from trained models (face + head HSMMs, inverse PCA, blinks)
 * is such a source: start runs MLPG for the laugh's labels and keeps the
 * trajectories, pull copies frames out of them. */
typedef struct gelos_serve_source {
    void *ud;
    size_t n_markers; /* 1..GELOS_SERVE_MAX_MARKERS */
    size_t n_pcs;     /* 0..GELOS_SERVE_MAX_PCS */
    gelos_status (*start)(void *ud, const gelos_serve_laugh *p, size_t *n_frames, gelos_diag *d);
    gelos_status (*pull)(void *ud, gelos_serve_frame *out, size_t max, size_t *n, gelos_diag *d);
    void (*stop)(void *ud);
    void (*close)(void *ud);
} gelos_serve_source;

/* The take replayer: laughs played from the .c3d files of CORPUS/takes (head frame,
 * with head pose, 100 frames/s). A laugh is a whole take (an A-B-A or
 * C-B-C utterance), chosen by the seed: take (splitmix64(seed) mod n) in
 * name order; with p->duration or p->speed it is replayed faster or slower
 * (linear interpolation between frames). Neutral frames are the first frame
 * of the last take played (of the first take before any), held. It has no
 * PCs, ignores the oscillations and the preset, and a take's blinks are
 * those it was captured with. Every take is read at open (about 80 kB per
 * second of take); `src` is filled, release it with src->close(src->ud). */
GELOS_API gelos_status gelos_serve_take_source_open(gelos_serve_source *src, const char *corpus,
                                                    gelos_diag *d);
/* Number of takes and the name of take i (valid until close), for messages. */
GELOS_API size_t gelos_serve_take_source_count(const gelos_serve_source *src);
GELOS_API const char *gelos_serve_take_source_name(const gelos_serve_source *src, size_t i);

/* The generator: every laugh made on the spot from the trained models of
 * CORPUS (models/{face,head}/voice.gelos, segment/pca_*.txt,
 * clean/neutral.json, models/blinks.json when present; see
 * hmm/gelos_laugh.h) exactly as `gelos generate CORPUS` makes it, in the
 * head frame, with the face PCs. Registers to options: preset 1 A-B-A,
 * 2 C-B-C, 0 (any) A-B-A, the commonest sequence of the paper's corpus;
 * oscillations per laugh (0: the model's); duration (total length,
 * maximum-likelihood durations) or else speed (as `--speed`, hts_engine
 * -r); blinks (off when the corpus has no blink model); the seed of the
 * blink draw. The whole laugh is generated when it is asked for (MLPG
 * over its frames, a few ms for seconds of laughter), so it runs ahead of
 * real time and frames are copied out as the server pulls them. Neutral
 * frames are the first frame of the last laugh, before any laugh that of
 * A-B-A with seed 1, generated at open. Errors: those of
 * gelos_laugh_models_load (GELOS_ERR_NOT_FOUND naming the missing file)
 * and gelos_laugh_generate. `src` is filled; release with
 * src->close(src->ud). */
GELOS_API gelos_status gelos_serve_gen_source_open(gelos_serve_source *src, const char *corpus,
                                                   gelos_diag *d);

/* ---- encoding ----------------------------------------------------------- */

/* Encode one frame into regs[GELOS_SERVE_FRAME_REGS] as the map above says
 * (n markers and k PCs used, the other slots 0). Returns 1 when a value
 * saturated (the CLIPPED flag is then set), else 0. */
GELOS_API int gelos_serve_encode_frame(const gelos_serve_frame *f, size_t n_markers, size_t n_pcs,
                                       uint32_t counter, uint32_t time_us, uint16_t *regs);
/* A uint32 / int32 from two registers, high word first. */
static inline uint32_t gelos_serve_u32(const uint16_t *r)
{
    return ((uint32_t)r[0] << 16) | r[1];
}

/* ---- the server --------------------------------------------------------- */

typedef struct gelos_serve gelos_serve;

typedef struct gelos_serve_opts {
    const char *bind;    /* IPv4 address to listen on; NULL = "127.0.0.1" */
    unsigned port;       /* 0 = a free port (gelos_serve_port tells which) */
    size_t max_clients;  /* 0 = 32; more connections are closed at once */
    double idle_timeout; /* seconds a half-received request may wait; 0 = 5 */
    int realtime;        /* 1: ask for SCHED_FIFO for the publisher (kept at normal
                          * priority when the system refuses; stats say which) */
} gelos_serve_opts;

typedef struct gelos_serve_stats {
    uint64_t frames;     /* frames published */
    uint64_t late;       /* frames published more than 2 ms after their deadline, and
                          * ticks that passed with no frame prepared */
    uint64_t requests;   /* requests answered (exceptions included) */
    uint64_t exceptions; /* of which exceptions */
    uint64_t clients;    /* connections accepted */
    uint64_t dropped;    /* connections closed by the server (garbage, stalled, full) */
    uint64_t laughs;     /* laughs started */
    int realtime;        /* 1 when the publisher runs at SCHED_FIFO priority */
} gelos_serve_stats;

/* Bind and listen (nothing runs yet). The server takes the source: from now
 * on gelos_serve_close closes it, also when open fails. GELOS_ERR_IO names
 * the address when it cannot be bound; GELOS_ERR_INVALID for a source
 * without start/pull or with too many markers or PCs. */
GELOS_API gelos_status gelos_serve_open(gelos_serve **out, const gelos_serve_opts *o,
                                        const gelos_serve_source *src, gelos_diag *d);
/* The port listened on (the chosen one when opts.port was 0). */
GELOS_API unsigned gelos_serve_port(const gelos_serve *s);
/* Start the publisher and serve clients until gelos_serve_stop; returns
 * GELOS_OK after a stop, or the error that ended it (the source failing
 * to pull, a failed thread start). Call once. */
GELOS_API gelos_status gelos_serve_run(gelos_serve *s, gelos_diag *d);
/* Ask gelos_serve_run to return within a few ms. Async-signal-safe (one
 * write() to a pipe), so a SIGINT / SIGTERM handler may call it. */
GELOS_API void gelos_serve_stop(gelos_serve *s);
/* Counters so far (any thread). */
GELOS_API void gelos_serve_get_stats(gelos_serve *s, gelos_serve_stats *st);
/* Close every connection, the source and the context. NULL is accepted. */
GELOS_API void gelos_serve_close(gelos_serve *s);

#ifdef __cplusplus
}
#endif
#endif
