/* Decision-tree clustering by the minimum description length criterion
 * (Shinoda and Watanabe 2000), the criterion of HTS's HHEd (TB with -m, the
 * factor -a). Contract and formulas in gelos_hsmm.h.
 *
 * Every label is matched against every question once, into a bitmap of
 * items x questions. A node owns a contiguous run of a permutation of the
 * items; splitting it partitions that run stably (NO first), so the items
 * of every node stay in increasing order and every sum is taken in the
 * same order whatever the tree. A node is evaluated once, when it is made:
 * one pass over its items adds each item's statistics to the YES
 * accumulator of each question it matches (the NO side is the node's total
 * minus that), so the cost is the number of matches, not items x
 * questions.
 *
 * Two questions that cut a node's items the same way (the same YES set,
 * or YES and NO swapped, as "C-a" and "C-not-a") have the same gain, but
 * the subtraction would make them differ in the last bits, and the tie
 * would go to whichever roundoff favours. So each node recognises them (a
 * sum of per-item random keys over each YES set, confirmed item by item)
 * and only the lower question of the two is weighed.
 *
 * Whether a leaf splits depends only on its own items and the threshold,
 * so the best-first order changes neither the tree nor its numbering; it
 * is there so that a limit on the leaves, should one come, keeps the
 * strongest splits. */
#include <math.h>
#include <string.h>

#include "gelos_hsmm.h"

#define LN_2PI 1.8378770664093454836

typedef struct cnode {
    int32_t question; /* -1 while a leaf */
    int32_t no, yes;
    size_t begin, end; /* items perm[begin .. end) */
    int32_t best_q;    /* the split that passes, -1 when none */
    double gain;
} cnode;

typedef struct grower {
    size_t n, dim, nq, words, stride; /* stride: 2 dim + 1 doubles of statistics */
    const double *occ, *sum, *sumsq, *floor;
    const uint64_t *match; /* [n][words], bit q of item i: labels[i] matches question q */
    double min_occ, threshold;
    size_t *perm, *tmp;
    cnode *nodes;
    size_t n_nodes;
    double *acc;    /* [nq + 1][stride]: occ, sum, sumsq of the YES items; last: the node's */
    size_t *count;  /* [nq + 1] items of positive occupancy in the same */
    uint64_t *key;  /* [nq + 1] sums of their item keys, then each cut's canonical key */
    int32_t *table; /* [table_mask + 1] questions by cut key, -1: empty */
    size_t table_mask;
    size_t *heap, n_heap;
} grower;

void gelos_cluster_opts_default(gelos_cluster_opts *o)
{
    o->mdl_factor = 1.0;
    o->min_occ = 10.0;
}

static int has_match(const grower *g, size_t i, size_t q)
{
    return (int)((g->match[i * g->words + q / 64] >> (q % 64)) & 1u);
}

static unsigned lowest_bit(uint64_t w)
{
#if defined(__GNUC__)
    return (unsigned)__builtin_ctzll(w);
#else
    unsigned b = 0;
    while (!(w & 1u)) {
        w >>= 1;
        b++;
    }
    return b;
#endif
}

/* A fixed pseudo-random key per item (splitmix64's finaliser). */
static uint64_t item_key(size_t i)
{
    uint64_t z = (uint64_t)i + 0x9e3779b97f4a7c15u;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
    return z ^ (z >> 31);
}

/* 1 when questions a and b cut node x's weighing items alike, either way round. */
static int same_cut(const grower *g, const cnode *x, size_t a, size_t b)
{
    size_t idx;
    int same = 1, swapped = 1;
    for (idx = x->begin; idx < x->end && (same || swapped); idx++) {
        size_t i = g->perm[idx];
        if (!(g->occ[i] > 0))
            continue;
        if (has_match(g, i, a) == has_match(g, i, b))
            swapped = 0;
        else
            same = 0;
    }
    return same || swapped;
}

/* The lower question already seen that cuts node x as q does, or -1 (and
 * q is recorded). */
static int32_t earlier_cut(grower *g, const cnode *x, size_t q)
{
    uint64_t k = g->key[q], c = g->key[g->nq] - k;
    size_t slot;
    if (c < k)
        k = c;
    g->key[q] = k;
    for (slot = (size_t)item_key((size_t)k) & g->table_mask; g->table[slot] >= 0;
         slot = (slot + 1) & g->table_mask) {
        size_t p = (size_t)g->table[slot];
        if (g->key[p] == k && same_cut(g, x, p, q))
            return (int32_t)p;
    }
    g->table[slot] = (int32_t)q;
    return -1;
}

/* Item i's occupancy, sums and sums of squares added into s[stride]. */
static void stat_add(const grower *g, double *s, size_t i)
{
    const double *a = g->sum + i * g->dim, *b = g->sumsq + i * g->dim;
    size_t k;
    s[0] += g->occ[i];
    for (k = 0; k < g->dim; k++) {
        s[1 + k] += a[k];
        s[1 + g->dim + k] += b[k];
    }
}

/* sum_k ln var_k of the statistics p - m (m may be NULL), var_k the
 * maximum-likelihood variance raised to floor[k]; occ > 0. */
static double stat_log_det(const grower *g, const double *p, const double *m)
{
    size_t k, dim = g->dim;
    double occ = p[0] - (m ? m[0] : 0), ld = 0;
    for (k = 0; k < dim; k++) {
        double mu = (p[1 + k] - (m ? m[1 + k] : 0)) / occ;
        double v = (p[1 + dim + k] - (m ? m[1 + dim + k] : 0)) / occ - mu * mu;
        if (!(v >= g->floor[k]))
            v = g->floor[k];
        ld += log(v);
    }
    return ld;
}

static double log_lik(const grower *g, double occ, double log_det)
{
    return -0.5 * occ * ((double)g->dim * (LN_2PI + 1.0) + log_det);
}

/* The best question for node x: the highest gain among those leaving
 * each side an item of positive occupancy and at least min_occ, the lower
 * index on a tie; kept when it beats the threshold. */
static void evaluate(grower *g, cnode *x)
{
    double *tot = g->acc + g->nq * g->stride, best = -HUGE_VAL, parent;
    size_t idx, q, w, n_pos;
    int32_t best_q = -1;
    memset(g->acc, 0, (g->nq + 1) * g->stride * sizeof *g->acc);
    memset(g->count, 0, (g->nq + 1) * sizeof *g->count);
    memset(g->key, 0, (g->nq + 1) * sizeof *g->key);
    for (idx = x->begin; idx < x->end; idx++) {
        size_t i = g->perm[idx];
        const uint64_t *row = g->match + i * g->words;
        uint64_t key = item_key(i);
        if (!(g->occ[i] > 0))
            continue;
        stat_add(g, tot, i);
        g->count[g->nq]++;
        g->key[g->nq] += key;
        for (w = 0; w < g->words; w++) {
            uint64_t bits = row[w];
            while (bits) {
                q = w * 64 + lowest_bit(bits);
                stat_add(g, g->acc + q * g->stride, i);
                g->count[q]++;
                g->key[q] += key;
                bits &= bits - 1;
            }
        }
    }
    x->best_q = -1;
    n_pos = g->count[g->nq];
    if (n_pos < 2)
        return;
    memset(g->table, 0xff, (g->table_mask + 1) * sizeof *g->table);
    parent = tot[0] * stat_log_det(g, tot, NULL);
    for (q = 0; q < g->nq; q++) {
        const double *yes = g->acc + q * g->stride;
        double occ_yes = yes[0], occ_no = tot[0] - yes[0], gain;
        if (g->count[q] == 0 || g->count[q] == n_pos || earlier_cut(g, x, q) >= 0 ||
            occ_yes < g->min_occ || occ_no < g->min_occ)
            continue;
        gain = 0.5 * (parent -
                      (occ_yes * stat_log_det(g, yes, NULL) + occ_no * stat_log_det(g, tot, yes)));
        if (gain > best) {
            best = gain;
            best_q = (int32_t)q;
        }
    }
    if (best_q >= 0 && best > g->threshold) {
        x->best_q = best_q;
        x->gain = best;
    }
}

/* Heap order: the higher gain first, the lower node on a tie. */
static int heap_before(const grower *g, size_t a, size_t b)
{
    const cnode *x = g->nodes + a, *y = g->nodes + b;
    return x->gain > y->gain || (x->gain == y->gain && a < b);
}

static void heap_push(grower *g, size_t node)
{
    size_t c = g->n_heap++;
    g->heap[c] = node;
    while (c > 0) {
        size_t p = (c - 1) / 2, t;
        if (!heap_before(g, g->heap[c], g->heap[p]))
            break;
        t = g->heap[p];
        g->heap[p] = g->heap[c];
        g->heap[c] = t;
        c = p;
    }
}

static size_t heap_pop(grower *g)
{
    size_t top = g->heap[0], p = 0;
    g->heap[0] = g->heap[--g->n_heap];
    for (;;) {
        size_t l = 2 * p + 1, r = l + 1, m = p, t;
        if (l < g->n_heap && heap_before(g, g->heap[l], g->heap[m]))
            m = l;
        if (r < g->n_heap && heap_before(g, g->heap[r], g->heap[m]))
            m = r;
        if (m == p)
            break;
        t = g->heap[p];
        g->heap[p] = g->heap[m];
        g->heap[m] = t;
        p = m;
    }
    return top;
}

static size_t new_node(grower *g, size_t begin, size_t end)
{
    cnode *x = g->nodes + g->n_nodes;
    x->question = x->no = x->yes = x->best_q = -1;
    x->begin = begin;
    x->end = end;
    x->gain = 0;
    return g->n_nodes++;
}

/* Split node `id` by its best question into NO and YES children (in that
 * order in perm) and queue those that can split in turn. */
static void split(grower *g, size_t id)
{
    size_t q = (size_t)g->nodes[id].best_q, b = g->nodes[id].begin, e = g->nodes[id].end;
    size_t idx, w = b, ny = 0, no, yes;
    for (idx = b; idx < e; idx++) {
        size_t i = g->perm[idx];
        if (has_match(g, i, q))
            g->tmp[ny++] = i;
        else
            g->perm[w++] = i;
    }
    memcpy(g->perm + w, g->tmp, ny * sizeof *g->tmp);
    no = new_node(g, b, w);
    yes = new_node(g, w, e);
    g->nodes[id].question = (int32_t)q;
    g->nodes[id].no = (int32_t)no;
    g->nodes[id].yes = (int32_t)yes;
    evaluate(g, g->nodes + no);
    if (g->nodes[no].best_q >= 0)
        heap_push(g, no);
    evaluate(g, g->nodes + yes);
    if (g->nodes[yes].best_q >= 0)
        heap_push(g, yes);
}

static gelos_status check_input(const char *const *labels, size_t n, size_t dim, const double *occ,
                                const double *sum, const double *sumsq, const double *floor,
                                const gelos_cluster_opts *o, double *occ_root, gelos_diag *d)
{
    size_t i, k;
    double tot = 0;
    if (n == 0 || dim == 0)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "clustering %zu items of dimension %zu", n, dim);
    if (n > (size_t)INT32_MAX / 2)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "clustering %zu items: a tree holds at most %d", n, INT32_MAX / 2);
    if (!(o->mdl_factor >= 0) || isinf(o->mdl_factor) || !(o->min_occ >= 0) || isinf(o->min_occ))
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "clustering: MDL factor %g and least leaf occupancy %g, expected "
                              "finite and not negative",
                              o->mdl_factor, o->min_occ);
    for (k = 0; k < dim; k++)
        if (!(floor[k] > 0) || isinf(floor[k]))
            return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                  "clustering: variance floor %g of dimension %zu, expected "
                                  "positive and finite",
                                  floor[k], k + 1);
    for (i = 0; i < n; i++) {
        if (!labels[i])
            return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                  "clustering: item %zu has no label", i);
        if (!(occ[i] >= 0) || isinf(occ[i]))
            return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                  "clustering: item %zu (%s) has occupancy %g, expected finite "
                                  "and not negative",
                                  i, labels[i], occ[i]);
        for (k = 0; k < dim; k++)
            if (!isfinite(sum[i * dim + k]) || !isfinite(sumsq[i * dim + k]))
                return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                      "clustering: item %zu (%s), dimension %zu: sum %g, sum of "
                                      "squares %g, expected finite",
                                      i, labels[i], k + 1, sum[i * dim + k], sumsq[i * dim + k]);
        tot += occ[i];
    }
    if (!(tot > 0) || isinf(tot))
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "clustering: the %zu items have a total occupancy of %g", n, tot);
    *occ_root = tot;
    return GELOS_OK;
}

/* The work tree as the caller's: nodes in depth-first order, NO before
 * YES, leaves numbered in that order; each item's leaf into leaf_of. */
static gelos_status emit(grower *g, gelos_tree *tree, int32_t *leaf_of)
{
    size_t *stack = NULL, top = 0, next = 0, x, idx;
    int32_t *map = NULL, pdf = 0;
    gelos_tree_node *out = NULL;
    gelos_status st = GELOS_ERR_NOMEM;
    if (!(stack = gelos_mallocarray(g->n_nodes, sizeof *stack)) ||
        !(map = gelos_mallocarray(g->n_nodes, sizeof *map)) ||
        !(out = gelos_mallocarray(g->n_nodes, sizeof *out)))
        goto fail;
    stack[top++] = 0;
    while (top > 0) {
        cnode *c = g->nodes + stack[--top];
        map[c - g->nodes] = (int32_t)next++;
        if (c->question >= 0) {
            stack[top++] = (size_t)c->yes;
            stack[top++] = (size_t)c->no;
        }
    }
    for (x = 0; x < g->n_nodes; x++) {
        const cnode *c = g->nodes + x;
        gelos_tree_node *t = out + map[x];
        t->question = c->question;
        t->no = c->question >= 0 ? map[c->no] : -1;
        t->yes = c->question >= 0 ? map[c->yes] : -1;
        t->pdf = -1;
    }
    /* pdfs in the order of the output nodes, which is depth first */
    for (x = 0; x < g->n_nodes; x++)
        stack[map[x]] = x;
    for (next = 0; next < g->n_nodes; next++) {
        const cnode *c = g->nodes + stack[next];
        if (c->question >= 0)
            continue;
        out[next].pdf = pdf;
        for (idx = c->begin; idx < c->end; idx++)
            leaf_of[g->perm[idx]] = pdf;
        pdf++;
    }
    tree->nodes = out;
    tree->n_nodes = g->n_nodes;
    tree->n_pdfs = (size_t)pdf;
    out = NULL;
    st = GELOS_OK;
fail:
    gelos_free(stack);
    gelos_free(map);
    gelos_free(out);
    return st;
}

/* Log-likelihoods of the root and of the leaves, from sums over their
 * items (not from the differences used while growing). */
static void fill_info(grower *g, double occ_root, gelos_cluster_info *info)
{
    double *s = g->acc;
    size_t x, idx, i;
    info->occ_root = occ_root;
    info->log_lik = 0;
    info->n_leaves = 0;
    memset(s, 0, g->stride * sizeof *s);
    for (i = 0; i < g->n; i++)
        if (g->occ[i] > 0)
            stat_add(g, s, i);
    info->log_lik_root = log_lik(g, s[0], stat_log_det(g, s, NULL));
    for (x = 0; x < g->n_nodes; x++) {
        const cnode *c = g->nodes + x;
        if (c->question >= 0)
            continue;
        memset(s, 0, g->stride * sizeof *s);
        for (idx = c->begin; idx < c->end; idx++)
            if (g->occ[g->perm[idx]] > 0)
                stat_add(g, s, g->perm[idx]);
        info->log_lik += log_lik(g, s[0], stat_log_det(g, s, NULL));
        info->n_leaves++;
    }
}

gelos_status gelos_cluster_tree(const char *const *labels, size_t n, size_t dim, const double *occ,
                                const double *sum, const double *sumsq, const double *floor,
                                const gelos_hts_qset *qs, const gelos_cluster_opts *o,
                                gelos_tree *tree, int32_t *leaf_of, gelos_cluster_info *info,
                                gelos_diag *d)
{
    gelos_cluster_opts def;
    grower g;
    uint64_t *match = NULL;
    double occ_root = 0;
    size_t i, q, cells;
    gelos_status st;
    memset(&g, 0, sizeof g);
    tree->n_nodes = 0;
    tree->nodes = NULL;
    tree->n_pdfs = 0;
    if (!o) {
        gelos_cluster_opts_default(&def);
        o = &def;
    }
    if ((st = check_input(labels, n, dim, occ, sum, sumsq, floor, o, &occ_root, d)) != GELOS_OK)
        return st;
    if (qs && qs->n > (size_t)INT32_MAX / 4) {
        st = gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                            "clustering with %zu questions: a tree asks at most %d", qs->n,
                            INT32_MAX / 4);
        goto done;
    }
    g.n = n;
    g.dim = dim;
    g.nq = qs ? qs->n : 0;
    g.words = (g.nq + 63) / 64;
    g.stride = 2 * dim + 1;
    g.occ = occ;
    g.sum = sum;
    g.sumsq = sumsq;
    g.floor = floor;
    g.min_occ = o->min_occ;
    g.threshold = o->mdl_factor * 2.0 * (double)dim * log(occ_root);
    /* at most half full: a power of two of at least 2 nq slots */
    for (g.table_mask = 1; g.table_mask < 2 * g.nq && g.table_mask < SIZE_MAX / 4;)
        g.table_mask *= 2;
    g.table_mask--;
    if (dim > (SIZE_MAX - 1) / 2 || gelos_mul_overflow(g.nq + 1, g.stride, &cells) ||
        gelos_mul_overflow(n, g.words ? g.words : 1, &i)) {
        st = gelos_diag_set(d, GELOS_ERR_OVERFLOW, "", 0, 0, -1,
                            "clustering %zu items x %zu questions of dimension %zu: too large", n,
                            g.nq, dim);
        goto done;
    }
    if (!(match = gelos_calloc(i, sizeof *match)) ||
        !(g.perm = gelos_mallocarray(n, sizeof *g.perm)) ||
        !(g.tmp = gelos_mallocarray(n, sizeof *g.tmp)) ||
        !(g.nodes = gelos_mallocarray(2 * n - 1, sizeof *g.nodes)) ||
        !(g.acc = gelos_mallocarray(cells, sizeof *g.acc)) ||
        !(g.count = gelos_mallocarray(g.nq + 1, sizeof *g.count)) ||
        !(g.key = gelos_mallocarray(g.nq + 1, sizeof *g.key)) ||
        !(g.table = gelos_mallocarray(g.table_mask + 1, sizeof *g.table)) ||
        !(g.heap = gelos_mallocarray(n, sizeof *g.heap))) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1,
                            "clustering %zu items x %zu questions: out of memory", n, g.nq);
        goto done;
    }
    for (i = 0; i < n; i++) {
        for (q = 0; q < g.nq; q++)
            if (gelos_hts_question_match(&qs->q[q], labels[i]))
                match[i * g.words + q / 64] |= (uint64_t)1 << (q % 64);
        g.perm[i] = i;
    }
    g.match = match;
    new_node(&g, 0, n);
    evaluate(&g, g.nodes);
    if (g.nodes[0].best_q >= 0)
        heap_push(&g, 0);
    while (g.n_heap > 0)
        split(&g, heap_pop(&g));
    if ((st = emit(&g, tree, leaf_of)) != GELOS_OK) {
        st = gelos_diag_set(d, st, "", 0, 0, -1,
                            "clustering: out of memory for the tree of %zu "
                            "nodes",
                            g.n_nodes);
        goto done;
    }
    if (info)
        fill_info(&g, occ_root, info);
done:
    gelos_free(match);
    gelos_free(g.perm);
    gelos_free(g.tmp);
    gelos_free(g.nodes);
    gelos_free(g.acc);
    gelos_free(g.count);
    gelos_free(g.key);
    gelos_free(g.table);
    gelos_free(g.heap);
    return st;
}
