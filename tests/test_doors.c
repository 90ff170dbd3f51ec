/* The FILE* doors of the readers that had only path and memory ones (PCA
 * model, neutral face, blink model, HTS questions, lists and windows,
 * marker sets): the same bytes read through a stream, a file and memory
 * give the same result, and an error through the stream names the name it
 * was given. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <string.h>

#include "gelos_hmm.h"
#include "gelos_hts.h"
#include "gelos_markerset.h"
#include "gelos_neutral.h"
#include "gelos_pca.h"
#include "testutil.h"

/* A stream over text, positioned at its start (a temporary file, so it is
 * a real FILE* with a descriptor). */
static FILE *stream_of(const char *text, size_t n)
{
    FILE *f = tmpfile();
    if (!f)
        return NULL;
    if (fwrite(text, 1, n, f) != n) {
        fclose(f);
        return NULL;
    }
    rewind(f);
    return f;
}

/* text written to GELOS_TEST_TMP/name; the path into path[size] */
static int file_of(const char *text, const char *name, char *path, size_t size)
{
    FILE *f;
    snprintf(path, size, "%s/%s", GELOS_TEST_TMP, name);
    f = fopen(path, "wb");
    if (!f)
        return -1;
    fwrite(text, 1, strlen(text), f);
    return fclose(f);
}

/* The stream door refuses a bad document with the name it was handed:
 * `call` reads from the stream sf_ into diagnostic sd_. */
#define CHECK_STREAM_ERROR(call, bad)                                                              \
    do {                                                                                           \
        FILE *sf_ = stream_of(bad, strlen(bad));                                                   \
        gelos_diag sd_;                                                                            \
        gelos_diag_init(&sd_);                                                                     \
        CHECK(sf_ != NULL);                                                                        \
        if (sf_) {                                                                                 \
            CHECK((call) != GELOS_OK);                                                             \
            CHECK_MSG(strcmp(sd_.path, "stream.in") == 0, "error names '%s'", sd_.path);           \
            fclose(sf_);                                                                           \
        }                                                                                          \
    } while (0)

static void test_pca_model(void)
{
    gelos_pca_model m, a, b, c;
    gelos_diag d;
    char *text = NULL, path[512];
    size_t n = 0, j;
    FILE *mf = open_memstream(&text, &n), *f;
    gelos_diag_init(&d);
    CHECK_OK(gelos_pca_model_alloc(&m, "face", 2, 2), &d);
    m.n_frames = 10;
    m.scale[0] = m.scale[1] = 1;
    m.mean[0] = 0.25;
    m.mean[1] = -3;
    m.variance[0] = 2;
    m.variance[1] = 0.5;
    m.total_variance = 2.5;
    m.components[0] = m.components[3] = 1;
    CHECK_OK(gelos_pca_model_write_file(mf, &m, &d), &d);
    fclose(mf);
    CHECK_OK(gelos_pca_model_read_mem(text, n, "m.txt", &a, &d), &d);
    f = stream_of(text, n);
    CHECK_OK(gelos_pca_model_read_file(f, "m.txt", &b, &d), &d);
    fclose(f);
    CHECK(file_of(text, "doors_pca.txt", path, sizeof path) == 0);
    CHECK_OK(gelos_pca_model_read_path(path, &c, &d), &d);
    CHECK(a.dim == 2 && b.dim == 2 && c.dim == 2 && b.n_comp == a.n_comp && c.n_frames == 10);
    for (j = 0; j < 2; j++)
        CHECK(b.mean[j] == a.mean[j] && c.mean[j] == a.mean[j] && b.variance[j] == a.variance[j] &&
              strcmp(b.names[j], a.names[j]) == 0);
    gelos_pca_model_free(&a);
    gelos_pca_model_free(&b);
    gelos_pca_model_free(&c);
    gelos_pca_model_free(&m);
    free(text);
    CHECK_STREAM_ERROR(gelos_pca_model_read_file(sf_, "stream.in", &a, &sd_),
                       "gelos-pca 1\nnonsense\n");
    CHECK(a.mean == NULL);
}

static void test_neutral(void)
{
    const char *doc = "{\"head_rotation_scale\": 2, \"sessions\": [{\"id\": \"s1\", "
                      "\"head_rotation_scale\": 2, \"head_position_mm\": [1, 2, 3], "
                      "\"face\": [{\"name\": \"A\", \"position_mm\": [1, 2, 3.5]}]}]}";
    gelos_neutral_file a, b, c;
    gelos_diag d;
    char path[512];
    FILE *f = stream_of(doc, strlen(doc));
    gelos_diag_init(&d);
    CHECK_OK(gelos_neutral_file_read_mem(doc, strlen(doc), "n.json", &a, &d), &d);
    CHECK_OK(gelos_neutral_file_read_file(f, "n.json", &b, &d), &d);
    fclose(f);
    CHECK(file_of(doc, "doors_neutral.json", path, sizeof path) == 0);
    CHECK_OK(gelos_neutral_file_read_path(path, &c, &d), &d);
    CHECK(a.n_sessions == 1 && b.n_sessions == 1 && c.n_sessions == 1);
    if (b.n_sessions == 1 && c.n_sessions == 1)
        CHECK(b.sessions[0].face[2] == 3.5 && c.sessions[0].head_pos[2] == 3 &&
              strcmp(b.sessions[0].id, "s1") == 0);
    gelos_neutral_file_free(&a);
    gelos_neutral_file_free(&b);
    gelos_neutral_file_free(&c);
    CHECK_STREAM_ERROR(gelos_neutral_file_read_file(sf_, "stream.in", &a, &sd_),
                       "{\"head_rotation_scale\": 2}");
    CHECK(a.sessions == NULL);
}

static void test_blink_model(void)
{
    const char *doc = "{\"stage\": \"blinks\", \"rate\": 100, \"shape\": [1, 0.5, 0], "
                      "\"delays_s\": [1, 2.5], \"delay_bandwidth_s\": 0.5, "
                      "\"durations_s\": [0.2], \"duration_bandwidth_s\": 0.1}";
    gelos_blink_model a, b, c;
    gelos_diag d;
    char path[512];
    FILE *f = stream_of(doc, strlen(doc));
    gelos_diag_init(&d);
    CHECK_OK(gelos_blink_model_read_mem(doc, strlen(doc), "b.json", &a, &d), &d);
    CHECK_OK(gelos_blink_model_read_file(f, "b.json", &b, &d), &d);
    fclose(f);
    CHECK(file_of(doc, "doors_blink.json", path, sizeof path) == 0);
    CHECK_OK(gelos_blink_model_read_path(path, &c, &d), &d);
    CHECK(a.shape_len == 3 && b.shape_len == 3 && c.shape_len == 3 && b.n_delay == 2);
    if (b.n_delay == 2 && c.n_delay == 2)
        CHECK(b.delay[1] == 2.5 && c.delay[1] == 2.5 && b.shape[1] == 0.5 && c.dur_bw == 0.1);
    gelos_blink_model_free(&a);
    gelos_blink_model_free(&b);
    gelos_blink_model_free(&c);
    CHECK_STREAM_ERROR(gelos_blink_model_read_file(sf_, "stream.in", &a, &sd_), "[1]");
    CHECK(a.shape == NULL);
}

static void test_hts(void)
{
    const char *q = "QS \"L-A\" { \"A-*\" }\nQS C-B {*-B+*,\"*-B\"}\n";
    const char *list = "a\n\n  b  \nc\n";
    const char *win = "3 -0.5 0 0.5\n";
    gelos_hts_qset qa, qb;
    gelos_diag d;
    char **na = NULL, **nb = NULL;
    size_t n1 = 0, n2 = 0, i, wn = 0;
    double coef[8];
    FILE *f;
    gelos_diag_init(&d);
    CHECK_OK(gelos_hts_qset_read_mem(q, strlen(q), "q.hed", &qa, &d), &d);
    f = stream_of(q, strlen(q));
    CHECK_OK(gelos_hts_qset_read_file(f, "q.hed", &qb, &d), &d);
    fclose(f);
    CHECK(qa.n == 2 && qb.n == 2);
    if (qb.n == 2)
        CHECK(strcmp(qb.q[1].name, "C-B") == 0 && qb.q[1].n == 2 &&
              strcmp(qb.q[1].patterns[1], "*-B") == 0);
    gelos_hts_qset_free(&qa);
    gelos_hts_qset_free(&qb);
    CHECK_STREAM_ERROR(gelos_hts_qset_read_file(sf_, "stream.in", &qa, &sd_), "QS \"x\" { \"a\"");

    CHECK_OK(gelos_hts_list_read_mem(list, strlen(list), "l", &na, &n1, &d), &d);
    f = stream_of(list, strlen(list));
    CHECK_OK(gelos_hts_list_read_file(f, "l", &nb, &n2, &d), &d);
    fclose(f);
    CHECK(n1 == 3 && n2 == 3);
    for (i = 0; i < n1 && i < n2; i++)
        CHECK(strcmp(na[i], nb[i]) == 0);
    for (i = 0; i < n1; i++)
        gelos_free(na[i]);
    for (i = 0; i < n2; i++)
        gelos_free(nb[i]);
    gelos_free(na);
    gelos_free(nb);

    f = stream_of(win, strlen(win));
    CHECK_OK(gelos_hts_win_read_file(f, "w.win", coef, 8, &wn, &d), &d);
    fclose(f);
    CHECK(wn == 3 && coef[0] == -0.5 && coef[2] == 0.5);
    CHECK_STREAM_ERROR(gelos_hts_win_read_file(sf_, "stream.in", coef, 8, &wn, &sd_), "2 1 1\n");
}

static void test_markerset(void)
{
    const char *text = "markerset m\nface A a1\nface B\nhead H @ 1 -2 3.5\n";
    gelos_markerset a, b, c;
    gelos_diag d;
    char path[512];
    FILE *f = stream_of(text, strlen(text));
    gelos_diag_init(&d);
    CHECK_OK(gelos_markerset_read_mem(text, strlen(text), "m.set", &a, &d), &d);
    CHECK_OK(gelos_markerset_read_file(f, "m.set", &b, &d), &d);
    fclose(f);
    CHECK(file_of(text, "doors.set", path, sizeof path) == 0);
    CHECK_OK(gelos_markerset_read_path(path, &c, &d), &d);
    CHECK(a.n_face == 2 && b.n_face == 2 && c.n_face == 2 && b.n_head == 1);
    if (b.n_head == 1 && c.n_head == 1)
        CHECK(b.head[0].ref[2] == 3.5 && c.head[0].ref[1] == -2 && strcmp(b.name, "m") == 0);
    gelos_markerset_free(&a);
    gelos_markerset_free(&b);
    gelos_markerset_free(&c);
    CHECK_STREAM_ERROR(gelos_markerset_read_file(sf_, "stream.in", &a, &sd_), "face A\n");
    CHECK(a.face == NULL);
}

int main(void)
{
    test_pca_model();
    test_neutral();
    test_blink_model();
    test_hts();
    test_markerset();
    return tu_finish("test_doors");
}
