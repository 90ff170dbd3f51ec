/* gelos — synthetic AVLASYN-like laughter corpora with ground truth.
 *
 * The real AVLASYN recordings are not public, so gelos generates corpora
 * with the same structure (33 face markers + a 4-marker headband rigid body
 * at 100 fps, sessions, sequences A / A-B-A / C / C-B-C / other, laughs with
 * jaw pulses and head oscillations, blinks, synchronised audio) and the
 * defects of an optical system (dropouts, spikes, swaps, noise, lost
 * frames), together with the ground truth every later stage is scored
 * against. samples/README.md documents the face model and every
 * distribution.
 *
 * Output folder layout (a valid input of `gelos pipeline`):
 *   DIR/<utt>.csv            Motive format-1.23 export (markers in metres)
 *   DIR/<utt>.wav            mono 16-bit PCM, synchronised with the capture
 *   DIR/c3d/<utt>.c3d        the same capture as C3D (Intel float)
 *   DIR/truth/manifest.json  sessions, neutral frames, per-utterance truth
 *   DIR/truth/artefacts.json every injected dropout, spike, swap, lost frame
 *   DIR/truth/<utt>.face.lab face classes A/B/C (HTK label, 100 ns units)
 *   DIR/truth/<utt>.head.lab head units: "neutral" / "osc" (HTK label)
 *   DIR/truth/<utt>.clean.c3d clean trajectories (no artefacts, no noise)
 *   DIR/truth/face.mlf, head.mlf  the same labels as master label files
 *   DIR/truth/blinks.csv     every blink: utterance, onset, duration
 * Utterances are named s<session>_u<NNN>. Writing uses up to 4 threads;
 * each utterance has its own random stream, so the bytes do not depend on
 * scheduling. The progress callback is called once per utterance, in
 * order, from the calling thread.
 */
#ifndef GELOS_SYNTH_H
#define GELOS_SYNTH_H

#include "gelos_take.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum gelos_synth_preset {
    GELOS_SYNTH_SMALL = 0, /* 12 utterances, 2 sessions: tests and the demo */
    GELOS_SYNTH_FULL = 1   /* 250 utterances, about 48 minutes, 5 sessions */
} gelos_synth_preset;

typedef struct gelos_synth_opts {
    gelos_synth_preset preset;
    uint64_t seed;         /* same seed, same bytes */
    unsigned n_utterances; /* 0 = the preset's count */
    int write_csv;         /* default 1 */
    int write_c3d;         /* default 1 */
    int write_wav;         /* default 1 */
    unsigned audio_rate;   /* Hz, default 16000 */
} gelos_synth_opts;

GELOS_API void gelos_synth_opts_default(gelos_synth_opts *o);

/* Generate a corpus into `out_dir` (created if needed). `progress` may be
 * NULL. Deterministic for a given opts (including seed). */
GELOS_API gelos_status gelos_synth_corpus(const char *out_dir, const gelos_synth_opts *o,
                                          gelos_progress_fn progress, void *ud, gelos_diag *d);

/* Default 33-marker face set: names in gelos_synth_face_marker_names(),
 * neutral positions (mm, head frame) in gelos_synth_face_neutral(). */
#define GELOS_SYNTH_N_FACE 33
#define GELOS_SYNTH_N_HEADBAND 4
GELOS_API const char *const *gelos_synth_face_marker_names(void);
GELOS_API const double *gelos_synth_face_neutral(void); /* [33][3] */
GELOS_API const char *const *gelos_synth_headband_marker_names(void);
GELOS_API const double *gelos_synth_headband_positions(void); /* [4][3] */

#ifdef __cplusplus
}
#endif
#endif
