/* clean/: the corpus stage end to end on a small synthetic corpus (synth ->
 * ingest -> clean), determinism across thread counts, and gap filling of
 * the real NaturalPoint facial capture (skipped when ../shared/data is
 * absent). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixture_corpus.h"
#include "gelos_c3d.h"
#include "gelos_clean.h"
#include "gelos_headpose.h"
#include "gelos_ingest.h"
#include "gelos_synth.h"
#include "testutil.h"

static void test_corpus(void)
{
    fixture_corpus fc;
    const char *corpus = fc.corpus;
    char path[1200];
    gelos_clean_opts o;
    gelos_clean_summary s1, s2;
    gelos_diag d;
    gelos_take t;
    gelos_diag_init(&d);
    CHECK_OK(fixture_corpus_make("clean_corpus", 4, 3, &fc, &d), &d);

    gelos_clean_opts_default(&o);
    o.threads = 2;
    CHECK_OK(gelos_clean_corpus(corpus, &o, NULL, NULL, &s1, &d), &d);
    CHECK(s1.n_takes == 4);
    CHECK(s1.n_filled > 0);
    CHECK(s1.rot_scale > 0);
    snprintf(path, sizeof path, "%s/clean/neutral.json", corpus);
    {
        size_t n;
        unsigned char *b = tu_slurp(path, &n);
        CHECK(b && n > 100 && strstr((char *)b, "head_rotation_scale"));
        free(b);
    }
    snprintf(path, sizeof path, "%s/clean/report.txt", corpus);
    {
        size_t n;
        unsigned char *b = tu_slurp(path, &n);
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
    {
        size_t n1, n2;
        unsigned char *a = tu_slurp(path, &n1), *b;
        o.threads = 1;
        CHECK_OK(gelos_clean_corpus(corpus, &o, NULL, NULL, &s2, &d), &d);
        b = tu_slurp(path, &n2);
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

/* A headband marker wobbling on its own by up to `amp` mm: three sinusoids
 * of 0.3-3 Hz per coordinate. */
static void wobble_marker(gelos_take *t, size_t m, double amp, uint64_t *seed)
{
    double fr[3][3], ph[3][3], c[3][3];
    size_t f;
    int a, i;
    for (a = 0; a < 3; a++) {
        double sum = 0;
        for (i = 0; i < 3; i++) {
            double u[3];
            int k;
            for (k = 0; k < 3; k++)
                u[k] = tu_xorshift64_unit(seed);
            fr[a][i] = 0.3 + 2.7 * u[0];
            ph[a][i] = 6.283185307179586 * u[1];
            c[a][i] = 0.2 + u[2];
            sum += c[a][i];
        }
        for (i = 0; i < 3; i++)
            c[a][i] *= amp / sum;
    }
    for (f = 0; f < t->n_frames; f++) {
        double *p = t->xyz + (f * t->n_markers + m) * 3;
        for (a = 0; a < 3; a++)
            for (i = 0; i < 3; i++)
                p[a] +=
                    c[a][i] * sin(6.283185307179586 * fr[a][i] * (double)f / t->rate + ph[a][i]);
    }
}

/* Gap-free data whose head comes from a headband that is not quite rigid:
 * the synthetic corpus's clean truth (no dropouts, spikes, swaps or noise)
 * without its rigid body, each headband marker wobbling on its own by up
 * to 2 mm. Ingest then clean must find no spike or swap that the same takes
 * with a rigid headband do not give (the truth has none; the one clean
 * finds either way is the fast closing of a 0.1 s blink). When ingest left
 * out whichever head marker the others predicted 3 mm off, frame by frame,
 * the face in the head frame jumped and clean "repaired" the jumps as
 * spikes. */
static void test_wobbling_headband(void)
{
    const char *root = GELOS_TEST_TMP "/clean_headband";
    const char *const *hb = gelos_synth_headband_marker_names();
    char path[1200];
    gelos_synth_opts so;
    gelos_markerset ms;
    gelos_clean_opts o;
    gelos_diag d;
    uint64_t seed = 0x2545F4914F6CDD1Dull;
    int u, w;
    size_t n_spikes[2] = {0, 0}, n_swaps[2] = {0, 0}, n_new = 0, n_left_out = 0, n_frames = 0;
    gelos_diag_init(&d);
    gelos_synth_opts_default(&so);
    so.n_utterances = 4;
    so.seed = 11;
    so.write_csv = 0;
    so.write_c3d = 0;
    so.write_wav = 0;
    CHECK_OK(gelos_synth_corpus(root, &so, NULL, NULL, &d), &d);
    memset(&ms, 0, sizeof ms);
    CHECK_OK(gelos_markerset_load("avlasyn33", &ms, &d), &d);
    gelos_clean_opts_default(&o);
    for (u = 1; u <= 4; u++) {
        gelos_artefact_list rigid;
        memset(&rigid, 0, sizeof rigid);
        for (w = 0; w < 2; w++) {
            gelos_take raw, can;
            gelos_headpose_stats hs;
            gelos_clean_take_report rep;
            size_t j, k;
            memset(&raw, 0, sizeof raw);
            memset(&can, 0, sizeof can);
            snprintf(path, sizeof path, "%s/truth/s%d_u%03d.clean.c3d", root, u <= 2 ? 1 : 2, u);
            CHECK_OK(gelos_c3d_load_take(path, &raw, &d), &d);
            CHECK(gelos_take_count_missing(&raw) == 0);
            for (j = 0; j < GELOS_SYNTH_N_HEADBAND; j++) {
                long m = gelos_take_find_marker(&raw, hb[j]);
                CHECK(m >= 0);
                if (m >= 0 && w == 1)
                    wobble_marker(&raw, (size_t)m, 2.0, &seed);
            }
            raw.has_head = 0; /* a capture without a rigid body: the head from its markers */
            CHECK_OK(gelos_ingest_canonical(&ms, &raw, &can, &hs, &d), &d);
            CHECK(hs.n_lost == 0);
            if (w == 1) {
                n_left_out += hs.n_dropped_marker;
                n_frames += raw.n_frames;
            }
            gelos_headpose_stats_free(&hs);
            CHECK_OK(gelos_clean_take(&can, &o, NULL, &rep, &d), &d);
            n_spikes[w] += rep.spikes.n;
            n_swaps[w] += rep.swaps.n;
            for (j = 0; j < rep.spikes.n; j++) {
                const gelos_artefact_hit *h = &rep.spikes.v[j];
                int known = 0;
                for (k = 0; w == 1 && k < rigid.n; k++)
                    known |= rigid.v[k].marker == h->marker && rigid.v[k].first == h->first;
                if (w == 1 && !known) {
                    n_new++;
                    fprintf(stderr, "s%d_u%03d: spike in %s at frame %zu (%zu frames, %.1f mm)\n",
                            u <= 2 ? 1 : 2, u, can.marker_names[h->marker], h->first, h->len,
                            h->magnitude);
                }
            }
            if (w == 0) {
                rigid = rep.spikes;
                memset(&rep.spikes, 0, sizeof rep.spikes);
            }
            gelos_clean_take_report_free(&rep);
            gelos_take_free(&can);
            gelos_take_free(&raw);
        }
        gelos_artefact_list_free(&rigid);
    }
    printf("gap-free takes (%zu frames), head from the headband markers: rigid, clean finds %zu "
           "spikes and %zu swaps; wobbling by 2 mm, %zu spikes (%zu not found with the rigid band) "
           "and %zu swaps, head markers left out in %zu frames\n",
           n_frames, n_spikes[0], n_swaps[0], n_spikes[1], n_new, n_swaps[1], n_left_out);
    CHECK(n_new == 0 && n_swaps[1] == n_swaps[0] && n_left_out == 0);
    gelos_markerset_free(&ms);
}

int main(void)
{
    test_corpus();
    test_wobbling_headband();
    test_real();
    return tu_finish("test_clean_corpus");
}
