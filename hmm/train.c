/* HSMM training: the HTS 2.3 demo's recipe (gelos_hsmm.h) on data in
 * memory.
 *
 * Everything the data contributes passes through one kind of record, one
 * per label occurrence ("segment"), laid out as
 *
 *   for each state s:  occ, sum[dim], sumsq[dim]      (S (1 + 2 dim))
 *   for each state s:  docc, dsum, dsumsq              (3 S)
 *   log-likelihood                                      (1)
 *
 * An E-step fills the records of the takes this process owns (threads
 * take whole takes); the M-step adds them into the models' pools in
 * segment order through the current mapping (context -> pool per state),
 * so sums never depend on threads or processes.
 *
 * Mappings: monophones (a context's pools are its class's), clones (one
 * pool per context), tied (the trees' leaves). */
#include <math.h>
#include <pthread.h>
#include <string.h>
#include <time.h>

#include "gelos_hsmm.h"

#define MAX_JOBS 64

enum { E_UNIFORM, E_VITERBI, E_FB };

typedef struct trainer {
    const gelos_train_data *data;
    gelos_train_opts o;
    size_t S, dim, rec_size, n_seg, n_frames;
    size_t *seg_base; /* [n_takes + 1] first global segment of each take */
    size_t *seg_ctx;  /* [n_seg] context of each segment */
    size_t n_ctx, n_mono;
    const char **ctx;  /* [n_ctx] sorted unique full labels */
    size_t *ctx_mono;  /* [n_ctx] */
    const char **mono; /* [n_mono] sorted */
    /* the model: per state a pool of Gaussians, one pool of duration models */
    size_t npool[32];
    double *mean[32], *var[32];
    size_t ndur;
    double *dmean, *dvar; /* [ndur][S] */
    int32_t *map;         /* [n_ctx][S] */
    int32_t *dmap;        /* [n_ctx] */
    double *vfloor;       /* [dim] */
    double dfloor;
    double *rec;  /* [n_seg][rec_size] */
    double *gbuf; /* [n_takes][1 + 2 dim]: the records of the global pass */
    /* [n_seg][S]: the longest durations the E-steps have allowed each
     * label's states so far. They never shrink, so the E-steps sum over a
     * set of segmentations that only grows and EM's likelihood cannot fall
     * (max(5, mu + 10 sd) follows the model and would cut off durations
     * the last pass gave weight to). */
    uint32_t *seg_dmax;
    gelos_tree trees[32], dtree;
    int phase;     /* the pass the next records are for */
    unsigned iter; /* 1-based within the phase */
    double prev_ll;
    double t_phase; /* when the phase started, for the log */
    gelos_train_log own_log, *log;
    uint8_t *own_mine;
    /* an E-step's shared state */
    int mode;
    pthread_mutex_t lock;
    size_t next_take;
    gelos_status worker_st;
    gelos_diag worker_diag;
} trainer;

void gelos_train_opts_default(gelos_train_opts *o)
{
    memset(o, 0, sizeof *o);
    o->n_states = 5;
    o->mdl_factor = 0;
    o->n_reest = 5;
    o->init_iter = 20;
    o->rest_iter = 5;
    o->var_floor = 0.01;
    o->min_occ = 10;
    o->min_dur_occ = 5;
    o->second_pass = 1;
    o->jobs = 1;
}

double gelos_train_mdl_default(const char *stream)
{
    return stream && strcmp(stream, "head") == 0 ? 4.0 : 1.0;
}

void gelos_train_log_free(gelos_train_log *log)
{
    if (!log)
        return;
    gelos_free(log->iter);
    gelos_free(log->tree);
    memset(log, 0, sizeof *log);
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

static size_t find_str(const char **v, size_t n, const char *s)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        int c = strcmp(v[mid], s);
        if (c == 0)
            return mid;
        if (c < 0)
            lo = mid + 1;
        else
            hi = mid;
    }
    return n;
}

/* Sorted unique strings of `all` (n of them) into a fresh array. */
static const char **unique_strs(const char **all, size_t n, size_t *n_out)
{
    const char **u = gelos_mallocarray(n + 1, sizeof *u);
    size_t k = 0;
    if (!u)
        return NULL;
    memcpy(u, all, n * sizeof *u);
    gelos_sort(u, n, sizeof *u, cmp_str);
    for (size_t i = 0; i < n; i++)
        if (k == 0 || strcmp(u[k - 1], u[i]) != 0)
            u[k++] = u[i];
    *n_out = k;
    return u;
}

static gelos_status log_iter(trainer *tr, const char *stage, unsigned iter, double ll)
{
    gelos_train_log *l = tr->log;
    if (!l)
        return GELOS_OK;
    if (l->n_iter == l->cap_iter) {
        gelos_train_iter *p = gelos_grow(l->iter, &l->cap_iter, l->cap_iter + 1, sizeof *p, 32);
        if (!p)
            return GELOS_ERR_NOMEM;
        l->iter = p;
    }
    memset(&l->iter[l->n_iter], 0, sizeof l->iter[0]);
    snprintf(l->iter[l->n_iter].stage, sizeof l->iter[0].stage, "%s", stage);
    l->iter[l->n_iter].iter = iter;
    l->iter[l->n_iter].ll_per_frame = ll;
    l->n_iter++;
    return GELOS_OK;
}

static gelos_status log_tree(trainer *tr, unsigned pass, const char *name, size_t n_items,
                             const gelos_cluster_info *info)
{
    gelos_train_log *l = tr->log;
    if (!l)
        return GELOS_OK;
    if (l->n_tree == l->cap_tree) {
        gelos_train_tree *p = gelos_grow(l->tree, &l->cap_tree, l->cap_tree + 1, sizeof *p, 16);
        if (!p)
            return GELOS_ERR_NOMEM;
        l->tree = p;
    }
    memset(&l->tree[l->n_tree], 0, sizeof l->tree[0]);
    l->tree[l->n_tree].pass = pass;
    snprintf(l->tree[l->n_tree].name, sizeof l->tree[0].name, "%s", name);
    l->tree[l->n_tree].n_items = n_items;
    l->tree[l->n_tree].info = *info;
    l->n_tree++;
    return GELOS_OK;
}

/* ---- checking and indexing the data ----------------------------------------- */

static gelos_status index_data(trainer *tr, gelos_diag *d)
{
    const gelos_train_data *D = tr->data;
    const char **fulls = NULL, **monos = NULL;
    size_t g = 0;
    gelos_status st = GELOS_ERR_NOMEM;

    tr->seg_base = gelos_calloc(D->n_takes + 1, sizeof *tr->seg_base);
    if (!tr->seg_base)
        return GELOS_ERR_NOMEM;
    for (size_t i = 0; i < D->n_takes; i++) {
        const gelos_train_take *t = &D->takes[i];
        size_t at = 0;
        tr->seg_base[i] = tr->n_seg;
        if (t->n_seg == 0)
            return gelos_diag_set(d, GELOS_ERR_INVALID, t->name, 0, 0, -1, "take %s: no labels",
                                  t->name);
        for (size_t k = 0; k < t->n_seg; k++) {
            const gelos_train_seg *s = &t->seg[k];
            if (s->start != at || s->end <= s->start || s->end > t->n_frames)
                return gelos_diag_set(d, GELOS_ERR_INVALID, t->name, s->line, 0, -1,
                                      "take %s: label %zu (%s) covers frames [%zu, %zu); "
                                      "expected it to start at frame %zu and end by frame %zu",
                                      t->name, k + 1, s->full, s->start, s->end, at, t->n_frames);
            if (s->end - s->start < tr->S)
                return gelos_diag_set(d, GELOS_ERR_INVALID, t->name, s->line, 0, -1,
                                      "take %s: label %zu (%s) lasts %zu frames, fewer than "
                                      "the %zu states of its model",
                                      t->name, k + 1, s->full, s->end - s->start, tr->S);
            at = s->end;
        }
        if (at != t->n_frames)
            return gelos_diag_set(d, GELOS_ERR_INVALID, t->name, 0, 0, -1,
                                  "take %s: labels end at frame %zu, the features at %zu", t->name,
                                  at, t->n_frames);
        for (size_t f = 0; f < t->n_frames * D->dim; f++)
            if (!isfinite(t->obs[f]))
                return gelos_diag_set(d, GELOS_ERR_INVALID, t->name, 0, 0, -1,
                                      "take %s: frame %zu, feature %zu is not a finite number",
                                      t->name, f / D->dim, f % D->dim + 1);
        tr->n_seg += t->n_seg;
        tr->n_frames += t->n_frames;
    }
    tr->seg_base[D->n_takes] = tr->n_seg;
    if (tr->n_seg == 0)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "no training takes");

    fulls = gelos_mallocarray(tr->n_seg, sizeof *fulls);
    monos = gelos_mallocarray(tr->n_seg, sizeof *monos);
    tr->seg_ctx = gelos_mallocarray(tr->n_seg, sizeof *tr->seg_ctx);
    if (!fulls || !monos || !tr->seg_ctx)
        goto fail;
    for (size_t i = 0; i < D->n_takes; i++)
        for (size_t k = 0; k < D->takes[i].n_seg; k++, g++) {
            fulls[g] = D->takes[i].seg[k].full;
            monos[g] = D->takes[i].seg[k].mono;
        }
    if (!(tr->ctx = unique_strs(fulls, tr->n_seg, &tr->n_ctx)) ||
        !(tr->mono = unique_strs(monos, tr->n_seg, &tr->n_mono)))
        goto fail;
    tr->ctx_mono = gelos_mallocarray(tr->n_ctx, sizeof *tr->ctx_mono);
    if (!tr->ctx_mono)
        goto fail;
    for (size_t c = 0; c < tr->n_ctx; c++)
        tr->ctx_mono[c] = SIZE_MAX;
    g = 0;
    for (size_t i = 0; i < D->n_takes; i++)
        for (size_t k = 0; k < D->takes[i].n_seg; k++, g++) {
            const gelos_train_seg *s = &D->takes[i].seg[k];
            size_t c = find_str(tr->ctx, tr->n_ctx, s->full);
            size_t m = find_str(tr->mono, tr->n_mono, s->mono);
            if (tr->ctx_mono[c] != SIZE_MAX && tr->ctx_mono[c] != m) {
                st = gelos_diag_set(d, GELOS_ERR_INVALID, D->takes[i].name, s->line, 0, -1,
                                    "take %s: label %s is of class %s here and of class %s "
                                    "elsewhere",
                                    D->takes[i].name, s->full, s->mono, tr->mono[tr->ctx_mono[c]]);
                goto fail;
            }
            tr->ctx_mono[c] = m;
            tr->seg_ctx[g] = c;
        }
    st = GELOS_OK;
fail:
    gelos_free(fulls);
    gelos_free(monos);
    return st;
}

/* ---- pools -------------------------------------------------------------------- */

static void free_pools(trainer *tr)
{
    for (size_t s = 0; s < tr->S; s++) {
        gelos_free(tr->mean[s]);
        gelos_free(tr->var[s]);
        tr->mean[s] = tr->var[s] = NULL;
        tr->npool[s] = 0;
    }
    gelos_free(tr->dmean);
    gelos_free(tr->dvar);
    tr->dmean = tr->dvar = NULL;
    tr->ndur = 0;
}

/* New pools of the given sizes, zeroed: npool[s] Gaussians per state and
 * nd duration models. */
static gelos_status alloc_pools(trainer *tr, const size_t *np, size_t nd, double **mean,
                                double **var, double **dmean, double **dvar)
{
    for (size_t s = 0; s < tr->S; s++) {
        mean[s] = gelos_calloc(np[s] * tr->dim + 1, sizeof **mean);
        var[s] = gelos_calloc(np[s] * tr->dim + 1, sizeof **var);
        if (!mean[s] || !var[s])
            return GELOS_ERR_NOMEM;
    }
    *dmean = gelos_calloc(nd * tr->S + 1, sizeof **dmean);
    *dvar = gelos_calloc(nd * tr->S + 1, sizeof **dvar);
    return *dmean && *dvar ? GELOS_OK : GELOS_ERR_NOMEM;
}

/* Replace the pools (and mapping) by ones of new sizes; `copy` keeps each
 * context's current parameters (the clone and untie steps). */
static gelos_status remap(trainer *tr, const size_t *np, size_t nd, const int32_t *map,
                          const int32_t *dmap, int copy)
{
    double *mean[32] = {0}, *var[32] = {0}, *dmean = NULL, *dvar = NULL;
    gelos_status st = alloc_pools(tr, np, nd, mean, var, &dmean, &dvar);
    const size_t S = tr->S, dim = tr->dim;
    if (st != GELOS_OK) {
        for (size_t s = 0; s < S; s++) {
            gelos_free(mean[s]);
            gelos_free(var[s]);
        }
        gelos_free(dmean);
        gelos_free(dvar);
        return st;
    }
    if (copy)
        for (size_t c = 0; c < tr->n_ctx; c++) {
            for (size_t s = 0; s < S; s++) {
                size_t from = (size_t)tr->map[c * S + s], to = (size_t)map[c * S + s];
                memcpy(mean[s] + to * dim, tr->mean[s] + from * dim, dim * sizeof(double));
                memcpy(var[s] + to * dim, tr->var[s] + from * dim, dim * sizeof(double));
            }
            memcpy(dmean + (size_t)dmap[c] * S, tr->dmean + (size_t)tr->dmap[c] * S,
                   S * sizeof(double));
            memcpy(dvar + (size_t)dmap[c] * S, tr->dvar + (size_t)tr->dmap[c] * S,
                   S * sizeof(double));
        }
    free_pools(tr);
    for (size_t s = 0; s < S; s++) {
        tr->mean[s] = mean[s];
        tr->var[s] = var[s];
        tr->npool[s] = np[s];
    }
    tr->dmean = dmean;
    tr->dvar = dvar;
    tr->ndur = nd;
    memcpy(tr->map, map, tr->n_ctx * S * sizeof *map);
    memcpy(tr->dmap, dmap, tr->n_ctx * sizeof *dmap);
    return GELOS_OK;
}

/* ---- E-step -------------------------------------------------------------------- */

typedef struct work {
    double *e, *gamma, *dpost, *mean, *var;
    size_t cap_e, cap_d;
    size_t *dmax;
} work;

static void work_free(work *w)
{
    gelos_free(w->e);
    gelos_free(w->gamma);
    gelos_free(w->dpost);
    gelos_free(w->mean);
    gelos_free(w->var);
    gelos_free(w->dmax);
    memset(w, 0, sizeof *w);
}

static gelos_status work_reserve(work *w, size_t S, size_t dim, size_t L, size_t dcap)
{
    if (!w->mean) {
        w->mean = gelos_mallocarray(S * dim, sizeof *w->mean);
        w->var = gelos_mallocarray(S * dim, sizeof *w->var);
        w->dmax = gelos_mallocarray(S, sizeof *w->dmax);
        if (!w->mean || !w->var || !w->dmax)
            return GELOS_ERR_NOMEM;
    }
    if (S * L > w->cap_e) {
        gelos_free(w->e);
        gelos_free(w->gamma);
        w->e = gelos_mallocarray(S * L, sizeof *w->e);
        w->gamma = gelos_mallocarray(S * L, sizeof *w->gamma);
        w->cap_e = w->e && w->gamma ? S * L : 0;
        if (!w->cap_e)
            return GELOS_ERR_NOMEM;
    }
    if (S * dcap > w->cap_d) {
        gelos_free(w->dpost);
        w->dpost = gelos_mallocarray(S * dcap, sizeof *w->dpost);
        w->cap_d = w->dpost ? S * dcap : 0;
        if (!w->cap_d)
            return GELOS_ERR_NOMEM;
    }
    return GELOS_OK;
}

/* Longest durations for a label of L frames: max(5, mu + 10 sd), raised to
 * ceil(L / S) for every state when they could not cover L together. */
static void label_dmax(const double *dmean, const double *dvar, size_t S, size_t L, size_t *dmax)
{
    size_t sum = 0;
    for (size_t s = 0; s < S; s++) {
        dmax[s] = gelos_hsmm_dmax(dmean[s], dvar[s]);
        if (dmax[s] > L - (S - 1))
            dmax[s] = L - (S - 1);
        sum += dmax[s];
    }
    if (sum < L)
        for (size_t s = 0; s < S; s++)
            if (dmax[s] < (L + S - 1) / S)
                dmax[s] = (L + S - 1) / S;
}

/* Viterbi alignment without duration densities (HInit): the best split of
 * L frames into S contiguous runs by e[s][t]. dur[s] receives the runs'
 * lengths; returns the best score. */
static double viterbi(const double *e, size_t S, size_t L, size_t *dur, double *v, uint8_t *bp)
{
    /* v[s][t]: best score of frames [0, t] with frame t in state s */
    for (size_t s = 0; s < S; s++)
        for (size_t t = 0; t < L; t++) {
            double stay = t > 0 ? v[s * L + t - 1] : (s == 0 ? 0 : -INFINITY);
            double move = t > 0 && s > 0 ? v[(s - 1) * L + t - 1] : -INFINITY;
            bp[s * L + t] = move > stay;
            v[s * L + t] = (move > stay ? move : stay) + e[s * L + t];
        }
    {
        double best = v[(S - 1) * L + L - 1];
        size_t s = S - 1, end = L;
        for (size_t t = L; t-- > 0;) {
            if (t == 0 || bp[s * L + t]) {
                dur[s] = end - t;
                end = t;
                if (s == 0)
                    break;
                s--;
            }
        }
        return best;
    }
}

/* Records of one segment (global index g) of take `ti`. */
static gelos_status segment_stats(trainer *tr, work *w, size_t ti, size_t k, size_t g,
                                  gelos_diag *d)
{
    const gelos_train_take *t = &tr->data->takes[ti];
    const gelos_train_seg *sg = &t->seg[k];
    const size_t S = tr->S, dim = tr->dim, L = sg->end - sg->start, c = tr->seg_ctx[g];
    const float *obs = t->obs + sg->start * dim;
    double *r = tr->rec + g * tr->rec_size, *dr = r + S * (1 + 2 * dim), ll = 0;
    const double *dmean = tr->dmean + (size_t)tr->dmap[c] * S,
                 *dvar = tr->dvar + (size_t)tr->dmap[c] * S;
    size_t dcap = 1;
    gelos_status st;

    memset(r, 0, tr->rec_size * sizeof *r);
    if ((st = work_reserve(w, S, dim, L, L)) != GELOS_OK)
        return st;
    for (size_t s = 0; s < S; s++) {
        size_t p = (size_t)tr->map[c * S + s];
        memcpy(w->mean + s * dim, tr->mean[s] + p * dim, dim * sizeof(double));
        memcpy(w->var + s * dim, tr->var[s] + p * dim, dim * sizeof(double));
    }
    if (tr->mode == E_UNIFORM) {
        for (size_t s = 0; s < S; s++) {
            size_t a = s * L / S, b = (s + 1) * L / S;
            for (size_t f = a; f < b; f++)
                w->gamma[s * L + f] = 1;
            for (size_t f = 0; f < L; f++)
                if (f < a || f >= b)
                    w->gamma[s * L + f] = 0;
            dr[3 * s] = 1;
            dr[3 * s + 1] = (double)(b - a);
            dr[3 * s + 2] = (double)(b - a) * (double)(b - a);
        }
    } else if (tr->mode == E_VITERBI) {
        size_t dur[64];
        uint8_t *bp = gelos_malloc(S * L);
        if (!bp)
            return GELOS_ERR_NOMEM;
        gelos_hsmm_log_gauss(w->mean, w->var, S, dim, obs, dim, L, w->e);
        ll = viterbi(w->e, S, L, dur, w->gamma, bp);
        gelos_free(bp);
        {
            size_t at = 0;
            for (size_t s = 0; s < S; s++) {
                for (size_t f = 0; f < L; f++)
                    w->gamma[s * L + f] = f >= at && f < at + dur[s];
                at += dur[s];
                dr[3 * s] = 1;
                dr[3 * s + 1] = (double)dur[s];
                dr[3 * s + 2] = (double)dur[s] * (double)dur[s];
            }
        }
    } else {
        label_dmax(dmean, dvar, S, L, w->dmax);
        for (size_t s = 0; s < S; s++)
            if (w->dmax[s] < tr->seg_dmax[g * S + s])
                w->dmax[s] = tr->seg_dmax[g * S + s];
        for (size_t s = 0; s < S; s++)
            if (w->dmax[s] > dcap)
                dcap = w->dmax[s];
        gelos_hsmm_log_gauss(w->mean, w->var, S, dim, obs, dim, L, w->e);
        st = gelos_hsmm_segment_fb(w->e, S, L, dmean, dvar, w->dmax, w->gamma, w->dpost, dcap, &ll);
        if (st != GELOS_OK)
            return gelos_diag_set(d, st, t->name, sg->line, 0, -1,
                                  "take %s: label %zu (%s, frames %zu-%zu): no state sequence "
                                  "of the model has a finite likelihood",
                                  t->name, k + 1, sg->full, sg->start, sg->end);
        for (size_t s = 0; s < S; s++) {
            double n = 0, m1 = 0, m2 = 0;
            for (size_t dd = 1; dd <= dcap; dd++) {
                double p = w->dpost[s * dcap + dd - 1];
                n += p;
                m1 += p * (double)dd;
                m2 += p * (double)dd * (double)dd;
            }
            dr[3 * s] = n;
            dr[3 * s + 1] = m1;
            dr[3 * s + 2] = m2;
        }
    }
    for (size_t s = 0; s < S; s++) {
        double *rs = r + s * (1 + 2 * dim);
        for (size_t f = 0; f < L; f++) {
            double gm = w->gamma[s * L + f];
            const float *o = obs + f * dim;
            if (gm == 0)
                continue;
            rs[0] += gm;
            for (size_t q = 0; q < dim; q++) {
                double x = (double)o[q];
                rs[1 + q] += gm * x;
                rs[1 + dim + q] += gm * x * x;
            }
        }
    }
    r[tr->rec_size - 1] = ll;
    return GELOS_OK;
}

static void *estep_worker(void *arg)
{
    trainer *tr = arg;
    work w;
    gelos_diag d;
    memset(&w, 0, sizeof w);
    gelos_diag_init(&d);
    for (;;) {
        size_t ti;
        gelos_status st = GELOS_OK;
        pthread_mutex_lock(&tr->lock);
        ti = tr->next_take++;
        if (tr->worker_st != GELOS_OK)
            ti = tr->data->n_takes;
        pthread_mutex_unlock(&tr->lock);
        if (ti >= tr->data->n_takes)
            break;
        if (tr->o.mine && !tr->o.mine[ti])
            continue;
        for (size_t k = 0; k < tr->data->takes[ti].n_seg && st == GELOS_OK; k++)
            st = segment_stats(tr, &w, ti, k, tr->seg_base[ti] + k, &d);
        if (st != GELOS_OK) {
            pthread_mutex_lock(&tr->lock);
            if (tr->worker_st == GELOS_OK) {
                tr->worker_st = st;
                tr->worker_diag = d;
            }
            pthread_mutex_unlock(&tr->lock);
        }
    }
    work_free(&w);
    return NULL;
}

/* Fill the records of this process's takes (zeros elsewhere). */
static gelos_status compute(trainer *tr, int mode, gelos_diag *d)
{
    pthread_t tid[MAX_JOBS];
    int started[MAX_JOBS] = {0};
    size_t jobs = tr->o.jobs < 1 ? 1 : tr->o.jobs > MAX_JOBS ? MAX_JOBS : tr->o.jobs;

    tr->mode = mode;
    tr->next_take = 0;
    tr->worker_st = GELOS_OK;
    gelos_diag_init(&tr->worker_diag);
    memset(tr->rec, 0, tr->n_seg * tr->rec_size * sizeof *tr->rec);
    for (size_t j = 1; j < jobs; j++)
        started[j] = pthread_create(&tid[j], NULL, estep_worker, tr) == 0;
    estep_worker(tr);
    for (size_t j = 1; j < jobs; j++)
        if (started[j])
            pthread_join(tid[j], NULL);
    if (tr->worker_st != GELOS_OK) {
        if (d)
            *d = tr->worker_diag;
        return tr->worker_st;
    }
    return GELOS_OK;
}

/* After a pass: the longest durations its E-step allowed, from the model
 * it used (the same rule as segment_stats, so every process and a replay
 * agree). Called before the M-step changes the model. */
static void keep_dmax(trainer *tr)
{
    const size_t S = tr->S;
    size_t dmax[32];
    for (size_t g = 0; g < tr->n_seg; g++) {
        size_t c = tr->seg_ctx[g], ti, k, L;
        const double *dm = tr->dmean + (size_t)tr->dmap[c] * S,
                     *dv = tr->dvar + (size_t)tr->dmap[c] * S;
        /* the segment's length from its take */
        for (ti = 0; tr->seg_base[ti + 1] <= g; ti++)
            ;
        k = g - tr->seg_base[ti];
        L = tr->data->takes[ti].seg[k].end - tr->data->takes[ti].seg[k].start;
        label_dmax(dm, dv, S, L, dmax);
        for (size_t s = 0; s < S; s++)
            if (dmax[s] > tr->seg_dmax[g * S + s])
                tr->seg_dmax[g * S + s] = (uint32_t)dmax[s];
    }
}

/* Log-likelihood per frame of the complete records. */
static double records_ll(const trainer *tr)
{
    double ll = 0;
    for (size_t g = 0; g < tr->n_seg; g++)
        ll += tr->rec[g * tr->rec_size + tr->rec_size - 1];
    return ll / (double)tr->n_frames;
}

/* ---- M-step ---------------------------------------------------------------------- */

/* Sums of the records by pool through the current mapping: acc[s] is
 * [npool[s]][1 + 2 dim], dacc [ndur][3 S]. */
static gelos_status accumulate(trainer *tr, double **acc, double **dacc)
{
    const size_t S = tr->S, dim = tr->dim, K = 1 + 2 * dim;
    for (size_t s = 0; s < S; s++)
        if (!(acc[s] = gelos_calloc(tr->npool[s] * K + 1, sizeof **acc)))
            return GELOS_ERR_NOMEM;
    if (!(*dacc = gelos_calloc(tr->ndur * 3 * S + 1, sizeof **dacc)))
        return GELOS_ERR_NOMEM;
    for (size_t g = 0; g < tr->n_seg; g++) {
        const double *r = tr->rec + g * tr->rec_size, *dr = r + S * K;
        size_t c = tr->seg_ctx[g];
        for (size_t s = 0; s < S; s++) {
            double *a = acc[s] + (size_t)tr->map[c * S + s] * K;
            for (size_t q = 0; q < K; q++)
                a[q] += r[s * K + q];
        }
        for (size_t q = 0; q < 3 * S; q++)
            (*dacc)[(size_t)tr->dmap[c] * 3 * S + q] += dr[q];
    }
    return GELOS_OK;
}

static void free_acc(trainer *tr, double **acc, double *dacc)
{
    for (size_t s = 0; s < tr->S; s++) {
        gelos_free(acc[s]);
        acc[s] = NULL;
    }
    gelos_free(dacc);
}

/* Parameters from the sums; pools without occupancy keep theirs. */
static void update(trainer *tr, double *const *acc, const double *dacc, int floors)
{
    const size_t S = tr->S, dim = tr->dim, K = 1 + 2 * dim;
    for (size_t s = 0; s < S; s++)
        for (size_t p = 0; p < tr->npool[s]; p++) {
            const double *a = acc[s] + p * K;
            if (!(a[0] > 0))
                continue;
            for (size_t q = 0; q < dim; q++) {
                double m = a[1 + q] / a[0], v = a[1 + dim + q] / a[0] - m * m;
                if (floors && !(v >= tr->vfloor[q]))
                    v = tr->vfloor[q];
                if (!(v > 0))
                    v = tr->vfloor[q] > 0 ? tr->vfloor[q] : 1e-300;
                tr->mean[s][p * dim + q] = m;
                tr->var[s][p * dim + q] = v;
            }
        }
    for (size_t p = 0; p < tr->ndur; p++)
        for (size_t s = 0; s < S; s++) {
            const double *a = dacc + p * 3 * S + 3 * s;
            double m, v;
            if (!(a[0] > 0))
                continue;
            m = a[1] / a[0];
            v = a[2] / a[0] - m * m;
            if (floors && !(v >= tr->dfloor))
                v = tr->dfloor;
            if (!(v > 0))
                v = tr->dfloor > 0 ? tr->dfloor : 1e-3;
            tr->dmean[p * S + s] = m;
            tr->dvar[p * S + s] = v;
        }
}

static gelos_status mstep(trainer *tr, int floors)
{
    double *acc[32] = {0}, *dacc = NULL;
    gelos_status st = accumulate(tr, acc, &dacc);
    if (st == GELOS_OK)
        update(tr, acc, dacc, floors);
    free_acc(tr, acc, dacc);
    return st;
}

/* Log-likelihood of one label's frames under S states. */
static gelos_status label_ll(const double *mean, const double *var, const double *dmean,
                             const double *dvar, size_t S, size_t dim, const float *obs, size_t L,
                             double **e, size_t *cap, double *ll)
{
    size_t dmax[32];
    if (S * L > *cap) {
        gelos_free(*e);
        if (!(*e = gelos_mallocarray(S * L, sizeof **e)))
            return GELOS_ERR_NOMEM;
        *cap = S * L;
    }
    label_dmax(dmean, dvar, S, L, dmax);
    gelos_hsmm_log_gauss(mean, var, S, dim, obs, dim, L, *e);
    return gelos_hsmm_segment_fb(*e, S, L, dmean, dvar, dmax, NULL, NULL, 0, ll);
}

/* Held-out takes under the monophones (labels of a class not trained are
 * left out of the score). */
static gelos_status heldout_mono(trainer *tr, const gelos_train_data *h, double *ll_pf,
                                 size_t *frames, gelos_diag *d)
{
    const size_t S = tr->S, dim = tr->dim;
    double *mean = gelos_mallocarray(S * dim, sizeof *mean),
           *var = gelos_mallocarray(S * dim, sizeof *var), *e = NULL, tot = 0;
    size_t cap = 0, n = 0;
    gelos_status st = GELOS_OK;
    if (!mean || !var || h->dim != dim) {
        st = mean && var
                 ? gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                  "held-out takes have %zu features, training %zu", h->dim, dim)
                 : GELOS_ERR_NOMEM;
        goto done;
    }
    for (size_t i = 0; i < h->n_takes && st == GELOS_OK; i++)
        for (size_t k = 0; k < h->takes[i].n_seg && st == GELOS_OK; k++) {
            const gelos_train_seg *sg = &h->takes[i].seg[k];
            size_t m = find_str(tr->mono, tr->n_mono, sg->mono), L = sg->end - sg->start, c;
            double ll;
            if (m == tr->n_mono || L < S)
                continue;
            /* a context of that class carries the class's pools */
            for (c = 0; c < tr->n_ctx && tr->ctx_mono[c] != m; c++)
                ;
            for (size_t s = 0; s < S; s++) {
                size_t p = (size_t)tr->map[c * S + s];
                memcpy(mean + s * dim, tr->mean[s] + p * dim, dim * sizeof *mean);
                memcpy(var + s * dim, tr->var[s] + p * dim, dim * sizeof *var);
            }
            st = label_ll(mean, var, tr->dmean + (size_t)tr->dmap[c] * S,
                          tr->dvar + (size_t)tr->dmap[c] * S, S, dim,
                          h->takes[i].obs + sg->start * dim, L, &e, &cap, &ll);
            if (st != GELOS_OK)
                gelos_diag_set(d, st, h->takes[i].name, sg->line, 0, -1,
                               "held-out take %s: label %zu (%s) has no finite likelihood",
                               h->takes[i].name, k + 1, sg->full);
            tot += ll;
            n += L;
        }
    *ll_pf = n ? tot / (double)n : 0;
    *frames = n;
done:
    gelos_free(mean);
    gelos_free(var);
    gelos_free(e);
    return st;
}

/* ---- stages ------------------------------------------------------------------------ */

/* Per take: frames, sums and sums of squares of the features (the
 * records of the first pass). */
static void compute_global(trainer *tr)
{
    const size_t dim = tr->dim, K = 1 + 2 * dim, nt = tr->data->n_takes;
    memset(tr->gbuf, 0, nt * K * sizeof *tr->gbuf);
    for (size_t i = 0; i < nt; i++) {
        const gelos_train_take *t = &tr->data->takes[i];
        double *b = tr->gbuf + i * K;
        if (tr->o.mine && !tr->o.mine[i])
            continue;
        b[0] = (double)t->n_frames;
        for (size_t f = 0; f < t->n_frames; f++)
            for (size_t q = 0; q < dim; q++) {
                double x = (double)t->obs[f * dim + q];
                b[1 + q] += x;
                b[1 + dim + q] += x * x;
            }
    }
}

/* Global mean and variance of the features: the variance floors. */
static gelos_status global_floors(trainer *tr, gelos_diag *d)
{
    const size_t dim = tr->dim, K = 1 + 2 * dim, nt = tr->data->n_takes;
    double tot[1 + 2 * 64] = {0};
    for (size_t i = 0; i < nt; i++)
        for (size_t q = 0; q < K; q++)
            tot[q] += tr->gbuf[i * K + q];
    for (size_t q = 0; q < dim; q++) {
        double m = tot[1 + q] / tot[0], v = tot[1 + dim + q] / tot[0] - m * m;
        if (!(v > 0))
            return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                  "feature %zu has no variance over the training frames", q + 1);
        tr->vfloor[q] = tr->o.var_floor * v;
    }
    return GELOS_OK;
}

/* Duration floor from the initial state durations: var_floor x their
 * variance over every state of every label, at least 0.01 frame^2. */
static void duration_floor(trainer *tr)
{
    const size_t S = tr->S, off = S * (1 + 2 * tr->dim);
    double n = 0, m1 = 0, m2 = 0, v;
    for (size_t g = 0; g < tr->n_seg; g++)
        for (size_t s = 0; s < S; s++) {
            const double *dr = tr->rec + g * tr->rec_size + off + 3 * s;
            n += dr[0];
            m1 += dr[1];
            m2 += dr[2];
        }
    v = n > 0 ? m2 / n - (m1 / n) * (m1 / n) : 0;
    tr->dfloor = tr->o.var_floor * v;
    if (!(tr->dfloor >= 0.01))
        tr->dfloor = 0.01;
}

/* Monophones: every context's pools are its class's. */
static gelos_status set_mono(trainer *tr)
{
    const size_t S = tr->S;
    size_t np[32];
    int32_t *map = gelos_mallocarray(tr->n_ctx * S + 1, sizeof *map),
            *dmap = gelos_mallocarray(tr->n_ctx + 1, sizeof *dmap);
    gelos_status st = GELOS_ERR_NOMEM;
    if (map && dmap) {
        for (size_t c = 0; c < tr->n_ctx; c++) {
            for (size_t s = 0; s < S; s++)
                map[c * S + s] = (int32_t)tr->ctx_mono[c];
            dmap[c] = (int32_t)tr->ctx_mono[c];
        }
        for (size_t s = 0; s < S; s++)
            np[s] = tr->n_mono;
        st = remap(tr, np, tr->n_mono, map, dmap, 0);
    }
    gelos_free(map);
    gelos_free(dmap);
    return st;
}

/* Clone (or untie): one model per context, a copy of what it had. */
static gelos_status set_clone(trainer *tr)
{
    const size_t S = tr->S, n = tr->n_ctx;
    size_t np[32];
    int32_t *map = gelos_mallocarray(n * S + 1, sizeof *map),
            *dmap = gelos_mallocarray(n + 1, sizeof *dmap);
    gelos_status st = GELOS_ERR_NOMEM;
    if (map && dmap) {
        for (size_t c = 0; c < n; c++) {
            for (size_t s = 0; s < S; s++)
                map[c * S + s] = (int32_t)c;
            dmap[c] = (int32_t)c;
        }
        for (size_t s = 0; s < S; s++)
            np[s] = n;
        st = remap(tr, np, n, map, dmap, 1);
    }
    gelos_free(map);
    gelos_free(dmap);
    return st;
}

/* From the records of the clones' statistics pass (no floors): the trees,
 * per state and for the durations, and the tied models' parameters. */
static gelos_status cluster_records(trainer *tr, unsigned pass, gelos_diag *d)
{
    const size_t S = tr->S, dim = tr->dim, K = 1 + 2 * dim, n = tr->n_ctx;
    size_t np[32];
    int32_t *map = gelos_mallocarray(n * S + 1, sizeof *map),
            *dmap = gelos_mallocarray(n + 1, sizeof *dmap),
            *leaf = gelos_mallocarray(n + 1, sizeof *leaf);
    double *acc[32] = {0}, *dacc = NULL, *occ = gelos_mallocarray(n + 1, sizeof *occ),
           *sum = gelos_mallocarray(n * (dim > S ? dim : S) + 1, sizeof *sum),
           *sq = gelos_mallocarray(n * (dim > S ? dim : S) + 1, sizeof *sq), *dfl = NULL;
    gelos_tree *trees = tr->trees, *dtree = &tr->dtree;
    gelos_cluster_opts co;
    gelos_cluster_info info;
    gelos_status st = GELOS_ERR_NOMEM;
    char name[16];

    dfl = gelos_mallocarray(S, sizeof *dfl);
    if (!map || !dmap || !leaf || !occ || !sum || !sq || !dfl)
        goto fail;
    if ((st = accumulate(tr, acc, &dacc)) != GELOS_OK)
        goto fail;
    gelos_cluster_opts_default(&co);
    co.mdl_factor = tr->o.mdl_factor;
    co.min_occ = tr->o.min_occ;
    for (size_t s = 0; s < S; s++) {
        for (size_t c = 0; c < n; c++) {
            occ[c] = acc[s][c * K];
            memcpy(sum + c * dim, acc[s] + c * K + 1, dim * sizeof *sum);
            memcpy(sq + c * dim, acc[s] + c * K + 1 + dim, dim * sizeof *sq);
        }
        gelos_tree_free(&trees[s]);
        st = gelos_cluster_tree(tr->ctx, n, dim, occ, sum, sq, tr->vfloor, tr->data->qs, &co,
                                &trees[s], leaf, &info, d);
        if (st != GELOS_OK) {
            gelos_diag_prefix(d, "state %zu tree: ", s + 2);
            goto fail;
        }
        snprintf(name, sizeof name, "state%zu", s + 2);
        if ((st = log_tree(tr, pass, name, n, &info)) != GELOS_OK)
            goto fail;
        for (size_t c = 0; c < n; c++)
            map[c * S + s] = leaf[c];
        np[s] = trees[s].n_pdfs;
    }
    co.min_occ = tr->o.min_dur_occ;
    for (size_t c = 0; c < n; c++) {
        occ[c] = dacc[c * 3 * S];
        for (size_t s = 0; s < S; s++) {
            sum[c * S + s] = dacc[c * 3 * S + 3 * s + 1];
            sq[c * S + s] = dacc[c * 3 * S + 3 * s + 2];
        }
    }
    for (size_t s = 0; s < S; s++)
        dfl[s] = tr->dfloor;
    gelos_tree_free(dtree);
    st = gelos_cluster_tree(tr->ctx, n, S, occ, sum, sq, dfl, tr->data->qs, &co, dtree, dmap, &info,
                            d);
    if (st != GELOS_OK) {
        gelos_diag_prefix(d, "duration tree: ");
        goto fail;
    }
    if ((st = log_tree(tr, pass, "duration", n, &info)) != GELOS_OK)
        goto fail;
    /* the tied models from the same statistics */
    if ((st = remap(tr, np, dtree->n_pdfs, map, dmap, 0)) != GELOS_OK)
        goto fail;
    st = mstep(tr, 1);
fail:
    free_acc(tr, acc, dacc);
    gelos_free(map);
    gelos_free(dmap);
    gelos_free(leaf);
    gelos_free(occ);
    gelos_free(sum);
    gelos_free(sq);
    gelos_free(dfl);
    return st;
}

static gelos_status copy_qset(gelos_hts_qset *to, const gelos_hts_qset *from)
{
    gelos_hts_qset_init(to);
    for (size_t i = 0; i < from->n; i++) {
        gelos_status st = gelos_hts_qset_add(
            to, from->q[i].name, (const char *const *)from->q[i].patterns, from->q[i].n);
        if (st != GELOS_OK)
            return st;
    }
    return GELOS_OK;
}

/* The trained model as a voice: the trees move into it. */
static gelos_status make_voice(trainer *tr, gelos_voice *v)
{
    gelos_tree *trees = tr->trees, *dtree = &tr->dtree;
    const gelos_train_data *D = tr->data;
    const size_t S = tr->S, dim = tr->dim;
    gelos_vstream *vs;
    gelos_status st;

    gelos_voice_init(v);
    snprintf(v->format_version, sizeof v->format_version, "1.0");
    snprintf(v->name, sizeof v->name, "%s", D->stream ? D->stream : "stream");
    snprintf(v->comment, sizeof v->comment, "gelos %s HSMM, %zu states", gelos_version(), S);
    v->rate = D->rate;
    v->sampling_frequency = (size_t)(D->rate + 0.5);
    v->frame_period = 1;
    v->n_states = S;
    if ((st = copy_qset(&v->questions, D->qs)) != GELOS_OK)
        return st;
    v->streams = gelos_calloc(1, sizeof *v->streams);
    if (!v->streams)
        return GELOS_ERR_NOMEM;
    v->n_streams = 1;
    vs = &v->streams[0];
    snprintf(vs->name, sizeof vs->name, "%.31s", v->name);
    vs->n_windows = D->n_windows;
    vs->vector_length = dim / D->n_windows;
    memcpy(vs->win_len, D->win_len, sizeof vs->win_len);
    memcpy(vs->win, D->win, sizeof vs->win);
    vs->trees = gelos_calloc(S, sizeof *vs->trees);
    vs->pdf = gelos_calloc(S, sizeof *vs->pdf);
    if (!vs->trees || !vs->pdf)
        return GELOS_ERR_NOMEM;
    for (size_t s = 0; s < S; s++) {
        const size_t np = tr->npool[s];
        vs->trees[s] = trees[s];
        memset(&trees[s], 0, sizeof trees[s]);
        if (!(vs->pdf[s] = gelos_mallocarray(np * 2 * dim + 1, sizeof(double))))
            return GELOS_ERR_NOMEM;
        for (size_t p = 0; p < np; p++) {
            memcpy(vs->pdf[s] + p * 2 * dim, tr->mean[s] + p * dim, dim * sizeof(double));
            memcpy(vs->pdf[s] + p * 2 * dim + dim, tr->var[s] + p * dim, dim * sizeof(double));
        }
    }
    vs->gv_tree.n_pdfs = 0;
    v->dur_tree = *dtree;
    memset(dtree, 0, sizeof *dtree);
    if (!(v->dur_pdf = gelos_mallocarray(tr->ndur * 2 * S + 1, sizeof(double))))
        return GELOS_ERR_NOMEM;
    for (size_t p = 0; p < tr->ndur; p++) {
        memcpy(v->dur_pdf + p * 2 * S, tr->dmean + p * S, S * sizeof(double));
        memcpy(v->dur_pdf + p * 2 * S + S, tr->dvar + p * S, S * sizeof(double));
    }
    return GELOS_OK;
}

/* ---- the recipe as a sequence of passes ---------------------------------------------
 *
 * Each pass is an E-step (records) and what follows it (an M-step, floors,
 * clustering, the next mapping). gelos_trainer_update runs what follows
 * the current pass's records and moves on, so the same sequence runs in
 * one process, over processes that sum their records, or pass by pass
 * from records saved in files. */

enum {
    PH_GLOBAL,
    PH_UNIFORM,
    PH_INIT,
    PH_REST,
    PH_EMBED,
    PH_CLONE1,
    PH_TIED1,
    PH_CLONE2,
    PH_TIED2,
    PH_DONE
};

static const char *const phase_names[PH_DONE + 1] = {
    "global", "uniform", "init", "rest", "embedded", "clone", "tied", "clone2", "tied2", "done"};

static int phase_mode(int ph)
{
    return ph == PH_UNIFORM ? E_UNIFORM : ph == PH_INIT ? E_VITERBI : E_FB;
}

/* Seconds of the log per phase group: global, init, rest, embedded,
 * cluster 1, tied, cluster 2, tied 2. */
static int phase_clock(int ph)
{
    static const int slot[PH_DONE] = {0, 1, 1, 2, 3, 4, 5, 6, 7};
    return ph < PH_DONE ? slot[ph] : 0;
}

/* Into phase ph at iteration 1 (skipping empty stages). */
static gelos_status enter(trainer *tr, int ph, gelos_diag *d)
{
    gelos_status st = GELOS_OK;
    if (tr->log && tr->phase < PH_DONE && phase_clock(ph) != phase_clock(tr->phase))
        tr->t_phase = now_s();
    if (ph == PH_REST && tr->o.rest_iter == 0)
        ph = PH_EMBED;
    if (ph == PH_EMBED && tr->o.n_reest == 0)
        ph = PH_CLONE1;
    if (ph == PH_TIED1 && tr->o.n_reest == 0)
        ph = tr->o.second_pass ? PH_CLONE2 : PH_DONE;
    if (ph == PH_CLONE2 && !tr->o.second_pass)
        ph = PH_DONE;
    if (ph == PH_TIED2 && tr->o.n_reest == 0)
        ph = PH_DONE;
    if (ph == PH_UNIFORM) {
        memset(tr->seg_dmax, 0, tr->n_seg * tr->S * sizeof *tr->seg_dmax);
        st = set_mono(tr);
    } else if (ph == PH_CLONE1 || ph == PH_CLONE2) {
        if (ph == PH_CLONE1 && tr->log && tr->o.heldout)
            st = heldout_mono(tr, tr->o.heldout, &tr->log->heldout_ll_mono,
                              &tr->log->heldout_frames, d);
        if (st == GELOS_OK)
            st = set_clone(tr);
    }
    tr->phase = ph;
    tr->iter = 1;
    return st;
}

static void clock_phase(trainer *tr, int next)
{
    if (tr->log && phase_clock(next) != phase_clock(tr->phase))
        tr->log->seconds[phase_clock(tr->phase)] += now_s() - tr->t_phase;
}

/* What follows the records of the current pass. */
static gelos_status update_phase(trainer *tr, gelos_diag *d)
{
    gelos_status st = GELOS_OK;
    const int ph = tr->phase;
    double ll = ph == PH_GLOBAL ? 0 : records_ll(tr);
    int next = ph;

    if (ph != PH_GLOBAL && ph != PH_UNIFORM &&
        (st = log_iter(tr, phase_names[ph], tr->iter, ll)) != GELOS_OK)
        return st;
    if (phase_mode(ph) == E_FB && ph != PH_GLOBAL)
        keep_dmax(tr);
    switch (ph) {
    case PH_GLOBAL:
        st = global_floors(tr, d);
        next = PH_UNIFORM;
        break;
    case PH_UNIFORM:
        duration_floor(tr);
        st = mstep(tr, 1);
        next = tr->o.init_iter ? PH_INIT : PH_REST;
        break;
    case PH_INIT:
        st = mstep(tr, 1);
        if (ll - tr->prev_ll <= 1e-6 * fabs(ll) || tr->iter >= tr->o.init_iter)
            next = PH_REST;
        tr->prev_ll = ll;
        break;
    case PH_REST:
    case PH_EMBED:
    case PH_TIED1:
    case PH_TIED2:
        st = mstep(tr, 1);
        if (tr->iter >= (ph == PH_REST ? tr->o.rest_iter : tr->o.n_reest))
            next = ph == PH_TIED1 ? PH_CLONE2 : ph + 1;
        break;
    case PH_CLONE1:
    case PH_CLONE2:
        st = cluster_records(tr, ph == PH_CLONE1 ? 1 : 2, d);
        next = ph + 1;
        break;
    default:
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "training is complete");
    }
    if (st != GELOS_OK)
        return st;
    if (tr->o.progress && tr->o.progress(tr->o.progress_ud, phase_names[ph], tr->iter, tr->iter))
        return GELOS_ERR_CANCELLED;
    if (next == ph) {
        tr->iter++;
        return GELOS_OK;
    }
    clock_phase(tr, next);
    return enter(tr, next, d);
}

struct gelos_trainer {
    trainer tr;
};

void gelos_trainer_free(gelos_trainer *t)
{
    trainer *tr;
    if (!t)
        return;
    tr = &t->tr;
    for (size_t s = 0; s < 32; s++)
        gelos_tree_free(&tr->trees[s]);
    gelos_tree_free(&tr->dtree);
    free_pools(tr);
    gelos_free(tr->seg_base);
    gelos_free(tr->seg_ctx);
    gelos_free(tr->ctx);
    gelos_free(tr->ctx_mono);
    gelos_free(tr->mono);
    gelos_free(tr->map);
    gelos_free(tr->dmap);
    gelos_free(tr->vfloor);
    gelos_free(tr->rec);
    gelos_free(tr->gbuf);
    gelos_free(tr->seg_dmax);
    gelos_free(tr->own_mine);
    gelos_train_log_free(&tr->own_log);
    pthread_mutex_destroy(&tr->lock);
    gelos_free(t);
}

gelos_status gelos_trainer_new(gelos_trainer **out, const gelos_train_data *data,
                               const gelos_train_opts *o, gelos_diag *d)
{
    gelos_trainer *t = gelos_calloc(1, sizeof *t);
    trainer *tr;
    gelos_status st;

    *out = NULL;
    if (!t)
        return GELOS_ERR_NOMEM;
    tr = &t->tr;
    if (o)
        tr->o = *o;
    else
        gelos_train_opts_default(&tr->o);
    tr->data = data;
    tr->log = &tr->own_log;
    tr->S = tr->o.n_states;
    if (!(tr->o.mdl_factor > 0))
        tr->o.mdl_factor = gelos_train_mdl_default(data->stream);
    tr->dim = data->dim;
    if (pthread_mutex_init(&tr->lock, NULL) != 0) {
        gelos_free(t);
        return GELOS_ERR_NOMEM;
    }
    if (tr->S < 1 || tr->S > 32) {
        st = gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "%zu states: expected 1 to 32",
                            tr->S);
        goto fail;
    }
    if (tr->dim < 1 || tr->dim > 64 || data->n_windows < 1 ||
        data->n_windows > GELOS_VOICE_MAX_WINDOWS || tr->dim % data->n_windows) {
        st = gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                            "%zu features in %zu windows: expected 1 to 64 features, a "
                            "multiple of 1 to 3 windows",
                            tr->dim, data->n_windows);
        goto fail;
    }
    if (!data->qs) {
        st = gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "no question set");
        goto fail;
    }
    tr->rec_size = tr->S * (1 + 2 * tr->dim) + 3 * tr->S + 1;
    if ((st = index_data(tr, d)) != GELOS_OK)
        goto fail;
    st = GELOS_ERR_NOMEM;
    tr->map = gelos_mallocarray(tr->n_ctx * tr->S + 1, sizeof *tr->map);
    tr->dmap = gelos_mallocarray(tr->n_ctx + 1, sizeof *tr->dmap);
    tr->vfloor = gelos_calloc(tr->dim, sizeof *tr->vfloor);
    tr->rec = gelos_calloc(tr->n_seg * tr->rec_size + 1, sizeof *tr->rec);
    tr->gbuf = gelos_calloc(data->n_takes * (1 + 2 * tr->dim) + 1, sizeof *tr->gbuf);
    tr->seg_dmax = gelos_calloc(tr->n_seg * tr->S + 1, sizeof *tr->seg_dmax);
    if (!tr->map || !tr->dmap || !tr->vfloor || !tr->rec || !tr->gbuf || !tr->seg_dmax)
        goto fail;
    if (!tr->o.mine && tr->o.shard_count > 1) {
        if (tr->o.shard_index >= tr->o.shard_count) {
            st = gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "shard %zu of %zu",
                                tr->o.shard_index, tr->o.shard_count);
            goto fail;
        }
        if (!(tr->own_mine = gelos_calloc(data->n_takes + 1, 1)))
            goto fail;
        for (size_t i = 0; i < data->n_takes; i++)
            tr->own_mine[i] = i % tr->o.shard_count == tr->o.shard_index;
        tr->o.mine = tr->own_mine;
    }
    tr->log->n_frames = tr->n_frames;
    tr->log->n_labels = tr->n_seg;
    tr->log->n_contexts = tr->n_ctx;
    tr->log->n_classes = tr->n_mono;
    tr->phase = PH_GLOBAL;
    tr->iter = 1;
    tr->prev_ll = -INFINITY;
    tr->t_phase = now_s();
    *out = t;
    return GELOS_OK;
fail:
    gelos_trainer_free(t);
    return st;
}

int gelos_trainer_done(const gelos_trainer *t)
{
    return t->tr.phase == PH_DONE;
}

const char *gelos_trainer_pass(const gelos_trainer *t, unsigned *iter)
{
    if (iter)
        *iter = t->tr.iter;
    return phase_names[t->tr.phase];
}

double *gelos_trainer_records(gelos_trainer *t, size_t take, size_t *n)
{
    trainer *tr = &t->tr;
    if (take >= tr->data->n_takes || tr->phase == PH_DONE) {
        *n = 0;
        return NULL;
    }
    if (tr->phase == PH_GLOBAL) {
        *n = 1 + 2 * tr->dim;
        return tr->gbuf + take * *n;
    }
    *n = tr->data->takes[take].n_seg * tr->rec_size;
    return tr->rec + tr->seg_base[take] * tr->rec_size;
}

gelos_status gelos_trainer_accumulate(gelos_trainer *t, gelos_diag *d)
{
    trainer *tr = &t->tr;
    size_t n;
    double *buf;
    gelos_status st;
    if (tr->phase == PH_DONE)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "training is complete");
    if (tr->phase == PH_GLOBAL) {
        compute_global(tr);
        buf = tr->gbuf;
        n = tr->data->n_takes * (1 + 2 * tr->dim);
    } else {
        if ((st = compute(tr, phase_mode(tr->phase), d)) != GELOS_OK)
            return st;
        buf = tr->rec;
        n = tr->n_seg * tr->rec_size;
    }
    /* -0 as +0, so a sum with the other processes' zeros is the value itself */
    for (size_t i = 0; i < n; i++)
        if (buf[i] == 0)
            buf[i] = 0.0;
    if (tr->o.reduce && tr->o.reduce(tr->o.reduce_ud, buf, n))
        return gelos_diag_set(d, GELOS_ERR_IO, "", 0, 0, -1,
                              "summing the statistics of the other processes failed");
    return GELOS_OK;
}

gelos_status gelos_trainer_update(gelos_trainer *t, gelos_diag *d)
{
    return update_phase(&t->tr, d);
}

gelos_status gelos_trainer_result(gelos_trainer *t, gelos_voice *voice, gelos_train_log *log,
                                  gelos_diag *d)
{
    trainer *tr = &t->tr;
    gelos_status st;
    gelos_voice_init(voice);
    if (tr->phase != PH_DONE)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "training is not complete: next pass %s %u", phase_names[tr->phase],
                              tr->iter);
    if ((st = make_voice(tr, voice)) != GELOS_OK) {
        gelos_voice_free(voice);
        return st;
    }
    if (tr->o.heldout) {
        if ((st = gelos_voice_loglik(voice, tr->o.heldout, &tr->log->heldout_ll, d)) != GELOS_OK) {
            gelos_voice_free(voice);
            return st;
        }
        tr->log->has_heldout = 1;
    }
    if (log) {
        *log = tr->own_log;
        memset(&tr->own_log, 0, sizeof tr->own_log);
    }
    return GELOS_OK;
}

gelos_status gelos_train(const gelos_train_data *data, const gelos_train_opts *o,
                         gelos_voice *voice, gelos_train_log *log, gelos_diag *d)
{
    gelos_trainer *t;
    gelos_status st;
    gelos_voice_init(voice);
    if (log)
        memset(log, 0, sizeof *log);
    if ((st = gelos_trainer_new(&t, data, o, d)) != GELOS_OK)
        return st;
    while (st == GELOS_OK && !gelos_trainer_done(t))
        if ((st = gelos_trainer_accumulate(t, d)) == GELOS_OK)
            st = gelos_trainer_update(t, d);
    if (st == GELOS_OK)
        st = gelos_trainer_result(t, voice, log, d);
    gelos_trainer_free(t);
    return st;
}

gelos_status gelos_voice_loglik(const gelos_voice *v, const gelos_train_data *data,
                                double *ll_per_frame, gelos_diag *d)
{
    const gelos_vstream *vs;
    const size_t S = v->n_states;
    size_t dim, frames = 0;
    double *mean = NULL, *var = NULL, *e = NULL, total = 0;
    size_t dmax[64], cap = 0;
    gelos_status st = GELOS_OK;

    if (v->n_streams < 1 || S < 1 || S > 64)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "the voice has no stream");
    vs = &v->streams[0];
    dim = vs->vector_length * vs->n_windows;
    if (dim != data->dim)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "the voice has %zu features per frame, the data %zu", dim, data->dim);
    mean = gelos_mallocarray(S * dim, sizeof *mean);
    var = gelos_mallocarray(S * dim, sizeof *var);
    if (!mean || !var) {
        st = GELOS_ERR_NOMEM;
        goto done;
    }
    for (size_t i = 0; i < data->n_takes && st == GELOS_OK; i++) {
        const gelos_train_take *t = &data->takes[i];
        for (size_t k = 0; k < t->n_seg && st == GELOS_OK; k++) {
            const gelos_train_seg *sg = &t->seg[k];
            size_t L = sg->end - sg->start;
            int32_t dp = gelos_tree_lookup(&v->dur_tree, &v->questions, sg->full);
            double ll;
            if (L < S || dp < 0) {
                st = gelos_diag_set(d, GELOS_ERR_INVALID, t->name, sg->line, 0, -1,
                                    "take %s: label %zu (%s) cannot be scored", t->name, k + 1,
                                    sg->full);
                break;
            }
            for (size_t s = 0; s < S; s++) {
                int32_t p = gelos_tree_lookup(&vs->trees[s], &v->questions, sg->full);
                if (p < 0) {
                    st = GELOS_ERR_INVALID;
                    break;
                }
                memcpy(mean + s * dim, vs->pdf[s] + (size_t)p * 2 * dim, dim * sizeof *mean);
                memcpy(var + s * dim, vs->pdf[s] + (size_t)p * 2 * dim + dim, dim * sizeof *var);
            }
            if (st != GELOS_OK)
                break;
            if (S * L > cap) {
                gelos_free(e);
                if (!(e = gelos_mallocarray(S * L, sizeof *e))) {
                    st = GELOS_ERR_NOMEM;
                    break;
                }
                cap = S * L;
            }
            label_dmax(v->dur_pdf + (size_t)dp * 2 * S, v->dur_pdf + (size_t)dp * 2 * S + S, S, L,
                       dmax);
            gelos_hsmm_log_gauss(mean, var, S, dim, t->obs + sg->start * dim, dim, L, e);
            st = gelos_hsmm_segment_fb(e, S, L, v->dur_pdf + (size_t)dp * 2 * S,
                                       v->dur_pdf + (size_t)dp * 2 * S + S, dmax, NULL, NULL, 0,
                                       &ll);
            if (st != GELOS_OK) {
                gelos_diag_set(d, st, t->name, sg->line, 0, -1,
                               "take %s: label %zu (%s) has no finite likelihood", t->name, k + 1,
                               sg->full);
                break;
            }
            total += ll;
            frames += L;
        }
    }
    if (st == GELOS_OK)
        *ll_per_frame = frames ? total / (double)frames : 0;
done:
    gelos_free(mean);
    gelos_free(var);
    gelos_free(e);
    return st;
}
