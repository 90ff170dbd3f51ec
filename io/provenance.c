/* Provenance: the record of what each stage read, and the check a later
 * stage makes of it (format and rules in gelos_provenance.h). */
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "gelos_c3d.h"
#include "gelos_json.h"
#include "gelos_provenance.h"

/* The stages in pipeline order: where each keeps its record, what to run
 * again, and which earlier stages its outputs depend on (a bit per row). */
typedef struct stage_def {
    const char *name;
    const char *record; /* relative to the corpus */
    const char *rerun;  /* the command that makes it again */
    unsigned below;     /* bits of the rows it reads, directly or not */
} stage_def;

enum {
    S_INGEST,
    S_CLEAN,
    S_SEGMENT,
    S_ANNOTATE,
    S_BLINKS,
    S_TRAIN_FACE,
    S_TRAIN_HEAD,
    S_TRAIN_M2,
    S_TRAIN,
    S_EVAL
};
#define B(s) (1u << (s))
#define BELOW_TRAIN (B(S_INGEST) | B(S_CLEAN) | B(S_SEGMENT) | B(S_ANNOTATE))

static const stage_def stages[] = {
    {"ingest", "manifest.json", "gelos ingest", 0},
    {"clean", "clean/inputs.json", "gelos clean", B(S_INGEST)},
    {"segment", "segment/inputs.json", "gelos segment", B(S_INGEST) | B(S_CLEAN)},
    {"annotate", "hts/inputs.json", "gelos annotate", B(S_INGEST) | B(S_CLEAN) | B(S_SEGMENT)},
    {"blinks", "models/blinks.inputs.json", "gelos blinks", B(S_INGEST)},
    {"train-face", "models/face.inputs.json", "gelos train", BELOW_TRAIN},
    {"train-head", "models/head.inputs.json", "gelos train", BELOW_TRAIN},
    {"train-method2", "models/method2.inputs.json", "gelos train", BELOW_TRAIN},
    /* checks only: what training and evaluation read */
    {"train", NULL, NULL, BELOW_TRAIN},
    {"eval", NULL, NULL,
     BELOW_TRAIN | B(S_BLINKS) | B(S_TRAIN_FACE) | B(S_TRAIN_HEAD) | B(S_TRAIN_M2)},
};
#define N_STAGES (sizeof stages / sizeof stages[0])

static int stage_index(const char *name)
{
    size_t i;
    for (i = 0; name && i < N_STAGES; i++)
        if (strcmp(stages[i].name, name) == 0)
            return (int)i;
    return -1;
}

/* ---- building a record ---------------------------------------------------- */

typedef struct prov_file {
    char *take; /* NULL: read for the whole corpus */
    char *rel;  /* NULL: the take itself, nothing read */
    uint64_t hash;
} prov_file;

struct gelos_prov {
    char *corpus, *path, *options;
    int stage;
    prov_file *files;
    size_t n, cap;
};

void gelos_prov_free(gelos_prov *p)
{
    size_t i;
    if (!p)
        return;
    for (i = 0; i < p->n; i++) {
        gelos_free(p->files[i].take);
        gelos_free(p->files[i].rel);
    }
    gelos_free(p->files);
    gelos_free(p->corpus);
    gelos_free(p->path);
    gelos_free(p->options);
    gelos_free(p);
}

static void hex64(uint64_t h, char out[17])
{
    snprintf(out, 17, "%016llx", (unsigned long long)h);
}

/* The record; `complete` 0 writes only what the run is. */
static gelos_status write_record(const gelos_prov *p, int complete, gelos_diag *d)
{
    gelos_afile *af = NULL;
    gelos_json j;
    size_t i, k;
    char hex[17];
    gelos_status st = gelos_afile_open(&af, p->path, d);
    if (st)
        return st;
    gelos_json_init(&j, gelos_afile_stream(af), 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "stage", stages[p->stage].name);
    gelos_json_str(&j, "generator", "gelos " GELOS_VERSION_STRING);
    gelos_json_bool(&j, "complete", complete);
    gelos_json_str(&j, "options", p->options ? p->options : "");
    if (complete) {
        gelos_json_begin_array(&j, "takes");
        /* files are added take by take, but not necessarily in one run each */
        for (i = 0; i < p->n; i++) {
            const prov_file *f = &p->files[i];
            int seen = 0;
            if (!f->take)
                continue;
            for (k = 0; k < i && !seen; k++)
                seen = p->files[k].take && strcmp(p->files[k].take, f->take) == 0;
            if (seen)
                continue;
            gelos_json_begin_object(&j, NULL);
            gelos_json_str(&j, "name", f->take);
            gelos_json_begin_object(&j, "read");
            for (k = i; k < p->n; k++)
                if (p->files[k].take && p->files[k].rel && strcmp(p->files[k].take, f->take) == 0) {
                    hex64(p->files[k].hash, hex);
                    gelos_json_str(&j, p->files[k].rel, hex);
                }
            gelos_json_end_object(&j);
            gelos_json_end_object(&j);
        }
        gelos_json_end_array(&j);
        gelos_json_begin_object(&j, "corpus");
        for (i = 0; i < p->n; i++)
            if (!p->files[i].take && p->files[i].rel) {
                hex64(p->files[i].hash, hex);
                gelos_json_str(&j, p->files[i].rel, hex);
            }
        gelos_json_end_object(&j);
    }
    gelos_json_end_object(&j);
    return gelos_json_commit(&j, af, p->path, "the record of the stage's inputs", d);
}

gelos_status gelos_prov_begin(const char *corpus_dir, const char *stage, const char *options,
                              gelos_prov **out, gelos_diag *d)
{
    gelos_prov *p;
    gelos_status st;
    char *slash;
    int s = stage_index(stage);
    *out = NULL;
    if (!corpus_dir || s <= S_INGEST || !stages[s].record)
        return gelos_diag_set(d, GELOS_ERR_INVALID, corpus_dir ? corpus_dir : "", 0, 0, -1,
                              "no record is kept for a stage '%s'", stage ? stage : "");
    if (!(p = gelos_calloc(1, sizeof *p)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, corpus_dir, 0, 0, -1, "out of memory");
    p->stage = s;
    p->corpus = gelos_strdup(corpus_dir);
    p->path = gelos_asprintf("%s/%s", corpus_dir, stages[s].record);
    p->options = options ? gelos_strdup(options) : NULL;
    if (!p->corpus || !p->path || (options && !p->options)) {
        gelos_prov_free(p);
        return gelos_diag_set(d, GELOS_ERR_NOMEM, corpus_dir, 0, 0, -1, "out of memory");
    }
    slash = strrchr(p->path, '/');
    *slash = 0;
    st = gelos_mkdirs(p->path, d);
    *slash = '/';
    if (!st)
        st = write_record(p, 0, d);
    if (st) {
        gelos_prov_free(p);
        return st;
    }
    *out = p;
    return GELOS_OK;
}

static gelos_status add_file(gelos_prov *p, const char *take, const char *rel, gelos_diag *d)
{
    prov_file *f;
    uint64_t h = 0;
    gelos_status st;
    if (rel) {
        char *full = gelos_asprintf("%s/%s", p->corpus, rel);
        if (!full)
            return gelos_diag_set(d, GELOS_ERR_NOMEM, p->corpus, 0, 0, -1, "out of memory");
        st = gelos_file_fnv1a(full, &h, d);
        gelos_free(full);
        if (st)
            return st;
    }
    if (p->n == p->cap) {
        size_t nc = p->cap ? 2 * p->cap : 64;
        prov_file *nf = gelos_reallocarray(p->files, nc, sizeof *nf);
        if (!nf)
            return gelos_diag_set(d, GELOS_ERR_NOMEM, p->corpus, 0, 0, -1, "out of memory");
        p->files = nf;
        p->cap = nc;
    }
    f = &p->files[p->n];
    memset(f, 0, sizeof *f);
    f->hash = h;
    if ((take && !(f->take = gelos_strdup(take))) || (rel && !(f->rel = gelos_strdup(rel)))) {
        gelos_free(f->take);
        return gelos_diag_set(d, GELOS_ERR_NOMEM, p->corpus, 0, 0, -1, "out of memory");
    }
    p->n++;
    return GELOS_OK;
}

gelos_status gelos_prov_add(gelos_prov *p, const char *take, const char *rel, gelos_diag *d)
{
    if (!p || !rel)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "no record or no file");
    return add_file(p, take, rel, d);
}

gelos_status gelos_prov_addf(gelos_prov *p, const char *take, gelos_diag *d, const char *fmt, ...)
{
    va_list ap;
    char buf[4096];
    int n;
    va_start(ap, fmt);
    n = gelos_vsnprintf_c(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (n < 0 || (size_t)n >= sizeof buf)
        return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1, "a path of over %zu bytes",
                              sizeof buf - 1);
    return gelos_prov_add(p, take, buf, d);
}

gelos_status gelos_prov_add_take(gelos_prov *p, const char *take, gelos_diag *d)
{
    if (!p || !take)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "no record or no take");
    return add_file(p, take, NULL, d);
}

gelos_status gelos_prov_begin_takes(const char *corpus_dir, const char *stage, const char *options,
                                    const char *dir, char *const *names, size_t n, gelos_prov **out,
                                    gelos_diag *d)
{
    size_t i;
    gelos_status st = gelos_prov_begin(corpus_dir, stage, options, out, d);
    for (i = 0; i < n && !st; i++)
        st = gelos_prov_addf(*out, names[i], d, "%s/%s.c3d", dir, names[i]);
    if (st) {
        gelos_prov_free(*out);
        *out = NULL;
    }
    return st;
}

gelos_status gelos_prov_commit(gelos_prov *p, gelos_diag *d)
{
    gelos_status st;
    if (!p)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "no record");
    st = write_record(p, 1, d);
    gelos_prov_free(p);
    return st;
}

/* ---- the take set ---------------------------------------------------------- */

gelos_status gelos_prov_takes(const char *corpus_dir, char ***names, size_t *n, gelos_diag *d)
{
    char *dir = gelos_asprintf("%s/takes", corpus_dir);
    gelos_status st = dir ? gelos_list_names(dir, ".c3d", names, n) : GELOS_ERR_NOMEM;
    gelos_free(dir);
    if (st)
        return gelos_diag_set(d, st, corpus_dir, 0, 0, -1, "out of memory");
    return GELOS_OK;
}

static int has_name(char *const *names, size_t n, const char *s)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (strcmp(names[i], s) == 0)
            return 1;
    return 0;
}

gelos_status gelos_prov_prune(const char *dir, const char *suffix, const char *const *keep,
                              size_t n_keep, gelos_diag *d)
{
    char **names = NULL;
    size_t n = 0, i;
    gelos_status st = GELOS_OK;
    if (gelos_list_names(dir, suffix, &names, &n))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, dir, 0, 0, -1, "out of memory");
    for (i = 0; i < n && !st; i++) {
        char *p;
        if (has_name((char *const *)keep, n_keep, names[i]))
            continue;
        if (!(p = gelos_asprintf("%s/%s%s", dir, names[i], suffix)))
            st = gelos_diag_set(d, GELOS_ERR_NOMEM, dir, 0, 0, -1, "out of memory");
        else if (remove(p) != 0 && errno != ENOENT)
            st = gelos_diag_set(d, GELOS_ERR_IO, p, 0, 0, -1,
                                "cannot remove the output of a take the corpus no longer has: %s",
                                strerror(errno));
        gelos_free(p);
    }
    gelos_list_free(names, n);
    return st;
}

/* ---- checking ---------------------------------------------------------------- */

static gelos_status read_tree(const char *path, gelos_jvalue *root, int *found, gelos_diag *d)
{
    FILE *f = fopen(path, "rb");
    gelos_jvalue_init(root, GELOS_JSON_NULL);
    *found = f != NULL;
    if (!f)
        return errno == ENOENT ? GELOS_OK
                               : gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "cannot open: %s",
                                                strerror(errno));
    fclose(f);
    return gelos_jvalue_read_path(path, root, d);
}

static int parse_hex64(const char *s, uint64_t *h)
{
    size_t i;
    uint64_t v = 0;
    if (!s || strlen(s) != 16)
        return 0;
    for (i = 0; i < 16; i++) {
        char c = s[i];
        unsigned x = c >= '0' && c <= '9'   ? (unsigned)(c - '0')
                     : c >= 'a' && c <= 'f' ? (unsigned)(c - 'a' + 10)
                                            : 16;
        if (x > 15)
            return 0;
        v = v << 4 | x;
    }
    *h = v;
    return 1;
}

/* takes/ against the manifest ingest wrote. */
static gelos_status check_ingest(const char *corpus, char *const *takes, size_t n, gelos_diag *d)
{
    gelos_jvalue root;
    const gelos_jvalue *arr;
    char *mpath = gelos_asprintf("%s/manifest.json", corpus), *tpath = NULL;
    gelos_status st;
    size_t i, k;
    int found;
    if (!mpath)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, corpus, 0, 0, -1, "out of memory");
    if ((st = read_tree(mpath, &root, &found, d)) || !found)
        goto done;
    arr = gelos_jvalue_get(&root, "takes");
    if (!arr || arr->type != GELOS_JSON_ARRAY) {
        st = gelos_diag_set(d, GELOS_ERR_FORMAT, mpath, 1, 1, -1,
                            "expected a \"takes\" array in the manifest");
        goto done;
    }
    for (i = 0; i < n && !st; i++) {
        const gelos_jvalue *e = NULL, *v, *fr;
        uint64_t want, now;
        for (k = 0; k < arr->n && !e; k++) {
            v = gelos_jvalue_get(&arr->items[k], "name");
            if (v && v->type == GELOS_JSON_STRING && strcmp(v->text, takes[i]) == 0)
                e = &arr->items[k];
        }
        gelos_free(tpath);
        if (!(tpath = gelos_asprintf("%s/takes/%s.c3d", corpus, takes[i]))) {
            st = gelos_diag_set(d, GELOS_ERR_NOMEM, corpus, 0, 0, -1, "out of memory");
            break;
        }
        if (!e) {
            st = gelos_diag_set(d, GELOS_ERR_STALE, tpath, 0, 0, -1,
                                "take %s is not in %s (not written by the last 'gelos ingest'): "
                                "run 'gelos ingest' again",
                                takes[i], mpath);
            break;
        }
        v = gelos_jvalue_get(e, "fnv1a64");
        if (!v || v->type != GELOS_JSON_STRING)
            continue; /* ingested by a gelos that did not record it */
        if (!parse_hex64(v->text, &want)) {
            st = gelos_diag_set(d, GELOS_ERR_FORMAT, mpath, v->line, v->column, -1,
                                "expected 16 hex digits in \"fnv1a64\" of take %s", takes[i]);
            break;
        }
        if ((st = gelos_file_fnv1a(tpath, &now, d)))
            break;
        if (now == want)
            continue;
        fr = gelos_jvalue_get(e, "frames");
        {
            gelos_take t;
            gelos_diag td;
            char h1[17], h2[17];
            memset(&t, 0, sizeof t);
            gelos_diag_init(&td);
            hex64(want, h1);
            hex64(now, h2);
            if (gelos_c3d_load_take(tpath, &t, &td) != GELOS_OK)
                st = gelos_diag_set(d, GELOS_ERR_STALE, tpath, 0, 0, -1,
                                    "take %s changed after 'gelos ingest' wrote it and no longer "
                                    "reads (%s): run 'gelos ingest' again",
                                    takes[i], td.message);
            else if (fr && fr->type == GELOS_JSON_NUMBER && (double)t.n_frames != fr->num)
                st = gelos_diag_set(d, GELOS_ERR_STALE, tpath, 0, 0, -1,
                                    "take %s: %zu frames in the file, %.0f in the manifest (it "
                                    "changed after 'gelos ingest' wrote it): run 'gelos ingest' "
                                    "again",
                                    takes[i], t.n_frames, fr->num);
            else
                st = gelos_diag_set(d, GELOS_ERR_STALE, tpath, 0, 0, -1,
                                    "take %s changed after 'gelos ingest' wrote it (fnv1a64 %s in "
                                    "the manifest, %s now): run 'gelos ingest' again",
                                    takes[i], h1, h2);
            gelos_take_free(&t);
        }
    }
done:
    gelos_jvalue_free(&root);
    gelos_free(mpath);
    gelos_free(tpath);
    return st;
}

/* Every file of one "read" object still as it was. */
static gelos_status check_reads(const char *corpus, const stage_def *sd, const char *rpath,
                                const gelos_jvalue *obj, const char *take, gelos_diag *d)
{
    size_t k;
    gelos_status st = GELOS_OK;
    if (!obj)
        return GELOS_OK;
    if (obj->type != GELOS_JSON_OBJECT)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, rpath, obj->line, obj->column, -1,
                              "expected an object of files and their hashes");
    for (k = 0; k < obj->n && !st; k++) {
        const gelos_jvalue *v = &obj->items[k];
        uint64_t want, now;
        char *full;
        char h1[17], h2[17];
        if (v->type != GELOS_JSON_STRING || !parse_hex64(v->text, &want))
            return gelos_diag_set(d, GELOS_ERR_FORMAT, rpath, v->line, v->column, -1,
                                  "expected 16 hex digits for \"%s\"", obj->keys[k]);
        if (!(full = gelos_asprintf("%s/%s", corpus, obj->keys[k])))
            return gelos_diag_set(d, GELOS_ERR_NOMEM, corpus, 0, 0, -1, "out of memory");
        st = gelos_file_fnv1a(full, &now, d);
        hex64(want, h1);
        hex64(now, h2);
        if (st == GELOS_ERR_NOT_FOUND)
            st = gelos_diag_set(d, GELOS_ERR_STALE, full, 0, 0, -1,
                                "%s%s%sthe output of '%s' was made from %s, which is gone: run "
                                "'%s' again",
                                take ? "take " : "", take ? take : "", take ? ": " : "", sd->rerun,
                                obj->keys[k], sd->rerun);
        else if (!st && now != want)
            st = gelos_diag_set(d, GELOS_ERR_STALE, full, 0, 0, -1,
                                "%s%s%sthe output of '%s' is stale: %s changed after it was read "
                                "(fnv1a64 %s then, %s now): run '%s' again",
                                take ? "take " : "", take ? take : "", take ? ": " : "", sd->rerun,
                                obj->keys[k], h1, h2, sd->rerun);
        gelos_free(full);
    }
    return st;
}

/* One stage's record against the corpus as it is. */
static gelos_status check_record(const char *corpus, const stage_def *sd, char *const *takes,
                                 size_t n, gelos_diag *d)
{
    gelos_jvalue root;
    const gelos_jvalue *v, *arr;
    char *rpath = gelos_asprintf("%s/%s", corpus, sd->record);
    gelos_status st;
    size_t i, k;
    int found;
    if (!rpath)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, corpus, 0, 0, -1, "out of memory");
    if ((st = read_tree(rpath, &root, &found, d)) || !found)
        goto done;
    v = gelos_jvalue_get(&root, "complete");
    if (!v || v->type != GELOS_JSON_TRUE) {
        st = gelos_diag_set(d, GELOS_ERR_STALE, rpath, 0, 0, -1,
                            "the last '%s' did not finish, so its outputs are not all there: run "
                            "it again",
                            sd->rerun);
        goto done;
    }
    arr = gelos_jvalue_get(&root, "takes");
    if (!arr || arr->type != GELOS_JSON_ARRAY) {
        st = gelos_diag_set(d, GELOS_ERR_FORMAT, rpath, 1, 1, -1, "expected a \"takes\" array");
        goto done;
    }
    /* the take set: each take of takes/ once, nothing else */
    for (i = 0; i < n && !st; i++) {
        for (k = 0; k < arr->n; k++) {
            v = gelos_jvalue_get(&arr->items[k], "name");
            if (v && v->type == GELOS_JSON_STRING && strcmp(v->text, takes[i]) == 0)
                break;
        }
        if (k == arr->n)
            st = gelos_diag_set(d, GELOS_ERR_STALE, rpath, 0, 0, -1,
                                "take %s is not in the outputs of '%s' (ingested after it ran): "
                                "run '%s' again",
                                takes[i], sd->rerun, sd->rerun);
    }
    for (k = 0; k < arr->n && !st; k++) {
        v = gelos_jvalue_get(&arr->items[k], "name");
        if (!v || v->type != GELOS_JSON_STRING) {
            st = gelos_diag_set(d, GELOS_ERR_FORMAT, rpath, arr->items[k].line,
                                arr->items[k].column, -1, "expected a take's \"name\"");
            break;
        }
        if (!has_name(takes, n, v->text)) {
            st = gelos_diag_set(d, GELOS_ERR_STALE, rpath, 0, 0, -1,
                                "the outputs of '%s' were made with take %s, which is no longer "
                                "in takes/: run '%s' again",
                                sd->rerun, v->text, sd->rerun);
            break;
        }
        st = check_reads(corpus, sd, rpath, gelos_jvalue_get(&arr->items[k], "read"), v->text, d);
    }
    if (!st)
        st = check_reads(corpus, sd, rpath, gelos_jvalue_get(&root, "corpus"), NULL, d);
done:
    gelos_jvalue_free(&root);
    gelos_free(rpath);
    return st;
}

gelos_status gelos_prov_check(const char *corpus_dir, const char *stage, gelos_diag *d)
{
    char **takes = NULL;
    size_t n = 0, i;
    gelos_status st;
    int s = stage_index(stage);
    if (!corpus_dir || s < 0)
        return gelos_diag_set(d, GELOS_ERR_INVALID, corpus_dir ? corpus_dir : "", 0, 0, -1,
                              "no stage '%s'", stage ? stage : "");
    if ((st = gelos_prov_takes(corpus_dir, &takes, &n, d)))
        return st;
    for (i = 0; i < N_STAGES && !st; i++) {
        if (!(stages[s].below & B(i)))
            continue;
        st = i == S_INGEST ? check_ingest(corpus_dir, takes, n, d)
                           : check_record(corpus_dir, &stages[i], takes, n, d);
    }
    gelos_list_free(takes, n);
    return st;
}
