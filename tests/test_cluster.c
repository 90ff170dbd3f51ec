/* hmm/cluster.c and io/tree.c: MDL decision trees on context statistics
 * made here from seeded Gaussian samples, with splits planted on known
 * questions. `test_cluster --numpy` instead checks the trees and their
 * log-likelihoods against tests/cluster_check.py, an independent grower in
 * numpy (exit 77 without it). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>

#include "gelos_hsmm.h"
#include "testutil.h"

#define MAX_F 12
#define MAX_DIM 32
#define TWO_PI 6.283185307179586477

#if defined(__SANITIZE_ADDRESS__)
#define SLOWER 10.0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SLOWER 10.0
#endif
#endif
#ifndef SLOWER
#define SLOWER 1.0
#endif

/* ---- seeded data ---------------------------------------------------------- */

typedef struct rng {
    uint64_t s;
    int have;
    double spare;
} rng;

static uint64_t rng_next(rng *r)
{
    uint64_t z = (r->s += 0x9e3779b97f4a7c15u);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
    return z ^ (z >> 31);
}

static double rng_unif(rng *r)
{
    return ((double)(rng_next(r) >> 11) + 0.5) / 9007199254740992.0;
}

static double rng_gauss(rng *r)
{
    double u, v;
    if (r->have) {
        r->have = 0;
        return r->spare;
    }
    u = rng_unif(r);
    v = rng_unif(r);
    r->spare = sqrt(-2 * log(u)) * sin(TWO_PI * v);
    r->have = 1;
    return sqrt(-2 * log(u)) * cos(TWO_PI * v);
}

/* A planted effect: items whose factor f is v (le: at most v) have their
 * mean moved by `shift` in every dimension. */
typedef struct effect {
    int f, v, le;
    double shift;
} effect;

/* n items with F factors of V values each; label "/f0=3/f1=0/.../"; the
 * questions "f<k>=<v>" and "f<k><=<v>", in that order per factor. */
typedef struct dataset {
    size_t n, dim, F, V;
    int *ctx; /* [n][F] */
    char **labels;
    double *occ, *sum, *sumsq;
    double floor[MAX_DIM];
    gelos_hts_qset qs;
} dataset;

static size_t q_eq(const dataset *s, size_t f, size_t v)
{
    return f * (2 * s->V - 1) + v;
}

static size_t q_le(const dataset *s, size_t f, size_t v)
{
    return f * (2 * s->V - 1) + s->V + v;
}

static int effect_holds(const dataset *s, size_t i, const effect *e)
{
    int c;
    if ((size_t)e->f >= s->F)
        return 0;
    c = s->ctx[i * s->F + (size_t)e->f];
    return e->le ? c <= e->v : c == e->v;
}

/* occupancies drawn in [occ_lo, occ_hi] frames (every zero_every-th item
 * gets 0 when zero_every > 0), one unit-variance sample per frame. */
static void make_set(dataset *s, size_t n, size_t F, size_t V, size_t dim, uint64_t seed,
                     const effect *eff, size_t n_eff, int occ_lo, int occ_hi, size_t zero_every)
{
    rng r = {seed, 0, 0};
    size_t i, f, v, k, e;
    char buf[256], pat[MAX_F][48]; /* two numbers of up to 20 digits */
    const char *pp[MAX_F];
    memset(s, 0, sizeof *s);
    s->n = n;
    s->dim = dim;
    s->F = F;
    s->V = V;
    s->ctx = malloc(n * F * sizeof *s->ctx);
    s->labels = malloc(n * sizeof *s->labels);
    s->occ = malloc(n * sizeof *s->occ);
    s->sum = calloc(n * dim, sizeof *s->sum);
    s->sumsq = calloc(n * dim, sizeof *s->sumsq);
    for (k = 0; k < dim; k++)
        s->floor[k] = 1e-4;
    for (i = 0; i < n; i++) {
        size_t len = 0;
        double mean = 0;
        int m, t;
        for (f = 0; f < F; f++) {
            s->ctx[i * F + f] = (int)(rng_next(&r) % V);
            len += (size_t)snprintf(buf + len, sizeof buf - len, "/f%zu=%d", f, s->ctx[i * F + f]);
        }
        snprintf(buf + len, sizeof buf - len, "/");
        s->labels[i] = strdup(buf);
        for (e = 0; e < n_eff; e++)
            if (effect_holds(s, i, eff + e))
                mean += eff[e].shift;
        m = occ_lo + (int)(rng_next(&r) % (uint64_t)(occ_hi - occ_lo + 1));
        if (zero_every && i % zero_every == zero_every - 1)
            m = 0;
        s->occ[i] = m;
        for (t = 0; t < m; t++)
            for (k = 0; k < dim; k++) {
                double o = mean + rng_gauss(&r);
                s->sum[i * dim + k] += o;
                s->sumsq[i * dim + k] += o * o;
            }
    }
    gelos_hts_qset_init(&s->qs);
    for (f = 0; f < F; f++) {
        for (v = 0; v < V; v++) {
            snprintf(buf, sizeof buf, "f%zu=%zu", f, v);
            snprintf(pat[0], sizeof pat[0], "*/f%zu=%zu/*", f, v);
            pp[0] = pat[0];
            CHECK(gelos_hts_qset_add(&s->qs, buf, pp, 1) == GELOS_OK);
        }
        for (v = 0; v + 1 < V; v++) {
            snprintf(buf, sizeof buf, "f%zu<=%zu", f, v);
            for (k = 0; k <= v; k++) {
                snprintf(pat[k], sizeof pat[k], "*/f%zu=%zu/*", f, k);
                pp[k] = pat[k];
            }
            CHECK(gelos_hts_qset_add(&s->qs, buf, pp, v + 1) == GELOS_OK);
        }
    }
    CHECK(s->qs.n == F * (2 * V - 1));
}

static void free_set(dataset *s)
{
    size_t i;
    for (i = 0; i < s->n; i++)
        free(s->labels[i]);
    free(s->labels);
    free(s->ctx);
    free(s->occ);
    free(s->sum);
    free(s->sumsq);
    gelos_hts_qset_free(&s->qs);
}

static gelos_status grow(const dataset *s, double mdl, double min_occ, gelos_tree *t,
                         int32_t *leaf_of, gelos_cluster_info *info, gelos_diag *d)
{
    gelos_cluster_opts o;
    gelos_cluster_opts_default(&o);
    o.mdl_factor = mdl;
    o.min_occ = min_occ;
    return gelos_cluster_tree((const char *const *)s->labels, s->n, s->dim, s->occ, s->sum,
                              s->sumsq, s->floor, &s->qs, &o, t, leaf_of, info, d);
}

/* ---- an independent evaluation of the same formulas ----------------------- */

/* Log-likelihood of the items with `sel` set (all when sel is NULL), by
 * direct sums: -1/2 occ (sum_k ln(2 pi var_k) + dim). */
static double ref_log_lik(const dataset *s, const unsigned char *sel, double *occ_out)
{
    double occ = 0, a[MAX_DIM] = {0}, b[MAX_DIM] = {0}, ll = 0;
    size_t i, k;
    for (i = 0; i < s->n; i++) {
        if (sel && !sel[i])
            continue;
        occ += s->occ[i];
        for (k = 0; k < s->dim; k++) {
            a[k] += s->sum[i * s->dim + k];
            b[k] += s->sumsq[i * s->dim + k];
        }
    }
    for (k = 0; k < s->dim; k++) {
        double mu = a[k] / occ, v = b[k] / occ - mu * mu;
        if (v < s->floor[k])
            v = s->floor[k];
        ll += log(TWO_PI * v) + 1;
    }
    if (occ_out)
        *occ_out = occ;
    return -0.5 * occ * ll;
}

static size_t count_leaves(const gelos_tree *t)
{
    size_t x, n = 0;
    for (x = 0; x < t->n_nodes; x++)
        n += t->nodes[x].question == -1;
    return n;
}

/* Every node reached once, leaves numbered 0.. in depth-first order with
 * NO before YES, which is the order of nodes[] itself. */
static int tree_is_canonical(const gelos_tree *t)
{
    size_t x;
    int32_t pdf = 0;
    int32_t *stack = malloc(t->n_nodes * sizeof *stack);
    size_t top = 0, seen = 0;
    int ok = 1;
    stack[top++] = 0;
    while (top > 0 && ok) {
        const gelos_tree_node *c;
        x = (size_t)stack[--top];
        ok = x == seen++;
        c = t->nodes + x;
        if (c->question == -1) {
            ok = ok && c->pdf == pdf++;
        } else {
            ok = ok && c->no == (int32_t)(x + 1) && c->yes > c->no;
            stack[top++] = c->yes;
            stack[top++] = c->no;
        }
    }
    free(stack);
    return ok && seen == t->n_nodes && (size_t)pdf == t->n_pdfs;
}

/* ---- the cases ------------------------------------------------------------ */

static void test_planted_split(void)
{
    const effect e = {2, 3, 0, 1.5};
    dataset s;
    gelos_tree t;
    gelos_cluster_info info;
    gelos_diag d;
    int32_t *leaf = NULL;
    size_t i, wrong = 0, q;
    gelos_diag_init(&d);
    make_set(&s, 600, 8, 5, 3, 101, &e, 1, 5, 40, 0);
    q = q_eq(&s, 2, 3);
    leaf = malloc(s.n * sizeof *leaf);
    CHECK_OK(grow(&s, 1.0, 10, &t, leaf, &info, &d), &d);
    CHECK_MSG(t.n_nodes == 3 && t.n_pdfs == 2 && info.n_leaves == 2,
              "%zu nodes, %zu pdfs: expected one split", t.n_nodes, t.n_pdfs);
    if (t.n_nodes == 3) {
        CHECK_MSG(t.nodes[0].question == (int32_t)q, "split on %d, planted on %zu",
                  t.nodes[0].question, q);
        CHECK(t.nodes[0].no == 1 && t.nodes[0].yes == 2);
        CHECK(t.nodes[1].question == -1 && t.nodes[1].pdf == 0);
        CHECK(t.nodes[2].question == -1 && t.nodes[2].pdf == 1);
    }
    for (i = 0; i < s.n; i++)
        wrong += leaf[i] != (effect_holds(&s, i, &e) ? 1 : 0);
    CHECK_MSG(wrong == 0, "%zu items in the wrong leaf", wrong);
    CHECK(info.log_lik > info.log_lik_root);
    printf("planted split: question %d of %zu, gain %.1f nats over a threshold of %.1f\n",
           t.n_nodes ? t.nodes[0].question : -1, s.qs.n, info.log_lik - info.log_lik_root,
           2.0 * 3 * log(info.occ_root));
    gelos_tree_free(&t);
    free(leaf);
    free_set(&s);
}

/* Questions that cut the items alike tie exactly, and the lower wins:
 * "f4=4" over its complement "f4<=3", "f1=0" over the same set "f1<=0",
 * whatever the roundoff of each seed's sums. */
static void test_ties(void)
{
    const effect planted[2] = {{4, 4, 0, 1.5}, {1, 0, 1, 1.5}};
    size_t seed, j, wrong = 0, runs = 0;
    for (j = 0; j < 2; j++)
        for (seed = 0; seed < 12; seed++) {
            dataset s;
            gelos_tree t;
            gelos_diag d;
            int32_t *leaf;
            size_t lower, upper, i, misplaced = 0;
            gelos_diag_init(&d);
            make_set(&s, 400, 6, 5, 3, 1000 + seed, planted + j, 1, 3, 30, 0);
            lower = j == 0 ? q_eq(&s, 4, 4) : q_eq(&s, 1, 0);
            upper = j == 0 ? q_le(&s, 4, 3) : q_le(&s, 1, 0);
            CHECK(lower < upper);
            leaf = malloc(s.n * sizeof *leaf);
            CHECK_OK(grow(&s, 1.0, 10, &t, leaf, NULL, &d), &d);
            for (i = 0; i < s.n; i++)
                misplaced += leaf[i] != (effect_holds(&s, i, planted + j) ? 1 : 0);
            wrong += t.n_nodes != 3 || t.nodes[0].question != (int32_t)lower || misplaced;
            runs++;
            gelos_tree_free(&t);
            free(leaf);
            free_set(&s);
        }
    CHECK_MSG(wrong == 0, "%zu of %zu trees split on another question than the lowest", wrong,
              runs);
    printf("ties: %zu of %zu trees split on the lowest of two equal questions\n", runs - wrong,
           runs);
}

static const effect several[] = {
    {0, 1, 0, 2.0}, {1, 1, 1, 0.8}, {3, 4, 0, 0.35}, {5, 2, 1, 0.15}, {6, 0, 0, 0.08},
};

static void test_mdl_factor(void)
{
    const double factors[] = {0.5, 1, 2, 4};
    size_t leaves[4], i, j;
    dataset s;
    gelos_diag d;
    int32_t *leaf, *leaf2;
    gelos_tree t, t2;
    gelos_diag_init(&d);
    make_set(&s, 2000, 8, 5, 2, 202, several, 5, 5, 40, 0);
    leaf = malloc(s.n * sizeof *leaf);
    leaf2 = malloc(s.n * sizeof *leaf2);
    for (i = 0; i < 4; i++) {
        gelos_cluster_info info;
        CHECK_OK(grow(&s, factors[i], 10, &t, leaf, &info, &d), &d);
        leaves[i] = t.n_pdfs;
        CHECK(count_leaves(&t) == t.n_pdfs && info.n_leaves == t.n_pdfs);
        CHECK(tree_is_canonical(&t));
        /* the same input gives the same tree */
        CHECK_OK(grow(&s, factors[i], 10, &t2, leaf2, NULL, &d), &d);
        CHECK(t2.n_nodes == t.n_nodes &&
              memcmp(t.nodes, t2.nodes, t.n_nodes * sizeof *t.nodes) == 0 &&
              memcmp(leaf, leaf2, s.n * sizeof *leaf) == 0);
        gelos_tree_free(&t);
        gelos_tree_free(&t2);
    }
    printf("leaves for MDL factors 0.5, 1, 2, 4: %zu %zu %zu %zu\n", leaves[0], leaves[1],
           leaves[2], leaves[3]);
    for (j = 1; j < 4; j++)
        CHECK_MSG(leaves[j] <= leaves[j - 1], "factor %g: %zu leaves, factor %g: %zu",
                  factors[j - 1], leaves[j - 1], factors[j], leaves[j]);
    CHECK(leaves[3] < leaves[0]);
    CHECK(leaves[3] >= 2);
    free(leaf);
    free(leaf2);
    free_set(&s);
}

static void test_min_occ(void)
{
    const double mins[] = {0, 20, 100, 400, 1500};
    size_t first = 0, last = 0, i, k;
    dataset s;
    gelos_diag d;
    int32_t *leaf;
    gelos_tree t;
    gelos_diag_init(&d);
    /* every 7th item has no occupancy: it follows the questions */
    make_set(&s, 1500, 8, 5, 2, 303, several, 5, 1, 30, 7);
    leaf = malloc(s.n * sizeof *leaf);
    for (k = 0; k < 5; k++) {
        double *occ, least = HUGE_VAL;
        CHECK_OK(grow(&s, 0, mins[k], &t, leaf, NULL, &d), &d);
        occ = calloc(t.n_pdfs, sizeof *occ);
        for (i = 0; i < s.n; i++)
            if (leaf[i] >= 0 && (size_t)leaf[i] < t.n_pdfs)
                occ[leaf[i]] += s.occ[i];
            else
                CHECK_MSG(0, "item %zu in leaf %d of %zu", i, leaf[i], t.n_pdfs);
        for (i = 0; i < t.n_pdfs; i++)
            if (occ[i] < least)
                least = occ[i];
        CHECK_MSG(least >= mins[k] && least > 0, "min_occ %g: a leaf of %g", mins[k], least);
        printf("min_occ %g: %zu leaves, the least has %g frames\n", mins[k], t.n_pdfs, least);
        if (k == 0)
            first = t.n_pdfs;
        last = t.n_pdfs;
        free(occ);
        gelos_tree_free(&t);
    }
    CHECK(last < first);
    free(leaf);
    free_set(&s);
}

/* Every question at the root, from direct sums of each side: the tree's
 * first question is the argmax (lower index on a tie), and the
 * log-likelihoods of info are those of the root and of the leaves. */
static void test_brute_force(void)
{
    dataset s;
    gelos_diag d;
    gelos_tree t;
    gelos_cluster_info info;
    int32_t *leaf;
    unsigned char *sel;
    double ll_root, occ_root, best = -HUGE_VAL, ll_leaves = 0;
    size_t q, i, best_q = 0, leaf_i;
    const double min_occ = 10;
    gelos_diag_init(&d);
    make_set(&s, 800, 8, 4, 3, 404, several, 5, 1, 30, 0);
    leaf = malloc(s.n * sizeof *leaf);
    sel = malloc(s.n);
    CHECK_OK(grow(&s, 1.0, min_occ, &t, leaf, &info, &d), &d);
    ll_root = ref_log_lik(&s, NULL, &occ_root);
    for (q = 0; q < s.qs.n; q++) {
        double oy, on, g;
        for (i = 0; i < s.n; i++)
            sel[i] = (unsigned char)gelos_hts_question_match(&s.qs.q[q], s.labels[i]);
        g = ref_log_lik(&s, sel, &oy) - ll_root;
        for (i = 0; i < s.n; i++)
            sel[i] = !sel[i];
        g += ref_log_lik(&s, sel, &on);
        if (oy < min_occ || on < min_occ)
            continue;
        if (g > best) {
            best = g;
            best_q = q;
        }
    }
    CHECK(t.n_nodes > 1);
    CHECK_MSG(t.nodes[0].question == (int32_t)best_q, "root asks %d, the best is %zu",
              t.nodes[0].question, best_q);
    CHECK(best_q == q_eq(&s, 0, 1));
    CHECK_NEAR(info.occ_root, occ_root, 0);
    CHECK_NEAR(info.log_lik_root, ll_root, 1e-12 * fabs(ll_root));
    for (leaf_i = 0; leaf_i < t.n_pdfs; leaf_i++) {
        for (i = 0; i < s.n; i++)
            sel[i] = leaf[i] == (int32_t)leaf_i;
        ll_leaves += ref_log_lik(&s, sel, NULL);
    }
    CHECK_NEAR(info.log_lik, ll_leaves, 1e-12 * fabs(ll_leaves));
    printf("root: question %zu of %zu gains %.3f nats; %zu leaves gain %.3f\n", best_q, s.qs.n,
           best, t.n_pdfs, info.log_lik - info.log_lik_root);
    gelos_tree_free(&t);
    free(sel);
    free(leaf);
    free_set(&s);
}

static void test_bad_input(void)
{
    const char *labels[2] = {"/a/", "/b/"};
    double occ[2] = {3, 4}, sum[2] = {1, 2}, sumsq[2] = {5, 6}, floor1[1] = {1e-3};
    double zero[2] = {0, 0}, neg[2] = {3, -1}, nan_sum[2] = {1, NAN}, inf_sq[2] = {5, INFINITY};
    double floor0[1] = {0};
    int32_t leaf[2];
    gelos_tree t = {5, (gelos_tree_node *)&t, 2}; /* garbage to be overwritten */
    gelos_cluster_opts o;
    gelos_diag d;
    gelos_hts_qset qs;
    const char *pat = "*/a/*";
    gelos_diag_init(&d);
    gelos_hts_qset_init(&qs);
    CHECK(gelos_hts_qset_add(&qs, "a", &pat, 1) == GELOS_OK);

#define BAD(call, word)                                                                            \
    do {                                                                                           \
        d.message[0] = 0;                                                                          \
        CHECK((call) == GELOS_ERR_INVALID);                                                        \
        CHECK_MSG(strstr(d.message, word) != NULL, "message \"%s\" lacks \"%s\"", d.message,       \
                  word);                                                                           \
        CHECK(t.n_nodes == 0 && t.nodes == NULL && t.n_pdfs == 0);                                 \
    } while (0)

    BAD(gelos_cluster_tree(labels, 0, 1, occ, sum, sumsq, floor1, &qs, NULL, &t, leaf, NULL, &d),
        "0 items");
    BAD(gelos_cluster_tree(labels, 2, 0, occ, sum, sumsq, floor1, &qs, NULL, &t, leaf, NULL, &d),
        "dimension 0");
    BAD(gelos_cluster_tree(labels, 2, 1, zero, sum, sumsq, floor1, &qs, NULL, &t, leaf, NULL, &d),
        "total occupancy of 0");
    BAD(gelos_cluster_tree(labels, 2, 1, occ, nan_sum, sumsq, floor1, &qs, NULL, &t, leaf, NULL,
                           &d),
        "item 1 (/b/), dimension 1: sum nan");
    BAD(gelos_cluster_tree(labels, 2, 1, occ, sum, inf_sq, floor1, &qs, NULL, &t, leaf, NULL, &d),
        "sum of squares inf");
    BAD(gelos_cluster_tree(labels, 2, 1, neg, sum, sumsq, floor1, &qs, NULL, &t, leaf, NULL, &d),
        "occupancy -1");
    BAD(gelos_cluster_tree(labels, 2, 1, occ, sum, sumsq, floor0, &qs, NULL, &t, leaf, NULL, &d),
        "variance floor 0");
    gelos_cluster_opts_default(&o);
    o.mdl_factor = NAN;
    BAD(gelos_cluster_tree(labels, 2, 1, occ, sum, sumsq, floor1, &qs, &o, &t, leaf, NULL, &d),
        "MDL factor nan");
    gelos_cluster_opts_default(&o);
    o.min_occ = -1;
    BAD(gelos_cluster_tree(labels, 2, 1, occ, sum, sumsq, floor1, &qs, &o, &t, leaf, NULL, &d),
        "occupancy -1");
#undef BAD

    /* two items and no split possible: one leaf for both; no questions at all too */
    CHECK_OK(
        gelos_cluster_tree(labels, 2, 1, occ, sum, sumsq, floor1, &qs, NULL, &t, leaf, NULL, &d),
        &d);
    CHECK(t.n_nodes == 1 && t.n_pdfs == 1 && t.nodes[0].question == -1 && leaf[0] == 0 &&
          leaf[1] == 0);
    gelos_tree_free(&t);
    CHECK_OK(
        gelos_cluster_tree(labels, 2, 1, occ, sum, sumsq, floor1, NULL, NULL, &t, leaf, NULL, &d),
        &d);
    CHECK(t.n_nodes == 1 && t.n_pdfs == 1);
    gelos_tree_free(&t);
    gelos_hts_qset_free(&qs);
}

static void test_tree_calls(void)
{
    dataset s;
    gelos_diag d;
    gelos_tree t, c, bad;
    int32_t *leaf;
    size_t i, wrong = 0;
    gelos_tree_node cyc[1] = {{0, 0, 0, -1}},
                    oor[3] = {{0, 1, 7, -1}, {-1, -1, -1, 0}, {-1, -1, -1, 1}};
    gelos_tree_node leaf_only[1] = {{-1, -1, -1, 0}};
    gelos_diag_init(&d);
    make_set(&s, 1000, 8, 5, 2, 505, several, 5, 0, 30, 11);
    leaf = malloc(s.n * sizeof *leaf);
    CHECK_OK(grow(&s, 0.5, 10, &t, leaf, NULL, &d), &d);
    CHECK(t.n_pdfs > 4);
    for (i = 0; i < s.n; i++)
        wrong += gelos_tree_lookup(&t, &s.qs, s.labels[i]) != leaf[i];
    CHECK_MSG(wrong == 0, "lookup differs from leaf_of for %zu of %zu items", wrong, s.n);
    CHECK(gelos_tree_copy(&c, &t) == GELOS_OK);
    CHECK(c.n_nodes == t.n_nodes && c.n_pdfs == t.n_pdfs && c.nodes != t.nodes &&
          memcmp(c.nodes, t.nodes, t.n_nodes * sizeof *t.nodes) == 0);
    gelos_tree_free(&c);
    CHECK(c.nodes == NULL && c.n_nodes == 0);
    gelos_tree_free(&c);
    gelos_tree_free(NULL);
    printf("lookup: %zu items through %zu nodes to %zu leaves as leaf_of has them\n", s.n,
           t.n_nodes, t.n_pdfs);

    /* malformed trees give -1 */
    bad.nodes = cyc;
    bad.n_nodes = 1;
    bad.n_pdfs = 1;
    CHECK(gelos_tree_lookup(&bad, &s.qs, s.labels[0]) == -1); /* a cycle */
    cyc[0].question = (int32_t)s.qs.n;
    CHECK(gelos_tree_lookup(&bad, &s.qs, s.labels[0]) == -1); /* no such question */
    bad.nodes = oor;
    bad.n_nodes = 3;
    bad.n_pdfs = 2;
    oor[0].question = (int32_t)q_eq(&s, 0, (size_t)s.ctx[0]); /* YES for item 0 */
    CHECK(gelos_tree_lookup(&bad, &s.qs, s.labels[0]) == -1); /* YES out of range */
    oor[0].yes = 2;
    CHECK(gelos_tree_lookup(&bad, &s.qs, s.labels[0]) == 1);
    oor[2].pdf = 2;
    CHECK(gelos_tree_lookup(&bad, &s.qs, s.labels[0]) == -1); /* pdf out of range */
    CHECK(gelos_tree_lookup(NULL, &s.qs, s.labels[0]) == -1);
    bad.nodes = leaf_only;
    bad.n_nodes = 1;
    bad.n_pdfs = 1;
    CHECK(gelos_tree_lookup(&bad, NULL, "anything") == 0);
    bad.n_nodes = 0;
    CHECK(gelos_tree_copy(&c, &bad) == GELOS_OK && c.n_nodes == 0 && c.nodes == NULL);
    gelos_tree_free(&t);
    free(leaf);
    free_set(&s);
}

/* ---- allocation failures -------------------------------------------------- */

typedef struct fail_alloc {
    long count, fail_at, live;
    int failed;
} fail_alloc;

static void *fa_malloc(size_t n, void *ud)
{
    fail_alloc *fa = ud;
    if (++fa->count == fa->fail_at) {
        fa->failed = 1;
        return NULL;
    }
    fa->live++;
    return malloc(n);
}

static void *fa_realloc(void *p, size_t n, void *ud)
{
    fail_alloc *fa = ud;
    if (++fa->count == fa->fail_at) {
        fa->failed = 1;
        return NULL;
    }
    if (!p)
        fa->live++;
    return realloc(p, n);
}

static void fa_free(void *p, void *ud)
{
    fail_alloc *fa = ud;
    if (p)
        fa->live--;
    free(p);
}

static void test_alloc_failures(void)
{
    dataset s;
    int32_t *leaf;
    long k;
    int done = 0, wrong = 0, leaks = 0, nomem = 0;
    make_set(&s, 300, 8, 4, 2, 606, several, 5, 1, 30, 9);
    leaf = malloc(s.n * sizeof *leaf);
    for (k = 1; k < 1000 && !done; k++) {
        fail_alloc fa = {0, k, 0, 0};
        gelos_allocator a = {fa_malloc, fa_realloc, fa_free, &fa};
        gelos_tree t, c;
        gelos_cluster_info info;
        gelos_diag d;
        gelos_status st;
        gelos_diag_init(&d);
        gelos_set_allocator(&a);
        st = grow(&s, 0.5, 10, &t, leaf, &info, &d);
        if (st == GELOS_OK && !fa.failed) {
            done = 1;
            /* and the copy, failing its one allocation */
            fa.fail_at = fa.count + 1;
            CHECK(gelos_tree_copy(&c, &t) == GELOS_ERR_NOMEM && c.nodes == NULL && c.n_nodes == 0);
        } else if (st == GELOS_ERR_NOMEM && t.nodes == NULL && t.n_nodes == 0 &&
                   strstr(d.message, "out of memory")) {
            nomem++;
        } else {
            wrong++;
        }
        gelos_tree_free(&t);
        gelos_set_allocator(NULL);
        if (fa.live != 0)
            leaks++;
    }
    CHECK_MSG(done, "never succeeded");
    CHECK_MSG(nomem >= 8, "only %d allocations failed", nomem);
    CHECK_MSG(wrong == 0, "%d failures without a clean GELOS_ERR_NOMEM", wrong);
    CHECK_MSG(leaks == 0, "%d runs leaked", leaks);
    printf("allocation failures: each of %d allocations failing gives NOMEM, no leak\n", nomem);
    free(leaf);
    free_set(&s);
}

static double seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* 10,000 items and 99 questions, as many as a full corpus's states have. */
static void test_speed(void)
{
    dataset s;
    gelos_diag d;
    gelos_tree t;
    int32_t *leaf;
    double t0, dt;
    const size_t dims[3] = {3, 30, 30};
    const double mdl[3] = {1, 1, 0}; /* 0: no MDL stop, split down to min_occ */
    size_t j;
    gelos_diag_init(&d);
    for (j = 0; j < 3; j++) {
        make_set(&s, 10000, 11, 5, dims[j], 707 + j, several, 5, 1, 10, 0);
        leaf = malloc(s.n * sizeof *leaf);
        t0 = seconds();
        CHECK_OK(grow(&s, mdl[j], 10, &t, leaf, NULL, &d), &d);
        dt = seconds() - t0;
        printf("%zu items x %zu questions, dimension %zu, MDL factor %g: %zu leaves in %.3f s\n",
               s.n, s.qs.n, s.dim, mdl[j], t.n_pdfs, dt);
        /* a second on a busy machine, ten under the sanitizers */
        CHECK_MSG(dt < SLOWER * (mdl[j] > 0 ? 1.0 : 2.0), "%.3f s", dt);
        gelos_tree_free(&t);
        free(leaf);
        free_set(&s);
    }
}

/* ---- against numpy -------------------------------------------------------- */

static int numpy_case(size_t n, size_t F, size_t V, size_t dim, uint64_t seed, double mdl,
                      double min_occ, size_t zero_every)
{
    char path[512], cmd[1200], line[1 << 16];
    dataset s;
    gelos_diag d;
    gelos_tree t;
    gelos_cluster_info info;
    int32_t *leaf;
    FILE *f, *p;
    size_t i, k, q;
    int rc, got = 0, skipped = 0, failures = tu_failures;
    gelos_diag_init(&d);
    make_set(&s, n, F, V, dim, seed, several, 5, 1, 30, zero_every);
    leaf = malloc(s.n * sizeof *leaf);
    CHECK_OK(grow(&s, mdl, min_occ, &t, leaf, &info, &d), &d);
    snprintf(path, sizeof path, "%s/cluster_%llu.txt", GELOS_TEST_TMP, (unsigned long long)seed);
    f = fopen(path, "w");
    CHECK(f != NULL);
    if (!f)
        return 1;
    fprintf(f, "%zu %zu %zu %.17g %.17g\n", s.n, s.dim, s.qs.n, min_occ, mdl);
    for (k = 0; k < dim; k++)
        fprintf(f, "%.17g%c", s.floor[k], k + 1 < dim ? ' ' : '\n');
    for (q = 0; q < s.qs.n; q++) {
        fprintf(f, "%s %zu", s.qs.q[q].name, s.qs.q[q].n);
        for (k = 0; k < s.qs.q[q].n; k++)
            fprintf(f, " %s", s.qs.q[q].patterns[k]);
        fputc('\n', f);
    }
    for (i = 0; i < s.n; i++) {
        fprintf(f, "%s %.17g", s.labels[i], s.occ[i]);
        for (k = 0; k < dim; k++)
            fprintf(f, " %.17g", s.sum[i * dim + k]);
        for (k = 0; k < dim; k++)
            fprintf(f, " %.17g", s.sumsq[i * dim + k]);
        fputc('\n', f);
    }
    fclose(f);
    snprintf(cmd, sizeof cmd, "'%s' '%s/tests/cluster_check.py' '%s'", GELOS_PYTHON,
             GELOS_SOURCE_DIR, path);
    p = popen(cmd, "r");
    CHECK(p != NULL);
    while (p && fgets(line, sizeof line, p)) {
        char *rest, *end;
        if (strncmp(line, "ll_root ", 8) == 0) {
            double v = strtod(line + 8, NULL);
            CHECK_NEAR(info.log_lik_root, v, 1e-9 * fabs(v));
            got++;
        } else if (strncmp(line, "ll ", 3) == 0) {
            double v = strtod(line + 3, NULL);
            CHECK_NEAR(info.log_lik, v, 1e-9 * fabs(v));
            got++;
        } else if (strncmp(line, "nodes ", 6) == 0) {
            size_t x = 0, bad = 0;
            for (rest = line + 6;; rest = end) {
                long qv = strtol(rest, &end, 10);
                if (end == rest)
                    break;
                bad += x >= t.n_nodes || t.nodes[x].question != qv;
                x++;
            }
            CHECK_MSG(x == t.n_nodes && bad == 0,
                      "numpy's tree: %zu nodes, %zu differ; gelos's: %zu", x, bad, t.n_nodes);
            got++;
        } else if (strncmp(line, "leaf_of ", 8) == 0) {
            size_t x = 0, bad = 0;
            for (rest = line + 8;; rest = end) {
                long lv = strtol(rest, &end, 10);
                if (end == rest)
                    break;
                bad += x >= s.n || leaf[x] != lv;
                x++;
            }
            CHECK_MSG(x == s.n && bad == 0, "leaf_of: %zu of %zu differ", bad, x);
            got++;
        }
    }
    rc = p ? pclose(p) : -1;
    if (rc != -1 && WIFEXITED(rc) && WEXITSTATUS(rc) == TU_SKIP && got == 0)
        skipped = 1;
    else
        CHECK_MSG(rc == 0 && got == 4, "cluster_check.py: status %d, %d of 4 answers", rc, got);
    if (!skipped)
        printf("numpy: %zu items, %zu questions: %zu leaves, log-likelihood %.6f -> %.6f, %s\n",
               s.n, s.qs.n, t.n_pdfs, info.log_lik_root, info.log_lik,
               tu_failures == failures ? "the same tree" : "DIFFERENT");
    gelos_tree_free(&t);
    free(leaf);
    free_set(&s);
    return skipped;
}

static int test_numpy(void)
{
    int skipped = numpy_case(90, 4, 4, 2, 808, 0.5, 20, 13);
    if (!skipped)
        skipped = numpy_case(1200, 8, 5, 3, 909, 0.5, 10, 17);
    if (!skipped) /* no MDL stop: split until min_occ stops it */
        skipped = numpy_case(400, 6, 5, 2, 910, 0, 60, 0);
    return skipped;
}

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "--numpy") == 0) {
        if (test_numpy() && tu_failures == 0) {
            fprintf(stderr, "skipped: python3 with numpy is not available\n");
            return TU_SKIP;
        }
        return tu_finish("test_cluster --numpy");
    }
    test_planted_split();
    test_ties();
    test_mdl_factor();
    test_min_occ();
    test_brute_force();
    test_bad_input();
    test_tree_calls();
    test_alloc_failures();
    test_speed();
    return tu_finish("test_cluster");
}
