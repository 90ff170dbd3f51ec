/* The segment stage on a corpus folder: load, PCA of face and head, GMM on
 * face PC1-PC2, classes, labels in four variants (the paper's frame-wise
 * GMM classes, with the minimum duration, Viterbi smoothing, both),
 * sequence statistics, flags, the test split, reports and pictures. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gelos_htk.h"
#include "segment_internal.h"

void gelos_segment_opts_default(gelos_segment_opts *o)
{
    memset(o, 0, sizeof *o);
    o->source = GELOS_CORPUS_SOURCE_AUTO;
    gelos_gmm_opts_default(&o->gmm);
    o->smoothing = GELOS_SMOOTH_REFINED;
    o->switch_penalty = 300.0;
    o->neutral_penalty = 3000.0;
    o->min_duration = 0.3;
    o->refine_k = 4;
    o->uncertain_posterior = 0.9;
    o->rare_count = 10;
    o->flag_margin = 3.0;
    o->n_test = 19;
    o->split_seed = 1;
    o->pictures = 1;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The dump format: "GELOSMAT", rows and columns (u64 little-endian), the
 * values (f64 little-endian), written through an atomic file. */
static gelos_status dump_open(const char *path, size_t rows, size_t cols, gelos_afile **af,
                              gelos_diag *d)
{
    unsigned char hdr[24];
    uint64_t v[2];
    size_t n;
    int k;
    gelos_status st;
    if (gelos_mul_overflow(rows, cols, &n))
        return GELOS_ERR_OVERFLOW;
    if ((st = gelos_afile_open(af, path, d)))
        return st;
    memcpy(hdr, "GELOSMAT", 8);
    v[0] = rows;
    v[1] = cols;
    for (k = 0; k < 16; k++)
        hdr[8 + k] = (unsigned char)(v[k / 8] >> (8 * (k % 8)));
    fwrite(hdr, 1, sizeof hdr, gelos_afile_stream(*af));
    return GELOS_OK;
}

static void dump_values(gelos_afile *af, const double *X, size_t n)
{
    FILE *f = gelos_afile_stream(af);
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        unsigned char b[8];
        uint64_t u;
        memcpy(&u, &X[i], 8);
        for (k = 0; k < 8; k++)
            b[k] = (unsigned char)(u >> (8 * k));
        fwrite(b, 1, 8, f);
    }
}

static gelos_status dump_close(gelos_afile *af, const char *path, gelos_diag *d)
{
    if (ferror(gelos_afile_stream(af))) {
        gelos_afile_abort(af);
        return gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "write failed");
    }
    return gelos_afile_commit(af, d);
}

gelos_status gelos_segment_dump(const char *path, const double *X, size_t rows, size_t cols,
                                gelos_diag *d)
{
    gelos_afile *af;
    gelos_status st = dump_open(path, rows, cols, &af, d);
    if (st)
        return st;
    dump_values(af, X, rows * cols);
    return dump_close(af, path, d);
}

static void result_free(seg_result *r)
{
    int v;
    gelos_pca_model_free(&r->face);
    gelos_pca_model_free(&r->head);
    gelos_gmm_free(&r->gmm);
    gelos_gmm_free(&r->gmm_refined);
    gelos_free(r->pc);
    for (v = 0; v < SEG_N_VARIANTS; v++)
        gelos_free(r->cls[v]);
    gelos_free(r->truth);
    gelos_free(r->takes);
    gelos_free(r->distinct);
    gelos_free(r->out_dir);
}

/* Rows the models are fitted on: every frame, or the subset's takes. */
static gelos_status fit_mask(const gelos_corpus_data *sd, const gelos_segment_opts *o,
                             uint8_t **use, size_t *n_use, gelos_diag *d)
{
    size_t i, k, f;
    *use = NULL;
    *n_use = sd->n;
    if (!o->subset)
        return GELOS_OK;
    *use = gelos_calloc(sd->n ? sd->n : 1, 1);
    if (!*use)
        return GELOS_ERR_NOMEM;
    *n_use = 0;
    for (k = 0; k < o->n_subset; k++) {
        for (i = 0; i < sd->n_takes && strcmp(sd->names[i], o->subset[k]) != 0; i++)
            ;
        if (i == sd->n_takes) {
            gelos_free(*use);
            *use = NULL;
            return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, "", 0, 0, -1,
                                  "subset names take '%s', which the corpus does not hold",
                                  o->subset[k]);
        }
        for (f = sd->offset[i]; f < sd->offset[i + 1]; f++)
            if (!(*use)[f]) {
                (*use)[f] = 1;
                (*n_use)++;
            }
    }
    return GELOS_OK;
}

static void name_dims(gelos_pca_model *m, const gelos_corpus_data *sd, int head)
{
    static const char *const hn[6] = {"head.tx",  "head.ty",    "head.tz",
                                      "head.yaw", "head.pitch", "head.roll"};
    size_t j;
    for (j = 0; j < m->dim; j++) {
        char *s = head ? gelos_strdup(hn[j])
                       : gelos_asprintf("%s.%c", sd->marker_names[j / 3], "xyz"[j % 3]);
        if (s) {
            char *p;
            for (p = s; *p; p++)
                if (*p == ' ' || *p == '\t')
                    *p = '_';
            gelos_free(m->names[j]);
            m->names[j] = s;
        }
    }
}

static int cmp_distinct(const void *a, const void *b)
{
    const seg_distinct *x = a, *y = b;
    if (x->count != y->count)
        return x->count < y->count ? 1 : -1;
    return strcmp(x->seq, y->seq);
}

/* The test split's random stream: splitmix64. */
static gelos_status make_split(seg_result *r)
{
    const gelos_corpus_data *sd = r->sd;
    size_t nt = sd->n_takes ? sd->n_takes : 1, i;
    const char **seqs = gelos_mallocarray(nt, sizeof *seqs);
    uint8_t *test = gelos_mallocarray(nt, 1);
    gelos_status st = GELOS_ERR_NOMEM;
    if (seqs && test) {
        for (i = 0; i < sd->n_takes; i++)
            seqs[i] = r->takes[i].seq[r->chosen];
        st = gelos_corpus_draw_split(seqs, sd->n_takes, r->o->n_test, r->o->split_seed, test,
                                     &r->n_test);
        for (i = 0; !st && i < sd->n_takes; i++)
            r->takes[i].test = test[i];
    }
    gelos_free(seqs);
    gelos_free(test);
    return st;
}

/* Frame classes of every variant, per take; sequences, flags, scores. */
/* How surely each A or C run of a take is A rather than C (or the
 * reverse): |mean over the run of score[A] - score[C]|, the smallest over
 * the take's runs; INFINITY when it has none. */
static double neutral_margin(const uint8_t *cls, size_t n, const double *score)
{
    double worst = INFINITY;
    size_t s = 0, f;
    for (f = 1; f <= n; f++) {
        if (f < n && cls[f] == cls[s])
            continue;
        if (cls[s] != GELOS_CLASS_B) {
            double llr = 0;
            size_t q;
            for (q = s; q < f; q++)
                llr += score[q * 3 + GELOS_CLASS_A] - score[q * 3 + GELOS_CLASS_C];
            llr = fabs(llr) / (double)(f - s);
            if (llr < worst)
                worst = llr;
        }
        s = f;
    }
    return worst;
}

/* Take i's classes in every variant, its sequences and flags, from its
 * class scores score[n][3], refined scores rscore[n][3] (NULL without the
 * refined model) and best posteriors post[n] (the take's own rows). */
static gelos_status label_take(seg_result *r, size_t i, const double *score, const double *rscore,
                               const double *post, gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    const gelos_segment_opts *o = r->o;
    size_t a = sd->offset[i], n = sd->offset[i + 1] - a, unc = 0, f, v;
    size_t minf = (size_t)llround(o->min_duration * sd->rates[i]);
    seg_take *t = &r->takes[i];
    double mp = 0;
    gelos_status st;
    for (f = 0; f < n; f++) {
        int c, best = 0;
        for (c = 1; c < 3; c++)
            if (score[f * 3 + c] > score[f * 3 + best])
                best = c;
        r->cls[SEG_V_GMM][a + f] = (uint8_t)best;
        r->cls[SEG_V_GMM_MIN][a + f] = (uint8_t)best;
        mp += post[f];
        unc += post[f] < o->uncertain_posterior;
    }
    if (minf > 1)
        gelos_seg_min_duration(r->cls[SEG_V_GMM_MIN] + a, n, score, minf);
    st = gelos_seg_viterbi(score, n, o->switch_penalty, r->cls[SEG_V_VITERBI] + a);
    if (st)
        return gelos_diag_set(d, st, "", 0, 0, -1, "out of memory");
    memcpy(r->cls[SEG_V_VITERBI_MIN] + a, r->cls[SEG_V_VITERBI] + a, n);
    if (minf > 1)
        gelos_seg_min_duration(r->cls[SEG_V_VITERBI_MIN] + a, n, score, minf);
    if (rscore) {
        const double sp = o->switch_penalty, np = o->neutral_penalty;
        const double pen[9] = {0, sp, np, sp, 0, sp, np, sp, 0};
        st = gelos_seg_viterbi_pairs(rscore, n, pen, r->cls[SEG_V_REFINED] + a);
        if (st)
            return gelos_diag_set(d, st, "", 0, 0, -1, "out of memory");
        if (minf > 1)
            gelos_seg_min_duration(r->cls[SEG_V_REFINED] + a, n, rscore, minf);
        t->neutral_margin = neutral_margin(r->cls[SEG_V_REFINED] + a, n, rscore);
    } else {
        memcpy(r->cls[SEG_V_REFINED] + a, r->cls[SEG_V_VITERBI_MIN] + a, n);
    }
    for (v = 0; v < SEG_N_VARIANTS; v++)
        gelos_seg_sequence(r->cls[v] + a, n, t->seq[v], sizeof t->seq[v]);
    t->mean_post = n ? mp / (double)n : 1;
    t->uncertain = n ? (double)unc / (double)n : 0;
    t->flag_uncertain = t->neutral_margin < o->flag_margin;
    return GELOS_OK;
}

/* One neutral class alternating with B, neutral at both ends: "A",
 * "A-B-A", "C-B-C-B-C". */
static int seq_regular(const char *seq)
{
    char x = seq[0];
    size_t i;
    if (x != 'A' && x != 'C')
        return 0;
    for (i = 1; seq[i]; i += 2) {
        if (seq[i] != '-' || !seq[i + 1])
            return 0;
        if (seq[i + 1] != ((i / 2) % 2 ? x : 'B'))
            return 0;
    }
    return (i / 2) % 2 == 0;
}

static gelos_status sequence_stats(seg_result *r)
{
    const gelos_corpus_data *sd = r->sd;
    size_t i, k;
    r->distinct = gelos_calloc(sd->n_takes ? sd->n_takes : 1, sizeof *r->distinct);
    if (!r->distinct)
        return GELOS_ERR_NOMEM;
    memset(r->seq_count, 0, sizeof r->seq_count);
    for (i = 0; i < sd->n_takes; i++) {
        const char *s = r->takes[i].seq[r->chosen];
        r->seq_count[gelos_seq_category(s)]++;
        for (k = 0; k < r->n_distinct && strcmp(r->distinct[k].seq, s) != 0; k++)
            ;
        if (k == r->n_distinct) {
            snprintf(r->distinct[k].seq, sizeof r->distinct[k].seq, "%s", s);
            r->n_distinct++;
        }
        r->distinct[k].count++;
    }
    gelos_sort(r->distinct, r->n_distinct, sizeof *r->distinct, cmp_distinct);
    r->n_flagged = 0;
    for (i = 0; i < sd->n_takes; i++) {
        seg_take *t = &r->takes[i];
        for (k = 0; k < r->n_distinct && strcmp(r->distinct[k].seq, t->seq[r->chosen]) != 0; k++)
            ;
        t->flag_rare = r->distinct[k].count < r->o->rare_count && !seq_regular(t->seq[r->chosen]);
        r->n_flagged += t->flag_rare || t->flag_uncertain;
    }
    return GELOS_OK;
}

static gelos_status score_truth(seg_result *r, gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    size_t i, v, f;
    gelos_status st = GELOS_OK;
    r->truth = gelos_mallocarray(sd->n ? sd->n : 1, 1);
    if (!r->truth)
        return GELOS_ERR_NOMEM;
    memset(r->score, 0, sizeof r->score);
    for (i = 0; i < sd->n_takes && !st; i++) {
        size_t a = sd->offset[i], n = sd->offset[i + 1] - a;
        char *path = gelos_asprintf("%s/%s.face.lab", r->o->truth_dir, sd->names[i]);
        gelos_htk_lab lab;
        gelos_diag td;
        seg_take *t = &r->takes[i];
        if (!path)
            return GELOS_ERR_NOMEM;
        gelos_diag_init(&td);
        gelos_htk_lab_init(&lab);
        if (gelos_htk_lab_read_path(path, &lab, &td) == GELOS_OK) {
            st = gelos_seg_from_lab(&lab, sd->rates[i], r->truth + a, n, d);
            if (st) {
                gelos_diag_prefix(d, "%s: ", path);
            } else {
                t->has_truth = 1;
                r->n_truth_takes++;
                gelos_seg_sequence(r->truth + a, n, t->truth_seq, sizeof t->truth_seq);
                for (v = 0; v < SEG_N_VARIANTS && !st; v++) {
                    st = gelos_segment_score_take(r->cls[v] + a, n, sd->rates[i], &lab,
                                                  &r->score[v], d);
                    t->correct[v] = strcmp(t->seq[v], t->truth_seq) == 0;
                    t->agree[v] = 0;
                    for (f = a; f < a + n; f++)
                        t->agree[v] += r->cls[v][f] == r->truth[f];
                }
            }
        } else {
            memset(r->truth + a, 255, n);
        }
        gelos_htk_lab_free(&lab);
        gelos_free(path);
    }
    return st;
}

static gelos_status write_labels(seg_result *r, gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    char *dir = gelos_asprintf("%s/labels", r->out_dir);
    size_t i;
    gelos_status st;
    if (!dir)
        return GELOS_ERR_NOMEM;
    st = gelos_mkdirs(dir, d);
    for (i = 0; i < sd->n_takes && !st; i++) {
        size_t a = sd->offset[i], n = sd->offset[i + 1] - a;
        gelos_htk_lab lab;
        char *path;
        if (n == 0)
            continue;
        st = gelos_seg_to_lab(r->cls[r->chosen] + a, n, sd->rates[i], &lab);
        if (st)
            break;
        path = gelos_asprintf("%s/%s.face.lab", dir, sd->names[i]);
        if (!path) {
            gelos_htk_lab_free(&lab);
            st = GELOS_ERR_NOMEM;
            break;
        }
        st = gelos_htk_lab_write_path(path, &lab, d);
        gelos_htk_lab_free(&lab);
        gelos_free(path);
    }
    gelos_free(dir);
    return st;
}

static gelos_status write_dumps(seg_result *r, const double *pc12, const uint8_t *comp,
                                gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    const char *dir = r->o->dump_dir;
    char *p = NULL;
    double *tmp = NULL;
    size_t i;
    gelos_status st = GELOS_OK;
#define DUMP(name, X, rows, cols)                                                                  \
    do {                                                                                           \
        gelos_free(p);                                                                             \
        if (!(p = gelos_asprintf("%s/%s", dir, name))) {                                           \
            st = GELOS_ERR_NOMEM;                                                                  \
            goto done;                                                                             \
        }                                                                                          \
        if ((st = gelos_segment_dump(p, X, rows, cols, d)))                                        \
            goto done;                                                                             \
    } while (0)
    DUMP("pc12.f64", pc12, r->n_fit, 2);
    DUMP("face_variance.f64", r->face.variance, r->face.n_comp, 1);
    DUMP("head_variance.f64", r->head.variance, r->head.n_comp, 1);
    DUMP("head_scale.f64", r->head.scale, 6, 1);
    tmp = gelos_mallocarray(r->n_fit ? r->n_fit : 1, sizeof *tmp);
    if (!tmp) {
        st = GELOS_ERR_NOMEM;
        goto done;
    }
    for (i = 0; i < r->n_fit; i++)
        tmp[i] = comp[i];
    DUMP("gmm_component.f64", tmp, r->n_fit, 1);
    gelos_free(tmp);
    tmp = gelos_mallocarray(sd->n_takes + 1, sizeof *tmp);
    if (!tmp) {
        st = GELOS_ERR_NOMEM;
        goto done;
    }
    for (i = 0; i <= sd->n_takes; i++)
        tmp[i] = (double)sd->offset[i];
    DUMP("offsets.f64", tmp, sd->n_takes + 1, 1);
    DUMP("pc1_4.f64", r->pc, sd->n, 4);
    /* the fitted models themselves, so a peer checks more than variances */
    DUMP("face_components.f64", r->face.components, r->face.n_comp, r->face.dim);
    DUMP("face_mean.f64", r->face.mean, r->face.dim, 1);
    DUMP("head_components.f64", r->head.components, r->head.n_comp, r->head.dim);
    DUMP("head_mean.f64", r->head.mean, r->head.dim, 1);
    DUMP("gmm_weights.f64", r->gmm.weights, r->gmm.k, 1);
    DUMP("gmm_means.f64", r->gmm.means, r->gmm.k, r->gmm.dim);
    DUMP("gmm_covs.f64", r->gmm.covs, r->gmm.k * r->gmm.dim, r->gmm.dim);
    DUMP("gmm_lower_bound.f64", &r->gmm.lower_bound, 1, 1);
#undef DUMP
done:
    gelos_free(p);
    gelos_free(tmp);
    return st;
}

static gelos_status seg_nomem(gelos_diag *d)
{
    return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
}

/* ---- the passes over the takes -------------------------------------------
 *
 * The corpus is read take by take (corpus/gelos_corpus.h's stream), four
 * times: the face mean and the head's ranges; the face covariance and the
 * head mean; the face scores and RMSE and the head covariance; the head
 * RMSE (and the matrices for --dump). What stays is per frame only the
 * four face PC scores and the classes. The accumulators keep the blocks
 * of a whole-matrix call, so the models and measures are the same bytes
 * as fitting the matrices at once. */
typedef struct seg_pass {
    gelos_corpus_stream *cs;
    const uint8_t *use;     /* [n] fitting rows (NULL: all), after the first pass */
    gelos_pca_acc *fa, *ha; /* face, head PCA */
    gelos_pca_proj *fp;     /* face PC1..4 into r->pc */
    gelos_pca_rmse_acc *fr, *hr;
    int fr_again, hr_again; /* RMSE passes still to make */
    gelos_afile *dump[2];   /* face.f64, head.f64 */
    char *dump_path[2];
    double range[12]; /* head ranges of the fitting rows */
} seg_pass;

static int in_subset(const gelos_segment_opts *o, const char *name)
{
    size_t k;
    for (k = 0; o->subset && k < o->n_subset; k++)
        if (strcmp(o->subset[k], name) == 0)
            return 1;
    return !o->subset;
}

/* What pass `pass` (0..3) does with one take. */
static gelos_status pass_take(seg_result *r, seg_pass *sp, int pass, const gelos_corpus_take *t,
                              gelos_diag *d)
{
    const uint8_t *use = sp->use ? sp->use + t->first : NULL;
    size_t fd = r->sd->face_dim;
    gelos_status st = GELOS_OK;
    if (pass == 0 && !sp->fa && (st = gelos_pca_acc_new(fd, NULL, &sp->fa)))
        return st == GELOS_ERR_NOMEM
                   ? seg_nomem(d)
                   : gelos_diag_set(d, st, "", 0, 0, -1, "PCA of %zu dimensions", fd);
    if (pass == 0 && in_subset(r->o, t->name)) {
        gelos_pca_acc_mean(sp->fa, t->face, t->n, NULL);
        gelos_head_range_add(sp->range, t->head, t->n);
    } else if (pass == 1) {
        st = gelos_pca_acc_cov(sp->fa, t->face, t->n, use, d);
        gelos_pca_acc_mean(sp->ha, t->head, t->n, use);
    } else if (pass == 2) {
        gelos_pca_proj_add(sp->fp, t->face, t->n);
        gelos_pca_rmse_acc_add(sp->fr, t->face, t->n);
        st = gelos_pca_acc_cov(sp->ha, t->head, t->n, use, d);
    } else if (pass == 3) {
        if (sp->fr_again)
            gelos_pca_rmse_acc_add(sp->fr, t->face, t->n);
        if (sp->hr_again)
            gelos_pca_rmse_acc_add(sp->hr, t->head, t->n);
        if (sp->dump[0]) {
            dump_values(sp->dump[0], t->face, t->n * fd);
            dump_values(sp->dump[1], t->head, t->n * 6);
        }
    }
    return st;
}

/* One pass over every take; progress as "PCA". */
static gelos_status run_pass(seg_result *r, seg_pass *sp, int pass, gelos_diag *d)
{
    gelos_corpus_take t;
    int got = 1;
    double t0 = now_s();
    gelos_status st;
    if (pass > 0 && (st = gelos_corpus_stream_rewind(sp->cs)))
        return st;
    while (!(st = gelos_corpus_stream_next(sp->cs, &t, &got, d)) && got)
        if ((st = pass_take(r, sp, pass, &t, d)))
            break;
    if (pass == 0)
        r->seconds[0] = now_s() - t0; /* the first reading of the takes */
    return st;
}

static void name_models(seg_result *r)
{
    name_dims(&r->face, r->sd, 0);
    name_dims(&r->head, r->sd, 1);
}

/* The face model's measures that need only its scores: the per-marker
 * spreads of PC1..4 and the neutral face's PC1-PC2. */
static gelos_status face_measures(seg_result *r, gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    double zero_pc[4], *zero;
    size_t v;
    for (v = 0; v < 4 && v < r->face.n_comp; v++)
        if (sd->n_markers <= 341 &&
            gelos_pca_marker_std_scores(&r->face, r->pc, sd->n, 4, v, r->marker_std[v]))
            return seg_nomem(d);
    if (!(zero = gelos_calloc(sd->face_dim, sizeof *zero)))
        return seg_nomem(d);
    gelos_pca_model_project(&r->face, zero, 2, zero_pc);
    gelos_free(zero);
    r->neutral_pc[0] = zero_pc[0];
    r->neutral_pc[1] = zero_pc[1];
    return GELOS_OK;
}

/* The dumps of the whole face and head matrices, written in the last pass. */
static gelos_status open_matrix_dumps(seg_result *r, seg_pass *sp, gelos_diag *d)
{
    static const char *const name[2] = {"face.f64", "head.f64"};
    const gelos_corpus_data *sd = r->sd;
    gelos_status st;
    int q;
    if ((st = gelos_mkdirs(r->o->dump_dir, d)))
        return st;
    for (q = 0; q < 2; q++) {
        if (!(sp->dump_path[q] = gelos_asprintf("%s/%s", r->o->dump_dir, name[q])))
            return seg_nomem(d);
        if ((st = dump_open(sp->dump_path[q], sd->n, q ? 6 : sd->face_dim, &sp->dump[q], d)))
            return st;
    }
    return GELOS_OK;
}

static gelos_status close_matrix_dumps(seg_pass *sp, gelos_diag *d)
{
    gelos_status st = GELOS_OK;
    int q;
    for (q = 0; q < 2; q++) {
        if (sp->dump[q] && !st)
            st = dump_close(sp->dump[q], sp->dump_path[q], d);
        else if (sp->dump[q])
            gelos_afile_abort(sp->dump[q]);
        sp->dump[q] = NULL;
    }
    return st;
}

/* Passes 3 and 4: scores, RMSE, the head model, the dumps. */
static gelos_status fit_scores(seg_result *r, seg_pass *sp, gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    gelos_status st;
    size_t kf = SEG_KMAX_FACE < sd->face_dim ? SEG_KMAX_FACE : sd->face_dim;
    if (!(r->pc = gelos_mallocarray(sd->n * 4, sizeof *r->pc)) ||
        gelos_pca_proj_new(&r->face, 4, r->pc, &sp->fp) ||
        gelos_pca_rmse_acc_new(&r->face, kf, &sp->fr))
        return seg_nomem(d);
    if ((st = run_pass(r, sp, 2, d)))
        return st;
    gelos_pca_proj_free(sp->fp);
    sp->fp = NULL;
    if ((st = gelos_pca_acc_fit(sp->ha, "head", &r->head, d)))
        return st;
    if (gelos_pca_rmse_acc_new(&r->head, 6, &sp->hr))
        return seg_nomem(d);
    sp->fr_again = gelos_pca_rmse_acc_finish(sp->fr, r->face_rmse);
    sp->hr_again = 1;
    if (r->o->dump_dir && (st = open_matrix_dumps(r, sp, d)))
        return st;
    while (sp->fr_again || sp->hr_again || sp->dump[0]) {
        if ((st = run_pass(r, sp, 3, d)) || (st = close_matrix_dumps(sp, d)))
            return st;
        if (sp->fr_again)
            sp->fr_again = gelos_pca_rmse_acc_finish(sp->fr, r->face_rmse);
        if (sp->hr_again)
            sp->hr_again = gelos_pca_rmse_acc_finish(sp->hr, r->head_rmse);
    }
    return face_measures(r, d);
}

/* PCA of face and head on the fitting rows (the first pass's index gives
 * *use); every frame's face PC1..4 (r->pc), RMSE(k), per-marker spreads
 * and the neutral face's PC1-PC2. */
static gelos_status fit_pca(seg_result *r, seg_pass *sp, uint8_t **use, size_t *n_use,
                            double hscale[6], gelos_diag *d)
{
    gelos_status st;
    gelos_head_range_init(sp->range);
    if ((st = run_pass(r, sp, 0, d)) || (st = fit_mask(r->sd, r->o, use, n_use, d)))
        return st;
    r->n_fit = *n_use;
    if (*n_use < 10)
        return gelos_diag_set(d, GELOS_ERR_INVALID, r->corpus_dir, 0, 0, -1,
                              "%zu frames to fit on: too few", *n_use);
    sp->use = *use;
    gelos_head_range_scale(sp->range, hscale);
    if (gelos_pca_acc_new(6, hscale, &sp->ha))
        return seg_nomem(d);
    if ((st = run_pass(r, sp, 1, d)) || (st = gelos_pca_acc_fit(sp->fa, "face", &r->face, d)))
        return st;
    if ((st = fit_scores(r, sp, d)))
        return st;
    name_models(r);
    return GELOS_OK;
}

static void pass_free(seg_pass *sp)
{
    int q;
    gelos_pca_acc_free(sp->fa);
    gelos_pca_acc_free(sp->ha);
    gelos_pca_proj_free(sp->fp);
    gelos_pca_rmse_acc_free(sp->fr);
    gelos_pca_rmse_acc_free(sp->hr);
    for (q = 0; q < 2; q++) {
        if (sp->dump[q])
            gelos_afile_abort(sp->dump[q]);
        gelos_free(sp->dump_path[q]);
    }
    gelos_corpus_stream_close(sp->cs);
}

/* The GMM on PC1-PC2 of the fitting rows (*pc12[n_use][2], kept for the
 * dumps and the refined model), its components named A, B, C. */
static gelos_status fit_gmm(seg_result *r, const uint8_t *use, size_t n_use, double **pc12,
                            gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    size_t f, i;
    gelos_status st;
    if (!(*pc12 = gelos_mallocarray(n_use * 2, sizeof **pc12)))
        return seg_nomem(d);
    for (f = 0, i = 0; f < sd->n; f++)
        if (!use || use[f]) {
            (*pc12)[2 * i] = r->pc[4 * f];
            (*pc12)[2 * i + 1] = r->pc[4 * f + 1];
            i++;
        }
    if ((st = gelos_gmm_fit(*pc12, n_use, 2, &r->o->gmm, &r->gmm, d)))
        return st;
    return gelos_gmm_map_classes(&r->gmm, r->neutral_pc, r->cls_of);
}

/* The refined model: more components, named by the "near A" rule. */
static gelos_status fit_refined(seg_result *r, const double *pc12, size_t n_use, gelos_diag *d)
{
    gelos_gmm_opts ro = r->o->gmm;
    gelos_status st;
    ro.k = r->o->refine_k;
    /* its boundaries matter, not the last digits of its likelihood:
     * a looser tolerance (1e-4, scikit-learn's default is 1e-3) keeps
     * the slowly converging 4-component fit cheap */
    if (ro.tol < 1e-4)
        ro.tol = 1e-4;
    if (ro.n_init > 3)
        ro.n_init = 3;
    if (ro.max_iter > 200)
        ro.max_iter = 200;
    st = gelos_gmm_fit(pc12, n_use, 2, &ro, &r->gmm_refined, d);
    if (!st)
        st = gelos_gmm_map_classes_near(&r->gmm_refined, r->cls_refined);
    return st == GELOS_ERR_NOMEM ? seg_nomem(d) : st;
}

/* Per-take scratch of the label pass, grown to the longest take. */
typedef struct take_scores {
    size_t cap;
    double *x12, *joint, *score, *post, *rj, *rscore;
} take_scores;

static void take_scores_free(take_scores *ts)
{
    gelos_free(ts->x12);
    gelos_free(ts->joint);
    gelos_free(ts->score);
    gelos_free(ts->post);
    gelos_free(ts->rj);
    gelos_free(ts->rscore);
}

static gelos_status take_scores_room(take_scores *ts, size_t n, size_t rk)
{
    if (n <= ts->cap)
        return GELOS_OK;
    take_scores_free(ts);
    memset(ts, 0, sizeof *ts);
    ts->x12 = gelos_mallocarray(n * 2, sizeof *ts->x12);
    ts->joint = gelos_mallocarray(n * 3, sizeof *ts->joint);
    ts->score = gelos_mallocarray(n * 3, sizeof *ts->score);
    ts->post = gelos_mallocarray(n, sizeof *ts->post);
    ts->rj = gelos_mallocarray(n * (rk ? rk : 1), sizeof *ts->rj);
    ts->rscore = gelos_mallocarray(n * 3, sizeof *ts->rscore);
    if (!ts->x12 || !ts->joint || !ts->score || !ts->post || !ts->rj || !ts->rscore)
        return GELOS_ERR_NOMEM;
    ts->cap = n;
    return GELOS_OK;
}

/* Take i's log joints reordered by class (ts->score), the posterior of
 * each frame's best component (ts->post), that component for the fitting
 * rows (comp, from *n_comp on) and the refined class scores (ts->rscore). */
static void score_take(seg_result *r, size_t i, const uint8_t *use, take_scores *ts, uint8_t *comp,
                       size_t *n_comp, int refined)
{
    const gelos_corpus_data *sd = r->sd;
    size_t a = sd->offset[i], n = sd->offset[i + 1] - a, f;
    for (f = 0; f < n; f++) {
        ts->x12[2 * f] = r->pc[4 * (a + f)];
        ts->x12[2 * f + 1] = r->pc[4 * (a + f) + 1];
    }
    gelos_gmm_log_joint(&r->gmm, ts->x12, n, ts->joint);
    for (f = 0; f < n; f++) {
        int c;
        for (c = 0; c < 3; c++)
            ts->score[f * 3 + r->cls_of[c]] = ts->joint[f * 3 + c];
    }
    (void)gelos_gmm_posteriors(ts->joint, n, 3);
    for (f = 0; f < n; f++) {
        int c, best = 0;
        for (c = 1; c < 3; c++)
            if (ts->joint[f * 3 + c] > ts->joint[f * 3 + best])
                best = c;
        ts->post[f] = ts->joint[f * 3 + best];
        if (!use || use[a + f])
            comp[(*n_comp)++] = (uint8_t)best;
    }
    if (refined) {
        gelos_gmm_log_joint(&r->gmm_refined, ts->x12, n, ts->rj);
        gelos_gmm_class_scores(ts->rj, n, r->gmm_refined.k, r->cls_refined, ts->rscore);
    }
}

/* Every take scored and labelled, one take's scores at a time. */
static gelos_status label_all(seg_result *r, const uint8_t *use, uint8_t *comp, int refined,
                              gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    take_scores ts;
    size_t i, n_comp = 0;
    gelos_status st = GELOS_OK;
    memset(&ts, 0, sizeof ts);
    for (i = 0; i < sd->n_takes && !st; i++) {
        size_t n = sd->offset[i + 1] - sd->offset[i];
        if (take_scores_room(&ts, n ? n : 1, refined ? r->gmm_refined.k : 0)) {
            st = seg_nomem(d);
            break;
        }
        score_take(r, i, use, &ts, comp, &n_comp, refined);
        st = label_take(r, i, ts.score, refined ? ts.rscore : NULL, ts.post, d);
    }
    take_scores_free(&ts);
    return st;
}

/* Labels of every take in every variant, the variant chosen, sequence
 * statistics, the test split, the truth scores, segment/inputs.json begun
 * (*prov), labels/ written. */
static gelos_status label_corpus(seg_result *r, const uint8_t *use, uint8_t *comp, int refined,
                                 gelos_prov **prov, gelos_diag *d)
{
    const gelos_segment_opts *o = r->o;
    gelos_status st;
    if ((st = label_all(r, use, comp, refined, d)))
        return st;
    r->chosen = o->smoothing == GELOS_SMOOTH_REFINED && refined ? SEG_V_REFINED
                : o->smoothing != GELOS_SMOOTH_NONE
                    ? (o->min_duration > 0 ? SEG_V_VITERBI_MIN : SEG_V_VITERBI)
                    : (o->min_duration > 0 ? SEG_V_GMM_MIN : SEG_V_GMM);
    r->min_frames = (size_t)llround(o->min_duration * r->rate);
    if (sequence_stats(r) || make_split(r))
        return seg_nomem(d);
    if (o->truth_dir && (st = score_truth(r, d)))
        return st == GELOS_ERR_NOMEM ? seg_nomem(d) : st;
    if ((st = gelos_mkdirs(r->out_dir, d)) || (st = seg_prov_begin(r, prov, d)) ||
        (st = write_labels(r, d)))
        return st;
    return GELOS_OK;
}

static void fill_summary(const seg_result *r, const double hscale[6], gelos_segment_summary *s)
{
    static const char *const vn[SEG_N_VARIANTS] = {"gmm", "gmm+min", "viterbi", "viterbi+min",
                                                   "refined"};
    const gelos_corpus_data *sd = r->sd;
    double acc = 0;
    size_t i, v;
    memset(s, 0, sizeof *s);
    s->n_takes = sd->n_takes;
    s->n_frames = sd->n;
    s->face_dim = sd->face_dim;
    for (i = 0; i < 10; i++) {
        if (i < r->face.n_comp)
            acc += r->face.variance[i];
        s->face_cumvar[i] = acc / r->face.total_variance;
    }
    acc = 0;
    for (i = 0; i < 6; i++) {
        acc += r->head.variance[i];
        s->head_cumvar[i] = acc / r->head.total_variance;
    }
    s->head_rot_scale = hscale[3];
    for (i = 0; i <= 10; i++)
        s->rmse_face[i] = i <= SEG_KMAX_FACE && i <= sd->face_dim ? r->face_rmse[i] : 0;
    s->gmm_lower_bound = r->gmm.lower_bound;
    s->gmm_iter = r->gmm.n_iter;
    memcpy(s->cls_of, r->cls_of, sizeof r->cls_of);
    memcpy(s->seq_count, r->seq_count, sizeof r->seq_count);
    s->n_flagged = r->n_flagged;
    s->n_test = r->n_test;
    s->scored = r->o->truth_dir != NULL && r->n_truth_takes > 0;
    for (v = 0; v < SEG_N_VARIANTS; v++) {
        s->variants[v].name = vn[v];
        s->variants[v].frame_agreement = r->score[v].frame_agreement;
        s->variants[v].sequence_accuracy = r->score[v].sequence_accuracy;
        s->variants[v].n_seq_correct = r->score[v].n_seq_correct;
    }
    s->chosen_variant = r->chosen;
    s->seconds_load = r->seconds[0];
    s->seconds_pca = r->seconds[1];
    s->seconds_gmm = r->seconds[2];
    s->seconds_label = r->seconds[3];
    s->seconds_report = r->seconds[4];
    s->seconds_refine = r->seconds_refine;
    s->gmm_all_iter = r->gmm.all_iter;
    s->refine_all_iter = r->gmm_refined.all_iter;
}

/* Seconds since *t0, which moves to now. */
static double lap(double *t0)
{
    double t1 = now_s(), dt = t1 - *t0;
    *t0 = t1;
    return dt;
}

/* The dumps (--dump), the reports and pictures, then segment/inputs.json
 * committed; prov is released either way. */
static gelos_status write_outputs(seg_result *r, double *pc12, uint8_t *comp, gelos_prov *prov,
                                  gelos_diag *d)
{
    const gelos_segment_opts *o = r->o;
    gelos_status st;
    if ((o->dump_dir && (st = write_dumps(r, pc12, comp, d))) || (st = seg_write_reports(r, d)) ||
        (o->pictures && (st = seg_write_pictures(r, d)))) {
        gelos_prov_free(prov);
        return st;
    }
    return seg_prov_commit(r, prov, d);
}

/* The GMMs on the fitting rows' PC1-PC2 (*pc12), then every take
 * labelled (comp: the fitting rows' components); seconds[2] the 3-class
 * fit, seconds[3] the refined fit and the labels. */
static gelos_status fit_and_label(seg_result *r, const uint8_t *use, double **pc12, uint8_t **comp,
                                  gelos_prov **prov, double *t0, gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    const int refined = r->o->refine_k >= 2 && r->o->refine_k <= 64;
    gelos_status st;
    size_t v;
    if ((st = fit_gmm(r, use, r->n_fit, pc12, d)))
        return st;
    r->seconds[2] = lap(t0);
    *comp = gelos_mallocarray(r->n_fit ? r->n_fit : 1, 1);
    r->takes = gelos_calloc(sd->n_takes, sizeof *r->takes);
    if (!*comp || !r->takes)
        return seg_nomem(d);
    for (v = 0; v < SEG_N_VARIANTS; v++)
        if (!(r->cls[v] = gelos_mallocarray(sd->n ? sd->n : 1, 1)))
            return seg_nomem(d);
    if (refined && (st = fit_refined(r, *pc12, r->n_fit, d)))
        return st;
    r->seconds_refine = lap(t0);
    if ((st = label_corpus(r, use, *comp, refined, prov, d)))
        return st;
    r->seconds[3] = r->seconds_refine + lap(t0);
    return GELOS_OK;
}

gelos_status gelos_segment_corpus(const char *corpus_dir, const gelos_segment_opts *o,
                                  gelos_progress_fn progress, void *ud,
                                  gelos_segment_summary *summary, gelos_diag *d)
{
    gelos_segment_opts def;
    seg_result r;
    seg_pass sp;
    uint8_t *use = NULL, *comp = NULL;
    double *pc12 = NULL;
    double hscale[6], t0;
    size_t n_use;
    gelos_status st;
    gelos_prov *prov = NULL;

    if (!o) {
        gelos_segment_opts_default(&def);
        o = &def;
    }
    memset(&r, 0, sizeof r);
    memset(&sp, 0, sizeof sp);
    r.o = o;
    r.corpus_dir = corpus_dir;
    if (o->gmm.k != 3)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "the classes A, B, C need a GMM of 3 components, not %zu", o->gmm.k);
    if (!(r.out_dir = gelos_asprintf("%s/segment", corpus_dir)))
        return seg_nomem(d);

    t0 = now_s();
    if ((st = gelos_prov_check(corpus_dir, "segment", d)) ||
        (st = gelos_corpus_stream_open(corpus_dir, o->source, NULL, 0, progress, ud, &sp.cs, d)))
        goto done;
    r.sd = gelos_corpus_stream_index(sp.cs);
    if ((st = fit_pca(&r, &sp, &use, &n_use, hscale, d)))
        goto done;
    r.rate = r.sd->rates[0];
    r.seconds[1] = lap(&t0) - r.seconds[0];
    if (progress && progress(ud, "GMM", 1, 3))
        goto cancelled;
    if ((st = fit_and_label(&r, use, &pc12, &comp, &prov, &t0, d)))
        goto done;
    if (progress && progress(ud, "reports", 2, 3))
        goto cancelled;
    st = write_outputs(&r, pc12, comp, prov, d);
    prov = NULL;
    if (st)
        goto done;
    r.seconds[4] = now_s() - t0;
    if (summary)
        fill_summary(&r, hscale, summary);
    st = GELOS_OK;
    goto done;
cancelled:
    st = gelos_diag_set(d, GELOS_ERR_CANCELLED, "", 0, 0, -1, "cancelled");
done:
    gelos_prov_free(prov);
    gelos_free(use);
    gelos_free(comp);
    gelos_free(pc12);
    pass_free(&sp); /* first: a projector still open writes into r.pc with r.face */
    result_free(&r);
    return st;
}
