/* The .htsvoice writer against its peer, Debian's hts_engine API 1.10
 * (libhtsengine-dev) and program (htsengine): a random 5-state voice of one
 * 12-dimensional stream (4 statics x the windows "1", "-0.5 0 0.5",
 * "1 -2 1") with random trees over face-style questions is written, loaded
 * by HTS_Engine_load, and for many labels hts_engine must pick the pdfs
 * gelos_tree_lookup picks, with the same means, variances and state
 * durations (hts_engine's rule without a total length: each state
 * max(1, floor(mean + 0.5)) of the float32 mean). Then /usr/bin/hts_engine
 * runs the padded voice on a label file and its -ot trace must give the
 * same durations. Exit 77 when the library is absent.
 *
 * With --corpus CORPUS the voices are those gelos trained on CORPUS (see
 * corpus_mode below): every context of full_all.list, 100 % agreement. */
#include <math.h>
#include <string.h>

#include "gelos_voice.h"
#include "testutil.h"

#ifndef GELOS_HAVE_HTS_ENGINE
int main(void)
{
    fprintf(stderr, "skipped: hts_engine API not found (Debian package libhtsengine-dev)\n");
    return TU_SKIP;
}
#else
#include <HTS_engine.h>

/* Declared in hts_engine's HTS_hidden.h, not in its public header; the
 * library exports it. */
void HTS_ModelSet_get_parameter_index(HTS_ModelSet *ms, size_t voice_index, size_t stream_index,
                                      size_t state_index, const char *string, size_t *tree_index,
                                      size_t *pdf_index);
void HTS_ModelSet_get_duration_index(HTS_ModelSet *ms, size_t voice_index, const char *string,
                                     size_t *tree_index, size_t *pdf_index);

#define N_STATES 5
#define L 4
#define W 3
#define N_LABELS 400

static uint64_t rng = 0x6a09e667f3bcc908ull;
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

static const char *classes[] = {"A", "B", "C", "D", "E", "sil"};
#define N_CLASSES 6

/* Face questions: the current, left and right class. */
static void questions(gelos_hts_qset *qs)
{
    size_t i;
    gelos_hts_qset_init(qs);
    for (i = 0; i < N_CLASSES; i++) {
        char name[32], pat[32];
        const char *p = pat;
        snprintf(name, sizeof name, "C-%s", classes[i]);
        snprintf(pat, sizeof pat, "*-%s+*", classes[i]);
        gelos_hts_qset_add(qs, name, &p, 1);
        snprintf(name, sizeof name, "L-%s", classes[i]);
        snprintf(pat, sizeof pat, "%s-*", classes[i]);
        gelos_hts_qset_add(qs, name, &p, 1);
        snprintf(name, sizeof name, "R-%s", classes[i]);
        snprintf(pat, sizeof pat, "*+%s", classes[i]);
        gelos_hts_qset_add(qs, name, &p, 1);
    }
    {
        const char *two[] = {"*-A+*", "*-B+*"};
        gelos_hts_qset_add(qs, "C-AorB", two, 2);
    }
}

/* A random tree of up to max_leaves leaves, leaves numbered in a shuffled
 * order. */
static void random_tree(gelos_tree *t, size_t n_questions, size_t max_leaves)
{
    size_t n = 1, leaves = 1, i, *perm;
    t->nodes = gelos_calloc(2 * max_leaves, sizeof *t->nodes);
    t->nodes[0].question = -1;
    while (leaves < max_leaves && rnd(16) != 0) {
        size_t k;
        do
            k = rnd(n);
        while (t->nodes[k].question != -1);
        t->nodes[k].question = (int32_t)rnd(n_questions);
        t->nodes[k].no = (int32_t)n;
        t->nodes[k].yes = (int32_t)n + 1;
        t->nodes[n].question = t->nodes[n + 1].question = -1;
        n += 2;
        leaves++;
    }
    perm = gelos_calloc(leaves, sizeof *perm);
    for (i = 0; i < leaves; i++)
        perm[i] = i;
    for (i = leaves - 1; i > 0; i--) {
        size_t j = rnd(i + 1), x = perm[i];
        perm[i] = perm[j];
        perm[j] = x;
    }
    for (i = 0, leaves = 0; i < n; i++)
        if (t->nodes[i].question == -1) {
            t->nodes[i].pdf = (int32_t)perm[leaves++];
            t->nodes[i].no = t->nodes[i].yes = -1;
        }
    t->n_nodes = n;
    t->n_pdfs = leaves;
    gelos_free(perm);
}

/* Values as float32 holds them, so the comparisons below are exact. */
static double f32(double x)
{
    return (double)(float)x;
}

static void make_voice(gelos_voice *v)
{
    static const double win[3][3] = {{1, 0, 0}, {-0.5, 0, 0.5}, {1, -2, 1}};
    gelos_vstream *s;
    size_t i, k;
    gelos_voice_init(v);
    strcpy(v->format_version, "1.0");
    strcpy(v->name, "face");
    strcpy(v->comment, "test_htsvoice_engine");
    v->sampling_frequency = 100;
    v->frame_period = 1;
    v->rate = 100;
    v->n_states = N_STATES;
    questions(&v->questions);
    random_tree(&v->dur_tree, v->questions.n, 12);
    v->dur_pdf = gelos_calloc(v->dur_tree.n_pdfs * 2 * N_STATES, sizeof *v->dur_pdf);
    for (i = 0; i < v->dur_tree.n_pdfs; i++)
        for (k = 0; k < N_STATES; k++) {
            /* some means below 0.5 (hts_engine's floor of 1 frame), some on a .5 */
            double m = rnd(8) == 0   ? 0.3 * uni()
                       : rnd(8) == 0 ? 2.5 + (double)rnd(5)
                                     : 1 + 25 * uni();
            v->dur_pdf[i * 2 * N_STATES + k] = f32(m);
            v->dur_pdf[i * 2 * N_STATES + N_STATES + k] = f32(0.5 + 10 * uni());
        }
    v->n_streams = 1;
    v->streams = gelos_calloc(1, sizeof *v->streams);
    s = &v->streams[0];
    strcpy(s->name, "face");
    s->vector_length = L;
    s->n_windows = W;
    for (i = 0; i < W; i++) {
        s->win_len[i] = i ? 3 : 1;
        for (k = 0; k < s->win_len[i]; k++)
            s->win[i][k] = i ? win[i][k] : 1;
    }
    s->trees = gelos_calloc(N_STATES, sizeof *s->trees);
    s->pdf = gelos_calloc(N_STATES, sizeof *s->pdf);
    for (i = 0; i < N_STATES; i++) {
        size_t size = gelos_vstream_pdf_size(s), p;
        random_tree(&s->trees[i], v->questions.n, 16);
        s->pdf[i] = gelos_calloc(s->trees[i].n_pdfs * size, sizeof *s->pdf[i]);
        for (p = 0; p < s->trees[i].n_pdfs; p++)
            for (k = 0; k < size; k++)
                s->pdf[i][p * size + k] = k < L * W ? f32((uni() - 0.5) * 10) : f32(0.01 + uni());
    }
}

/* hts_engine's durations when no total length is asked for. */
static size_t expected_duration(const gelos_voice *v, const char *label, size_t state)
{
    int32_t p = gelos_tree_lookup(&v->dur_tree, &v->questions, label);
    double m = v->dur_pdf[(size_t)p * 2 * N_STATES + state] + 0.5;
    return m < 1 ? 1 : (size_t)m;
}

static void random_label(char *buf, size_t n)
{
    snprintf(buf, n, "%s-%s+%s", classes[rnd(N_CLASSES)], classes[rnd(N_CLASSES)],
             classes[rnd(N_CLASSES)]);
}

static int run_program(const gelos_voice *v, char labels[][32], size_t n_labels, const char *dir)
{
#ifndef GELOS_HTS_ENGINE_PROGRAM
    (void)v;
    (void)labels;
    (void)n_labels;
    (void)dir;
    printf("skipped: the hts_engine program was not found (Debian package htsengine)\n");
    return 0;
#else
    char voice[600], lab[600], trace[600], dur[600], mgc[600], cmd[4096], line[1024];
    gelos_diag d;
    FILE *f;
    size_t i, state = 0, frames = 0, bad = 0, total = 0, pdfs = 0;
    int rc;
    gelos_diag_init(&d);
    snprintf(voice, sizeof voice, "%s/engine_padded.htsvoice", dir);
    snprintf(lab, sizeof lab, "%s/engine.lab", dir);
    snprintf(trace, sizeof trace, "%s/engine.trace", dir);
    snprintf(dur, sizeof dur, "%s/engine.dur", dir);
    snprintf(mgc, sizeof mgc, "%s/engine.mgc", dir);
    CHECK_OK(gelos_htsvoice_write_path(voice, v, 1, &d), &d);
    f = fopen(lab, "w");
    for (i = 0; f && i < n_labels; i++)
        fprintf(f, "%s\n", labels[i]);
    if (f)
        fclose(f);
    remove(trace);
    remove(mgc);
    snprintf(cmd, sizeof cmd, "'%s' -m '%s' -ot '%s' -od '%s' -om '%s' '%s' > '%s/engine.out' 2>&1",
             GELOS_HTS_ENGINE_PROGRAM, voice, trace, dur, mgc, lab, dir);
    rc = system(cmd);
    CHECK_MSG(rc == 0, "%s exited with %d", cmd, rc);
    /* the trace: per label "HMM[ i]", its duration pdf ("PDF index" before
     * the first state), then per state "State[ s]", "Length -> D(frames)"
     * and per stream "Stream[ k]" ... "PDF index -> P" (1-based) */
    f = fopen(trace, "r");
    CHECK_MSG(f != NULL, "no trace file %s", trace);
    if (!f)
        return 1;
    {
        long hmm = -1, stream = -1;
        int in_state = 0;
        while (fgets(line, sizeof line, f)) {
            const char *arrow = strstr(line, "->");
            unsigned long x = arrow ? strtoul(arrow + 2, NULL, 10) : 0;
            if (strstr(line, "HMM[")) {
                hmm++;
                in_state = 0;
                stream = -1;
            } else if (hmm >= 0 && (size_t)hmm < n_labels && strstr(line, "State[")) {
                in_state = 1;
                stream = -1;
                state++;
            } else if (in_state && strstr(line, "Length") && arrow) {
                size_t want = expected_duration(v, labels[hmm], (state - 1) % N_STATES);
                if (x != want && bad++ < 5)
                    fprintf(stderr, "label %ld state %zu: hts_engine -ot %lu frames, gelos %zu\n",
                            hmm, (state - 1) % N_STATES + 2, x, want);
                frames += x;
            } else if (in_state && strstr(line, "Stream[")) {
                stream = strtol(strchr(line, '[') + 1, NULL, 10);
            } else if (strstr(line, "PDF index") && arrow && hmm >= 0 && (size_t)hmm < n_labels) {
                int32_t want;
                if (!in_state)
                    want = gelos_tree_lookup(&v->dur_tree, &v->questions, labels[hmm]);
                else if (stream == 0)
                    want = gelos_tree_lookup(&v->streams[0].trees[(state - 1) % N_STATES],
                                             &v->questions, labels[hmm]);
                else
                    want = 0; /* the padding stream's one pdf */
                pdfs++;
                if ((long)x != (long)want + 1 && bad++ < 5)
                    fprintf(stderr, "label %ld: hts_engine -ot pdf %lu, gelos %ld\n", hmm, x,
                            (long)want + 1);
            }
        }
    }
    fclose(f);
    for (i = 0; i < n_labels * N_STATES; i++)
        total += expected_duration(v, labels[i / N_STATES], i % N_STATES);
    CHECK_MSG(state == n_labels * N_STATES, "the trace has %zu states, expected %zu", state,
              n_labels * N_STATES);
    CHECK(bad == 0);
    CHECK(pdfs == n_labels * (1 + 2 * N_STATES));
    CHECK(frames == total);
    f = fopen(mgc, "rb");
    if (f) {
        long size;
        fseek(f, 0, SEEK_END);
        size = ftell(f);
        fclose(f);
        CHECK_MSG(size == (long)(total * L * sizeof(float)), "-om has %ld bytes, expected %zu",
                  size, total * L * sizeof(float));
        printf("hts_engine program: %zu labels, %zu states, %zu frames: -ot's state lengths and "
               "%zu pdf indices equal gelos's (%zu differ); -om holds %zu frames of %d\n",
               n_labels, state, frames, pdfs, bad, (size_t)size / (L * sizeof(float)), L);
    } else {
        printf("hts_engine program: %zu labels, %zu states, %zu frames: -ot's state lengths and "
               "%zu pdf indices equal gelos's (%zu differ); no -om (the vocoder step did not "
               "run)\n",
               n_labels, state, frames, pdfs, bad);
    }
    return 0;
#endif
}

#define SLT_VOICE                                                                                  \
    "/usr/share/festival/voices/us/cmu_us_slt_arctic_hts/hts/cmu_us_slt_arctic_hts.htsvoice"

/* Debian's slt voice (2 streams, MSD log F0, GV with trees, GV_OFF_CONTEXT)
 * read by gelos and written again: hts_engine must give the rewritten voice
 * the same state sequence as the original, value for value. */
static void test_slt_rewritten(void)
{
    static const char *ph[] = {"aa", "ae", "ah", "b", "d", "iy", "k", "s", "t", "pau", "h#"};
    gelos_voice v;
    gelos_diag d;
    HTS_Engine a, b;
    char path[600], *pa = (char *)SLT_VOICE, *pb = path;
    static char labels[200][160];
    char *lines[200];
    size_t i, s, st, k, n = 200, diff = 0, values = 0;
    FILE *f = fopen(SLT_VOICE, "rb");
    if (!f) {
        printf("slt: %s absent (Debian package festvox-us-slt-hts), not compared\n", SLT_VOICE);
        return;
    }
    fclose(f);
    gelos_diag_init(&d);
    CHECK_OK(gelos_htsvoice_read_path(SLT_VOICE, &v, &d), &d);
    snprintf(path, sizeof path, "%s/slt_rewritten.htsvoice", GELOS_TEST_TMP);
    CHECK_OK(gelos_htsvoice_write_path(path, &v, 0, &d), &d);
    gelos_voice_free(&v);
    /* labels in the voice's format (HTS_TTS_ENG), random phones and counts */
    for (i = 0; i < n; i++) {
        snprintf(labels[i], sizeof labels[i],
                 "%s^%s-%s+%s=%s@%zu_%zu/A:%zu_%zu_%zu/B:%zu-%zu-%zu@%zu-%zu&%zu-%zu#%zu-%zu$%zu-"
                 "%zu!%zu-%zu;%zu-%zu|%s/C:%zu+%zu+%zu/D:0_%zu/E:content+%zu@%zu+%zu&%zu+%zu#%zu+"
                 "%zu/F:0_0/G:0_0/H:%zu=%zu^%zu=%zu|L-L%%/I:0=0/J:%zu+%zu-%zu",
                 ph[rnd(11)], ph[rnd(11)], ph[rnd(11)], ph[rnd(11)], ph[rnd(11)], rnd(4), rnd(4),
                 rnd(2), rnd(2), rnd(4), rnd(2), rnd(2), rnd(4), rnd(4), rnd(4), rnd(3), rnd(3),
                 rnd(3), rnd(3), rnd(3), rnd(3), rnd(3), rnd(3), rnd(3), rnd(3), ph[rnd(11)],
                 rnd(2), rnd(2), rnd(4), rnd(3), rnd(3), rnd(4), rnd(4), rnd(3), rnd(3), rnd(3),
                 rnd(3), rnd(12), rnd(10), rnd(4), rnd(4), rnd(14), rnd(12), rnd(3));
        lines[i] = labels[i];
    }
    HTS_Engine_initialize(&a);
    HTS_Engine_initialize(&b);
    CHECK(HTS_Engine_load(&a, &pa, 1) == TRUE);
    CHECK(HTS_Engine_load(&b, &pb, 1) == TRUE);
    if (HTS_Engine_get_nstream(&a) == 2 && HTS_Engine_get_nstream(&b) == 2 &&
        HTS_Engine_generate_state_sequence_from_strings(&a, lines, n) == TRUE &&
        HTS_Engine_generate_state_sequence_from_strings(&b, lines, n) == TRUE) {
        const HTS_SStreamSet *x = &a.sss, *y = &b.sss;
        CHECK(x->total_state == y->total_state && x->total_state == n * 5);
        for (st = 0; st < x->total_state && st < y->total_state; st++) {
            diff += x->duration[st] != y->duration[st];
            values++;
            for (s = 0; s < 2; s++) {
                const HTS_SStream *p = &x->sstream[s], *q = &y->sstream[s];
                for (k = 0; k < p->vector_length * p->win_size; k++) {
                    diff += p->mean[st][k] != q->mean[st][k];
                    diff += p->vari[st][k] != q->vari[st][k];
                    values += 2;
                }
                if (s == 1) {
                    diff += p->msd[st] != q->msd[st];
                    values++;
                }
                if (p->gv_switch && q->gv_switch) {
                    diff += p->gv_switch[st] != q->gv_switch[st];
                    values++;
                }
            }
        }
        for (s = 0; s < 2; s++) {
            const HTS_SStream *p = &x->sstream[s], *q = &y->sstream[s];
            CHECK(p->gv_mean && q->gv_mean);
            for (k = 0; p->gv_mean && q->gv_mean && k < p->vector_length; k++) {
                diff += p->gv_mean[k] != q->gv_mean[k] || p->gv_vari[k] != q->gv_vari[k];
                values += 2;
            }
        }
        {
            /* how much of the trees the labels reach */
            static unsigned char seen[4096];
            size_t distinct = 0, ti, pi;
            for (i = 0; i < n; i++) {
                HTS_ModelSet_get_duration_index(&b.ms, 0, labels[i], &ti, &pi);
                if (pi < sizeof seen && !seen[pi]++)
                    distinct++;
            }
            CHECK(diff == 0);
            printf("slt rewritten by gelos: %zu labels (%zu distinct duration pdfs), %zu states "
                   "through hts_engine, %zu values (durations, means, variances, MSD weights, "
                   "GV switches and pdfs) compared with the original voice's, %zu differ\n",
                   n, distinct, x->total_state, values, diff);
        }
    } else {
        CHECK_MSG(0, "hts_engine did not run the original and the rewritten slt voice");
    }
    HTS_Engine_refresh(&a);
    HTS_Engine_refresh(&b);
    HTS_Engine_clear(&a);
    HTS_Engine_clear(&b);
}

/* ---- voices gelos trained: test_htsvoice_engine --corpus CORPUS -------------
 * For face and head, CORPUS/models/<stream>/voice.gelos is gelos's model and
 * CORPUS/models/<stream>.htsvoice its export (padded with a constant stream
 * so the program runs it). Every context of hts/<stream>/lists/full_all.list
 * goes through three deciders: gelos (gelos_tree_lookup on voice.gelos, the
 * duration rule on its double means), libHTSEngine (HTS_Engine_load of the
 * .htsvoice) and /usr/bin/hts_engine -ot. They must pick the same leaves and
 * give the same state lengths; libHTSEngine's means and variances must be
 * gelos's at float32 precision, and contexts.txt must list gelos's leaves. */

/* What one decider chose for n labels of S states and n_str streams: leaf
 * numbers are 1-based as hts_engine prints them, 0 for "not reported". */
typedef struct choice {
    size_t n, S, n_str;
    long *dur_pdf; /* [n] */
    long *pdf;     /* [n][S][n_str] */
    long *len;     /* [n][S] frames */
} choice;

static int choice_alloc(choice *c, size_t n, size_t S, size_t n_str)
{
    c->n = n;
    c->S = S;
    c->n_str = n_str;
    c->dur_pdf = calloc(n, sizeof *c->dur_pdf);
    c->pdf = calloc(n * S * n_str, sizeof *c->pdf);
    c->len = calloc(n * S, sizeof *c->len);
    return c->dur_pdf && c->pdf && c->len ? 0 : -1;
}

static void choice_free(choice *c)
{
    free(c->dur_pdf);
    free(c->pdf);
    free(c->len);
    memset(c, 0, sizeof *c);
}

/* gelos's own choice; stream 1 (the padding) has one pdf. Durations by
 * hts_engine's rule, max(1, floor(mean + 0.5)), on the double mean. */
static void choice_gelos(choice *c, const gelos_voice *v, char **labels)
{
    for (size_t i = 0; i < c->n; i++) {
        int32_t p = gelos_tree_lookup(&v->dur_tree, &v->questions, labels[i]);
        c->dur_pdf[i] = (long)p + 1;
        for (size_t j = 0; j < c->S; j++) {
            double m = p < 0 ? 0 : v->dur_pdf[(size_t)p * 2 * c->S + j] + 0.5;
            c->len[i * c->S + j] = m < 1 ? 1 : (long)m;
            c->pdf[(i * c->S + j) * c->n_str] =
                (long)gelos_tree_lookup(&v->streams[0].trees[j], &v->questions, labels[i]) + 1;
            for (size_t k = 1; k < c->n_str; k++)
                c->pdf[(i * c->S + j) * c->n_str + k] = 1;
        }
    }
}

/* libHTSEngine's choice for the labels, in one state sequence. Also counts
 * the means and variances that differ from gelos's voice in float32. */
static int choice_library(choice *c, HTS_Engine *e, const gelos_voice *v, char **labels,
                          size_t *values, size_t *values_bad)
{
    const gelos_vstream *s = &v->streams[0];
    const size_t size = gelos_vstream_pdf_size(s), dim = s->vector_length * s->n_windows;
    if (HTS_Engine_generate_state_sequence_from_strings(e, labels, c->n) != TRUE ||
        HTS_Engine_get_total_state(e) != c->n * c->S)
        return -1;
    for (size_t i = 0; i < c->n; i++) {
        size_t ti, pi;
        HTS_ModelSet_get_duration_index(&e->ms, 0, labels[i], &ti, &pi);
        c->dur_pdf[i] = (long)pi;
        for (size_t j = 0; j < c->S; j++) {
            const size_t st = i * c->S + j;
            int32_t p = gelos_tree_lookup(&s->trees[j], &v->questions, labels[i]);
            const double *pdf = s->pdf[j] + (size_t)(p < 0 ? 0 : p) * size;
            c->len[st] = (long)HTS_Engine_get_state_duration(e, st);
            for (size_t k = 0; k < c->n_str; k++) {
                HTS_ModelSet_get_parameter_index(&e->ms, 0, k, j + 2, labels[i], &ti, &pi);
                c->pdf[st * c->n_str + k] = (long)pi;
            }
            for (size_t k = 0; k < dim; k++) {
                *values += 2;
                *values_bad += HTS_Engine_get_state_mean(e, 0, st, k) != f32(pdf[k]);
                *values_bad += e->sss.sstream[0].vari[st][k] != f32(pdf[dim + k]);
            }
        }
    }
    return 0;
}

/* The program's choice, from its -ot trace: per label "HMM[ i]", "Name ->
 * label", the duration pdf ("PDF index" before the first state), then per
 * state "State[ s]", "Length -> D(frames)" and per stream "Stream[ k]" ...
 * "PDF index -> P". Returns the number of labels seen, and counts the
 * names that differ from `labels`. */
static size_t choice_trace(choice *c, FILE *f, char **labels, size_t *names_bad)
{
    char line[4096];
    long hmm = -1, state = -1, stream = -1;
    while (fgets(line, sizeof line, f)) {
        const char *arrow = strstr(line, "->");
        long x = arrow ? strtol(arrow + 2, NULL, 10) : 0;
        if (strstr(line, "HMM[")) {
            hmm++;
            state = stream = -1;
        } else if (hmm < 0 || (size_t)hmm >= c->n) {
            continue;
        } else if (strstr(line, "Name") && arrow) {
            char *name = (char *)arrow + 2, *end;
            while (*name == ' ')
                name++;
            end = name + strcspn(name, "\r\n");
            *end = '\0';
            *names_bad += strcmp(name, labels[hmm]) != 0;
        } else if (strstr(line, "State[")) {
            state = strtol(strchr(line, '[') + 1, NULL, 10) - 2;
            stream = -1;
            if (state < 0 || (size_t)state >= c->S)
                state = -2;
        } else if (state >= 0 && strstr(line, "Length") && arrow) {
            c->len[(size_t)hmm * c->S + (size_t)state] = x;
        } else if (state >= 0 && strstr(line, "Stream[")) {
            stream = strtol(strchr(line, '[') + 1, NULL, 10);
            if (stream < 0 || (size_t)stream >= c->n_str)
                stream = -1;
        } else if (strstr(line, "PDF index") && arrow) {
            if (state == -1)
                c->dur_pdf[hmm] = x;
            else if (state >= 0 && stream >= 0)
                c->pdf[((size_t)hmm * c->S + (size_t)state) * c->n_str + (size_t)stream] = x;
        }
    }
    return hmm < 0 ? 0 : (size_t)hmm + 1;
}

/* Agreement of two choices: states with every stream's leaf the same,
 * labels with the same duration leaf, states with the same length. */
typedef struct agreement {
    size_t leaf, dur_leaf, len;
} agreement;

static agreement compare_choices(const choice *a, const choice *b, const char *who, char **labels)
{
    agreement r = {0, 0, 0};
    size_t shown = 0;
    for (size_t i = 0; i < a->n; i++) {
        r.dur_leaf += a->dur_pdf[i] == b->dur_pdf[i];
        for (size_t j = 0; j < a->S; j++) {
            const size_t st = i * a->S + j;
            int same = 1;
            for (size_t k = 0; k < a->n_str; k++)
                same &= a->pdf[st * a->n_str + k] == b->pdf[st * a->n_str + k];
            r.leaf += (size_t)same;
            r.len += a->len[st] == b->len[st];
            if ((!same || a->len[st] != b->len[st]) && shown++ < 5)
                fprintf(stderr,
                        "%s state %zu: gelos leaf %ld, %ld frames; %s leaf %ld, %ld frames\n",
                        labels[i], j + 2, a->pdf[st * a->n_str], a->len[st], who,
                        b->pdf[st * b->n_str], b->len[st]);
        }
    }
    return r;
}

/* contexts.txt lines "context dur-pdf state-pdfs..." that differ from
 * gelos's choice, or (size_t)-1 when the file is absent or a context is
 * missing. */
static size_t contexts_txt_differ(const char *path, const choice *g, char **labels)
{
    FILE *f = fopen(path, "r");
    char line[4096];
    size_t i = 0, bad = 0;
    if (!f)
        return (size_t)-1;
    while (fgets(line, sizeof line, f)) {
        char *p = line, *end;
        size_t n = strcspn(p, " \r\n");
        if (line[0] == '#' || n == 0)
            continue;
        if (i >= g->n || strlen(labels[i]) != n || strncmp(labels[i], p, n) != 0) {
            bad++;
            i++;
            continue;
        }
        p += n;
        bad += strtol(p, &end, 10) != g->dur_pdf[i];
        for (size_t j = 0; j < g->S; j++) {
            p = end;
            bad += strtol(p, &end, 10) != g->pdf[(i * g->S + j) * g->n_str];
        }
        i++;
    }
    fclose(f);
    return i == g->n ? bad : (size_t)-1;
}

static double pct(size_t a, size_t n)
{
    return n ? 100.0 * (double)a / (double)n : 100.0;
}

/* One stream of a trained corpus; returns 0 when it could be compared. */
static int corpus_stream(const char *corpus, const char *stream)
{
    char gv[1024], hv[1024], list[1024], ctx[1024], lab[1024], trace[1024], cmd[8192];
    char **labels = NULL, *vp = hv;
    size_t n = 0, values = 0, values_bad = 0, S;
    gelos_voice v;
    gelos_diag d;
    HTS_Engine e;
    choice g, lib, prog;
    agreement a;
    int rc = -1;

    memset(&g, 0, sizeof g);
    memset(&lib, 0, sizeof lib);
    memset(&prog, 0, sizeof prog);
    gelos_diag_init(&d);
    gelos_voice_init(&v);
    snprintf(gv, sizeof gv, "%s/models/%s/voice.gelos", corpus, stream);
    snprintf(hv, sizeof hv, "%s/models/%s.htsvoice", corpus, stream);
    snprintf(ctx, sizeof ctx, "%s/models/%s/contexts.txt", corpus, stream);
    snprintf(list, sizeof list, "%s/hts/%s/lists/full_all.list", corpus, stream);
    CHECK_OK(gelos_voice_read_path(gv, &v, &d), &d);
    CHECK_OK(gelos_hts_list_read_path(list, &labels, &n, &d), &d);
    if (v.n_streams != 1 || n == 0) {
        CHECK_MSG(0, "%s: expected a one-stream voice and contexts in %s", gv, list);
        goto done;
    }
    S = v.n_states;
    HTS_Engine_initialize(&e);
    if (HTS_Engine_load(&e, &vp, 1) != TRUE) {
        CHECK_MSG(0, "HTS_Engine_load refused %s", hv);
        HTS_Engine_clear(&e);
        goto done;
    }
    CHECK(HTS_Engine_get_nstate(&e) == S);
    CHECK(HTS_Engine_get_nstream(&e) == 2);
    if (choice_alloc(&g, n, S, 2) || choice_alloc(&lib, n, S, 2) || choice_alloc(&prog, n, S, 2)) {
        CHECK_MSG(0, "out of memory");
        HTS_Engine_clear(&e);
        goto done;
    }
    choice_gelos(&g, &v, labels);
    CHECK_MSG(choice_library(&lib, &e, &v, labels, &values, &values_bad) == 0,
              "libHTSEngine made no state sequence of %zu labels from %s", n, hv);
    HTS_Engine_refresh(&e);
    HTS_Engine_clear(&e);
    a = compare_choices(&g, &lib, "libHTSEngine", labels);
    CHECK(a.leaf == n * S && a.dur_leaf == n && a.len == n * S && values_bad == 0);
    {
        /* how much of the trees the contexts reach */
        size_t reached = 0, leaves = 0;
        for (size_t j = 0; j <= S; j++) {
            size_t np = j < S ? v.streams[0].trees[j].n_pdfs : v.dur_tree.n_pdfs;
            for (long p = 1; p <= (long)np; p++)
                for (size_t i = 0; i < n; i++)
                    if ((j < S ? g.pdf[(i * S + j) * 2] : g.dur_pdf[i]) == p) {
                        reached++;
                        break;
                    }
            leaves += np;
        }
        printf("%s: %zu contexts x %zu states (reaching %zu of the %zu leaves of the state and "
               "duration trees)\n",
               stream, n, S, reached, leaves);
    }
    printf("%s: libHTSEngine: %.0f %% same leaf (%zu/%zu states, %zu/%zu duration leaves), "
           "%.0f %% same durations (%zu/%zu); means and variances at float32: %zu of %zu "
           "differ\n",
           stream, pct(a.leaf, n * S), a.leaf, n * S, a.dur_leaf, n, pct(a.len, n * S), a.len,
           n * S, values_bad, values);
    {
        size_t bad = contexts_txt_differ(ctx, &g, labels);
        CHECK_MSG(bad == 0, "%s: %zu lines differ from voice.gelos's leaves", ctx, bad);
    }
#ifdef GELOS_HTS_ENGINE_PROGRAM
    {
        FILE *f;
        size_t names_bad = 0, seen;
        int r;
        snprintf(lab, sizeof lab, "%s/engine_corpus_%s.lab", GELOS_TEST_TMP, stream);
        snprintf(trace, sizeof trace, "%s/engine_corpus_%s.trace", GELOS_TEST_TMP, stream);
        /* one label per line without times: hts_engine takes a line as timed
         * only when its first token is an integer, and contexts never are */
        f = fopen(lab, "w");
        for (size_t i = 0; f && i < n; i++)
            fprintf(f, "%s\n", labels[i]);
        if (!f || fclose(f) != 0) {
            CHECK_MSG(0, "cannot write %s", lab);
            goto done;
        }
        remove(trace);
        snprintf(cmd, sizeof cmd, "'%s' -m '%s' -ot '%s' '%s' > '%s.out' 2>&1",
                 GELOS_HTS_ENGINE_PROGRAM, hv, trace, lab, trace);
        r = system(cmd);
        CHECK_MSG(r == 0, "%s exited with %d", cmd, r);
        f = fopen(trace, "r");
        if (!f) {
            CHECK_MSG(0, "no trace file %s", trace);
            goto done;
        }
        seen = choice_trace(&prog, f, labels, &names_bad);
        fclose(f);
        a = compare_choices(&g, &prog, "hts_engine -ot", labels);
        CHECK_MSG(seen == n, "the trace has %zu labels, expected %zu", seen, n);
        CHECK(names_bad == 0);
        CHECK(a.leaf == n * S && a.dur_leaf == n && a.len == n * S);
        printf("%s: /usr/bin/hts_engine -ot: %.0f %% same leaf (%zu/%zu states, %zu/%zu "
               "duration leaves), %.0f %% same durations (%zu/%zu)\n",
               stream, pct(a.leaf, n * S), a.leaf, n * S, a.dur_leaf, n, pct(a.len, n * S), a.len,
               n * S);
    }
    rc = 0;
#else
    (void)lab;
    (void)trace;
    (void)cmd;
    printf("%s: the hts_engine program was not found (Debian package htsengine)\n", stream);
    rc = 1;
#endif
done:
    choice_free(&g);
    choice_free(&lib);
    choice_free(&prog);
    gelos_list_free(labels, n);
    gelos_voice_free(&v);
    return rc;
}

/* Returns the exit code: 77 when the program is absent and all else agreed. */
static int corpus_mode(const char *corpus)
{
    int missing = 0;
    missing |= corpus_stream(corpus, "face") > 0;
    missing |= corpus_stream(corpus, "head") > 0;
    if (tu_failures == 0 && missing) {
        tu_finish("test_htsvoice_engine --corpus");
        return TU_SKIP;
    }
    return tu_finish("test_htsvoice_engine --corpus");
}

int main(int argc, char **argv)
{
    gelos_voice v, r;
    gelos_diag d;
    HTS_Engine engine;
    char path[600], *vp = path;
    static char labels[N_LABELS][32];
    char *lines[N_LABELS];
    size_t i, j, k, pdf_bad = 0, dur_bad = 0, val_bad = 0, idx_bad = 0, floor1 = 0, halves = 0;
    int round;

    if (argc == 3 && strcmp(argv[1], "--corpus") == 0)
        return corpus_mode(argv[2]);
    if (argc != 1) {
        fprintf(stderr, "usage: test_htsvoice_engine [--corpus CORPUS]\n");
        return 2;
    }
    gelos_diag_init(&d);
    for (round = 0; round < 3; round++) {
        make_voice(&v);
        CHECK_OK(gelos_voice_check(&v, &d), &d);
        snprintf(path, sizeof path, "%s/engine_%d.htsvoice", GELOS_TEST_TMP, round);
        CHECK_OK(gelos_htsvoice_write_path(path, &v, 0, &d), &d);
        CHECK_OK(gelos_htsvoice_read_path(path, &r, &d), &d);
        gelos_voice_free(&r);
        HTS_Engine_initialize(&engine);
        if (HTS_Engine_load(&engine, &vp, 1) != TRUE) {
            CHECK_MSG(0, "HTS_Engine_load refused %s", path);
            HTS_Engine_clear(&engine);
            gelos_voice_free(&v);
            continue;
        }
        CHECK(HTS_Engine_get_nstate(&engine) == N_STATES);
        CHECK(HTS_Engine_get_nstream(&engine) == 1);
        CHECK(HTS_Engine_get_sampling_frequency(&engine) == 100);
        CHECK(HTS_Engine_get_fperiod(&engine) == 1);
        CHECK(!strcmp(HTS_Engine_get_fullcontext_label_format(&engine), "face"));
        for (i = 0; i < N_LABELS; i++) {
            random_label(labels[i], sizeof labels[i]);
            lines[i] = labels[i];
        }
        CHECK(HTS_Engine_generate_state_sequence_from_strings(&engine, lines, N_LABELS) == TRUE);
        CHECK(HTS_Engine_get_total_state(&engine) == N_LABELS * N_STATES);
        for (i = 0; i < N_LABELS; i++) {
            size_t ti, pi;
            int32_t gd = gelos_tree_lookup(&v.dur_tree, &v.questions, labels[i]);
            HTS_ModelSet_get_duration_index(&engine.ms, 0, labels[i], &ti, &pi);
            if ((int32_t)pi != gd + 1)
                idx_bad++;
            for (j = 0; j < N_STATES; j++) {
                size_t st = i * N_STATES + j;
                const gelos_vstream *s = &v.streams[0];
                int32_t p = gelos_tree_lookup(&s->trees[j], &v.questions, labels[i]);
                const double *pdf = s->pdf[j] + (size_t)p * gelos_vstream_pdf_size(s);
                size_t size = gelos_vstream_pdf_size(s), q, match = (size_t)-1;
                {
                    double m = v.dur_pdf[(size_t)gd * 2 * N_STATES + j];
                    floor1 += m < 0.5;
                    halves += m - floor(m) == 0.5;
                }
                HTS_ModelSet_get_parameter_index(&engine.ms, 0, 0, j + 2, labels[i], &ti, &pi);
                if ((int32_t)pi != p + 1 || ti != j + 2)
                    idx_bad++;
                if (HTS_Engine_get_state_duration(&engine, st) !=
                    expected_duration(&v, labels[i], j)) {
                    if (dur_bad++ < 5)
                        fprintf(stderr, "%s state %zu: hts_engine %zu frames, gelos %zu\n",
                                labels[i], j + 2, HTS_Engine_get_state_duration(&engine, st),
                                expected_duration(&v, labels[i], j));
                }
                for (k = 0; k < L * W; k++)
                    if (HTS_Engine_get_state_mean(&engine, 0, st, k) != pdf[k] ||
                        engine.sss.sstream[0].vari[st][k] != pdf[L * W + k])
                        val_bad++;
                /* which pdf of the tree hts_engine's means are */
                for (q = 0; q < s->trees[j].n_pdfs; q++) {
                    for (k = 0; k < L * W; k++)
                        if (HTS_Engine_get_state_mean(&engine, 0, st, k) != s->pdf[j][q * size + k])
                            break;
                    if (k == L * W)
                        match = q;
                }
                if (match != (size_t)p)
                    pdf_bad++;
            }
        }
        CHECK(pdf_bad == 0 && idx_bad == 0 && dur_bad == 0 && val_bad == 0);
        printf("round %d: %zu labels x %d states through HTS_Engine_load: pdfs differ %zu, tree "
               "indices differ %zu, durations differ %zu, means/variances differ %zu (trees of "
               "%zu duration and %zu..%zu stream leaves)\n",
               round, (size_t)N_LABELS, N_STATES, pdf_bad, idx_bad, dur_bad, val_bad,
               v.dur_tree.n_pdfs, v.streams[0].trees[0].n_pdfs, v.streams[0].trees[4].n_pdfs);
        HTS_Engine_refresh(&engine);
        HTS_Engine_clear(&engine);
        if (round == 0)
            run_program(&v, labels, 60, GELOS_TEST_TMP);
        gelos_voice_free(&v);
    }
    test_slt_rewritten();
    printf("durations: %zu states with a mean below 0.5 (1 frame), %zu with a mean on .5\n", floor1,
           halves);
    return tu_finish("test_htsvoice_engine");
}
#endif
