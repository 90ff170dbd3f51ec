/* clean/: gap detection and filling, spikes, swaps, normalisation, on
 * small synthetic takes whose truth is known. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "clean_internal.h" /* cl_spline_eval */
#include "testutil.h"

#define PI 3.14159265358979323846
#define NM 14
#define NF 600

static uint64_t rng_state = 88172645463325252ull;
static double urand(void)
{
    return tu_xorshift64_unit(&rng_state);
}

/* A face-like take: markers on a 3 x 5 grid moved by 3 latent motions
 * (jaw, smile, brow) with smooth random time courses and 0.05 mm noise. */
static void make_take(gelos_take *t, size_t n_frames)
{
    size_t f, m, k;
    double lat[3];
    CHECK(gelos_take_alloc(t, n_frames, NM, 1) == GELOS_OK);
    t->rate = 100;
    t->coords = GELOS_COORDS_HEAD;
    gelos_take_set_str(&t->name, "t1");
    gelos_take_set_str(&t->session, "s1");
    for (m = 0; m < NM; m++) {
        char nm[16];
        snprintf(nm, sizeof nm, "M%02zu", m);
        gelos_take_set_marker_name(t, m, nm);
    }
    for (f = 0; f < n_frames; f++) {
        double q[4] = {1, 0, 0, 0}, pos[3] = {0, 0, 0}, tt = (double)f / 100.0;
        lat[0] = 0.5 + 0.5 * sin(2 * PI * 0.9 * tt) * sin(2 * PI * 0.23 * tt);
        lat[1] = 0.5 + 0.5 * sin(2 * PI * 0.37 * tt + 1.0);
        lat[2] = 0.5 + 0.5 * cos(2 * PI * 0.61 * tt + 0.3);
        for (m = 0; m < NM; m++) {
            double base[3] = {(double)(m % 5) * 20.0 - 40.0, (double)(m / 5) * 25.0 - 25.0,
                              10.0 * cos((double)(m % 5) * 0.6)};
            double p[3];
            double wj = (double)(m / 5) * 0.5, ws = fabs((double)(m % 5) - 2.0) / 2.0,
                   wb = 1.0 - (double)(m / 5) * 0.4;
            for (k = 0; k < 3; k++)
                p[k] = base[k];
            p[1] -= 15.0 * wj * lat[0];
            p[0] += ((m % 5) < 2 ? -1.0 : 1.0) * 6.0 * ws * lat[1];
            p[1] += 3.0 * ws * lat[1] + 5.0 * wb * lat[2];
            p[2] += 2.0 * wj * lat[0];
            for (k = 0; k < 3; k++)
                p[k] += 0.05 * (urand() - 0.5) * 3.4;
            gelos_take_set_sample(t, f, m, p, GELOS_SAMPLE_OBSERVED);
        }
        gelos_take_set_head(t, f, q, pos);
    }
}

static void cut(gelos_take *t, size_t m, size_t first, size_t len)
{
    size_t f;
    for (f = first; f < first + len && f < t->n_frames; f++)
        gelos_take_clear_sample(t, f, m);
}

static double err_at(const gelos_take *a, const gelos_take *truth, size_t f, size_t m)
{
    const double *p = gelos_take_xyz(a, f, m), *q = gelos_take_xyz(truth, f, m);
    return sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                (p[2] - q[2]) * (p[2] - q[2]));
}

static void test_spline_polynomial(void)
{
    /* not-a-knot reproduces a cubic exactly */
    double xs[8] = {0, 1, 2, 3, 7, 8, 9, 10}, ys[8], xq[3] = {4, 5, 6}, yq[3];
    size_t i;
    for (i = 0; i < 8; i++)
        ys[i] = 2 - xs[i] + 0.5 * xs[i] * xs[i] - 0.1 * xs[i] * xs[i] * xs[i];
    CHECK(cl_spline_eval(xs, ys, 8, xq, 3, yq, NULL) == 0);
    for (i = 0; i < 3; i++)
        CHECK_NEAR(yq[i], 2 - xq[i] + 0.5 * xq[i] * xq[i] - 0.1 * xq[i] * xq[i] * xq[i], 1e-9);
}

static void test_gaps_and_fill(void)
{
    gelos_take truth, t, t2;
    gelos_clean_opts o;
    gelos_fill_stats fs;
    gelos_gap *gaps = NULL;
    size_t n_gaps = 0, f, m, i;
    gelos_diag d;
    double se = 0, se_lin = 0;
    size_t n = 0;

    gelos_diag_init(&d);
    make_take(&truth, NF);
    CHECK_OK(gelos_take_copy(&t, &truth), &d);
    cut(&t, 2, 100, 40); /* interior, 3 markers together */
    cut(&t, 3, 110, 40);
    cut(&t, 7, 95, 60);
    cut(&t, 9, 0, 30);    /* edge at the start */
    cut(&t, 12, 570, 30); /* edge at the end */
    cut(&t, 4, 300, 3);   /* short */
    cut(&t, 5, 350, 250); /* longer than 2 s: stays missing */
    for (m = 0; m < NM; m++)
        cut(&t, m, 450, 4); /* whole face lost */

    CHECK_OK(gelos_gaps_find(&t, &gaps, &n_gaps, &d), &d);
    CHECK(n_gaps == 7 + NM - 1); /* marker 5's long gap swallows the lost frames */
    CHECK(gaps[0].marker == 0 && gaps[0].first == 450 && gaps[0].len == 4);
    gelos_free(gaps);
    CHECK(gelos_gap_bin(1) == 0 && gelos_gap_bin(4) == 1 && gelos_gap_bin(40) == 4 &&
          gelos_gap_bin(250) == 7 && gelos_gap_bin(5000) == 8);

    CHECK_OK(gelos_take_copy(&t2, &t), &d);
    gelos_clean_opts_default(&o);
    CHECK_OK(gelos_fill_take(&t, &o, GELOS_FILL_AUTO, NULL, &fs, &d), &d);
    CHECK_OK(gelos_take_validate(&t, &d), &d);
    /* filled values are finite and flagged; observed ones untouched */
    for (f = 0; f < NF; f++)
        for (m = 0; m < NM; m++) {
            size_t ix = f * NM + m;
            int was_missing = !t2.mask[ix];
            if (!was_missing) {
                CHECK(memcmp(gelos_take_xyz(&t, f, m), gelos_take_xyz(&t2, f, m), 24) == 0);
                CHECK(t.flags[ix] == GELOS_SAMPLE_OBSERVED);
                continue;
            }
            if (f >= 450 && f < 454) {
                CHECK(!t.mask[ix] && (t.flags[ix] & GELOS_SAMPLE_REVIEW)); /* face lost */
                continue;
            }
            if (m == 5 && f >= 350) {
                CHECK(!t.mask[ix] && (t.flags[ix] & GELOS_SAMPLE_REVIEW)); /* long gap */
                continue;
            }
            CHECK(t.mask[ix] && (t.flags[ix] & GELOS_SAMPLE_FILLED));
            CHECK(isfinite(gelos_take_xyz(&t, f, m)[0]) && isfinite(gelos_take_xyz(&t, f, m)[2]));
        }
    CHECK(fs.n_left_long == 250 - 4);
    CHECK(fs.n_left_face_lost == 4 * NM);
    CHECK(fs.n_filled_spline == 3);
    CHECK(fs.n_filled == 40 + 40 + 60 + 30 + 30 + 3);
    /* accuracy on the interior window against linear interpolation */
    gelos_take_free(&t2);
    CHECK_OK(gelos_take_copy(&t2, &truth), &d);
    cut(&t2, 2, 100, 40);
    cut(&t2, 3, 110, 40);
    cut(&t2, 7, 95, 60);
    CHECK_OK(gelos_fill_take(&t2, &o, GELOS_FILL_LINEAR, NULL, NULL, &d), &d);
    for (f = 95; f < 155; f++)
        for (i = 0; i < 3; i++) {
            size_t mk = i == 0 ? 2 : (i == 1 ? 3 : 7);
            if ((mk == 2 && (f < 100 || f >= 140)) || (mk == 3 && (f < 110 || f >= 150)))
                continue;
            se += err_at(&t, &truth, f, mk) * err_at(&t, &truth, f, mk);
            se_lin += err_at(&t2, &truth, f, mk) * err_at(&t2, &truth, f, mk);
            n++;
        }
    CHECK_MSG(sqrt(se / (double)n) < 0.5, "RMSE %.3f mm", sqrt(se / (double)n));
    CHECK_MSG(sqrt(se / (double)n) < 0.25 * sqrt(se_lin / (double)n), "RMSE %.3f vs linear %.3f",
              sqrt(se / (double)n), sqrt(se_lin / (double)n));
    /* edge gaps: one-sided, close to the truth */
    for (f = 0; f < 30; f++)
        CHECK_MSG(err_at(&t, &truth, f, 9) < 1.5, "edge frame %zu: %.3f", f,
                  err_at(&t, &truth, f, 9));
    for (f = 570; f < 600; f++)
        CHECK_MSG(err_at(&t, &truth, f, 12) < 1.5, "edge frame %zu: %.3f", f,
                  err_at(&t, &truth, f, 12));
    gelos_take_free(&t);
    gelos_take_free(&t2);
    gelos_take_free(&truth);
}

static void test_methods_and_determinism(void)
{
    gelos_take truth, a, b;
    gelos_diag d;
    gelos_fill_method meth[] = {GELOS_FILL_LINEAR, GELOS_FILL_CUBIC, GELOS_FILL_DONOR,
                                GELOS_FILL_MODEL, GELOS_FILL_AUTO};
    size_t i;
    gelos_diag_init(&d);
    make_take(&truth, NF);
    for (i = 0; i < sizeof meth / sizeof meth[0]; i++) {
        CHECK_OK(gelos_take_copy(&a, &truth), &d);
        cut(&a, 1, 200, 50);
        cut(&a, 6, 210, 30);
        cut(&a, 10, 0, 20);
        CHECK_OK(gelos_take_copy(&b, &a), &d);
        CHECK_OK(gelos_fill_take(&a, NULL, meth[i], NULL, NULL, &d), &d);
        CHECK_OK(gelos_fill_take(&b, NULL, meth[i], NULL, NULL, &d), &d);
        CHECK(gelos_take_count_missing(&a) == 0);
        /* two runs give identical output */
        CHECK(memcmp(a.xyz, b.xyz, NF * NM * 3 * sizeof(double)) == 0);
        CHECK(memcmp(a.flags, b.flags, NF * NM) == 0);
        CHECK_OK(gelos_take_validate(&a, &d), &d);
        gelos_take_free(&a);
        gelos_take_free(&b);
    }
    gelos_take_free(&truth);
}

static void test_no_complete_frame(void)
{
    gelos_take t;
    gelos_diag d;
    gelos_status st;
    size_t f;
    gelos_diag_init(&d);
    make_take(&t, 200);
    for (f = 0; f < 200; f++)
        gelos_take_clear_sample(&t, f, f % NM);
    /* the model alone refuses ... */
    {
        const gelos_take *one = &t;
        gelos_face_model *fm = NULL;
        st = gelos_face_model_learn(&one, 1, NULL, &fm, &d);
        CHECK(st == GELOS_ERR_NUMERIC);
        CHECK_MSG(strstr(d.message, "no complete frame") != NULL, "message: %s", d.message);
        CHECK_MSG(strstr(d.message, "face") == NULL, "message: %s", d.message);
        gelos_face_model_free(fm);
    }
    /* ... the filler leaves the markers that break every frame out of the
     * model, fills them by spline and says so, in terms of markers */
    {
        gelos_take u;
        gelos_fill_stats fs;
        CHECK_OK(gelos_take_copy(&u, &t), &d);
        gelos_diag_init(&d);
        CHECK_OK(gelos_fill_take(&u, NULL, GELOS_FILL_AUTO, NULL, &fs, &d), &d);
        /* all but the gaps at the take's two ends of markers filled by spline */
        CHECK_MSG(gelos_take_count_missing(&u) <= 2, "%zu left", gelos_take_count_missing(&u));
        CHECK(fs.n_filled_spline > 0);
        CHECK(d.n_warn == 1);
        CHECK_MSG(strstr(d.warn[0], "filled by spline instead") != NULL &&
                      strstr(d.warn[0], "marker model") != NULL &&
                      strstr(d.warn[0], "face") == NULL,
                  "warning: %s", d.warn[0]);
        /* a marker not in the model changes only where it was missing */
        for (f = 0; f < 200; f++) {
            size_t m;
            for (m = 0; m < NM; m++)
                if (t.mask[f * NM + m])
                    CHECK(memcmp(gelos_take_xyz(&u, f, m), gelos_take_xyz(&t, f, m),
                                 3 * sizeof(double)) == 0);
        }
        gelos_take_free(&u);
    }
    /* linear needs no model */
    gelos_diag_init(&d);
    CHECK_OK(gelos_fill_take(&t, NULL, GELOS_FILL_LINEAR, NULL, NULL, &d), &d);
    gelos_take_free(&t);

    /* every marker missing everywhere */
    make_take(&t, 50);
    for (f = 0; f < 50; f++) {
        size_t m;
        for (m = 0; m < NM; m++)
            gelos_take_clear_sample(&t, f, m);
    }
    gelos_diag_init(&d);
    st = gelos_fill_take(&t, NULL, GELOS_FILL_AUTO, NULL, NULL, &d);
    CHECK_OK(st, &d); /* nothing to fill from: a warning, nothing invented */
    CHECK(d.n_warn == 1);
    CHECK(gelos_take_count_missing(&t) == 50 * NM);
    gelos_take_free(&t);
}

static void test_spikes_swaps(void)
{
    gelos_take truth, t;
    gelos_diag d;
    gelos_clean_take_report r;
    size_t f, k;
    gelos_diag_init(&d);
    make_take(&truth, NF);
    CHECK_OK(gelos_take_copy(&t, &truth), &d);
    /* a 2-frame spike of 8 mm on marker 4, a 1-frame one on marker 11 */
    for (f = 220; f < 222; f++)
        gelos_take_xyz(&t, f, 4)[1] += 8.0;
    gelos_take_xyz(&t, 400, 11)[0] -= 6.0;
    /* markers 7 and 8 (neighbours) swapped for 25 frames */
    for (f = 300; f < 325; f++)
        for (k = 0; k < 3; k++) {
            double tmp = gelos_take_xyz(&t, f, 7)[k];
            gelos_take_xyz(&t, f, 7)[k] = gelos_take_xyz(&t, f, 8)[k];
            gelos_take_xyz(&t, f, 8)[k] = tmp;
        }
    cut(&t, 0, 500, 30);
    CHECK_OK(gelos_clean_take(&t, NULL, NULL, &r, &d), &d);
    CHECK_MSG(r.spikes.n == 2, "%zu spikes", r.spikes.n);
    for (k = 0; k < r.spikes.n; k++)
        CHECK((r.spikes.v[k].marker == 4 && r.spikes.v[k].first == 220 && r.spikes.v[k].len == 2) ||
              (r.spikes.v[k].marker == 11 && r.spikes.v[k].first == 400 && r.spikes.v[k].len == 1));
    CHECK_MSG(r.swaps.n == 1, "%zu swaps", r.swaps.n);
    if (r.swaps.n == 1) {
        CHECK(r.swaps.v[0].marker == 7 && r.swaps.v[0].marker2 == 8);
        CHECK_MSG(r.swaps.v[0].first == 300 && r.swaps.v[0].len == 25, "swap %zu+%zu",
                  r.swaps.v[0].first, r.swaps.v[0].len);
    }
    CHECK(t.flags[220 * NM + 4] == (GELOS_SAMPLE_SPIKE | GELOS_SAMPLE_FILLED));
    CHECK(err_at(&t, &truth, 220, 4) < 0.5);
    CHECK(t.flags[310 * NM + 7] & GELOS_SAMPLE_SWAP);
    CHECK(err_at(&t, &truth, 310, 7) < 0.2 && err_at(&t, &truth, 310, 8) < 0.2);
    CHECK(gelos_take_count_missing(&t) == 0);
    CHECK(!r.review);
    CHECK_OK(gelos_take_validate(&t, &d), &d);
    gelos_clean_take_report_free(&r);
    gelos_take_free(&t);

    /* no false alarm on clean data */
    CHECK_OK(gelos_take_copy(&t, &truth), &d);
    CHECK_OK(gelos_clean_take(&t, NULL, NULL, &r, &d), &d);
    CHECK(r.spikes.n == 0 && r.swaps.n == 0);
    CHECK(memcmp(t.xyz, truth.xyz, NF * NM * 24) == 0);
    gelos_clean_take_report_free(&r);
    gelos_take_free(&t);
    gelos_take_free(&truth);
}

static void test_normalize(void)
{
    gelos_take t;
    gelos_neutral n;
    gelos_diag d;
    size_t m;
    double before[3], e0[3];
    gelos_diag_init(&d);
    make_take(&t, 20);
    {
        double q[4], e[3] = {10, -5, 3}, pos[3] = {100, 200, 300};
        gelos_euler_to_quat(e, q);
        gelos_take_set_head(&t, 5, q, pos);
    }
    memset(&n, 0, sizeof n);
    n.n_markers = NM;
    n.face = gelos_calloc(NM * 3, sizeof *n.face);
    for (m = 0; m < NM; m++)
        memcpy(n.face + m * 3, gelos_take_xyz(&t, 0, m), 24);
    n.head_pos[0] = 1;
    n.head_pos[1] = 2;
    n.head_pos[2] = 3;
    memcpy(before, gelos_take_xyz(&t, 5, 3), 24);
    memcpy(e0, t.head_euler + 15, 24);
    CHECK_OK(gelos_clean_normalize_take(&t, &n, 2.0, &d), &d);
    CHECK_NEAR(gelos_take_xyz(&t, 0, 3)[1], 0.0, 1e-12);
    CHECK_NEAR(gelos_take_xyz(&t, 5, 3)[0], before[0] - n.face[9], 1e-12);
    CHECK_NEAR(t.head_pos[15], 99.0, 1e-9);
    CHECK_NEAR(t.head_euler[15], 2 * e0[0], 1e-6);
    CHECK_NEAR(t.head_euler[16], 2 * e0[1], 1e-6);
    CHECK_NEAR(t.head_euler[17], 2 * e0[2], 1e-6);
    CHECK(strcmp(gelos_take_get_meta(&t, "clean.rotation_scale"), "2") == 0);
    CHECK_OK(gelos_take_validate(&t, &d), &d);
    /* a pitch pushed past 90 degrees is refused */
    CHECK(gelos_clean_normalize_take(&t, &n, 10.0, &d) == GELOS_ERR_RANGE);
    gelos_neutral_free(&n);
    gelos_take_free(&t);
}

int main(void)
{
    test_spline_polynomial();
    test_gaps_and_fill();
    test_methods_and_determinism();
    test_no_complete_frame();
    test_spikes_swaps();
    test_normalize();
    return tu_finish("test_clean");
}
