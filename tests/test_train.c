/* Tests of the HSMM trainer (hmm/gelos_hsmm.h): recovery of a known HSMM
 * from sequences sampled from it, the log-likelihood never decreasing
 * within an EM stage, the same model whatever the number of threads and
 * however the takes are shared between processes, and located errors. */
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <string.h>

#include "gelos_hsmm.h"
#include "testutil.h"

#define S 5
#define DIM 12
#define NCLS 3

static const char *const cls_name[NCLS] = {"A", "B", "C"};

typedef struct truth {
    double mean[NCLS][S][DIM], var[NCLS][S][DIM], dmean[NCLS][S], dvar[NCLS][S];
} truth;

static uint64_t rng = 0x243f6a8885a308d3ULL;

static double uni(void)
{
    rng ^= rng << 13, rng ^= rng >> 7, rng ^= rng << 17;
    return (double)(rng >> 11) * (1.0 / 9007199254740992.0);
}

static double gauss(void)
{
    double u = uni(), v = uni();
    if (u < 1e-300)
        u = 1e-300;
    return sqrt(-2 * log(u)) * cos(6.283185307179586 * v);
}

typedef struct corpus {
    gelos_train_data data;
    gelos_train_take *takes;
    gelos_train_seg *segs;
    float *obs;
    char (*full)[32];
    char (*names)[24]; /* "t" and up to 20 digits */
    gelos_hts_qset qs;
} corpus;

static void corpus_free(corpus *c)
{
    free(c->takes);
    free(c->segs);
    free(c->obs);
    free(c->full);
    free(c->names);
    gelos_hts_qset_free(&c->qs);
}

/* n sequences of the shapes A-B-A, C-B-C, A-B-A-B-A, C-B-C-B-C, A-C-A: each unit's
 * states last round(N(dmean, dvar)) frames (at least 1), each frame drawn
 * from its state's Gaussian. */
static void make_corpus(corpus *c, const truth *tr, size_t n)
{
    static const char *const shapes[5] = {"ABA", "CBC", "ABABA", "CBCBC", "ACA"};
    size_t max_units = 5, max_frames = 0, seg = 0, frame = 0;
    memset(c, 0, sizeof *c);
    c->takes = calloc(n, sizeof *c->takes);
    c->segs = calloc(n * max_units, sizeof *c->segs);
    c->full = calloc(n * max_units, sizeof *c->full);
    c->names = calloc(n, sizeof *c->names);
    max_frames = n * max_units * S * 40;
    c->obs = malloc(max_frames * DIM * sizeof *c->obs);
    for (size_t i = 0; i < n; i++) {
        const char *sh = shapes[i % 5];
        size_t nu = strlen(sh), t0 = frame;
        snprintf(c->names[i], sizeof c->names[i], "t%03zu", i);
        c->takes[i].name = c->names[i];
        c->takes[i].seg = &c->segs[seg];
        for (size_t u = 0; u < nu; u++) {
            int k = sh[u] - 'A';
            size_t start = frame - t0;
            for (size_t s = 0; s < S; s++) {
                long dlen = lround(tr->dmean[k][s] + sqrt(tr->dvar[k][s]) * gauss());
                if (dlen < 1)
                    dlen = 1;
                for (long f = 0; f < dlen; f++, frame++)
                    for (size_t q = 0; q < DIM; q++)
                        c->obs[frame * DIM + q] =
                            (float)(tr->mean[k][s][q] + sqrt(tr->var[k][s][q]) * gauss());
            }
            snprintf(c->full[seg], sizeof c->full[seg], "%c-%c+%c", u ? sh[u - 1] : 'x', sh[u],
                     u + 1 < nu ? sh[u + 1] : 'x');
            c->segs[seg].start = start;
            c->segs[seg].end = frame - t0;
            c->segs[seg].full = c->full[seg];
            c->segs[seg].mono = cls_name[k];
            c->segs[seg].line = u + 1;
            seg++;
            c->takes[i].n_seg++;
        }
        c->takes[i].n_frames = frame - t0;
    }
    for (size_t i = 0, f = 0; i < n; i++) {
        c->takes[i].obs = c->obs + f * DIM;
        f += c->takes[i].n_frames;
    }
    gelos_hts_qset_init(&c->qs);
    for (int k = 0; k < NCLS + 1; k++) {
        char name[16], pat[16];
        const char *p = pat;
        char ch = k < NCLS ? (char)('A' + k) : 'x';
        snprintf(name, sizeof name, "L-%c", ch), snprintf(pat, sizeof pat, "%c-*", ch);
        gelos_hts_qset_add(&c->qs, name, &p, 1);
        if (k < NCLS) {
            snprintf(name, sizeof name, "C-%c", ch), snprintf(pat, sizeof pat, "*-%c+*", ch);
            gelos_hts_qset_add(&c->qs, name, &p, 1);
        }
        snprintf(name, sizeof name, "R-%c", ch), snprintf(pat, sizeof pat, "*+%c", ch);
        gelos_hts_qset_add(&c->qs, name, &p, 1);
    }
    c->data.stream = "face";
    c->data.rate = 100;
    c->data.dim = DIM;
    c->data.n_windows = 3;
    c->data.win_len[0] = 1;
    c->data.win[0][0] = 1;
    c->data.win_len[1] = 3;
    c->data.win[1][0] = -0.5, c->data.win[1][2] = 0.5;
    c->data.win_len[2] = 3;
    c->data.win[2][0] = 1, c->data.win[2][1] = -2, c->data.win[2][2] = 1;
    c->data.qs = &c->qs;
    c->data.n_takes = n;
    c->data.takes = c->takes;
}

static void make_truth(truth *tr)
{
    for (int k = 0; k < NCLS; k++)
        for (size_t s = 0; s < S; s++) {
            for (size_t q = 0; q < DIM; q++) {
                tr->mean[k][s][q] = 8 * (uni() - 0.5);
                tr->var[k][s][q] = 0.5 + 1.5 * uni();
            }
            tr->dmean[k][s] = 12 + 12 * uni();
            tr->dvar[k][s] = 1 + 3 * uni();
        }
}

static void test_recovery(void)
{
    truth tr;
    corpus c;
    gelos_voice v;
    gelos_train_log log;
    gelos_train_opts o;
    gelos_diag d;
    double worst_mean = 0, worst_ratio = 1, worst_dur = 0;
    int decreases = 0;

    make_truth(&tr);
    make_corpus(&c, &tr, 300);
    gelos_train_opts_default(&o);
    o.jobs = 2;
    gelos_diag_init(&d);
    CHECK_OK(gelos_train(&c.data, &o, &v, &log, &d), &d);
    if (v.n_streams != 1) {
        corpus_free(&c);
        return;
    }
    for (int k = 0; k < NCLS; k++) {
        char label[8];
        int32_t dp;
        snprintf(label, sizeof label, "x-%c+x", 'A' + k);
        dp = gelos_tree_lookup(&v.dur_tree, &v.questions, label);
        CHECK(dp >= 0);
        for (size_t s = 0; s < S; s++) {
            int32_t p = gelos_tree_lookup(&v.streams[0].trees[s], &v.questions, label);
            const double *pdf = v.streams[0].pdf[s] + (size_t)p * 2 * DIM;
            CHECK(p >= 0);
            for (size_t q = 0; q < DIM; q++) {
                double e = fabs(pdf[q] - tr.mean[k][s][q]) / sqrt(tr.var[k][s][q]);
                double r = pdf[DIM + q] / tr.var[k][s][q];
                if (e > worst_mean)
                    worst_mean = e;
                if (fabs(r - 1) > fabs(worst_ratio - 1))
                    worst_ratio = r;
            }
            if (dp >= 0) {
                double e = fabs(v.dur_pdf[(size_t)dp * 2 * S + s] - tr.dmean[k][s]);
                if (e > worst_dur)
                    worst_dur = e;
            }
        }
    }
    printf("recovery: means within %.4f sd, variance ratios within %.4f, duration means within "
           "%.3f frames; leaves per state:",
           worst_mean, worst_ratio, worst_dur);
    for (size_t s = 0; s < S; s++)
        printf(" %zu", v.streams[0].trees[s].n_pdfs);
    printf(", durations %zu\n", v.dur_tree.n_pdfs);
    CHECK_MSG(worst_mean <= 0.05, "a mean is %.4f sd off", worst_mean);
    CHECK_MSG(worst_ratio >= 0.9 && worst_ratio <= 1.1, "a variance ratio is %.4f", worst_ratio);
    CHECK_MSG(worst_dur <= 0.5, "a duration mean is %.3f frames off", worst_dur);

    /* the log: every stage's log-likelihood per frame never decreases */
    CHECK(log.n_iter > 20);
    for (size_t i = 1; i < log.n_iter; i++) {
        const gelos_train_iter *a = &log.iter[i - 1], *b = &log.iter[i];
        if (strcmp(a->stage, b->stage) != 0)
            continue;
        if (b->ll_per_frame < a->ll_per_frame - 1e-9 * fabs(a->ll_per_frame)) {
            decreases++;
            fprintf(stderr, "%s %u -> %u: %.12g -> %.12g\n", a->stage, a->iter, b->iter,
                    a->ll_per_frame, b->ll_per_frame);
        }
    }
    CHECK(decreases == 0);
    CHECK(log.n_tree == 2 * (S + 1));

    /* one thread gives the same model as two */
    {
        gelos_voice v1;
        o.jobs = 1;
        CHECK_OK(gelos_train(&c.data, &o, &v1, NULL, &d), &d);
        for (size_t s = 0; s < S && v1.n_streams == 1; s++) {
            CHECK(v1.streams[0].trees[s].n_pdfs == v.streams[0].trees[s].n_pdfs);
            CHECK(memcmp(v1.streams[0].pdf[s], v.streams[0].pdf[s],
                         v.streams[0].trees[s].n_pdfs * 2 * DIM * sizeof(double)) == 0);
        }
        CHECK(v1.dur_tree.n_pdfs == v.dur_tree.n_pdfs &&
              memcmp(v1.dur_pdf, v.dur_pdf, v.dur_tree.n_pdfs * 2 * S * sizeof(double)) == 0);
        gelos_voice_free(&v1);
    }
    gelos_train_log_free(&log);
    gelos_voice_free(&v);
    corpus_free(&c);
}

/* Two "processes" (threads here) each owning half the takes, their record
 * buffers summed at every E-step as MPI_Allreduce would. */
typedef struct shared {
    pthread_barrier_t bar;
    double *slot[2];
    size_t n;
} shared;

typedef struct rank {
    shared *sh;
    int id;
    const corpus *c;
    uint8_t *mine;
    gelos_voice v;
    gelos_status st;
} rank;

static int reduce(void *ud, double *buf, size_t n)
{
    rank *r = ud;
    shared *sh = r->sh;
    sh->slot[r->id] = buf;
    sh->n = n;
    pthread_barrier_wait(&sh->bar);
    if (r->id == 0)
        for (size_t i = 0; i < n; i++)
            sh->slot[0][i] += sh->slot[1][i];
    pthread_barrier_wait(&sh->bar);
    if (r->id == 1)
        memcpy(buf, sh->slot[0], n * sizeof *buf);
    pthread_barrier_wait(&sh->bar);
    return 0;
}

static void *rank_main(void *arg)
{
    rank *r = arg;
    gelos_train_opts o;
    gelos_train_opts_default(&o);
    o.mine = r->mine;
    o.reduce = reduce;
    o.reduce_ud = r;
    r->st = gelos_train(&r->c->data, &o, &r->v, NULL, NULL);
    return NULL;
}

static void test_shards(void)
{
    truth tr;
    corpus c;
    gelos_voice v;
    shared sh;
    rank rk[2];
    pthread_t tid;
    gelos_diag d;

    make_truth(&tr);
    make_corpus(&c, &tr, 60);
    gelos_diag_init(&d);
    CHECK_OK(gelos_train(&c.data, NULL, &v, NULL, &d), &d);
    memset(&sh, 0, sizeof sh);
    pthread_barrier_init(&sh.bar, NULL, 2);
    for (int i = 0; i < 2; i++) {
        memset(&rk[i], 0, sizeof rk[i]);
        rk[i].sh = &sh;
        rk[i].id = i;
        rk[i].c = &c;
        rk[i].mine = calloc(c.data.n_takes, 1);
        for (size_t t = 0; t < c.data.n_takes; t++)
            rk[i].mine[t] = (t * 7 % 3 == 0) == (i == 0); /* an uneven, interleaved split */
    }
    pthread_create(&tid, NULL, rank_main, &rk[1]);
    rank_main(&rk[0]);
    pthread_join(tid, NULL);
    for (int i = 0; i < 2; i++) {
        CHECK(rk[i].st == GELOS_OK);
        if (rk[i].st != GELOS_OK || v.n_streams != 1)
            continue;
        for (size_t s = 0; s < S; s++) {
            CHECK(rk[i].v.streams[0].trees[s].n_pdfs == v.streams[0].trees[s].n_pdfs);
            CHECK(memcmp(rk[i].v.streams[0].pdf[s], v.streams[0].pdf[s],
                         v.streams[0].trees[s].n_pdfs * 2 * DIM * sizeof(double)) == 0);
        }
        CHECK(memcmp(rk[i].v.dur_pdf, v.dur_pdf, v.dur_tree.n_pdfs * 2 * S * sizeof(double)) == 0);
        gelos_voice_free(&rk[i].v);
        free(rk[i].mine);
    }
    pthread_barrier_destroy(&sh.bar);
    gelos_voice_free(&v);
    corpus_free(&c);
}

static void test_errors(void)
{
    truth tr;
    corpus c;
    gelos_voice v;
    gelos_diag d;
    size_t keep;

    make_truth(&tr);
    make_corpus(&c, &tr, 20);
    /* a label shorter than the states */
    keep = c.segs[0].end;
    c.segs[0].end = c.segs[0].start + 3;
    c.segs[1].start = c.segs[0].end;
    gelos_diag_init(&d);
    CHECK(gelos_train(&c.data, NULL, &v, NULL, &d) == GELOS_ERR_INVALID);
    CHECK(strstr(d.message, "t000") && strstr(d.message, "fewer than the 5 states"));
    c.segs[0].end = keep;
    c.segs[1].start = keep;
    /* a NaN feature */
    c.obs[DIM * 7 + 3] = NAN;
    gelos_diag_init(&d);
    CHECK(gelos_train(&c.data, NULL, &v, NULL, &d) == GELOS_ERR_INVALID);
    CHECK(strstr(d.message, "frame 7, feature 4"));
    c.obs[DIM * 7 + 3] = 0;
    /* labels that do not reach the end */
    c.takes[3].n_frames++;
    gelos_diag_init(&d);
    CHECK(gelos_train(&c.data, NULL, &v, NULL, &d) == GELOS_ERR_INVALID);
    CHECK(strstr(d.message, "t003"));
    c.takes[3].n_frames--;
    gelos_diag_init(&d);
    CHECK_OK(gelos_train(&c.data, NULL, &v, NULL, &d), &d);
    gelos_voice_free(&v);
    corpus_free(&c);
}

int main(void)
{
    test_recovery();
    test_shards();
    test_errors();
    return tu_finish("test_train");
}
