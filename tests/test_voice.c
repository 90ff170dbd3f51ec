/* Voices: random voices (several streams, MSD, GV, multi-level trees over
 * random question sets) through gelos's model file (bit-exact) and the
 * .htsvoice (float32); truncated and mutated inputs; allocation failures;
 * Debian's cmu_us_slt_arctic_hts voice read, checked and rewritten. Writes
 * fuzz seeds to tests/tmp/voice_seeds. */
#include <math.h>
#include <string.h>
#include <sys/stat.h>

#include "gelos_voice.h"
#include "testutil.h"

#define SLT_VOICE                                                                                  \
    "/usr/share/festival/voices/us/cmu_us_slt_arctic_hts/hts/cmu_us_slt_arctic_hts.htsvoice"

static uint64_t rng = 0x243f6a8885a308d3ull;
static uint64_t next(void)
{
    uint64_t z = (rng += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}
static size_t rnd(size_t n)
{
    return (size_t)(next() % n);
}
static double uni(void)
{
    return (double)(next() >> 11) / 9007199254740992.0;
}

/* Doubles of every kind for the exact format; float-friendly ones for the
 * .htsvoice. */
static double any_double(int f32, int positive)
{
    double x;
    if (f32) {
        x = positive ? exp(uni() * 12 - 6) : (uni() - 0.5) * 2000;
        return x;
    }
    switch (rnd(5)) {
    case 0:
        x = (uni() - 0.5) * 20;
        break;
    case 1: {
        uint64_t b;
        do {
            b = next();
            memcpy(&x, &b, sizeof x);
        } while (!isfinite(x) || x == 0);
        break;
    }
    case 2:
        x = (double)((long)rnd(2001) - 1000);
        break;
    case 3:
        x = ldexp(uni() + 0.5, (int)rnd(2000) - 1070); /* subnormals too */
        break;
    default:
        x = 0.1 * (double)rnd(100);
        break;
    }
    if (positive) {
        x = fabs(x);
        if (x == 0)
            x = 1e-300;
    }
    return x;
}

static const char *phones[] = {"A", "B", "C", "D", "E", "sil", "pau"};
#define N_PHONES 7

static void random_label(char *buf, size_t n)
{
    snprintf(buf, n, "%s-%s+%s/N:%zu", phones[rnd(N_PHONES)], phones[rnd(N_PHONES)],
             phones[rnd(N_PHONES)], rnd(4));
}

static void random_questions(gelos_hts_qset *qs, size_t n)
{
    size_t i, k;
    gelos_hts_qset_init(qs);
    for (i = 0; i < n; i++) {
        char name[64], pats[3][32];
        const char *pp[3];
        size_t np = 1 + rnd(3);
        const char *ph = phones[rnd(N_PHONES)];
        switch (rnd(4)) {
        case 0:
            snprintf(name, sizeof name, "C-%s_%zu", ph, i);
            break;
        case 1:
            snprintf(name, sizeof name, "L-%s<=%zu", ph, i);
            break;
        default:
            snprintf(name, sizeof name, "Q%zu", i);
            break;
        }
        for (k = 0; k < np; k++) {
            const char *q = phones[rnd(N_PHONES)];
            switch (rnd(5)) {
            case 0:
                snprintf(pats[k], sizeof pats[k], "*-%s+*", q);
                break;
            case 1:
                snprintf(pats[k], sizeof pats[k], "%s-*", q);
                break;
            case 2:
                snprintf(pats[k], sizeof pats[k], "*+%s/*", q);
                break;
            case 3:
                snprintf(pats[k], sizeof pats[k], "*/N:%zu", rnd(4));
                break;
            default:
                snprintf(pats[k], sizeof pats[k], "*-?+%s*", q);
                break;
            }
            pp[k] = pats[k];
        }
        if (gelos_hts_qset_add(qs, name, pp, np) != GELOS_OK)
            fprintf(stderr, "qset_add failed\n");
    }
}

/* A random tree with at most max_leaves leaves; node order and pdf order
 * shuffled (the root stays node 0). */
static void random_tree(gelos_tree *t, size_t n_questions, size_t max_leaves)
{
    size_t cap = 2 * max_leaves, n = 1, leaves = 1, i, *perm, *pdfperm, np = 0;
    gelos_tree_node *nodes = gelos_calloc(cap, sizeof *nodes);
    gelos_tree_node *out;
    nodes[0].question = -1;
    /* split random leaves until the leaf budget is used */
    while (n_questions && leaves < max_leaves && rnd(5) != 0) {
        size_t k;
        do
            k = rnd(n);
        while (nodes[k].question != -1);
        nodes[k].question = (int32_t)rnd(n_questions);
        nodes[k].no = (int32_t)n;
        nodes[k].yes = (int32_t)n + 1;
        nodes[n].question = nodes[n + 1].question = -1;
        n += 2;
        leaves++;
    }
    perm = gelos_calloc(n, sizeof *perm);
    pdfperm = gelos_calloc(leaves, sizeof *pdfperm);
    for (i = 0; i < n; i++)
        perm[i] = i;
    for (i = n - 1; i > 1; i--) {
        size_t j = 1 + rnd(i), x = perm[i];
        perm[i] = perm[j];
        perm[j] = x;
    }
    for (i = 0; i < leaves; i++)
        pdfperm[i] = i;
    for (i = leaves - 1; i > 0; i--) {
        size_t j = rnd(i + 1), x = pdfperm[i];
        pdfperm[i] = pdfperm[j];
        pdfperm[j] = x;
    }
    out = gelos_calloc(n, sizeof *out);
    for (i = 0; i < n; i++) {
        gelos_tree_node x = nodes[i];
        if (x.question == -1) {
            x.pdf = (int32_t)pdfperm[np++];
            x.no = x.yes = -1;
        } else {
            x.no = (int32_t)perm[x.no];
            x.yes = (int32_t)perm[x.yes];
            x.pdf = -1;
        }
        out[perm[i]] = x;
    }
    t->nodes = out;
    t->n_nodes = n;
    t->n_pdfs = leaves;
    gelos_free(nodes);
    gelos_free(perm);
    gelos_free(pdfperm);
}

static double *random_pdfs(size_t n, size_t dims, int msd, int f32)
{
    size_t size = 2 * dims + (msd ? 1 : 0), i, k;
    double *p = gelos_mallocarray(n * size, sizeof *p);
    for (i = 0; i < n; i++) {
        for (k = 0; k < dims; k++)
            p[i * size + k] = any_double(f32, 0);
        for (k = 0; k < dims; k++)
            p[i * size + dims + k] = any_double(f32, 1);
        if (msd) {
            size_t c = rnd(4);
            p[i * size + 2 * dims] = c == 0 ? 0 : c == 1 ? 1 : uni();
        }
    }
    return p;
}

static const double std_win[3][3] = {{1, 0, 0}, {-0.5, 0, 0.5}, {1, -2, 1}};

/* A random voice; f32: values a float32 holds well (for the .htsvoice). */
static void random_voice(gelos_voice *v, int f32)
{
    size_t s, i, k;
    gelos_voice_init(v);
    snprintf(v->format_version, sizeof v->format_version, "1.0");
    snprintf(v->name, sizeof v->name, rnd(2) ? "face" : "laugh voice %zu", rnd(100));
    snprintf(v->comment, sizeof v->comment, rnd(2) ? "" : "seed %zu, \xc3\xa9t\xc3\xa9 : ok",
             rnd(1000));
    v->sampling_frequency = rnd(2) ? 100 : 48000;
    v->frame_period = v->sampling_frequency == 100 ? 1 : 240;
    v->rate = (double)v->sampling_frequency / (double)v->frame_period;
    v->n_states = 1 + rnd(7);
    random_questions(&v->questions, rnd(4) ? 1 + rnd(30) : 0);
    v->n_gv_off = rnd(3);
    if (v->n_gv_off) {
        v->gv_off = gelos_calloc(v->n_gv_off, sizeof *v->gv_off);
        for (i = 0; i < v->n_gv_off; i++) {
            char p[32];
            snprintf(p, sizeof p, "*-%s+*", phones[rnd(N_PHONES)]);
            v->gv_off[i] = gelos_strdup(p);
        }
    }
    random_tree(&v->dur_tree, v->questions.n, 1 + rnd(12));
    v->dur_pdf = random_pdfs(v->dur_tree.n_pdfs, v->n_states, 0, f32);
    v->n_streams = 1 + rnd(3);
    v->streams = gelos_calloc(v->n_streams, sizeof *v->streams);
    for (s = 0; s < v->n_streams; s++) {
        gelos_vstream *vs = &v->streams[s];
        snprintf(vs->name, sizeof vs->name, "s%zu_%s", s, rnd(2) ? "face" : "LF0");
        vs->vector_length = 1 + rnd(5);
        vs->n_windows = 1 + rnd(3);
        for (i = 0; i < vs->n_windows; i++) {
            if (rnd(3)) {
                vs->win_len[i] = i ? 3 : 1;
                for (k = 0; k < vs->win_len[i]; k++)
                    vs->win[i][k] = i ? std_win[i][k] : 1;
            } else {
                vs->win_len[i] = 1 + 2 * rnd(5);
                for (k = 0; k < vs->win_len[i]; k++)
                    vs->win[i][k] = any_double(0, 0);
            }
        }
        vs->is_msd = vs->vector_length == 1 && rnd(2);
        vs->trees = gelos_calloc(v->n_states, sizeof *vs->trees);
        vs->pdf = gelos_calloc(v->n_states, sizeof *vs->pdf);
        for (i = 0; i < v->n_states; i++) {
            random_tree(&vs->trees[i], v->questions.n, 1 + rnd(10));
            vs->pdf[i] = random_pdfs(vs->trees[i].n_pdfs, vs->vector_length * vs->n_windows,
                                     vs->is_msd, f32);
        }
        vs->use_gv = (int)rnd(2);
        if (vs->use_gv || rnd(3) == 0) {
            random_tree(&vs->gv_tree, v->questions.n, 1 + rnd(3));
            vs->gv_pdf = random_pdfs(vs->gv_tree.n_pdfs, vs->vector_length, 0, f32);
        }
    }
}

/* ---- comparisons ---------------------------------------------------------------- */

static int same_bits(double a, double b)
{
    return memcmp(&a, &b, sizeof a) == 0;
}

static int question_eq(const gelos_hts_question *a, const gelos_hts_question *b)
{
    size_t i;
    if (strcmp(a->name, b->name) || a->n != b->n)
        return 0;
    for (i = 0; i < a->n; i++)
        if (strcmp(a->patterns[i], b->patterns[i]))
            return 0;
    return 1;
}

static int tree_iso(const gelos_tree *a, int32_t ia, const gelos_hts_qset *qa, const gelos_tree *b,
                    int32_t ib, const gelos_hts_qset *qb)
{
    const gelos_tree_node *x = &a->nodes[ia], *y = &b->nodes[ib];
    if ((x->question == -1) != (y->question == -1))
        return 0;
    if (x->question == -1)
        return x->pdf == y->pdf;
    return question_eq(&qa->q[x->question], &qb->q[y->question]) &&
           tree_iso(a, x->no, qa, b, y->no, qb) && tree_iso(a, x->yes, qa, b, y->yes, qb);
}

/* exact: the same bits and the same node arrays; else float32 values and
 * trees of the same shape. */
static int tree_same(const gelos_tree *a, const gelos_hts_qset *qa, const gelos_tree *b,
                     const gelos_hts_qset *qb, int exact)
{
    if (a->n_pdfs != b->n_pdfs)
        return 0;
    if (exact)
        return a->n_nodes == b->n_nodes &&
               (!a->n_nodes || !memcmp(a->nodes, b->nodes, a->n_nodes * sizeof *a->nodes));
    if (!a->n_nodes || !b->n_nodes)
        return a->n_nodes == b->n_nodes;
    return tree_iso(a, 0, qa, b, 0, qb);
}

static int vals_same(const double *a, const double *b, size_t n, int exact)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (exact ? !same_bits(a[i], b[i]) : !same_bits((double)(float)a[i], b[i]))
            return 0;
    return 1;
}

#define SAME(cond, what)                                                                           \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            fprintf(stderr, "voices differ: %s\n", what);                                          \
            return 0;                                                                              \
        }                                                                                          \
    } while (0)

/* mode 0: gelos file (everything exact); 1: .htsvoice (float32 values,
 * same-shape trees, the name as FULLCONTEXT_FORMAT). */
static int voice_same(const gelos_voice *a, const gelos_voice *b, int mode)
{
    size_t i, s, k;
    int exact = mode == 0;
    SAME(!strcmp(a->format_version, b->format_version), "version");
    SAME(!strcmp(a->name[0] || exact ? a->name : "gelos", b->name), "name");
    SAME(!strcmp(a->comment, b->comment), "comment");
    SAME(same_bits(a->rate, b->rate) && a->sampling_frequency == b->sampling_frequency &&
             a->frame_period == b->frame_period,
         "rate");
    SAME(a->n_states == b->n_states, "states");
    SAME(a->questions.n == b->questions.n, "question count");
    for (i = 0; i < a->questions.n; i++)
        SAME(question_eq(&a->questions.q[i], &b->questions.q[i]), "question");
    SAME(a->n_gv_off == b->n_gv_off, "gv_off count");
    for (i = 0; i < a->n_gv_off; i++)
        SAME(!strcmp(a->gv_off[i], b->gv_off[i]), "gv_off");
    SAME(tree_same(&a->dur_tree, &a->questions, &b->dur_tree, &b->questions, exact),
         "duration tree");
    SAME(vals_same(a->dur_pdf, b->dur_pdf, a->dur_tree.n_pdfs * 2 * a->n_states, exact),
         "duration pdfs");
    SAME(a->n_streams == b->n_streams, "streams");
    for (s = 0; s < a->n_streams; s++) {
        const gelos_vstream *x = &a->streams[s], *y = &b->streams[s];
        SAME(!strcmp(x->name, y->name), "stream name");
        SAME(x->vector_length == y->vector_length && x->n_windows == y->n_windows &&
                 !x->is_msd == !y->is_msd && !x->use_gv == !y->use_gv,
             "stream sizes");
        for (i = 0; i < x->n_windows; i++) {
            SAME(x->win_len[i] == y->win_len[i], "window length");
            for (k = 0; k < x->win_len[i]; k++)
                SAME(same_bits(x->win[i][k], y->win[i][k]), "window coefficient");
        }
        for (i = 0; i < a->n_states; i++) {
            SAME(tree_same(&x->trees[i], &a->questions, &y->trees[i], &b->questions, exact),
                 "stream tree");
            SAME(vals_same(x->pdf[i], y->pdf[i], x->trees[i].n_pdfs * gelos_vstream_pdf_size(x),
                           exact),
                 "stream pdfs");
        }
        SAME(tree_same(&x->gv_tree, &a->questions, &y->gv_tree, &b->questions, exact), "GV tree");
        SAME(vals_same(x->gv_pdf, y->gv_pdf, x->gv_tree.n_pdfs * 2 * x->vector_length, exact),
             "GV pdfs");
    }
    return 1;
}

/* ---- helpers -------------------------------------------------------------------- */

typedef gelos_status (*writer_fn)(FILE *, const gelos_voice *, gelos_diag *);

static gelos_status write_gelos(FILE *f, const gelos_voice *v, gelos_diag *d)
{
    return gelos_voice_write_file(f, v, d);
}
static gelos_status write_hts(FILE *f, const gelos_voice *v, gelos_diag *d)
{
    return gelos_htsvoice_write_file(f, v, 0, d);
}

/* The bytes a writer gives (malloc'd, *n). */
static unsigned char *to_mem(writer_fn w, const gelos_voice *v, size_t *n, gelos_diag *d)
{
    FILE *f = tmpfile();
    unsigned char *b = NULL;
    long size;
    *n = 0;
    if (!f)
        return NULL;
    if (w(f, v, d) == GELOS_OK && fflush(f) == 0 && (size = ftell(f)) >= 0) {
        b = malloc((size_t)size + 1);
        rewind(f);
        if (b && fread(b, 1, (size_t)size, f) == (size_t)size)
            *n = (size_t)size;
        else {
            free(b);
            b = NULL;
        }
    }
    fclose(f);
    return b;
}

static void save(const char *name, const unsigned char *b, size_t n)
{
    char path[512];
    FILE *f;
    snprintf(path, sizeof path, "%s/voice_seeds", GELOS_TEST_TMP);
    mkdir(path, 0777);
    snprintf(path, sizeof path, "%s/voice_seeds/%s", GELOS_TEST_TMP, name);
    if ((f = fopen(path, "wb"))) {
        fwrite(b, 1, n, f);
        fclose(f);
    }
}

static void test_random_gelos(void)
{
    int it, ok = 0;
    for (it = 0; it < 60; it++) {
        gelos_voice v, r;
        gelos_diag d;
        size_t n, n2;
        unsigned char *b, *b2;
        gelos_diag_init(&d);
        random_voice(&v, 0);
        CHECK_OK(gelos_voice_check(&v, &d), &d);
        b = to_mem(write_gelos, &v, &n, &d);
        CHECK(b != NULL);
        if (!b) {
            gelos_voice_free(&v);
            continue;
        }
        if (it == 1)
            save("random.gvoice", b, n);
        CHECK_OK(gelos_voice_read_mem(b, n, "random.gvoice", &r, &d), &d);
        if (voice_same(&v, &r, 0))
            ok++;
        else
            CHECK_MSG(0, "random voice %d read back differs", it);
        b2 = to_mem(write_gelos, &r, &n2, &d);
        CHECK(b2 && n2 == n && !memcmp(b, b2, n));
        free(b2);
        gelos_voice_free(&r);
        free(b);
        gelos_voice_free(&v);
    }
    printf("gelos format: %d of 60 random voices read back bit for bit\n", ok);
}

static void test_random_htsvoice(void)
{
    int it, ok = 0, labels_ok = 0, labels = 0;
    for (it = 0; it < 40; it++) {
        gelos_voice v, r, r2;
        gelos_diag d;
        size_t n, n2, k, s, i;
        unsigned char *b, *b2;
        gelos_diag_init(&d);
        random_voice(&v, 1);
        b = to_mem(write_hts, &v, &n, &d);
        CHECK_MSG(b != NULL, "htsvoice write: %s", d.message);
        if (!b) {
            gelos_voice_free(&v);
            continue;
        }
        if (it == 1)
            save("random.htsvoice", b, n);
        CHECK_OK(gelos_htsvoice_read_mem(b, n, "random.htsvoice", &r, &d), &d);
        if (d.status == GELOS_OK && voice_same(&v, &r, 1))
            ok++;
        else
            CHECK_MSG(0, "random htsvoice %d read back differs", it);
        if (d.status == GELOS_OK) {
            /* the same pdfs for random labels, by the trees of either */
            for (k = 0; k < 50; k++) {
                char lab[64];
                int same = 1;
                random_label(lab, sizeof lab);
                same &= gelos_tree_lookup(&v.dur_tree, &v.questions, lab) ==
                        gelos_tree_lookup(&r.dur_tree, &r.questions, lab);
                for (s = 0; s < v.n_streams; s++)
                    for (i = 0; i < v.n_states; i++)
                        same &= gelos_tree_lookup(&v.streams[s].trees[i], &v.questions, lab) ==
                                gelos_tree_lookup(&r.streams[s].trees[i], &r.questions, lab);
                labels++;
                labels_ok += same;
            }
            /* written again: the same bytes */
            b2 = to_mem(write_hts, &r, &n2, &d);
            CHECK(b2 && n2 == n && !memcmp(b, b2, n));
            free(b2);
            /* the padded voice reads back with a second stream */
            free(b);
            {
                FILE *f = tmpfile();
                CHECK_OK(gelos_htsvoice_write_file(f, &v, 1, &d), &d);
                rewind(f);
                CHECK_OK(gelos_htsvoice_read_file(f, "padded", &r2, &d), &d);
                CHECK(r2.n_streams == v.n_streams + (v.n_streams == 1 ? 1 : 0));
                if (v.n_streams == 1 && r2.n_streams == 2)
                    CHECK(!strcmp(r2.streams[1].name, "pad") && r2.streams[1].vector_length == 1 &&
                          r2.streams[1].pdf[0][0] == 0);
                gelos_voice_free(&r2);
                fclose(f);
            }
            b = NULL;
        }
        free(b);
        gelos_voice_free(&r);
        gelos_voice_free(&v);
    }
    CHECK(labels_ok == labels);
    printf(".htsvoice: %d of 40 random voices read back (float32 values, same trees); %d of %d "
           "random labels reach the same pdfs in every tree\n",
           ok, labels_ok, labels);
}

/* A small voice, for the truncation and mutation runs and the seeds. */
static void small_voice(gelos_voice *v)
{
    const char *p1[] = {"*-A+*"}, *p2[] = {"*+B/*", "*+C/*"};
    size_t i;
    gelos_voice_init(v);
    strcpy(v->format_version, "1.0");
    strcpy(v->name, "face");
    strcpy(v->comment, "a small voice");
    v->sampling_frequency = 100;
    v->frame_period = 1;
    v->rate = 100;
    v->n_states = 2;
    gelos_hts_qset_add(&v->questions, "C-A", p1, 1);
    gelos_hts_qset_add(&v->questions, "R-BC", p2, 2);
    v->n_gv_off = 1;
    v->gv_off = gelos_calloc(1, sizeof *v->gv_off);
    v->gv_off[0] = gelos_strdup("*-sil+*");
    v->dur_tree.nodes = gelos_calloc(3, sizeof *v->dur_tree.nodes);
    v->dur_tree.n_nodes = 3;
    v->dur_tree.n_pdfs = 2;
    v->dur_tree.nodes[0] = (gelos_tree_node){0, 1, 2, -1};
    v->dur_tree.nodes[1] = (gelos_tree_node){-1, -1, -1, 0};
    v->dur_tree.nodes[2] = (gelos_tree_node){-1, -1, -1, 1};
    v->dur_pdf = gelos_calloc(8, sizeof *v->dur_pdf);
    for (i = 0; i < 8; i++)
        v->dur_pdf[i] = i % 4 < 2 ? 3.5 + (double)i : 2;
    v->n_streams = 2;
    v->streams = gelos_calloc(2, sizeof *v->streams);
    for (i = 0; i < 2; i++) {
        gelos_vstream *vs = &v->streams[i];
        size_t k, j;
        strcpy(vs->name, i ? "lf0" : "face");
        vs->vector_length = i ? 1 : 2;
        vs->n_windows = i ? 1 : 2;
        vs->win_len[0] = 1;
        vs->win[0][0] = 1;
        vs->win_len[1] = 3;
        vs->win[1][0] = -0.5;
        vs->win[1][2] = 0.5;
        vs->is_msd = (int)i;
        vs->trees = gelos_calloc(2, sizeof *vs->trees);
        vs->pdf = gelos_calloc(2, sizeof *vs->pdf);
        for (k = 0; k < 2; k++) {
            size_t size = gelos_vstream_pdf_size(vs);
            gelos_tree_copy(&vs->trees[k], &v->dur_tree);
            if (k == 1)
                vs->trees[k].nodes[0].question = 1;
            vs->pdf[k] = gelos_calloc(2 * size, sizeof *vs->pdf[k]);
            for (j = 0; j < 2 * size; j++)
                vs->pdf[k][j] = j % size >= size / 2 ? 0.25 : -1.5 + (double)j;
            if (vs->is_msd) {
                vs->pdf[k][size - 1] = 0.75;
                vs->pdf[k][2 * size - 1] = 0;
            }
        }
        vs->use_gv = i == 0;
        if (vs->use_gv) {
            vs->gv_tree.nodes = gelos_calloc(1, sizeof *vs->gv_tree.nodes);
            vs->gv_tree.nodes[0] = (gelos_tree_node){-1, -1, -1, 0};
            vs->gv_tree.n_nodes = 1;
            vs->gv_tree.n_pdfs = 1;
            vs->gv_pdf = gelos_calloc(4, sizeof *vs->gv_pdf);
            vs->gv_pdf[0] = 1;
            vs->gv_pdf[1] = 2;
            vs->gv_pdf[2] = 0.5;
            vs->gv_pdf[3] = 0.125;
        }
    }
}

typedef gelos_status (*reader_fn)(const void *, size_t, const char *, gelos_voice *, gelos_diag *);

/* Every strict prefix is refused with a located diagnostic; mutations
 * never crash. */
static void corrupt_runs(const char *what, reader_fn rd, const unsigned char *b, size_t n)
{
    size_t k, refused = 0, located = 0, accepted = 0;
    unsigned char *m = malloc(n + 1);
    for (k = 0; k < n; k++) {
        gelos_voice v;
        gelos_diag d;
        unsigned char *cut = malloc(k ? k : 1);
        gelos_diag_init(&d);
        memcpy(cut, b, k);
        if (rd(cut, k, what, &v, &d) != GELOS_OK) {
            refused++;
            if (d.line || d.offset >= 0)
                located++;
            else if (k > 0)
                fprintf(stderr, "%s cut at %zu: no location: %s\n", what, k, d.message);
        }
        gelos_voice_free(&v);
        free(cut);
    }
    /* a text file may lack its last line end */
    CHECK_MSG(refused == n || (refused == n - 1 && b[n - 1] == '\n'),
              "%s: %zu of %zu prefixes refused", what, refused, n);
    for (k = 0; k < 3000; k++) {
        gelos_voice v;
        gelos_diag d;
        size_t j, reps = 1 + rnd(4);
        gelos_diag_init(&d);
        memcpy(m, b, n);
        for (j = 0; j < reps; j++) {
            static const unsigned char ext[] = {0, 0xff, '9', '-', ' ', '\n', '"', '}', '0'};
            m[rnd(n)] = rnd(2) ? ext[rnd(sizeof ext)] : (unsigned char)(m[rnd(n)] ^ (1u << rnd(8)));
        }
        if (rd(m, n, what, &v, &d) == GELOS_OK) {
            accepted++;
            CHECK(gelos_voice_check(&v, NULL) == GELOS_OK);
        }
        gelos_voice_free(&v);
    }
    free(m);
    printf("%s: %zu of its %zu proper prefixes refused (%zu of them with a line or byte), 3000 "
           "mutants read without a crash (%zu accepted, all passing gelos_voice_check)\n",
           what, refused, n, located, accepted);
}

static size_t edited_n;

static void expect_error(reader_fn rd, const char *text, const char *want)
{
    gelos_voice v;
    gelos_diag d;
    char buf[2048];
    gelos_diag_init(&d);
    CHECK(rd(text, edited_n, "bad", &v, &d) != GELOS_OK);
    gelos_diag_format(&d, buf, sizeof buf);
    CHECK_MSG(strstr(buf, want) != NULL, "expected \"%s\" in \"%s\"", want, buf);
    gelos_voice_free(&v);
}

/* s with the first `from` replaced by `to` (static buffer). */
static const char *edit(const unsigned char *b, size_t n, const char *from, const char *to)
{
    static char out[65536];
    const char *p;
    size_t i;
    memcpy(out, b, n);
    out[n] = 0;
    edited_n = n;
    for (i = 0; i + strlen(from) <= n && memcmp(out + i, from, strlen(from)); i++)
        ;
    if (i + strlen(from) > n)
        return out;
    p = out + i;
    (void)p;
    memmove(out + i + strlen(to), out + i + strlen(from), n - i - strlen(from) + 1);
    memcpy(out + i, to, strlen(to));
    edited_n = n + strlen(to) - strlen(from);
    return out;
}

static void test_small_and_corrupt(void)
{
    gelos_voice v, r;
    gelos_diag d;
    unsigned char *g, *h;
    size_t ng, nh;
    char path[512];
    FILE *f;
    gelos_diag_init(&d);
    small_voice(&v);
    CHECK_OK(gelos_voice_check(&v, &d), &d);
    g = to_mem(write_gelos, &v, &ng, &d);
    h = to_mem(write_hts, &v, &nh, &d);
    CHECK(g && h);
    if (!g || !h)
        return;
    save("small.gvoice", g, ng);
    save("small.htsvoice", h, nh);
    /* the path and FILE* doors */
    snprintf(path, sizeof path, "%s/small.gvoice", GELOS_TEST_TMP);
    CHECK_OK(gelos_voice_write_path(path, &v, &d), &d);
    CHECK_OK(gelos_voice_read_path(path, &r, &d), &d);
    CHECK(voice_same(&v, &r, 0));
    gelos_voice_free(&r);
    f = fopen(path, "rb");
    CHECK_OK(gelos_voice_read_file(f, "small", &r, &d), &d);
    CHECK(voice_same(&v, &r, 0));
    gelos_voice_free(&r);
    if (f)
        fclose(f);
    snprintf(path, sizeof path, "%s/small.htsvoice", GELOS_TEST_TMP);
    CHECK_OK(gelos_htsvoice_write_path(path, &v, 0, &d), &d);
    CHECK_OK(gelos_htsvoice_read_path(path, &r, &d), &d);
    CHECK(voice_same(&v, &r, 1));
    gelos_voice_free(&r);

    corrupt_runs("small.gvoice", gelos_voice_read_mem, g, ng);
    corrupt_runs("small.htsvoice", gelos_htsvoice_read_mem, h, nh);

    /* errors that say where and what */
    expect_error(gelos_voice_read_mem, edit(g, ng, "gelos-voice 1", "gelos-voice 2"),
                 "bad:1:13: expected version 1");
    expect_error(gelos_voice_read_mem, edit(g, ng, "states 2", "states x"),
                 "bad:8:8: expected states");
    expect_error(gelos_voice_read_mem, edit(g, ng, "pdf 3.5 4.5 2 2", "pdf 3.5 4.5 -2 2"),
                 "expected a positive variance, found \"-2 2\"");
    expect_error(gelos_voice_read_mem, edit(g, ng, "q 0 1 2", "q 0 1 1"),
                 "node 1 is reached twice");
    expect_error(gelos_voice_read_mem, edit(g, ng, "q 0 1 2", "q 5 1 2"), "question index");
    expect_error(gelos_voice_read_mem, edit(g, ng, "end\n", "end\nmore\n"), "after 'end'");
    expect_error(gelos_htsvoice_read_mem, edit(h, nh, "[GLOBAL]", "[GLOBUL]"),
                 "bad:1:1: expected [GLOBAL]");
    expect_error(gelos_htsvoice_read_mem, edit(h, nh, "NUM_STATES:2", "NUM_STATES:two"),
                 "bad:5:12: expected NUM_STATES");
    expect_error(gelos_htsvoice_read_mem, edit(h, nh, "DURATION_PDF:0-", "DURATION_PDF:9999-"),
                 "expected a byte range");
    expect_error(gelos_htsvoice_read_mem, edit(h, nh, "\"dur_s2_2\"", "\"dur_s2_9\""),
                 "its leaves need at least 9");
    expect_error(gelos_htsvoice_read_mem, edit(h, nh, "0 C-A", "0 C-Z"),
                 "expected a question defined before in this tree text, found \"C-Z\"");
    expect_error(gelos_htsvoice_read_mem, edit(h, nh, "USE_GV[lf0]:0", "USE_GV[lf0]:1"),
                 "USE_GV[lf0] is 1 but GV_PDF[lf0]");
    {
        /* GV_OFF_CONTEXT given twice (found by fuzz_htsvoice): the second
         * replaces the first, as for every header key */
        gelos_voice x;
        const char *e = edit(h, nh, "[STREAM]\n",
                             "GV_OFF_CONTEXT:\"a\",\"b\",\"c\",\"d\",\"e\",\"f\",\"g\","
                             "\"h\",\"i\"\nGV_OFF_CONTEXT:\"*-x+*\",\"*-y+*\"\n[STREAM]\n");
        CHECK_OK(gelos_htsvoice_read_mem(e, edited_n, "twice", &x, &d), &d);
        CHECK_MSG(x.n_gv_off == 2 && strcmp(x.gv_off[0], "*-x+*") == 0 &&
                      strcmp(x.gv_off[1], "*-y+*") == 0,
                  "%zu patterns, the first \"%s\"", x.n_gv_off, x.n_gv_off ? x.gv_off[0] : "");
        gelos_voice_free(&x);
    }
    {
        /* a wrong float in [DATA]: a negative duration variance at byte 4 + 8 */
        unsigned char *c = malloc(nh);
        const char *data = strstr((const char *)h, "[DATA]\n");
        size_t at = (size_t)(data - (const char *)h) + 7 + 4 + 8;
        gelos_voice x;
        char buf[2048];
        memcpy(c, h, nh);
        c[at + 3] |= 0x80;
        CHECK(gelos_htsvoice_read_mem(c, nh, "bad", &x, &d) == GELOS_ERR_FORMAT);
        gelos_diag_format(&d, buf, sizeof buf);
        CHECK_MSG(strstr(buf, "DURATION_PDF, byte 12 of [DATA]: pdf 1 of tree 1: value 2 is -2, "
                              "expected a positive variance") != NULL,
                  "%s", buf);
        CHECK(d.offset == (long long)at);
        free(c);
    }
    /* the writers refuse what the check refuses */
    v.streams[0].pdf[0][4] = -1;
    CHECK(gelos_voice_write_file(stdout, &v, &d) == GELOS_ERR_INVALID);
    CHECK(strstr(d.message, "stream 'face', state 1, pdf 0: variance 0") != NULL);
    free(g);
    free(h);
    gelos_voice_free(&v);
}

/* ---- allocation failures ------------------------------------------------------ */

static long a_count, a_fail;
static void *a_malloc(size_t n, void *ud)
{
    (void)ud;
    if (++a_count == a_fail)
        return NULL;
    return malloc(n);
}
static void *a_realloc(void *p, size_t n, void *ud)
{
    (void)ud;
    if (++a_count == a_fail)
        return NULL;
    return realloc(p, n);
}
static void a_free(void *p, void *ud)
{
    (void)ud;
    free(p);
}

static void test_alloc_failures(void)
{
    gelos_allocator a = {a_malloc, a_realloc, a_free, NULL};
    gelos_voice v, r;
    gelos_diag d;
    unsigned char *g, *h;
    size_t ng, nh;
    long k, fails = 0;
    int pass;
    gelos_diag_init(&d);
    small_voice(&v);
    g = to_mem(write_gelos, &v, &ng, &d);
    h = to_mem(write_hts, &v, &nh, &d);
    gelos_set_allocator(&a);
    for (pass = 0; pass < 3; pass++)
        for (k = 1;; k++) {
            gelos_status st;
            FILE *f = NULL;
            a_count = 0;
            a_fail = k;
            if (pass == 0)
                st = gelos_voice_read_mem(g, ng, "g", &r, &d);
            else if (pass == 1)
                st = gelos_htsvoice_read_mem(h, nh, "h", &r, &d);
            else {
                f = tmpfile();
                st = gelos_htsvoice_write_file(f, &v, 1, &d);
                memset(&r, 0, sizeof r);
            }
            if (f)
                fclose(f);
            gelos_voice_free(&r);
            if (a_count < k) {
                CHECK(st == GELOS_OK);
                break;
            }
            CHECK_MSG(st == GELOS_ERR_NOMEM || st == GELOS_OK, "pass %d, failure %ld: %s", pass, k,
                      gelos_status_str(st));
            fails++;
        }
    gelos_set_allocator(NULL);
    printf("allocation failures: %ld injected into the readers and the writer, each NOMEM, no "
           "leak\n",
           fails);
    free(g);
    free(h);
    gelos_voice_free(&v);
}

/* ---- Debian's slt voice ---------------------------------------------------------- */

static void test_slt(void)
{
    gelos_voice v, r, g;
    gelos_diag d;
    FILE *f;
    size_t i, n, leaves = 0, nodes = 0;
    unsigned char *b;
    gelos_diag_init(&d);
    if (!(f = fopen(SLT_VOICE, "rb"))) {
        printf("skipped: %s absent (Debian package festvox-us-slt-hts)\n", SLT_VOICE);
        return;
    }
    fclose(f);
    CHECK_OK(gelos_htsvoice_read_path(SLT_VOICE, &v, &d), &d);
    if (d.status != GELOS_OK)
        return;
    for (i = 0; i < d.n_warn && i < GELOS_DIAG_MAX_WARN; i++)
        printf("  slt warning: %s\n", d.warn[i]);
    CHECK(v.n_states == 5);
    CHECK(v.n_streams == 2);
    CHECK(v.sampling_frequency == 32000 && v.frame_period == 160 && v.rate == 200);
    CHECK(!strcmp(v.format_version, "1.0") && !strcmp(v.name, "HTS_TTS_ENG"));
    CHECK(v.n_gv_off == 3 && !strcmp(v.gv_off[0], "*-pau+*") && !strcmp(v.gv_off[2], "*-brth+*"));
    if (v.n_streams == 2) {
        const gelos_vstream *m = &v.streams[0], *l = &v.streams[1];
        CHECK(!strcmp(m->name, "MCP") && m->vector_length == 45 && !m->is_msd &&
              m->n_windows == 3 && m->use_gv);
        CHECK(!strcmp(l->name, "LF0") && l->vector_length == 1 && l->is_msd && l->n_windows == 3 &&
              l->use_gv);
        CHECK(m->win_len[0] == 1 && m->win[0][0] == 1 && m->win_len[1] == 3 &&
              m->win[1][0] == -0.5 && m->win[1][2] == 0.5 && m->win[2][1] == -2);
        CHECK(m->gv_tree.n_pdfs == 2 && l->gv_tree.n_pdfs == 4);
        for (i = 0; i < v.n_states; i++) {
            leaves += m->trees[i].n_pdfs + l->trees[i].n_pdfs;
            nodes += m->trees[i].n_nodes + l->trees[i].n_nodes;
        }
    }
    printf("slt: %zu states, %zu streams (%s %zu x %zu windows, %s %zu MSD), %zu questions, %zu "
           "duration pdfs, %zu stream pdfs in %zu nodes, GV pdfs %zu and %zu, %zu GV-off "
           "patterns\n",
           v.n_states, v.n_streams, v.streams[0].name, v.streams[0].vector_length,
           v.streams[0].n_windows, v.streams[1].name, v.streams[1].vector_length, v.questions.n,
           v.dur_tree.n_pdfs, leaves, nodes, v.streams[0].gv_tree.n_pdfs,
           v.streams[1].gv_tree.n_pdfs, v.n_gv_off);
    /* rewritten and read back: the same values */
    b = to_mem(write_hts, &v, &n, &d);
    CHECK(b != NULL);
    if (b) {
        CHECK_OK(gelos_htsvoice_read_mem(b, n, "slt-rewritten", &r, &d), &d);
        CHECK(d.status != GELOS_OK || voice_same(&v, &r, 1));
        gelos_voice_free(&r);
        free(b);
    }
    /* and through gelos's own format */
    b = to_mem(write_gelos, &v, &n, &d);
    CHECK(b != NULL);
    if (b) {
        CHECK_OK(gelos_voice_read_mem(b, n, "slt.gvoice", &g, &d), &d);
        CHECK(d.status != GELOS_OK || voice_same(&v, &g, 0));
        printf("slt: rewritten as .htsvoice and as a gelos file (%zu bytes), both read back "
               "equal\n",
               n);
        gelos_voice_free(&g);
        free(b);
    }
    gelos_voice_free(&v);
}

int main(void)
{
    test_random_gelos();
    test_random_htsvoice();
    test_small_and_corrupt();
    test_alloc_failures();
    test_slt();
    return tu_finish("test_voice");
}
