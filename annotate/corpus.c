/* The annotate stage over a corpus folder: face labels and head units per
 * take, corrections, and the HTS-ready corpus (HTS demo layout, one tree
 * per stream: CORPUS/hts/face and CORPUS/hts/head). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "annotate_internal.h"
#include "gelos_c3d.h"
#include "gelos_htkparam.h"
#include "gelos_json.h"
#include "gelos_manifest.h"
#include "gelos_pca.h"
#include "gelos_corpus.h"
#include "gelos_text.h"

void gelos_annotate_opts_default(gelos_annotate_opts *o)
{
    memset(o, 0, sizeof *o);
    gelos_osc_opts_default(&o->osc);
    o->n_pcs = 4;
    o->write_hts = 1;
    o->review = 1;
    o->exports = 1;
    o->textgrid = 1;
    o->eaf = 1;
    o->n_test = 19;
    o->split_seed = 1;
}

char *ann_path(const char *a, const char *b, const char *c)
{
    if (c)
        return gelos_asprintf("%s/%s/%s", a, b, c);
    return gelos_asprintf("%s/%s", a, b);
}

int ann_exists(const char *path)
{
    struct stat sb;
    return path && stat(path, &sb) == 0;
}

gelos_status gelos_annotate_file_hash(const char *path, char hex[17], gelos_diag *d)
{
    gelos_src *s = NULL;
    unsigned char buf[65536];
    uint64_t h = 1469598103934665603ull;
    size_t n, i;
    gelos_status st = gelos_src_open_path(&s, path, d);
    if (st != GELOS_OK)
        return st;
    while ((n = gelos_src_read(s, buf, sizeof buf)) > 0)
        for (i = 0; i < n; i++) {
            h ^= buf[i];
            h *= 1099511628211ull;
        }
    if (gelos_src_error(s))
        st = gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "read error");
    gelos_src_close(s);
    snprintf(hex, 17, "%016llx", (unsigned long long)h);
    return st;
}

/* ---- inputs -------------------------------------------------------------------- */

/* The test split the segment stage recorded in CORPUS/manifest.json
 * (takes it names that are not in the corpus are ignored).
 * GELOS_ERR_NOT_FOUND with a warning in d when there is none; other
 * errors (an unreadable manifest) with d set. */
static gelos_status read_split(const char *corpus, ann_take *takes, size_t n, gelos_diag *d)
{
    gelos_split sp;
    gelos_diag md;
    gelos_status st;
    size_t i, j;
    gelos_diag_init(&md);
    st = gelos_manifest_get_split(corpus, &sp, &md);
    if (st == GELOS_ERR_NOT_FOUND) {
        char why[600];
        gelos_diag_format(&md, why, sizeof why);
        gelos_diag_warn(d, "%s; drawing the test takes here", why);
        return st;
    }
    if (st) {
        if (d)
            *d = md;
        return st;
    }
    for (i = 0; i < n; i++)
        for (j = 0; j < sp.n_test && !takes[i].test; j++)
            takes[i].test = strcmp(takes[i].name, sp.test[j]) == 0;
    gelos_split_free(&sp);
    return GELOS_OK;
}

/* The segment stage's draw, for a corpus whose manifest has no split. */
static gelos_status draw_split(ann_take *takes, size_t n, size_t n_test, uint64_t seed)
{
    const char **seqs = gelos_mallocarray(n + 1, sizeof *seqs);
    uint8_t *test = gelos_mallocarray(n + 1, 1);
    gelos_status st = GELOS_ERR_NOMEM;
    size_t i, drawn;
    if (seqs && test) {
        for (i = 0; i < n; i++)
            seqs[i] = takes[i].seq;
        st = gelos_corpus_draw_split(seqs, n, n_test, seed, test, &drawn);
        for (i = 0; !st && i < n; i++)
            takes[i].test = test[i];
    }
    gelos_free(seqs);
    gelos_free(test);
    return st;
}

/* segment/<file> when it holds a model of `dim` dimensions and at least
 * k components (*from_segment = 1); else *from_segment = 0 and the model
 * is to be fitted on the corpus. */
static gelos_status read_model(const char *corpus, const char *file, size_t dim, size_t k,
                               gelos_pca_model *m, int *from_segment, gelos_diag *d)
{
    char *path = ann_path(corpus, "segment", file);
    gelos_status st = GELOS_OK;
    if (!path)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    *from_segment = 0;
    if (ann_exists(path)) {
        st = gelos_pca_model_read_path(path, m, d);
        if (st == GELOS_OK && (m->dim != dim || m->n_comp < k)) {
            gelos_diag_warn(d,
                            "%s: %zu dimensions and %zu components, the data has %zu "
                            "dimensions and %zu are needed; fitting a new model",
                            path, m->dim, m->n_comp, dim, k);
            gelos_pca_model_free(m);
        } else if (st == GELOS_OK) {
            *from_segment = 1;
        }
    }
    gelos_free(path);
    return st;
}

/* A model fitted here from its accumulator, with k components at least. */
static gelos_status fit_model(gelos_pca_acc *a, const char *kind, size_t k, gelos_pca_model *m,
                              gelos_diag *d)
{
    gelos_status st = gelos_pca_acc_fit(a, kind, m, d);
    if (st == GELOS_OK && m->n_comp < k)
        st = gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                            "%s PCA has %zu components, %zu are needed", kind, m->n_comp, k);
    return st;
}

/* Labels of one stream for take t: corrections/<utt>.<kind>.lab when
 * present (*corrected = 1), else `dir`/<utt>.<kind>.lab. NOT_FOUND when
 * neither exists and `required`. */
static gelos_status read_lab(const char *corr_dir, const char *dir, const char *utt,
                             const char *kind, int required, const ann_take *t, gelos_htk_lab *lab,
                             int *corrected, gelos_diag *d)
{
    static const char *const face_names[] = {"A", "B", "C", NULL};
    static const char *const head_names[] = {"neutral", "osc", NULL};
    char *cp = gelos_asprintf("%s/%s.%s.lab", corr_dir, utt, kind);
    char *p = dir ? gelos_asprintf("%s/%s.%s.lab", dir, utt, kind) : NULL;
    gelos_status st = GELOS_OK;
    gelos_htk_lab_init(lab);
    *corrected = 0;
    if (!cp || (dir && !p)) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    } else if (ann_exists(cp) || (p && ann_exists(p))) {
        /* a file that does not tile the take is an error where it goes wrong,
         * not a silent repair (half a frame of rounding allowed) */
        const char *use = ann_exists(cp) ? cp : p;
        double frame = (double)GELOS_HTK_UNITS_PER_SECOND / t->rate;
        *corrected = use == cp;
        st = gelos_htk_lab_read_path(use, lab, d);
        if (st == GELOS_OK &&
            (st = gelos_htk_lab_check_tiling(lab, use, (long long)llround((double)t->n * frame),
                                             (long long)llround(0.5 * frame),
                                             strcmp(kind, "head") == 0 ? head_names : face_names,
                                             d)) != GELOS_OK)
            gelos_htk_lab_free(lab);
    } else if (required) {
        st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, p ? p : cp, 0, 0, -1,
                            "no %s labels for take %s; run 'gelos segment' first or give "
                            "the labels folder",
                            kind, utt);
    } else {
        st = GELOS_ERR_NOT_FOUND;
    }
    gelos_free(cp);
    gelos_free(p);
    return st;
}

/* Read corrections/<utt>.meta's data_hash into hex (empty when absent or
 * unreadable). */
static void read_meta_hash(const char *corr_dir, const char *utt, char hex[17])
{
    char *p = gelos_asprintf("%s/%s.meta", corr_dir, utt);
    gelos_annotate_meta m;
    hex[0] = 0;
    if (p && gelos_annotate_meta_read_path(p, &m, NULL) == GELOS_OK) {
        memcpy(hex, m.data_hash, 17);
        gelos_annotate_meta_free(&m);
    }
    gelos_free(p);
}

/* Per-frame flags and audio path from the take's C3D. */
static gelos_status load_flags(ann_take *t, gelos_diag *d)
{
    gelos_take tk;
    size_t f, m;
    gelos_status st;
    memset(&tk, 0, sizeof tk);
    if ((st = gelos_c3d_load_take(t->data_path, &tk, d)) != GELOS_OK)
        return st;
    if (!(t->flags = gelos_calloc(t->n ? t->n : 1, 1))) {
        gelos_take_free(&tk);
        return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    }
    for (f = 0; f < t->n && f < tk.n_frames; f++) {
        for (m = 0; m < tk.n_markers; m++) {
            uint8_t fl = tk.flags[f * tk.n_markers + m];
            if (fl & (GELOS_SAMPLE_FILLED | GELOS_SAMPLE_SPIKE | GELOS_SAMPLE_SWAP))
                t->flags[f] |= ANN_FLAG_FILLED;
            if ((fl & GELOS_SAMPLE_REVIEW) || !tk.mask[f * tk.n_markers + m])
                t->flags[f] |= ANN_FLAG_REVIEW;
        }
        if (tk.has_head && !tk.head_mask[f])
            t->flags[f] |= ANN_FLAG_REVIEW;
        t->n_filled += (t->flags[f] & ANN_FLAG_FILLED) != 0;
        t->n_review += (t->flags[f] & ANN_FLAG_REVIEW) != 0;
    }
    if (tk.audio_path && ann_exists(tk.audio_path) && !(t->audio = gelos_strdup(tk.audio_path)))
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    gelos_take_free(&tk);
    return st;
}

/* ---- HTS corpus ---------------------------------------------------------------- */

typedef struct strset {
    size_t n, cap;
    char **s;
} strset;

static gelos_status strset_add(strset *ss, const char *s)
{
    if (ss->n == ss->cap) {
        size_t cap = ss->cap ? 2 * ss->cap : 256;
        char **ns = gelos_reallocarray(ss->s, cap, sizeof *ns);
        if (!ns)
            return GELOS_ERR_NOMEM;
        ss->s = ns;
        ss->cap = cap;
    }
    if (!(ss->s[ss->n] = gelos_strdup(s)))
        return GELOS_ERR_NOMEM;
    ss->n++;
    return GELOS_OK;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static void strset_unique(strset *ss)
{
    size_t i, k = 0;
    if (!ss->n)
        return;
    gelos_sort(ss->s, ss->n, sizeof *ss->s, cmp_str);
    for (i = 1, k = 1; i < ss->n; i++) {
        if (strcmp(ss->s[i], ss->s[k - 1]) == 0)
            gelos_free(ss->s[i]);
        else
            ss->s[k++] = ss->s[i];
    }
    ss->n = k;
}

static void strset_free(strset *ss)
{
    size_t i;
    for (i = 0; i < ss->n; i++)
        gelos_free(ss->s[i]);
    gelos_free(ss->s);
    memset(ss, 0, sizeof *ss);
}

static gelos_status mkdir_under(const char *base, const char *sub, gelos_diag *d)
{
    char *p = ann_path(base, sub, NULL);
    gelos_status st;
    if (!p)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    st = gelos_mkdirs(p, d);
    gelos_free(p);
    return st;
}

/* ---- the passes over the takes -------------------------------------------
 *
 * The corpus is read take by take (corpus/gelos_corpus.h's stream): the
 * head's ranges and the means of the models fitted here; their
 * covariances; the head model's covariance when it is fitted here (its
 * scale needs the ranges first); every frame's projections. What stays
 * per frame is the PCs the label files are made of (c->face_pc, head_pc,
 * m2, pitch). The Method 2 features of the paper's Table 4: one PCA over
 * the face and the head translations (c->k components), then the three
 * head rotations as they are in the data: c->m2[N][k + 3]. */
typedef struct ann_pass {
    gelos_corpus_stream *cs;
    gelos_pca_acc *fa, *ha, *ma; /* face, head (NULL: from segment/), method 2 */
    double range[12];            /* the head's ranges */
    double *X;                   /* [cap][face_dim + 3] a take's method 2 rows */
    size_t cap;
    double mx, my; /* sums of head PC1 and pitch */
} ann_pass;

/* Take t's rows [face | head translation] into p->X. */
static gelos_status method2_rows(ann_pass *p, const gelos_corpus_take *t, size_t fd)
{
    const size_t D = fd + 3;
    size_t r;
    if (t->n > p->cap) {
        double *nx = gelos_reallocarray(p->X, t->n * D, sizeof *nx);
        if (!nx)
            return GELOS_ERR_NOMEM;
        p->X = nx;
        p->cap = t->n;
    }
    for (r = 0; r < t->n; r++) {
        memcpy(p->X + r * D, t->face + r * fd, fd * sizeof *p->X);
        for (size_t q = 0; q < 3; q++)
            p->X[r * D + fd + q] = t->head[r * 6 + q];
    }
    return GELOS_OK;
}

/* Take t's face and head PCs, pitch and method 2 features; the sums of
 * head PC1 and pitch. */
static void project_take(ann_corpus *c, ann_pass *p, const gelos_corpus_take *t, size_t fd,
                         const gelos_pca_model *fm, const gelos_pca_model *hm,
                         const gelos_pca_model *m2)
{
    const size_t D = fd + 3, K = c->k + 3;
    size_t r;
    for (r = 0; r < t->n; r++) {
        size_t g = t->first + r;
        gelos_pca_model_project(fm, t->face + r * fd, c->k, c->face_pc + g * c->k);
        gelos_pca_model_project(hm, t->head + r * 6, c->k, c->head_pc + g * c->k);
        p->mx += c->head_pc[g * c->k];
        p->my += t->head[r * 6 + 4];
        c->pitch[g] = t->head[r * 6 + 4];
        gelos_pca_model_project(m2, p->X + r * D, c->k, c->m2 + g * K);
        for (size_t q = 0; q < 3; q++)
            c->m2[g * K + c->k + q] = t->head[r * 6 + 3 + q];
    }
}

/* One pass: 0 ranges and means, 1 covariances, 2 the head's covariance,
 * 3 the projections (models fm, hm, m2). */
static gelos_status run_pass(ann_corpus *c, ann_pass *p, int pass, const gelos_pca_model *fm,
                             const gelos_pca_model *hm, const gelos_pca_model *m2, gelos_diag *d)
{
    gelos_corpus_take t;
    int got = 1;
    gelos_status st;
    if (pass > 0 && (st = gelos_corpus_stream_rewind(p->cs)))
        return st;
    while (!(st = gelos_corpus_stream_next(p->cs, &t, &got, d)) && got) {
        size_t fd = gelos_corpus_stream_index(p->cs)->face_dim;
        if (!p->ma &&
            (gelos_pca_acc_new(fd + 3, NULL, &p->ma) || gelos_pca_acc_new(fd, NULL, &p->fa)))
            return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        if (pass != 2 && method2_rows(p, &t, fd))
            return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        if (pass == 0) {
            gelos_head_range_add(p->range, t.head, t.n);
            if (p->fa)
                gelos_pca_acc_mean(p->fa, t.face, t.n, NULL);
            gelos_pca_acc_mean(p->ma, p->X, t.n, NULL);
        } else if (pass == 1) {
            if ((p->fa && (st = gelos_pca_acc_cov(p->fa, t.face, t.n, NULL, d))) ||
                (st = gelos_pca_acc_cov(p->ma, p->X, t.n, NULL, d)))
                return st;
            if (p->ha)
                gelos_pca_acc_mean(p->ha, t.head, t.n, NULL);
        } else if (pass == 2) {
            if ((st = gelos_pca_acc_cov(p->ha, t.head, t.n, NULL, d)))
                return st;
        } else {
            project_take(c, p, &t, fd, fm, hm, m2);
        }
    }
    return st;
}

static void pass_free(ann_pass *p)
{
    gelos_pca_acc_free(p->fa);
    gelos_pca_acc_free(p->ha);
    gelos_pca_acc_free(p->ma);
    gelos_free(p->X);
    gelos_corpus_stream_close(p->cs);
}

static gelos_status write_method2_pca(const ann_corpus *c, const gelos_pca_model *m, gelos_diag *d)
{
    char *p = gelos_asprintf("%s/hts/method2/pca.txt", c->dir);
    gelos_status st = p ? gelos_pca_model_write_path(p, m, d)
                        : gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    gelos_free(p);
    return st;
}

/* One stream's tree as it is written: 0 face, 1 head, 2 the paper's
 * Method 2 (face labels; one PCA over the face and the head translations,
 * then the head rotations). */
typedef struct stream_out {
    const ann_corpus *c;
    int stream, head;
    const char *kind;
    char *root;                 /* CORPUS/hts/<kind> */
    size_t k;                   /* statics */
    gelos_htk_lab *mono, *full; /* [n_takes] */
    const char **names;         /* [n_takes] */
    strset train_full, all_full, monos;
    size_t max_pos; /* most oscillations in a laugh */
} stream_out;

/* root/<rel> into *p (freed first). */
static gelos_status stream_path(const stream_out *so, const char *rel, char **p, gelos_diag *d)
{
    gelos_free(*p);
    if (!(*p = gelos_asprintf("%s/%s", so->root, rel)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    return GELOS_OK;
}

/* Take i's mono and full labels (kept for the MLFs and lists) and its
 * cmp: k statics + delta + delta-delta, 32-bit big-endian floats. */
static gelos_status stream_take(stream_out *so, size_t i, gelos_diag *d)
{
    const ann_corpus *c = so->c;
    const ann_take *t = &c->takes[i];
    const gelos_units *u = so->head ? &t->head : &t->face;
    const double *pc = so->stream == 2 ? c->m2 : so->head ? c->head_pc : c->face_pc;
    const size_t k = so->k;
    gelos_htkparam prm;
    double *stat = NULL;
    char *p = NULL;
    size_t s;
    gelos_status st;

    memset(&prm, 0, sizeof prm);
    so->names[i] = t->name;
    if ((st = gelos_units_to_lab(u, so->head, 0, t->rate, &so->mono[i])) != GELOS_OK ||
        (st = gelos_units_to_lab(u, so->head, 1, t->rate, &so->full[i])) != GELOS_OK)
        return gelos_diag_set(d, st, NULL, 0, 0, -1, "%s: labels of take %s", so->kind, t->name);
    for (s = 0; s < u->n; s++)
        if (u->u[s].pos > so->max_pos)
            so->max_pos = u->u[s].pos;
    for (s = 0; s < so->full[i].n; s++)
        if ((st = strset_add(&so->all_full, so->full[i].segs[s].label)) != GELOS_OK ||
            (t->train &&
             (st = strset_add(&so->train_full, so->full[i].segs[s].label)) != GELOS_OK) ||
            (st = strset_add(&so->monos, so->mono[i].segs[s].label)) != GELOS_OK)
            return gelos_diag_set(d, st, NULL, 0, 0, -1, "out of memory");
    if (!(p = gelos_asprintf("%s/labels/mono/%s.lab", so->root, t->name)) ||
        (st = gelos_htk_lab_write_path(p, &so->mono[i], d)) != GELOS_OK)
        goto done;
    gelos_free(p);
    if (!(p = gelos_asprintf("%s/labels/full/%s.lab", so->root, t->name)) ||
        (st = gelos_htk_lab_write_path(p, &so->full[i], d)) != GELOS_OK)
        goto done;
    stat = gelos_mallocarray(t->n * k + 1, sizeof *stat);
    if (!stat || (st = gelos_htkparam_alloc(&prm, t->n, 3 * k, (int32_t)floor(1e7 / t->rate + 0.5),
                                            GELOS_HTK_USER)) != GELOS_OK) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        goto done;
    }
    memcpy(stat, pc + t->off * k, t->n * k * sizeof *stat);
    gelos_dynamic_features(stat, t->n, k, prm.data);
    gelos_free(p);
    if (!(p = gelos_asprintf("%s/cmp/%s.cmp", so->root, t->name)))
        goto done;
    st = gelos_htkparam_write_path(p, &prm, d);
done:
    if (!p)
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    gelos_free(p);
    gelos_free(stat);
    gelos_htkparam_free(&prm);
    return st;
}

/* MLFs, model lists, questions (*n_questions of them), windows and the
 * train / test scp. */
static gelos_status stream_lists(stream_out *so, size_t *n_questions, gelos_diag *d)
{
    static const double w1[] = {1}, w2[] = {-0.5, 0, 0.5}, w3[] = {1, -2, 1};
    const ann_corpus *c = so->c;
    gelos_hts_qset qs;
    gelos_afile *af = NULL;
    char *p = NULL;
    size_t i, t;
    gelos_status st;

    gelos_hts_qset_init(&qs);
    if ((st = stream_path(so, "labels/mono.mlf", &p, d)) != GELOS_OK ||
        (st = gelos_htk_mlf_write_path(p, so->names, so->mono, c->n_takes, d)) != GELOS_OK ||
        (st = stream_path(so, "labels/full.mlf", &p, d)) != GELOS_OK ||
        (st = gelos_htk_mlf_write_path(p, so->names, so->full, c->n_takes, d)) != GELOS_OK ||
        (st = stream_path(so, "lists/mono.list", &p, d)) != GELOS_OK ||
        (st = gelos_hts_list_write_path(p, (const char *const *)so->monos.s, so->monos.n, d)) !=
            GELOS_OK ||
        (st = stream_path(so, "lists/full.list", &p, d)) != GELOS_OK ||
        (st = gelos_hts_list_write_path(p, (const char *const *)so->train_full.s, so->train_full.n,
                                        d)) != GELOS_OK ||
        (st = stream_path(so, "lists/full_all.list", &p, d)) != GELOS_OK ||
        (st = gelos_hts_list_write_path(p, (const char *const *)so->all_full.s, so->all_full.n,
                                        d)) != GELOS_OK)
        goto done;
    if ((st = so->head ? gelos_head_questions((unsigned)so->max_pos, &qs)
                       : gelos_face_questions(&qs))) {
        gelos_diag_set(d, st, NULL, 0, 0, -1, "out of memory");
        goto done;
    }
    *n_questions = qs.n;
    if ((st = stream_path(so, "questions/questions_qst001.hed", &p, d)) != GELOS_OK ||
        (st = gelos_hts_qset_write_path(p, &qs, d)) != GELOS_OK ||
        (st = stream_path(so, "win/pc.win1", &p, d)) != GELOS_OK ||
        (st = gelos_hts_win_write_path(p, w1, 1, d)) != GELOS_OK ||
        (st = stream_path(so, "win/pc.win2", &p, d)) != GELOS_OK ||
        (st = gelos_hts_win_write_path(p, w2, 3, d)) != GELOS_OK ||
        (st = stream_path(so, "win/pc.win3", &p, d)) != GELOS_OK ||
        (st = gelos_hts_win_write_path(p, w3, 3, d)) != GELOS_OK)
        goto done;
    for (i = 0; i < 2; i++) {
        FILE *f;
        if ((st = stream_path(so, i ? "scp/test.scp" : "scp/train.scp", &p, d)) != GELOS_OK ||
            (st = gelos_afile_open(&af, p, d)) != GELOS_OK)
            goto done;
        f = gelos_afile_stream(af);
        for (t = 0; t < c->n_takes; t++)
            if (i ? c->takes[t].test : c->takes[t].train)
                gelos_fprintf_c(f, "cmp/%s.cmp\n", c->takes[t].name);
        st = gelos_afile_commit(af, d);
        af = NULL;
        if (st != GELOS_OK)
            goto done;
    }
    st = GELOS_OK;
done:
    if (af)
        gelos_afile_abort(af);
    gelos_hts_qset_free(&qs);
    gelos_free(p);
    return st;
}

/* root/manifest.json: the layout, the cmp's shape and every take. */
static gelos_status stream_manifest(const stream_out *so, size_t n_questions, gelos_diag *d)
{
    const ann_corpus *c = so->c;
    const int head = so->head;
    gelos_afile *af = NULL;
    gelos_json j;
    char *p = NULL;
    size_t i;
    FILE *f;
    gelos_status st;

    if ((st = stream_path(so, "manifest.json", &p, d)) != GELOS_OK ||
        (st = gelos_afile_open(&af, p, d)) != GELOS_OK) {
        gelos_free(p);
        return st;
    }
    f = gelos_afile_stream(af);
    gelos_json_init(&j, f, 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "generator", "gelos " GELOS_VERSION_STRING);
    gelos_json_str(&j, "stream", so->kind);
    gelos_json_str(&j, "layout",
                   "HTS demo (data/): labels/{mono,full}/, labels/{mono,full}.mlf, "
                   "lists/, questions/, cmp/, win/, scp/");
    gelos_json_str(&j, "label_format",
                   head ? "LL^L-C+R=RR@P_N (annotate/gelos_annotate.h)"
                        : "L-C+R (annotate/gelos_annotate.h)");
    gelos_json_str(&j, "label_time_units", "100 ns");
    gelos_json_int(&j, "states", head ? 7 : 5);
    gelos_json_begin_object(&j, "cmp");
    gelos_json_str(&j, "byte_order", "big-endian");
    gelos_json_str(&j, "parm_kind", "USER");
    gelos_json_int(&j, "parm_kind_code", GELOS_HTK_USER);
    gelos_json_int(&j, "samp_period",
                   c->n_takes ? (long long)floor(1e7 / c->takes[0].rate + 0.5) : 0);
    gelos_json_int(&j, "statics", (long long)so->k);
    gelos_json_int(&j, "vector_size", (long long)(3 * so->k));
    gelos_json_str(&j, "statics_are",
                   so->stream == 2 ? "PC1..PCk of the face and the head translations "
                                     "(hts/method2/pca.txt), then head yaw, pitch, roll as clean "
                                     "scales them"
                   : head          ? "head PC1..PCk (PC1 oriented with pitch)"
                                   : "face PC1..PCk");
    gelos_json_begin_array(&j, "windows");
    gelos_json_str(&j, NULL, "win/pc.win1: 1");
    gelos_json_str(&j, NULL, "win/pc.win2: -0.5 0 0.5");
    gelos_json_str(&j, NULL, "win/pc.win3: 1 -2 1");
    gelos_json_end_array(&j);
    gelos_json_str(&j, "edges",
                   "frames outside the take repeat the first / last frame "
                   "(SPTK delta -d convention)");
    gelos_json_end_object(&j);
    gelos_json_int(&j, "n_takes", (long long)c->n_takes);
    gelos_json_int(&j, "n_mono", (long long)so->monos.n);
    gelos_json_int(&j, "n_full_train", (long long)so->train_full.n);
    gelos_json_int(&j, "n_full_all", (long long)so->all_full.n);
    gelos_json_int(&j, "n_questions", (long long)n_questions);
    gelos_json_begin_array(&j, "takes");
    for (i = 0; i < c->n_takes; i++) {
        const ann_take *t = &c->takes[i];
        gelos_json_begin_object(&j, NULL);
        gelos_json_str(&j, "name", t->name);
        gelos_json_str(&j, "sequence", t->seq);
        gelos_json_str(&j, "set", t->test ? "test" : t->train ? "train" : "unused");
        gelos_json_int(&j, "frames", (long long)t->n);
        gelos_json_int(&j, "units", (long long)(head ? t->head.n : t->face.n));
        gelos_json_bool(&j, "corrected", t->corrected);
        gelos_json_str(&j, "data_hash", t->data_hash);
        gelos_json_end_object(&j);
    }
    gelos_json_end_array(&j);
    gelos_json_end_object(&j);
    st = gelos_json_commit(&j, af, p, "the manifest", d);
    gelos_free(p);
    return st;
}

/* One stream's tree: labels, cmp, lists, questions, windows, scp, manifest. */
static gelos_status write_stream(const ann_corpus *c, int stream, gelos_annotate_summary *sum,
                                 gelos_diag *d)
{
    static const char *const subs[] = {"labels/mono", "labels/full", "cmp", "lists",
                                       "questions",   "win",         "scp"};
    stream_out so;
    size_t i, n_questions = 0;
    gelos_status st = GELOS_OK;

    memset(&so, 0, sizeof so);
    so.c = c;
    so.stream = stream;
    so.head = stream == 1;
    so.kind = stream == 2 ? "method2" : so.head ? "head" : "face";
    so.k = stream == 2 ? c->k + 3 : c->k;
    if (!(so.root = gelos_asprintf("%s/hts/%s", c->dir, so.kind)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    for (i = 0; i < sizeof subs / sizeof *subs; i++)
        if ((st = mkdir_under(so.root, subs[i], d)) != GELOS_OK)
            goto done;
    so.mono = gelos_calloc(c->n_takes + 1, sizeof *so.mono);
    so.full = gelos_calloc(c->n_takes + 1, sizeof *so.full);
    so.names = gelos_calloc(c->n_takes + 1, sizeof *so.names);
    if (!so.mono || !so.full || !so.names) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        goto done;
    }
    for (i = 0; i < c->n_takes; i++)
        if ((st = stream_take(&so, i, d)) != GELOS_OK)
            goto done;
    strset_unique(&so.train_full);
    strset_unique(&so.all_full);
    strset_unique(&so.monos);
    if (so.head)
        sum->n_full_head = so.all_full.n;
    else
        sum->n_full_face = so.all_full.n;
    if ((st = stream_lists(&so, &n_questions, d)) != GELOS_OK)
        goto done;
    st = stream_manifest(&so, n_questions, d);
done:
    if (so.mono)
        for (i = 0; i < c->n_takes; i++) {
            gelos_htk_lab_free(&so.mono[i]);
            gelos_htk_lab_free(&so.full[i]);
        }
    gelos_free(so.mono);
    gelos_free(so.full);
    gelos_free(so.names);
    strset_free(&so.train_full);
    strset_free(&so.all_full);
    strset_free(&so.monos);
    gelos_free(so.root);
    return st;
}

/* report.txt / report.json: oscillations per laugh (paper Table 3). */
static gelos_status write_report(const ann_corpus *c, const gelos_annotate_summary *s,
                                 gelos_diag *d)
{
    static const char *const rows[6] = {"0", "1", "2", "3", "4", ">=5"};
    char *p = gelos_asprintf("%s/hts/report.txt", c->dir);
    gelos_afile *af = NULL;
    gelos_status st;
    FILE *f;
    size_t i, k;
    gelos_json j;

    if (!p)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    if ((st = gelos_afile_open(&af, p, d)) != GELOS_OK)
        goto done;
    f = gelos_afile_stream(af);
    gelos_fprintf_c(f, "gelos annotate: %zu takes, %zu frames, %zu laughs, %zu oscillations\n\n",
                    s->n_takes, s->n_frames, s->n_laughs, s->n_osc);
    gelos_fprintf_c(f, "Oscillations per laugh (paper Table 3: 1:13 2:24 3:23 4:39 >=5:164)\n");
    gelos_fprintf_c(f, "  N_osc  N_occ\n");
    for (i = 0; i < 6; i++)
        gelos_fprintf_c(f, "  %5s  %5zu\n", rows[i], s->osc_table[i]);
    gelos_fprintf_c(f, "\nHead PC1 sign applied: %+d (correlation with pitch %.3f)\n", s->head_sign,
                    s->head_pitch_corr);
    gelos_fprintf_c(f, "Models: face %s, head %s\n",
                    s->face_model_from_segment ? "segment/pca_face.txt" : "fitted here",
                    s->head_model_from_segment ? "segment/pca_head.txt" : "fitted here");
    gelos_fprintf_c(f, "Split: %zu train, %zu test\n", s->n_train, s->n_test);
    gelos_fprintf_c(f, "Corrections: %zu takes (%zu made on data that changed since)\n",
                    s->n_corrected, s->n_stale);
    if (s->scored)
        gelos_fprintf_c(
            f,
            "\nAgainst the truth: boundary F1 %.4f (precision %.4f, recall %.4f, %zu of "
            "%zu true boundaries within tolerance); exact oscillation count in %.1f %% "
            "of %zu laughs\n",
            s->score.f1, s->score.precision, s->score.recall, s->score.n_match, s->score.n_true,
            100 * s->score.count_exact_rate, s->score.n_laughs);
    gelos_fprintf_c(f, "\nPer laugh (take, first frame, frames, oscillations):\n");
    for (i = 0; i < c->n_takes; i++) {
        const gelos_units *u = &c->takes[i].head;
        for (k = 0; k < u->n; k++)
            if (u->u[k].cls == GELOS_HEAD_OSC && u->u[k].pos == 1)
                gelos_fprintf_c(f, "  %s %zu %zu %u\n", c->takes[i].name, u->u[k].start,
                                u->u[k + u->u[k].count - 1].end - u->u[k].start, u->u[k].count);
    }
    if ((st = gelos_afile_commit(af, d)) != GELOS_OK)
        goto done;
    af = NULL;
    gelos_free(p);
    if (!(p = gelos_asprintf("%s/hts/report.json", c->dir))) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        goto done;
    }
    if ((st = gelos_afile_open(&af, p, d)) != GELOS_OK)
        goto done;
    f = gelos_afile_stream(af);
    gelos_json_init(&j, f, 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "generator", "gelos " GELOS_VERSION_STRING);
    gelos_json_int(&j, "n_takes", (long long)s->n_takes);
    gelos_json_int(&j, "n_laughs", (long long)s->n_laughs);
    gelos_json_int(&j, "n_osc", (long long)s->n_osc);
    gelos_json_begin_object(&j, "osc_per_laugh");
    for (i = 0; i < 6; i++)
        gelos_json_int(&j, rows[i], (long long)s->osc_table[i]);
    gelos_json_end_object(&j);
    gelos_json_int(&j, "head_sign", s->head_sign);
    gelos_json_num(&j, "head_pitch_corr", s->head_pitch_corr);
    gelos_json_int(&j, "n_train", (long long)s->n_train);
    gelos_json_int(&j, "n_test", (long long)s->n_test);
    gelos_json_int(&j, "n_corrected", (long long)s->n_corrected);
    gelos_json_int(&j, "n_stale", (long long)s->n_stale);
    if (s->scored) {
        gelos_json_begin_object(&j, "score");
        gelos_json_num(&j, "f1", s->score.f1);
        gelos_json_num(&j, "precision", s->score.precision);
        gelos_json_num(&j, "recall", s->score.recall);
        gelos_json_num(&j, "count_exact_rate", s->score.count_exact_rate);
        gelos_json_int(&j, "n_laughs", (long long)s->score.n_laughs);
        gelos_json_end_object(&j);
    }
    gelos_json_end_object(&j);
    st = gelos_json_commit(&j, af, p, "the report", d);
    af = NULL;
done:
    if (af)
        gelos_afile_abort(af);
    gelos_free(p);
    return st;
}

/* ---- the stage ----------------------------------------------------------------- */

static void free_corpus(ann_corpus *c)
{
    size_t i;
    for (i = 0; c->takes && i < c->n_takes; i++) {
        ann_take *t = &c->takes[i];
        gelos_free(t->cls);
        gelos_units_free(&t->face);
        gelos_units_free(&t->head);
        gelos_free(t->flags);
        gelos_free(t->audio);
        gelos_free(t->data_path);
    }
    gelos_free(c->takes);
    gelos_free(c->m2);
    gelos_free(c->face_pc);
    gelos_free(c->head_pc);
    gelos_free(c->pitch);
}

/* Labels of take t: face classes and head units, corrections first. */
static gelos_status label_take(ann_corpus *c, ann_take *t, const char *corr_dir,
                               const char *face_dir, gelos_annotate_summary *sum, gelos_diag *d)
{
    gelos_htk_lab lab;
    int corr_face = 0, corr_head = 0;
    double *s = c->head_pc; /* PC1 is column 0 of [N][k] */
    double *pc1 = NULL, *pitch = NULL;
    size_t f;
    gelos_status st;

    if ((st = read_lab(corr_dir, face_dir, t->name, "face", 1, t, &lab, &corr_face, d)) != GELOS_OK)
        return st;
    if (!(t->cls = gelos_malloc(t->n ? t->n : 1))) {
        gelos_htk_lab_free(&lab);
        return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    }
    st = gelos_seg_from_lab(&lab, t->rate, t->cls, t->n, d);
    gelos_htk_lab_free(&lab);
    if (st != GELOS_OK)
        return st;
    if ((st = gelos_face_units(t->cls, t->n, &t->face)) != GELOS_OK)
        return gelos_diag_set(d, st, NULL, 0, 0, -1, "out of memory");
    gelos_seg_sequence(t->cls, t->n, t->seq, sizeof t->seq);

    st = read_lab(corr_dir, NULL, t->name, "head", 0, t, &lab, &corr_head, d);
    if (st == GELOS_OK) {
        st = gelos_units_from_lab(&lab, 1, t->rate, t->n, &t->head, d);
        gelos_htk_lab_free(&lab);
        if (st != GELOS_OK)
            return st;
    } else if (st == GELOS_ERR_NOT_FOUND) {
        pc1 = gelos_mallocarray(t->n ? t->n : 1, sizeof *pc1);
        pitch = gelos_mallocarray(t->n ? t->n : 1, sizeof *pitch);
        if (!pc1 || !pitch) {
            gelos_free(pc1);
            gelos_free(pitch);
            return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        }
        for (f = 0; f < t->n; f++) {
            pc1[f] = s[(t->off + f) * c->k];
            pitch[f] = c->pitch[t->off + f];
        }
        st = gelos_head_units(c->o->signal == GELOS_OSC_PITCH ? pitch : pc1,
                              c->o->signal == GELOS_OSC_PC1_PITCH ? pitch : NULL, t->n, t->rate,
                              t->cls, &c->o->osc, &t->head);
        gelos_free(pc1);
        gelos_free(pitch);
        if (st != GELOS_OK)
            return gelos_diag_set(d, st, NULL, 0, 0, -1, "head units");
    } else {
        return st;
    }
    t->corrected = corr_face || corr_head;
    if (t->corrected) {
        char recorded[17];
        read_meta_hash(corr_dir, t->name, recorded);
        sum->n_corrected++;
        if (recorded[0] && strcmp(recorded, t->data_hash) != 0) {
            t->stale = 1;
            sum->n_stale++;
            gelos_diag_warn(d,
                            "take %s: its correction was made on data with hash %s, the data "
                            "now has %s; the correction is still used, review it",
                            t->name, recorded, t->data_hash);
        }
    }
    return GELOS_OK;
}

/* Head PC1 oriented to grow with pitch (see gelos_annotate.h), from the
 * projections of every frame and the sums of head PC1 and pitch. */
static void orient_head(ann_corpus *c, const ann_pass *p, size_t n, gelos_annotate_summary *sum)
{
    double sxy = 0, sxx = 0, syy = 0, mx = p->mx, my = p->my;
    size_t r;
    if (n) {
        mx /= (double)n;
        my /= (double)n;
    }
    for (r = 0; r < n; r++) {
        double x = c->head_pc[r * c->k] - mx, y = c->pitch[r] - my;
        sxy += x * y;
        sxx += x * x;
        syy += y * y;
    }
    c->head_sign = sxy < 0 ? -1 : 1;
    sum->head_sign = c->head_sign;
    sum->head_pitch_corr = sxx > 0 && syy > 0 ? fabs(sxy) / sqrt(sxx * syy) : 0;
    if (c->head_sign < 0)
        for (r = 0; r < n; r++)
            c->head_pc[r * c->k] = -c->head_pc[r * c->k];
}

/* The face and head models (segment/'s, or fitted here), the Method 2
 * model, every frame's PCs: the passes. */
static gelos_status fit_and_project(ann_corpus *c, ann_pass *p, gelos_pca_model *fm,
                                    gelos_pca_model *hm, gelos_pca_model *m2,
                                    gelos_annotate_summary *sum, gelos_diag *d)
{
    const gelos_corpus_data *sd = gelos_corpus_stream_index(p->cs);
    size_t fd = 0, n;
    double hscale[6];
    gelos_status st;
    gelos_head_range_init(p->range);
    /* the face's mean is summed whether or not segment/ has the model: its
     * dimensions are known only once a take is read */
    if ((st = run_pass(c, p, 0, NULL, NULL, NULL, d)))
        return st;
    fd = sd->face_dim;
    if ((st = read_model(c->dir, "pca_face.txt", fd, c->k, fm, &sum->face_model_from_segment, d)) ||
        (st = read_model(c->dir, "pca_head.txt", 6, c->k, hm, &sum->head_model_from_segment, d)))
        return st;
    if (sum->face_model_from_segment) {
        gelos_pca_acc_free(p->fa);
        p->fa = NULL;
    }
    gelos_head_range_scale(p->range, hscale);
    if (!sum->head_model_from_segment && gelos_pca_acc_new(6, hscale, &p->ha))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    if ((st = run_pass(c, p, 1, NULL, NULL, NULL, d)) ||
        (p->fa && (st = fit_model(p->fa, "face", c->k, fm, d))) ||
        (p->ha && ((st = run_pass(c, p, 2, NULL, NULL, NULL, d)) ||
                   (st = fit_model(p->ha, "head", c->k, hm, d)))))
        return st;
    if ((st = gelos_pca_acc_fit(p->ma, "method2", m2, d)))
        return st;
    if (m2->n_comp < c->k)
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                              "method 2 PCA has %zu components, %zu are needed", m2->n_comp, c->k);
    n = sd->n;
    c->face_pc = gelos_mallocarray(n * c->k + 1, sizeof *c->face_pc);
    c->head_pc = gelos_mallocarray(n * c->k + 1, sizeof *c->head_pc);
    c->pitch = gelos_mallocarray(n + 1, sizeof *c->pitch);
    c->m2 = gelos_mallocarray(n * (c->k + 3) + 1, sizeof *c->m2);
    if (!c->face_pc || !c->head_pc || !c->pitch || !c->m2)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    if ((st = run_pass(c, p, 3, fm, hm, m2, d)))
        return st;
    orient_head(c, p, n, sum);
    return GELOS_OK;
}

/* Laughs and oscillations of take t into the summary's Table 3: a laugh
 * is counted by its first oscillation, or as row 0 when none overlaps it. */
static void count_laughs(const ann_take *t, gelos_annotate_summary *sum)
{
    size_t k, h;
    sum->n_frames += t->n;
    for (k = 0; k < t->head.n; k++)
        if (t->head.u[k].cls == GELOS_HEAD_OSC) {
            sum->n_osc++;
            if (t->head.u[k].pos == 1) {
                sum->n_laughs++;
                sum->osc_table[t->head.u[k].count < 5 ? t->head.u[k].count : 5]++;
            }
        }
    for (k = 0; k < t->face.n; k++) {
        const gelos_unit *fu = &t->face.u[k];
        int any = 0;
        if (fu->cls != 1)
            continue;
        for (h = 0; h < t->head.n && !any; h++)
            any = t->head.u[h].cls == GELOS_HEAD_OSC && t->head.u[h].end > fu->start &&
                  t->head.u[h].start < fu->end;
        if (!any) {
            sum->n_laughs++;
            sum->osc_table[0]++;
        }
    }
}

/* Every take's frames, data file and hash, labels (corrections first). */
static gelos_status label_takes(ann_corpus *c, const gelos_corpus_data *sd, const char *corr_dir,
                                const char *face_dir, gelos_annotate_summary *sum, gelos_diag *d)
{
    size_t i;
    gelos_status st;
    c->n_takes = sd->n_takes;
    for (i = 0; i < sd->n_takes; i++) {
        ann_take *t = &c->takes[i];
        char *clean = gelos_asprintf("%s/clean/%s.c3d", c->dir, sd->names[i]);
        t->name = sd->names[i];
        t->rate = sd->rates[i];
        t->off = sd->offset[i];
        t->n = sd->offset[i + 1] - sd->offset[i];
        if (!clean)
            return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        if (sd->from_clean && ann_exists(clean)) {
            t->data_path = clean;
        } else {
            gelos_free(clean);
            if (!(t->data_path = gelos_asprintf("%s/takes/%s.c3d", c->dir, sd->names[i])))
                return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        }
        if ((st = gelos_annotate_file_hash(t->data_path, t->data_hash, d)) != GELOS_OK ||
            (st = label_take(c, t, corr_dir, face_dir, sum, d)) != GELOS_OK) {
            gelos_diag_prefix(d, "take %s: ", t->name);
            return st;
        }
        count_laughs(t, sum);
    }
    return GELOS_OK;
}

/* The test split: the manifest's, else drawn; every other take trains, as
 * in the paper (19 of the 147 A-B-A / C-B-C takes held out, the other 231
 * of 250 trained on). */
static gelos_status choose_split(ann_corpus *c, gelos_annotate_summary *sum, gelos_diag *d)
{
    size_t i;
    gelos_status st = read_split(c->dir, c->takes, c->n_takes, d);
    if (st == GELOS_ERR_NOT_FOUND &&
        (st = draw_split(c->takes, c->n_takes, c->o->n_test, c->o->split_seed)) != GELOS_OK)
        gelos_diag_set(d, st, NULL, 0, 0, -1, "out of memory");
    if (st)
        return st;
    for (i = 0; i < c->n_takes; i++) {
        c->takes[i].train = !c->takes[i].test;
        sum->n_train += (size_t)c->takes[i].train;
        sum->n_test += (size_t)c->takes[i].test;
    }
    sum->n_takes = c->n_takes;
    if (c->o->write_hts && sum->n_train == 0)
        return gelos_diag_set(d, GELOS_ERR_INVALID, c->dir, 0, 0, -1,
                              "nothing to train on: the test split holds all %zu takes of the "
                              "corpus (run 'gelos segment' again to draw it, or add takes)",
                              c->n_takes);
    return GELOS_OK;
}

/* Head units of take t against o->truth_dir/<utt>.{head,face}.lab, when
 * both are there, added to sum->score. */
static gelos_status score_take(const ann_corpus *c, const ann_take *t, gelos_annotate_summary *sum,
                               gelos_diag *d)
{
    const gelos_annotate_opts *o = c->o;
    gelos_htk_lab th, tf;
    gelos_units uh, uf;
    char *ph = gelos_asprintf("%s/%s.head.lab", o->truth_dir, t->name);
    char *pf = gelos_asprintf("%s/%s.face.lab", o->truth_dir, t->name);
    gelos_status st = GELOS_OK;
    gelos_htk_lab_init(&th);
    gelos_htk_lab_init(&tf);
    gelos_units_init(&uh);
    gelos_units_init(&uf);
    if (!ph || !pf) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    } else if (ann_exists(ph) && ann_exists(pf)) {
        if ((st = gelos_htk_lab_read_path(ph, &th, d)) == GELOS_OK &&
            (st = gelos_htk_lab_read_path(pf, &tf, d)) == GELOS_OK &&
            (st = gelos_units_from_lab(&th, 1, t->rate, t->n, &uh, d)) == GELOS_OK &&
            (st = gelos_units_from_lab(&tf, 0, t->rate, t->n, &uf, d)) == GELOS_OK)
            st = gelos_osc_score_take(&t->head, &uh, &uf, t->rate, 3, o->osc.margin, &sum->score);
    }
    gelos_free(ph);
    gelos_free(pf);
    gelos_htk_lab_free(&th);
    gelos_htk_lab_free(&tf);
    gelos_units_free(&uh);
    gelos_units_free(&uf);
    return st;
}

static gelos_status score_truth(const ann_corpus *c, gelos_annotate_summary *sum, gelos_diag *d)
{
    size_t i;
    gelos_status st;
    for (i = 0; i < c->n_takes; i++)
        if ((st = score_take(c, &c->takes[i], sum, d)) != GELOS_OK)
            return st;
    gelos_osc_score_finish(&sum->score);
    sum->scored = sum->score.n_takes > 0;
    return GELOS_OK;
}

/* How much a person should look: repaired data, unreliable frames, laughs
 * without oscillations, rare sequences, stale corrections; a take already
 * corrected on its data last. */
static double review_score(const ann_take *t)
{
    size_t k, h, n_laugh_no_osc = 0;
    for (k = 0; k < t->face.n; k++) {
        int any = 0;
        if (t->face.u[k].cls != 1)
            continue;
        for (h = 0; h < t->head.n && !any; h++)
            any = t->head.u[h].cls == GELOS_HEAD_OSC && t->head.u[h].end > t->face.u[k].start &&
                  t->head.u[h].start < t->face.u[k].end;
        n_laugh_no_osc += !any;
    }
    return (double)t->n_filled / (double)(t->n ? t->n : 1) +
           2.0 * (double)t->n_review / (double)(t->n ? t->n : 1) + 0.5 * (double)n_laugh_no_osc +
           (gelos_seq_category(t->seq) == GELOS_SEQ_OTHER ? 0.25 : 0) + (t->stale ? 1.0 : 0) -
           (t->corrected && !t->stale ? 10.0 : 0);
}

/* The HTS corpus (face, head and Method 2 streams, Method 2's PCA, the
 * report) between hts/inputs.json begun and committed. */
static gelos_status write_hts(const ann_corpus *c, const char *face_dir, const gelos_pca_model *m2,
                              gelos_annotate_summary *sum, gelos_diag *d)
{
    gelos_prov *prov = NULL;
    gelos_status st;
    if ((st = ann_prov_begin(c, face_dir, &prov, d)) != GELOS_OK ||
        (st = write_stream(c, 0, sum, d)) != GELOS_OK ||
        (st = write_stream(c, 1, sum, d)) != GELOS_OK ||
        (st = write_stream(c, 2, sum, d)) != GELOS_OK ||
        (st = write_method2_pca(c, m2, d)) != GELOS_OK ||
        (st = write_report(c, sum, d)) != GELOS_OK) {
        gelos_prov_free(prov);
        return st;
    }
    return ann_prov_commit(c, prov, d);
}

/* annotations/ (TextGrid, EAF) and review/ (pictures on workers, then the
 * index) of every take, or of o->only; then, for the whole corpus, the
 * review pictures and annotations of takes it no longer has removed. */
static gelos_status export_and_review(ann_corpus *c, gelos_progress_fn progress, void *ud,
                                      gelos_annotate_summary *sum, gelos_diag *d)
{
    static const char *const review_dirs[] = {"review", "review", "review", "review"},
                             *const review_sufs[] = {".png", ".mp4", ".webm", ".avi"};
    const gelos_annotate_opts *o = c->o;
    size_t i, n_review = 0, *review_idx = gelos_mallocarray(c->n_takes + 1, sizeof *review_idx);
    gelos_status st = GELOS_OK;
    if (!review_idx)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    for (i = 0; i < c->n_takes; i++) {
        ann_take *t = &c->takes[i];
        if (o->only && strcmp(o->only, t->name) != 0)
            continue;
        if ((st = load_flags(t, d)) != GELOS_OK) {
            gelos_diag_prefix(d, "take %s: ", t->name);
            goto done;
        }
        t->review_score = review_score(t);
        if (o->exports && (st = ann_export_take(c, t, &sum->n_edited_kept, d)) != GELOS_OK) {
            gelos_diag_prefix(d, "take %s: ", t->name);
            goto done;
        }
        if (o->review && o->figure_sink)
            review_idx[n_review++] = i;
        if (progress && progress(ud, "annotate", i + 1, c->n_takes)) {
            st = gelos_diag_set(d, GELOS_ERR_CANCELLED, NULL, 0, 0, -1, "cancelled");
            goto done;
        }
    }
    if ((st = ann_review_takes(c, review_idx, n_review, o->threads, progress, ud, d)) != GELOS_OK)
        goto done;
    if (o->review && !o->only && (st = ann_review_index(c, d)) != GELOS_OK)
        goto done;
    if (!o->only && ((o->review && (st = ann_prune(c, review_dirs, review_sufs, 4, d))) ||
                     (o->exports && (st = ann_export_prune(c, &sum->n_edited_kept, d)))))
        goto done;
done:
    gelos_free(review_idx);
    return st;
}

gelos_status gelos_annotate_corpus(const char *corpus_dir, const gelos_annotate_opts *o,
                                   gelos_progress_fn progress, void *ud,
                                   gelos_annotate_summary *summary, gelos_diag *d)
{
    gelos_annotate_opts def;
    gelos_annotate_summary sum;
    const gelos_corpus_data *sd;
    ann_pass ap;
    gelos_pca_model fm, hm, m2;
    ann_corpus c;
    char *corr_dir = NULL, *face_dir = NULL;
    gelos_status st;

    if (!o) {
        gelos_annotate_opts_default(&def);
        o = &def;
    }
    memset(&sum, 0, sizeof sum);
    memset(&ap, 0, sizeof ap);
    memset(&fm, 0, sizeof fm);
    memset(&hm, 0, sizeof hm);
    memset(&m2, 0, sizeof m2);
    memset(&c, 0, sizeof c);
    c.dir = corpus_dir;
    c.o = o;
    c.k = o->n_pcs ? o->n_pcs : 4;
    if (c.k > 6)
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                              "%zu principal components asked, the head has 6", c.k);

    if ((st = gelos_prov_check(corpus_dir, "annotate", d)) != GELOS_OK ||
        (st = gelos_corpus_stream_open(corpus_dir, GELOS_CORPUS_SOURCE_AUTO, NULL, 0, progress, ud,
                                       &ap.cs, d)) != GELOS_OK ||
        (st = fit_and_project(&c, &ap, &fm, &hm, &m2, &sum, d)) != GELOS_OK)
        goto done;
    sd = gelos_corpus_stream_index(ap.cs);
    c.takes = gelos_calloc(sd->n_takes + 1, sizeof *c.takes);
    corr_dir = ann_path(corpus_dir, "corrections", NULL);
    face_dir = o->face_labels_dir ? gelos_strdup(o->face_labels_dir)
                                  : ann_path(corpus_dir, "segment/labels", NULL);
    if (!c.takes || !corr_dir || !face_dir) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        goto done;
    }
    if ((st = label_takes(&c, sd, corr_dir, face_dir, &sum, d)) != GELOS_OK ||
        (st = choose_split(&c, &sum, d)) != GELOS_OK ||
        (o->truth_dir && (st = score_truth(&c, &sum, d)) != GELOS_OK))
        goto done;
    if (o->write_hts && (st = write_hts(&c, face_dir, &m2, &sum, d)) != GELOS_OK)
        goto done;
    if ((o->review || o->exports) &&
        (st = export_and_review(&c, progress, ud, &sum, d)) != GELOS_OK)
        goto done;
    if (summary)
        *summary = sum;
done:
    free_corpus(&c);
    gelos_pca_model_free(&fm);
    gelos_pca_model_free(&hm);
    gelos_pca_model_free(&m2);
    pass_free(&ap);
    gelos_free(corr_dir);
    gelos_free(face_dir);
    return st;
}
