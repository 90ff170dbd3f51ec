/* gelos — the generator: a gelos_serve_source that makes every laugh it
 * is asked for from a corpus's trained models (hmm/gelos_laugh.h), so a
 * client hears a new laugh for every seed rather than a replayed take. */
#include "gelos_serve.h"

#include <math.h>
#include <string.h>

#include "gelos_laugh.h"

typedef struct generator {
    gelos_laugh_models m;
    gelos_laugh cur; /* the laugh playing, or the last one played */
    size_t n_markers, n_pcs;
    int laughing;
    size_t done; /* frames of cur given */
} generator;

static void gen_free(generator *g)
{
    if (!g)
        return;
    gelos_laugh_free(&g->cur);
    gelos_laugh_models_free(&g->m);
    gelos_free(g);
}

static void gen_close(void *ud)
{
    gen_free(ud);
}

/* Frame f of the laugh in the head frame, its face PCs beside it. */
static void gen_frame(const generator *g, size_t f, gelos_serve_frame *out)
{
    const gelos_take *t = &g->cur.head_take;
    const gelos_gen_stream *pc = g->cur.face.n_streams ? &g->cur.face.streams[0] : NULL;
    size_t j, m;
    memset(out, 0, sizeof *out);
    for (j = 0; j < 3; j++) {
        out->head_pos[j] = t->head_mask[f] ? t->head_pos[3 * f + j] : NAN;
        out->head_euler[j] = t->head_mask[f] ? t->head_euler[3 * f + j] : NAN;
    }
    for (m = 0; m < g->n_markers; m++)
        for (j = 0; j < 3; j++)
            out->markers[m][j] =
                t->mask[f * t->n_markers + m] ? t->xyz[(f * t->n_markers + m) * 3 + j] : NAN;
    /* the face stream is not MSD: its sequence is every frame */
    if (pc && f < pc->n_seq)
        for (j = 0; j < g->n_pcs; j++)
            out->pcs[j] = pc->par[f * pc->vector_length + j];
}

/* The request as generation options and a face sequence. */
static const char *gen_opts(const generator *g, const gelos_serve_laugh *p, gelos_laugh_opts *o)
{
    gelos_laugh_opts_default(o);
    o->n_osc = p->oscillations;
    if (p->duration > 0)
        o->duration_s = p->duration;
    else if (p->speed > 0)
        o->speed = p->speed;
    /* a corpus without a blink model serves laughs without blinks rather
     * than refusing every one (the blink register starts at 1) */
    o->blinks = p->blinks && g->m.has_blinks;
    o->seed = p->seed;
    o->head_frame = 1;
    return p->preset == GELOS_SERVE_PRESET_CBC ? "C-B-C" : "A-B-A";
}

static gelos_status gen_start(void *ud, const gelos_serve_laugh *p, size_t *n_frames, gelos_diag *d)
{
    generator *g = ud;
    gelos_laugh_opts o;
    gelos_laugh next;
    const char *seq = gen_opts(g, p, &o);
    gelos_status st;
    gelos_laugh_init(&next);
    if ((st = gelos_laugh_generate(&g->m, seq, &o, &next, d)))
        return st;
    if (next.head_take.n_frames < 1 || next.head_take.n_markers != g->n_markers) {
        gelos_laugh_free(&next);
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                              "a generated laugh of %zu markers, where the server has %zu",
                              next.head_take.n_markers, g->n_markers);
    }
    gelos_laugh_free(&g->cur);
    g->cur = next;
    g->laughing = 1;
    g->done = 0;
    *n_frames = g->cur.head_take.n_frames;
    return GELOS_OK;
}

static gelos_status gen_pull(void *ud, gelos_serve_frame *out, size_t max, size_t *n, gelos_diag *d)
{
    generator *g = ud;
    size_t i;
    (void)d;
    for (i = 0; i < max; i++) {
        if (g->laughing && g->done < g->cur.head_take.n_frames) {
            gen_frame(g, g->done, &out[i]);
            out[i].laughing = 1;
            out[i].laugh_frame = (uint32_t)g->done;
            g->done++;
        } else {
            g->laughing = 0;
            gen_frame(g, 0, &out[i]);
        }
    }
    *n = max;
    return GELOS_OK;
}

static void gen_stop(void *ud)
{
    generator *g = ud;
    g->laughing = 0;
}

gelos_status gelos_serve_gen_source_open(gelos_serve_source *src, const char *corpus, gelos_diag *d)
{
    generator *g = NULL;
    gelos_serve_laugh first;
    size_t n;
    gelos_status st;
    memset(src, 0, sizeof *src);
    if (!(g = gelos_calloc(1, sizeof *g)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, corpus, 0, 0, -1, "out of memory");
    gelos_laugh_models_init(&g->m);
    gelos_laugh_init(&g->cur);
    if ((st = gelos_laugh_models_load(corpus, &g->m, d)))
        goto fail;
    /* The neutral frames before the first laugh are those a default laugh
     * starts with, as after every laugh; generating it here also proves
     * the models work before a client asks, and gives the marker and PC
     * counts. */
    memset(&first, 0, sizeof first);
    first.seed = 1;
    first.blinks = 1;
    g->n_markers = g->m.pca_face.dim / 3;
    if (g->n_markers < 1 || g->n_markers > GELOS_SERVE_MAX_MARKERS) {
        st = gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, corpus, 0, 0, -1,
                            "expected 1 to %d face markers, found %zu", GELOS_SERVE_MAX_MARKERS,
                            g->n_markers);
        goto fail;
    }
    if ((st = gen_start(g, &first, &n, d)))
        goto fail;
    g->n_pcs = g->cur.face.n_streams ? g->cur.face.streams[0].vector_length : 0;
    if (g->n_pcs > GELOS_SERVE_MAX_PCS)
        g->n_pcs = GELOS_SERVE_MAX_PCS;
    g->laughing = 0;
    src->ud = g;
    src->n_markers = g->n_markers;
    src->n_pcs = g->n_pcs;
    src->start = gen_start;
    src->pull = gen_pull;
    src->stop = gen_stop;
    src->close = gen_close;
    return GELOS_OK;
fail:
    gen_free(g);
    return st;
}
