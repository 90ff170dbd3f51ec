/* corpus: the corpus read take by take and the PCA fed from it. The
 * stream's rows against gelos_corpus_data_from_takes over the takes read
 * into memory (the whole-matrix path: the neutral of each session removed
 * from the whole matrix, then the gaps filled), from takes/ and from
 * clean/; the accumulators' models, scores and RMSE against the
 * whole-matrix calls, byte for byte, fed in takes of uneven lengths that
 * cross the blocks; the head ranges against gelos_head_rotation_scale. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixture_corpus.h"
#include "gelos_c3d.h"
#include "gelos_clean.h"
#include "gelos_corpus.h"
#include "testutil.h"

static uint64_t rng = 0x9E3779B97F4A7C15ull;
static double urand(void)
{
    return tu_xorshift64_unit(&rng);
}

static int same_bytes(const double *a, const double *b, size_t n)
{
    return memcmp(a, b, n * sizeof *a) == 0;
}

/* Rows X[n][dim] with a few strong directions and a little noise; the
 * last columns, when `flat`, a linear mix of the first (a residual of
 * zero, so the RMSE is measured rather than derived). */
static double *make_rows(size_t n, size_t dim, int flat)
{
    double *X = malloc(n * dim * sizeof *X);
    size_t i, j;
    for (i = 0; i < n; i++) {
        double a = urand() - 0.5, b = urand() - 0.5;
        for (j = 0; j < dim; j++)
            X[i * dim + j] = 3 * a * (double)(j + 1) + b * (double)(j % 3) + 0.3 * urand() + 5;
        if (flat)
            for (j = dim / 2; j < dim; j++)
                X[i * dim + j] = X[i * dim + j - dim / 2] * 2;
    }
    return X;
}

/* Take lengths: uneven, 1..900 rows. */
static size_t next_len(size_t left)
{
    size_t len = 1 + (size_t)(urand() * 900);
    return len < left ? len : left;
}

static void check_models_same(const gelos_pca_model *a, const gelos_pca_model *b)
{
    CHECK(a->dim == b->dim && a->n_comp == b->n_comp && a->n_frames == b->n_frames);
    CHECK(same_bytes(a->mean, b->mean, a->dim));
    CHECK(same_bytes(a->scale, b->scale, a->dim));
    CHECK(same_bytes(a->variance, b->variance, a->n_comp));
    CHECK(same_bytes(a->components, b->components, a->n_comp * a->dim));
    CHECK(memcmp(&a->total_variance, &b->total_variance, sizeof a->total_variance) == 0);
}

static void test_acc(size_t dim, const double *scale, int with_use, int flat)
{
    const size_t n = 11000, kmax = dim < 5 ? dim : 5;
    double *X = make_rows(n, dim, flat);
    uint8_t *use = NULL;
    double *pc_all = malloc(n * 3 * sizeof *pc_all), *pc = malloc(n * 3 * sizeof *pc);
    double rmse_all[8], rmse[8];
    gelos_pca_model whole, part;
    gelos_pca_acc *a = NULL;
    gelos_pca_proj *p = NULL;
    gelos_pca_rmse_acc *ra = NULL;
    gelos_diag d;
    size_t i, at, len, passes = 0;
    gelos_diag_init(&d);
    if (with_use) {
        use = malloc(n);
        for (i = 0; i < n; i++)
            use[i] = urand() < 0.7;
    }
    CHECK_OK(gelos_pca_fit(X, n, dim, use, scale, "t", &whole, &d), &d);
    CHECK_OK(gelos_pca_acc_new(dim, scale, &a), &d);
    for (at = 0; at < n; at += len) {
        len = next_len(n - at);
        gelos_pca_acc_mean(a, X + at * dim, len, use ? use + at : NULL);
    }
    for (at = 0; at < n; at += len) {
        len = next_len(n - at);
        CHECK_OK(gelos_pca_acc_cov(a, X + at * dim, len, use ? use + at : NULL, &d), &d);
    }
    CHECK_OK(gelos_pca_acc_fit(a, "t", &part, &d), &d);
    check_models_same(&whole, &part);
    gelos_pca_acc_free(a);

    CHECK_OK(gelos_pca_scores(&whole, X, n, 3, pc_all), &d);
    CHECK_OK(gelos_pca_proj_new(&whole, 3, pc, &p), &d);
    for (at = 0; at < n; at += len) {
        len = next_len(n - at);
        gelos_pca_proj_add(p, X + at * dim, len);
    }
    gelos_pca_proj_free(p);
    CHECK(same_bytes(pc_all, pc, n * 3));

    CHECK_OK(gelos_pca_rmse(&whole, X, n, kmax, rmse_all), &d);
    CHECK_OK(gelos_pca_rmse_acc_new(&whole, kmax, &ra), &d);
    do {
        passes++;
        for (at = 0; at < n; at += len) {
            len = next_len(n - at);
            gelos_pca_rmse_acc_add(ra, X + at * dim, len);
        }
    } while (gelos_pca_rmse_acc_finish(ra, rmse) && passes < 3);
    gelos_pca_rmse_acc_free(ra);
    CHECK(same_bytes(rmse_all, rmse, kmax + 1));
    /* a zero residual is measured: a second pass, and RMSE(k) ~ 0 */
    CHECK(passes == (flat && !scale ? 2u : 1u));
    if (flat)
        CHECK_MSG(rmse[kmax] < 1e-9 * rmse[0], "RMSE(%zu) %g of %g", kmax, rmse[kmax], rmse[0]);
    CHECK(gelos_pca_acc_new(0, NULL, &a) == GELOS_ERR_INVALID && !a);
    CHECK(gelos_pca_proj_new(&whole, dim + 1, pc, &p) == GELOS_ERR_INVALID && !p);
    gelos_pca_model_free(&whole);
    gelos_pca_model_free(&part);
    free(X);
    free(use);
    free(pc_all);
    free(pc);
}

/* Too few rows, and a non-finite column, as gelos_pca_fit says. */
static void test_acc_errors(void)
{
    double X[6] = {1, 2, 3, NAN, 5, 6};
    gelos_pca_acc *a;
    gelos_pca_model m;
    gelos_diag d;
    gelos_diag_init(&d);
    CHECK_OK(gelos_pca_acc_new(2, NULL, &a), &d);
    gelos_pca_acc_mean(a, X, 1, NULL);
    CHECK(gelos_pca_acc_cov(a, X, 1, NULL, &d) == GELOS_ERR_INVALID);
    gelos_pca_acc_free(a);
    CHECK_OK(gelos_pca_acc_new(2, NULL, &a), &d);
    gelos_pca_acc_mean(a, X, 3, NULL);
    CHECK(gelos_pca_acc_fit(a, "t", &m, &d) == GELOS_ERR_NUMERIC);
    CHECK(strstr(d.message, "column 2") != NULL);
    gelos_pca_acc_free(a);
    gelos_pca_acc_free(NULL);
    gelos_pca_proj_free(NULL);
    gelos_pca_rmse_acc_free(NULL);
}

static void test_head_range(void)
{
    const size_t n = 3000;
    double *H = make_rows(n, 6, 0), whole[6], part[6], range[12];
    size_t at, len;
    H[7] = NAN;
    gelos_head_rotation_scale(H, n, whole);
    gelos_head_range_init(range);
    for (at = 0; at < n; at += len) {
        len = next_len(n - at);
        gelos_head_range_add(range, H + at * 6, len);
    }
    gelos_head_range_scale(range, part);
    CHECK(same_bytes(whole, part, 6));
    CHECK(whole[0] == 1 && whole[3] != 1);
    free(H);
}

/* Every take of dir/ read into memory, in name order. */
static gelos_take *read_takes(const char *dir, size_t *n)
{
    char **names = NULL, path[1200];
    gelos_take *t;
    gelos_diag d;
    size_t i;
    gelos_diag_init(&d);
    CHECK_OK(gelos_list_names(dir, ".c3d", &names, n), &d);
    t = calloc(*n + 1, sizeof *t);
    for (i = 0; i < *n; i++) {
        snprintf(path, sizeof path, "%s/%s.c3d", dir, names[i]);
        CHECK_OK(gelos_c3d_load_take(path, &t[i], &d), &d);
        if (!t[i].name)
            gelos_take_set_str(&t[i].name, names[i]);
    }
    gelos_list_free(names, *n);
    return t;
}

/* The stream's rows, two passes, against the whole-matrix build. */
static void check_stream(const char *corpus, gelos_corpus_source source, const char *sub)
{
    char dir[900];
    gelos_corpus_data whole;
    gelos_corpus_stream *s = NULL;
    gelos_corpus_take t;
    const gelos_corpus_data *ix;
    gelos_take *takes;
    gelos_diag d;
    size_t n, pass, k;
    int got;
    const int clean = source == GELOS_CORPUS_SOURCE_CLEAN;
    gelos_diag_init(&d);
    snprintf(dir, sizeof dir, "%s/%s", corpus, sub);
    takes = read_takes(dir, &n);
    CHECK(n >= 8);
    CHECK_OK(gelos_corpus_data_from_takes(takes, n, clean, &whole, &d), &d);
    CHECK_OK(gelos_corpus_stream_open(corpus, source, NULL, 0, NULL, NULL, &s, &d), &d);
    if (!s)
        return;
    CHECK(gelos_corpus_stream_takes(s) == n);
    /* from clean/ no pass is made before the first; from takes/ the
     * sessions' neutrals were found by one */
    CHECK(gelos_corpus_stream_rewind(s) == (clean ? GELOS_ERR_INVALID : GELOS_OK));
    for (pass = 0; pass < 2; pass++) {
        size_t same = 0;
        if (pass)
            CHECK_OK(gelos_corpus_stream_rewind(s), &d);
        for (k = 0; !gelos_corpus_stream_next(s, &t, &got, &d) && got; k++) {
            CHECK(t.index == k && t.first == whole.offset[k]);
            CHECK(t.n == whole.offset[k + 1] - whole.offset[k]);
            CHECK(strcmp(t.name, whole.names[k]) == 0 && t.rate == whole.rates[k]);
            same +=
                same_bytes(t.face, whole.face + t.first * whole.face_dim, t.n * whole.face_dim) &&
                same_bytes(t.head, whole.head + t.first * 6, t.n * 6);
        }
        CHECK_MSG(k == n && same == n, "pass %zu: %zu of %zu takes the same", pass, same, n);
    }
    ix = gelos_corpus_stream_index(s);
    CHECK(ix->n == whole.n && ix->n_takes == n && ix->face_dim == whole.face_dim);
    CHECK(ix->n_filled == whole.n_filled && ix->from_clean == clean);
    if (!clean)
        CHECK(same_bytes(ix->neutral, whole.neutral, whole.face_dim));
    gelos_corpus_stream_close(s);
    gelos_corpus_data_free(&whole);
    for (k = 0; k < n; k++)
        gelos_take_free(&takes[k]);
    free(takes);
}

static void test_stream(void)
{
    fixture_corpus fc;
    const char *raw = fc.raw, *corpus = fc.corpus, *sub[2] = {"s1_u001", "nope"};
    gelos_clean_opts co;
    gelos_corpus_stream *s = NULL;
    gelos_corpus_data sd;
    gelos_diag d;
    gelos_diag_init(&d);
    CHECK_OK(fixture_corpus_make("corpus_stream", 12, 5, &fc, &d), &d);
    check_stream(corpus, GELOS_CORPUS_SOURCE_TAKES, "takes");
    gelos_clean_opts_default(&co);
    co.threads = 2;
    CHECK_OK(gelos_clean_corpus(corpus, &co, NULL, NULL, NULL, &d), &d);
    check_stream(corpus, GELOS_CORPUS_SOURCE_CLEAN, "clean");
    /* a subset, and a subset name the corpus does not hold */
    CHECK_OK(gelos_corpus_load(corpus, GELOS_CORPUS_SOURCE_AUTO, sub, 1, NULL, NULL, &sd, &d), &d);
    CHECK(sd.n_takes == 1 && strcmp(sd.names[0], "s1_u001") == 0 && sd.from_clean);
    gelos_corpus_data_free(&sd);
    CHECK(gelos_corpus_stream_open(corpus, GELOS_CORPUS_SOURCE_AUTO, sub, 2, NULL, NULL, &s, &d) ==
          GELOS_ERR_NOT_FOUND);
    CHECK(!s && strstr(d.message, "nope") != NULL);
    CHECK(gelos_corpus_stream_open(raw, GELOS_CORPUS_SOURCE_AUTO, NULL, 0, NULL, NULL, &s, &d) ==
          GELOS_ERR_NOT_FOUND);
    gelos_corpus_stream_close(NULL);
}

int main(void)
{
    const double hs[6] = {1, 1, 1, 2.5, 2.5, 2.5};
    test_acc(9, NULL, 0, 0);
    test_acc(9, NULL, 1, 0);
    test_acc(6, hs, 1, 0);
    test_acc(8, NULL, 0, 1);
    test_acc(6, hs, 0, 1);
    test_acc_errors();
    test_head_range();
    test_stream();
    return tu_finish("test_corpus_stream");
}
