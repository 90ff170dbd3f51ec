/* Every writer and reader under a comma-decimal locale, as a host program
 * with a GUI toolkit has (setlocale(LC_ALL, "de_DE.UTF-8")): what gelos
 * writes must be the very bytes it writes in the C locale, and read back
 * to the same values.
 *
 * The locale is built with localedef into a temporary LOCPATH, so the test
 * needs no installed locale, only the locale sources (Debian package
 * `locales`); without them it is skipped (77). */
#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "gelos_c3d.h"
#include "gelos_eaf.h"
#include "gelos_hmm.h"
#include "gelos_htk.h"
#include "gelos_htkparam.h"
#include "gelos_hts.h"
#include "gelos_json.h"
#include "gelos_manifest.h"
#include "gelos_motive.h"
#include "gelos_pca.h"
#include "gelos_text.h"
#include "gelos_textgrid.h"
#include "gelos_wav.h"
#include "testutil.h"

#define COMMA "de_DE.UTF-8"
#define LOCALE_SRC "/usr/share/i18n/locales/de_DE"

static char tmp[512];

static void use_c(void)
{
    setlocale(LC_ALL, "C");
}

static void use_comma(void)
{
    setlocale(LC_ALL, COMMA);
}

/* Build de_DE.UTF-8 under tmp/locale and point LOCPATH there. 1 when the
 * locale is in use and has ',' as its decimal point, 0 to skip. */
static int make_comma_locale(void)
{
    char dir[600], cmd[1400];
    const struct lconv *lc;
    if (access(LOCALE_SRC, R_OK) != 0) {
        fprintf(stderr, "test_locale: no locale source %s (Debian package locales): skipped\n",
                LOCALE_SRC);
        return 0;
    }
    snprintf(dir, sizeof dir, "%s/locale", tmp);
    mkdir(dir, 0777);
    snprintf(cmd, sizeof cmd, "localedef -i de_DE -f UTF-8 '%s/" COMMA "' >/dev/null 2>&1", dir);
    /* localedef exits 1 for mere warnings; whether setlocale works decides */
    if (system(cmd) == -1) {
        fprintf(stderr, "test_locale: cannot run localedef: skipped\n");
        return 0;
    }
    setenv("LOCPATH", dir, 1);
    if (!setlocale(LC_ALL, COMMA)) {
        fprintf(stderr, "test_locale: localedef made no usable %s in %s: skipped\n", COMMA, dir);
        return 0;
    }
    lc = localeconv();
    CHECK_MSG(lc && strcmp(lc->decimal_point, ",") == 0, "decimal point '%s'",
              lc ? lc->decimal_point : "?");
    {
        char b[32];
        snprintf(b, sizeof b, "%.1f", 0.5); /* what printf does here, unaided */
        CHECK_MSG(strcmp(b, "0,5") == 0, "printf gives %s", b);
    }
    use_c();
    return 1;
}

/* ---- capturing what a writer writes -------------------------------------- */

typedef gelos_status (*file_writer)(FILE *f, const void *ctx, gelos_diag *d);
typedef gelos_status (*path_writer)(const char *path, const void *ctx, gelos_diag *d);

static char *run_file(file_writer w, const void *ctx, size_t *n)
{
    char *buf = NULL;
    size_t len = 0;
    gelos_diag d;
    FILE *f = open_memstream(&buf, &len);
    gelos_diag_init(&d);
    if (!f)
        return NULL;
    CHECK_OK(w(f, ctx, &d), &d);
    fclose(f);
    *n = len;
    return buf;
}

static char *run_path(path_writer w, const void *ctx, const char *name, size_t *n)
{
    char path[700];
    gelos_diag d;
    gelos_diag_init(&d);
    snprintf(path, sizeof path, "%s/%s", tmp, name);
    CHECK_OK(w(path, ctx, &d), &d);
    return tu_slurp(path, n);
}

static int formats = 0;

/* The bytes written in the C locale and in the comma locale must agree;
 * the comma locale's bytes are returned (malloc'd), the locale left set. */
static void same_bytes(const char *what, char *a, size_t na, char *b, size_t nb)
{
    size_t i = 0;
    formats++;
    CHECK_MSG(a && b, "%s: nothing written", what);
    if (!a || !b)
        return;
    while (i < na && i < nb && a[i] == b[i])
        i++;
    CHECK_MSG(na == nb && i == na,
              "%s: the comma locale writes other bytes from byte %zu: \"%.40s\" instead of "
              "\"%.40s\"",
              what, i, b + (i > 8 ? i - 8 : 0), a + (i > 8 ? i - 8 : 0));
}

static char *both_file(const char *what, file_writer w, const void *ctx, size_t *n)
{
    size_t na = 0;
    char *a, *b;
    use_c();
    a = run_file(w, ctx, &na);
    use_comma();
    b = run_file(w, ctx, n);
    same_bytes(what, a, na, b, *n);
    free(a);
    return b;
}

static char *both_path(const char *what, path_writer w, const void *ctx, const char *name,
                       size_t *n)
{
    size_t na = 0;
    char *a, *b;
    use_c();
    a = run_path(w, ctx, name, &na);
    use_comma();
    b = run_path(w, ctx, name, n);
    same_bytes(what, a, na, b, *n);
    free(a);
    return b;
}

/* ---- core: the formatter, the cursor, printf in the C locale ------------- */

static void test_core(void)
{
    char b[64], *s;
    double v = 0;
    gelos_diag d;
    use_comma();
    gelos_fmt_double(b, sizeof b, 0.5);
    CHECK_MSG(strcmp(b, "0.5") == 0, "gelos_fmt_double: %s", b);
    gelos_fmt_double(b, sizeof b, 1.0 / 3.0);
    CHECK_MSG(strcmp(b, "0.3333333333333333") == 0, "gelos_fmt_double: %s", b);
    gelos_fmt_double_g(b, sizeof b, 2.5, 17);
    CHECK_MSG(strcmp(b, "2.5") == 0, "gelos_fmt_double_g: %s", b);
    gelos_fmt_double_g(b, sizeof b, 0.1, 17);
    CHECK_MSG(strcmp(b, "0.10000000000000001") == 0, "gelos_fmt_double_g: %s", b);
    /* more than 19 digits: the slow path */
    CHECK(gelos_span_to_double(gelos_span_cstr("0.1000000000000000055511151231257827"), &v) == 0 &&
          v == 0.1);
    CHECK(gelos_span_to_double(gelos_span_cstr("2.5e-310"), &v) == 0 && v == 2.5e-310);
    CHECK(gelos_span_to_double(gelos_span_cstr("2,5"), &v) == GELOS_TEXT_SYNTAX);
    CHECK(gelos_strtod_c("1.25", NULL) == 1.25);
    gelos_snprintf_c(b, sizeof b, "%.2f %g %e", 0.5, 2.5, 0.25);
    CHECK_MSG(strcmp(b, "0.50 2.5 2.500000e-01") == 0, "gelos_snprintf_c: %s", b);
    s = gelos_asprintf("%.1f", 0.5);
    CHECK_MSG(s && strcmp(s, "0.5") == 0, "gelos_asprintf: %s", s ? s : "NULL");
    gelos_free(s);
    gelos_diag_init(&d);
    gelos_diag_set(&d, GELOS_ERR_RANGE, "", 0, 0, -1, "rate %g", 0.5);
    gelos_diag_warn(&d, "share %.1f%%", 12.5);
    CHECK_MSG(strcmp(d.message, "rate 0.5") == 0, "diagnostic: %s", d.message);
    CHECK_MSG(strcmp(d.warn[0], "share 12.5%") == 0, "warning: %s", d.warn[0]);
    {
        char *buf = NULL;
        size_t len = 0;
        FILE *f = open_memstream(&buf, &len);
        if (f) {
            gelos_fprintf_c(f, "report %.3f %6.2f%%", 0.5, 12.25);
            fclose(f);
            CHECK_MSG(strcmp(buf, "report 0.500  12.25%") == 0, "gelos_fprintf_c: %s", buf);
        }
        free(buf);
    }
    /* the host's own printf is left as it was */
    snprintf(b, sizeof b, "%.1f", 0.5);
    CHECK_MSG(strcmp(b, "0,5") == 0, "host printf: %s", b);
    use_c();
}

/* ---- JSON ------------------------------------------------------------------ */

static const double json_vals[] = {0.5, 2.5, 1.0 / 3.0, -1e-7, 1e300, 123456.789, 42, 4.9e-324};
#define N_JSON (sizeof json_vals / sizeof json_vals[0])

static gelos_status json_w(FILE *f, const void *ctx, gelos_diag *d)
{
    gelos_json j;
    (void)ctx;
    (void)d;
    gelos_json_init(&j, f, 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_num(&j, "half", 0.5);
    gelos_json_numf(&j, "short", 3.14159265, 4);
    gelos_json_begin_array(&j, "v");
    for (size_t i = 0; i < N_JSON; i++)
        gelos_json_num(&j, NULL, json_vals[i]);
    gelos_json_end_array(&j);
    gelos_json_end_object(&j);
    return gelos_json_finish(&j);
}

static void test_json(void)
{
    size_t n = 0;
    char *b = both_file("JSON", json_w, NULL, &n), *back = NULL;
    size_t nback = 0;
    gelos_jvalue v;
    gelos_diag d;
    gelos_diag_init(&d);
    if (!b)
        return;
    CHECK_MSG(strstr(b, "\"half\": 0.5") != NULL, "JSON: %s", b);
    CHECK_OK(gelos_jvalue_read_mem(b, n, "locale.json", &v, &d), &d);
    if (v.type == GELOS_JSON_OBJECT) {
        const gelos_jvalue *h = gelos_jvalue_get(&v, "half"), *a = gelos_jvalue_get(&v, "v");
        CHECK(h && h->num == 0.5);
        CHECK(a && a->n == N_JSON);
        for (size_t i = 0; a && i < a->n && i < N_JSON; i++)
            CHECK_MSG(a->items[i].num == json_vals[i], "JSON: %s read as %.17g", a->items[i].text,
                      a->items[i].num);
        gelos_jvalue_free(&v);
    }
    {
        const char doc[] = "{\"rate\": 0.5, \"long\": 0.1000000000000000055511151231257827}";
        CHECK_OK(gelos_jvalue_read_mem(doc, sizeof doc - 1, "rate.json", &v, &d), &d);
        CHECK(gelos_jvalue_get(&v, "rate") && gelos_jvalue_get(&v, "rate")->num == 0.5);
        CHECK(gelos_jvalue_get(&v, "long") && gelos_jvalue_get(&v, "long")->num == 0.1);
        gelos_jvalue_free(&v);
    }
    /* a tree made in the program (numbers without source text) */
    gelos_jvalue_init(&v, GELOS_JSON_ARRAY);
    {
        gelos_jvalue x;
        gelos_jvalue_number(&x, 2.5);
        CHECK(gelos_jvalue_push(&v, &x) == GELOS_OK);
    }
    use_comma();
    CHECK(gelos_jvalue_write_mem(&v, 0, &back, &nback) == GELOS_OK);
    CHECK_MSG(back && strcmp(back, "[2.5]") == 0, "JSON tree: %s", back ? back : "NULL");
    gelos_free(back);
    gelos_jvalue_free(&v);
    use_c();
    free(b);
}

/* ---- PCA model ------------------------------------------------------------- */

static void make_pca(gelos_pca_model *m)
{
    const double c = 1.0 / sqrt(2.0);
    CHECK(gelos_pca_model_alloc(m, "face", 3, 2) == GELOS_OK);
    m->n_frames = 250;
    m->scale[0] = 0.5;
    m->scale[1] = 2.5;
    m->scale[2] = 1.0 / 3.0;
    m->mean[0] = -12.75;
    m->mean[1] = 0.1;
    m->mean[2] = 1e-9;
    m->variance[0] = 2.5;
    m->variance[1] = 0.5;
    m->total_variance = 3.25;
    m->components[0] = c;
    m->components[1] = -c;
    m->components[2] = 0;
    m->components[3] = 0;
    m->components[4] = 0;
    m->components[5] = 1;
}

static gelos_status pca_w(FILE *f, const void *ctx, gelos_diag *d)
{
    return gelos_pca_model_write_file(f, ctx, d);
}

static void test_pca(void)
{
    gelos_pca_model m, back;
    gelos_diag d;
    size_t n = 0;
    char *b;
    gelos_diag_init(&d);
    make_pca(&m);
    b = both_file("PCA model", pca_w, &m, &n);
    if (b) {
        CHECK_OK(gelos_pca_model_read_mem(b, n, "pca_face.txt", &back, &d), &d);
        if (back.dim == 3 && back.n_comp == 2) {
            CHECK(back.total_variance == m.total_variance);
            for (size_t i = 0; i < 3; i++)
                CHECK(back.scale[i] == m.scale[i] && back.mean[i] == m.mean[i]);
            for (size_t i = 0; i < 6; i++)
                CHECK(back.components[i] == m.components[i]);
            CHECK(back.variance[0] == 2.5 && back.variance[1] == 0.5);
        }
        gelos_pca_model_free(&back);
    }
    use_c();
    free(b);
    gelos_pca_model_free(&m);
}

/* ---- TextGrid, EAF, HTK labels --------------------------------------------- */

static gelos_status tg_w(FILE *f, const void *ctx, gelos_diag *d)
{
    return gelos_textgrid_write_file(f, ctx, d);
}

static void test_textgrid(void)
{
    gelos_textgrid tg, back;
    gelos_diag d;
    size_t n = 0, ti, tp;
    char *b;
    gelos_diag_init(&d);
    gelos_textgrid_init(&tg, 0, 2.5);
    CHECK(gelos_textgrid_add_tier(&tg, "laugh", 0, &ti) == GELOS_OK);
    CHECK(gelos_textgrid_add_interval(&tg, ti, 0, 0.5, "A") == GELOS_OK);
    CHECK(gelos_textgrid_add_interval(&tg, ti, 0.5, 1.0 / 3.0 + 1, "B") == GELOS_OK);
    CHECK(gelos_textgrid_add_interval(&tg, ti, 1.0 / 3.0 + 1, 2.5, "C") == GELOS_OK);
    CHECK(gelos_textgrid_add_tier(&tg, "blinks", 1, &tp) == GELOS_OK);
    CHECK(gelos_textgrid_add_point(&tg, tp, 0.125, "blink") == GELOS_OK);
    b = both_file("TextGrid", tg_w, &tg, &n);
    if (b) {
        CHECK_OK(gelos_textgrid_read_mem(b, n, "t.TextGrid", &back, &d), &d);
        CHECK(back.xmin == 0 && back.xmax == 2.5 && back.n_tiers == 2);
        if (back.n_tiers == 2 && back.tiers[0].n == 3 && back.tiers[1].n == 1) {
            for (size_t i = 0; i < 3; i++)
                CHECK(back.tiers[0].items[i].xmin == tg.tiers[0].items[i].xmin &&
                      back.tiers[0].items[i].xmax == tg.tiers[0].items[i].xmax);
            CHECK(back.tiers[1].items[0].xmin == 0.125);
        }
        gelos_textgrid_free(&back);
    }
    use_c();
    free(b);
    gelos_textgrid_free(&tg);
}

static gelos_status eaf_w(FILE *f, const void *ctx, gelos_diag *d)
{
    return gelos_eaf_write_file(f, ctx, d);
}

static void test_eaf(void)
{
    gelos_eaf e, back;
    gelos_diag d;
    size_t n = 0, t;
    char *b;
    gelos_diag_init(&d);
    gelos_eaf_init(&e);
    CHECK(gelos_eaf_add_media(&e, "/data/s1_u001.wav", NULL, "./s1_u001.wav") == GELOS_OK);
    CHECK(gelos_eaf_add_tier(&e, "laugh", &t) == GELOS_OK);
    CHECK(gelos_eaf_add_annotation(&e, t, 0.5, 2.5, "B") == GELOS_OK);
    CHECK(gelos_eaf_add_annotation(&e, t, 2.5, 3.125, "C") == GELOS_OK);
    b = both_file("EAF", eaf_w, &e, &n);
    if (b) {
        CHECK_OK(gelos_eaf_read_mem(b, n, "t.eaf", &back, &d), &d);
        CHECK(back.n_tiers == 1 && back.tiers[0].n == 2);
        if (back.n_tiers == 1 && back.tiers[0].n == 2)
            CHECK(back.tiers[0].a[0].start == 0.5 && back.tiers[0].a[0].end == 2.5 &&
                  back.tiers[0].a[1].end == 3.125);
        gelos_eaf_free(&back);
    }
    use_c();
    free(b);
    gelos_eaf_free(&e);
}

static gelos_status lab_w(FILE *f, const void *ctx, gelos_diag *d)
{
    return gelos_htk_lab_write_file(f, ctx, d);
}

static void test_htk_lab(void)
{
    gelos_htk_lab lab, back;
    gelos_diag d;
    size_t n = 0;
    char *b;
    const char scored[] = "0 5000000 A 0.5\n5000000 25000000 B -2.5e-3\n";
    gelos_diag_init(&d);
    gelos_htk_lab_init(&lab);
    CHECK(gelos_htk_lab_add(&lab, 0, 5000000, "A") == GELOS_OK);
    CHECK(gelos_htk_lab_add(&lab, 5000000, 25000000, "B") == GELOS_OK);
    b = both_file("HTK labels", lab_w, &lab, &n);
    if (b) {
        CHECK_OK(gelos_htk_lab_read_mem(b, n, "t.lab", &back, &d), &d);
        CHECK(back.n == 2 && back.segs[1].end == 25000000);
        gelos_htk_lab_free(&back);
    }
    /* scores are decimals */
    use_comma();
    CHECK_OK(gelos_htk_lab_read_mem(scored, sizeof scored - 1, "s.lab", &back, &d), &d);
    CHECK(back.n == 2 && back.segs[0].score == 0.5 && back.segs[1].score == -2.5e-3);
    gelos_htk_lab_free(&back);
    use_c();
    free(b);
    gelos_htk_lab_free(&lab);
}

/* ---- binary formats: HTK parameters, WAV ----------------------------------- */

static gelos_status htkp_w(FILE *f, const void *ctx, gelos_diag *d)
{
    return gelos_htkparam_write_file(f, ctx, d);
}

static gelos_status wav_w(FILE *f, const void *ctx, gelos_diag *d)
{
    static const int16_t s[6] = {0, 1000, -1000, 32767, -32768, 5};
    (void)ctx;
    return gelos_wav_write_file(f, s, 3, 2, 48000, d);
}

static void test_binary(void)
{
    gelos_htkparam p, back;
    gelos_wav w;
    gelos_diag d;
    size_t n = 0;
    char *b;
    gelos_diag_init(&d);
    CHECK(gelos_htkparam_alloc(&p, 4, 3, 100000, GELOS_HTK_USER) == GELOS_OK);
    for (size_t i = 0; i < 12; i++)
        p.data[i] = (float)i * 0.5f - 2.5f;
    b = both_file("HTK parameters", htkp_w, &p, &n);
    if (b) {
        CHECK_OK(gelos_htkparam_read_mem(b, n, "t.htk", &back, &d), &d);
        CHECK(back.n_frames == 4 && back.dim == 3 && memcmp(back.data, p.data, 12 * 4) == 0);
        gelos_htkparam_free(&back);
    }
    use_c();
    free(b);
    gelos_htkparam_free(&p);
    b = both_file("WAV", wav_w, NULL, &n);
    if (b) {
        CHECK_OK(gelos_wav_read_mem(b, n, "t.wav", &w, &d), &d);
        CHECK(w.n_frames == 3 && w.channels == 2 && w.rate == 48000 && w.samples[3] == 32767);
        gelos_wav_free(&w);
    }
    use_c();
    free(b);
}

/* ---- HTS questions and windows --------------------------------------------- */

static gelos_status qs_w(FILE *f, const void *ctx, gelos_diag *d)
{
    return gelos_hts_qset_write_file(f, ctx, d);
}

static const double win_coef[] = {-0.5, 0, 0.5};
static const double win2_coef[] = {1.0 / 3.0, -2.0 / 3.0, 1.0 / 3.0};

static gelos_status win_w(const char *path, const void *ctx, gelos_diag *d)
{
    return gelos_hts_win_write_path(path, ctx, 3, d);
}

static void test_hts(void)
{
    gelos_hts_qset qs, back;
    const char *pats[] = {"*-B+*", "*-C+*"};
    const double *wins[] = {win_coef, win2_coef};
    gelos_diag d;
    size_t n = 0;
    char *b;
    gelos_diag_init(&d);
    gelos_hts_qset_init(&qs);
    CHECK(gelos_hts_qset_add(&qs, "C-Laugh", pats, 2) == GELOS_OK);
    b = both_file("HTS questions", qs_w, &qs, &n);
    if (b) {
        CHECK_OK(gelos_hts_qset_read_mem(b, n, "q.hed", &back, &d), &d);
        CHECK(back.n == 1 && back.q[0].n == 2);
        gelos_hts_qset_free(&back);
    }
    use_c();
    free(b);
    gelos_hts_qset_free(&qs);
    for (size_t k = 0; k < 2; k++) {
        double coef[8];
        size_t nc = 0;
        b = both_path("HTS window", win_w, wins[k], "t.win", &n);
        if (b) {
            CHECK_OK(gelos_hts_win_read_mem(b, n, "t.win", coef, 8, &nc, &d), &d);
            CHECK(nc == 3 && coef[0] == wins[k][0] && coef[1] == wins[k][1] &&
                  coef[2] == wins[k][2]);
        }
        use_c();
        free(b);
    }
}

/* ---- takes: C3D and Motive CSV --------------------------------------------- */

static void make_take(gelos_take *t)
{
    CHECK(gelos_take_alloc(t, 6, 3, 1) == GELOS_OK);
    gelos_take_set_str(&t->name, "s1_u003");
    gelos_take_set_str(&t->session, "s1");
    t->rate = 100.0 / 3.0;
    t->start_time = 0.5;
    t->neutral_frame = 2;
    for (size_t k = 0; k < 3; k++) {
        char name[32];
        snprintf(name, sizeof name, "Face:M%02zu", k);
        gelos_take_set_marker_name(t, k, name);
    }
    for (size_t f = 0; f < 6; f++) {
        const double q[4] = {1, 0.0625 * (double)f, -0.125, 0.25};
        const double pos[3] = {0.5 * (double)f, 1500.25, -2.5};
        for (size_t k = 0; k < 3; k++) {
            const double p[3] = {10.5 + (double)f, -0.25 * (double)k, 1000.0 / 3.0};
            if (f != 3 || k != 1)
                gelos_take_set_sample(t, f, k, p, GELOS_SAMPLE_OBSERVED);
        }
        gelos_take_set_head(t, f, q, pos);
    }
    CHECK(gelos_take_set_meta(t, "clean.rotation_scale", "0.5") == GELOS_OK);
    CHECK(gelos_take_add_event(t, "blink", "Left", 0.0625, 0.025) == GELOS_OK);
}

static gelos_status c3d_w(FILE *f, const void *ctx, gelos_diag *d)
{
    return gelos_c3d_write_take_file(f, ctx, d);
}

static gelos_status motive_w(FILE *f, const void *ctx, gelos_diag *d)
{
    return gelos_motive_write_take_file(f, ctx, NULL, d);
}

static gelos_status motive_take(const char *b, size_t n, gelos_take *t, gelos_diag *d)
{
    gelos_motive *m = NULL;
    gelos_status st = gelos_motive_read_mem(b, n, "t.csv", &m, d);
    if (st == GELOS_OK)
        st = gelos_motive_to_take(m, NULL, t, d);
    gelos_motive_free(m);
    return st;
}

static void test_takes(void)
{
    gelos_take t, back, cback;
    gelos_c3d *c = NULL;
    gelos_diag d;
    size_t n = 0, nmiss = 0;
    char *b;
    gelos_diag_init(&d);
    make_take(&t);
    CHECK_OK(gelos_take_validate(&t, &d), &d);
    b = both_file("C3D", c3d_w, &t, &n);
    if (b) {
        CHECK_OK(gelos_c3d_read_mem(b, n, "t.c3d", &c, &d), &d);
        if (c) {
            CHECK_OK(gelos_c3d_to_take(c, &back, &d), &d);
            CHECK_MSG(back.rate == t.rate, "C3D rate %.17g", back.rate);
            CHECK_MSG(back.start_time == t.start_time, "C3D start %.17g", back.start_time);
            CHECK(back.neutral_frame == 2);
            CHECK(back.n_events == 1 && back.events[0].time == 0.0625 &&
                  back.events[0].duration == 0.025);
            CHECK(back.n_frames == 6 && back.n_markers == 3);
            gelos_take_free(&back);
            gelos_c3d_free(c);
        }
    }
    use_c();
    free(b);
    b = both_file("Motive CSV", motive_w, &t, &n);
    if (b) {
        /* values as read in the C locale and in the comma locale */
        use_c();
        CHECK_OK(motive_take(b, n, &cback, &d), &d);
        use_comma();
        CHECK_OK(motive_take(b, n, &back, &d), &d);
        CHECK(back.n_frames == 6 && cback.n_frames == 6 && back.n_markers == cback.n_markers);
        CHECK(back.rate == cback.rate && back.start_time == cback.start_time);
        if (back.n_frames == cback.n_frames && back.n_markers == cback.n_markers) {
            size_t nv = back.n_frames * back.n_markers * 3;
            for (size_t i = 0; i < nv; i++)
                if (!(back.xyz[i] == cback.xyz[i] || (isnan(back.xyz[i]) && isnan(cback.xyz[i]))))
                    nmiss++;
            CHECK_MSG(nmiss == 0, "Motive: %zu values differ", nmiss);
            CHECK(fabs(back.xyz[0] - 10.5) < 1e-9);
        }
        gelos_take_free(&back);
        gelos_take_free(&cback);
    }
    use_c();
    free(b);
    gelos_take_free(&t);
}

/* ---- manifest and blink model ---------------------------------------------- */

static gelos_status manifest_w(const char *dir, const void *ctx, gelos_diag *d)
{
    char path[1000];
    FILE *f;
    gelos_json j;
    snprintf(path, sizeof path, "%s/manifest.json", dir);
    f = fopen(path, "wb");
    if (!f)
        return gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "cannot write");
    gelos_json_init(&j, f, 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_num(&j, "rate", 100.0 / 3.0);
    gelos_json_numf(&j, "seconds", 15.06, 6);
    gelos_json_end_object(&j);
    if (gelos_json_finish(&j) != GELOS_OK || fclose(f) != 0)
        return gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "cannot write");
    return gelos_manifest_set_split(dir, ctx, d);
}

static gelos_status manifest_path(const char *path, const void *ctx, gelos_diag *d)
{
    char dir[800];
    const char *slash = strrchr(path, '/');
    snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
    return manifest_w(dir, ctx, d);
}

static gelos_status blink_w(const char *path, const void *ctx, gelos_diag *d)
{
    return gelos_blink_model_write_path(path, ctx, d);
}

static void test_models(void)
{
    char *test_names[] = {"s1_u002"}, *train_names[] = {"s1_u001", "s1_u003"};
    double shape[5] = {1, 0.5, 0, 1.0 / 3.0, 1}, delay[3] = {2.5, 0.75, 4.125},
           dur[3] = {0.25, 0.3, 0.1 + 0.2};
    gelos_blink_model m = {0}, back;
    gelos_split sp = {0}, got;
    gelos_jvalue root;
    gelos_diag d;
    char path[700];
    size_t n = 0;
    char *b;
    gelos_diag_init(&d);
    sp.seed = 12345;
    sp.stage = "segment";
    sp.drawn_from = "takes segmented as A-B-A";
    sp.test = test_names;
    sp.n_test = 1;
    sp.train = train_names;
    sp.n_train = 2;
    b = both_path("manifest", manifest_path, &sp, "manifest.json", &n);
    if (b) {
        CHECK_OK(gelos_manifest_get_split(tmp, &got, &d), &d);
        CHECK(got.seed == 12345 && got.n_train == 2);
        gelos_split_free(&got);
        snprintf(path, sizeof path, "%s/manifest.json", tmp);
        CHECK_OK(gelos_jvalue_read_path(path, &root, &d), &d);
        CHECK(gelos_jvalue_get(&root, "rate") &&
              gelos_jvalue_get(&root, "rate")->num == 100.0 / 3.0);
        CHECK(gelos_jvalue_get(&root, "seconds") &&
              gelos_jvalue_get(&root, "seconds")->num == 15.06);
        gelos_jvalue_free(&root);
    }
    use_c();
    free(b);

    m.rate = 100.0 / 3.0;
    m.shape_len = 5;
    m.shape = shape;
    m.n_delay = 3;
    m.delay = delay;
    m.delay_bw = 0.1;
    m.n_dur = 3;
    m.dur = dur;
    m.dur_bw = 1e-3 / 3.0;
    b = both_path("blink model", blink_w, &m, "blinks.json", &n);
    if (b) {
        CHECK_OK(gelos_blink_model_read_mem(b, n, "blinks.json", &back, &d), &d);
        CHECK(back.rate == m.rate && back.delay_bw == m.delay_bw && back.dur_bw == m.dur_bw);
        if (back.shape_len == 5 && back.n_delay == 3 && back.n_dur == 3) {
            CHECK(memcmp(back.shape, shape, sizeof shape) == 0);
            CHECK(memcmp(back.delay, delay, sizeof delay) == 0);
            CHECK(memcmp(back.dur, dur, sizeof dur) == 0);
        } else {
            CHECK(!"blink model: wrong sizes read back");
        }
        gelos_blink_model_free(&back);
    }
    use_c();
    free(b);
}

int main(void)
{
    snprintf(tmp, sizeof tmp, "%s/locale_XXXXXX", GELOS_TEST_TMP);
    mkdir(GELOS_TEST_TMP, 0777);
    if (!mkdtemp(tmp)) {
        fprintf(stderr, "test_locale: cannot make a folder under %s\n", GELOS_TEST_TMP);
        return 1;
    }
    if (!make_comma_locale())
        return TU_SKIP;
    test_core();
    test_json();
    test_pca();
    test_textgrid();
    test_eaf();
    test_htk_lab();
    test_binary();
    test_hts();
    test_takes();
    test_models();
    fprintf(stderr, "test_locale: %d formats written and read under C and %s\n", formats, COMMA);
    {
        char cmd[700];
        snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmp);
        if (system(cmd) != 0)
            fprintf(stderr, "test_locale: could not remove %s\n", tmp);
    }
    return tu_finish("test_locale");
}
