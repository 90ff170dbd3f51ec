/* Donor frames: k nearest neighbours among a model's complete frames, in
 * the space of a set of markers. The only file of gelos that includes
 * FLANN.
 *
 * FLANN's C API logs through its own logger to standard output; every call
 * here passes log_level FLANN_LOG_NONE, so nothing is printed. The index is
 * FLANN_INDEX_KDTREE_SINGLE: exact search, and no random numbers (the
 * randomised kd-forest draws from the process-wide rand(), which would make
 * results depend on what other threads do). Indexes are cached per search
 * set; FLANN keeps a pointer to the dataset, so the cache owns it too.
 */
#include <flann/flann.h>
#include <string.h>

#include "clean_internal.h"

#define CACHE_MAX 64

typedef struct donor_index {
    const gelos_face_model *model;
    size_t n_search;
    size_t search[32];
    float *data; /* [n_pool][3 * n_search] */
    flann_index_t index;
    unsigned long last_use;
} donor_index;

struct cl_donor_cache {
    size_t n;
    donor_index e[CACHE_MAX];
    unsigned long clock;
};

static void params(struct FLANNParameters *p)
{
    *p = DEFAULT_FLANN_PARAMETERS;
    p->algorithm = FLANN_INDEX_KDTREE_SINGLE;
    p->leaf_max_size = 10;
    p->checks = FLANN_CHECKS_UNLIMITED;
    p->cores = 1;
    p->log_level = FLANN_LOG_NONE;
    p->random_seed = 1;
}

static void drop(donor_index *e)
{
    struct FLANNParameters p;
    params(&p);
    if (e->index)
        flann_free_index(e->index, &p);
    gelos_free(e->data);
    memset(e, 0, sizeof *e);
}

gelos_status cl_donor_cache_new(cl_donor_cache **out)
{
    *out = gelos_calloc(1, sizeof **out);
    return *out ? GELOS_OK : GELOS_ERR_NOMEM;
}

void cl_donor_cache_free(cl_donor_cache *c)
{
    size_t i;
    if (!c)
        return;
    for (i = 0; i < c->n; i++)
        drop(&c->e[i]);
    gelos_free(c);
}

static donor_index *lookup(cl_donor_cache *c, const gelos_face_model *m, const size_t *search,
                           size_t n_search, gelos_diag *d, gelos_status *st)
{
    size_t i, j, s, dims = 3 * n_search;
    donor_index *e;
    struct FLANNParameters p;
    float speedup = 0;
    *st = GELOS_OK;
    for (i = 0; i < c->n; i++) {
        e = &c->e[i];
        if (e->model == m && e->n_search == n_search &&
            memcmp(e->search, search, n_search * sizeof *search) == 0) {
            e->last_use = ++c->clock;
            return e;
        }
    }
    if (c->n < CACHE_MAX) {
        e = &c->e[c->n++];
    } else {
        e = &c->e[0];
        for (i = 1; i < c->n; i++)
            if (c->e[i].last_use < e->last_use)
                e = &c->e[i];
        drop(e);
    }
    e->model = m;
    e->n_search = n_search;
    memcpy(e->search, search, n_search * sizeof *search);
    e->data = gelos_mallocarray(m->n_pool, dims * sizeof *e->data);
    if (!e->data) {
        *st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory for donor frames");
        goto fail;
    }
    for (j = 0; j < m->n_pool; j++)
        for (s = 0; s < n_search; s++)
            memcpy(e->data + j * dims + s * 3, m->pool + j * m->dim + search[s] * 3,
                   3 * sizeof *e->data);
    params(&p);
    e->index = flann_build_index(e->data, (int)m->n_pool, (int)dims, &speedup, &p);
    if (!e->index) {
        *st = gelos_diag_set(d, GELOS_ERR_DEPENDENCY, "", 0, 0, -1,
                             "FLANN could not build a donor index");
        goto fail;
    }
    e->last_use = ++c->clock;
    return e;
fail:
    drop(e);
    /* keep the cache dense: move the last entry into the hole */
    if (e != &c->e[c->n - 1]) {
        *e = c->e[c->n - 1];
        memset(&c->e[c->n - 1], 0, sizeof c->e[0]);
    }
    c->n--;
    return NULL;
}

gelos_status cl_donor_knn(cl_donor_cache *c, const gelos_face_model *m, const size_t *search,
                          size_t n_search, const float *q, size_t n_q, size_t k, int *idx,
                          float *dist2, gelos_diag *d)
{
    donor_index *e;
    struct FLANNParameters p;
    gelos_status st;
    if (n_search == 0 || n_search > 32 || k == 0 || m->n_pool < k)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "donor search with %zu markers, %zu neighbours, %zu frames", n_search,
                              k, m->n_pool);
    e = lookup(c, m, search, n_search, d, &st);
    if (!e)
        return st;
    params(&p);
    if (flann_find_nearest_neighbors_index(e->index, (float *)q, (int)n_q, idx, dist2, (int)k,
                                           &p) != 0)
        return gelos_diag_set(d, GELOS_ERR_DEPENDENCY, "", 0, 0, -1,
                              "FLANN nearest-neighbour search failed");
    return GELOS_OK;
}
