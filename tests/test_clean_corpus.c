/* clean/: the corpus stage end to end on a small synthetic corpus (synth ->
 * ingest -> clean), determinism across thread counts, and gap filling of
 * the real NaturalPoint facial capture (skipped when ../shared/data is
 * absent). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_c3d.h"
#include "gelos_clean.h"
#include "gelos_ingest.h"
#include "gelos_synth.h"
#include "testutil.h"

static unsigned char *slurp(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    unsigned char *b = NULL;
    long len;
    *n = 0;
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    len = ftell(f);
    fseek(f, 0, SEEK_SET);
    b = malloc((size_t)len + 1);
    if (b && fread(b, 1, (size_t)len, f) == (size_t)len)
        *n = (size_t)len;
    fclose(f);
    return b;
}

static void test_corpus(void)
{
    const char *root = GELOS_TEST_TMP "/clean_corpus";
    char raw[1024], corpus[1024], path[1200], copy[1200];
    const char *in[1];
    gelos_synth_opts so;
    gelos_ingest_list l;
    gelos_markerset ms;
    gelos_clean_opts o;
    gelos_clean_summary s1, s2;
    gelos_diag d;
    gelos_take t;
    snprintf(raw, sizeof raw, "%s/raw", root);
    snprintf(corpus, sizeof corpus, "%s/corpus", root);
    gelos_diag_init(&d);
    gelos_synth_opts_default(&so);
    so.n_utterances = 4;
    so.seed = 3;
    so.write_csv = 0;
    so.write_wav = 0;
    CHECK_OK(gelos_synth_corpus(raw, &so, NULL, NULL, &d), &d);
    in[0] = raw;
    memset(&ms, 0, sizeof ms);
    CHECK_OK(gelos_markerset_load("avlasyn33", &ms, &d), &d);
    CHECK_OK(gelos_ingest_scan(in, 1, &l, &d), &d);
    CHECK_OK(gelos_ingest_run(&l, corpus, &ms, NULL, NULL, NULL, &d), &d);
    gelos_ingest_list_free(&l);
    gelos_markerset_free(&ms);

    gelos_clean_opts_default(&o);
    o.threads = 2;
    CHECK_OK(gelos_clean_corpus(corpus, &o, NULL, NULL, &s1, &d), &d);
    CHECK(s1.n_takes == 4);
    CHECK(s1.n_filled > 0);
    CHECK(s1.rot_scale > 0);
    snprintf(path, sizeof path, "%s/clean/neutral.json", corpus);
    {
        size_t n;
        unsigned char *b = slurp(path, &n);
        CHECK(b && n > 100 && strstr((char *)b, "head_rotation_scale"));
        free(b);
    }
    snprintf(path, sizeof path, "%s/clean/report.txt", corpus);
    {
        size_t n;
        unsigned char *b = slurp(path, &n);
        CHECK(b && strstr((char *)b, "gap lengths"));
        free(b);
    }
    /* every cleaned take is valid, deltas near zero at rest, flags kept */
    snprintf(path, sizeof path, "%s/clean/s1_u001.c3d", corpus);
    memset(&t, 0, sizeof t);
    CHECK_OK(gelos_c3d_load_take(path, &t, &d), &d);
    CHECK_OK(gelos_take_validate(&t, &d), &d);
    CHECK(gelos_take_get_meta(&t, "clean.face") != NULL);
    {
        size_t k, filled = 0;
        for (k = 0; k < t.n_frames * t.n_markers; k++)
            filled += (t.flags[k] & GELOS_SAMPLE_FILLED) != 0;
        CHECK(filled > 0 || s1.n_filled == 0);
    }
    gelos_take_free(&t);

    /* one thread gives the same bytes */
    snprintf(copy, sizeof copy, "%s/first.c3d", root);
    {
        size_t n1, n2;
        unsigned char *a = slurp(path, &n1), *b;
        o.threads = 1;
        CHECK_OK(gelos_clean_corpus(corpus, &o, NULL, NULL, &s2, &d), &d);
        b = slurp(path, &n2);
        CHECK(a && b && n1 == n2 && memcmp(a, b, n1) == 0);
        CHECK(s1.n_filled == s2.n_filled && s1.n_spikes == s2.n_spikes && s1.n_swaps == s2.n_swaps);
        free(a);
        free(b);
    }
    /* a given neutral */
    o.neutral = "s1=s1_u001:5,s2=nope:1";
    CHECK(gelos_clean_corpus(corpus, &o, NULL, NULL, NULL, &d) != GELOS_OK);
    CHECK(strstr(d.message, "nope") != NULL);
}

static void test_real(void)
{
    char buf[1024];
    const char *p = tu_shared_data("c3d/s29_Facial-Sing.c3d", buf, sizeof buf);
    gelos_take raw, can;
    gelos_markerset ms;
    gelos_diag d;
    gelos_fill_stats fs;
    size_t f, m, before;
    if (!p)
        return;
    gelos_diag_init(&d);
    memset(&raw, 0, sizeof raw);
    memset(&can, 0, sizeof can);
    memset(&ms, 0, sizeof ms);
    CHECK_OK(gelos_c3d_load_take(p, &raw, &d), &d);
    CHECK_OK(gelos_markerset_load("arena-facial", &ms, &d), &d);
    CHECK_OK(gelos_ingest_canonical(&ms, &raw, &can, NULL, &d), &d);
    before = gelos_take_count_missing(&can);
    CHECK(before > 0); /* SOURCES.md lists dropouts of six face markers */
    CHECK_OK(gelos_fill_take(&can, NULL, GELOS_FILL_AUTO, NULL, &fs, &d), &d);
    CHECK(fs.n_missing == before);
    CHECK(fs.n_filled + fs.n_left == before);
    CHECK(fs.n_filled > 0);
    for (f = 0; f < can.n_frames; f++)
        for (m = 0; m < can.n_markers; m++) {
            size_t ix = f * can.n_markers + m;
            if (can.flags[ix] & GELOS_SAMPLE_FILLED) {
                CHECK(can.mask[ix]);
                CHECK(isfinite(gelos_take_xyz(&can, f, m)[0]));
            }
        }
    CHECK_OK(gelos_take_validate(&can, &d), &d);
    /* the whole file in its own lab frame: the nearly empty Unlabeled1 is
     * not modelled and stays mostly missing */
    before = gelos_take_count_missing(&raw);
    CHECK_OK(gelos_fill_take(&raw, NULL, GELOS_FILL_AUTO, NULL, &fs, &d), &d);
    CHECK(fs.n_filled > 0 && fs.n_left >= 2900);
    gelos_take_free(&raw);
    gelos_take_free(&can);
    gelos_markerset_free(&ms);
}

int main(void)
{
    test_corpus();
    test_real();
    return tu_finish("test_clean_corpus");
}
