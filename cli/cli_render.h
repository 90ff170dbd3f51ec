/* gelos command line: takes made ready to draw, for gelos render and
 * gelos review --videos. */
#ifndef GELOS_CLI_RENDER_H
#define GELOS_CLI_RENDER_H

#include "gelos_render.h"
#include "gelos_take.h"

typedef struct cli_render_take_opts {
    const char *labels;      /* face labels (A/B/C); NULL: CORPUS/segment/labels/<utt>.face.lab */
    const char *head_labels; /* head labels (neutral/osc); NULL: CORPUS/hts/head/labels/mono/ */
    const char *neutral;     /* neutral.json; NULL: beside the take */
    int no_labels;           /* do not look for labels in the corpus */
    int quiet;               /* no notes on stderr */
} cli_render_take_opts;

typedef struct cli_render_take {
    gelos_take t; /* absolute positions when neutral_added */
    char *cls;    /* [n_frames] or NULL */
    unsigned *osc, *osc_count;
    uint8_t *blink;
    char *audio;       /* the take's WAV when it exists, or NULL */
    double *neutral;   /* [n_markers][3] the neutral face added back, or NULL */
    int neutral_added; /* a clean take's deltas had the neutral face added */
    int deltas;        /* a clean take drawn as deltas (no neutral.json) */
} cli_render_take;

void cli_render_take_init(cli_render_take *r);
void cli_render_take_free(cli_render_take *r);
/* Load a C3D take for drawing: a take of CORPUS/clean/ (flagged
 * "clean.face" = "delta") gets the neutral face of its session from
 * neutral.json beside it; classes and oscillations from the corpus's label
 * files when they exist (or the files named in o); blinks from the eyelid
 * markers. Prints what goes wrong; a CLI exit code. */
int cli_render_take_load(const char *cmd, const char *path, const cli_render_take_opts *o,
                         cli_render_take *r);
/* The track gelos_faces draws for r (arrays borrowed from r). */
void cli_render_track(const cli_render_take *r, const char *title, gelos_face_track *tr);
/* The face surface of r's marker set, on its neutral face (or its most
 * complete frame). A CLI exit code. */
int cli_render_mesh(const char *cmd, const cli_render_take *r, gelos_face_mesh *mesh);

/* "mp4" when ffmpeg is on PATH, else "avi". */
const char *cli_render_review_ext(void);
/* CORPUS/review/<utt>.<ext> for every take of CORPUS/clean/ (or `only`),
 * at fps. A CLI exit code. */
int cli_render_review_videos(const char *cmd, const char *corpus, const char *only, double fps,
                             const char *ext);

#endif
