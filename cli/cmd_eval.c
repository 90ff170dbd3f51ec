/* gelos eval: objective scores of the paper's Table 4 methods on the
 * held-out takes.
 *
 * It lives in cli/ because it combines peer stages, which only the CLI may:
 * hmm's generation (gelos_laugh.h, gelos_generate.h) and training of the
 * Method 2 model, annotate's oscillation detector (gelos_osc_minima), the
 * corpus loader of segment, render's plots. The measurements themselves are
 * hmm's gelos_eval stages.
 *
 * Every method is compared with the original in the space segment
 * measured it in: face markers in the head frame as deltas from the
 * session's neutral face (mm), head translations (mm, minus the neutral's)
 * and rotations (degrees). Principal-component scores are the projections
 * on CORPUS/segment/pca_{face,head}.txt (4 PCs), so Method 2, whose own PCA
 * mixes the face and the head translations, is scored on the same axes. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "cli_render.h"
#include "gelos_annotate.h"
#include "gelos_c3d.h"
#include "gelos_eval.h"
#include "gelos_generate.h"
#include "gelos_guard.h"
#include "gelos_hsmm.h"
#include "gelos_json.h"
#include "gelos_laugh.h"
#include "gelos_provenance.h"
#include "gelos_render.h"
#include "gelos_segment.h"
#include "gelos_text.h"

const cli_cmd cli_cmd_eval = {
    "eval",
    "eval CORPUS [options]",
    "objective scores of the paper's Table 4 methods on the held-out takes",
    "Generates every test take of CORPUS/hts/face/scp/test.scp with its original label\n"
    "times imposed, as the paper's Table 4: Method 1 the original, Method 2 one PCA over\n"
    "the face and head translations with the face labels (models/method2/, trained first\n"
    "when absent), Method 3 separate face and head models, Method 4 = 3 + blinks; and two\n"
    "baselines: each class's mean PCs held over its labels, and a still head. Per method:\n"
    "face-marker RMSE (head frame) and head-translation RMSE in mm, correlation and GV\n"
    "ratio (generated over original variance) of the 4 face and 4 head PCs, the error in\n"
    "the number of head oscillations found by annotate's detector on head PC1, and the\n"
    "blink rate and durations (Method 4 against the original, gelos_blink_detect). Means\n"
    "over takes with 95 % bootstrap intervals. Writes CORPUS/eval/report.txt,\n"
    "report.json, pcs_<take>.png and c3d/<take>.{original,method3}.c3d for the plotted\n"
    "takes, and per test take <take>.mp4 (.avi without ffmpeg): the original and the\n"
    "laughs of Methods 2-4 side by side, as the paper's test videos (not with\n"
    "--no-videos). A corpus without models or without test takes is an error; nothing is\n"
    "written then.",
    cmd_eval,
};

enum { M_ORIG, M_2, M_3, M_4, M_MEAN, M_STILL, N_METHODS };
static const char *const method_id[N_METHODS] = {"method1", "method2",       "method3",
                                                 "method4", "baseline_mean", "baseline_still"};
static const char *const method_name[N_METHODS] = {
    "Method 1 (original)",   "Method 2 (one PCA, face labels)", "Method 3 (face + head models)",
    "Method 4 (3 + blinks)", "baseline: class means",           "baseline: still head"};

#define K 4 /* PCs scored */
/* metrics of a take: face RMSE, head RMSE, face corr[K], head corr[K],
 * face GV[K], head GV[K], oscillation count error */
enum {
    X_FRMSE,
    X_HRMSE,
    X_FCORR,
    X_HCORR = X_FCORR + K,
    X_FGV = X_HCORR + K,
    X_HGV = X_FGV + K,
    X_OSC = X_HGV + K,
    N_X
};
#define MAX_MIN 512

typedef struct eval_ctx {
    int no_test; /* the corpus holds no test takes */
    const char *corpus;
    const cli_eval_opts *o;
    gelos_laugh_models m;
    gelos_voice v2;
    gelos_pca_model pca2;
    gelos_corpus_data sd;
    size_t fd, n_test;
    char **test;       /* [n_test] names */
    size_t *test_take; /* [n_test] index into sd */
    double *x;         /* [N_METHODS][N_X][n_test] */
    double fmean[3][K], hmean[2][K], still[6];
    /* blinks: per test take original and method 4 rate per minute */
    int has_blinks;
    double *brate[2];
    double *bdur[2]; /* pooled durations, s */
    size_t nbdur[2], cap_bdur[2];
    size_t *osc_orig, *osc_gen; /* [n_test] oscillations (original, method 3) */
} eval_ctx;

static double *X(eval_ctx *c, int m, int x, size_t t)
{
    return &c->x[((size_t)m * N_X + (size_t)x) * c->n_test + t];
}

static gelos_status nomem(gelos_diag *d)
{
    return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
}

static int exists(const char *p)
{
    FILE *f = fopen(p, "rb");
    if (f)
        fclose(f);
    return f != NULL;
}

/* the centre of a full-context label, "A-B+A" -> "B", "x^x-osc+osc=..." -> "osc" */
static void centre(const char *lab, char *buf, size_t n)
{
    const char *a = strchr(lab, '-'), *b;
    size_t k;
    a = a ? a + 1 : lab;
    b = strchr(a, '+');
    k = b ? (size_t)(b - a) : strlen(a);
    if (k >= n)
        k = n - 1;
    memcpy(buf, a, k);
    buf[k] = 0;
}

static size_t to_frame(long long t, double rate)
{
    return t <= 0 ? 0 : (size_t)llround((double)t * 1e-7 * rate);
}

static gelos_status read_lab(const char *corpus, const char *stream, const char *name,
                             gelos_htk_lab *lab, gelos_diag *d)
{
    char *p = gelos_asprintf("%s/hts/%s/labels/full/%s.lab", corpus, stream, name);
    gelos_status st = p ? gelos_htk_lab_read_path(p, lab, d) : nomem(d);
    gelos_free(p);
    return st;
}

static gelos_status read_test(eval_ctx *c, gelos_diag *d)
{
    char *p = gelos_asprintf("%s/hts/face/scp/test.scp", c->corpus), line[4096];
    FILE *f;
    gelos_status st = GELOS_OK;
    size_t cap = 0;
    if (!p)
        return nomem(d);
    if (!(f = fopen(p, "r"))) {
        st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, p, 0, 0, -1,
                            "no test split (run 'gelos annotate' first)");
        gelos_free(p);
        return st;
    }
    while (st == GELOS_OK && fgets(line, sizeof line, f)) {
        char *b = strrchr(line, '/'), *e;
        b = b ? b + 1 : line;
        line[strcspn(line, "\r\n")] = 0;
        if ((e = strrchr(b, '.')))
            *e = 0;
        if (!*b)
            continue;
        if (c->n_test == cap) {
            char **nt = gelos_reallocarray(c->test, (cap = cap ? 2 * cap : 32), sizeof *nt);
            if (!nt) {
                st = nomem(d);
                break;
            }
            c->test = nt;
        }
        if (!(c->test[c->n_test] = gelos_strdup(b)))
            st = nomem(d);
        else
            c->n_test++;
    }
    fclose(f);
    if (st == GELOS_OK && c->n_test == 0) {
        c->no_test = 1;
        st = gelos_diag_set(d, GELOS_ERR_INVALID, p, 0, 0, -1,
                            "no test takes: nothing to evaluate on");
    }
    gelos_free(p);
    return st;
}

/* Method 2 needs its own model; train it as `gelos train --stream method2` would. */
static gelos_status method2_model(eval_ctx *c, gelos_diag *d)
{
    char *vp = gelos_asprintf("%s/models/method2/voice.gelos", c->corpus);
    char *pp = gelos_asprintf("%s/hts/method2/pca.txt", c->corpus);
    gelos_status st = GELOS_OK;
    if (!vp || !pp) {
        st = nomem(d);
        goto done;
    }
    if (!exists(vp)) {
        gelos_train_opts to;
        gelos_train_corpus_run run;
        gelos_train_corpus_summary s;
        gelos_train_opts_default(&to);
        to.n_states = 0;
        to.jobs = 2;
        memset(&run, 0, sizeof run);
        memset(&s, 0, sizeof s);
        if (!c->o->quiet)
            printf("eval: models/method2/ is absent, training it (Method 2)\n");
        st = gelos_train_corpus(c->corpus, "method2", &to, &run, &s, d);
        gelos_train_log_free(&s.log);
        if (st)
            goto done;
    }
    if ((st = gelos_voice_read_path(vp, &c->v2, d)) ||
        (st = gelos_pca_model_read_path(pp, &c->pca2, d)))
        goto done;
    if (c->pca2.dim != c->fd + 3 || c->pca2.n_comp < K || c->v2.n_streams < 1)
        st =
            gelos_diag_set(d, GELOS_ERR_INVALID, pp, 0, 0, -1,
                           "Method 2 PCA of %zu dimensions, %zu components; expected %zu and >= %d",
                           c->pca2.dim, c->pca2.n_comp, c->fd + 3, K);
done:
    gelos_free(vp);
    gelos_free(pp);
    return st;
}

static size_t take_index(const gelos_corpus_data *sd, const char *name)
{
    size_t i;
    for (i = 0; i < sd->n_takes; i++)
        if (strcmp(sd->names[i], name) == 0)
            return i;
    return (size_t)-1;
}

/* Per class the mean of its training frames' PCs (face A/B/C; head
 * neutral/osc), and the still head: the mean pose of neutral head frames. */
static gelos_status class_means(eval_ctx *c, gelos_diag *d)
{
    double fs[3][K] = {{0}}, hs[2][K] = {{0}}, ps[6] = {0}, pc[K];
    size_t fn[3] = {0}, hn[2] = {0}, i, l, t, q, j;
    gelos_status st = GELOS_OK;
    for (i = 0; i < c->sd.n_takes && st == GELOS_OK; i++) {
        const double rate = c->sd.rates[i];
        const size_t off = c->sd.offset[i], n = c->sd.offset[i + 1] - off;
        int test = 0;
        gelos_htk_lab fl, hl;
        for (j = 0; j < c->n_test; j++)
            test |= c->test_take[j] == i;
        if (test)
            continue;
        gelos_htk_lab_init(&fl);
        gelos_htk_lab_init(&hl);
        if (read_lab(c->corpus, "face", c->sd.names[i], &fl, d) != GELOS_OK ||
            read_lab(c->corpus, "head", c->sd.names[i], &hl, d) != GELOS_OK) {
            /* a take annotate left out of the corpus trains nothing */
            gelos_htk_lab_free(&fl);
            gelos_htk_lab_free(&hl);
            gelos_diag_init(d);
            continue;
        }
        for (l = 0; l < fl.n; l++) {
            char cl[64];
            int k;
            centre(fl.segs[l].label, cl, sizeof cl);
            k = cl[0] - 'A';
            if (k < 0 || k > 2 || cl[1])
                continue;
            for (t = to_frame(fl.segs[l].start, rate); t < to_frame(fl.segs[l].end, rate) && t < n;
                 t++) {
                gelos_pca_model_project(&c->m.pca_face, c->sd.face + (off + t) * c->fd, K, pc);
                for (q = 0; q < K; q++)
                    fs[k][q] += pc[q];
                fn[k]++;
            }
        }
        for (l = 0; l < hl.n; l++) {
            char cl[64];
            int k;
            centre(hl.segs[l].label, cl, sizeof cl);
            k = strcmp(cl, "osc") == 0 ? 1 : strcmp(cl, "neutral") == 0 ? 0 : -1;
            if (k < 0)
                continue;
            for (t = to_frame(hl.segs[l].start, rate); t < to_frame(hl.segs[l].end, rate) && t < n;
                 t++) {
                gelos_pca_model_project(&c->m.pca_head, c->sd.head + (off + t) * 6, K, pc);
                for (q = 0; q < K; q++)
                    hs[k][q] += pc[q];
                hn[k]++;
                if (k == 0)
                    for (q = 0; q < 6; q++)
                        ps[q] += c->sd.head[(off + t) * 6 + q];
            }
        }
        gelos_htk_lab_free(&fl);
        gelos_htk_lab_free(&hl);
    }
    for (q = 0; q < K; q++) {
        for (j = 0; j < 3; j++)
            c->fmean[j][q] = fn[j] ? fs[j][q] / (double)fn[j] : 0;
        for (j = 0; j < 2; j++)
            c->hmean[j][q] = hn[j] ? hs[j][q] / (double)hn[j] : 0;
    }
    for (q = 0; q < 6; q++)
        c->still[q] = hn[0] ? ps[q] / (double)hn[0] : 0;
    return st;
}

/* Oscillations inside the take's laughs: annotate's boundaries on
 * oriented head PC1, one oscillation between successive boundaries. */
static size_t count_osc(const eval_ctx *c, const double *head6, size_t n, double rate,
                        const gelos_htk_lab *fl)
{
    double *s = gelos_mallocarray(n + 1, sizeof *s), pc[K];
    size_t t, l, total = 0, mins[MAX_MIN], nm;
    gelos_osc_opts oo;
    if (!s)
        return 0;
    gelos_osc_opts_default(&oo);
    for (t = 0; t < n; t++) {
        gelos_pca_model_project(&c->m.pca_head, head6 + t * 6, K, pc);
        s[t] = c->m.head_sign * pc[0];
    }
    for (l = 0; l < fl->n; l++) {
        char cl[64];
        size_t b0 = to_frame(fl->segs[l].start, rate), b1 = to_frame(fl->segs[l].end, rate);
        centre(fl->segs[l].label, cl, sizeof cl);
        if (strcmp(cl, "B") != 0 || b1 > n)
            b1 = b1 > n ? n : b1;
        if (strcmp(cl, "B") != 0 || b0 >= b1)
            continue;
        if (gelos_osc_minima(s, n, rate, b0, b1, &oo, mins, MAX_MIN, &nm) == GELOS_OK && nm > 1)
            total += nm - 1;
    }
    gelos_free(s);
    return total;
}

static void score(eval_ctx *c, int m, size_t ti, const double *of, const double *oh,
                  const double *gf, const double *gh, size_t n)
{
    double *po = gelos_mallocarray(n * 4 * K + 1, sizeof *po), *pg = po + n * 2 * K;
    size_t t, q;
    if (!po)
        return;
    *X(c, m, X_FRMSE, ti) = gelos_eval_marker_rmse(gf, of, n, c->fd / 3, c->fd, NULL);
    *X(c, m, X_HRMSE, ti) = gelos_eval_marker_rmse(gh, oh, n, 1, 6, NULL);
    for (t = 0; t < n; t++) {
        gelos_pca_model_project(&c->m.pca_face, of + t * c->fd, K, po + t * 2 * K);
        gelos_pca_model_project(&c->m.pca_head, oh + t * 6, K, po + t * 2 * K + K);
        gelos_pca_model_project(&c->m.pca_face, gf + t * c->fd, K, pg + t * 2 * K);
        gelos_pca_model_project(&c->m.pca_head, gh + t * 6, K, pg + t * 2 * K + K);
    }
    for (q = 0; q < 2 * K; q++) {
        double vo = gelos_eval_var(po + q, n, 2 * K), vg = gelos_eval_var(pg + q, n, 2 * K);
        int head = q >= K;
        *X(c, m, (head ? X_HCORR : X_FCORR) + (int)(q % K), ti) =
            gelos_eval_corr(po + q, pg + q, n, 2 * K);
        *X(c, m, (head ? X_HGV : X_FGV) + (int)(q % K), ti) = vo > 0 ? vg / vo : 0;
    }
    gelos_free(po);
}

static gelos_status push_dur(eval_ctx *c, int w, double s)
{
    if (c->nbdur[w] == c->cap_bdur[w]) {
        double *nb = gelos_grow(c->bdur[w], &c->cap_bdur[w], c->cap_bdur[w] + 1, sizeof *nb, 64);
        if (!nb)
            return GELOS_ERR_NOMEM;
        c->bdur[w] = nb;
    }
    c->bdur[w][c->nbdur[w]++] = s;
    return GELOS_OK;
}

/* blinks of a take found by the detector: rate per minute, durations kept */
static gelos_status blinks_of(eval_ctx *c, int w, size_t ti, const gelos_take *t)
{
    double *open = gelos_mallocarray(t->n_frames + 1, sizeof *open);
    gelos_blink *b = NULL;
    size_t nb = 0, i;
    gelos_diag dd;
    gelos_status st;
    gelos_diag_init(&dd);
    if (!open)
        return GELOS_ERR_NOMEM;
    if ((st = gelos_blink_opening(t, open, &dd)) == GELOS_OK &&
        (st = gelos_blink_detect(open, t->n_frames, t->rate, NULL, &b, &nb)) == GELOS_OK) {
        c->brate[w][ti] = (double)nb / ((double)t->n_frames / t->rate / 60.0);
        for (i = 0; i < nb && st == GELOS_OK; i++)
            st = push_dur(c, w, (double)b[i].len / t->rate);
    }
    gelos_free(b);
    gelos_free(open);
    return st;
}

typedef struct gen_out {
    double *face, *head; /* [n][fd], [n][6] */
} gen_out;

/* The laugh of Method 3 (blinks 0) or 4 (1) for one test take. */
static gelos_status gen_laugh(eval_ctx *c, size_t ti, const gelos_htk_lab *fl,
                              const gelos_htk_lab *hl, int blinks, size_t n, gen_out *g3,
                              gelos_take *world, gelos_diag *d)
{
    char seq[4096] = "";
    size_t l, t, q, len = 0;
    gelos_laugh_opts o;
    gelos_laugh g;
    gelos_status st;
    const gelos_gen_stream *fs, *hs;
    for (l = 0; l < fl->n; l++) {
        char cl[64];
        centre(fl->segs[l].label, cl, sizeof cl);
        len += (size_t)snprintf(seq + len, len < sizeof seq ? sizeof seq - len : 0, "%s%s",
                                l ? "-" : "", cl);
    }
    if (len >= sizeof seq)
        return gelos_diag_set(d, GELOS_ERR_RANGE, NULL, 0, 0, -1, "face sequence too long");
    gelos_laugh_opts_default(&o);
    o.face_times = fl;
    o.head = hl;
    o.blinks = blinks;
    o.seed = c->o->seed + ti;
    o.session = c->sd.sessions[c->test_take[ti]];
    gelos_laugh_init(&g);
    if ((st = gelos_laugh_generate(&c->m, seq, &o, &g, d)))
        return st;
    fs = &g.face.streams[0];
    hs = &g.head.streams[0];
    for (t = 0; t < n; t++) {
        double pf[16] = {0}, ph[16] = {0};
        size_t tf = t < fs->n_seq ? t : fs->n_seq - 1, th = t < hs->n_seq ? t : hs->n_seq - 1;
        for (q = 0; q < fs->vector_length && q < 16; q++)
            pf[q] = fs->par[tf * fs->vector_length + q];
        for (q = 0; q < hs->vector_length && q < 16; q++)
            ph[q] = hs->par[th * hs->vector_length + q];
        ph[0] *= c->m.head_sign;
        gelos_pca_model_reconstruct(&c->m.pca_face, pf, fs->vector_length, g3->face + t * c->fd);
        gelos_pca_model_reconstruct(&c->m.pca_head, ph, hs->vector_length, g3->head + t * 6);
    }
    if (world) {
        gelos_take_free(world);
        st = gelos_take_copy(world, &g.take);
    }
    gelos_laugh_free(&g);
    return st;
}

static gelos_status gen_method2(eval_ctx *c, const char *name, size_t n, gen_out *g2, gelos_diag *d)
{
    gelos_htk_lab lab;
    gelos_gen g;
    gelos_gen_opts go;
    gelos_status st;
    double x[4096];
    size_t t, q, k;
    gelos_htk_lab_init(&lab);
    gelos_gen_init(&g);
    gelos_gen_opts_default(&go);
    go.label_times = 1;
    if ((st = read_lab(c->corpus, "method2", name, &lab, d)) ||
        (st = gelos_generate(&c->v2, &lab, &go, &g, d)))
        goto done;
    k = g.streams[0].vector_length;
    if (k < 4 || k - 3 > c->pca2.n_comp || c->pca2.dim > sizeof x / sizeof *x) {
        st = gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                            "Method 2 model: %zu statics for a PCA of %zu components", k,
                            c->pca2.n_comp);
        goto done;
    }
    for (t = 0; t < n; t++) {
        const double *p =
            g.streams[0].par + (t < g.streams[0].n_seq ? t : g.streams[0].n_seq - 1) * k;
        gelos_pca_model_reconstruct(&c->pca2, p, k - 3, x);
        memcpy(g2->face + t * c->fd, x, c->fd * sizeof *x);
        for (q = 0; q < 3; q++) {
            g2->head[t * 6 + q] = x[c->fd + q];
            g2->head[t * 6 + 3 + q] = p[k - 3 + q];
        }
    }
done:
    gelos_gen_free(&g);
    gelos_htk_lab_free(&lab);
    return st;
}

/* the baselines: class means held over each label; the still head */
static void gen_baselines(eval_ctx *c, const gelos_htk_lab *fl, const gelos_htk_lab *hl,
                          double rate, size_t n, gen_out *gm, gen_out *gs)
{
    size_t l, t;
    for (t = 0; t < n; t++) {
        gelos_pca_model_reconstruct(&c->m.pca_face, c->fmean[0], K, gm->face + t * c->fd);
        gelos_pca_model_reconstruct(&c->m.pca_head, c->hmean[0], K, gm->head + t * 6);
    }
    for (l = 0; l < fl->n; l++) {
        char cl[64];
        int k;
        centre(fl->segs[l].label, cl, sizeof cl);
        k = cl[0] - 'A';
        if (k < 0 || k > 2)
            continue;
        for (t = to_frame(fl->segs[l].start, rate); t < to_frame(fl->segs[l].end, rate) && t < n;
             t++)
            gelos_pca_model_reconstruct(&c->m.pca_face, c->fmean[k], K, gm->face + t * c->fd);
    }
    for (l = 0; l < hl->n; l++) {
        char cl[64];
        centre(hl->segs[l].label, cl, sizeof cl);
        if (strcmp(cl, "osc") != 0)
            continue;
        for (t = to_frame(hl->segs[l].start, rate); t < to_frame(hl->segs[l].end, rate) && t < n;
             t++)
            gelos_pca_model_reconstruct(&c->m.pca_head, c->hmean[1], K, gm->head + t * 6);
    }
    memcpy(gs->face, gm->face, n * c->fd * sizeof *gs->face);
    for (t = 0; t < n; t++)
        memcpy(gs->head + t * 6, c->still, sizeof c->still);
}

/* the face of a take as C3D: markers in the head frame, deltas from the neutral face */
static gelos_status write_face_c3d(const eval_ctx *c, const char *path, const char *name,
                                   const double *face, size_t n, double rate, gelos_diag *d)
{
    gelos_take t;
    size_t i, nm = c->fd / 3;
    gelos_status st;
    memset(&t, 0, sizeof t);
    if ((st = gelos_take_alloc(&t, n, nm, 0)))
        return nomem(d);
    t.rate = rate;
    t.coords = GELOS_COORDS_HEAD;
    st = gelos_take_set_str(&t.name, name);
    for (i = 0; st == GELOS_OK && i < nm; i++)
        st = gelos_take_set_marker_name(&t, i, c->sd.marker_names[i]);
    if (st == GELOS_OK) {
        memcpy(t.xyz, face, n * c->fd * sizeof *face);
        memset(t.mask, 1, n * nm);
        memset(t.flags, GELOS_SAMPLE_OBSERVED, n * nm);
        st = gelos_c3d_write_take_path(path, &t, d);
    } else {
        st = nomem(d);
    }
    gelos_take_free(&t);
    return st;
}

/* pcs_<take>.png (the paper's Fig. 12 for the held-out takes): the first
 * face and head PCs of the original and of Methods 2 and 3, label times
 * imposed; a figure drawn by render like every other picture. */
static void plot_take(const eval_ctx *c, const char *path, const char *name, double rate, size_t n,
                      const double *orig[2], const gen_out *g2, const gen_out *g3, gelos_diag *d)
{
    gelos_figure f;
    double *tt = gelos_mallocarray(n * 7 + 1, sizeof *tt), *y[3];
    const double *face[3] = {orig[0], g2->face, g3->face}, *hd[3] = {orig[1], g2->head, g3->head};
    static const char *const names[3] = {"original", "Method 2", "Method 3"};
    gelos_rgb col[3];
    size_t t, q, s;
    char title[256];
    if (!tt)
        return;
    gelos_figure_init(&f, 1400, 1000);
    for (s = 0; s < 3; s++)
        col[s] = gelos_method_colour((int)s + 1);
    for (s = 0; s < 3; s++)
        y[s] = tt + n * (1 + 2 * s);
    for (t = 0; t < n; t++)
        tt[t] = (double)t / rate;
    snprintf(title, sizeof title,
             "%s: principal components, original and generated (label times imposed)", name);
    gelos_fig_suptitle(&f, title);
    for (q = 0; q < 2 * K; q++) {
        double lo = INFINITY, hi = -INFINITY, pc[K];
        int head = q >= K;
        char pt[64];
        for (s = 0; s < 3; s++)
            for (t = 0; t < n; t++) {
                if (head)
                    gelos_pca_model_project(&c->m.pca_head, hd[s] + t * 6, K, pc);
                else
                    gelos_pca_model_project(&c->m.pca_face, face[s] + t * c->fd, K, pc);
                y[s][t] = pc[q % K] * (head && q % K == 0 ? c->m.head_sign : 1);
                if (y[s][t] < lo)
                    lo = y[s][t];
                if (y[s][t] > hi)
                    hi = y[s][t];
            }
        if (!(hi > lo))
            hi = lo + 1;
        gelos_fig_panel(&f, head, (int)(q % K), 2, K);
        snprintf(pt, sizeof pt, "%s PC%zu", head ? "head" : "face", q % K + 1);
        gelos_fig_axes(&f, 0, (double)n / rate, lo, hi, q % K == K - 1 ? "time (s)" : NULL, NULL,
                       pt, 0);
        gelos_fig_grid(&f);
        gelos_fig_line(&f, tt, y[0], n, col[0], 3);
        gelos_fig_line_dashed(&f, tt, y[1], n, col[1], 2);
        gelos_fig_line(&f, tt, y[2], n, col[2], 2);
        if (q == 0)
            gelos_fig_legend(&f, names, col, 3, GELOS_LEGEND_TOP_RIGHT);
    }
    gelos_figure_write_png(&f, path, d);
    gelos_figure_free(&f);
    gelos_free(tt);
}

/* A take of the lab frame from face deltas [n][fd] and head values [n][6]
 * (translations from the neutral head position, rotations scaled), as
 * gelos_laugh_synthesize builds a generated laugh: the session's neutral
 * face added back and carried by the head. */
static gelos_status lab_take(const eval_ctx *c, size_t ti, const double *face, const double *head,
                             size_t n, double rate, gelos_take *t, gelos_diag *d)
{
    const gelos_neutral_session *ns =
        gelos_neutral_file_session(&c->m.neutral, c->sd.sessions[c->test_take[ti]]);
    size_t f, i, k, nm = c->fd / 3;
    gelos_status st;
    memset(t, 0, sizeof *t);
    if (!ns || ns->n_markers != nm)
        return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, NULL, 0, 0, -1,
                              "no neutral face of %zu markers for session %s", nm,
                              c->sd.sessions[c->test_take[ti]]);
    if ((st = gelos_take_alloc(t, n, nm, 1)))
        return nomem(d);
    t->rate = rate;
    t->coords = GELOS_COORDS_LAB;
    st = gelos_take_set_str(&t->name, c->test[ti]);
    for (i = 0; st == GELOS_OK && i < nm; i++)
        st = gelos_take_set_marker_name(t, i, ns->names[i]);
    if (st) {
        gelos_take_free(t);
        return nomem(d);
    }
    for (f = 0; f < n; f++) {
        double e[3], q[4], pos[3];
        for (k = 0; k < 3; k++) {
            pos[k] = head[f * 6 + k] + ns->head_pos[k];
            e[k] = head[f * 6 + 3 + k] / ns->head_rotation_scale;
        }
        gelos_euler_to_quat(e, q);
        gelos_take_set_head(t, f, q, pos);
        for (i = 0; i < nm; i++) {
            double p[3], r[3];
            for (k = 0; k < 3; k++)
                p[k] = face[f * c->fd + 3 * i + k] + ns->face[3 * i + k];
            gelos_quat_rotate(q, p, r);
            for (k = 0; k < 3; k++)
                r[k] += pos[k];
            gelos_take_set_sample(t, f, i, r, 0);
        }
    }
    return GELOS_OK;
}

/* CORPUS/eval/<take>.mp4 (.avi without ffmpeg): the original and Methods
 * 2-4 side by side, as the paper's test videos, drawn by gelos render from
 * C3D files beside the video that are removed after. */
static int write_video(const eval_ctx *c, size_t ti, const gen_out *g, const gelos_take *m4,
                       double rate, size_t n, gelos_diag *d)
{
    static const char *const tag[4] = {"original", "method2", "method3", "method4"};
    char *paths[4] = {NULL, NULL, NULL, NULL}, *out, *argv[16];
    const int ms[3] = {M_ORIG, M_2, M_3};
    int slots[4] = {-1, -1, -1, -1};
    size_t i;
    int argc = 0, r = CLI_FAILED;
    gelos_status st = GELOS_OK;
    out = gelos_asprintf("%s/eval/%s.%s", c->corpus, c->test[ti], cli_render_review_ext());
    /* named as the atomic writer's temporaries (the next writer's sweep
     * knows them by the pid) and registered, so a signal removes them */
    for (i = 0; i < 4; i++)
        if (!(paths[i] = gelos_asprintf("%s/eval/%s.c3d.tmp-%ld-%s.c3d", c->corpus, c->test[ti],
                                        (long)getpid(), tag[i])))
            st = GELOS_ERR_NOMEM;
        else
            slots[i] = gelos_cleanup_add(paths[i], 0);
    if (!out || st) {
        nomem(d);
        goto done;
    }
    for (i = 0; i < 4 && st == GELOS_OK; i++) {
        gelos_take t;
        if (i == 3) {
            st = gelos_c3d_write_take_path(paths[i], m4, d);
            continue;
        }
        if ((st = lab_take(c, ti, g[ms[i]].face, g[ms[i]].head, n, rate, &t, d)) == GELOS_OK)
            st = gelos_c3d_write_take_path(paths[i], &t, d);
        gelos_take_free(&t);
    }
    if (st)
        goto done;
    argv[argc++] = "render";
    argv[argc++] = "--side-by-side";
    argv[argc++] = "--no-labels";
    argv[argc++] = "--no-audio";
    argv[argc++] = "--titles";
    argv[argc++] = "original,Method 2,Method 3,Method 4";
    for (i = 0; i < 4; i++)
        argv[argc++] = paths[i];
    argv[argc++] = "-o";
    argv[argc++] = out;
    argv[argc] = NULL;
    r = cmd_render(argc, argv);
done:
    for (i = 0; i < 4; i++) {
        if (paths[i])
            remove(paths[i]);
        gelos_cleanup_remove(slots[i]);
        gelos_free(paths[i]);
    }
    gelos_free(out);
    return st ? CLI_FAILED : r;
}

static gelos_status eval_take(eval_ctx *c, size_t ti, gelos_diag *d)
{
    const size_t si = c->test_take[ti], off = c->sd.offset[si], n = c->sd.offset[si + 1] - off;
    const double rate = c->sd.rates[si];
    const double *of = c->sd.face + off * c->fd, *oh = c->sd.head + off * 6;
    const char *name = c->test[ti];
    gelos_htk_lab fl, hl;
    gen_out g[N_METHODS];
    gelos_take world, orig;
    double *buf;
    size_t m;
    gelos_status st;
    gelos_htk_lab_init(&fl);
    gelos_htk_lab_init(&hl);
    memset(&world, 0, sizeof world);
    memset(&orig, 0, sizeof orig);
    if (!(buf = gelos_mallocarray(N_METHODS * n * (c->fd + 6) + 1, sizeof *buf)))
        return nomem(d);
    for (m = 0; m < N_METHODS; m++) {
        g[m].face = buf + m * n * (c->fd + 6);
        g[m].head = g[m].face + n * c->fd;
    }
    memcpy(g[M_ORIG].face, of, n * c->fd * sizeof *of);
    memcpy(g[M_ORIG].head, oh, n * 6 * sizeof *oh);
    if ((st = read_lab(c->corpus, "face", name, &fl, d)) ||
        (st = read_lab(c->corpus, "head", name, &hl, d)) ||
        (st = gen_method2(c, name, n, &g[M_2], d)) ||
        (st = gen_laugh(c, ti, &fl, &hl, 0, n, &g[M_3], NULL, d)) ||
        (st = gen_laugh(c, ti, &fl, &hl, c->has_blinks, n, &g[M_4], &world, d)))
        goto done;
    gen_baselines(c, &fl, &hl, rate, n, &g[M_MEAN], &g[M_STILL]);
    c->osc_orig[ti] = count_osc(c, oh, n, rate, &fl);
    for (m = 0; m < N_METHODS; m++) {
        size_t no = m == M_ORIG ? c->osc_orig[ti] : count_osc(c, g[m].head, n, rate, &fl);
        if (m == M_3)
            c->osc_gen[ti] = no;
        score(c, (int)m, ti, of, oh, g[m].face, g[m].head, n);
        *X(c, (int)m, X_OSC, ti) = fabs((double)no - (double)c->osc_orig[ti]);
    }
    if (c->has_blinks) {
        char *cp = gelos_asprintf("%s/takes/%s.c3d", c->corpus, name);
        if (!cp)
            st = nomem(d);
        else if ((st = gelos_c3d_load_take(cp, &orig, d)) == GELOS_OK &&
                 (st = blinks_of(c, 0, ti, &orig)) == GELOS_OK)
            st = blinks_of(c, 1, ti, &world);
        if (st == GELOS_ERR_NOMEM)
            nomem(d);
        gelos_free(cp);
        if (st)
            goto done;
    }
    if (ti < c->o->n_plots) {
        char *pp = gelos_asprintf("%s/eval/pcs_%s.png", c->corpus, name);
        char *c1 = gelos_asprintf("%s/eval/c3d/%s.original.c3d", c->corpus, name);
        char *c3 = gelos_asprintf("%s/eval/c3d/%s.method3.c3d", c->corpus, name);
        const double *o2[2] = {of, oh};
        if (!pp || !c1 || !c3)
            st = nomem(d);
        else {
            gelos_diag pd;
            gelos_diag_init(&pd);
            plot_take(c, pp, name, rate, n, o2, &g[M_2], &g[M_3], &pd);
            if ((st = write_face_c3d(c, c1, name, of, n, rate, d)) == GELOS_OK)
                st = write_face_c3d(c, c3, name, g[M_3].face, n, rate, d);
        }
        gelos_free(pp);
        gelos_free(c1);
        gelos_free(c3);
    }
    if (st == GELOS_OK && c->o->videos && write_video(c, ti, g, &world, rate, n, d) != CLI_OK) {
        /* render has said why */
        st = gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "the side-by-side video failed");
    }
done:
    if (st)
        gelos_diag_prefix(d, "take %s: ", name);
    gelos_take_free(&world);
    gelos_take_free(&orig);
    gelos_htk_lab_free(&fl);
    gelos_htk_lab_free(&hl);
    gelos_free(buf);
    return st;
}

/* ---- the report ------------------------------------------------------------------ */

typedef struct ci {
    double mean, lo, hi;
} ci;

static ci interval(const eval_ctx *c, const double *v, size_t n)
{
    ci r;
    if (gelos_eval_bootstrap(v, n, c->o->resamples, c->o->seed, &r.mean, &r.lo, &r.hi))
        r.mean = r.lo = r.hi = 0;
    return r;
}

static const char *fmt(char *buf, ci v, int digits)
{
    char a[32], b[32], m[32];
    gelos_fmt_double_g(m, sizeof m, v.mean, digits);
    gelos_fmt_double_g(a, sizeof a, v.lo, digits);
    gelos_fmt_double_g(b, sizeof b, v.hi, digits);
    snprintf(buf, 112, "%s [%s, %s]", m, a, b);
    return buf;
}

static void json_ci(gelos_json *j, const char *key, ci v)
{
    gelos_json_begin_object(j, key);
    gelos_json_num(j, "mean", v.mean);
    gelos_json_num(j, "lo", v.lo);
    gelos_json_num(j, "hi", v.hi);
    gelos_json_end_object(j);
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double pct(const double *v, size_t n, double p)
{
    double h;
    size_t i;
    if (!n)
        return 0;
    h = p / 100.0 * (double)(n - 1);
    i = (size_t)h;
    return i + 1 >= n ? v[n - 1] : v[i] + (h - (double)i) * (v[i + 1] - v[i]);
}

static const char *const metric_key[] = {"face_rmse_mm",   "head_rmse_mm",  "face_pc_corr",
                                         "head_pc_corr",   "face_gv_ratio", "head_gv_ratio",
                                         "osc_count_error"};
static const int metric_first[] = {X_FRMSE, X_HRMSE, X_FCORR, X_HCORR, X_FGV, X_HGV, X_OSC};
static const int metric_n[] = {1, 1, K, K, K, K, 1};

/* report.txt's blink lines: per side (original, Method 4) the blink rate,
 * count and the durations' mean and percentiles. */
static void text_blinks(FILE *f, const eval_ctx *c)
{
    char b[112];
    size_t k, w;
    if (!c->has_blinks) {
        gelos_fprintf_c(f, "\nBlinks: the corpus has no blink model or no eyelid markers\n");
        return;
    }
    gelos_fprintf_c(f, "\nBlinks (gelos_blink_detect on the eyelid opening)\n");
    for (w = 0; w < 2; w++) {
        char m1[32], p10[32], p50[32], p90[32];
        double s = 0;
        for (k = 0; k < c->nbdur[w]; k++)
            s += c->bdur[w][k];
        gelos_fmt_double_g(m1, sizeof m1, c->nbdur[w] ? s / (double)c->nbdur[w] : 0, 3);
        gelos_fmt_double_g(p10, sizeof p10, pct(c->bdur[w], c->nbdur[w], 10), 3);
        gelos_fmt_double_g(p50, sizeof p50, pct(c->bdur[w], c->nbdur[w], 50), 3);
        gelos_fmt_double_g(p90, sizeof p90, pct(c->bdur[w], c->nbdur[w], 90), 3);
        gelos_fprintf_c(f,
                        "  %-10s rate %s per minute; %zu blinks, duration mean %s s, "
                        "10/50/90th percentiles %s / %s / %s s\n",
                        w ? "Method 4" : "original", fmt(b, interval(c, c->brate[w], c->n_test), 3),
                        c->nbdur[w], m1, p10, p50, p90);
    }
}

/* report.txt at path tp: the methods' metrics with their intervals, per
 * PC, the blinks and the head oscillations of each test take. */
static gelos_status write_text(eval_ctx *c, const char *tp, gelos_diag *d)
{
    gelos_afile *af = NULL;
    FILE *f;
    char b[7][112];
    size_t m, k, q, ti;
    gelos_status st;
    if ((st = gelos_afile_open(&af, tp, d)))
        return st;
    f = gelos_afile_stream(af);
    gelos_fprintf_c(f,
                    "gelos eval: %zu held-out takes, original label times imposed; means over "
                    "takes [95 %% bootstrap interval, %zu resamples, seed %llu]\n\n",
                    c->n_test, c->o->resamples, (unsigned long long)c->o->seed);
    gelos_fprintf_c(f, "%-32s | %-26s | %-26s | %-26s | %-26s | %-26s | %-26s | %-26s\n", "method",
                    "face RMSE mm", "head transl. RMSE mm", "face PC1 corr", "head PC1 corr",
                    "face PC1 GV ratio", "head PC1 GV ratio", "oscillation count error");
    for (m = 0; m < N_METHODS; m++) {
        static const int col[7] = {X_FRMSE, X_HRMSE, X_FCORR, X_HCORR, X_FGV, X_HGV, X_OSC};
        for (k = 0; k < 7; k++)
            fmt(b[k], interval(c, X(c, (int)m, col[k], 0), c->n_test), 3);
        gelos_fprintf_c(f, "%-32s | %-26s | %-26s | %-26s | %-26s | %-26s | %-26s | %-26s\n",
                        method_name[m], b[0], b[1], b[2], b[3], b[4], b[5], b[6]);
    }
    gelos_fprintf_c(f, "\nPer PC (PC1..PC%d): correlation / GV ratio\n", K);
    for (m = 0; m < N_METHODS; m++) {
        gelos_fprintf_c(f, "%-32s", method_name[m]);
        for (k = 2; k < 6; k++) {
            gelos_fprintf_c(f, " %s:", metric_key[k]);
            for (q = 0; q < K; q++) {
                ci v = interval(c, X(c, (int)m, metric_first[k] + (int)q, 0), c->n_test);
                gelos_fmt_double_g(b[0], sizeof b[0], v.mean, 3);
                gelos_fprintf_c(f, " %s", b[0]);
            }
        }
        gelos_fprintf_c(f, "\n");
    }
    text_blinks(f, c);
    gelos_fprintf_c(f,
                    "\nHead oscillations (annotate's detector on head PC1), original -> Method 3:");
    for (ti = 0; ti < c->n_test; ti++)
        gelos_fprintf_c(f, " %s %zu->%zu", c->test[ti], c->osc_orig[ti], c->osc_gen[ti]);
    gelos_fprintf_c(f, "\n");
    return gelos_afile_commit(af, d);
}

/* report.json's "methods" array: each method's metrics as means with
 * their bootstrap intervals. */
static void json_methods(gelos_json *j, eval_ctx *c)
{
    size_t m, k, q;
    gelos_json_begin_array(j, "methods");
    for (m = 0; m < N_METHODS; m++) {
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "id", method_id[m]);
        gelos_json_str(j, "name", method_name[m]);
        gelos_json_begin_object(j, "metrics");
        for (k = 0; k < 7; k++) {
            if (metric_n[k] == 1) {
                json_ci(j, metric_key[k], interval(c, X(c, (int)m, metric_first[k], 0), c->n_test));
                continue;
            }
            gelos_json_begin_array(j, metric_key[k]);
            for (q = 0; q < (size_t)metric_n[k]; q++)
                json_ci(j, NULL, interval(c, X(c, (int)m, metric_first[k] + (int)q, 0), c->n_test));
            gelos_json_end_array(j);
        }
        gelos_json_end_object(j);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
}

/* report.json's "blinks" object: per side the rate, count, duration
 * statistics and a histogram of the durations. */
static void json_blinks(gelos_json *j, const eval_ctx *c)
{
    static const char *const bw[2] = {"original", "method4"};
    size_t k, q, w;
    gelos_json_begin_object(j, "blinks");
    gelos_json_bool(j, "available", c->has_blinks);
    for (w = 0; c->has_blinks && w < 2; w++) {
        double s = 0;
        gelos_json_begin_object(j, bw[w]);
        json_ci(j, "rate_per_min", interval(c, c->brate[w], c->n_test));
        for (k = 0; k < c->nbdur[w]; k++)
            s += c->bdur[w][k];
        gelos_json_int(j, "n", (long long)c->nbdur[w]);
        gelos_json_num(j, "duration_mean_s", c->nbdur[w] ? s / (double)c->nbdur[w] : 0);
        gelos_json_num(j, "duration_p10_s", pct(c->bdur[w], c->nbdur[w], 10));
        gelos_json_num(j, "duration_median_s", pct(c->bdur[w], c->nbdur[w], 50));
        gelos_json_num(j, "duration_p90_s", pct(c->bdur[w], c->nbdur[w], 90));
        /* 50 ms bins from 0 to 0.6 s, the detector's longest blink */
        gelos_json_begin_array(j, "duration_histogram_50ms");
        for (q = 0; q < 12; q++) {
            size_t cnt = 0;
            for (k = 0; k < c->nbdur[w]; k++)
                cnt += c->bdur[w][k] >= 0.05 * (double)q - 1e-9 &&
                       c->bdur[w][k] < 0.05 * (double)(q + 1) - 1e-9;
            gelos_json_int(j, NULL, (long long)cnt);
        }
        gelos_json_end_array(j);
        gelos_json_end_object(j);
    }
    gelos_json_end_object(j);
}

/* report.json's "takes" array: each test take's oscillation counts and
 * every method's metrics on it. */
static void json_takes(gelos_json *j, eval_ctx *c)
{
    size_t m, k, q, ti;
    gelos_json_begin_array(j, "takes");
    for (ti = 0; ti < c->n_test; ti++) {
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "name", c->test[ti]);
        gelos_json_int(j, "osc_original", (long long)c->osc_orig[ti]);
        gelos_json_int(j, "osc_method3", (long long)c->osc_gen[ti]);
        gelos_json_bool(j, "plotted", ti < c->o->n_plots);
        for (m = 0; m < N_METHODS; m++) {
            gelos_json_begin_object(j, method_id[m]);
            for (k = 0; k < 7; k++) {
                if (metric_n[k] == 1) {
                    gelos_json_num(j, metric_key[k], *X(c, (int)m, metric_first[k], ti));
                    continue;
                }
                gelos_json_begin_array(j, metric_key[k]);
                for (q = 0; q < (size_t)metric_n[k]; q++)
                    gelos_json_num(j, NULL, *X(c, (int)m, metric_first[k] + (int)q, ti));
                gelos_json_end_array(j);
            }
            gelos_json_end_object(j);
        }
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
}

/* report.json at path jp, as write_text's report for machines. */
static gelos_status write_json(eval_ctx *c, const char *jp, gelos_diag *d)
{
    gelos_afile *af = NULL;
    gelos_json j;
    gelos_status st;
    if ((st = gelos_afile_open(&af, jp, d)))
        return st;
    gelos_json_init(&j, gelos_afile_stream(af), 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "generator", "gelos " GELOS_VERSION_STRING);
    gelos_json_str(&j, "stage", "eval");
    gelos_json_str(&j, "corpus", c->corpus);
    gelos_json_int(&j, "n_test", (long long)c->n_test);
    gelos_json_int(&j, "resamples", (long long)c->o->resamples);
    gelos_json_int(&j, "seed", (long long)c->o->seed);
    gelos_json_int(&j, "pcs", K);
    json_methods(&j, c);
    json_blinks(&j, c);
    json_takes(&j, c);
    gelos_json_end_object(&j);
    return gelos_json_commit(&j, af, jp, "the evaluation report", d);
}

/* eval/report.txt and eval/report.json, the blink durations sorted
 * first. */
static gelos_status write_reports(eval_ctx *c, gelos_diag *d)
{
    char *tp = gelos_asprintf("%s/eval/report.txt", c->corpus);
    char *jp = gelos_asprintf("%s/eval/report.json", c->corpus);
    gelos_status st;
    size_t w;
    if (!tp || !jp) {
        st = nomem(d);
        goto done;
    }
    for (w = 0; w < 2; w++)
        qsort(c->bdur[w], c->nbdur[w], sizeof *c->bdur[w], cmp_d);
    if (!(st = write_text(c, tp, d)))
        st = write_json(c, jp, d);
done:
    gelos_free(tp);
    gelos_free(jp);
    return st;
}

void cli_eval_opts_default(cli_eval_opts *o)
{
    o->resamples = 2000;
    o->seed = 1;
    o->n_plots = 3;
    o->quiet = 0;
    o->videos = 1;
    o->optional = 0;
}

/* The context's arrays for the test takes and each test take's index in
 * the corpus (c->test_take); *dir (the caller frees it) the folder of the
 * C3D files. A test take the corpus lacks is an error. */
static gelos_status alloc_eval(eval_ctx *c, char **dir, gelos_diag *d)
{
    size_t i;
    if (!(c->test_take = gelos_mallocarray(c->n_test, sizeof *c->test_take)) ||
        !(c->x = gelos_calloc(N_METHODS * N_X * c->n_test, sizeof *c->x)) ||
        !(c->brate[0] = gelos_calloc(2 * c->n_test, sizeof *c->brate[0])) ||
        !(c->osc_orig = gelos_calloc(2 * c->n_test, sizeof *c->osc_orig)) ||
        !(*dir = gelos_asprintf("%s/eval/c3d", c->corpus)))
        return nomem(d);
    c->brate[1] = c->brate[0] + c->n_test;
    c->osc_gen = c->osc_orig + c->n_test;
    for (i = 0; i < c->n_test; i++)
        if ((c->test_take[i] = take_index(&c->sd, c->test[i])) == (size_t)-1)
            return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, NULL, 0, 0, -1,
                                  "test take %s is not among the corpus's takes", c->test[i]);
    return GELOS_OK;
}

/* Every test take evaluated (eval_take); a corpus without eyelid markers
 * scores no blinks rather than failing. */
static gelos_status eval_takes(eval_ctx *c, gelos_diag *d)
{
    gelos_status st;
    size_t i;
    for (i = 0; i < c->n_test; i++) {
        if (c->has_blinks) {
            gelos_status bs = eval_take(c, i, d);
            if (bs == GELOS_ERR_NOT_FOUND && i == 0 && strstr(d->message, "yelid")) {
                c->has_blinks = 0;
                gelos_diag_init(d);
                bs = eval_take(c, i, d);
            }
            if ((st = bs))
                return st;
        } else if ((st = eval_take(c, i, d)))
            return st;
    }
    return GELOS_OK;
}

/* report.txt on standard output and what else was written. */
static void show_report(const char *corpus, const cli_eval_opts *o)
{
    char *tp = gelos_asprintf("%s/eval/report.txt", corpus);
    FILE *f = tp ? fopen(tp, "r") : NULL;
    char line[2048];
    while (f && fgets(line, sizeof line, f))
        fputs(line, stdout);
    if (f)
        fclose(f);
    printf("  %s/eval/report.txt, report.json, pcs_*.png, c3d/%s\n", corpus,
           o->videos ? ", <take>.mp4|avi: original and Methods 2-4 side by side" : "");
    gelos_free(tp);
}

static int run_eval(const char *cmd, const char *corpus, const cli_eval_opts *o)
{
    eval_ctx c;
    gelos_diag d;
    gelos_status st;
    size_t i;
    char *dir = NULL;
    int rc = CLI_FAILED;
    memset(&c, 0, sizeof c);
    c.corpus = corpus;
    c.o = o;
    gelos_diag_init(&d);
    gelos_laugh_models_init(&c.m);
    gelos_voice_init(&c.v2);
    /* everything that can be missing is checked before anything is written */
    if ((st = gelos_prov_check(corpus, "eval", &d)) ||
        (st = gelos_laugh_models_load(corpus, &c.m, &d)) || (st = read_test(&c, &d)) ||
        (st = gelos_corpus_load(corpus, GELOS_CORPUS_SOURCE_AUTO, NULL, 0, NULL, NULL, &c.sd, &d)))
        goto fail;
    c.fd = c.sd.face_dim;
    if (c.m.pca_face.dim != c.fd || c.m.pca_face.n_comp < K || c.m.pca_head.n_comp < K) {
        st =
            gelos_diag_set(&d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                           "the PCA models do not match the corpus (face %zu dimensions, data %zu)",
                           c.m.pca_face.dim, c.fd);
        goto fail;
    }
    if ((st = alloc_eval(&c, &dir, &d)))
        goto fail;
    c.has_blinks = c.m.has_blinks;
    if ((st = method2_model(&c, &d)) || (st = class_means(&c, &d)) ||
        (st = gelos_mkdirs(dir, &d)) || (st = eval_takes(&c, &d)) || (st = write_reports(&c, &d)))
        goto fail;
    if (!o->quiet)
        show_report(corpus, o);
    rc = CLI_OK;
    goto done;
fail:
    if (c.no_test && o->optional) {
        char why[1600];
        gelos_diag_format(&d, why, sizeof why);
        printf("eval: skipped (%s)\n", why);
        rc = CLI_OK;
        goto done;
    }
    cli_report(cmd, st, &d);
done:
    for (i = 0; i < c.n_test; i++)
        gelos_free(c.test[i]);
    gelos_free(c.test);
    gelos_free(c.test_take);
    gelos_free(c.x);
    gelos_free(c.brate[0]);
    gelos_free(c.bdur[0]);
    gelos_free(c.bdur[1]);
    gelos_free(c.osc_orig);
    gelos_free(dir);
    gelos_corpus_data_free(&c.sd);
    gelos_pca_model_free(&c.pca2);
    gelos_voice_free(&c.v2);
    gelos_laugh_models_free(&c.m);
    return rc;
}

int cmd_eval(int argc, char **argv)
{
    cli_opt opts[] = {
        {"resamples", 0, "N", "bootstrap resamples over the test takes", "2000", NULL, 0},
        {"seed", 's', "N", "seed of the bootstrap and of the blink draw", "1", NULL, 0},
        {"plots", 0, "N", "test takes drawn (pcs_<take>.png) and written as C3D", "3", NULL, 0},
        {"no-videos", 0, NULL, "no side-by-side video per test take", NULL, NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[1];
    int n_pos, r;
    unsigned long long u;
    cli_eval_opts o;
    r = cli_parse(&cli_cmd_eval, opts, argc, argv, pos, 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos != 1)
        return cli_usage_error(&cli_cmd_eval, "exactly one CORPUS folder is needed");
    cli_eval_opts_default(&o);
    if (cli_get_u64(&cli_cmd_eval, opts, "resamples", &u))
        return CLI_USAGE;
    if (u < 1 || u > 10000000)
        return cli_usage_error(&cli_cmd_eval, "--resamples: 1 to 10000000");
    o.resamples = (size_t)u;
    if (cli_get_u64(&cli_cmd_eval, opts, "seed", &u))
        return CLI_USAGE;
    o.seed = (uint64_t)u;
    if (cli_get_u64(&cli_cmd_eval, opts, "plots", &u))
        return CLI_USAGE;
    o.n_plots = (size_t)(u > 1000 ? 1000 : u);
    o.videos = !cli_flag(opts, "no-videos");
    return cli_run_eval("eval", pos[0], &o);
}

/* The stage under the corpus's writer lock (cli_corpus_begin). */
int cli_run_eval(const char *cmd, const char *corpus, const cli_eval_opts *o)
{
    const char *stage = cli_stage_name(cmd, "eval");
    int r = cli_corpus_begin(cmd, corpus, stage, 0);
    if (r)
        return r;
    r = run_eval(cmd, corpus, o);
    cli_corpus_end(corpus, stage, r == CLI_OK);
    return r;
}
