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

gelos_status gelos_segment_dump(const char *path, const double *X, size_t rows, size_t cols,
                                gelos_diag *d)
{
    gelos_afile *af;
    FILE *f;
    unsigned char hdr[24];
    size_t i, n;
    gelos_status st;
    uint64_t v[2];
    int k;
    if (gelos_mul_overflow(rows, cols, &n))
        return GELOS_ERR_OVERFLOW;
    st = gelos_afile_open(&af, path, d);
    if (st)
        return st;
    f = gelos_afile_stream(af);
    memcpy(hdr, "GELOSMAT", 8);
    v[0] = rows;
    v[1] = cols;
    for (k = 0; k < 16; k++)
        hdr[8 + k] = (unsigned char)(v[k / 8] >> (8 * (k % 8)));
    fwrite(hdr, 1, sizeof hdr, f);
    for (i = 0; i < n; i++) {
        unsigned char b[8];
        uint64_t u;
        memcpy(&u, &X[i], 8);
        for (k = 0; k < 8; k++)
            b[k] = (unsigned char)(u >> (8 * k));
        fwrite(b, 1, 8, f);
    }
    if (ferror(f)) {
        gelos_afile_abort(af);
        return gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "write failed");
    }
    return gelos_afile_commit(af, d);
}

static void result_free(seg_result *r)
{
    int v;
    gelos_pca_model_free(&r->face);
    gelos_pca_model_free(&r->head);
    gelos_gmm_free(&r->gmm);
    gelos_gmm_free(&r->gmm_refined);
    gelos_free(r->pc);
    gelos_free(r->head_pc);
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

static gelos_status label_takes(seg_result *r, const double *score, const double *rscore,
                                const double *post, gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    const gelos_segment_opts *o = r->o;
    size_t i, f, v;
    gelos_status st = GELOS_OK;
    for (i = 0; i < sd->n_takes; i++) {
        size_t a = sd->offset[i], n = sd->offset[i + 1] - a, unc = 0;
        size_t minf = (size_t)llround(o->min_duration * sd->rates[i]);
        seg_take *t = &r->takes[i];
        double mp = 0;
        for (f = a; f < a + n; f++) {
            int c, best = 0;
            for (c = 1; c < 3; c++)
                if (score[f * 3 + c] > score[f * 3 + best])
                    best = c;
            r->cls[SEG_V_GMM][f] = (uint8_t)best;
            r->cls[SEG_V_GMM_MIN][f] = (uint8_t)best;
            mp += post[f];
            unc += post[f] < o->uncertain_posterior;
        }
        if (minf > 1)
            gelos_seg_min_duration(r->cls[SEG_V_GMM_MIN] + a, n, score + a * 3, minf);
        st = gelos_seg_viterbi(score + a * 3, n, o->switch_penalty, r->cls[SEG_V_VITERBI] + a);
        if (st)
            return gelos_diag_set(d, st, "", 0, 0, -1, "out of memory");
        memcpy(r->cls[SEG_V_VITERBI_MIN] + a, r->cls[SEG_V_VITERBI] + a, n);
        if (minf > 1)
            gelos_seg_min_duration(r->cls[SEG_V_VITERBI_MIN] + a, n, score + a * 3, minf);
        if (rscore) {
            const double sp = o->switch_penalty, np = o->neutral_penalty;
            const double pen[9] = {0, sp, np, sp, 0, sp, np, sp, 0};
            st = gelos_seg_viterbi_pairs(rscore + a * 3, n, pen, r->cls[SEG_V_REFINED] + a);
            if (st)
                return gelos_diag_set(d, st, "", 0, 0, -1, "out of memory");
            if (minf > 1)
                gelos_seg_min_duration(r->cls[SEG_V_REFINED] + a, n, rscore + a * 3, minf);
            t->neutral_margin = neutral_margin(r->cls[SEG_V_REFINED] + a, n, rscore + a * 3);
        } else {
            memcpy(r->cls[SEG_V_REFINED] + a, r->cls[SEG_V_VITERBI_MIN] + a, n);
        }
        for (v = 0; v < SEG_N_VARIANTS; v++)
            gelos_seg_sequence(r->cls[v] + a, n, t->seq[v], sizeof t->seq[v]);
        t->mean_post = n ? mp / (double)n : 1;
        t->uncertain = n ? (double)unc / (double)n : 0;
        t->flag_uncertain = t->neutral_margin < o->flag_margin;
    }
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
    gelos_status st = gelos_mkdirs(dir, d);
    if (st)
        return st;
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
    DUMP("face.f64", sd->face, sd->n, sd->face_dim);
    DUMP("head.f64", sd->head, sd->n, 6);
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

/* The rotation scale of the fitting rows (use, n_use of them). */
static gelos_status fit_rotation_scale(const gelos_corpus_data *sd, const uint8_t *use,
                                       size_t n_use, double hscale[6])
{
    const double *hs = sd->head;
    size_t nh = sd->n, f, i;
    double *tmp = NULL;
    if (use) {
        if (!(tmp = gelos_mallocarray(n_use * 6, sizeof *tmp)))
            return GELOS_ERR_NOMEM;
        for (f = 0, i = 0; f < sd->n; f++)
            if (use[f])
                memcpy(tmp + 6 * i++, sd->head + 6 * f, 6 * sizeof *tmp);
        hs = tmp;
        nh = n_use;
    }
    gelos_head_rotation_scale(hs, nh, hscale);
    gelos_free(tmp);
    return GELOS_OK;
}

/* PCA of face and head on the fitting rows; every frame's face PC1..4
 * (r->pc) and head PC1..2 (r->head_pc), RMSE(k), per-marker spreads and
 * the neutral face's PC1-PC2. */
static gelos_status fit_pca(seg_result *r, const uint8_t *use, size_t n_use, double hscale[6],
                            gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    size_t v;
    gelos_status st;
    if ((st = gelos_pca_fit(sd->face, sd->n, sd->face_dim, use, NULL, "face", &r->face, d)))
        return st;
    name_dims(&r->face, sd, 0);
    if (fit_rotation_scale(sd, use, n_use, hscale))
        return seg_nomem(d);
    if ((st = gelos_pca_fit(sd->head, sd->n, 6, use, hscale, "head", &r->head, d)))
        return st;
    name_dims(&r->head, sd, 1);
    r->pc = gelos_mallocarray(sd->n * 4, sizeof *r->pc);
    r->head_pc = gelos_mallocarray(sd->n * 2, sizeof *r->head_pc);
    if (!r->pc || !r->head_pc)
        return seg_nomem(d);
    if (gelos_pca_scores(&r->face, sd->face, sd->n, 4, r->pc) ||
        gelos_pca_scores(&r->head, sd->head, sd->n, 2, r->head_pc))
        return seg_nomem(d);
    if (gelos_pca_rmse(&r->face, sd->face, sd->n,
                       SEG_KMAX_FACE < sd->face_dim ? SEG_KMAX_FACE : sd->face_dim, r->face_rmse) ||
        gelos_pca_rmse(&r->head, sd->head, sd->n, 6, r->head_rmse))
        return seg_nomem(d);
    for (v = 0; v < 4 && v < r->face.n_comp; v++)
        if (sd->n_markers <= 341 &&
            gelos_pca_marker_std_scores(&r->face, r->pc, sd->n, 4, v, r->marker_std[v]))
            return seg_nomem(d);
    {
        double zero_pc[4];
        double *zero = gelos_calloc(sd->face_dim, sizeof *zero);
        if (!zero)
            return seg_nomem(d);
        gelos_pca_model_project(&r->face, zero, 2, zero_pc);
        gelos_free(zero);
        r->neutral_pc[0] = zero_pc[0];
        r->neutral_pc[1] = zero_pc[1];
    }
    return GELOS_OK;
}

/* PC1-PC2 of every frame, all12[n][2]; NULL when out of memory. */
static double *all_pc12(const seg_result *r)
{
    size_t f, n = r->sd->n;
    double *all12 = gelos_mallocarray(n * 2, sizeof *all12);
    for (f = 0; all12 && f < n; f++) {
        all12[2 * f] = r->pc[4 * f];
        all12[2 * f + 1] = r->pc[4 * f + 1];
    }
    return all12;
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

/* Every frame's log joints reordered by class (score[n][3]), the
 * posterior of its best component (post[n]) and, for the fitting rows,
 * that component (comp[n_use]). joint[n][3] is scratch. */
static gelos_status frame_scores(seg_result *r, const uint8_t *use, double *joint, double *score,
                                 double *post, uint8_t *comp, gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    double *all12 = all_pc12(r);
    size_t f, i;
    if (!all12)
        return seg_nomem(d);
    gelos_gmm_log_joint(&r->gmm, all12, sd->n, joint);
    gelos_free(all12);
    for (f = 0; f < sd->n; f++) {
        int c;
        for (c = 0; c < 3; c++)
            score[f * 3 + r->cls_of[c]] = joint[f * 3 + c];
    }
    (void)gelos_gmm_posteriors(joint, sd->n, 3);
    for (f = 0, i = 0; f < sd->n; f++) {
        int c, best = 0;
        for (c = 1; c < 3; c++)
            if (joint[f * 3 + c] > joint[f * 3 + best])
                best = c;
        post[f] = joint[f * 3 + best];
        if (!use || use[f])
            comp[i++] = (uint8_t)best;
    }
    return GELOS_OK;
}

/* The refined model: more components, named by the "near A" rule, and
 * every frame's class scores under it (*rscore[n][3]). */
static gelos_status fit_refined(seg_result *r, const double *pc12, size_t n_use, double **rscore,
                                gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    gelos_gmm_opts ro = r->o->gmm;
    double *all12 = all_pc12(r), *rj = NULL;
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
    if (!all12)
        return seg_nomem(d);
    st = gelos_gmm_fit(pc12, n_use, 2, &ro, &r->gmm_refined, d);
    if (!st)
        st = gelos_gmm_map_classes_near(&r->gmm_refined, r->cls_refined);
    *rscore = gelos_mallocarray(sd->n * 3, sizeof **rscore);
    rj = gelos_mallocarray(sd->n * ro.k, sizeof *rj);
    if (!st && (!*rscore || !rj))
        st = GELOS_ERR_NOMEM;
    if (!st) {
        gelos_gmm_log_joint(&r->gmm_refined, all12, sd->n, rj);
        gelos_gmm_class_scores(rj, sd->n, ro.k, r->cls_refined, *rscore);
    }
    gelos_free(all12);
    gelos_free(rj);
    return st == GELOS_ERR_NOMEM ? seg_nomem(d) : st;
}

/* Labels of every take in every variant, the variant chosen, sequence
 * statistics, the test split, the truth scores, segment/inputs.json begun
 * (*prov), labels/ written. */
static gelos_status label_corpus(seg_result *r, const double *score, const double *rscore,
                                 const double *post, gelos_prov **prov, gelos_diag *d)
{
    const gelos_segment_opts *o = r->o;
    gelos_status st;
    if ((st = label_takes(r, score, rscore, post, d)))
        return st;
    r->chosen = o->smoothing == GELOS_SMOOTH_REFINED && rscore ? SEG_V_REFINED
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

gelos_status gelos_segment_corpus(const char *corpus_dir, const gelos_segment_opts *o,
                                  gelos_progress_fn progress, void *ud,
                                  gelos_segment_summary *summary, gelos_diag *d)
{
    gelos_segment_opts def;
    gelos_corpus_data sd;
    seg_result r;
    uint8_t *use = NULL, *comp = NULL;
    double *pc12 = NULL, *joint = NULL, *score = NULL, *post = NULL, *rscore = NULL;
    double hscale[6], t0;
    size_t v, n_use;
    gelos_status st;
    gelos_prov *prov = NULL;

    if (!o) {
        gelos_segment_opts_default(&def);
        o = &def;
    }
    memset(&r, 0, sizeof r);
    memset(&sd, 0, sizeof sd);
    r.o = o;
    r.corpus_dir = corpus_dir;
    r.sd = &sd;
    if (o->gmm.k != 3)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "the classes A, B, C need a GMM of 3 components, not %zu", o->gmm.k);
    if (!(r.out_dir = gelos_asprintf("%s/segment", corpus_dir)))
        return seg_nomem(d);

    t0 = now_s();
    if ((st = gelos_prov_check(corpus_dir, "segment", d)) ||
        (st = gelos_corpus_load(corpus_dir, o->source, NULL, 0, progress, ud, &sd, d)))
        goto done;
    r.rate = sd.rates[0];
    r.seconds[0] = lap(&t0);
    if (progress && progress(ud, "PCA", 0, 3))
        goto cancelled;
    if ((st = fit_mask(&sd, o, &use, &n_use, d)))
        goto done;
    r.n_fit = n_use;
    if (n_use < 10) {
        st = gelos_diag_set(d, GELOS_ERR_INVALID, corpus_dir, 0, 0, -1,
                            "%zu frames to fit on: too few", n_use);
        goto done;
    }
    if ((st = fit_pca(&r, use, n_use, hscale, d)))
        goto done;
    r.seconds[1] = lap(&t0);
    if (progress && progress(ud, "GMM", 1, 3))
        goto cancelled;
    if ((st = fit_gmm(&r, use, n_use, &pc12, d)))
        goto done;
    r.seconds[2] = lap(&t0);

    joint = gelos_mallocarray(sd.n * 3, sizeof *joint);
    score = gelos_mallocarray(sd.n * 3, sizeof *score);
    post = gelos_mallocarray(sd.n, sizeof *post);
    comp = gelos_mallocarray(n_use ? n_use : 1, 1);
    r.takes = gelos_calloc(sd.n_takes, sizeof *r.takes);
    if (!joint || !score || !post || !comp || !r.takes)
        goto nomem;
    for (v = 0; v < SEG_N_VARIANTS; v++)
        if (!(r.cls[v] = gelos_mallocarray(sd.n ? sd.n : 1, 1)))
            goto nomem;
    if ((st = frame_scores(&r, use, joint, score, post, comp, d)) ||
        (o->refine_k >= 2 && o->refine_k <= 64 &&
         (st = fit_refined(&r, pc12, n_use, &rscore, d))) ||
        (st = label_corpus(&r, score, rscore, post, &prov, d)))
        goto done;
    r.seconds[3] = lap(&t0);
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
    goto done;
nomem:
    st = seg_nomem(d);
done:
    gelos_prov_free(prov);
    gelos_free(use);
    gelos_free(comp);
    gelos_free(pc12);
    gelos_free(joint);
    gelos_free(score);
    gelos_free(post);
    gelos_free(rscore);
    result_free(&r);
    gelos_corpus_data_free(&sd);
    return st;
}
