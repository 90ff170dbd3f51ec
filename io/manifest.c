/* The corpus manifest: members later stages add to CORPUS/manifest.json
 * (format in gelos_manifest.h). The file is read as a JSON tree, the
 * member replaced, and the tree written back through an atomic file, so
 * the rest of the manifest keeps its bytes and a failure leaves the old
 * file whole. */
#include <limits.h>
#include <string.h>

#include "gelos_json.h"
#include "gelos_manifest.h"
#include "gelos_text.h"

#define SPLIT_KEY "test_split"

void gelos_split_free(gelos_split *sp)
{
    size_t i;
    if (!sp)
        return;
    for (i = 0; i < sp->n_test; i++)
        gelos_free(sp->test[i]);
    for (i = 0; i < sp->n_train; i++)
        gelos_free(sp->train[i]);
    gelos_free(sp->test);
    gelos_free(sp->train);
    gelos_free(sp->stage);
    gelos_free(sp->drawn_from);
    memset(sp, 0, sizeof *sp);
}

static char *manifest_path(const char *corpus_dir)
{
    return gelos_asprintf("%s/manifest.json", corpus_dir);
}

/* The manifest as a tree; GELOS_ERR_NOT_FOUND when absent. */
static gelos_status read_manifest(const char *path, gelos_jvalue *root, gelos_diag *d)
{
    gelos_status st = gelos_jvalue_read_path(path, root, d);
    if (st)
        return st;
    if (root->type != GELOS_JSON_OBJECT) {
        gelos_jvalue_free(root);
        return gelos_diag_set(d, GELOS_ERR_FORMAT, path, 1, 1, -1,
                              "expected the manifest to be a JSON object");
    }
    return GELOS_OK;
}

/* An array of the names; released again on failure. */
static gelos_status name_array(gelos_jvalue *arr, char *const *names, size_t n)
{
    size_t i;
    gelos_status st = GELOS_OK;
    gelos_jvalue_init(arr, GELOS_JSON_ARRAY);
    for (i = 0; i < n && !st; i++) {
        gelos_jvalue s;
        st = gelos_jvalue_string(&s, names[i]);
        if (!st)
            st = gelos_jvalue_push(arr, &s);
    }
    if (st)
        gelos_jvalue_free(arr);
    return st;
}

/* sp as the member's object in `obj` (overwritten). */
static gelos_status split_tree(const gelos_split *sp, gelos_jvalue *obj)
{
    gelos_jvalue v;
    gelos_status st;
    gelos_jvalue_init(obj, GELOS_JSON_OBJECT);
    st = gelos_jvalue_string(&v, sp->stage ? sp->stage : "");
    if (!st)
        st = gelos_jvalue_set(obj, "stage", &v);
    if (!st) {
        /* the text, so seeds above 2^53 stay exact */
        gelos_jvalue_number(&v, (double)sp->seed);
        if (!(v.text = gelos_asprintf("%llu", (unsigned long long)sp->seed)))
            st = GELOS_ERR_NOMEM;
        else
            st = gelos_jvalue_set(obj, "seed", &v);
    }
    if (!st && !(st = gelos_jvalue_string(&v, sp->drawn_from ? sp->drawn_from : "")))
        st = gelos_jvalue_set(obj, "drawn_from", &v);
    if (!st && !(st = name_array(&v, sp->test, sp->n_test)))
        st = gelos_jvalue_set(obj, "test", &v);
    if (!st && !(st = name_array(&v, sp->train, sp->n_train)))
        st = gelos_jvalue_set(obj, "train", &v);
    if (st)
        gelos_jvalue_free(obj);
    return st;
}

gelos_status gelos_manifest_set_split(const char *corpus_dir, const gelos_split *sp, gelos_diag *d)
{
    gelos_jvalue root, member;
    gelos_afile *af = NULL;
    gelos_json j;
    gelos_status st;
    char *path = manifest_path(corpus_dir);
    if (!path)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    gelos_jvalue_init(&root, GELOS_JSON_NULL);
    if ((st = read_manifest(path, &root, d)))
        goto done;
    if ((st = split_tree(sp, &member)) || (st = gelos_jvalue_set(&root, SPLIT_KEY, &member))) {
        st = gelos_diag_set(d, st, path, 0, 0, -1, "out of memory");
        goto done;
    }
    if ((st = gelos_afile_check_writable(path, d)) || (st = gelos_afile_open(&af, path, d)))
        goto done;
    gelos_json_init(&j, gelos_afile_stream(af), 1);
    gelos_json_value(&j, NULL, &root);
    st = gelos_json_commit(&j, af, path, "the manifest", d);
done:
    gelos_jvalue_free(&root);
    gelos_free(path);
    return st;
}

/* The strings of an array member into names[n]. */
static gelos_status get_names(const gelos_jvalue *obj, const char *key, const char *path,
                              char ***names, size_t *n, gelos_diag *d)
{
    const gelos_jvalue *a = gelos_jvalue_get(obj, key);
    size_t i;
    *names = NULL;
    *n = 0;
    if (!a || a->type != GELOS_JSON_ARRAY)
        return gelos_diag_set(
            d, GELOS_ERR_FORMAT, path, a ? a->line : obj->line, a ? a->column : obj->column, -1,
            "expected \"%s\" in \"" SPLIT_KEY "\" to be an array of take names", key);
    if (a->n && !(*names = gelos_calloc(a->n, sizeof **names)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
    for (i = 0; i < a->n; i++) {
        const gelos_jvalue *s = &a->items[i];
        if (s->type != GELOS_JSON_STRING || s->len == 0 || strlen(s->text) != s->len)
            return gelos_diag_set(d, GELOS_ERR_FORMAT, path, s->line, s->column, -1,
                                  "expected a take name in \"%s\"", key);
        if (!((*names)[i] = gelos_strdup(s->text)))
            return gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
        (*n)++;
    }
    return GELOS_OK;
}

gelos_status gelos_manifest_get_split(const char *corpus_dir, gelos_split *sp, gelos_diag *d)
{
    gelos_jvalue root;
    const gelos_jvalue *m, *v;
    unsigned long seed;
    gelos_status st;
    char *path = manifest_path(corpus_dir);
    memset(sp, 0, sizeof *sp);
    if (!path)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    gelos_jvalue_init(&root, GELOS_JSON_NULL);
    if ((st = read_manifest(path, &root, d)))
        goto done;
    if (!(m = gelos_jvalue_get(&root, SPLIT_KEY))) {
        st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, path, 0, 0, -1,
                            "no \"" SPLIT_KEY "\" in the manifest (gelos segment records it)");
        goto done;
    }
    if (m->type != GELOS_JSON_OBJECT) {
        st = gelos_diag_set(d, GELOS_ERR_FORMAT, path, m->line, m->column, -1,
                            "expected \"" SPLIT_KEY "\" to be an object");
        goto done;
    }
    v = gelos_jvalue_get(m, "seed");
    if (!v || v->type != GELOS_JSON_NUMBER || !v->text ||
        gelos_span_to_ulong(gelos_span_cstr(v->text), &seed, ULONG_MAX)) {
        st = gelos_diag_set(d, GELOS_ERR_FORMAT, path, v ? v->line : m->line,
                            v ? v->column : m->column, -1,
                            "expected \"seed\" in \"" SPLIT_KEY "\" to be a whole number");
        goto done;
    }
    sp->seed = seed;
    if ((v = gelos_jvalue_get(m, "stage")) && v->type == GELOS_JSON_STRING &&
        !(sp->stage = gelos_strdup(v->text)))
        st = GELOS_ERR_NOMEM;
    if (!st && (v = gelos_jvalue_get(m, "drawn_from")) && v->type == GELOS_JSON_STRING &&
        !(sp->drawn_from = gelos_strdup(v->text)))
        st = GELOS_ERR_NOMEM;
    if (st) {
        st = gelos_diag_set(d, st, path, 0, 0, -1, "out of memory");
        goto done;
    }
    if ((st = get_names(m, "test", path, &sp->test, &sp->n_test, d)))
        goto done;
    st = get_names(m, "train", path, &sp->train, &sp->n_train, d);
done:
    if (st)
        gelos_split_free(sp);
    gelos_jvalue_free(&root);
    gelos_free(path);
    return st;
}
