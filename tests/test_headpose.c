/* ingest/headpose: the take-level fit of head markers that are not quite
 * rigid. Synthetic heads of 4-6 markers wobbling independently by +-2 mm
 * under a smooth rotation must turn as smoothly as the plain least-squares
 * fit of all of them; a marker knocked 20 mm off for a run of frames, and
 * two markers swapped, must still be left out. `test_headpose arena`
 * compares the real NaturalPoint ARENA capture with the per-frame fit
 * ingest used before (exit 77 when ../shared/data is absent). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_c3d.h"
#include "gelos_headpose.h"
#include "gelos_ingest.h"
#include "gelos_markerset.h"
#include "testutil.h"

#define PI 3.14159265358979323846
#define N_FRAMES 3000

static uint64_t rng = 0x9E3779B97F4A7C15ull;
static double urand(void)
{
    return tu_xorshift64_unit(&rng);
}

/* The headband of the avlasyn33 set, then a crown and a temple marker. */
static const double head_ref[6][3] = {{-8, 76, 84}, {58, 70, 52}, {-60, 68, 48},
                                      {30, 88, 70}, {0, 104, 10}, {-70, 40, 20}};

static double frame_distance(const double a[3], const double b[3])
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                (a[2] - b[2]) * (a[2] - b[2]));
}

/* Angle of the rotation taking b to a, degrees. */
static double rot_angle(const double a[9], const double b[9])
{
    double tr = 0, c;
    int i, k;
    for (i = 0; i < 3; i++)
        for (k = 0; k < 3; k++)
            tr += a[i * 3 + k] * b[i * 3 + k];
    c = (tr - 1) / 2;
    c = c > 1 ? 1 : c < -1 ? -1 : c;
    return acos(c) * 180 / PI;
}

static void apply(const double r[9], const double t[3], const double p[3], double o[3])
{
    int a;
    for (a = 0; a < 3; a++)
        o[a] = r[a * 3] * p[0] + r[a * 3 + 1] * p[1] + r[a * 3 + 2] * p[2] + t[a];
}

/* gelos_rigid_fit_robust as ingest used it, frame by frame, up to commit
 * 57c9089: a marker was left out whenever the others, fitting within tol,
 * put it beyond tol, even when the fit of all of them was within tol. */
static double worst_of(const double *src, const double *dst, const uint8_t *use, size_t n,
                       const double r[9], const double t[3])
{
    double w = 0, p[3];
    size_t i;
    for (i = 0; i < n; i++)
        if (use[i]) {
            apply(r, t, src + i * 3, p);
            w = fmax(w, frame_distance(p, dst + i * 3));
        }
    return w;
}

static long fit_before(const double *src, const double *dst, const uint8_t *valid, size_t n,
                       double tol, double r[9], double t[3])
{
    uint8_t use[GELOS_HEADPOSE_MAX_MARKERS];
    double r2[9], t2[3], rms2, rms, b_rms = 0;
    size_t i, j, k = 0;
    long b_j = -1;
    for (i = 0; i < n; i++)
        k += (use[i] = valid[i]);
    if (gelos_rigid_fit(src, dst, use, n, r, t, &rms) != GELOS_OK)
        return -2;
    if (k < 4)
        return -1;
    for (j = 0; j < n; j++) {
        uint8_t one[GELOS_HEADPOSE_MAX_MARKERS] = {0};
        if (!use[j])
            continue;
        use[j] = 0;
        one[j] = 1;
        if (gelos_rigid_fit(src, dst, use, n, r2, t2, &rms2) == GELOS_OK &&
            worst_of(src, dst, use, n, r2, t2) <= tol && worst_of(src, dst, one, n, r2, t2) > tol &&
            (b_j < 0 || rms2 < b_rms)) {
            b_rms = rms2;
            b_j = (long)j;
        }
        use[j] = 1;
    }
    if (b_j >= 0) {
        use[b_j] = 0;
        gelos_rigid_fit(src, dst, use, n, r, t, &rms);
    }
    return b_j;
}

/* A head of n markers turning smoothly (yaw 15, pitch 10, roll 5 degrees,
 * 0.2-0.5 Hz) over N_FRAMES frames at 100 fps, each marker coordinate
 * wobbling by at most `wobble` mm (three sinusoids of 0.3-3 Hz, its own
 * phases). truth_r [N_FRAMES][9]. */
static void make_head(size_t n, double wobble, double *obs, uint8_t *valid, double *truth_r)
{
    double fr[6][3][3], ph[6][3][3], c[6][3][3];
    size_t f, j;
    int a, i;
    for (j = 0; j < n; j++)
        for (a = 0; a < 3; a++) {
            double s = 0;
            for (i = 0; i < 3; i++) {
                fr[j][a][i] = 0.3 + 2.7 * urand();
                ph[j][a][i] = 2 * PI * urand();
                c[j][a][i] = 0.2 + urand();
                s += c[j][a][i];
            }
            for (i = 0; i < 3; i++)
                c[j][a][i] *= wobble / s;
        }
    for (f = 0; f < N_FRAMES; f++) {
        double s = (double)f / 100.0, e[3], q[4], r[9], t[3], p[3];
        e[0] = 15 * sin(2 * PI * 0.2 * s);
        e[1] = 10 * sin(2 * PI * 0.33 * s + 1);
        e[2] = 5 * sin(2 * PI * 0.5 * s + 2);
        t[0] = 20 * sin(2 * PI * 0.1 * s);
        t[1] = 1200 + 5 * sin(2 * PI * 0.25 * s);
        t[2] = 10 * cos(2 * PI * 0.15 * s);
        gelos_euler_to_quat(e, q);
        gelos_quat_to_matrix(q, r);
        memcpy(truth_r + f * 9, r, sizeof r);
        for (j = 0; j < n; j++) {
            double w[3];
            for (a = 0; a < 3; a++) {
                w[a] = 0;
                for (i = 0; i < 3; i++)
                    w[a] += c[j][a][i] * sin(2 * PI * fr[j][a][i] * s + ph[j][a][i]);
                w[a] += head_ref[j][a];
            }
            apply(r, t, w, p);
            memcpy(obs + (f * n + j) * 3, p, sizeof p);
            valid[f * n + j] = 1;
        }
    }
}

typedef struct fits {
    double plain[N_FRAMES * 9], before[N_FRAMES * 9], take[N_FRAMES * 9];
    double t[N_FRAMES * 3];
    uint8_t have[N_FRAMES];
    uint32_t left_out[N_FRAMES];
    size_t n_before; /* frames the per-frame fit left a marker out of */
    gelos_headpose_stats hs;
} fits;

static void fit_all(size_t n, const double *obs, const uint8_t *valid, fits *x)
{
    size_t f;
    double t[3];
    x->n_before = 0;
    for (f = 0; f < N_FRAMES; f++) {
        CHECK(gelos_rigid_fit(&head_ref[0][0], obs + f * n * 3, valid + f * n, n, x->plain + f * 9,
                              t, NULL) == GELOS_OK);
        x->n_before += fit_before(&head_ref[0][0], obs + f * n * 3, valid + f * n, n,
                                  GELOS_HEADPOSE_TOL_MM, x->before + f * 9, t) >= 0;
    }
    CHECK(gelos_headpose_fit_take(&head_ref[0][0], n, obs, valid, N_FRAMES, NULL, x->take, x->t,
                                  NULL, x->have, x->left_out, &x->hs) == GELOS_OK);
}

/* The largest amount by which a fit's rotation step from one frame to the
 * next exceeds the plain fit's. */
static double worst_step_excess(const double *fit, const double *plain, size_t *at)
{
    double worst = -HUGE_VAL;
    size_t f;
    for (f = 1; f < N_FRAMES; f++) {
        double x = rot_angle(fit + f * 9, fit + (f - 1) * 9) -
                   rot_angle(plain + f * 9, plain + (f - 1) * 9);
        if (x > worst) {
            worst = x;
            *at = f;
        }
    }
    return worst;
}

static void test_wobble(void)
{
    static double obs[N_FRAMES * 6 * 3], truth[N_FRAMES * 9];
    static uint8_t valid[N_FRAMES * 6];
    static fits x;
    size_t n;
    for (n = 4; n <= 6; n++) {
        size_t at_take = 0, at_before = 0, f;
        double ex_take, ex_before, plain_step = 0;
        make_head(n, 2.0, obs, valid, truth);
        fit_all(n, obs, valid, &x);
        for (f = 1; f < N_FRAMES; f++)
            plain_step = fmax(plain_step, rot_angle(x.plain + f * 9, x.plain + (f - 1) * 9));
        ex_take = worst_step_excess(x.take, x.plain, &at_take);
        ex_before = worst_step_excess(x.before, x.plain, &at_before);
        printf("%zu markers wobbling 2 mm: plain fit's largest step %.3f deg; the take-level fit "
               "exceeds it by at most %.3f deg (frame %zu, markers left out in %zu frames, median "
               "residual %.2f mm, threshold %.2f mm); the per-frame fit as before by %.3f deg "
               "(frame %zu, a marker left out in %zu frames)\n",
               n, plain_step, ex_take, at_take, x.hs.n_dropped_marker, x.hs.residual_median_mm,
               x.hs.threshold_mm, ex_before, at_before, x.n_before);
        CHECK_MSG(ex_take <= 0.5, "%zu markers: step %.3f deg beyond the plain fit's", n, ex_take);
        CHECK(x.hs.n_solved == N_FRAMES && x.hs.n_lost == 0);
        /* the fault as it was: the per-frame fit jumped between subsets */
        CHECK_MSG(ex_before > 0.5, "%zu markers: the fit as before now passes (%.3f deg)", n,
                  ex_before);
        gelos_headpose_stats_free(&x.hs);
    }
}

/* One marker 20 mm off for 80 frames, and (5 or more markers) two markers
 * exchanged for 40: left out in every one of those frames and no other,
 * whether the markers wobble by 0.1 or 2 mm; with 0.1 mm the rotation stays
 * within 0.5 degrees of the truth. (Four markers with two swapped cannot be
 * mended by leaving markers out: two would be left.) */
static void test_bad_markers(void)
{
    static double obs[N_FRAMES * 6 * 3], clean[N_FRAMES * 6 * 3], truth[N_FRAMES * 9];
    static double undisturbed[N_FRAMES * 9];
    static uint8_t valid[N_FRAMES * 6];
    static fits x;
    const double wobbles[2] = {0.1, 2.0};
    size_t n, w;
    for (w = 0; w < 2; w++)
        for (n = 4; n <= 6; n++) {
            size_t f, j = n - 1, sa = 0, sb = 2, wrong = 0, missed = 0;
            double err = 0, err_plain = 0, t[3];
            make_head(n, wobbles[w], obs, valid, truth);
            memcpy(clean, obs, sizeof obs);
            for (f = 0; f < N_FRAMES; f++)
                CHECK(gelos_rigid_fit(&head_ref[0][0], clean + f * n * 3, valid + f * n, n,
                                      undisturbed + f * 9, t, NULL) == GELOS_OK);
            for (f = 1000; f < 1080; f++) {
                obs[(f * n + j) * 3 + 0] += 12;
                obs[(f * n + j) * 3 + 1] += 16; /* 20 mm */
            }
            if (n >= 5)
                for (f = 2000; f < 2040; f++) {
                    double tmp[3];
                    memcpy(tmp, obs + (f * n + sa) * 3, sizeof tmp);
                    memcpy(obs + (f * n + sa) * 3, obs + (f * n + sb) * 3, sizeof tmp);
                    memcpy(obs + (f * n + sb) * 3, tmp, sizeof tmp);
                }
            fit_all(n, obs, valid, &x);
            for (f = 0; f < N_FRAMES; f++) {
                uint32_t want = f >= 1000 && f < 1080             ? 1u << j
                                : n >= 5 && f >= 2000 && f < 2040 ? (1u << sa) | (1u << sb)
                                                                  : 0;
                missed += want && x.left_out[f] != want;
                wrong += !want && x.left_out[f];
                if (want) {
                    err = fmax(err, rot_angle(x.take + f * 9, truth + f * 9));
                    err_plain = fmax(err_plain, rot_angle(undisturbed + f * 9, truth + f * 9));
                }
            }
            printf("%zu markers wobbling %.1f mm, one 20 mm off%s: left out in %zu frames "
                   "(%zu runs), %zu bad frames missed, %zu good ones left out; rotation off the "
                   "truth by at most %.3f deg there (the plain fit without the fault: %.3f)\n",
                   n, wobbles[w], n >= 5 ? " and two swapped" : "", x.hs.n_dropped_marker,
                   x.hs.n_runs, missed, wrong, err, err_plain);
            CHECK_MSG(missed == 0 && wrong == 0, "%zu markers: %zu missed, %zu wrong", n, missed,
                      wrong);
            CHECK(x.hs.n_left_out[j] == 80);
            CHECK(x.hs.n_runs == (n >= 5 ? 2u : 1u));
            if (x.hs.n_runs >= 1)
                CHECK(x.hs.runs[0].first == 1000 && x.hs.runs[0].length == 80 &&
                      x.hs.runs[0].markers == 1u << j);
            /* with 2 mm of wobble the three or four markers left are 2-4 degrees
             * off the truth whatever is done; with 0.1 mm the pose is as good
             * as without the fault */
            if (w == 0) {
                CHECK_MSG(err <= 0.5, "%zu markers: %.3f deg off the truth", n, err);
                CHECK_MSG(err <= err_plain + 0.1, "%zu markers: %.3f deg off, plain %.3f", n, err,
                          err_plain);
            }
            gelos_headpose_stats_free(&x.hs);
        }
}

/* The real ARENA facial capture (6 root markers on a headband, 3000
 * frames): the take-level fit gives the pose of the per-frame fit ingest
 * used before within 0.1 degrees wherever that left no marker out. The head-frame positions
 * are those of frame 0: a rotation between two fits does not depend on
 * them, as they are a rigid motion away from ingest's own. */
static int test_arena(void)
{
    char buf[1024];
    const char *path = tu_shared_data("c3d/s29_Facial-Sing.c3d", buf, sizeof buf);
    gelos_markerset ms;
    gelos_take raw, can;
    gelos_diag d;
    gelos_headpose_stats hs, hc;
    long face_idx[64], head_idx[GELOS_HEADPOSE_MAX_MARKERS];
    double *obs = NULL, *take = NULL, *tt = NULL, *before = NULL, *plain = NULL;
    double ref[GELOS_HEADPOSE_MAX_MARKERS * 3], worst = 0, worst_dropped = 0,
                                                worst_dropped_plain = 0;
    double step_take = 0, step_before = 0, step_plain = 0;
    uint8_t *valid = NULL, *have = NULL;
    size_t f, j, n, n_before = 0, worst_at = 0;
    if (!path)
        return TU_SKIP;
    gelos_diag_init(&d);
    memset(&hs, 0, sizeof hs);
    memset(&hc, 0, sizeof hc);
    CHECK_OK(gelos_markerset_load("arena-facial", &ms, &d), &d);
    CHECK_OK(gelos_ingest_load(path, &raw, &d), &d);
    CHECK(ms.n_face <= 64);
    CHECK_OK(gelos_markerset_map(&ms, &raw, face_idx, head_idx, &d), &d);
    n = ms.n_head;
    obs = calloc(raw.n_frames * n * 3, sizeof *obs);
    take = calloc(raw.n_frames * 9, sizeof *take);
    tt = calloc(raw.n_frames * 3, sizeof *tt);
    before = calloc(raw.n_frames * 9, sizeof *before);
    plain = calloc(raw.n_frames * 9, sizeof *plain);
    valid = calloc(raw.n_frames * n, 1);
    have = calloc(raw.n_frames, 1);
    CHECK(obs && take && tt && before && plain && valid && have && n == 6 && raw.n_frames == 3000);
    for (f = 0; f < raw.n_frames; f++)
        for (j = 0; j < n; j++) {
            valid[f * n + j] = raw.mask[f * raw.n_markers + (size_t)head_idx[j]];
            memcpy(obs + (f * n + j) * 3, gelos_take_xyz(&raw, f, (size_t)head_idx[j]),
                   3 * sizeof(double));
            CHECK(valid[f * n + j]); /* the root markers are never lost (SOURCES.md) */
        }
    memcpy(ref, obs, n * 3 * sizeof(double));
    CHECK(gelos_headpose_fit_take(ref, n, obs, valid, raw.n_frames, NULL, take, tt, NULL, have,
                                  NULL, &hs) == GELOS_OK);
    for (f = 0; f < raw.n_frames; f++) {
        double tb[3], a;
        long dj = fit_before(ref, obs + f * n * 3, valid + f * n, n, GELOS_HEADPOSE_TOL_MM,
                             before + f * 9, tb);
        gelos_rigid_fit(ref, obs + f * n * 3, valid + f * n, n, plain + f * 9, tb, NULL);
        a = rot_angle(take + f * 9, before + f * 9);
        if (dj >= 0) {
            n_before++;
            worst_dropped = fmax(worst_dropped, a);
            worst_dropped_plain = fmax(worst_dropped_plain, rot_angle(take + f * 9, plain + f * 9));
        } else if (a > worst) {
            worst = a;
            worst_at = f;
        }
        if (f > 0) {
            step_take = fmax(step_take, rot_angle(take + f * 9, take + (f - 1) * 9));
            step_before = fmax(step_before, rot_angle(before + f * 9, before + (f - 1) * 9));
            step_plain = fmax(step_plain, rot_angle(plain + f * 9, plain + (f - 1) * 9));
        }
    }
    printf(
        "arena: the take-level fit within %.2g deg of the per-frame fit as before in the %zu "
        "frames where that left no marker out (worst frame %zu); in the %zu where it did, %.3f "
        "deg from it and %.2g deg from the plain fit. Markers left out in %zu frames (%zu runs), "
        "median residual %.3f mm, threshold %.3f mm, mean RMS %.3f mm. Largest rotation step "
        "from one frame to the next: %.3f deg (as before %.3f, plain fit %.3f)\n",
        worst, (size_t)raw.n_frames - n_before, worst_at, n_before, worst_dropped,
        worst_dropped_plain, hs.n_dropped_marker, hs.n_runs, hs.residual_median_mm, hs.threshold_mm,
        hs.rms_sum / (double)hs.n_solved, step_take, step_before, step_plain);
    CHECK_MSG(worst <= 0.1, "arena: %.4f deg from the pose as before at frame %zu", worst,
              worst_at);
    /* Where the fit as before left a marker out, it switched subsets from
     * frame to frame on residuals of 2-4 mm that are the headband's own
     * (markers 5, 5, 0, 2, 2 over frames 1935-1939): those poses are the
     * fault, and the headband shows no marker off by three times its own
     * bound, so the plain fit stands. */
    CHECK(hs.n_dropped_marker == 0 && worst_dropped_plain <= 1e-4); /* acos near 1 */
    CHECK(step_take <= step_plain + 1e-4);
    CHECK(hs.n_solved == 3000);
    /* ingest's canonical take is solved by the same fit */
    CHECK_OK(gelos_ingest_canonical(&ms, &raw, &can, &hc, &d), &d);
    CHECK(hc.n_solved == hs.n_solved && hc.n_dropped_marker == hs.n_dropped_marker &&
          hc.n_runs == hs.n_runs);
    CHECK_NEAR(hc.rms_sum, hs.rms_sum, 1e-6);
    gelos_take_free(&can);
    gelos_headpose_stats_free(&hs);
    gelos_headpose_stats_free(&hc);
    free(obs);
    free(take);
    free(tt);
    free(before);
    free(plain);
    free(valid);
    free(have);
    gelos_take_free(&raw);
    gelos_markerset_free(&ms);
    return tu_finish("test_headpose arena");
}

/* Ingest says where it left head markers out: a capture without a rigid
 * body whose head marker H4 is 20 mm off in frames 100-139. */
static void test_report(void)
{
    const char *text =
        "markerset m\nface F1\nface F2\nface F3\n"
        "head H1 @ -8 76 84\nhead H2 @ 58 70 52\nhead H3 @ -60 68 48\nhead H4 @ 30 88 70\n";
    const char *names[] = {"F1", "F2", "F3", "H1", "H2", "H3", "H4"};
    const double face[3][3] = {{10, -50, 100}, {-10, -50, 100}, {0, -90, 95}};
    const char *dir = GELOS_TEST_TMP "/headpose_report";
    const char *in[1];
    char path[512], *man, *rep;
    gelos_markerset ms;
    gelos_take raw;
    gelos_ingest_list l;
    gelos_diag d;
    size_t f, i;
    gelos_diag_init(&d);
    CHECK_OK(gelos_markerset_read_mem(text, strlen(text), "m", &ms, &d), &d);
    CHECK(gelos_take_alloc(&raw, 400, 7, 0) == GELOS_OK);
    raw.rate = 100;
    gelos_take_set_str(&raw.name, "take1");
    for (i = 0; i < 7; i++)
        gelos_take_set_marker_name(&raw, i, names[i]);
    for (f = 0; f < 400; f++) {
        double e[3] = {10 * sin(f * 0.02), 5 * sin(f * 0.03), 2 * cos(f * 0.05)}, q[4], r[9], p[3];
        double t[3] = {0, 1200, 0};
        gelos_euler_to_quat(e, q);
        gelos_quat_to_matrix(q, r);
        for (i = 0; i < 7; i++) {
            apply(r, t, i < 3 ? face[i] : ms.head[i - 3].ref, p);
            if (i == 6 && f >= 100 && f < 140)
                p[0] += 20;
            gelos_take_set_sample(&raw, f, i, p, GELOS_SAMPLE_OBSERVED);
        }
    }
    snprintf(path, sizeof path, "%s/in/take1.c3d", dir);
    CHECK_OK(gelos_mkdirs(GELOS_TEST_TMP "/headpose_report/in", &d), &d);
    CHECK_OK(gelos_c3d_write_take_path(path, &raw, &d), &d);
    snprintf(path, sizeof path, "%s/in", dir);
    in[0] = path;
    CHECK_OK(gelos_ingest_scan(in, 1, &l, &d), &d);
    snprintf(path, sizeof path, "%s/corpus", dir);
    CHECK_OK(gelos_ingest_run(&l, path, &ms, NULL, NULL, NULL, &d), &d);
    CHECK_MSG(d.n_warn == 1 && strstr(d.warn[0], "H4 40") && strstr(d.warn[0], "frames 100-139"),
              "warning: %s", d.n_warn ? d.warn[0] : "(none)");
    snprintf(path, sizeof path, "%s/corpus/manifest.json", dir);
    man = tu_slurp(path, NULL);
    CHECK(man && strstr(man, "\"head_marker_fit\"") &&
          strstr(man, "\"frames_with_markers_left_out\": 40") && strstr(man, "\"first\": 100") &&
          strstr(man, "\"length\": 40"));
    snprintf(path, sizeof path, "%s/corpus/ingest_report.txt", dir);
    rep = tu_slurp(path, NULL);
    CHECK_MSG(rep && strstr(rep, "head markers left out") && strstr(rep, "H4 (40), 100-139"), "%s",
              rep ? rep : "");
    free(man);
    free(rep);
    gelos_ingest_list_free(&l);
    gelos_take_free(&raw);
    gelos_markerset_free(&ms);
}

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "arena") == 0) {
        return test_arena();
    }
    test_wobble();
    test_bad_markers();
    test_report();
    return tu_finish("test_headpose");
}
