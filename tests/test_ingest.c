/* ingest: marker-set files, label matching, mapping errors, the robust
 * rigid fit, and canonical takes in the head frame; the real NaturalPoint
 * facial capture through the arena-facial set. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_c3d.h"
#include "gelos_headpose.h"
#include "gelos_ingest.h"
#include "gelos_markerset.h"
#include "testutil.h"

static uint64_t rng = 88172645463325252ull;
static double nrand(void)
{
    return tu_xorshift64_normal(&rng);
}

static void test_builtin_sets(void)
{
    gelos_markerset ms;
    gelos_diag d;
    gelos_diag_init(&d);
    CHECK_OK(gelos_markerset_load("avlasyn33", &ms, &d), &d);
    CHECK(ms.n_face == 33 && ms.n_head == 4);
    CHECK(strcmp(ms.rigid_body, "Head") == 0);
    CHECK(strcmp(ms.face[0].name, "ForeheadL") == 0 && strcmp(ms.face[32].name, "JawR") == 0);
    CHECK(ms.head[3].has_ref && ms.head[3].ref[1] == 88);
    CHECK(gelos_markerset_match(&ms.head[0], "Head:Marker1"));
    CHECK(gelos_markerset_match(&ms.face[23], "Face:LipUpper"));
    CHECK(gelos_markerset_match(&ms.face[23], "lipupper"));
    CHECK(!gelos_markerset_match(&ms.face[23], "LipUpperL"));
    gelos_markerset_free(&ms);
    CHECK_OK(gelos_markerset_load("arena-facial", &ms, &d), &d);
    CHECK(ms.n_face == 31 && ms.n_head == 6 && ms.rigid_body == NULL);
    CHECK(strcmp(ms.face[30].name, "section14-3") == 0);
    gelos_markerset_free(&ms);
    CHECK(gelos_markerset_load("no-such-set", &ms, &d) == GELOS_ERR_NOT_FOUND);
}

static void test_parse_errors(void)
{
    static const struct {
        const char *text;
        unsigned long line, col;
        const char *msg;
    } cases[] = {
        {"markerset x\nface A\nfrob B\n", 3, 1, "unknown statement 'frob'"},
        {"markerset x\nface A\nface a\n", 3, 6, "defined twice"},
        {"markerset x\nface A @ 1 2 3\n", 2, 8, "only given for head"},
        {"markerset x\nface A\nhead H @ 1 2\n", 3, 13, "three numbers"},
        {"markerset x\nface A\nhead H @ 1 2 z\n", 3, 14, "three numbers"},
        {"face A\n", 1, 0, "no 'markerset NAME'"},
        {"markerset x\nhead H\n", 2, 0, "no face marker"},
        {"markerset x\nmarkerset y\nface A\n", 2, 1, "given twice"},
        {"markerset\n", 1, 10, "expected a name"},
    };
    size_t i;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        gelos_markerset ms;
        gelos_diag d;
        gelos_diag_init(&d);
        CHECK_MSG(gelos_markerset_read_mem(cases[i].text, strlen(cases[i].text), "t.set", &ms,
                                           &d) == GELOS_ERR_FORMAT,
                  "case %zu", i);
        CHECK_MSG(d.line == cases[i].line && d.column == cases[i].col &&
                      strstr(d.message, cases[i].msg),
                  "case %zu: %lu:%lu: %s", i, d.line, d.column, d.message);
        CHECK(ms.face == NULL && ms.name == NULL);
    }
    {
        const char *ok = "\xef\xbb\xbf# comment\nmarkerset s # trailing\r\nface A  a1 "
                         "*:Alpha\thead?x\nhead H @ 1 -2 3.5\n";
        gelos_markerset ms;
        gelos_diag d;
        CHECK_OK(gelos_markerset_read_mem(ok, strlen(ok), "ok.set", &ms, &d), &d);
        CHECK(ms.n_face == 1 && ms.face[0].n_alias == 3 && ms.head[0].ref[2] == 3.5);
        CHECK(gelos_markerset_match(&ms.face[0], "Subj:Alpha"));
        CHECK(gelos_markerset_match(&ms.face[0], "HEADax"));
        CHECK(!gelos_markerset_match(&ms.face[0], "headaxx"));
        gelos_markerset_free(&ms);
    }
}

static void make_take(gelos_take *t, const char *const *names, size_t n, size_t frames)
{
    size_t i;
    gelos_take_alloc(t, frames, n, 0);
    t->rate = 100;
    gelos_take_set_str(&t->name, "t");
    for (i = 0; i < n; i++)
        gelos_take_set_marker_name(t, i, names[i]);
}

static void test_map_errors(void)
{
    const char *text = "markerset m\nface A\nface B *B\nface C\nhead H\n";
    const char *names[] = {"X:A", "Y:B", "Z:xB", "Other"};
    gelos_markerset ms;
    gelos_take t;
    gelos_diag d;
    long fi[3], hi[1];
    CHECK_OK(gelos_markerset_read_mem(text, strlen(text), "m", &ms, &d), &d);
    make_take(&t, names, 4, 2);
    CHECK(gelos_markerset_map(&ms, &t, fi, hi, &d) == GELOS_ERR_NOT_FOUND);
    CHECK_MSG(strstr(d.message, "1 face marker not found (C)") != NULL, "%s", d.message);
    CHECK_MSG(strstr(d.message, "matched by several labels: B") != NULL, "%s", d.message);
    CHECK_MSG(strstr(d.message, "labels not mapped: Z:xB, Other") != NULL, "%s", d.message);
    gelos_take_free(&t);
    {
        const char *names2[] = {"C", "X:A", "Y:B", "H"};
        make_take(&t, names2, 4, 2);
        CHECK_OK(gelos_markerset_map(&ms, &t, fi, hi, &d), &d);
        CHECK(fi[0] == 1 && fi[1] == 2 && fi[2] == 0 && hi[0] == 3);
        gelos_take_free(&t);
    }
    gelos_markerset_free(&ms);
}

static void random_rotation(double r[9])
{
    double q[4] = {nrand(), nrand(), nrand(), nrand()};
    gelos_quat_normalize(q);
    gelos_quat_to_matrix(q, r);
}

static void apply(const double r[9], const double t[3], const double *p, double *o)
{
    int a;
    for (a = 0; a < 3; a++)
        o[a] = r[a * 3] * p[0] + r[a * 3 + 1] * p[1] + r[a * 3 + 2] * p[2] + t[a];
}

static void test_rigid_fit(void)
{
    int trial, a, n_hidden = 0;
    for (trial = 0; trial < 200; trial++) {
        double src[6 * 3], dst[6 * 3], r[9], t[3], rf[9], tf[3], rms, worst;
        long dropped;
        size_t i, n = 4 + (size_t)(trial % 3);
        random_rotation(r);
        for (a = 0; a < 3; a++)
            t[a] = 1000 * nrand();
        for (i = 0; i < n; i++) {
            for (a = 0; a < 3; a++)
                src[i * 3 + a] = 80 * nrand();
            apply(r, t, src + i * 3, dst + i * 3);
            for (a = 0; a < 3; a++)
                dst[i * 3 + a] += 0.1 * nrand();
        }
        CHECK(gelos_rigid_fit(src, dst, NULL, n, rf, tf, &rms) == GELOS_OK);
        CHECK(rms < 0.3);
        for (a = 0; a < 9; a++)
            CHECK_NEAR(rf[a], r[a], 5e-3);
        /* one marker knocked 15 mm off: the robust fit leaves it out, unless
         * the fit of all of them absorbs it within the tolerance (random
         * points can lie nearly in a plane): then that fit is kept */
        dst[(trial % n) * 3 + 1] += 15.0;
        CHECK(gelos_rigid_fit(src, dst, NULL, n, rf, tf, NULL) == GELOS_OK);
        for (i = 0, worst = 0; i < n; i++) {
            double p[3];
            apply(rf, tf, src + i * 3, p);
            worst = fmax(worst, sqrt((p[0] - dst[i * 3]) * (p[0] - dst[i * 3]) +
                                     (p[1] - dst[i * 3 + 1]) * (p[1] - dst[i * 3 + 1]) +
                                     (p[2] - dst[i * 3 + 2]) * (p[2] - dst[i * 3 + 2])));
        }
        CHECK(gelos_rigid_fit_robust(src, dst, NULL, n, GELOS_HEADPOSE_TOL_MM, rf, tf, &rms,
                                     &dropped) == GELOS_OK);
        if (worst <= GELOS_HEADPOSE_TOL_MM) {
            CHECK_MSG(dropped == -1, "trial %d: dropped %ld from a fit within tolerance", trial,
                      dropped);
            n_hidden++;
            continue;
        }
        CHECK_MSG(dropped == (long)(trial % n), "trial %d: dropped %ld", trial, dropped);
        for (a = 0; a < 9; a++)
            CHECK_NEAR(rf[a], r[a], 1e-2);
        {
            /* where the bad marker really is, predicted by the fit */
            double pf[3], pt[3];
            apply(rf, tf, src + (trial % n) * 3, pf);
            apply(r, t, src + (trial % n) * 3, pt);
            for (a = 0; a < 3; a++)
                CHECK_NEAR(pf[a], pt[a], 2.0); /* three random points may lie close to a line */
        }
    }
    CHECK_MSG(n_hidden <= 4, "15 mm hidden in the fit of all markers in %d of 200 trials",
              n_hidden);
    {
        /* wobbling by 1.5 mm without a bad marker: all of them are kept */
        double src[4 * 3] = {-8, 76, 84, 58, 70, 52, -60, 68, 48, 30, 88, 70}, dst[4 * 3], rf[9],
                       tf[3], rms;
        double wob[4 * 3] = {1.5, 0, 0, -1.5, 0.5, 0, 0, -1.5, 1, 0.5, 1.5, -1.5};
        long dropped;
        size_t i;
        for (i = 0; i < 12; i++)
            dst[i] = src[i] + wob[i];
        CHECK(gelos_rigid_fit_robust(src, dst, NULL, 4, GELOS_HEADPOSE_TOL_MM, rf, tf, &rms,
                                     &dropped) == GELOS_OK);
        CHECK(dropped == -1);
    }
    {
        double src[9] = {0, 0, 0, 1, 0, 0, 2, 0, 0}, r[9], t[3];
        CHECK(gelos_rigid_fit(src, src, NULL, 3, r, t, NULL) == GELOS_ERR_NUMERIC); /* collinear */
        CHECK(gelos_rigid_fit(src, src, NULL, 2, r, t, NULL) == GELOS_ERR_NUMERIC);
    }
}

/* A raw lab-frame take with head markers and a moving head: the canonical
 * take gives back the head-frame face positions. */
static void test_canonical(void)
{
    const char *text =
        "markerset m\nface F1\nface F2\nface F3\n"
        "head H1 @ 0 80 80\nhead H2 @ 60 70 50\nhead H3 @ -60 70 50\nhead H4 @ 20 90 60\n";
    const char *names[] = {"S:F2", "S:F1", "S:F3", "H1", "H2", "H3", "H4"};
    const double face[3][3] = {{10, -50, 100}, {-10, -50, 100}, {0, -90, 95}};
    gelos_markerset ms;
    gelos_take raw, out;
    gelos_diag d;
    gelos_headpose_stats hs;
    size_t f, i;
    double err = 0;
    CHECK_OK(gelos_markerset_read_mem(text, strlen(text), "m", &ms, &d), &d);
    make_take(&raw, names, 7, 100);
    for (f = 0; f < 100; f++) {
        double e[3] = {20 * sin(f * 0.1), -15 * sin(f * 0.05), 5 * cos(f * 0.2)}, q[4], r[9];
        double t[3] = {5.0 * (double)f, 1200, -3.0 * (double)f}, p[3];
        gelos_euler_to_quat(e, q);
        gelos_quat_to_matrix(q, r);
        for (i = 0; i < 3; i++) {
            apply(r, t, face[i], p);
            gelos_take_set_sample(&raw, f, i == 0 ? 1 : i == 1 ? 0 : 2, p, GELOS_SAMPLE_OBSERVED);
        }
        for (i = 0; i < 4; i++) {
            if (f == 7 && i == 2)
                continue; /* one head marker lost: three remain */
            apply(r, t, ms.head[i].ref, p);
            gelos_take_set_sample(&raw, f, 3 + i, p, GELOS_SAMPLE_OBSERVED);
        }
        if (f == 9) /* two lost: no pose for this frame */
            gelos_take_clear_sample(&raw, f, 3), gelos_take_clear_sample(&raw, f, 4);
    }
    CHECK_OK(gelos_ingest_canonical(&ms, &raw, &out, &hs, &d), &d);
    CHECK(out.n_markers == 3 && out.coords == GELOS_COORDS_HEAD && out.has_head);
    CHECK(hs.n_solved == 99 && hs.n_lost == 1 && hs.n_dropped_marker == 0);
    gelos_headpose_stats_free(&hs);
    CHECK(!out.head_mask[9] && !out.mask[9 * 3]);
    CHECK_OK(gelos_take_validate(&out, &d), &d);
    for (f = 0; f < 100; f++) {
        if (f == 9)
            continue;
        for (i = 0; i < 3; i++) {
            const double *p = gelos_take_xyz(&out, f, i);
            int a;
            for (a = 0; a < 3; a++)
                err = fmax(err, fabs(p[a] - face[i][a]));
        }
        CHECK_NEAR(out.head_euler[f * 3 + 0], 20 * sin(f * 0.1), 1e-6);
        CHECK_NEAR(out.head_euler[f * 3 + 1], -15 * sin(f * 0.05), 1e-6);
    }
    CHECK_MSG(err < 1e-6, "max head-frame error %g mm", err);
    gelos_take_free(&out);
    gelos_take_free(&raw);
    gelos_markerset_free(&ms);
}

/* The NaturalPoint ARENA facial capture: 31 face markers, head from the six
 * root markers (no rigid body in a C3D). */
static void test_arena_file(void)
{
    char buf[1024];
    const char *path = tu_shared_data("c3d/s29_Facial-Sing.c3d", buf, sizeof buf);
    gelos_markerset ms;
    gelos_take raw, out;
    gelos_diag d;
    gelos_headpose_stats hs;
    if (!path)
        return;
    gelos_diag_init(&d);
    CHECK_OK(gelos_markerset_load("arena-facial", &ms, &d), &d);
    CHECK_OK(gelos_ingest_load(path, &raw, &d), &d);
    if (raw.n_frames == 0) {
        gelos_markerset_free(&ms);
        return;
    }
    CHECK_OK(gelos_ingest_canonical(&ms, &raw, &out, &hs, &d), &d);
    CHECK(out.n_markers == 31 && out.n_frames == 3000);
    /* the root markers are never lost in this file (SOURCES.md) */
    CHECK(hs.n_solved == 3000 && hs.n_lost == 0);
    /* The headband is not perfectly rigid on a real face: the fit's RMS
     * stays small on average and bounded at worst. */
    CHECK_MSG(hs.rms_sum / (double)hs.n_solved < 1.0 && hs.rms_max < 5.0,
              "head fit residual mean %g mm, max %g mm", hs.rms_sum / (double)hs.n_solved,
              hs.rms_max);
    printf("arena head fit: mean RMS %.3f mm, max %.3f mm, head markers left out in %zu frames\n",
           hs.rms_sum / (double)hs.n_solved, hs.rms_max, hs.n_dropped_marker);
    gelos_headpose_stats_free(&hs);
    /* dropouts of the face survive: section5-1 has 254 invalid frames */
    {
        long m = gelos_take_find_marker(&out, "section5-1");
        size_t f, miss = 0;
        CHECK(m >= 0);
        for (f = 0; m >= 0 && f < out.n_frames; f++)
            miss += !out.mask[f * out.n_markers + (size_t)m];
        CHECK_MSG(miss == 254, "section5-1 missing %zu", miss);
    }
    /* The head frame is Y up, Z forward whatever the lab (this one is
     * Z up): the face lies in front of the head markers' centroid (+Z),
     * the chin below the brows (section14 is the lowest row), and the
     * subject's left (+X) is where the lab's X x Z... is checked through
     * handedness: the frame is right-handed by construction. */
    {
        long top = gelos_take_find_marker(&out, "section1-1"),
             chin = gelos_take_find_marker(&out, "section14-3");
        const double *pt = gelos_take_xyz(&out, 0, (size_t)top),
                     *pc = gelos_take_xyz(&out, 0, (size_t)chin);
        size_t m;
        double zmean = 0;
        for (m = 0; m < out.n_markers; m++)
            if (out.mask[m])
                zmean += gelos_take_xyz(&out, 0, m)[2];
        CHECK_MSG(zmean > 0, "face markers behind the head centre (mean Z %g)", zmean);
        CHECK_MSG(pc[1] < pt[1] - 50, "section14-3 (y %g) not below section1-1 (y %g)", pc[1],
                  pt[1]);
        /* head motion: a singer's head stays within a few tens of degrees */
        for (m = 0; m < out.n_frames; m++)
            if (fabs(out.head_euler[m * 3 + 1]) > 60 || fabs(out.head_euler[m * 3]) > 60)
                break;
        CHECK_MSG(m == out.n_frames, "head angle beyond 60 degrees at frame %zu", m);
    }
    gelos_take_free(&out);
    gelos_take_free(&raw);
    gelos_markerset_free(&ms);
}

int main(void)
{
    test_builtin_sets();
    test_parse_errors();
    test_map_errors();
    test_rigid_fit();
    test_canonical();
    test_arena_file();
    return tu_finish("test_ingest");
}
