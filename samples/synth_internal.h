/* Internal interface of the synthetic corpus generator (samples/).
 *
 * Generation runs in two passes:
 *  1. plan (sequence.c): the corpus-level draws — sequence types from a
 *     shuffled deck of the paper's counts, oscillation counts per laugh from
 *     another deck, sessions, segment durations scaled to the corpus
 *     duration, oscillation periods. Small and cheap; everything a later
 *     pass needs is in synth_plan.
 *  2. per utterance (sequence.c latents → face_model.c geometry →
 *     artefacts.c observation → audio.c → synth_write.c files), from the
 *     utterance's own random stream, so utterances are independent of one
 *     another and of the order (or thread) they are generated in.
 *
 * Not installed; tests include it to reach the intermediate results.
 */
#ifndef GELOS_SYNTH_INTERNAL_H
#define GELOS_SYNTH_INTERNAL_H

#include "gelos_synth.h"

#define SYN_RATE 100.0
#define SYN_N_MARKERS (GELOS_SYNTH_N_FACE + GELOS_SYNTH_N_HEADBAND)
#define SYN_MAX_SEG 16
#define SYN_MAX_LAUGH 8
#define SYN_MAX_OSC 32
#define SYN_MAX_SESSIONS 8

/* ---- random numbers: xoshiro256** seeded through splitmix64 ------------- */

typedef struct synth_rng {
    uint64_t s[4];
} synth_rng;

void synth_rng_seed(synth_rng *r, uint64_t seed, uint64_t stream);
uint64_t synth_rng_next(synth_rng *r);
double synth_rng_uniform(synth_rng *r); /* [0, 1) */
double synth_rng_range(synth_rng *r, double lo, double hi);
double synth_rng_normal(synth_rng *r);
/* Lognormal with the given mean and log-standard deviation. */
double synth_rng_lognormal(synth_rng *r, double mean, double sigma);
size_t synth_rng_below(synth_rng *r, size_t n); /* [0, n) */
double synth_clamp(double x, double lo, double hi);

/* ---- latent actions ------------------------------------------------------ */

enum {
    LAT_SMILE_L,
    LAT_SMILE_R,
    LAT_JAW,
    LAT_BROW_UP,
    LAT_BROW_DOWN,
    LAT_STRETCH_L,
    LAT_STRETCH_R,
    LAT_FUNNEL,
    LAT_UPPERLIP,
    LAT_NOSE,
    LAT_CHINRAISE,
    LAT_LIDTIGHT,
    LAT_DEPRESS_L,
    LAT_DEPRESS_R,
    LAT_BLINK,
    LAT_COUNT
};

/* ---- face geometry (face_model.c) ----------------------------------------- */

/* The face model: linear displacement fields of the latent actions, the jaw
 * hinge and the per-marker jaw weights (built once, read-only after). */
typedef struct synth_face_model {
    double field[LAT_COUNT][GELOS_SYNTH_N_FACE][3]; /* mm per unit of latent */
    double jaw_w[GELOS_SYNTH_N_FACE];               /* share of the jaw rotation */
    double jaw_axis[3];                             /* hinge point; axis is X */
    double jaw_rad_per_unit;                        /* rotation for latent 1 (30 mm) */
} synth_face_model;

void synth_face_model_init(synth_face_model *fm);

/* Head-frame face marker positions for one frame of latents: out[33][3]
 * = neutral + offset + deformation (+ jitter[33][3] when not NULL).
 * `offset` may be NULL. */
void synth_face_pose(const synth_face_model *fm, const double *lat, const double offset[][3],
                     const double *jitter, double out[][3]);

/* ---- the plan ------------------------------------------------------------ */

typedef enum synth_class { SYN_A = 0, SYN_B = 1, SYN_C = 2 } synth_class;

typedef struct synth_segment {
    synth_class cls;
    size_t start, end; /* frames [start, end) */
} synth_segment;

typedef struct synth_laugh {
    size_t seg;                  /* index of its B segment */
    double intensity;            /* 0.35..1: jaw opening, pulse strength, tilt */
    double smile;                /* smile amplitude factor, 0.7..1.2 (corners 7-12 mm) */
    double jaw_mm;               /* lower-lip displacement at full opening, 15..45 */
    double asym;                 /* mean left/right smile asymmetry, -0.35..0.35 */
    double brow;                 /* brow raise (>0) or lowering (<0) factor */
    double tilt_deg;             /* backward head tilt, 5..20 */
    double pulse_hz;             /* 4..5 */
    double on_s, off_s;          /* onset and offset ramps, seconds */
    unsigned n_osc;              /* head oscillations (periods) */
    size_t osc[SYN_MAX_OSC + 1]; /* frames of the n_osc+1 pitch minima */
} synth_laugh;

typedef struct synth_utt {
    char name[24];
    char seq[64];     /* "A-B-A" */
    unsigned session; /* 1-based */
    size_t n_frames;
    size_t n_seg;
    synth_segment seg[SYN_MAX_SEG];
    size_t n_laugh;
    synth_laugh laugh[SYN_MAX_LAUGH];
    long neutral_frame; /* the session's neutral frame when it lies here, else -1 */
    uint64_t stream;    /* random stream of the per-utterance pass */
} synth_utt;

typedef struct synth_session {
    size_t host; /* utterance holding the neutral frame */
    long neutral_frame;
    double offset[GELOS_SYNTH_N_FACE][3]; /* marker-placement offsets, mm */
    double noise_mm;                      /* sensor noise sigma */
    double base_pos[3];                   /* head rest position in the lab, mm */
    double base_euler[3];                 /* head rest yaw, pitch, roll, degrees */
} synth_session;

typedef struct synth_plan {
    gelos_synth_opts opts;
    synth_face_model model;
    size_t n_utt;
    synth_utt *utt;
    unsigned n_sessions;
    synth_session sess[SYN_MAX_SESSIONS];
    size_t total_frames;
} synth_plan;

gelos_status synth_plan_make(synth_plan *p, const gelos_synth_opts *o, gelos_diag *d);
void synth_plan_free(synth_plan *p);
/* "A-B-A"-style string of a utterance's segment classes. */
const char *synth_class_name(synth_class c);

/* ---- per-utterance latent trajectories ----------------------------------- */

typedef struct synth_pulse {
    double t;     /* seconds of the jaw peak */
    double width; /* seconds */
    double amp;   /* 0..1 */
} synth_pulse;

typedef struct synth_blink {
    size_t onset; /* frame */
    size_t len;   /* frames */
} synth_blink;

typedef struct synth_latents {
    size_t n;
    double *lat;    /* [n][LAT_COUNT] */
    double *jitter; /* [n][33][3] mm: soft-tissue motion no action explains */
    double *euler;  /* [n][3] head yaw, pitch, roll, degrees */
    double *pos;    /* [n][3] head position in the lab, mm */
    size_t n_pulse, cap_pulse;
    synth_pulse *pulse;
    size_t n_blink, cap_blink;
    synth_blink *blink;
} synth_latents;

gelos_status synth_latents_make(const synth_plan *p, size_t u, synth_latents *L);
void synth_latents_free(synth_latents *L);

/* ---- observation and artefacts (artefacts.c) ------------------------------ */

typedef enum synth_art_kind {
    ART_NOISE,
    ART_DROPOUT,
    ART_SPIKE,
    ART_SWAP,
    ART_FACE_LOST
} synth_art_kind;

typedef struct synth_artefact {
    synth_art_kind kind;
    int m1, m2;        /* markers (m2 only for swaps), -1 = every face marker */
    size_t first, len; /* frames */
    double magnitude;  /* mm: noise sigma, spike jump, swap distance; 0 for losses */
} synth_artefact;

typedef struct synth_artefacts {
    size_t n, cap;
    synth_artefact *a;
} synth_artefacts;

/* Build the observed take from the clean one (both lab frame, 37 markers,
 * with head pose) and record every artefact. */
gelos_status synth_observe(const synth_plan *p, size_t u, const synth_latents *L,
                           const gelos_take *clean, gelos_take *obs, synth_artefacts *A);
void synth_artefacts_free(synth_artefacts *A);
const char *synth_art_kind_name(synth_art_kind k);

/* ---- audio (audio.c) ------------------------------------------------------- */

gelos_status synth_audio(const synth_plan *p, size_t u, const synth_latents *L, unsigned rate,
                         int16_t **out, size_t *n_out);

/* ---- one utterance, all of it ---------------------------------------------- */

typedef struct synth_utt_data {
    synth_latents lat;
    gelos_take clean;    /* lab frame, 33 face + 4 headband markers, head pose */
    gelos_take observed; /* the same through the artefacts */
    synth_artefacts art;
    int16_t *audio;
    size_t n_audio;
} synth_utt_data;

gelos_status synth_utt_generate(const synth_plan *p, size_t u, synth_utt_data *out, gelos_diag *d);
void synth_utt_data_free(synth_utt_data *x);

/* Write the per-utterance files (csv, wav, c3d, labels, clean c3d). */
gelos_status synth_write_utt(const char *dir, const synth_plan *p, size_t u,
                             const synth_utt_data *x, gelos_diag *d);
/* Write manifest.json, artefacts.json and blinks.csv from per-utterance
 * summaries collected during generation. */
typedef struct synth_utt_summary {
    size_t n_blink;
    synth_blink *blink;  /* owned */
    synth_artefacts art; /* owned */
} synth_utt_summary;
gelos_status synth_write_truth(const char *dir, const synth_plan *p, const synth_utt_summary *sum,
                               gelos_diag *d);

/* Truth label files of one utterance (gelos_htk_lab from io/gelos_htk.h;
 * declared as an incomplete type so this header needs no io include). */
struct gelos_htk_lab;
gelos_status synth_face_lab(const synth_utt *u, struct gelos_htk_lab *lab);
gelos_status synth_head_lab(const synth_utt *u, struct gelos_htk_lab *lab);

#endif
