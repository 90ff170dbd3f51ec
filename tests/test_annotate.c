/* annotate: oscillation boundaries on synthetic signals, head and face
 * units, full-context label and question formats (golden), dynamic
 * features by hand, scoring, question files read back. */
#include <math.h>
#include <string.h>

#include "gelos_annotate.h"
#include "testutil.h"

#define N 600
#define RATE 100.0
#define PI 3.14159265358979323846

/* Pitch-like signal: rest at 0, a laugh over [100, 500) that tilts back
 * by 10 to a first minimum at 120, then bumps of height 3 between the
 * minima m[], then back to rest. */
static const size_t minima_true[] = {120, 170, 225, 290, 340, 400, 460};
#define N_MIN (sizeof minima_true / sizeof *minima_true)

static void make_signal(double *s, double noise)
{
    size_t t, k;
    unsigned long x = 12345;
    for (t = 0; t < N; t++) {
        double v = 0;
        if (t >= 100 && t < 120)
            v = -10.0 * (1 - cos(PI * (double)(t - 100) / 20)) / 2;
        else if (t >= 460 && t < 520)
            v = -10.0 * (1 + cos(PI * (double)(t - 460) / 60)) / 2;
        else if (t >= 120 && t < 460) {
            for (k = 0; k + 1 < N_MIN; k++)
                if (t >= minima_true[k] && t < minima_true[k + 1]) {
                    double ph = (double)(t - minima_true[k]) /
                                (double)(minima_true[k + 1] - minima_true[k]);
                    v = -10.0 + 3.0 * (1 - cos(2 * PI * ph)) / 2;
                }
        }
        x = x * 1103515245ul + 12345ul;
        s[t] = v + noise * ((double)((x >> 16) & 0x7fff) / 32767.0 - 0.5);
    }
}

static void test_minima(void)
{
    double s[N];
    size_t m[32], n = 0, k;
    gelos_osc_opts o;
    gelos_osc_opts_default(&o);
    make_signal(s, 0.05);
    CHECK(gelos_osc_minima(s, N, RATE, 100, 500, &o, m, 32, &n) == GELOS_OK);
    CHECK_MSG(n == N_MIN, "found %zu minima", n);
    for (k = 0; k < n && k < N_MIN; k++)
        CHECK_MSG(m[k] + 2 >= minima_true[k] && m[k] <= minima_true[k] + 2, "minimum %zu at %zu", k,
                  m[k]);
    /* a tiny wiggle is not a boundary; a too-short period keeps the deeper minimum */
    make_signal(s, 0);
    s[300] -= 0.2;
    s[301] -= 0.1;
    CHECK(gelos_osc_minima(s, N, RATE, 100, 500, &o, m, 32, &n) == GELOS_OK && n == N_MIN);
    o.min_period = 0.8;
    CHECK(gelos_osc_minima(s, N, RATE, 100, 500, &o, m, 32, &n) == GELOS_OK && n < N_MIN);
    CHECK(gelos_osc_minima(s, N, RATE, 500, 100, &o, m, 32, &n) == GELOS_ERR_INVALID);
    /* buffer too small: the count is still told */
    gelos_osc_opts_default(&o);
    CHECK(gelos_osc_minima(s, N, RATE, 100, 500, &o, m, 2, &n) == GELOS_OK && n == N_MIN);
}

static void test_refine(void)
{
    double r[20];
    size_t m[3] = {5, 6, 15}, i;
    for (i = 0; i < 20; i++)
        r[i] = fabs((double)i - 8) + (i == 16 ? -5 : 0);
    gelos_osc_refine(r, 20, 3, m, 3);
    /* 5 stays (it may not pass the next boundary, 6), 6 moves to 8, 15 to 16 */
    CHECK(m[0] == 5 && m[1] == 8 && m[2] == 16);
}

static void test_units_and_labels(void)
{
    double s[N];
    uint8_t cls[N];
    gelos_units h, f;
    gelos_htk_lab lab;
    char buf[1024];
    size_t t, k;
    make_signal(s, 0.05);
    for (t = 0; t < N; t++)
        cls[t] = t < 105 ? 0 : t < 480 ? 1 : 2;
    CHECK(gelos_head_units(s, NULL, N, RATE, cls, NULL, &h) == GELOS_OK);
    CHECK(gelos_face_units(cls, N, &f) == GELOS_OK);
    CHECK_MSG(h.n == N_MIN + 1, "%zu head units", h.n);
    CHECK(f.n == 3 && f.u[1].start == 105 && f.u[1].end == 480);
    if (h.n == N_MIN + 1) {
        CHECK(h.u[0].cls == GELOS_HEAD_NEUTRAL && h.u[0].start == 0);
        CHECK(h.u[1].cls == GELOS_HEAD_OSC && h.u[1].pos == 1 && h.u[1].count == N_MIN - 1);
        CHECK(h.u[h.n - 1].cls == GELOS_HEAD_NEUTRAL && h.u[h.n - 1].end == N);
        for (k = 1; k + 1 < h.n; k++)
            CHECK(h.u[k].cls == GELOS_HEAD_OSC && h.u[k].pos == k);
        gelos_head_full_label(&h, 0, buf, sizeof buf);
        CHECK_MSG(strcmp(buf, "x^x-neutral+osc=osc@x_x") == 0, "%s", buf);
        gelos_head_full_label(&h, 2, buf, sizeof buf);
        CHECK_MSG(strcmp(buf, "neutral^osc-osc+osc=osc@2_5") == 0, "%s", buf);
        gelos_head_full_label(&h, h.n - 2, buf, sizeof buf);
        CHECK_MSG(strcmp(buf, "osc^osc-osc+neutral=x@6_5") == 0, "%s", buf);
    }
    gelos_face_full_label(&f, 0, buf, sizeof buf);
    CHECK(strcmp(buf, "x-A+B") == 0);
    gelos_face_full_label(&f, 1, buf, sizeof buf);
    CHECK(strcmp(buf, "A-B+C") == 0);
    gelos_face_full_label(&f, 2, buf, sizeof buf);
    CHECK(strcmp(buf, "B-C+x") == 0);
    /* labels: 100 ns units, full context, never a leading digit */
    CHECK(gelos_units_to_lab(&h, 1, 1, RATE, &lab) == GELOS_OK);
    CHECK(lab.n == h.n && lab.segs[1].start == (long long)h.u[1].start * 100000);
    for (k = 0; k < lab.n; k++)
        CHECK(!(lab.segs[k].label[0] >= '0' && lab.segs[k].label[0] <= '9') &&
              strlen(lab.segs[k].label) < 1024);
    gelos_htk_lab_free(&lab);
    /* mono labels read back as the same units */
    CHECK(gelos_units_to_lab(&h, 1, 0, RATE, &lab) == GELOS_OK);
    {
        gelos_units back;
        CHECK(gelos_units_from_lab(&lab, 1, RATE, N, &back, NULL) == GELOS_OK);
        CHECK(back.n == h.n);
        for (k = 0; k < back.n && k < h.n; k++)
            CHECK(back.u[k].start == h.u[k].start && back.u[k].cls == h.u[k].cls &&
                  back.u[k].pos == h.u[k].pos && back.u[k].count == h.u[k].count);
        gelos_units_free(&back);
    }
    free(lab.segs[1].label);
    lab.segs[1].label = gelos_strdup("wobble");
    {
        gelos_units back;
        gelos_diag d;
        gelos_diag_init(&d);
        CHECK(gelos_units_from_lab(&lab, 1, RATE, N, &back, &d) == GELOS_ERR_FORMAT);
        CHECK(strstr(d.message, "segment 2") != NULL);
    }
    gelos_htk_lab_free(&lab);

    /* questions: golden lines, and every full label answers its C- question */
    {
        gelos_hts_qset qs;
        char *text = NULL;
        size_t n = 0;
        FILE *mf;
        long i;
        gelos_hts_qset_init(&qs);
        CHECK(gelos_head_questions(7, &qs) == GELOS_OK);
        mf = open_memstream(&text, &n);
        CHECK(gelos_hts_qset_write_file(mf, &qs, NULL) == GELOS_OK);
        fclose(mf);
        CHECK(strstr(text, "QS \"LL-neutral\" { \"neutral^*\" }\n") != NULL);
        CHECK(strstr(text, "QS \"RR-osc\" { \"*=osc@*\" }\n") != NULL);
        CHECK(strstr(text, "QS \"Pos<=3\" { \"*@1_*\",\"*@2_*\",\"*@3_*\" }\n") != NULL);
        CHECK(strstr(text, "QS \"Num>=5\" { \"*_5\" }\n") != NULL);
        for (k = 0; k < h.n; k++) {
            int hits = 0;
            gelos_head_full_label(&h, k, buf, sizeof buf);
            for (i = 0; i < (long)qs.n; i++)
                if (strncmp(qs.q[i].name, "C-", 2) == 0)
                    hits += gelos_hts_question_match(&qs.q[i], buf);
            CHECK_MSG(hits == 1, "%s answers %d C- questions", buf, hits);
        }
        {
            gelos_hts_qset back;
            CHECK(gelos_hts_qset_read_mem(text, n, "q", &back, NULL) == GELOS_OK);
            CHECK(back.n == qs.n && strcmp(back.q[qs.n - 1].name, qs.q[qs.n - 1].name) == 0);
            gelos_hts_qset_free(&back);
        }
        free(text);
        gelos_hts_qset_free(&qs);
        gelos_hts_qset_init(&qs);
        CHECK(gelos_face_questions(&qs) == GELOS_OK);
        for (k = 0; k < f.n; k++) {
            int hits = 0;
            gelos_face_full_label(&f, k, buf, sizeof buf);
            for (i = 0; i < (long)qs.n; i++)
                if (strncmp(qs.q[i].name, "C-", 2) == 0)
                    hits += gelos_hts_question_match(&qs.q[i], buf);
            CHECK(hits == 1);
        }
        gelos_hts_qset_free(&qs);
    }
    gelos_units_free(&h);
    gelos_units_free(&f);
}

static void test_questions_io(void)
{
    static const char txt[] = "// a comment line is skipped\nQS C-a {*-a+*}\n"
                              "QS \"L-vc\" { \"*^d-*\",\"*^n-*\" }\nQS \"broken\" { \"x\" ";
    gelos_hts_qset qs;
    gelos_diag d;
    gelos_diag_init(&d);
    CHECK(gelos_hts_qset_read_mem(txt, strlen(txt), "q", &qs, &d) == GELOS_ERR_TRUNCATED);
    CHECK(d.line == 4);
    CHECK_OK(gelos_hts_qset_read_mem(txt, strlen(txt) - 19, "q", &qs, &d), &d);
    CHECK(qs.n == 2 && strcmp(qs.q[0].patterns[0], "*-a+*") == 0 && qs.q[1].n == 2);
    CHECK(gelos_hts_pattern_match("*^n-*", "x^n-a") && !gelos_hts_pattern_match("*^n-*", "x^m-a"));
    CHECK(gelos_hts_pattern_match("?-B+*", "A-B+C") && !gelos_hts_pattern_match("*_5", "x@1_15x"));
    {
        const char *bad = "a,b";
        CHECK(gelos_hts_qset_add(&qs, "bad", &bad, 1) == GELOS_ERR_INVALID);
    }
    gelos_hts_qset_free(&qs);
}

static void test_dynamic(void)
{
    /* same numbers as SPTK `delta -l 2 -d -0.5 0 0.5 -d 1 -2 1` on 5 frames */
    static const double x[10] = {1, 3, 2, 5, 4, 7, 8, 9, 16, 11};
    static const float want[5][6] = {{1, 3, 0.5f, 1, 1, 2},
                                     {2, 5, 1.5f, 2, 1, 0},
                                     {4, 7, 3, 2, 2, 0},
                                     {8, 9, 6, 2, 4, 0},
                                     {16, 11, 4, 1, -8, -2}};
    float out[30];
    size_t i, j;
    gelos_dynamic_features(x, 5, 2, out);
    for (i = 0; i < 5; i++)
        for (j = 0; j < 6; j++)
            CHECK_MSG(out[i * 6 + j] == want[i][j], "frame %zu value %zu: %g", i, j,
                      (double)out[i * 6 + j]);
}

static void test_score(void)
{
    gelos_units found, truth, face;
    gelos_htk_lab a, b, c;
    gelos_osc_score sc;
    memset(&sc, 0, sizeof sc);
    gelos_htk_lab_init(&a);
    gelos_htk_lab_init(&b);
    gelos_htk_lab_init(&c);
    /* truth: osc 100-150-200; found: 102-150-206 (one boundary 6 frames off) */
    gelos_htk_lab_add(&b, 0, 10000000, "neutral");
    gelos_htk_lab_add(&b, 10000000, 15000000, "osc");
    gelos_htk_lab_add(&b, 15000000, 20000000, "osc");
    gelos_htk_lab_add(&b, 20000000, 40000000, "neutral");
    gelos_htk_lab_add(&a, 0, 10200000, "neutral");
    gelos_htk_lab_add(&a, 10200000, 15000000, "osc");
    gelos_htk_lab_add(&a, 15000000, 20600000, "osc");
    gelos_htk_lab_add(&a, 20600000, 40000000, "neutral");
    gelos_htk_lab_add(&c, 0, 9000000, "A");
    gelos_htk_lab_add(&c, 9000000, 21000000, "B");
    gelos_htk_lab_add(&c, 21000000, 40000000, "A");
    CHECK(gelos_units_from_lab(&a, 1, RATE, 400, &found, NULL) == GELOS_OK);
    CHECK(gelos_units_from_lab(&b, 1, RATE, 400, &truth, NULL) == GELOS_OK);
    CHECK(gelos_units_from_lab(&c, 0, RATE, 400, &face, NULL) == GELOS_OK);
    CHECK(gelos_osc_score_take(&found, &truth, &face, RATE, 3, 0.3, &sc) == GELOS_OK);
    gelos_osc_score_finish(&sc);
    CHECK(sc.n_true == 3 && sc.n_found == 3 && sc.n_match == 2);
    CHECK_NEAR(sc.f1, 2.0 / 3.0, 1e-12);
    CHECK(sc.n_laughs == 1 && sc.n_count_exact == 1 && sc.table_found[2] == 1);
    gelos_units_free(&found);
    gelos_units_free(&truth);
    gelos_units_free(&face);
    gelos_htk_lab_free(&a);
    gelos_htk_lab_free(&b);
    gelos_htk_lab_free(&c);
}

int main(void)
{
    test_minima();
    test_refine();
    test_units_and_labels();
    test_questions_io();
    test_dynamic();
    test_score();
    return tu_finish("test_annotate");
}
