/* What annotate records of its inputs (io/gelos_provenance.h) and how it
 * keeps its outputs to the takes the corpus has: hts/inputs.json names, per
 * take, the C3D its data came from, its face labels and its corrections;
 * for the corpus, the manifest (the test split) and segment's PCA models. */
#include <string.h>

#include "annotate_internal.h"

/* A path under the corpus as the record writes it, or NULL when outside. */
static const char *under(const char *corpus, const char *path)
{
    size_t n = strlen(corpus);
    return strncmp(path, corpus, n) == 0 && path[n] == '/' ? path + n + 1 : NULL;
}

static gelos_status add_if(gelos_prov *p, const char *corpus, const char *take, char *path,
                           gelos_diag *d)
{
    const char *rel = path ? under(corpus, path) : NULL;
    gelos_status st = GELOS_OK;
    if (!path)
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, corpus, 0, 0, -1, "out of memory");
    else if (rel && ann_exists(path))
        st = gelos_prov_add(p, take, rel, d);
    gelos_free(path);
    return st;
}

gelos_status ann_prov_begin(const ann_corpus *c, const char *face_dir, gelos_prov **p,
                            gelos_diag *d)
{
    const gelos_annotate_opts *o = c->o;
    size_t i;
    gelos_status st;
    char *text =
        gelos_asprintf("n_pcs=%zu n_test=%zu split_seed=%llu face_labels=%s osc.margin=%.17g", c->k,
                       o->n_test, (unsigned long long)o->split_seed,
                       o->face_labels_dir ? o->face_labels_dir : "segment", o->osc.margin);
    if (!text)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, c->dir, 0, 0, -1, "out of memory");
    st = gelos_prov_begin(c->dir, "annotate", text, p, d);
    gelos_free(text);
    for (i = 0; i < c->n_takes && !st; i++) {
        const ann_take *t = &c->takes[i];
        if (!(st = add_if(*p, c->dir, t->name, gelos_strdup(t->data_path), d)) &&
            !(st = add_if(*p, c->dir, t->name, gelos_asprintf("%s/%s.face.lab", face_dir, t->name),
                          d)) &&
            !(st = add_if(*p, c->dir, t->name,
                          gelos_asprintf("%s/corrections/%s.face.lab", c->dir, t->name), d)) &&
            !(st = add_if(*p, c->dir, t->name,
                          gelos_asprintf("%s/corrections/%s.head.lab", c->dir, t->name), d)))
            st = gelos_prov_add_take(*p, t->name, d);
    }
    if (!st)
        st = add_if(*p, c->dir, NULL, gelos_asprintf("%s/manifest.json", c->dir), d);
    if (!st)
        st = add_if(*p, c->dir, NULL, gelos_asprintf("%s/segment/pca_face.txt", c->dir), d);
    if (!st)
        st = add_if(*p, c->dir, NULL, gelos_asprintf("%s/segment/pca_head.txt", c->dir), d);
    if (st) {
        gelos_prov_free(*p);
        *p = NULL;
    }
    return st;
}

/* Names of the takes, for gelos_prov_prune. */
static const char **take_names(const ann_corpus *c)
{
    const char **v = gelos_mallocarray(c->n_takes + 1, sizeof *v);
    size_t i;
    for (i = 0; v && i < c->n_takes; i++)
        v[i] = c->takes[i].name;
    return v;
}

gelos_status ann_prune(const ann_corpus *c, const char *const *dirs, const char *const *suffixes,
                       size_t n, gelos_diag *d)
{
    const char **names = take_names(c);
    size_t i;
    gelos_status st =
        names ? GELOS_OK : gelos_diag_set(d, GELOS_ERR_NOMEM, c->dir, 0, 0, -1, "out of memory");
    for (i = 0; i < n && !st; i++) {
        char *dir = gelos_asprintf("%s/%s", c->dir, dirs[i]);
        st = dir ? gelos_prov_prune(dir, suffixes[i], names, c->n_takes, d)
                 : gelos_diag_set(d, GELOS_ERR_NOMEM, c->dir, 0, 0, -1, "out of memory");
        gelos_free(dir);
    }
    gelos_free(names);
    return st;
}

gelos_status ann_prov_commit(const ann_corpus *c, gelos_prov *p, gelos_diag *d)
{
    /* the HTS corpus holds the takes read and nothing else (its lists and
     * scp files are written from them) */
    static const char *const dirs[] = {
        "hts/face/labels/mono",    "hts/face/labels/full",    "hts/face/cmp",
        "hts/head/labels/mono",    "hts/head/labels/full",    "hts/head/cmp",
        "hts/method2/labels/mono", "hts/method2/labels/full", "hts/method2/cmp"};
    static const char *const sufs[] = {".lab", ".lab", ".cmp", ".lab", ".lab",
                                       ".cmp", ".lab", ".lab", ".cmp"};
    gelos_status st = ann_prune(c, dirs, sufs, sizeof dirs / sizeof dirs[0], d);
    if (st) {
        gelos_prov_free(p);
        return st;
    }
    return gelos_prov_commit(p, d);
}
