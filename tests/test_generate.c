/* hmm/: the generation stages on a small voice built here: hts_engine's
 * duration rules (the -vp example of the notes: means 10/20/10, variance
 * 4, labels of 15/35/10 frames), MSD boundaries, GV_OFF_CONTEXT, the
 * errors and allocation failures. gen_slt.sh compares the whole with
 * /usr/bin/hts_engine on a real voice. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_generate.h"
#include "testutil.h"

/* 3 states; stream 0 "x" (2 statics, GV), stream 1 "lf0" (MSD: labels
 * "*-u+*" unvoiced), both with windows 1; -0.5 0 0.5; 1 -2 1. */
static void make_voice(gelos_voice *v)
{
    const char *pu[] = {"*-u+*"};
    size_t i, k, j;
    gelos_voice_init(v);
    strcpy(v->format_version, "1.0");
    strcpy(v->name, "test");
    v->sampling_frequency = 100;
    v->frame_period = 1;
    v->rate = 100;
    v->n_states = 3;
    gelos_hts_qset_add(&v->questions, "C-u", pu, 1);
    v->n_gv_off = 1;
    v->gv_off = gelos_calloc(1, sizeof *v->gv_off);
    v->gv_off[0] = gelos_strdup("*-sil+*");
    v->dur_tree.nodes = gelos_calloc(1, sizeof *v->dur_tree.nodes);
    v->dur_tree.nodes[0] = (gelos_tree_node){-1, -1, -1, 0};
    v->dur_tree.n_nodes = 1;
    v->dur_tree.n_pdfs = 1;
    v->dur_pdf = gelos_calloc(6, sizeof *v->dur_pdf);
    v->dur_pdf[0] = 10, v->dur_pdf[1] = 20, v->dur_pdf[2] = 10;
    v->dur_pdf[3] = v->dur_pdf[4] = v->dur_pdf[5] = 4;
    v->n_streams = 2;
    v->streams = gelos_calloc(2, sizeof *v->streams);
    for (i = 0; i < 2; i++) {
        gelos_vstream *vs = &v->streams[i];
        strcpy(vs->name, i ? "lf0" : "x");
        vs->vector_length = i ? 1 : 2;
        vs->n_windows = 3;
        vs->win_len[0] = 1, vs->win[0][0] = 1;
        vs->win_len[1] = 3, vs->win[1][0] = -0.5, vs->win[1][2] = 0.5;
        vs->win_len[2] = 3, vs->win[2][0] = 1, vs->win[2][1] = -2, vs->win[2][2] = 1;
        vs->is_msd = (int)i;
        vs->trees = gelos_calloc(3, sizeof *vs->trees);
        vs->pdf = gelos_calloc(3, sizeof *vs->pdf);
        for (k = 0; k < 3; k++) {
            size_t size = gelos_vstream_pdf_size(vs), w = vs->vector_length * 3;
            gelos_tree *t = &vs->trees[k];
            t->nodes = gelos_calloc(3, sizeof *t->nodes);
            t->n_nodes = 3;
            t->n_pdfs = 2;
            t->nodes[0] = (gelos_tree_node){0, 1, 2, -1};
            t->nodes[1] = (gelos_tree_node){-1, -1, -1, 0}; /* NO: voiced */
            t->nodes[2] = (gelos_tree_node){-1, -1, -1, 1}; /* YES: "-u+" */
            vs->pdf[k] = gelos_calloc(2 * size, sizeof *vs->pdf[k]);
            for (j = 0; j < 2; j++) {
                double *p = vs->pdf[k] + j * size;
                size_t q;
                for (q = 0; q < w; q++) {
                    p[q] = q < vs->vector_length ? (double)(k + 1) * (j ? -1.0 : 1.0) : 0;
                    p[w + q] = q < vs->vector_length ? 0.5 : 0.1;
                }
                if (vs->is_msd)
                    p[2 * w] = j ? 0.2 : 0.9;
            }
        }
        vs->use_gv = i == 0;
        if (vs->use_gv) {
            vs->gv_tree.nodes = gelos_calloc(1, sizeof *vs->gv_tree.nodes);
            vs->gv_tree.nodes[0] = (gelos_tree_node){-1, -1, -1, 0};
            vs->gv_tree.n_nodes = 1;
            vs->gv_tree.n_pdfs = 1;
            vs->gv_pdf = gelos_calloc(4, sizeof *vs->gv_pdf);
            vs->gv_pdf[0] = vs->gv_pdf[1] = 2.0;  /* target variances */
            vs->gv_pdf[2] = vs->gv_pdf[3] = 50.0; /* precisions */
        }
    }
}

/* Labels "a-<c>+b" with end times at the given frames (100 fps; 0: untimed). */
static void make_labels(gelos_htk_lab *lab, const char *const *c, const int *end, size_t n)
{
    size_t i;
    long long t0 = 0;
    gelos_htk_lab_init(lab);
    for (i = 0; i < n; i++) {
        char s[64];
        snprintf(s, sizeof s, "a-%s+b", c[i]);
        if (end)
            gelos_htk_lab_add(lab, t0, end[i] * 100000LL, s);
        else
            gelos_htk_lab_add(lab, -1, -1, s);
        if (end)
            t0 = end[i] * 100000LL;
    }
}

static void test_durations(void)
{
    const char *c[] = {"v", "v", "v"};
    const int ends[] = {15, 50, 60};
    const size_t want_vp[9] = {1, 12, 2, 9, 18, 8, 1, 8, 1};
    gelos_voice v;
    gelos_htk_lab lab;
    gelos_gen g;
    gelos_gen_opts o;
    gelos_diag d;
    size_t i, sum, one[3];
    make_voice(&v);
    CHECK_OK(gelos_voice_check(&v, &d), &d);
    gelos_gen_opts_default(&o);
    gelos_diag_init(&d);

    /* without times: the rounded means */
    make_labels(&lab, c, ends, 3);
    CHECK_OK(gelos_generate(&v, &lab, &o, &g, &d), &d);
    CHECK(g.n_frames == 120 && g.dur[0] == 10 && g.dur[1] == 20 && g.dur[8] == 10);
    CHECK(gelos_gen_label_frames(&g, 1) == 40);
    gelos_gen_free(&g);

    /* with them (hts_engine -vp) */
    o.label_times = 1;
    CHECK_OK(gelos_generate(&v, &lab, &o, &g, &d), &d);
    for (i = 0; i < 9; i++)
        CHECK_MSG(g.dur && g.dur[i] == want_vp[i], "state %zu: %zu, expected %zu", i,
                  g.dur ? g.dur[i] : 0, want_vp[i]);
    CHECK(g.n_frames == 60);
    gelos_gen_free(&g);

    /* speed 2: 60 frames by the maximum-likelihood rule */
    o.label_times = 0;
    o.speed = 2;
    CHECK_OK(gelos_generate(&v, &lab, &o, &g, &d), &d);
    for (sum = 0, i = 0; i < 9; i++)
        sum += g.dur[i];
    CHECK(g.n_frames == 60 && sum == 60);
    /* rho = -60/36: 3,13,3 each, then the 3 missing frames to the first
     * states closest to rho, one at a time */
    {
        const size_t want[9] = {4, 14, 4, 3, 13, 3, 3, 13, 3};
        for (i = 0; i < 9; i++)
            CHECK_MSG(g.dur[i] == want[i], "state %zu: %zu, expected %zu", i, g.dur[i], want[i]);
    }
    gelos_gen_free(&g);

    /* a total too short for the states */
    o.speed = 1;
    o.total_frames = 8;
    CHECK(gelos_generate(&v, &lab, &o, &g, &d) == GELOS_ERR_RANGE);
    CHECK(strstr(d.message, "8 frames for 9 states") != NULL && g.dur == NULL);
    o.total_frames = 9; /* exactly one frame each is allowed */
    CHECK_OK(gelos_generate(&v, &lab, &o, &g, &d), &d);
    CHECK(g.n_frames == 9 && g.dur[4] == 1);
    gelos_gen_free(&g);
    gelos_htk_lab_free(&lab);

    /* a timed label shorter than its states */
    {
        const int e2[] = {15, 17, 60};
        o.total_frames = 0;
        o.label_times = 1;
        make_labels(&lab, c, e2, 3);
        CHECK(gelos_generate(&v, &lab, &o, &g, &d) == GELOS_ERR_RANGE);
        CHECK(strstr(d.message, "label 2") != NULL && strstr(d.message, "2 frames for 3") != NULL);
        gelos_htk_lab_free(&lab);
    }
    /* label times asked for, none given */
    make_labels(&lab, c, NULL, 3);
    CHECK(gelos_generate(&v, &lab, &o, &g, &d) == GELOS_ERR_INVALID);
    gelos_htk_lab_free(&lab);

    /* the rule on its own */
    {
        const double m[3] = {10, 20, 10}, var[3] = {4, 4, 4};
        CHECK(gelos_gen_dur_total(m, var, 3, 2.4, one) == GELOS_ERR_RANGE);
        CHECK(one[0] == 1 && one[1] == 1 && one[2] == 1);
        CHECK_OK(gelos_gen_dur_total(m, var, 3, 14.6, one), NULL);
        CHECK(one[0] == 1 && one[1] == 12 && one[2] == 2);
    }
    gelos_voice_free(&v);
    printf("durations: rounded means, -vp's 1,12,2 / 9,18,8 / 1,8,1, speed, totals\n");
}

static void test_msd_and_gv(void)
{
    const char *c[] = {"v", "u", "sil", "v"};
    gelos_voice v;
    gelos_htk_lab lab;
    gelos_gen g;
    gelos_diag d;
    gelos_gen_opts o;
    const gelos_gen_stream *x, *f0;
    size_t t, n_sil = 0, last_voiced;
    make_voice(&v);
    make_labels(&lab, c, NULL, 4);
    gelos_gen_opts_default(&o);
    gelos_diag_init(&d);
    CHECK_OK(gelos_generate(&v, &lab, &o, &g, &d), &d);
    x = &g.streams[0];
    f0 = &g.streams[1];
    /* 40 frames a label; the "u" label is unvoiced */
    CHECK(g.n_frames == 160 && f0->n_seq == 120 && x->n_seq == 160);
    CHECK(f0->voiced[39] == 1 && f0->voiced[40] == 0 && f0->voiced[79] == 0 && f0->voiced[80] == 1);
    /* at the last voiced frame before the gap only the static constrains */
    last_voiced = 39;
    CHECK(f0->frame_ivar[last_voiced * 3 + 0] == 2.0);
    CHECK(f0->frame_ivar[last_voiced * 3 + 1] == 0 && f0->frame_ivar[last_voiced * 3 + 2] == 0);
    CHECK(f0->frame_ivar[38 * 3 + 1] == 10.0);
    /* and the first frame after it (sequence index 40) */
    CHECK(f0->frame_ivar[40 * 3 + 1] == 0 && f0->frame_ivar[41 * 3 + 1] == 10.0);
    /* the sequence's ends: dynamics unused at frame 0 and T-1 of stream x */
    CHECK(x->frame_ivar[0 * 6 + 2] == 0 && x->frame_ivar[159 * 6 + 4] == 0 &&
          x->frame_ivar[1 * 6 + 2] == 10.0);
    /* GV_OFF_CONTEXT: the sil label's frames take no part */
    CHECK(x->use_gv && !f0->use_gv && x->gv_switch[6] == 0 && x->gv_switch[5] == 1);
    for (t = 0; t < x->n_seq; t++)
        n_sil += !x->frame_gv[t];
    CHECK(n_sil == 40 && x->n_gv == 120);
    /* the sil frames keep their MLPG values: compare with GV off */
    {
        gelos_gen h;
        double var_on = 0, var_off = 0, m_on = 0, m_off = 0;
        size_t n = 0;
        o.use_gv = 0;
        CHECK_OK(gelos_generate(&v, &lab, &o, &h, &d), &d);
        CHECK(!h.streams[0].use_gv);
        for (t = 0; t < 160; t++)
            if (x->frame_gv[t]) {
                m_on += x->par[t * 2];
                m_off += h.streams[0].par[t * 2];
                n++;
            }
        m_on /= (double)n, m_off /= (double)n;
        for (t = 0; t < 160; t++) {
            if (!x->frame_gv[t]) {
                CHECK(x->par[t * 2] == h.streams[0].par[t * 2]);
                continue;
            }
            var_on += (x->par[t * 2] - m_on) * (x->par[t * 2] - m_on) / (double)n;
            var_off +=
                (h.streams[0].par[t * 2] - m_off) * (h.streams[0].par[t * 2] - m_off) / (double)n;
        }
        /* GV pulls the variance towards its mean, 2 */
        CHECK_MSG(fabs(var_on - 2.0) < fabs(var_off - 2.0), "variance %g with GV, %g without",
                  var_on, var_off);
        printf("GV: variance %.4f with GV (target 2), %.4f without\n", var_on, var_off);
        gelos_gen_free(&h);
    }
    gelos_gen_free(&g);
    gelos_htk_lab_free(&lab);
    gelos_voice_free(&v);
}

static void test_errors(void)
{
    const char *c[] = {"v", "u"};
    gelos_voice v;
    gelos_htk_lab lab;
    gelos_gen g;
    gelos_diag d;
    FILE *f = tmpfile();
    make_voice(&v);
    make_labels(&lab, c, NULL, 2);
    gelos_diag_init(&d);
    /* a tree whose YES child is out of range: label 2 reaches no leaf */
    v.streams[1].trees[1].nodes[0].yes = 99;
    CHECK(gelos_generate(&v, &lab, NULL, &g, &d) == GELOS_ERR_NOT_FOUND);
    CHECK_MSG(strstr(d.message, "label 2") && strstr(d.message, "lf0 tree of state 2"), "%s",
              d.message);
    CHECK(g.streams == NULL && g.dur == NULL && g.n_labels == 0);
    v.streams[1].trees[1].nodes[0].yes = 2;
    CHECK_OK(gelos_generate(&v, &lab, NULL, &g, &d), &d);
    CHECK(gelos_gen_write_stream(f, &g, 2, &d) == GELOS_ERR_RANGE &&
          strstr(d.message, "streams 0 to 1"));
    CHECK_OK(gelos_gen_write_stream(f, &g, 1, &d), &d);
    CHECK(ftell(f) == 80 * 4);
    {
        float x[80];
        rewind(f);
        CHECK(fread(x, 4, 80, f) == 80);
        CHECK(x[0] > 0 && x[40] == (float)GELOS_GEN_UNVOICED && x[79] == (float)GELOS_GEN_UNVOICED);
    }
    gelos_gen_free(&g);
    gelos_gen_free(&g); /* twice, and NULL */
    gelos_gen_free(NULL);
    gelos_htk_lab_free(&lab);
    gelos_htk_lab_init(&lab);
    CHECK(gelos_generate(&v, &lab, NULL, &g, &d) == GELOS_ERR_INVALID);
    gelos_voice_free(&v);
    fclose(f);
}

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
    const char *c[] = {"v", "u", "sil", "v"};
    gelos_voice v;
    gelos_htk_lab lab;
    long k;
    int done = 0, wrong = 0, leaks = 0, nomem = 0;
    make_voice(&v);
    make_labels(&lab, c, NULL, 4);
    for (k = 1; k < 500 && !done; k++) {
        fail_alloc fa = {0, k, 0, 0};
        gelos_allocator a = {fa_malloc, fa_realloc, fa_free, &fa};
        gelos_gen g;
        gelos_diag d;
        gelos_status st;
        gelos_diag_init(&d);
        gelos_set_allocator(&a);
        st = gelos_generate(&v, &lab, NULL, &g, &d);
        if (st == GELOS_OK && !fa.failed)
            done = 1;
        else if (st == GELOS_ERR_NOMEM && g.streams == NULL && strstr(d.message, "out of memory"))
            nomem++;
        else
            wrong++;
        gelos_gen_free(&g);
        gelos_set_allocator(NULL);
        if (fa.live != 0)
            leaks++;
    }
    CHECK_MSG(done, "never succeeded");
    CHECK_MSG(nomem >= 20, "only %d allocations failed", nomem);
    CHECK_MSG(wrong == 0, "%d failures without a clean GELOS_ERR_NOMEM", wrong);
    CHECK_MSG(leaks == 0, "%d runs leaked", leaks);
    printf("allocation failures: each of %d allocations failing gives NOMEM, no leak\n", nomem);
    gelos_htk_lab_free(&lab);
    gelos_voice_free(&v);
}

int main(void)
{
    test_durations();
    test_msd_and_gv();
    test_errors();
    test_alloc_failures();
    printf("test_generate: %d checks, %d failed\n", tu_checks, tu_failures);
    return tu_failures ? 1 : 0;
}
