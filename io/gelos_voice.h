/* gelos — HSMM voices: the model a trainer writes and a generator reads,
 * in gelos's own exact text format and as hts_engine's .htsvoice.
 * Spec: io/voice.c (gelos model file), io/htsvoice.c (.htsvoice).
 *
 * A voice is what hts_engine API 1.10 calls one: NUM_STATES emitting states
 * shared by every stream, a duration model, and per stream one decision
 * tree per state whose leaves index the stream's pdfs (diagonal Gaussians
 * over the statics and their dynamic features, with an MSD weight for MSD
 * streams), optionally a global-variance pdf. The questions the trees ask
 * are one question set for the whole voice.
 *
 * All of it is plain data the caller owns (gelos_voice_free releases it):
 * the trainer fills one, the writers write it, the readers fill one.
 *
 * Trees. nodes[0] is the root. A question node asks questions[question]
 * of a full-context label and goes to `yes` when any of its patterns
 * match, to `no` otherwise; a leaf (question == -1) gives `pdf`, a 0-based
 * index into the tree's pdfs. A tree that is a single leaf is allowed (one
 * pdf for every context).
 */
#ifndef GELOS_VOICE_H
#define GELOS_VOICE_H

#include "gelos_core.h"
#include "gelos_hts.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GELOS_VOICE_MAX_WINDOWS 3
#define GELOS_VOICE_MAX_WIN_LEN 9 /* coefficients of one window (odd) */

typedef struct gelos_tree_node {
    int32_t question; /* index into gelos_voice.questions; -1: a leaf */
    int32_t no, yes;  /* question node: children, indices into nodes */
    int32_t pdf;      /* leaf: 0-based index into the tree's pdfs */
} gelos_tree_node;

typedef struct gelos_tree {
    size_t n_nodes;
    gelos_tree_node *nodes; /* owned; nodes[0] is the root */
    size_t n_pdfs;          /* the leaves' pdf indices are 0..n_pdfs-1, each used once */
} gelos_tree;

/* The 0-based pdf index a label reaches in tree t, or -1 when a node is
 * malformed (a child or question out of range; never for a tree a reader
 * accepted or gelos_voice_check passed). */
GELOS_API int32_t gelos_tree_lookup(const gelos_tree *t, const gelos_hts_qset *qs,
                                    const char *label);

/* One pdf as doubles: mean[len], var[len], then (MSD streams) one weight:
 * the probability of the multi-space "voiced" space. */
typedef struct gelos_vstream {
    char name[32];                           /* "face", "head", "mgc", "lf0", ... */
    size_t vector_length;                    /* statics per frame */
    size_t n_windows;                        /* 1..GELOS_VOICE_MAX_WINDOWS (static first) */
    size_t win_len[GELOS_VOICE_MAX_WINDOWS]; /* odd */
    double win[GELOS_VOICE_MAX_WINDOWS][GELOS_VOICE_MAX_WIN_LEN]; /* coefficients, centred */
    int is_msd;
    /* one tree per emitting state, trees[s] for state s (0-based) */
    gelos_tree *trees; /* [n_states], owned */
    /* pdfs of tree s: pdf[s][i * pdf_size(stream) ...]; see gelos_vstream_pdf_size */
    double **pdf;       /* [n_states] arrays, owned */
    int use_gv;         /* a GV pdf is present and used */
    gelos_tree gv_tree; /* GV tree (single leaf when the voice has none) */
    double *gv_pdf;     /* gv_tree.n_pdfs x (mean[L], var[L]): L = vector_length */
} gelos_vstream;

typedef struct gelos_voice {
    char format_version[16]; /* "1.0" */
    char name[64];           /* voice / stream name */
    char comment[256];
    double rate; /* frames per second: SAMPLING_FREQUENCY / FRAME_PERIOD */
    size_t sampling_frequency, frame_period; /* as the .htsvoice has them (100 and 1 for gelos) */
    size_t n_states;                         /* emitting states per label */
    gelos_hts_qset questions;                /* owned */
    gelos_tree dur_tree;                     /* one tree for the durations */
    double *dur_pdf; /* dur_tree.n_pdfs x (mean[n_states], var[n_states]), frames */
    size_t n_streams;
    gelos_vstream *streams; /* [n_streams], owned */
    /* hts_engine's GV_OFF_CONTEXT: labels matching any of these patterns get no GV */
    size_t n_gv_off;
    char **gv_off; /* owned patterns */
} gelos_voice;

/* Doubles per pdf of stream s: 2 * vector_length * n_windows (+ 1 if MSD). */
static inline size_t gelos_vstream_pdf_size(const gelos_vstream *s)
{
    return 2 * s->vector_length * s->n_windows + (s->is_msd ? 1 : 0);
}

/* Empty voice (no allocation). */
GELOS_API void gelos_voice_init(gelos_voice *v);
/* Release everything and empty the struct; NULL accepted. */
GELOS_API void gelos_voice_free(gelos_voice *v);
GELOS_API void gelos_tree_free(gelos_tree *t);
/* A deep copy of `t` into `out` (overwritten). */
GELOS_API gelos_status gelos_tree_copy(gelos_tree *out, const gelos_tree *t);

/* Consistency: sizes, every node's children and question in range, no node
 * reached twice, every leaf's pdf in range and every pdf used, variances
 * positive and finite, MSD weights in [0, 1]. GELOS_ERR_INVALID with the
 * stream, state and node in d. */
GELOS_API gelos_status gelos_voice_check(const gelos_voice *v, gelos_diag *d);

/* ---- gelos's model file (io/voice.c) -------------------------------------
 * Text, one voice, first line "gelos-voice 1"; every number as the
 * shortest decimal that reads back exactly (gelos_fmt_double), so a voice
 * written and read back is the same bits. The writer's path variant is
 * atomic. Readers: errors give path:line:col; `v` is overwritten and left
 * empty on failure. */
GELOS_API gelos_status gelos_voice_write_file(FILE *f, const gelos_voice *v, gelos_diag *d);
GELOS_API gelos_status gelos_voice_write_path(const char *path, const gelos_voice *v,
                                              gelos_diag *d);
GELOS_API gelos_status gelos_voice_read_src(gelos_src *s, gelos_voice *v, gelos_diag *d);
GELOS_API gelos_status gelos_voice_read_path(const char *path, gelos_voice *v, gelos_diag *d);
GELOS_API gelos_status gelos_voice_read_file(FILE *f, const char *name, gelos_voice *v,
                                             gelos_diag *d);
GELOS_API gelos_status gelos_voice_read_mem(const void *data, size_t n, const char *name,
                                            gelos_voice *v, gelos_diag *d);

/* One tree in HTS's text form (HHEd's TB output, the trees of a
 * .htsvoice): the `{*}[state]` header with `pattern` (e.g. "{*}[2]"),
 * then `{ ... }` of "id question no yes" lines, leaves named
 * "<leaf_prefix>_<1-based pdf>", questions by name, children NO then YES. */
GELOS_API gelos_status gelos_tree_write_hts(FILE *f, const gelos_tree *t, const gelos_hts_qset *qs,
                                            const char *pattern, const char *leaf_prefix,
                                            gelos_diag *d);

/* ---- .htsvoice, hts_engine API 1.10 (io/htsvoice.c) ----------------------
 * Writer: the voice as hts_engine_API 1.10 loads it: [GLOBAL], [STREAM],
 * [POSITION], [DATA] with the questions and trees in text and the pdfs as
 * little-endian float32 (one uint32 leaf count per tree, then the pdfs).
 * With `pad_for_program` set and a single stream, a second 1-dimensional
 * constant stream ("pad", one pdf, mean 0) is added so /usr/bin/hts_engine,
 * which wants 2 or 3 streams, runs the voice. Atomic path variant.
 *
 * Reader: any hts_engine API 1.10 voice (several streams, MSD, GV, GV
 * trees, GV_OFF_CONTEXT); float32 values widened to double. Errors name the
 * header line or the byte of [DATA] at fault. */
GELOS_API gelos_status gelos_htsvoice_write_file(FILE *f, const gelos_voice *v, int pad_for_program,
                                                 gelos_diag *d);
GELOS_API gelos_status gelos_htsvoice_write_path(const char *path, const gelos_voice *v,
                                                 int pad_for_program, gelos_diag *d);
GELOS_API gelos_status gelos_htsvoice_read_src(gelos_src *s, gelos_voice *v, gelos_diag *d);
GELOS_API gelos_status gelos_htsvoice_read_path(const char *path, gelos_voice *v, gelos_diag *d);
GELOS_API gelos_status gelos_htsvoice_read_file(FILE *f, const char *name, gelos_voice *v,
                                                gelos_diag *d);
GELOS_API gelos_status gelos_htsvoice_read_mem(const void *data, size_t n, const char *name,
                                               gelos_voice *v, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
