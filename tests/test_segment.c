/* segment: PCA against closed forms and the eigenvalue identity of Eq. (1),
 * PCA model files (round trip, corrupt input), k-means++ and EM on known
 * mixtures, class naming, Viterbi against brute force, the minimum
 * duration, runs/labels/scoring, neutral removal and gap filling, the
 * corpus stage on a small synthetic corpus scored against its truth, and
 * the real NaturalPoint facial capture. */
#include <float.h>
#include <math.h>
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fixture_corpus.h"
#include "gelos_c3d.h"
#include "gelos_headpose.h"
#include "gelos_ingest.h"
#include "gelos_manifest.h"
#include "gelos_markerset.h"
#include "gelos_pca.h"
#include "gelos_render.h"
#include "segment_internal.h"
#include "gelos_segment.h"
#include "testutil.h"

static uint64_t rng = 0x2545F4914F6CDD1Dull;
static double nrand(void)
{
    return tu_xorshift64_normal(&rng);
}

static int file_exists(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0 && sb.st_size > 0;
}

/* 2-D PCA: eigenvalues of the sample covariance in closed form. */
static void test_pca_closed_form(void)
{
    size_t n = 5000, i;
    double *X = malloc(n * 2 * sizeof *X), mx = 0, my = 0, sxx = 0, syy = 0, sxy = 0;
    gelos_pca_model m;
    gelos_diag d;
    gelos_diag_init(&d);
    for (i = 0; i < n; i++) {
        double a = 3 * nrand(), b = 0.5 * nrand();
        X[2 * i] = 10 + 0.8 * a - 0.6 * b;
        X[2 * i + 1] = -4 + 0.6 * a + 0.8 * b;
        mx += X[2 * i];
        my += X[2 * i + 1];
    }
    mx /= (double)n;
    my /= (double)n;
    for (i = 0; i < n; i++) {
        double a = X[2 * i] - mx, b = X[2 * i + 1] - my;
        sxx += a * a;
        syy += b * b;
        sxy += a * b;
    }
    sxx /= (double)(n - 1);
    syy /= (double)(n - 1);
    sxy /= (double)(n - 1);
    CHECK_OK(gelos_pca_fit(X, n, 2, NULL, NULL, "t", &m, &d), &d);
    {
        double tr = sxx + syy, det = sxx * syy - sxy * sxy, disc = sqrt(tr * tr / 4 - det);
        CHECK_NEAR(m.variance[0], tr / 2 + disc, 1e-9 * tr);
        CHECK_NEAR(m.variance[1], tr / 2 - disc, 1e-9 * tr);
        CHECK_NEAR(m.total_variance, tr, 1e-9 * tr);
        CHECK_NEAR(m.mean[0], mx, 1e-12);
        /* the first component is (0.8, 0.6) up to sampling; it points to the mean */
        CHECK(fabs(fabs(m.components[0]) - 0.8) < 0.02);
        CHECK(m.components[0] * mx + m.components[1] * my > 0);
    }
    CHECK_OK(gelos_pca_model_validate(&m, &d), &d);
    gelos_pca_model_free(&m);
    CHECK(gelos_pca_fit(X, 1, 2, NULL, NULL, "t", &m, &d) == GELOS_ERR_INVALID);
    free(X);
}

/* RMSE(k)^2 * dim * n = (n - 1) * sum of the variances beyond k: an
 * identity the reconstruction code does not use. Scores are orthogonal. */
static void test_pca_rmse_identity(void)
{
    size_t n = 3000, dim = 12, i, j, k;
    double *X = malloc(n * dim * sizeof *X), rmse[13], *pc = malloc(n * 3 * sizeof *pc);
    double scale[12];
    gelos_pca_model m;
    gelos_diag d;
    gelos_diag_init(&d);
    for (i = 0; i < n; i++) {
        double f1 = 5 * nrand(), f2 = 2 * nrand();
        for (j = 0; j < dim; j++)
            X[i * dim + j] =
                f1 * sin((double)j) + f2 * cos(2.0 * (double)j) + 0.3 * nrand() + (double)j;
    }
    for (j = 0; j < dim; j++)
        scale[j] = j < 6 ? 1.0 : 2.5;
    CHECK_OK(gelos_pca_fit(X, n, dim, NULL, NULL, "t", &m, &d), &d);
    CHECK_OK(gelos_pca_rmse(&m, X, n, dim, rmse), &d);
    for (k = 0; k <= dim; k++) {
        double rest = 0;
        for (j = k; j < dim; j++)
            rest += m.variance[j];
        CHECK_NEAR(rmse[k] * rmse[k] * (double)dim * (double)n, (double)(n - 1) * rest,
                   1e-8 * (double)n * m.total_variance);
    }
    CHECK(rmse[dim] < 1e-9);
    CHECK_OK(gelos_pca_scores(&m, X, n, 3, pc), &d);
    {
        double s01 = 0, s00 = 0;
        for (i = 0; i < n; i++) {
            s01 += pc[3 * i] * pc[3 * i + 1];
            s00 += pc[3 * i] * pc[3 * i];
        }
        CHECK_NEAR(s00 / (double)(n - 1), m.variance[0], 1e-8 * m.variance[0]);
        CHECK(fabs(s01) < 1e-8 * s00);
    }
    gelos_pca_model_free(&m);
    /* with a scale, the reconstruction of k = dim gives back X */
    CHECK_OK(gelos_pca_fit(X, n, dim, NULL, scale, "t", &m, &d), &d);
    CHECK_OK(gelos_pca_rmse(&m, X, n, dim, rmse), &d);
    CHECK(rmse[dim] < 1e-9);
    {
        double x[12], p[12];
        gelos_pca_model_project(&m, X, dim, p);
        gelos_pca_model_reconstruct(&m, p, dim, x);
        for (j = 0; j < dim; j++)
            CHECK_NEAR(x[j], X[j], 1e-9);
    }
    gelos_pca_model_free(&m);
    free(X);
    free(pc);
}

/* The EM's own exp against libm's over its whole range, and its cut-off. */
static void test_exp_nonpos(void)
{
    double worst = 0;
    int i;
    CHECK(seg_exp_nonpos(0.0) == 1.0);
    CHECK(seg_exp_nonpos(-40.5) == 0.0);
    CHECK(seg_exp_nonpos(-1e300) == 0.0);
    CHECK(seg_exp_nonpos(-INFINITY) == 0.0);
    for (i = 0; i <= 400000; i++) {
        double x = -40.0 * (double)i / 400000.0 - 1e-7 * (double)(i % 7);
        double want = exp(x), got = seg_exp_nonpos(x);
        double rel = fabs(got - want) / want;
        if (x < -40.0)
            continue;
        if (rel > worst)
            worst = rel;
    }
    /* 2 ulp of a double near 1 */
    CHECK(worst <= 4.5e-16);
    printf("# exp_nonpos: largest relative difference to libm on [-40, 0]: %.3g\n", worst);
#if LDBL_MANT_DIG < 64
    printf("# exp_nonpos: no long double of 64 bits here, the ulp check is not run\n");
#else
    {
        /* in ulps of the true value (x87 expl, 11 more bits than a double):
         * the polynomial is within 0.72 ulp of e^r in exact arithmetic, its
         * evaluation in doubles adds up to about half an ulp (1.2407 at
         * x = -4.49690716710356 over 6e7 random points) */
        double wulp = 0, wx = 0;
        uint64_t z = 1;
        for (i = 0; i < 2000000; i++) {
            double u = tu_xorshift64_unit(&z), x, err; /* drawn at i == 0 too */
            long double want;
            int e;
            x = i == 0 ? -4.4969071671035588 : -40.0 * u;
            want = expl((long double)x);
            (void)frexpl(want, &e);
            err = (double)(fabsl((long double)seg_exp_nonpos(x) - want) / ldexpl(1.0L, e - 53));
            if (err > wulp) {
                wulp = err;
                wx = x;
            }
        }
        CHECK(wulp <= 1.25);
        printf("# exp_nonpos: largest error on [-40, 0] %.4f ulp (at %.17g)\n", wulp, wx);
    }
#endif
}

/* RMSE(k) for k well below dim (the one-pass path) against reconstructing
 * every row through the model's own project and reconstruct calls. */
static void test_pca_rmse_direct(void)
{
    size_t n = 2000, dim = 9, i, j, k;
    double *X = malloc(n * dim * sizeof *X), rmse[4], ss[4] = {0, 0, 0, 0};
    gelos_pca_model m;
    gelos_diag d;
    gelos_diag_init(&d);
    for (i = 0; i < n; i++) {
        double f1 = 4 * nrand(), f2 = 1.5 * nrand();
        for (j = 0; j < dim; j++)
            X[i * dim + j] = f1 * cos(0.7 * (double)j) + f2 * sin((double)j) + 0.5 * nrand() + 3.0;
    }
    CHECK_OK(gelos_pca_fit(X, n, dim, NULL, NULL, "t", &m, &d), &d);
    CHECK_OK(gelos_pca_rmse(&m, X, n, 3, rmse), &d);
    for (i = 0; i < n; i++) {
        double p[9], x[9];
        gelos_pca_model_project(&m, X + i * dim, dim, p);
        for (k = 0; k <= 3; k++) {
            gelos_pca_model_reconstruct(&m, p, k, x);
            for (j = 0; j < dim; j++)
                ss[k] += (x[j] - X[i * dim + j]) * (x[j] - X[i * dim + j]);
        }
    }
    for (k = 0; k <= 3; k++)
        CHECK_NEAR(rmse[k], sqrt(ss[k] / (double)(n * dim)), 1e-10 * rmse[0]);
    CHECK(rmse[3] > 0.3 && rmse[3] < rmse[2] && rmse[2] < rmse[1]);
    gelos_pca_model_free(&m);
    free(X);
}

static void test_pca_model_file(void)
{
    gelos_pca_model m, r;
    gelos_diag d;
    char path[512];
    size_t i;
    gelos_diag_init(&d);
    CHECK_OK(gelos_pca_model_alloc(&m, "face", 3, 2), &d);
    m.n_frames = 77;
    m.mean[0] = 0.1;
    m.mean[1] = -1.0 / 3.0;
    m.mean[2] = 1e-300;
    m.scale[2] = 2.5;
    m.variance[0] = 4.25;
    m.variance[1] = 1.0 / 7.0;
    m.total_variance = 4.5;
    m.components[0] = 1;
    m.components[4] = sqrt(0.5);
    m.components[5] = -sqrt(0.5);
    snprintf(path, sizeof path, "%s/pca_model.txt", GELOS_TEST_TMP);
    CHECK_OK(gelos_pca_model_write_path(path, &m, &d), &d);
    CHECK_OK(gelos_pca_model_read_path(path, &r, &d), &d);
    CHECK(r.dim == 3 && r.n_comp == 2 && r.n_frames == 77 && strcmp(r.kind, "face") == 0);
    for (i = 0; i < 3; i++)
        CHECK(r.mean[i] == m.mean[i] && r.scale[i] == m.scale[i] &&
              strcmp(r.names[i], m.names[i]) == 0);
    for (i = 0; i < 6; i++)
        CHECK(r.components[i] == m.components[i]);
    CHECK(r.variance[1] == m.variance[1] && r.total_variance == m.total_variance);
    gelos_pca_model_free(&r);
    gelos_pca_model_free(&m);
    {
        static const struct {
            const char *text;
            gelos_status st;
            unsigned long line;
            const char *msg;
        } bad[] = {
            {"gelos-pca 2\n", GELOS_ERR_UNSUPPORTED, 1, "version 2"},
            {"pca 1\n", GELOS_ERR_FORMAT, 1, "'gelos-pca'"},
            {"gelos-pca 1\nkind f\ndim 2\ncomponents 3\n", GELOS_ERR_RANGE, 4, "components 3"},
            {"gelos-pca 1\nkind f\ndim 2\ncomponents 1\nframes 5\ntotal_variance 1\nnames a b\n"
             "scale 1 1\nmean 0 x\n",
             GELOS_ERR_FORMAT, 9, "a number"},
            {"gelos-pca 1\nkind f\ndim 2\ncomponents 1\nframes 5\ntotal_variance 1\nnames a b\n"
             "scale 1 1\nmean 0 0\nvariance 1\npc 1 1 0\n",
             GELOS_ERR_TRUNCATED, 12, "'end'"},
            {"gelos-pca 1\nkind f\ndim 2\ncomponents 1\nframes 5\ntotal_variance 1\nnames a b\n"
             "scale 1 1\nmean 0 0\nvariance 1\npc 1 1 1\nend\n",
             GELOS_ERR_INVALID, 0, "norm"},
            {"gelos-pca 1\nkind f\ndim 2\ncomponents 1\nframes 5\ntotal_variance 1\nnames a b\n"
             "scale 1 1 1\n",
             GELOS_ERR_FORMAT, 8, "end of the line"},
        };
        for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
            gelos_status st =
                gelos_pca_model_read_mem(bad[i].text, strlen(bad[i].text), "m.txt", &r, &d);
            CHECK_MSG(st == bad[i].st, "case %zu: %s (%s)", i, gelos_status_str(st), d.message);
            CHECK_MSG(d.line == bad[i].line, "case %zu: line %lu", i, d.line);
            CHECK_MSG(strstr(d.message, bad[i].msg) != NULL, "case %zu: %s", i, d.message);
            CHECK(r.dim == 0 && r.mean == NULL);
        }
    }
}

/* Three separated clusters with known parameters. */
static void test_gmm(void)
{
    size_t n = 9000, i, c, ok = 0;
    double *X = malloc(n * 2 * sizeof *X), cen[6];
    int *truth = malloc(n * sizeof *truth);
    static const double mu[3][2] = {{0, 0}, {8, 1}, {2, 9}}, sd[3] = {0.5, 1.5, 1.0};
    gelos_gmm g, g2;
    gelos_gmm_opts o;
    gelos_diag d;
    int cls[3];
    double *lj = malloc(n * 3 * sizeof *lj);
    gelos_diag_init(&d);
    for (i = 0; i < n; i++) {
        c = i % 3;
        truth[i] = (int)c;
        X[2 * i] = mu[c][0] + sd[c] * nrand();
        X[2 * i + 1] = mu[c][1] + sd[c] * nrand();
    }
    CHECK_OK(gelos_kmeanspp(X, n, 2, 3, 5, cen), &d);
    for (c = 0; c < 3; c++) {
        int found = 0;
        for (i = 0; i < n && !found; i++)
            found = X[2 * i] == cen[2 * c] && X[2 * i + 1] == cen[2 * c + 1];
        CHECK(found); /* centres are data points */
    }
    gelos_gmm_opts_default(&o);
    o.n_init = 4;
    CHECK_OK(gelos_gmm_fit(X, n, 2, &o, &g, &d), &d);
    CHECK(g.converged);
    CHECK_OK(gelos_gmm_fit(X, n, 2, &o, &g2, &d), &d);
    CHECK(g.lower_bound == g2.lower_bound && g.means[0] == g2.means[0]); /* deterministic */
    for (c = 0; c < 3; c++) {
        size_t k, best = 0;
        double bd = INFINITY;
        for (k = 0; k < 3; k++) {
            double dd = hypot(g.means[2 * k] - mu[c][0], g.means[2 * k + 1] - mu[c][1]);
            if (dd < bd) {
                bd = dd;
                best = k;
            }
        }
        CHECK_MSG(bd < 0.1, "cluster %zu found %.3f away", c, bd);
        CHECK_NEAR(g.weights[best], 1.0 / 3.0, 0.02);
        CHECK_NEAR(sqrt(g.covs[best * 4]), sd[c], 0.05 * sd[c]);
    }
    /* naming with the neutral at (0, 0): A = tight one at the origin,
     * B = furthest */
    {
        double neutral[2] = {0, 0};
        CHECK_OK(gelos_gmm_map_classes(&g, neutral, cls), &d);
        gelos_gmm_log_joint(&g, X, n, lj);
        (void)gelos_gmm_posteriors(lj, n, 3);
        for (i = 0; i < n; i++) {
            int b = 0;
            for (c = 1; c < 3; c++)
                if (lj[i * 3 + c] > lj[i * 3 + b])
                    b = (int)c;
            /* truth 0 -> A, 1 -> B (8,1) is furthest? (2,9) is further: C */
            ok += cls[b] == (truth[i] == 0   ? GELOS_CLASS_A
                             : truth[i] == 2 ? GELOS_CLASS_B
                                             : GELOS_CLASS_C);
        }
        CHECK_MSG(ok > n * 0.99, "%zu of %zu frames named right", ok, n);
    }
    {
        int near[3];
        CHECK_OK(gelos_gmm_map_classes_near(&g, near), &d);
        for (c = 0; c < 3; c++)
            CHECK(near[c] == (g.covs[c * 4] < 0.5 ? GELOS_CLASS_A : GELOS_CLASS_B));
    }
    gelos_gmm_free(&g);
    gelos_gmm_free(&g2);
    CHECK(gelos_gmm_fit(X, 2, 2, &o, &g, &d) == GELOS_ERR_INVALID);
    free(X);
    free(truth);
    free(lj);
}

/* Viterbi against every path of a short sequence. */
/* The best path of N frames by trying all 3^N of them. */
enum { VIT_N = 7 };
static void viterbi_brute(const double *score, const double *pen, uint8_t *bp)
{
    size_t t, code, total = 1;
    double best = -INFINITY;
    for (t = 0; t < VIT_N; t++)
        total *= 3;
    for (code = 0; code < total; code++) {
        size_t c = code;
        double s = 0;
        uint8_t p[VIT_N];
        for (t = 0; t < VIT_N; t++) {
            p[t] = (uint8_t)(c % 3);
            c /= 3;
            s += score[t * 3 + p[t]] - (t && p[t] != p[t - 1] ? pen[p[t - 1] * 3 + p[t]] : 0);
        }
        if (s > best) {
            best = s;
            memcpy(bp, p, VIT_N);
        }
    }
}

static void test_viterbi(void)
{
    double score[VIT_N * 3], pen = 1.7;
    const double flat[9] = {0, 1.7, 1.7, 1.7, 0, 1.7, 1.7, 1.7, 0};
    double pairs[9];
    uint8_t path[VIT_N], bp[VIT_N];
    size_t t, a, b, round;
    gelos_diag d;
    gelos_diag_init(&d);
    for (t = 0; t < VIT_N * 3; t++)
        score[t] = 3 * nrand();
    viterbi_brute(score, flat, bp);
    CHECK_OK(gelos_seg_viterbi(score, VIT_N, pen, path), &d);
    CHECK(memcmp(path, bp, VIT_N) == 0);
    /* a huge penalty gives one class */
    CHECK_OK(gelos_seg_viterbi(score, VIT_N, 1e9, path), &d);
    for (t = 1; t < VIT_N; t++)
        CHECK(path[t] == path[0]);
    /* a penalty for each pair of classes, asymmetric */
    for (round = 0; round < 20; round++) {
        for (t = 0; t < VIT_N * 3; t++)
            score[t] = 3 * nrand();
        for (a = 0; a < 3; a++)
            for (b = 0; b < 3; b++)
                pairs[a * 3 + b] = a == b ? 0 : 4 * fabs(nrand());
        viterbi_brute(score, pairs, bp);
        CHECK_OK(gelos_seg_viterbi_pairs(score, VIT_N, pairs, path), &d);
        CHECK(memcmp(path, bp, VIT_N) == 0);
    }
    /* A <-> C forbidden, B free: A and C never touch */
    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++)
            pairs[a * 3 + b] = (a == 0 && b == 2) || (a == 2 && b == 0) ? 1e9 : 0.1;
    for (t = 0; t < VIT_N; t++) {
        score[t * 3 + 0] = t % 2 ? 0 : 5;
        score[t * 3 + 1] = -1;
        score[t * 3 + 2] = t % 2 ? 5 : 0;
    }
    CHECK_OK(gelos_seg_viterbi_pairs(score, VIT_N, pairs, path), &d);
    for (t = 1; t < VIT_N; t++)
        CHECK(!((path[t] == 0 && path[t - 1] == 2) || (path[t] == 2 && path[t - 1] == 0)));
}

/* The test split: only A-B-A and C-B-C takes, seeded, never more than
 * the paper's share of them (19 of 147), one of a few. */
static void test_draw_split(void)
{
    const char *seqs[8] = {"A", "A-B-A", "C-B-C", "A-B-A-B-A", "C", "A-B-A", "B", "C-B-C"};
    const char **many = malloc(300 * sizeof *many);
    uint8_t t1[8], t2[8], t3[8], *tm = malloc(300);
    size_t i, n1, n2, n3, same = 1, drawn;
    CHECK(gelos_corpus_draw_split(seqs, 8, 2, 5, t1, &n1) == GELOS_OK && n1 == 1);
    CHECK(gelos_corpus_draw_split(seqs, 8, 2, 5, t2, &n2) == GELOS_OK && n2 == 1);
    for (i = 0; i < 8; i++) {
        int cand = i == 1 || i == 2 || i == 5 || i == 7;
        CHECK(!t1[i] || cand);
        same &= t1[i] == t2[i];
    }
    CHECK(same);
    CHECK(gelos_corpus_draw_split(seqs, 8, 19, 5, t3, &n3) == GELOS_OK && n3 == 1);
    CHECK(t3[1] + t3[2] + t3[5] + t3[7] == 1 && !t3[0] && !t3[3]);
    CHECK(gelos_corpus_draw_split(seqs, 1, 19, 5, t3, &n3) == GELOS_OK && n3 == 0);
    CHECK(gelos_corpus_draw_split(seqs, 0, 19, 5, t3, &n3) == GELOS_OK && n3 == 0);
    /* the paper's corpus: 147 candidates among 250 takes give 19 */
    for (i = 0; i < 250; i++)
        many[i] = i < 147 ? (i % 2 ? "A-B-A" : "C-B-C") : "A";
    CHECK(gelos_corpus_draw_split(many, 250, 19, 5, tm, &drawn) == GELOS_OK && drawn == 19);
    CHECK(gelos_corpus_draw_split(many, 250, 5, 5, tm, &drawn) == GELOS_OK && drawn == 5);
    CHECK(gelos_corpus_draw_split(many, 100, 19, 5, tm, &drawn) == GELOS_OK && drawn == 12);
    free(many);
    free(tm);
}

/* The Bhattacharyya distance against -ln of the overlap integral
 * (sqrt(p_a p_b) summed on a grid). */
static void test_bhattacharyya(void)
{
    double w[2] = {0.5, 0.5}, mu[4] = {0.0, 0.0, 2.0, 1.0};
    double cov[8] = {1.0, 0.3, 0.3, 0.5, 2.0, -0.4, -0.4, 1.5}, chol[8];
    gelos_gmm g;
    size_t c, i, j, n = 1200;
    double lo = -10, hi = 12, h = (hi - lo) / (double)n, bc = 0;
    for (c = 0; c < 2; c++) {
        const double *S = cov + 4 * c;
        double *L = chol + 4 * c;
        L[0] = sqrt(S[0]);
        L[1] = 0;
        L[2] = S[2] / L[0];
        L[3] = sqrt(S[3] - L[2] * L[2]);
    }
    memset(&g, 0, sizeof g);
    g.k = 2;
    g.dim = 2;
    g.weights = w;
    g.means = mu;
    g.covs = cov;
    g.chol = chol;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double x[2] = {lo + h * ((double)i + 0.5), lo + h * ((double)j + 0.5)}, p[2];
            for (c = 0; c < 2; c++) {
                const double *S = cov + 4 * c, *m = mu + 2 * c;
                double det = S[0] * S[3] - S[1] * S[2], dx = x[0] - m[0], dy = x[1] - m[1];
                double q = (S[3] * dx * dx - 2 * S[1] * dx * dy + S[0] * dy * dy) / det;
                p[c] = exp(-0.5 * q) / (2 * M_PI * sqrt(det));
            }
            bc += sqrt(p[0] * p[1]) * h * h;
        }
    CHECK_NEAR(gelos_gmm_bhattacharyya(&g, 0, 1), -log(bc), 1e-6);
    CHECK_NEAR(gelos_gmm_bhattacharyya(&g, 1, 0), -log(bc), 1e-6);
    CHECK_NEAR(gelos_gmm_bhattacharyya(&g, 0, 0), 0.0, 1e-12);
    CHECK(isnan(gelos_gmm_bhattacharyya(&g, 0, 2)));
}

static void test_runs_and_labels(void)
{
    uint8_t c[12] = {0, 0, 0, 1, 0, 0, 1, 1, 1, 1, 2, 2}, back[12];
    gelos_seg_run runs[8];
    char seq[64];
    gelos_htk_lab lab;
    gelos_segment_score_result r;
    gelos_diag d;
    gelos_diag_init(&d);
    CHECK(gelos_seg_runs(c, 12, runs, 8) == 5);
    CHECK(runs[1].cls == 1 && runs[1].start == 3 && runs[1].end == 4);
    gelos_seg_sequence(c, 12, seq, sizeof seq);
    CHECK(strcmp(seq, "A-B-A-B-C") == 0);
    gelos_seg_min_duration(c, 12, NULL, 2);
    gelos_seg_sequence(c, 12, seq, sizeof seq);
    CHECK_MSG(strcmp(seq, "A-B-C") == 0, "%s", seq);
    CHECK(c[3] == 0 && c[6] == 1);
    CHECK_OK(gelos_seg_to_lab(c, 12, 100.0, &lab), &d);
    CHECK(lab.n == 3 && lab.segs[0].end == 600000 && strcmp(lab.segs[2].label, "C") == 0);
    CHECK_OK(gelos_seg_from_lab(&lab, 100.0, back, 12, &d), &d);
    CHECK(memcmp(back, c, 12) == 0);
    memset(&r, 0, sizeof r);
    back[0] = 2;
    CHECK_OK(gelos_segment_score_take(back, 12, 100.0, &lab, &r, &d), &d);
    CHECK(r.n_frames == 12 && r.n_frames_agree == 11 && r.n_seq_correct == 0);
    CHECK(r.confusion[0][2] == 1);
    gelos_htk_lab_free(&lab);
    CHECK(gelos_seq_category("A-B-A") == GELOS_SEQ_ABA &&
          gelos_seq_category("B") == GELOS_SEQ_OTHER);
    CHECK(strcmp(gelos_seq_category_name(GELOS_SEQ_CBC), "C-B-C") == 0);
    /* the minimum duration gives a short run to the neighbour scoring it best */
    {
        uint8_t e[6] = {0, 0, 1, 2, 2, 2};
        double sc[18] = {0};
        sc[2 * 3 + 0] = -5;
        sc[2 * 3 + 2] = -1;
        gelos_seg_min_duration(e, 6, sc, 2);
        CHECK(e[2] == 2);
    }
}

/* Neutral removal (median of the session) and gap filling on two tiny
 * takes of one session. */
static void test_data_from_takes(void)
{
    gelos_take t[2];
    gelos_corpus_data sd;
    gelos_diag d;
    size_t i, f;
    gelos_diag_init(&d);
    for (i = 0; i < 2; i++) {
        CHECK(gelos_take_alloc(&t[i], 5, 2, 0) == GELOS_OK);
        gelos_take_set_str(&t[i].name, i ? "s1_u2" : "s1_u1");
        gelos_take_set_str(&t[i].session, "s1");
        gelos_take_set_marker_name(&t[i], 0, "M1");
        gelos_take_set_marker_name(&t[i], 1, "M2");
        t[i].rate = 100;
        for (f = 0; f < 5; f++) {
            double p[3] = {10.0 + (f == 2 ? 4.0 : 0.0), 20, 30}, q[3] = {1, 2, 3};
            gelos_take_set_sample(&t[i], f, 0, p, GELOS_SAMPLE_OBSERVED);
            if (!(i == 1 && (f == 1 || f == 2)))
                gelos_take_set_sample(&t[i], f, 1, q, GELOS_SAMPLE_OBSERVED);
        }
    }
    /* a gap of M2 in frames 1-2 of the second take, with a step around it */
    {
        double a[3] = {1, 2, 3}, b[3] = {4, 2, 3};
        gelos_take_set_sample(&t[1], 0, 1, a, GELOS_SAMPLE_OBSERVED);
        gelos_take_set_sample(&t[1], 3, 1, b, GELOS_SAMPLE_OBSERVED);
    }
    CHECK_OK(gelos_corpus_data_from_takes(t, 2, 0, &sd, &d), &d);
    CHECK(sd.n == 10 && sd.face_dim == 6 && sd.offset[1] == 5 && sd.n_filled == 2);
    CHECK_NEAR(sd.face[0], 0.0, 1e-12);               /* median neutral x of M1 is 10 */
    CHECK_NEAR(sd.face[2 * 6 + 0], 4.0, 1e-12);       /* the deformation at frame 2 */
    CHECK_NEAR(sd.face[(5 + 1) * 6 + 3], 1.0, 1e-12); /* gap: 1 -> 4 over 3 frames, minus 1 */
    CHECK_NEAR(sd.face[(5 + 2) * 6 + 3], 2.0, 1e-12);
    CHECK_NEAR(sd.neutral[0], 10.0, 1e-12);
    gelos_corpus_data_free(&sd);
    gelos_take_set_marker_name(&t[1], 1, "Other");
    CHECK(gelos_corpus_data_from_takes(t, 2, 0, &sd, &d) == GELOS_ERR_INVALID);
    CHECK(strstr(d.message, "Other") != NULL);
    gelos_take_free(&t[0]);
    gelos_take_free(&t[1]);
}

static void test_dump(void)
{
    double X[6] = {1, 2, 3, -4.5, 1e300, 0.1};
    char path[512];
    FILE *f;
    unsigned char b[72];
    gelos_diag d;
    gelos_diag_init(&d);
    snprintf(path, sizeof path, "%s/dump.f64", GELOS_TEST_TMP);
    CHECK_OK(gelos_segment_dump(path, X, 3, 2, &d), &d);
    f = fopen(path, "rb");
    CHECK(f && fread(b, 1, sizeof b, f) == 72);
    if (f)
        fclose(f);
    CHECK(memcmp(b, "GELOSMAT", 8) == 0 && b[8] == 3 && b[16] == 2);
    {
        double v;
        uint64_t u = 0;
        int k;
        for (k = 7; k >= 0; k--)
            u = (u << 8) | b[24 + 3 * 8 + k];
        memcpy(&v, &u, 8);
        CHECK(v == -4.5);
    }
}

/* The stage on a small synthetic corpus, scored against its truth. */
static void test_corpus(void)
{
    fixture_corpus fc;
    const char *raw = fc.raw, *corpus = fc.corpus;
    char path[800];
    gelos_segment_opts o;
    gelos_segment_summary s;
    gelos_segment_score_result sc;
    gelos_pca_model m;
    gelos_diag d;
    gelos_diag_init(&d);
    CHECK_OK(fixture_corpus_make("segment_corpus", 24, 7, &fc, &d), &d);

    gelos_segment_opts_default(&o);
    o.source = GELOS_CORPUS_SOURCE_TAKES;
    o.gmm.n_init = 3;
    snprintf(path, sizeof path, "%s/truth", raw);
    o.truth_dir = path;
    o.n_test = 5;
    o.figure_sink = gelos_figure_sink_png;
    CHECK_OK(gelos_segment_corpus(corpus, &o, NULL, NULL, &s, &d), &d);
    CHECK(s.n_takes == 24 && s.face_dim == 99 && s.scored);
    CHECK(s.face_cumvar[0] > 0.5 && s.face_cumvar[9] > s.face_cumvar[3]);
    CHECK(s.n_test <= 5);
    CHECK_MSG(s.variants[4].frame_agreement > 0.9, "refined frames %.3f",
              s.variants[4].frame_agreement);
    CHECK(s.variants[2].frame_agreement > s.variants[0].frame_agreement);
    {
        static const char *const files[] = {"pca_face.txt",
                                            "pca_head.txt",
                                            "report.txt",
                                            "report.json",
                                            "face_variance.png",
                                            "head_variance.png",
                                            "face_pc_modes.png",
                                            "face_pc_markers.png",
                                            "gmm_pc12.png",
                                            "segmentation_examples.png",
                                            "labels/s1_u001.face.lab"};
        size_t i;
        for (i = 0; i < sizeof files / sizeof files[0]; i++) {
            char p[900];
            snprintf(p, sizeof p, "%s/segment/%s", corpus, files[i]);
            CHECK_MSG(file_exists(p), "%s missing", p);
        }
    }
    {
        /* the split is in the manifest */
        gelos_split sp;
        CHECK_OK(gelos_manifest_get_split(corpus, &sp, &d), &d);
        CHECK(sp.n_test == s.n_test && sp.n_test + sp.n_train == 24 && sp.seed == 1);
        CHECK(sp.stage && strcmp(sp.stage, "segment") == 0);
        gelos_split_free(&sp);
    }
    {
        char p[900], labels[900];
        snprintf(p, sizeof p, "%s/segment/pca_face.txt", corpus);
        CHECK_OK(gelos_pca_model_read_path(p, &m, &d), &d);
        CHECK(m.dim == 99 && strcmp(m.names[0], "ForeheadL.x") == 0);
        gelos_pca_model_free(&m);
        snprintf(labels, sizeof labels, "%s/segment/labels", corpus);
        CHECK_OK(gelos_segment_score(labels, path, 100.0, &sc, &d), &d);
        CHECK(sc.n_takes == 24);
        CHECK_NEAR(sc.frame_agreement, s.variants[4].frame_agreement, 1e-3);
    }
    /* subset fitting, and an unknown take in the subset */
    {
        const char *sub[3] = {"s1_u001", "s1_u002", "s1_u003"};
        o.subset = sub;
        o.n_subset = 3;
        o.pictures = 0;
        CHECK_OK(gelos_segment_corpus(corpus, &o, NULL, NULL, &s, &d), &d);
        sub[2] = "nope";
        CHECK(gelos_segment_corpus(corpus, &o, NULL, NULL, &s, &d) == GELOS_ERR_NOT_FOUND);
        CHECK(strstr(d.message, "nope") != NULL);
    }
    CHECK(gelos_segment_corpus(raw, NULL, NULL, NULL, NULL, &d) == GELOS_ERR_NOT_FOUND);
}

/* The real ARENA facial capture (singing): the PCA report and pictures. */
static void test_real_facial(void)
{
    char buf[1024], root[600], p[800];
    const char *path = tu_shared_data("c3d/s29_Facial-Sing.c3d", buf, sizeof buf);
    gelos_take raw, can;
    gelos_markerset ms;
    gelos_segment_opts o;
    gelos_segment_summary s;
    gelos_diag d;
    if (!path)
        return;
    gelos_diag_init(&d);
    snprintf(root, sizeof root, "%s/segment_s29", GELOS_TEST_TMP);
    snprintf(p, sizeof p, "%s/takes", root);
    CHECK_OK(gelos_mkdirs(p, &d), &d);
    CHECK_OK(gelos_c3d_load_take(path, &raw, &d), &d);
    CHECK_OK(gelos_markerset_load("arena-facial", &ms, &d), &d);
    CHECK_OK(gelos_ingest_canonical(&ms, &raw, &can, NULL, &d), &d);
    gelos_take_set_str(&can.name, "s29_Facial-Sing");
    snprintf(p, sizeof p, "%s/takes/s29_Facial-Sing.c3d", root);
    CHECK_OK(gelos_c3d_write_take_path(p, &can, &d), &d);
    gelos_segment_opts_default(&o);
    o.source = GELOS_CORPUS_SOURCE_TAKES;
    o.figure_sink = gelos_figure_sink_png;
    CHECK_OK(gelos_segment_corpus(root, &o, NULL, NULL, &s, &d), &d);
    CHECK(s.n_takes == 1 && s.n_frames == 3000 && s.face_dim == 93);
    CHECK(s.face_cumvar[0] > 0.2 && s.face_cumvar[9] > 0.9);
    snprintf(p, sizeof p, "%s/segment/face_pc_modes.png", root);
    CHECK(file_exists(p));
    /* the report says what the GMM found in singing, naming the markers PC1
     * moves most (the file's markers carry ARENA's "sectionN-M" names) */
    snprintf(p, sizeof p, "%s/segment/report.txt", root);
    {
        FILE *f = fopen(p, "rb");
        char text[65536];
        size_t n = f ? fread(text, 1, sizeof text - 1, f) : 0;
        text[n] = 0;
        if (f)
            fclose(f);
        CHECK(strstr(text, "what it finds: B holds") != NULL);
        CHECK(strstr(text, "Bhattacharyya distances: A-B") != NULL);
        CHECK(strstr(text, "PC1 moves mostly section") != NULL);
    }
    gelos_take_free(&raw);
    gelos_take_free(&can);
    gelos_markerset_free(&ms);
}

int main(void)
{
    test_pca_closed_form();
    test_pca_rmse_identity();
    test_pca_rmse_direct();
    test_exp_nonpos();
    test_pca_model_file();
    test_gmm();
    test_viterbi();
    test_draw_split();
    test_bhattacharyya();
    test_runs_and_labels();
    test_data_from_takes();
    test_dump();
    test_corpus();
    test_real_facial();
    return tu_finish("test_segment");
}
