/* hmm/laugh: laughter generated from a trained corpus (the engine_corpus
 * fixture: gelos synth --preset small --seed 3, gelos pipeline).
 *
 *   test_laugh CORPUS                  the library
 *   test_laugh CORPUS OUT.c3d OUT.json gelos generate's files
 *
 * Checks the requested total length, hts_engine's -r rule, imposed label
 * times, the oscillation count measured on the generated head PC1 with
 * annotate's detector, the blinks' shape and rate, the face against the
 * neutral face in A and B, the head rotations un-scaled, the C3D written
 * and read back; in the second form the CLI's file against the corpus's
 * marker names and the summary's frame count. Also the io formats it reads: neutral.json and
 * full-context labels. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_annotate.h"
#include "gelos_c3d.h"
#include "gelos_fullctx.h"
#include "gelos_json.h"
#include "gelos_laugh.h"
#include "gelos_neutral.h"
#include "testutil.h"

static const char *corpus;

static gelos_status gen(const gelos_laugh_models *m, const char *seq, const gelos_laugh_opts *o,
                        gelos_laugh *g)
{
    gelos_diag d;
    gelos_status st;
    gelos_diag_init(&d);
    st = gelos_laugh_generate(m, seq, o, g, &d);
    if (st) {
        char buf[2048];
        gelos_diag_format(&d, buf, sizeof buf);
        fprintf(stderr, "generate %s: %s\n", seq, buf);
    }
    return st;
}

/* ---- io: the formats generation reads ------------------------------------------ */

static void test_fullctx(void)
{
    int ctx[5] = {GELOS_CTX_NONE, 0, 1, 1, 0}, l, c, r;
    char buf[GELOS_FULLCTX_MAX];
    gelos_fullctx_head_label h;
    gelos_fullctx_head(ctx, 1, 7, buf, sizeof buf);
    CHECK(strcmp(buf, "x^neutral-osc+osc=neutral@1_5") == 0);
    CHECK(gelos_fullctx_head_parse(buf, &h) == GELOS_OK && h.ctx[0] == GELOS_CTX_NONE &&
          h.ctx[2] == 1 && h.ctx[4] == 0 && h.pos == 1 && h.count == 5);
    ctx[2] = 0;
    gelos_fullctx_head(ctx, 3, 3, buf, sizeof buf);
    CHECK(strcmp(buf, "x^neutral-neutral+osc=neutral@x_x") == 0);
    CHECK(gelos_fullctx_head_parse(buf, &h) == GELOS_OK && h.pos == 0 && h.count == 0);
    CHECK(gelos_fullctx_head_parse("x^x-osc+x=x@x_x", &h) == GELOS_ERR_FORMAT);
    CHECK(gelos_fullctx_head_parse("x^x-neutral+x=x@1_1", &h) == GELOS_ERR_FORMAT);
    CHECK(gelos_fullctx_head_parse("x^x-osc+x=x@1_6", &h) == GELOS_ERR_FORMAT);
    CHECK(gelos_fullctx_head_parse("x^x-nod+x=x@x_x", &h) == GELOS_ERR_FORMAT);
    CHECK(gelos_fullctx_head_parse("osc", &h) == GELOS_ERR_FORMAT);
    gelos_fullctx_face(GELOS_CTX_NONE, 0, 1, buf, sizeof buf);
    CHECK(strcmp(buf, "x-A+B") == 0);
    CHECK(gelos_fullctx_face_parse("A-B+x", &l, &c, &r) == GELOS_OK && l == 0 && c == 1 &&
          r == GELOS_CTX_NONE);
    CHECK(gelos_fullctx_face_parse("A-x+B", &l, &c, &r) == GELOS_ERR_FORMAT);
    CHECK(gelos_fullctx_face_parse("A-D+B", &l, &c, &r) == GELOS_ERR_FORMAT);
}

static void test_neutral_file(void)
{
    char *path = gelos_asprintf("%s/clean/neutral.json", corpus);
    gelos_neutral_file f, g;
    gelos_diag d;
    FILE *fp;
    char *orig = NULL, *back = NULL;
    size_t n_orig = 0, n_back = 0, cut;
    gelos_diag_init(&d);
    CHECK_OK(gelos_neutral_file_read_path(path, &f, &d), &d);
    CHECK(f.n_sessions >= 1 && f.sessions[0].n_markers == 33 && f.head_rotation_scale > 0);
    /* written back: the same bytes clean wrote */
    fp = fopen(path, "rb");
    if (fp) {
        orig = malloc(1 << 20);
        n_orig = fread(orig, 1, 1 << 20, fp);
        fclose(fp);
    }
    fp = open_memstream(&back, &n_back);
    CHECK_OK(gelos_neutral_file_write_file(fp, &f, &d), &d);
    fclose(fp);
    CHECK_MSG(n_orig == n_back && orig && memcmp(orig, back, n_orig) == 0,
              "neutral.json rewritten: %zu bytes, clean wrote %zu", n_back, n_orig);
    CHECK_OK(gelos_neutral_file_read_mem(back, n_back, "back", &g, &d), &d);
    CHECK(g.n_sessions == f.n_sessions && g.sessions[0].face[5] == f.sessions[0].face[5]);
    gelos_neutral_file_free(&g);
    /* every proper prefix is refused with a location, never accepted */
    for (cut = 0; orig && cut < n_orig; cut += 97) {
        gelos_diag_init(&d);
        CHECK(gelos_neutral_file_read_mem(orig, cut, "cut", &g, &d) != GELOS_OK && d.message[0]);
    }
    /* a member missing is named */
    {
        const char *doc = "{\"head_rotation_scale\": 2, \"sessions\": [{\"id\": \"s1\", "
                          "\"head_rotation_scale\": 2, \"head_position_mm\": [1, 2], "
                          "\"face\": [{\"name\": \"A\", \"position_mm\": [1, 2, 3]}]}]}";
        gelos_diag_init(&d);
        CHECK(gelos_neutral_file_read_mem(doc, strlen(doc), "doc", &g, &d) == GELOS_ERR_FORMAT &&
              strstr(d.message, "head_position_mm") && d.line == 1);
    }
    gelos_neutral_file_free(&f);
    free(orig);
    free(back);
    gelos_free(path);
}

/* ---- lengths --------------------------------------------------------------------- */

static void test_lengths(const gelos_laugh_models *m)
{
    static const double secs[] = {3.0, 5.55, 8.0, 12.34};
    static const double speeds[] = {0.8, 1.25, 1.5};
    gelos_laugh_opts o;
    gelos_laugh g;
    size_t i, l, s;
    gelos_laugh_opts_default(&o);
    o.blinks = 0;
    for (i = 0; i < 4; i++) {
        o.duration_s = secs[i];
        if (gen(m, "A-B-A", &o, &g) == GELOS_OK) {
            CHECK_MSG(g.face.n_frames == (size_t)floor(secs[i] * 100 + 0.5) &&
                          g.head.n_frames == g.face.n_frames && g.take.n_frames == g.face.n_frames,
                      "%g s: %zu frames", secs[i], g.face.n_frames);
            printf("total %.2f s: %zu frames\n", secs[i], g.face.n_frames);
        }
        gelos_laugh_free(&g);
    }
    o.duration_s = 0;
    for (i = 0; i < 3; i++) {
        double sum = 0;
        size_t n, *dur;
        o.speed = speeds[i];
        if (gen(m, "C-B-C", &o, &g) != GELOS_OK)
            continue;
        n = g.face.n_labels * g.face.n_states;
        for (s = 0; s < n; s++)
            sum += g.face.dur_mean[s];
        /* hts_engine -r: the total is the sum of the means over the speed, the
         * states the maximum-likelihood durations under it */
        dur = malloc(n * sizeof *dur);
        gelos_gen_dur_total(g.face.dur_mean, g.face.dur_var, n, sum / speeds[i], dur);
        for (s = 0; s < n && g.face.dur[s] == dur[s]; s++)
            ;
        CHECK_MSG(g.face.n_frames == (size_t)floor(sum / speeds[i] + 0.5) && s == n,
                  "speed %g: %zu frames, the means sum to %g", speeds[i], g.face.n_frames, sum);
        printf("speed %.2f: %zu frames (means %.1f)\n", speeds[i], g.face.n_frames, sum);
        free(dur);
        gelos_laugh_free(&g);
    }
    o.speed = 1;
    /* label times, one off the frame grid: each label exactly its frames */
    {
        gelos_htk_lab t;
        static const long long ends[] = {12049999, 40100000, 55500001};
        static const size_t want[] = {120, 401, 555};
        gelos_htk_lab_init(&t);
        gelos_htk_lab_add(&t, 0, ends[0], "A");
        gelos_htk_lab_add(&t, ends[0], ends[1], "A-B+A");
        gelos_htk_lab_add(&t, ends[1], ends[2], "A");
        o.face_times = &t;
        if (gen(m, "A-B-A", &o, &g) == GELOS_OK) {
            size_t at = 0, ok = 1;
            for (l = 0; l < 3; l++) {
                at += gelos_gen_label_frames(&g.face, l);
                ok &= at == want[l];
            }
            CHECK_MSG(ok && g.face.n_frames == 555, "label times: %zu frames", g.face.n_frames);
            /* the head's oscillations last their model lengths from the
             * face's B onset, reaching at most 0.15 s outside the B */
            at = 0;
            for (l = 0; l < g.head.n_labels; l++) {
                if (l == 0)
                    CHECK(gelos_gen_label_frames(&g.head, 0) <= 120 &&
                          gelos_gen_label_frames(&g.head, 0) >= 120 - 15);
                at += gelos_gen_label_frames(&g.head, l);
            }
            CHECK(at == 555 && g.head.n_labels >= 3 &&
                  gelos_gen_label_frames(&g.head, g.head.n_labels - 1) >= 555 - 401 - 15);
            printf("label times 120/401/555: head oscillations over frames %zu to %zu\n",
                   gelos_gen_label_frames(&g.head, 0),
                   555 - gelos_gen_label_frames(&g.head, g.head.n_labels - 1));
            printf("label times 120/401/555: face %zu %zu %zu frames\n",
                   gelos_gen_label_frames(&g.face, 0), gelos_gen_label_frames(&g.face, 1),
                   gelos_gen_label_frames(&g.face, 2));
        }
        gelos_laugh_free(&g);
        o.face_times = NULL;
        gelos_htk_lab_free(&t);
    }
}

/* ---- oscillations ---------------------------------------------------------------- */

/* Oscillations of every laugh (face B) in the generated head PC1, counted
 * as annotate counts them: boundaries - 1. Adds to *n_laughs, *n_exact. */
static void count_osc(const gelos_laugh *g, unsigned want, size_t *n_laughs, size_t *n_exact,
                      size_t *hist)
{
    const gelos_gen_stream *hs = &g->head.streams[0];
    size_t T = g->head.n_frames, k = hs->vector_length, f, l, at = 0;
    double *pc1 = malloc(T * sizeof *pc1);
    size_t minima[256];
    for (f = 0; f < T; f++)
        pc1[f] = hs->par[f * k]; /* the model's PC1 is annotate's oriented PC1 */
    for (l = 0; l < g->face.n_labels; l++) {
        size_t n = gelos_gen_label_frames(&g->face, l), n_min = 0;
        if (strstr(g->face_lab.segs[l].label, "-B+")) {
            gelos_osc_minima(pc1, T, 100, at, at + n, NULL, minima, 256, &n_min);
            (*n_laughs)++;
            *n_exact += n_min == want + 1;
            if (getenv("TEST_LAUGH_VERBOSE"))
                printf("  N %u: laugh of %zu frames at %zu: %zu minima\n", want, n, at, n_min);
            hist[n_min ? (n_min - 1 > 9 ? 9 : n_min - 1) : 0]++;
        }
        at += n;
    }
    free(pc1);
}

static void test_oscillations(const gelos_laugh_models *m)
{
    static const char *const seqs[] = {"A-B-A", "C-B-C", "A-B-A-B-A"};
    static const double secs[] = {0, 8, 11, 14};
    gelos_laugh_opts o;
    gelos_laugh g;
    unsigned n;
    size_t all = 0, all_exact = 0;
    gelos_laugh_opts_default(&o);
    o.blinks = 0;
    for (n = 1; n <= 7; n++) {
        size_t laughs = 0, exact = 0, s, t, hist[10] = {0};
        o.n_osc = n;
        for (s = 0; s < 3; s++)
            for (t = 0; t < 4; t++) {
                o.duration_s = secs[t] * (s == 2 ? 1.6 : 1.0);
                o.seed = 1 + t;
                if (gen(m, seqs[s], &o, &g) == GELOS_OK)
                    count_osc(&g, n, &laughs, &exact, hist);
                else
                    CHECK_MSG(0, "--oscillations %u did not generate", n);
                gelos_laugh_free(&g);
            }
        printf("oscillations %u: %zu of %zu laughs measured %u (found:", n, exact, laughs, n);
        for (s = 0; s < 10; s++)
            if (hist[s])
                printf(" %zu x %zu", hist[s], s);
        printf(")\n");
        if (n <= 6) {
            all += laughs;
            all_exact += exact;
            CHECK_MSG(laughs > 0 && (double)exact >= 0.95 * (double)laughs, "N = %u: %zu of %zu", n,
                      exact, laughs);
        } else {
            CHECK(laughs > 0);
        }
    }
    printf("oscillations 1..6: %zu of %zu laughs (%.1f %%)\n", all_exact, all,
           all ? 100.0 * (double)all_exact / (double)all : 0.0);
}

/* The ramp stage on its own: label lengths kept, the neutral's states
 * next to the laugh lengthened (the fixture's neutral has one model before
 * and after laughs, its ramps too short), nothing else touched. */
static void test_ramps(const gelos_laugh_models *m)
{
    gelos_laugh_opts o;
    gelos_laugh g;
    gelos_gen h;
    gelos_gen_opts ho;
    gelos_diag d;
    size_t l, s, ns, longer = 0, *before = NULL;
    gelos_laugh_opts_default(&o);
    o.blinks = 0;
    o.n_osc = 3;
    gelos_diag_init(&d);
    gelos_gen_init(&h);
    gelos_gen_opts_default(&ho);
    ho.label_times = 1;
    if (gen(m, "A-B-A", &o, &g) != GELOS_OK)
        return;
    CHECK(gelos_laugh_head_ramps(&g.head_lab, &h, &d) == GELOS_ERR_INVALID);
    CHECK_OK(gelos_gen_states(&m->head, &g.head_lab, &ho, &h, &d), &d);
    CHECK_OK(gelos_gen_durations(&m->head, &g.head_lab, &ho, &h, &d), &d);
    ns = h.n_states;
    before = malloc(h.n_labels * ns * sizeof *before);
    memcpy(before, h.dur, h.n_labels * ns * sizeof *before);
    CHECK_OK(gelos_laugh_head_ramps(&g.head_lab, &h, &d), &d);
    for (l = 0; l < h.n_labels; l++) {
        size_t a = 0, b = 0;
        int neutral = strstr(g.head_lab.segs[l].label, "-neutral+") != NULL;
        for (s = 0; s < ns; s++) {
            a += before[l * ns + s];
            b += h.dur[l * ns + s];
            if (!neutral)
                CHECK(h.dur[l * ns + s] == before[l * ns + s]);
        }
        CHECK(a == b && b == gelos_gen_label_frames(&g.head, l));
        if (neutral && l + 1 < h.n_labels && h.dur[l * ns + ns - 1] > before[l * ns + ns - 1])
            longer++;
        if (neutral && l > 0 && h.dur[l * ns] > before[l * ns])
            longer++;
        /* what gelos_laugh_generate used */
        for (s = 0; s < ns; s++)
            CHECK(h.dur[l * ns + s] == g.head.dur[l * ns + s]);
    }
    printf("ramps: %zu of the laugh's 2 neutral edges lengthened (into it %zu -> %zu frames, "
           "out of it %zu -> %zu)\n",
           longer, before[ns - 1], h.dur[ns - 1], before[(h.n_labels - 1) * ns],
           h.dur[(h.n_labels - 1) * ns]);
    CHECK(longer >= 1);
    free(before);
    gelos_gen_free(&h);
    gelos_laugh_free(&g);
}

/* ---- blinks ---------------------------------------------------------------------- */

static double opening(const gelos_take *t, size_t f, long up, long lo)
{
    const double *a = gelos_take_xyz(t, f, (size_t)up), *b = gelos_take_xyz(t, f, (size_t)lo);
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                (a[2] - b[2]) * (a[2] - b[2]));
}

static double corr(const double *x, const double *y, size_t n)
{
    double mx = 0, my = 0, sxy = 0, sxx = 0, syy = 0;
    size_t i;
    for (i = 0; i < n; i++)
        mx += x[i] / (double)n, my += y[i] / (double)n;
    for (i = 0; i < n; i++) {
        sxy += (x[i] - mx) * (y[i] - my);
        sxx += (x[i] - mx) * (x[i] - mx);
        syy += (y[i] - my) * (y[i] - my);
    }
    return sxx > 0 && syy > 0 ? sxy / sqrt(sxx * syy) : 0;
}

static void test_blinks(const gelos_laugh_models *m)
{
    gelos_laugh_opts o;
    gelos_laugh on, off;
    uint64_t seed;
    size_t n_blinks = 0, n_int = 0, low = 0;
    double worst = 1, sum_int = 0, mean_delay = 0;
    size_t i;
    if (!m->has_blinks) {
        CHECK_MSG(0, "the corpus has no blink model");
        return;
    }
    for (i = 0; i < m->blinks.n_delay; i++)
        mean_delay += m->blinks.delay[i] / (double)m->blinks.n_delay;
    gelos_laugh_opts_default(&o);
    o.duration_s = 60;
    o.head_frame = 1;
    for (seed = 1; seed <= 4; seed++) {
        long up, lo;
        o.seed = seed;
        o.blinks = 1;
        if (gen(m, "A-B-A", &o, &on))
            continue;
        o.blinks = 0;
        if (gen(m, "A-B-A", &o, &off)) {
            gelos_laugh_free(&on);
            continue;
        }
        up = gelos_take_find_marker(&on.head_take, "EyelidUpperL");
        lo = gelos_take_find_marker(&on.head_take, "EyelidLowerL");
        CHECK(up >= 0 && lo >= 0);
        for (i = 0; up >= 0 && lo >= 0 && i < on.n_blinks; i++) {
            const gelos_blink *b = &on.blinks[i];
            size_t L = m->blinks.shape_len, k;
            double *r = malloc(L * sizeof *r);
            /* the blink's factor on the opening, resampled to the shape's length */
            for (k = 0; k < L; k++) {
                double x = L > 1 ? (double)k * (double)(b->len - 1) / (double)(L - 1) : 0;
                size_t f0 = (size_t)floor(x), f1 = f0 + 1 < b->len ? f0 + 1 : f0;
                double w = x - (double)f0;
                double r0 = opening(&on.head_take, b->start + f0, up, lo) /
                            opening(&off.head_take, b->start + f0, up, lo);
                double r1 = opening(&on.head_take, b->start + f1, up, lo) /
                            opening(&off.head_take, b->start + f1, up, lo);
                r[k] = (1 - w) * r0 + w * r1;
            }
            if (b->len >= 4) {
                double c = corr(r, m->blinks.shape, L);
                if (c < worst)
                    worst = c;
                low += c < 0.99;
            }
            free(r);
            if (i) {
                sum_int += (double)(b->start - on.blinks[i - 1].start) / 100.0;
                n_int++;
            }
        }
        n_blinks += on.n_blinks;
        gelos_laugh_free(&on);
        gelos_laugh_free(&off);
    }
    printf("blinks: %zu in 4 x 60 s, shape correlation >= %.5f (%zu below 0.99), mean interval "
           "%.2f s (model's mean delay %.2f s)\n",
           n_blinks, worst, low, n_int ? sum_int / (double)n_int : 0.0, mean_delay);
    CHECK(n_blinks > 4 && low == 0 && worst >= 0.99);
    CHECK(n_int > 0 && fabs(sum_int / (double)n_int - mean_delay) <= 0.35 * mean_delay);
}

/* ---- the face against the neutral face, the head ---------------------------------- */

static void test_face_head(const gelos_laugh_models *m)
{
    const gelos_neutral_session *ns = &m->neutral.sessions[0];
    gelos_laugh_opts o;
    gelos_laugh g;
    gelos_laugh_opts_default(&o);
    o.blinks = 0;
    o.head_frame = 1;
    o.n_osc = 4;
    if (gen(m, "A-B-A", &o, &g) == GELOS_OK) {
        size_t a0 = gelos_gen_label_frames(&g.face, 0),
               b1 = a0 + gelos_gen_label_frames(&g.face, 1);
        size_t f, i, k, na = 0, nb = 0;
        double da = 0, db = 0, pa = 0, pmax = 0, world = 0;
        for (f = 0; f < g.head_take.n_frames; f++) {
            double dev = 0;
            for (i = 0; i < ns->n_markers; i++) {
                const double *p = gelos_take_xyz(&g.head_take, f, i);
                double s = 0;
                for (k = 0; k < 3; k++)
                    s += (p[k] - ns->face[i * 3 + k]) * (p[k] - ns->face[i * 3 + k]);
                dev += sqrt(s) / (double)ns->n_markers;
            }
            /* the frame of the middle of each A: well away from the laugh */
            if ((f >= a0 / 4 && f < 3 * a0 / 4)) {
                da += dev;
                na++;
                pa += fabs(g.head_take.head_euler[f * 3 + 1]);
            } else if (f >= a0 && f < b1) {
                db += dev;
                nb++;
            }
            if (fabs(g.head_take.head_euler[f * 3 + 1]) > pmax)
                pmax = fabs(g.head_take.head_euler[f * 3 + 1]);
            /* world = R head + t */
            {
                double r[3];
                const double *p = gelos_take_xyz(&g.head_take, f, 0);
                gelos_quat_rotate(g.take.head_quat + f * 4, p, r);
                for (k = 0; k < 3; k++)
                    world = fmax(world, fabs(r[k] + g.take.head_pos[f * 3 + k] -
                                             gelos_take_xyz(&g.take, f, 0)[k]));
            }
        }
        da /= (double)(na ? na : 1);
        db /= (double)(nb ? nb : 1);
        printf("face: mean marker distance from the neutral face %.3f mm in A, %.3f mm in B; "
               "head pitch up to %.2f deg; world = R head + t within %.2g mm\n",
               da, db, pmax, world);
        CHECK(db > 2.0 && db > 4 * da && da < 1.0);
        CHECK(world < 1e-9);
        /* rotations un-scaled: as large as the captured takes', not x the scale
         * (the largest pitch of up to 40 takes of the corpus) */
        {
            char *dir = gelos_asprintf("%s/takes", corpus), **names = NULL;
            size_t nn = 0, j;
            double tmax = 0;
            gelos_diag d;
            gelos_diag_init(&d);
            CHECK(dir && gelos_list_names(dir, ".c3d", &names, &nn) == GELOS_OK && nn > 0);
            for (j = 0; j < nn && j < 40; j++) {
                char *p = gelos_asprintf("%s/%s.c3d", dir, names[j]);
                gelos_take t;
                CHECK_OK(gelos_c3d_load_take(p, &t, &d), &d);
                for (f = 0; f < t.n_frames; f++)
                    if (t.head_mask && t.head_mask[f] && fabs(t.head_euler[f * 3 + 1]) > tmax)
                        tmax = fabs(t.head_euler[f * 3 + 1]);
                gelos_take_free(&t);
                gelos_free(p);
            }
            printf("head: captured pitch up to %.2f deg in %zu takes, generated %.2f deg "
                   "(rotation scale %.3f)\n",
                   tmax, nn < 40 ? nn : 40, pmax, ns->head_rotation_scale);
            CHECK(pmax > 0.2 * tmax && pmax < 1.5 * tmax);
            gelos_list_free(names, nn);
            gelos_free(dir);
        }
        (void)pa;
        /* the C3D written reads back with the corpus's markers and frames */
        {
            char path[512];
            gelos_take back;
            gelos_diag d;
            gelos_diag_init(&d);
            snprintf(path, sizeof path, "%s/test_laugh.c3d", GELOS_TEST_TMP);
            CHECK_OK(gelos_c3d_write_take_path(path, &g.take, &d), &d);
            CHECK_OK(gelos_c3d_load_take(path, &back, &d), &d);
            CHECK(back.n_frames == g.take.n_frames && back.n_markers == ns->n_markers);
            for (i = 0; i < back.n_markers && i < ns->n_markers; i++)
                CHECK(strcmp(back.marker_names[i], ns->names[i]) == 0);
            CHECK_NEAR(gelos_take_xyz(&back, 10, 3)[1], gelos_take_xyz(&g.take, 10, 3)[1], 1e-3);
            gelos_take_free(&back);
            remove(path);
        }
    }
    gelos_laugh_free(&g);
}

/* ---- bad input ------------------------------------------------------------------ */

static void test_errors(const gelos_laugh_models *m)
{
    gelos_laugh_opts o;
    gelos_laugh g;
    gelos_diag d;
    gelos_htk_lab h;
    gelos_laugh_opts_default(&o);
    o.blinks = 0;
    gelos_diag_init(&d);
    CHECK(gelos_laugh_generate(m, "A-D-A", &o, &g, &d) == GELOS_ERR_INVALID &&
          strstr(d.message, "\"D\""));
    gelos_diag_init(&d);
    o.duration_s = 0.1;
    CHECK(gelos_laugh_generate(m, "A-B-A", &o, &g, &d) == GELOS_ERR_RANGE &&
          strstr(d.message, "total length"));
    o.duration_s = 0;
    gelos_diag_init(&d);
    o.n_osc = 200;
    CHECK(gelos_laugh_generate(m, "A-B-A", &o, &g, &d) == GELOS_ERR_RANGE &&
          strstr(d.message, "200 oscillations"));
    o.n_osc = 0;
    gelos_htk_lab_init(&h);
    gelos_htk_lab_add(&h, -1, -1, "neutral");
    gelos_htk_lab_add(&h, -1, -1, "nod");
    gelos_htk_lab_add(&h, -1, -1, "neutral");
    o.head = &h;
    gelos_diag_init(&d);
    CHECK(gelos_laugh_generate(m, "A-B-A", &o, &g, &d) == GELOS_ERR_FORMAT &&
          strstr(d.message, "\"nod\""));
    gelos_htk_lab_free(&h);
    /* given units: mono or full-context, placed into the B */
    gelos_htk_lab_add(&h, -1, -1, "neutral");
    gelos_htk_lab_add(&h, -1, -1, "osc");
    gelos_htk_lab_add(&h, -1, -1, "neutral^osc-osc+neutral=x@2_2");
    gelos_htk_lab_add(&h, -1, -1, "neutral");
    gelos_diag_init(&d);
    CHECK(gelos_laugh_generate(m, "A-B-A", &o, &g, &d) == GELOS_OK && g.head.n_labels == 4);
    gelos_laugh_free(&g);
    gelos_diag_init(&d);
    CHECK(gelos_laugh_generate(m, "A-B-A-B-A", &o, &g, &d) == GELOS_ERR_INVALID);
    gelos_htk_lab_free(&h);
    o.head = NULL;
    o.blinks = 1;
    o.session = "nobody";
    gelos_diag_init(&d);
    CHECK(gelos_laugh_generate(m, "A-B-A", &o, &g, &d) == GELOS_ERR_NOT_FOUND &&
          strstr(d.message, "nobody"));
    /* a corpus without its head model */
    {
        gelos_laugh_models bad;
        char dir[512];
        snprintf(dir, sizeof dir, "%s/no_such_corpus", GELOS_TEST_TMP);
        gelos_diag_init(&d);
        CHECK(gelos_laugh_models_load(dir, &bad, &d) == GELOS_ERR_NOT_FOUND &&
              strstr(d.path, "models/face/voice.gelos"));
    }
}

/* ---- the CLI's output ------------------------------------------------------------ */

static void test_cli_output(const char *c3d, const char *json)
{
    gelos_take t, ref;
    gelos_jvalue root;
    gelos_diag d;
    char *p = gelos_asprintf("%s/takes/s1_u001.c3d", corpus);
    const gelos_jvalue *frames;
    size_t i;
    gelos_diag_init(&d);
    CHECK_OK(gelos_c3d_load_take(c3d, &t, &d), &d);
    CHECK_OK(gelos_c3d_load_take(p, &ref, &d), &d);
    CHECK_OK(gelos_jvalue_read_path(json, &root, &d), &d);
    frames = gelos_jvalue_get(&root, "frames");
    CHECK(frames && frames->type == GELOS_JSON_NUMBER && (size_t)frames->num == t.n_frames);
    CHECK(t.n_markers == ref.n_markers);
    for (i = 0; i < t.n_markers && i < ref.n_markers; i++)
        CHECK_MSG(strcmp(t.marker_names[i], ref.marker_names[i]) == 0, "marker %zu: %s, %s", i,
                  t.marker_names[i], ref.marker_names[i]);
    printf("%s: %zu frames, %zu markers named as the corpus's\n", c3d, t.n_frames, t.n_markers);
    gelos_jvalue_free(&root);
    gelos_take_free(&t);
    gelos_take_free(&ref);
    gelos_free(p);
}

int main(int argc, char **argv)
{
    gelos_laugh_models m;
    gelos_diag d;
    if (argc < 2) {
        fprintf(stderr, "usage: test_laugh CORPUS [OUT.c3d OUT.json]\n");
        return 2;
    }
    corpus = argv[1];
    if (argc >= 4) {
        test_cli_output(argv[2], argv[3]);
        return tu_finish("test_laugh (gelos generate's output)");
    }
    test_fullctx();
    test_neutral_file();
    gelos_diag_init(&d);
    CHECK_OK(gelos_laugh_models_load(corpus, &m, &d), &d);
    if (tu_failures)
        return tu_finish("test_laugh");
    printf("head PC1 sign %+d\n", m.head_sign);
    test_lengths(&m);
    test_ramps(&m);
    test_oscillations(&m);
    test_blinks(&m);
    test_face_head(&m);
    test_errors(&m);
    gelos_laugh_models_free(&m);
    return tu_finish("test_laugh");
}
