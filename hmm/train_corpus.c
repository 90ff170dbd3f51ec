/* gelos train on a corpus: CORPUS/hts/<stream>/ in, CORPUS/models/<stream>/
 * out (gelos_hsmm.h). Reading checks what the trainer relies on and names
 * the file: every label file's end matches its .cmp's frame count, mono and
 * full labels share their times, every label lasts at least one frame per
 * state, no feature is NaN or infinite. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "gelos_hsmm.h"
#include "gelos_htk.h"
#include "gelos_htkparam.h"
#include "gelos_json.h"
#include "gelos_manifest.h"
#include "gelos_provenance.h"
#include "gelos_text.h"

typedef struct loaded {
    gelos_train_data data;
    gelos_train_take *takes;
    gelos_htkparam *cmp;
    gelos_htk_lab *full, *mono;
    gelos_train_seg **segs;
    char **names;
    size_t n;
} loaded;

static void loaded_free(loaded *l)
{
    for (size_t i = 0; i < l->n; i++) {
        if (l->cmp)
            gelos_htkparam_free(&l->cmp[i]);
        if (l->full)
            gelos_htk_lab_free(&l->full[i]);
        if (l->mono)
            gelos_htk_lab_free(&l->mono[i]);
        if (l->segs)
            gelos_free(l->segs[i]);
    }
    gelos_free(l->takes);
    gelos_free(l->cmp);
    gelos_free(l->full);
    gelos_free(l->mono);
    gelos_free(l->segs);
    gelos_list_free(l->names, l->n);
    memset(l, 0, sizeof *l);
}

static int file_exists(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0;
}

/* Take names of an scp file of "cmp/<utt>.cmp" lines. */
static gelos_status read_scp(const char *path, char ***names, size_t *n, gelos_diag *d)
{
    char **lines = NULL;
    size_t nl = 0;
    gelos_status st = gelos_hts_list_read_path(path, &lines, &nl, d);
    if (st != GELOS_OK)
        return st;
    for (size_t i = 0; i < nl; i++) {
        char *s = lines[i], *slash = strrchr(s, '/'), *dot;
        char *base = slash ? slash + 1 : s;
        dot = strrchr(base, '.');
        if (!dot || strcmp(dot, ".cmp") != 0 || dot == base) {
            st = gelos_diag_set(d, GELOS_ERR_FORMAT, path, (unsigned long)(i + 1), 1, -1,
                                "expected a line 'cmp/<take>.cmp', found \"%s\"", s);
            gelos_list_free(lines, nl);
            return st;
        }
        *dot = '\0';
        memmove(s, base, strlen(base) + 1);
    }
    *names = lines;
    *n = nl;
    return GELOS_OK;
}

/* Labels -> segments in frames, checked against the features and the
 * model's n_states (gelos_train checks it too, but can name only the take). */
static gelos_status make_segs(const char *take, const char *full_path, const gelos_htk_lab *full,
                              const gelos_htk_lab *mono, const gelos_htkparam *cmp, size_t n_states,
                              gelos_train_seg **out, gelos_diag *d)
{
    const long long per = cmp->samp_period;
    gelos_train_seg *sg;
    if (full->n == 0)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, full_path, 0, 0, -1, "no labels");
    if (mono->n != full->n)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, full_path, 0, 0, -1,
                              "%zu full-context labels but %zu mono labels for take %s", full->n,
                              mono->n, take);
    sg = gelos_calloc(full->n, sizeof *sg);
    if (!sg)
        return GELOS_ERR_NOMEM;
    for (size_t k = 0; k < full->n; k++) {
        const gelos_htk_seg *f = &full->segs[k], *m = &mono->segs[k];
        if (f->start < 0 || f->end < 0) {
            gelos_free(sg);
            return gelos_diag_set(d, GELOS_ERR_FORMAT, full_path, (unsigned long)(k + 1), 1, -1,
                                  "expected a timed label 'start end label', found one without "
                                  "times");
        }
        if (f->start != m->start || f->end != m->end) {
            gelos_free(sg);
            return gelos_diag_set(d, GELOS_ERR_FORMAT, full_path, (unsigned long)(k + 1), 1, -1,
                                  "times %lld %lld differ from the mono label's %lld %lld",
                                  f->start, f->end, m->start, m->end);
        }
        sg[k].start = (size_t)((f->start + per / 2) / per);
        sg[k].end = (size_t)((f->end + per / 2) / per);
        sg[k].full = f->label;
        sg[k].mono = m->label;
        sg[k].line = (unsigned long)(k + 1);
        if (sg[k].end < sg[k].start + n_states) {
            size_t len = sg[k].end > sg[k].start ? sg[k].end - sg[k].start : 0;
            gelos_free(sg);
            return gelos_diag_set(d, GELOS_ERR_FORMAT, full_path, (unsigned long)(k + 1), 1, -1,
                                  "take %s: label %zu (%s) lasts %zu frames, fewer than the %zu "
                                  "states of its model",
                                  take, k + 1, f->label, len, n_states);
        }
    }
    if (sg[full->n - 1].end != cmp->n_frames) {
        size_t e = sg[full->n - 1].end;
        gelos_free(sg);
        return gelos_diag_set(d, GELOS_ERR_FORMAT, full_path, (unsigned long)full->n, 1, -1,
                              "the labels end at frame %zu but cmp/%s.cmp has %zu frames", e, take,
                              cmp->n_frames);
    }
    *out = sg;
    return GELOS_OK;
}

static gelos_status load_takes(const char *root, char **names, size_t n, size_t dim_expect,
                               size_t n_states, loaded *l, gelos_diag *d)
{
    gelos_status st = GELOS_ERR_NOMEM;
    l->names = names;
    l->n = n;
    l->takes = gelos_calloc(n + 1, sizeof *l->takes);
    l->cmp = gelos_calloc(n + 1, sizeof *l->cmp);
    l->full = gelos_calloc(n + 1, sizeof *l->full);
    l->mono = gelos_calloc(n + 1, sizeof *l->mono);
    l->segs = gelos_calloc(n + 1, sizeof *l->segs);
    if (!l->takes || !l->cmp || !l->full || !l->mono || !l->segs)
        return GELOS_ERR_NOMEM;
    for (size_t i = 0; i < n; i++) {
        char *pc = gelos_asprintf("%s/cmp/%s.cmp", root, names[i]),
             *pf = gelos_asprintf("%s/labels/full/%s.lab", root, names[i]),
             *pm = gelos_asprintf("%s/labels/mono/%s.lab", root, names[i]);
        st = !pc || !pf || !pm ? GELOS_ERR_NOMEM : GELOS_OK;
        if (st == GELOS_OK)
            st = gelos_htkparam_read_path(pc, &l->cmp[i], d);
        if (st == GELOS_OK && (l->cmp[i].dim != dim_expect || l->cmp[i].samp_period <= 0))
            st = gelos_diag_set(d, GELOS_ERR_FORMAT, pc, 0, 0, 0,
                                "expected frames of %zu features, found %zu", dim_expect,
                                l->cmp[i].dim);
        for (size_t f = 0; st == GELOS_OK && f < l->cmp[i].n_frames * l->cmp[i].dim; f++)
            if (!isfinite(l->cmp[i].data[f]))
                st = gelos_diag_set(d, GELOS_ERR_FORMAT, pc, 0, 0, 12 + (long long)f * 4,
                                    "frame %zu, feature %zu: expected a finite number, found %g",
                                    f / l->cmp[i].dim, f % l->cmp[i].dim + 1,
                                    (double)l->cmp[i].data[f]);
        if (st == GELOS_OK)
            st = gelos_htk_lab_read_path(pf, &l->full[i], d);
        if (st == GELOS_OK)
            st = gelos_htk_lab_read_path(pm, &l->mono[i], d);
        if (st == GELOS_OK)
            st = make_segs(names[i], pf, &l->full[i], &l->mono[i], &l->cmp[i], n_states,
                           &l->segs[i], d);
        gelos_free(pc);
        gelos_free(pf);
        gelos_free(pm);
        if (st != GELOS_OK)
            return st;
        l->takes[i].name = names[i];
        l->takes[i].n_frames = l->cmp[i].n_frames;
        l->takes[i].obs = l->cmp[i].data;
        l->takes[i].n_seg = l->full[i].n;
        l->takes[i].seg = l->segs[i];
    }
    l->data.n_takes = n;
    l->data.takes = l->takes;
    return GELOS_OK;
}

/* The window files of win/ (pc.win1, pc.win2, pc.win3), in name order. */
static gelos_status read_windows(const char *root, gelos_train_data *D, gelos_diag *d)
{
    char **names = NULL;
    size_t n = 0;
    char *dir = gelos_asprintf("%s/win", root);
    gelos_status st;
    if (!dir)
        return GELOS_ERR_NOMEM;
    st = gelos_list_names(dir, "", &names, &n);
    if (st == GELOS_OK && (n < 1 || n > GELOS_VOICE_MAX_WINDOWS))
        st = gelos_diag_set(d, GELOS_ERR_FORMAT, dir, 0, 0, -1,
                            "expected 1 to %d window files, found %zu", GELOS_VOICE_MAX_WINDOWS, n);
    for (size_t i = 0; st == GELOS_OK && i < n; i++) {
        char *p = gelos_asprintf("%s/%s", dir, names[i]);
        size_t k = 0;
        st = p ? gelos_hts_win_read_path(p, D->win[i], GELOS_VOICE_MAX_WIN_LEN, &k, d)
               : GELOS_ERR_NOMEM;
        D->win_len[i] = k;
        gelos_free(p);
    }
    D->n_windows = n;
    gelos_list_free(names, n);
    gelos_free(dir);
    return st;
}

/* "states" and cmp "vector_size" of hts/<stream>/manifest.json. */
static gelos_status read_hts_manifest(const char *root, size_t *states, size_t *dim, gelos_diag *d)
{
    char *p = gelos_asprintf("%s/manifest.json", root);
    gelos_jvalue v;
    const gelos_jvalue *x, *cmp;
    gelos_status st;
    if (!p)
        return GELOS_ERR_NOMEM;
    st = gelos_jvalue_read_path(p, &v, d);
    if (st != GELOS_OK) {
        gelos_free(p);
        return st;
    }
    x = gelos_jvalue_get(&v, "states");
    cmp = gelos_jvalue_get(&v, "cmp");
    if (x && x->type == GELOS_JSON_NUMBER && x->num >= 1 && x->num <= 32)
        *states = (size_t)x->num;
    x = cmp ? gelos_jvalue_get(cmp, "vector_size") : NULL;
    if (!x || x->type != GELOS_JSON_NUMBER || !(x->num >= 1 && x->num <= 64))
        st = gelos_diag_set(d, GELOS_ERR_FORMAT, p, 0, 0, -1,
                            "expected \"cmp\": {\"vector_size\": 1..64}");
    else
        *dim = (size_t)x->num;
    gelos_jvalue_free(&v);
    gelos_free(p);
    return st;
}

/* ---- writing -------------------------------------------------------------------- */

typedef struct outputs {
    const gelos_voice *v;
    const gelos_train_log *log;
    const char *stream;
    char **all;
    size_t n_all;
} outputs;

static gelos_status write_trees(FILE *f, const void *ctx, gelos_diag *d)
{
    const outputs *o = ctx;
    const gelos_voice *v = o->v;
    gelos_status st = gelos_hts_qset_write_file(f, &v->questions, d);
    char pat[32], pre[64];
    for (size_t s = 0; st == GELOS_OK && s < v->n_states; s++) {
        snprintf(pat, sizeof pat, "{*}[%zu]", s + 2);
        snprintf(pre, sizeof pre, "%s_s%zu", o->stream, s + 2);
        fputc('\n', f);
        st = gelos_tree_write_hts(f, &v->streams[0].trees[s], &v->questions, pat, pre, d);
    }
    if (st == GELOS_OK) {
        fputc('\n', f);
        st = gelos_tree_write_hts(f, &v->dur_tree, &v->questions, "{*}[2]", "dur_s2", d);
    }
    return st;
}

static gelos_status write_contexts(FILE *f, const void *ctx, gelos_diag *d)
{
    const outputs *o = ctx;
    const gelos_voice *v = o->v;
    (void)d;
    fprintf(f, "# context  duration-pdf  state-pdfs (1-based, as the leaves of trees.inf)\n");
    for (size_t i = 0; i < o->n_all; i++) {
        fprintf(f, "%s %d", o->all[i],
                gelos_tree_lookup(&v->dur_tree, &v->questions, o->all[i]) + 1);
        for (size_t s = 0; s < v->n_states; s++)
            fprintf(f, " %d",
                    gelos_tree_lookup(&v->streams[0].trees[s], &v->questions, o->all[i]) + 1);
        fputc('\n', f);
    }
    return ferror(f) ? GELOS_ERR_IO : GELOS_OK;
}

static const char *const stage_names[8] = {"global",  "init", "rest",     "embedded",
                                           "cluster", "tied", "cluster2", "tied2"};

static gelos_status write_log_txt(FILE *f, const void *ctx, gelos_diag *d)
{
    const outputs *o = ctx;
    const gelos_train_log *l = o->log;
    char a[GELOS_FMT_DOUBLE_MAX], b[GELOS_FMT_DOUBLE_MAX];
    (void)d;
    fprintf(f, "gelos %s: HSMM training of the %s stream\n", gelos_version(), o->stream);
    fprintf(f, "%zu frames, %zu labels, %zu contexts, %zu classes, %zu states\n\n", l->n_frames,
            l->n_labels, l->n_contexts, l->n_classes, o->v->n_states);
    fprintf(f, "log-likelihood per frame\n");
    for (size_t i = 0; i < l->n_iter; i++) {
        gelos_fmt_double_g(a, sizeof a, l->iter[i].ll_per_frame, 10);
        fprintf(f, "  %-9s %2u  %s\n", l->iter[i].stage, l->iter[i].iter, a);
    }
    fprintf(f, "\ntrees (MDL)\n");
    for (size_t i = 0; i < l->n_tree; i++) {
        gelos_fmt_double_g(a, sizeof a, l->tree[i].info.log_lik_root, 10);
        gelos_fmt_double_g(b, sizeof b, l->tree[i].info.log_lik, 10);
        fprintf(f, "  pass %u %-9s %4zu contexts -> %3zu leaves (log-likelihood %s -> %s)\n",
                l->tree[i].pass, l->tree[i].name, l->tree[i].n_items, l->tree[i].info.n_leaves, a,
                b);
    }
    if (l->has_heldout) {
        gelos_fmt_double_g(a, sizeof a, l->heldout_ll_mono, 8);
        gelos_fmt_double_g(b, sizeof b, l->heldout_ll, 8);
        fprintf(f,
                "\nheld-out takes (%zu frames), log-likelihood per frame: monophones %s, "
                "clustered %s\n",
                l->heldout_frames, a, b);
    }
    fprintf(f, "\nseconds per stage\n");
    for (int i = 0; i < 8; i++) {
        gelos_fmt_double_g(a, sizeof a, l->seconds[i], 3);
        fprintf(f, "  %-9s %s\n", stage_names[i], a);
    }
    return ferror(f) ? GELOS_ERR_IO : GELOS_OK;
}

static gelos_status write_log_json(const char *path, const outputs *o, gelos_diag *d)
{
    const gelos_train_log *l = o->log;
    gelos_afile *af;
    gelos_json j;
    gelos_status st = gelos_afile_open(&af, path, d);
    if (st != GELOS_OK)
        return st;
    gelos_json_init(&j, gelos_afile_stream(af), 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "generator", "gelos " GELOS_VERSION_STRING);
    gelos_json_str(&j, "stage", "train");
    gelos_json_str(&j, "stream", o->stream);
    gelos_json_int(&j, "states", (long long)o->v->n_states);
    gelos_json_int(&j, "frames", (long long)l->n_frames);
    gelos_json_int(&j, "labels", (long long)l->n_labels);
    gelos_json_int(&j, "contexts", (long long)l->n_contexts);
    gelos_json_int(&j, "classes", (long long)l->n_classes);
    gelos_json_begin_array(&j, "iterations");
    for (size_t i = 0; i < l->n_iter; i++) {
        gelos_json_begin_object(&j, NULL);
        gelos_json_str(&j, "stage", l->iter[i].stage);
        gelos_json_int(&j, "iter", l->iter[i].iter);
        gelos_json_num(&j, "ll_per_frame", l->iter[i].ll_per_frame);
        gelos_json_end_object(&j);
    }
    gelos_json_end_array(&j);
    gelos_json_begin_array(&j, "trees");
    for (size_t i = 0; i < l->n_tree; i++) {
        gelos_json_begin_object(&j, NULL);
        gelos_json_int(&j, "pass", l->tree[i].pass);
        gelos_json_str(&j, "tree", l->tree[i].name);
        gelos_json_int(&j, "contexts", (long long)l->tree[i].n_items);
        gelos_json_int(&j, "leaves", (long long)l->tree[i].info.n_leaves);
        gelos_json_num(&j, "occupancy", l->tree[i].info.occ_root);
        gelos_json_num(&j, "log_lik_root", l->tree[i].info.log_lik_root);
        gelos_json_num(&j, "log_lik_leaves", l->tree[i].info.log_lik);
        gelos_json_end_object(&j);
    }
    gelos_json_end_array(&j);
    if (l->has_heldout) {
        gelos_json_begin_object(&j, "heldout");
        gelos_json_int(&j, "frames", (long long)l->heldout_frames);
        gelos_json_num(&j, "ll_per_frame_mono", l->heldout_ll_mono);
        gelos_json_num(&j, "ll_per_frame_clustered", l->heldout_ll);
        gelos_json_end_object(&j);
    }
    gelos_json_begin_object(&j, "seconds");
    for (int i = 0; i < 8; i++)
        gelos_json_num(&j, stage_names[i], l->seconds[i]);
    gelos_json_end_object(&j);
    gelos_json_end_object(&j);
    return gelos_json_commit(&j, af, path, "the training log", d);
}

/* Remove the known files of a models folder and the folder. */
static void remove_models_dir(const char *dir)
{
    static const char *const files[] = {"voice.gelos", "trees.inf", "contexts.txt", "log.txt",
                                        "log.json"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        char *p = gelos_asprintf("%s/%s", dir, files[i]);
        if (p)
            unlink(p);
        gelos_free(p);
    }
    rmdir(dir);
}

static gelos_status write_outputs(const char *corpus, const outputs *o, int htsvoice, char *out_dir,
                                  size_t out_n, gelos_diag *d)
{
    char *models = gelos_asprintf("%s/models", corpus),
         *final = gelos_asprintf("%s/models/%s", corpus, o->stream),
         *stage = gelos_asprintf("%s/models/.%s.tmp-XXXXXX", corpus, o->stream),
         *old = gelos_asprintf("%s/models/.%s.old-XXXXXX", corpus, o->stream), *p = NULL;
    gelos_status st = GELOS_ERR_NOMEM;
    int staged = 0;

    if (!models || !final || !stage || !old)
        goto done;
    if ((st = gelos_mkdirs(models, d)) != GELOS_OK)
        goto done;
    if (!mkdtemp(stage)) {
        st = gelos_diag_set(d, GELOS_ERR_IO, models, 0, 0, -1, "cannot create a folder: %s",
                            strerror(errno));
        goto done;
    }
    staged = 1;
#define OUT(name, call)                                                                            \
    do {                                                                                           \
        gelos_free(p);                                                                             \
        if (!(p = gelos_asprintf("%s/%s", stage, name))) {                                         \
            st = GELOS_ERR_NOMEM;                                                                  \
            goto done;                                                                             \
        }                                                                                          \
        if ((st = (call)) != GELOS_OK)                                                             \
            goto done;                                                                             \
    } while (0)
    OUT("voice.gelos", gelos_voice_write_path(p, o->v, d));
    OUT("trees.inf", gelos_write_atomic(p, write_trees, o, d));
    OUT("contexts.txt", gelos_write_atomic(p, write_contexts, o, d));
    OUT("log.txt", gelos_write_atomic(p, write_log_txt, o, d));
    OUT("log.json", write_log_json(p, o, d));
#undef OUT
    /* put it in place: the old folder aside, the new one in, the old one gone */
    if (file_exists(final)) {
        if (!mkdtemp(old) || rmdir(old) != 0 || rename(final, old) != 0) {
            st = gelos_diag_set(d, GELOS_ERR_IO, final, 0, 0, -1,
                                "cannot replace the old models: %s", strerror(errno));
            goto done;
        }
    } else {
        old[0] = '\0';
    }
    if (rename(stage, final) != 0) {
        st = gelos_diag_set(d, GELOS_ERR_IO, final, 0, 0, -1, "cannot put the models in place: %s",
                            strerror(errno));
        if (old[0])
            rename(old, final);
        goto done;
    }
    staged = 0;
    if (old[0])
        remove_models_dir(old);
    if (htsvoice) {
        gelos_free(p);
        if (!(p = gelos_asprintf("%s/models/%s.htsvoice", corpus, o->stream))) {
            st = GELOS_ERR_NOMEM;
            goto done;
        }
        if ((st = gelos_htsvoice_write_path(p, o->v, 1, d)) != GELOS_OK)
            goto done;
    }
    snprintf(out_dir, out_n, "%s", final);
    st = GELOS_OK;
done:
    if (staged)
        remove_models_dir(stage);
    gelos_free(models);
    gelos_free(final);
    gelos_free(stage);
    gelos_free(old);
    gelos_free(p);
    return st;
}

/* Every class of lists/mono.list has training frames: a model of a class
 * that no training take shows could not be estimated. */
static gelos_status check_classes(const char *root, const gelos_train_data *D, gelos_diag *d)
{
    char *p = gelos_asprintf("%s/lists/mono.list", root), **cls = NULL;
    size_t n = 0;
    gelos_status st;
    if (!p)
        return GELOS_ERR_NOMEM;
    if (!file_exists(p)) {
        gelos_free(p);
        return GELOS_OK;
    }
    st = gelos_hts_list_read_path(p, &cls, &n, d);
    for (size_t c = 0; st == GELOS_OK && c < n; c++) {
        int seen = 0;
        for (size_t i = 0; i < D->n_takes && !seen; i++)
            for (size_t k = 0; k < D->takes[i].n_seg && !seen; k++)
                seen = strcmp(D->takes[i].seg[k].mono, cls[c]) == 0;
        if (!seen)
            st = gelos_diag_set(d, GELOS_ERR_INVALID, p, (unsigned long)(c + 1), 1, -1,
                                "class %s has no training frames: none of the %zu training "
                                "takes of scp/train.scp has a label of it",
                                cls[c], D->n_takes);
    }
    gelos_list_free(cls, n);
    gelos_free(p);
    return st;
}

/* ---- the stage -------------------------------------------------------------------- */

/* ---- records files: the stats of a shard, the passes kept ----------------------------
 *
 *   gelos-train-records 1 <stream> pass <k> <name> <iter> takes <n_takes>\n
 *   then per take:  take <index> <name> <count>\n  and <count> little-endian doubles
 *
 * Doubles in binary, so records read back exactly. */

static void put_le64(unsigned char *b, double x)
{
    uint64_t u;
    memcpy(&u, &x, 8);
    for (int i = 0; i < 8; i++)
        b[i] = (unsigned char)(u >> (8 * i));
}

static double get_le64(const unsigned char *b)
{
    uint64_t u = 0;
    double x;
    for (int i = 0; i < 8; i++)
        u |= (uint64_t)b[i] << (8 * i);
    memcpy(&x, &u, 8);
    return x;
}

typedef struct rec_file {
    gelos_trainer *t;
    const gelos_train_data *data;
    const char *stream;
    size_t pass;
    const uint8_t *which; /* takes to write (NULL: all) */
} rec_file;

static gelos_status write_records(FILE *f, const void *ctx, gelos_diag *d)
{
    const rec_file *r = ctx;
    unsigned it;
    const char *name = gelos_trainer_pass(r->t, &it);
    unsigned char b[8];
    (void)d;
    fprintf(f, "gelos-train-records 1 %s pass %zu %s %u takes %zu\n", r->stream, r->pass, name, it,
            r->data->n_takes);
    for (size_t i = 0; i < r->data->n_takes; i++) {
        size_t n;
        const double *x;
        if (r->which && !r->which[i])
            continue;
        x = gelos_trainer_records(r->t, i, &n);
        fprintf(f, "take %zu %s %zu\n", i, r->data->takes[i].name, n);
        for (size_t k = 0; k < n; k++) {
            put_le64(b, x[k]);
            fwrite(b, 1, 8, f);
        }
    }
    return ferror(f) ? GELOS_ERR_IO : GELOS_OK;
}

/* One header or take line at *at of buf[n] (up to '\n'). */
static int next_line(const unsigned char *buf, size_t n, size_t *at, gelos_span *line)
{
    size_t i = *at;
    while (i < n && buf[i] != '\n')
        i++;
    if (i >= n)
        return 0;
    *line = gelos_span_make((const char *)buf + *at, i - *at);
    *at = i + 1;
    return 1;
}

/* Read a records file for the trainer's current pass `pass`: every take
 * block into the trainer (seen[] marks them; a take twice is an error). */
static gelos_status read_records(const char *path, gelos_trainer *t, const gelos_train_data *D,
                                 const char *stream, size_t pass, uint8_t *seen, size_t *n_read,
                                 gelos_diag *d)
{
    gelos_src *src = NULL;
    unsigned char *buf = NULL;
    size_t n, at = 0, count = 0;
    gelos_status st = gelos_src_open_path(&src, path, d);
    gelos_span line, w;
    gelos_cursor c;
    char want[160];
    unsigned it;
    const char *name = gelos_trainer_pass(t, &it);

    if (st != GELOS_OK)
        return st;
    n = (size_t)gelos_src_size(src);
    buf = gelos_malloc(n + 1);
    if (!buf) {
        gelos_src_close(src);
        return GELOS_ERR_NOMEM;
    }
    if (gelos_src_read(src, buf, n) != n) {
        st = gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "cannot read the file");
        goto done;
    }
    snprintf(want, sizeof want, "gelos-train-records 1 %s pass %zu %s %u takes %zu", stream, pass,
             name, it, D->n_takes);
    if (!next_line(buf, n, &at, &line) || !gelos_span_eq(line, want)) {
        char shown[200];
        st = gelos_diag_set(d, GELOS_ERR_FORMAT, path, 1, 1, 0,
                            "expected \"%s\" (the records of this corpus's next pass), found "
                            "\"%s\"",
                            want, gelos_span_show(line, shown, sizeof shown));
        goto done;
    }
    while (at < n) {
        size_t line_at = at, idx = 0, cnt = 0, want_n;
        double *x;
        if (!next_line(buf, n, &at, &line)) {
            st = gelos_diag_set(d, GELOS_ERR_TRUNCATED, path, 0, 0, (long long)line_at,
                                "expected a line 'take <index> <name> <count>'");
            goto done;
        }
        gelos_cursor_init(&c, line.p, line.n);
        if (gelos_cursor_lit(&c, "take ") || gelos_cursor_word(&c, &w, 32) ||
            gelos_span_to_size(w, &idx, SIZE_MAX) || gelos_cursor_char(&c, ' ')) {
            st = gelos_diag_set(d, GELOS_ERR_FORMAT, path, 0, 0, (long long)line_at,
                                "expected a line 'take <index> <name> <count>'");
            goto done;
        }
        if (idx >= D->n_takes) {
            st = gelos_diag_set(d, GELOS_ERR_RANGE, path, 0, 0, (long long)line_at,
                                "take %zu: the corpus has %zu training takes", idx, D->n_takes);
            goto done;
        }
        if (gelos_cursor_word(&c, &w, 4096) || !gelos_span_eq(w, D->takes[idx].name) ||
            gelos_cursor_char(&c, ' ') || gelos_cursor_word(&c, &w, 32) ||
            gelos_span_to_size(w, &cnt, SIZE_MAX)) {
            st = gelos_diag_set(d, GELOS_ERR_FORMAT, path, 0, 0, (long long)line_at,
                                "expected 'take %zu %s <count>'", idx, D->takes[idx].name);
            goto done;
        }
        x = gelos_trainer_records(t, idx, &want_n);
        if (cnt != want_n || n - at < cnt * 8) {
            st = gelos_diag_set(d, cnt != want_n ? GELOS_ERR_FORMAT : GELOS_ERR_TRUNCATED, path, 0,
                                0, (long long)line_at, "take %s: expected %zu records, found %zu%s",
                                D->takes[idx].name, want_n, cnt,
                                cnt == want_n ? " announced but cut short" : "");
            goto done;
        }
        if (seen[idx]) {
            st = gelos_diag_set(d, GELOS_ERR_INVALID, path, 0, 0, (long long)line_at,
                                "take %s: its records were already given by another file",
                                D->takes[idx].name);
            goto done;
        }
        seen[idx] = 1;
        for (size_t k = 0; k < cnt; k++)
            x[k] = get_le64(buf + at + 8 * k);
        at += cnt * 8;
        count++;
    }
    *n_read += count;
done:
    gelos_free(buf);
    gelos_src_close(src);
    return st;
}

/* mine[j] = 1 for each take j of D named in the shard list scp; a name
 * that is no training take of the corpus is an error. */
static gelos_status shard_takes(const char *scp, const gelos_train_data *D, uint8_t *mine,
                                gelos_diag *d)
{
    char **names = NULL;
    size_t nn = 0;
    gelos_status st;
    if ((st = read_scp(scp, &names, &nn, d)) != GELOS_OK)
        return st;
    for (size_t i = 0; i < nn && st == GELOS_OK; i++) {
        size_t j = 0;
        while (j < D->n_takes && strcmp(D->takes[j].name, names[i]) != 0)
            j++;
        if (j == D->n_takes)
            st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, scp, (unsigned long)(i + 1), 1, -1,
                                "take %s is not a training take of the corpus", names[i]);
        else
            mine[j] = 1;
    }
    gelos_list_free(names, nn);
    return st;
}

/* The passes kept in dir (pass-0001.rec on) read and merged into t in
 * order; *k is then the first pass with no file and *p (the caller frees
 * it) its path. A file beyond the recipe's last pass is an error. */
static gelos_status replay_passes(const char *dir, gelos_trainer *t, const gelos_train_data *D,
                                  const char *stream, uint8_t *seen, size_t *k, char **p,
                                  gelos_diag *d)
{
    gelos_status st;
    for (*k = 1;; (*k)++) {
        size_t got = 0;
        gelos_free(*p);
        if (!(*p = gelos_asprintf("%s/pass-%04zu.rec", dir, *k)))
            return GELOS_ERR_NOMEM;
        if (!file_exists(*p))
            return GELOS_OK;
        if (gelos_trainer_done(t))
            return gelos_diag_set(d, GELOS_ERR_INVALID, *p, 0, 0, -1,
                                  "a pass after the last one of the recipe");
        memset(seen, 0, D->n_takes);
        if ((st = read_records(*p, t, D, stream, *k, seen, &got, d)) != GELOS_OK ||
            (st = gelos_trainer_update(t, d)) != GELOS_OK)
            return st;
    }
}

/* Pass rf->pass merged from the stats files of run: every take's records
 * read (each exactly once), written to path p in dir, and the trainer
 * updated; with the last pass, the voice v and s->done. */
static gelos_status merge_pass(const char *dir, const char *p, rec_file *rf,
                               const gelos_train_corpus_run *run, uint8_t *seen, gelos_voice *v,
                               gelos_train_corpus_summary *s, gelos_diag *d)
{
    gelos_trainer *t = rf->t;
    const gelos_train_data *D = rf->data;
    gelos_status st;
    memset(seen, 0, D->n_takes);
    for (size_t i = 0; i < D->n_takes; i++) {
        size_t n;
        double *x = gelos_trainer_records(t, i, &n);
        memset(x, 0, n * sizeof *x);
    }
    for (size_t i = 0; i < run->n_merge; i++)
        if ((st = read_records(run->merge[i], t, D, rf->stream, rf->pass, seen, &s->n_stats_takes,
                               d)) != GELOS_OK)
            return st;
    for (size_t i = 0; i < D->n_takes; i++)
        if (!seen[i])
            return gelos_diag_set(d, GELOS_ERR_INVALID, run->merge[0], 0, 0, -1,
                                  "no records of take %s in the %zu files merged", D->takes[i].name,
                                  run->n_merge);
    rf->which = NULL;
    if ((st = gelos_mkdirs(dir, d)) != GELOS_OK ||
        (st = gelos_write_atomic(p, write_records, rf, d)) != GELOS_OK)
        return st;
    if ((st = gelos_trainer_update(t, d)) != GELOS_OK) {
        unlink(p);
        return st;
    }
    snprintf(s->next, sizeof s->next, "%s", gelos_trainer_pass(t, &s->next_iter));
    if (gelos_trainer_done(t)) {
        if ((st = gelos_trainer_result(t, v, &s->log, d)) != GELOS_OK)
            return st;
        s->done = 1;
    }
    return GELOS_OK;
}

/* Replay the kept passes, then accumulate a shard or merge a pass. */
static gelos_status run_sharded(const char *corpus, const char *stream, gelos_train_opts *opts,
                                const gelos_train_data *D, const gelos_train_corpus_run *run,
                                gelos_voice *v, gelos_train_corpus_summary *s, gelos_diag *d)
{
    char *dir = gelos_asprintf("%s/models/.%s.passes", corpus, stream), *p = NULL;
    uint8_t *mine = gelos_calloc(D->n_takes + 1, 1), *seen = gelos_calloc(D->n_takes + 1, 1);
    gelos_trainer *t = NULL;
    gelos_status st = GELOS_ERR_NOMEM;
    size_t k;
    rec_file rf;

    if (!dir || !mine || !seen)
        goto done;
    if (run->accumulate) {
        if ((st = shard_takes(run->accumulate, D, mine, d)) != GELOS_OK)
            goto done;
        opts->mine = mine;
    }
    if ((st = gelos_trainer_new(&t, D, opts, d)) != GELOS_OK ||
        (st = replay_passes(dir, t, D, stream, seen, &k, &p, d)) != GELOS_OK)
        goto done;
    s->pass = k;
    if (gelos_trainer_done(t)) {
        st = gelos_diag_set(d, GELOS_ERR_INVALID, dir, 0, 0, -1,
                            "every pass is merged already; remove the folder to start again");
        goto done;
    }
    rf.t = t;
    rf.data = D;
    rf.stream = stream;
    rf.pass = k;
    if (!run->accumulate) {
        st = merge_pass(dir, p, &rf, run, seen, v, s, d);
        goto done;
    }
    if ((st = gelos_trainer_accumulate(t, d)) != GELOS_OK)
        goto done;
    rf.which = mine;
    if ((st = gelos_write_atomic(run->stats, write_records, &rf, d)) != GELOS_OK)
        goto done;
    for (size_t i = 0; i < D->n_takes; i++)
        s->n_stats_takes += mine[i];
    snprintf(s->next, sizeof s->next, "%s", gelos_trainer_pass(t, &s->next_iter));
done:
    opts->mine = NULL;
    gelos_trainer_free(t);
    gelos_free(dir);
    gelos_free(p);
    gelos_free(mine);
    gelos_free(seen);
    return st;
}

static void remove_passes(const char *corpus, const char *stream)
{
    char *dir = gelos_asprintf("%s/models/.%s.passes", corpus, stream);
    for (size_t k = 1; dir; k++) {
        char *p = gelos_asprintf("%s/pass-%04zu.rec", dir, k);
        int gone = !p || unlink(p) != 0;
        gelos_free(p);
        if (gone)
            break;
    }
    if (dir)
        rmdir(dir);
    gelos_free(dir);
}

/* The record of what training read (io/gelos_provenance.h), begun before
 * the models are written: per take of scp/train.scp and scp/test.scp its
 * features and labels, and the lists and questions. */
static gelos_status prov_begin(const char *corpus, const char *stream, const char *root,
                               const gelos_train_opts *o, gelos_prov **p, gelos_diag *d)
{
    static const char *const lists[] = {"scp/train.scp", "scp/test.scp",
                                        "questions/questions_qst001.hed", "lists/full_all.list",
                                        "lists/mono.list"};
    char *stage = gelos_asprintf("train-%s", stream), *path = NULL;
    char *text = gelos_asprintf("n_states=%zu mdl_factor=%.17g n_reest=%zu init_iter=%zu "
                                "rest_iter=%zu var_floor=%.17g min_occ=%.17g min_dur_occ=%.17g "
                                "second_pass=%d",
                                o->n_states, o->mdl_factor, o->n_reest, o->init_iter, o->rest_iter,
                                o->var_floor, o->min_occ, o->min_dur_occ, o->second_pass);
    gelos_status st = stage && text
                          ? gelos_prov_begin(corpus, stage, text, p, d)
                          : gelos_diag_set(d, GELOS_ERR_NOMEM, corpus, 0, 0, -1, "out of memory");
    for (size_t k = 0; k < 2 && !st; k++) {
        char **names = NULL;
        size_t n = 0;
        gelos_free(path);
        if (!(path = gelos_asprintf("%s/%s", root, lists[k]))) {
            st = gelos_diag_set(d, GELOS_ERR_NOMEM, corpus, 0, 0, -1, "out of memory");
            break;
        }
        if (!file_exists(path))
            continue;
        if ((st = read_scp(path, &names, &n, d)) != GELOS_OK)
            break;
        for (size_t i = 0; i < n && !st; i++)
            if (!(st = gelos_prov_addf(*p, names[i], d, "hts/%s/cmp/%s.cmp", stream, names[i])))
                st =
                    gelos_prov_addf(*p, names[i], d, "hts/%s/labels/full/%s.lab", stream, names[i]);
        gelos_list_free(names, n);
    }
    for (size_t k = 0; k < sizeof lists / sizeof lists[0] && !st; k++) {
        gelos_free(path);
        if (!(path = gelos_asprintf("%s/%s", root, lists[k]))) {
            st = gelos_diag_set(d, GELOS_ERR_NOMEM, corpus, 0, 0, -1, "out of memory");
            break;
        }
        if (file_exists(path))
            st = gelos_prov_addf(*p, NULL, d, "hts/%s/%s", stream, lists[k]);
    }
    if (st) {
        gelos_prov_free(*p);
        *p = NULL;
    }
    gelos_free(stage);
    gelos_free(text);
    gelos_free(path);
    return st;
}

/* root/scp/train.scp without the takes of the corpus manifest's test
 * split (which are never trained on) in *train, *n_train; none left is an
 * error. */
static gelos_status train_list(const char *corpus, const char *root, char ***train, size_t *n_train,
                               gelos_diag *d)
{
    char *p = gelos_asprintf("%s/scp/train.scp", root);
    gelos_split split;
    gelos_status st;
    if (!p)
        return GELOS_ERR_NOMEM;
    memset(&split, 0, sizeof split);
    if ((st = read_scp(p, train, n_train, d)) != GELOS_OK)
        goto done;
    if (gelos_manifest_get_split(corpus, &split, NULL) == GELOS_OK) {
        char **t = *train;
        size_t k = 0;
        for (size_t i = 0; i < *n_train; i++) {
            int is_test = 0;
            for (size_t j = 0; j < split.n_test && !is_test; j++)
                is_test = strcmp(t[i], split.test[j]) == 0;
            if (is_test)
                gelos_free(t[i]);
            else
                t[k++] = t[i];
        }
        if (k != *n_train)
            gelos_diag_warn(d, "%zu takes of scp/train.scp are in the test split and were left out",
                            *n_train - k);
        *n_train = k;
    }
    if (*n_train == 0)
        st = gelos_diag_set(d, GELOS_ERR_INVALID, p, 0, 0, -1,
                            "no takes to train on (the list is empty or all of it is test data)");
done:
    gelos_split_free(&split);
    gelos_free(p);
    return st;
}

/* The training takes (train[n_train], taken over) loaded into tr with
 * the stream's windows, the question set qs and the frame rate; the
 * classes checked against lists/mono.list. */
static gelos_status load_training(const char *root, const char *stream, char **train,
                                  size_t n_train, size_t dim, size_t n_states, gelos_hts_qset *qs,
                                  loaded *tr, gelos_diag *d)
{
    char *p = gelos_asprintf("%s/questions/questions_qst001.hed", root);
    gelos_status st;
    if (!p) {
        gelos_list_free(train, n_train);
        return GELOS_ERR_NOMEM;
    }
    if ((st = gelos_hts_qset_read_path(p, qs, d)) != GELOS_OK)
        goto fail;
    tr->data.stream = stream;
    if ((st = read_windows(root, &tr->data, d)) != GELOS_OK)
        goto fail;
    gelos_free(p);
    if ((st = load_takes(root, train, n_train, dim, n_states, tr, d)) != GELOS_OK)
        return st;
    tr->data.dim = dim;
    tr->data.qs = qs;
    tr->data.rate = 1e7 / (double)tr->cmp[0].samp_period;
    return check_classes(root, &tr->data, d);
fail:
    gelos_list_free(train, n_train);
    gelos_free(p);
    return st;
}

/* The held-out takes of root/scp/test.scp, when it exists, loaded into ho
 * (sharing tr's windows and questions) and set as opts->heldout; their
 * number in *n_test. */
static gelos_status load_heldout(const char *root, const loaded *tr, size_t dim,
                                 gelos_train_opts *opts, loaded *ho, size_t *n_test, gelos_diag *d)
{
    char *p = gelos_asprintf("%s/scp/test.scp", root);
    char **test = NULL;
    gelos_status st = GELOS_OK;
    if (!p)
        return GELOS_ERR_NOMEM;
    if (!file_exists(p))
        goto done;
    if ((st = read_scp(p, &test, n_test, d)) != GELOS_OK)
        goto done;
    ho->data = tr->data;
    if ((st = load_takes(root, test, *n_test, dim, opts->n_states, ho, d)) != GELOS_OK)
        goto done;
    ho->data.n_takes = *n_test;
    ho->data.takes = ho->takes;
    if (*n_test)
        opts->heldout = &ho->data;
done:
    gelos_free(p);
    return st;
}

/* The voice v trained on tr: in one run, or (run->accumulate, run->n_merge)
 * one shard's statistics or one merged pass; s->done when v is whole. */
static gelos_status train_stage(const char *corpus, const char *stream, gelos_train_opts *opts,
                                const loaded *tr, const gelos_train_corpus_run *run, gelos_voice *v,
                                gelos_train_corpus_summary *s, gelos_diag *d)
{
    gelos_status st;
    if (run->accumulate || run->n_merge) {
        if ((run->accumulate && (!run->stats || run->n_merge)) || (!run->accumulate && run->stats))
            return gelos_diag_set(d, GELOS_ERR_INVALID, corpus, 0, 0, -1,
                                  "accumulate takes a shard and a stats file to write; merge "
                                  "takes stats files");
        return run_sharded(corpus, stream, opts, &tr->data, run, v, s, d);
    }
    if ((st = gelos_train(&tr->data, opts, v, &s->log, d)) != GELOS_OK)
        return st;
    s->done = 1;
    return GELOS_OK;
}

/* The models of v written (write_outputs) under the stage's record of
 * what it read, the contexts of lists/full_all.list with them (*all,
 * *n_all; the caller frees them); a merge's pass folder removed after. */
static gelos_status write_stage(const char *corpus, const char *stream, const char *root,
                                const gelos_train_opts *opts, const gelos_train_corpus_run *run,
                                const gelos_voice *v, gelos_train_corpus_summary *s, char ***all,
                                size_t *n_all, gelos_diag *d)
{
    char *p = gelos_asprintf("%s/lists/full_all.list", root);
    gelos_prov *prov = NULL;
    gelos_status st;
    outputs out;
    if (!p)
        return GELOS_ERR_NOMEM;
    st = file_exists(p) ? gelos_hts_list_read_path(p, all, n_all, d) : GELOS_OK;
    gelos_free(p);
    if (st != GELOS_OK)
        return st;
    out.v = v;
    out.log = &s->log;
    out.stream = stream;
    out.all = *all;
    out.n_all = *n_all;
    if ((st = prov_begin(corpus, stream, root, opts, &prov, d)) != GELOS_OK ||
        (st = write_outputs(corpus, &out, run->htsvoice, s->out_dir, sizeof s->out_dir, d)) !=
            GELOS_OK) {
        gelos_prov_free(prov);
        return st;
    }
    if ((st = gelos_prov_commit(prov, d)) != GELOS_OK)
        return st;
    if (run->n_merge)
        remove_passes(corpus, stream);
    return GELOS_OK;
}

/* The stages: the corpus's HTS folder checked, the training and held-out
 * takes loaded, the voice trained, the models written. */
gelos_status gelos_train_corpus(const char *corpus, const char *stream, const gelos_train_opts *o,
                                const gelos_train_corpus_run *run, gelos_train_corpus_summary *s,
                                gelos_diag *d)
{
    static const gelos_train_corpus_run plain = {1, 0, NULL, NULL, NULL, 0};
    char *root = gelos_asprintf("%s/hts/%s", corpus, stream);
    char **train = NULL, **all = NULL;
    size_t n_train = 0, n_test = 0, n_all = 0, states = 5, dim = 0;
    loaded tr, ho;
    gelos_hts_qset qs;
    gelos_train_opts opts;
    gelos_voice v;
    gelos_status st = GELOS_ERR_NOMEM;
    struct timespec t0, t1;

    clock_gettime(CLOCK_MONOTONIC, &t0);
    memset(s, 0, sizeof *s);
    memset(&tr, 0, sizeof tr);
    memset(&ho, 0, sizeof ho);
    gelos_hts_qset_init(&qs);
    gelos_voice_init(&v);
    snprintf(s->stream, sizeof s->stream, "%s", stream);
    if (!root)
        goto done;
    if (!file_exists(root)) {
        st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, root, 0, 0, -1,
                            "no HTS corpus for the %s stream here: run 'gelos annotate %s' first",
                            stream, corpus);
        goto done;
    }
    if ((st = gelos_prov_check(corpus, "train", d)) != GELOS_OK ||
        (st = read_hts_manifest(root, &states, &dim, d)) != GELOS_OK)
        goto done;
    if (o)
        opts = *o;
    else
        gelos_train_opts_default(&opts);
    if (opts.n_states == 0)
        opts.n_states = states;
    if ((st = train_list(corpus, root, &train, &n_train, d)) != GELOS_OK)
        goto done;
    st = load_training(root, stream, train, n_train, dim, opts.n_states, &qs, &tr, d);
    train = NULL;
    if (st != GELOS_OK || (st = load_heldout(root, &tr, dim, &opts, &ho, &n_test, d)) != GELOS_OK)
        goto done;
    if (!run)
        run = &plain;
    if ((st = train_stage(corpus, stream, &opts, &tr, run, &v, s, d)) != GELOS_OK || !s->done)
        goto done;
    if (!run->no_write &&
        (st = write_stage(corpus, stream, root, &opts, run, &v, s, &all, &n_all, d)) != GELOS_OK)
        goto done;
    s->n_states = v.n_states;
    s->dim = dim;
    s->n_train = n_train;
    s->n_heldout = n_test;
    s->n_all_contexts = n_all;
    for (size_t k = 0; k < v.n_states && k < 32; k++)
        s->leaves[k] = v.streams[0].trees[k].n_pdfs;
    s->leaves[v.n_states < 32 ? v.n_states : 32] = v.dur_tree.n_pdfs;
    clock_gettime(CLOCK_MONOTONIC, &t1);
    s->seconds = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
done:
    if (st != GELOS_OK)
        gelos_train_log_free(&s->log);
    gelos_voice_free(&v);
    loaded_free(&tr);
    loaded_free(&ho);
    gelos_hts_qset_free(&qs);
    gelos_list_free(train, n_train);
    gelos_list_free(all, n_all);
    gelos_free(root);
    return st;
}
