/* The synthetic corpus: the small preset generates; the same seed gives the
 * same bytes; truth labels cover each take; plan proportions for 250
 * utterances; blinks in range; the CSV's missing cells are exactly the
 * recorded dropouts; the clean C3D reads back; the neutral frame carries no
 * deformation; the audio is loud where the jaw pulses. The PCA and the
 * paper's distributions over the full corpus are checked by synth_check.py. */
#include <math.h>

#include "gelos_c3d.h"
#include "gelos_htk.h"
#include "gelos_motive.h"
#include "gelos_synth.h"
#include "gelos_wav.h"
#include "synth_internal.h"
#include "testutil.h"

static int same_file(const char *a, const char *b)
{
    size_t na = 0, nb = 0;
    char *x = tu_slurp(a, &na), *y = tu_slurp(b, &nb);
    int same = x && y && na == nb && memcmp(x, y, na) == 0;
    free(x);
    free(y);
    return same;
}

static size_t n_progress;
static int progress_cb(void *ud, const char *what, size_t done, size_t total)
{
    (void)what;
    CHECK(done == n_progress + 1 && total == 12);
    n_progress = done;
    return ud != NULL && done == 3; /* cancel after three when asked */
}

static const char *const per_utt[][2] = {{"", ".csv"},
                                         {"", ".wav"},
                                         {"c3d/", ".c3d"},
                                         {"truth/", ".face.lab"},
                                         {"truth/", ".head.lab"},
                                         {"truth/", ".clean.c3d"}};
static const char *const corpus_files[] = {"truth/manifest.json", "truth/artefacts.json",
                                           "truth/blinks.csv", "truth/face.mlf", "truth/head.mlf"};

static void test_determinism(const synth_plan *p, const char *a, const char *b)
{
    char pa[1024], pb[1024];
    size_t i, k, compared = 0, differ = 0;
    for (i = 0; i < p->n_utt; i++)
        for (k = 0; k < sizeof per_utt / sizeof per_utt[0]; k++) {
            snprintf(pa, sizeof pa, "%s/%s%s%s", a, per_utt[k][0], p->utt[i].name, per_utt[k][1]);
            snprintf(pb, sizeof pb, "%s/%s%s%s", b, per_utt[k][0], p->utt[i].name, per_utt[k][1]);
            compared++;
            if (!same_file(pa, pb)) {
                differ++;
                fprintf(stderr, "differs: %s\n", pa);
            }
        }
    for (k = 0; k < sizeof corpus_files / sizeof corpus_files[0]; k++) {
        snprintf(pa, sizeof pa, "%s/%s", a, corpus_files[k]);
        snprintf(pb, sizeof pb, "%s/%s", b, corpus_files[k]);
        compared++;
        if (!same_file(pa, pb)) {
            differ++;
            fprintf(stderr, "differs: %s\n", pa);
        }
    }
    CHECK(compared == 12 * 6 + 5);
    CHECK_MSG(differ == 0, "%zu of %zu files differ between two runs with the same seed", differ,
              compared);
}

static void test_labels(const synth_plan *p, const char *dir)
{
    size_t i, k;
    char path[1024];
    for (i = 0; i < p->n_utt; i++) {
        const synth_utt *u = &p->utt[i];
        static const char *const kinds[2] = {"face", "head"};
        for (k = 0; k < 2; k++) {
            gelos_htk_lab lab;
            gelos_diag d;
            size_t j, osc = 0;
            gelos_diag_init(&d);
            snprintf(path, sizeof path, "%s/truth/%s.%s.lab", dir, u->name, kinds[k]);
            CHECK_OK(gelos_htk_lab_read_path(path, &lab, &d), &d);
            if (lab.n == 0)
                continue;
            CHECK(lab.segs[0].start == 0);
            CHECK(lab.segs[lab.n - 1].end == (long long)u->n_frames * 100000);
            for (j = 0; j + 1 < lab.n; j++)
                CHECK(lab.segs[j].end == lab.segs[j + 1].start &&
                      lab.segs[j].start < lab.segs[j].end);
            if (k == 0) {
                CHECK(lab.n == u->n_seg);
            } else {
                for (j = 0; j < lab.n; j++)
                    osc += strcmp(lab.segs[j].label, "osc") == 0;
                {
                    size_t want = 0, q;
                    for (q = 0; q < u->n_laugh; q++)
                        want += u->laugh[q].n_osc;
                    CHECK(osc == want);
                }
            }
            gelos_htk_lab_free(&lab);
        }
    }
}

static void test_plan_250(void)
{
    gelos_synth_opts o;
    synth_plan p;
    gelos_diag d;
    size_t i, seq[5] = {0}, osc[5] = {0}, laughs = 0;
    gelos_synth_opts_default(&o);
    o.preset = GELOS_SYNTH_FULL;
    o.seed = 99;
    gelos_diag_init(&d);
    CHECK_OK(synth_plan_make(&p, &o, &d), &d);
    for (i = 0; i < p.n_utt; i++) {
        const char *s = p.utt[i].seq;
        size_t q;
        seq[strcmp(s, "A") == 0       ? 0
            : strcmp(s, "A-B-A") == 0 ? 1
            : strcmp(s, "C") == 0     ? 2
            : strcmp(s, "C-B-C") == 0 ? 3
                                      : 4]++;
        for (q = 0; q < p.utt[i].n_laugh; q++) {
            unsigned n = p.utt[i].laugh[q].n_osc;
            osc[n >= 5 ? 4 : n - 1]++;
            laughs++;
        }
    }
    CHECK(p.n_utt == 250 && p.n_sessions == 5);
    CHECK(seq[0] == 36 && seq[1] == 124 && seq[2] == 21 && seq[3] == 23 && seq[4] == 46);
    CHECK(laughs == 263);
    CHECK(osc[0] == 13 && osc[1] == 24 && osc[2] == 23 && osc[3] == 39 && osc[4] == 164);
    CHECK_MSG(fabs((double)p.total_frames / 6000.0 - 48.0) <= 3.0, "%zu frames", p.total_frames);
    for (i = 0; i < p.n_sessions; i++) {
        const synth_utt *h = &p.utt[p.sess[i].host];
        CHECK(h->session == i + 1 && h->neutral_frame == p.sess[i].neutral_frame);
    }
    synth_plan_free(&p);
}

/* Per utterance: blinks, neutral frame, NaN cells of the CSV against the
 * artefact list, the clean C3D, audio alignment. */
static void test_utterances(const synth_plan *p, const char *dir)
{
    size_t i, k, f, m, total_blinks = 0;
    for (i = 0; i < p->n_utt; i++) {
        const synth_utt *u = &p->utt[i];
        synth_utt_data x;
        gelos_diag d;
        gelos_take csv, c3d;
        char path[1024];
        uint8_t *miss;
        gelos_diag_init(&d);
        CHECK_OK(synth_utt_generate(p, i, &x, &d), &d);
        if (!x.clean.xyz)
            continue;
        /* blinks: 100-400 ms, separate, inside the take */
        for (k = 0; k < x.lat.n_blink; k++) {
            const synth_blink *b = &x.lat.blink[k];
            CHECK(b->len >= 10 && b->len <= 40 && b->onset + b->len <= u->n_frames);
            if (k)
                CHECK(b->onset > x.lat.blink[k - 1].onset + x.lat.blink[k - 1].len);
        }
        total_blinks += x.lat.n_blink;
        /* the neutral frame is the neutral face plus the session's offsets */
        if (u->neutral_frame >= 0) {
            const synth_session *s = &p->sess[u->session - 1];
            double face[GELOS_SYNTH_N_FACE][3], err = 0;
            synth_face_pose(&p->model, &x.lat.lat[(size_t)u->neutral_frame * LAT_COUNT], NULL,
                            &x.lat.jitter[(size_t)u->neutral_frame * GELOS_SYNTH_N_FACE * 3], face);
            for (m = 0; m < GELOS_SYNTH_N_FACE; m++)
                for (k = 0; k < 3; k++)
                    err = fmax(err, fabs(face[m][k] - gelos_synth_face_neutral()[m * 3 + k]));
            CHECK_MSG(err < 1e-9, "neutral frame deformed by %g mm", err);
            (void)s;
        }
        /* missing cells = union of dropouts and face losses */
        miss = calloc(u->n_frames * SYN_N_MARKERS, 1);
        for (k = 0; miss && k < x.art.n; k++) {
            const synth_artefact *a = &x.art.a[k];
            if (a->kind == ART_DROPOUT)
                for (f = a->first; f < a->first + a->len; f++)
                    miss[f * SYN_N_MARKERS + (size_t)a->m1] = 1;
            if (a->kind == ART_FACE_LOST)
                for (f = a->first; f < a->first + a->len; f++)
                    for (m = 0; m < GELOS_SYNTH_N_FACE; m++)
                        miss[f * SYN_N_MARKERS + m] = 1;
        }
        snprintf(path, sizeof path, "%s/%s.csv", dir, u->name);
        memset(&csv, 0, sizeof csv);
        CHECK_OK(gelos_motive_load_take(path, &csv, &d), &d);
        if (miss && csv.xyz) {
            size_t bad = 0, maxerr_cells = 0;
            CHECK(csv.n_frames == u->n_frames && csv.has_head);
            for (m = 0; m < SYN_N_MARKERS && csv.n_frames == u->n_frames; m++) {
                long c = gelos_take_find_marker(&csv, x.observed.marker_names[m]);
                CHECK(c >= 0);
                if (c < 0)
                    continue;
                for (f = 0; f < u->n_frames; f++) {
                    int present = csv.mask[f * csv.n_markers + (size_t)c] != 0;
                    if (present == miss[f * SYN_N_MARKERS + m])
                        bad++;
                    if (present && !miss[f * SYN_N_MARKERS + m]) {
                        const double *a = gelos_take_xyz(&csv, f, (size_t)c);
                        const double *b = gelos_take_xyz(&x.observed, f, m);
                        if (fabs(a[0] - b[0]) > 1e-3 || fabs(a[1] - b[1]) > 1e-3 ||
                            fabs(a[2] - b[2]) > 1e-3)
                            maxerr_cells++;
                    }
                }
            }
            CHECK_MSG(bad == 0, "%s: %zu cells disagree with the artefact list", u->name, bad);
            CHECK_MSG(maxerr_cells == 0, "%s: %zu cells differ from the observed take", u->name,
                      maxerr_cells);
        }
        free(miss);
        gelos_take_free(&csv);
        /* the clean truth C3D reads back */
        snprintf(path, sizeof path, "%s/truth/%s.clean.c3d", dir, u->name);
        memset(&c3d, 0, sizeof c3d);
        CHECK_OK(gelos_c3d_load_take(path, &c3d, &d), &d);
        if (c3d.xyz) {
            double err = 0;
            CHECK(c3d.n_frames == u->n_frames && c3d.n_markers == SYN_N_MARKERS);
            CHECK(gelos_take_count_missing(&c3d) == 0);
            for (f = 0; f < c3d.n_frames && c3d.n_markers == SYN_N_MARKERS; f++)
                for (m = 0; m < SYN_N_MARKERS; m++)
                    for (k = 0; k < 3; k++)
                        err = fmax(err, fabs(gelos_take_xyz(&c3d, f, m)[k] -
                                             gelos_take_xyz(&x.clean, f, m)[k]));
            CHECK_MSG(err < 1e-3, "%s: clean C3D off by %g mm", u->name, err);
        }
        gelos_take_free(&c3d);
        /* audio: loud on the pulses, quiet in the neutral stretches */
        {
            gelos_wav w;
            snprintf(path, sizeof path, "%s/%s.wav", dir, u->name);
            CHECK_OK(gelos_wav_read_path(path, &w, &d), &d);
            CHECK(w.rate == 16000 && w.channels == 1 && w.n_frames == u->n_frames * 160);
            if (w.samples && x.lat.n_pulse) {
                double on = 0, off = 0;
                size_t non = 0, noff = 0, q;
                for (k = 0; k < x.lat.n_pulse; k++) {
                    size_t c = (size_t)(x.lat.pulse[k].t * 16000);
                    for (q = c > 200 ? c - 200 : 0; q < c + 200 && q < w.n_frames; q++, non++)
                        on += (double)w.samples[q] * w.samples[q];
                }
                for (k = 0; k < u->n_seg; k++)
                    if (u->seg[k].cls == SYN_A)
                        for (q = u->seg[k].start * 160; q < u->seg[k].end * 160 && q < w.n_frames;
                             q++, noff++)
                            off += (double)w.samples[q] * w.samples[q];
                if (noff && non)
                    CHECK_MSG(on / (double)non > 100.0 * off / (double)noff,
                              "%s: pulse energy %g vs neutral %g", u->name, on / (double)non,
                              off / (double)noff);
            }
            gelos_wav_free(&w);
        }
        synth_utt_data_free(&x);
    }
    CHECK(total_blinks > p->n_utt);
}

int main(void)
{
    gelos_synth_opts o;
    gelos_diag d;
    synth_plan plan;
    char a[512], b[512], c[512];

    snprintf(a, sizeof a, "%s/synth_a", GELOS_TEST_TMP);
    snprintf(b, sizeof b, "%s/synth_b", GELOS_TEST_TMP);
    snprintf(c, sizeof c, "%s/synth_c", GELOS_TEST_TMP);
    gelos_synth_opts_default(&o);
    o.seed = 1234;
    gelos_diag_init(&d);
    n_progress = 0;
    CHECK_OK(gelos_synth_corpus(a, &o, progress_cb, NULL, &d), &d);
    CHECK(n_progress == 12);
    CHECK_OK(gelos_synth_corpus(b, &o, NULL, NULL, &d), &d);
    CHECK_OK(synth_plan_make(&plan, &o, &d), &d);
    CHECK(plan.n_utt == 12 && plan.n_sessions == 2);
    test_determinism(&plan, a, b);
    test_labels(&plan, a);
    test_utterances(&plan, a);
    synth_plan_free(&plan);
    test_plan_250();

    /* another seed, other bytes */
    {
        char pa[1024], pc[1024];
        o.seed = 4321;
        o.write_csv = o.write_c3d = o.write_wav = 0;
        CHECK_OK(gelos_synth_corpus(c, &o, NULL, NULL, &d), &d);
        snprintf(pa, sizeof pa, "%s/truth/manifest.json", a);
        snprintf(pc, sizeof pc, "%s/truth/manifest.json", c);
        CHECK(!same_file(pa, pc));
    }
    /* cancelling from the progress callback */
    n_progress = 0;
    o.seed = 1234;
    CHECK(gelos_synth_corpus(c, &o, progress_cb, &n_progress, &d) == GELOS_ERR_CANCELLED);
    CHECK(gelos_synth_corpus("", &o, NULL, NULL, &d) == GELOS_ERR_INVALID);
    return tu_finish("test_synth");
}
