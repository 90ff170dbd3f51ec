/* The synthetic corpus through both capture formats: the generator's
 * observed take -> Motive CSV -> take -> C3D -> take equals the generator's
 * data within the precision of each format (CSV: 6 decimals in metres, so
 * 0.5 µm; C3D: 32-bit floats, so about 1e-7 relative). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_c3d.h"
#include "gelos_motive.h"
#include "synth_internal.h"
#include "testutil.h"

static double max_coord_diff(const gelos_take *a, const gelos_take *b, size_t *mask_diff)
{
    size_t k, n = a->n_frames * a->n_markers;
    double worst = 0;
    *mask_diff = 0;
    for (k = 0; k < n; k++) {
        int i;
        if (a->mask[k] != b->mask[k]) {
            (*mask_diff)++;
            continue;
        }
        if (!a->mask[k])
            continue;
        for (i = 0; i < 3; i++)
            worst = fmax(worst, fabs(a->xyz[k * 3 + i] - b->xyz[k * 3 + i]));
    }
    return worst;
}

static double max_head_diff(const gelos_take *a, const gelos_take *b, double *qdiff)
{
    size_t f;
    double worst = 0;
    *qdiff = 0;
    for (f = 0; f < a->n_frames; f++) {
        int i;
        double dot = 0;
        for (i = 0; i < 3; i++)
            worst = fmax(worst, fabs(a->head_pos[f * 3 + i] - b->head_pos[f * 3 + i]));
        for (i = 0; i < 4; i++)
            dot += a->head_quat[f * 4 + i] * b->head_quat[f * 4 + i];
        *qdiff = fmax(*qdiff, 1 - fabs(dot));
    }
    return worst;
}

int main(void)
{
    gelos_synth_opts o;
    synth_plan p;
    gelos_diag d;
    size_t u;
    gelos_synth_opts_default(&o);
    o.preset = GELOS_SYNTH_SMALL;
    o.seed = 3;
    gelos_diag_init(&d);
    CHECK_OK(synth_plan_make(&p, &o, &d), &d);
    for (u = 0; u < p.n_utt; u++) {
        synth_utt_data x;
        gelos_motive_write_opts mo = {0};
        gelos_take from_csv, from_c3d;
        gelos_motive *m = NULL;
        char *buf = NULL;
        size_t len = 0, mdiff, k;
        double worst, qd, hw;
        FILE *f;
        memset(&x, 0, sizeof x);
        CHECK_OK(synth_utt_generate(&p, u, &x, &d), &d);
        /* CSV, through the memory door */
        mo.meters = 1;
        mo.rigid_body_name = "Head";
        mo.n_rigid_body_markers = GELOS_SYNTH_N_HEADBAND;
        f = open_memstream(&buf, &len);
        CHECK_OK(gelos_motive_write_take_file(f, &x.observed, &mo, &d), &d);
        fclose(f);
        CHECK_OK(gelos_motive_read_mem(buf, len, "rt.csv", &m, &d), &d);
        CHECK_OK(gelos_motive_to_take(m, "Head", &from_csv, &d), &d);
        {
            long rb = gelos_motive_find_asset(m, GELOS_MOTIVE_RIGID_BODY, "Head");
            size_t fr, with_pose = 0;
            for (fr = 0; fr < x.observed.n_frames; fr++)
                with_pose += x.observed.head_mask[fr];
            CHECK(rb >= 0 && m->assets[rb].n_present == with_pose);
        }
        gelos_motive_free(m);
        free(buf);
        CHECK(from_csv.n_frames == x.observed.n_frames &&
              from_csv.n_markers == x.observed.n_markers);
        if (from_csv.n_markers != x.observed.n_markers || from_csv.n_frames != x.observed.n_frames)
            goto next;
        for (k = 0; k < from_csv.n_markers; k++)
            CHECK_MSG(strcmp(from_csv.marker_names[k], x.observed.marker_names[k]) == 0,
                      "marker %zu: %s vs %s", k, from_csv.marker_names[k],
                      x.observed.marker_names[k]);
        worst = max_coord_diff(&x.observed, &from_csv, &mdiff);
        CHECK_MSG(mdiff == 0, "utterance %zu: %zu samples change presence through CSV", u, mdiff);
        CHECK_MSG(worst <= 0.5e-3 + 1e-9, "utterance %zu: CSV moves a coordinate by %g mm", u,
                  worst);
        hw = max_head_diff(&x.observed, &from_csv, &qd);
        CHECK_MSG(hw <= 0.5e-3 + 1e-9 && qd < 1e-9, "utterance %zu: head %g mm, 1-|q.q'| %g", u, hw,
                  qd);
        CHECK(from_csv.rate == 100.0);
        CHECK_OK(gelos_take_validate(&from_csv, &d), &d);
        /* then C3D */
        buf = NULL;
        f = open_memstream(&buf, &len);
        CHECK_OK(gelos_c3d_write_take_file(f, &from_csv, &d), &d);
        fclose(f);
        {
            gelos_c3d *c = NULL;
            CHECK_OK(gelos_c3d_read_mem(buf, len, "rt.c3d", &c, &d), &d);
            CHECK_OK(gelos_c3d_to_take(c, &from_c3d, &d), &d);
            gelos_c3d_free(c);
        }
        free(buf);
        worst = max_coord_diff(&from_csv, &from_c3d, &mdiff);
        CHECK_MSG(mdiff == 0, "utterance %zu: %zu samples change presence through C3D", u, mdiff);
        CHECK_MSG(worst <= 2e-4, "utterance %zu: C3D moves a coordinate by %g mm", u, worst);
        worst = max_coord_diff(&x.observed, &from_c3d, &mdiff);
        CHECK_MSG(mdiff == 0 && worst <= 0.5e-3 + 2e-4, "utterance %zu: end to end %g mm", u,
                  worst);
        hw = max_head_diff(&from_csv, &from_c3d, &qd);
        CHECK_MSG(hw <= 2e-4 && qd < 1e-12, "utterance %zu: head through C3D %g mm, %g", u, hw, qd);
        CHECK(memcmp(from_csv.flags, from_c3d.flags, from_csv.n_frames * from_csv.n_markers) == 0);
        CHECK(from_c3d.n_frames == from_csv.n_frames && from_c3d.rate == 100.0);
        CHECK_OK(gelos_take_validate(&from_c3d, &d), &d);
        gelos_take_free(&from_c3d);
    next:
        gelos_take_free(&from_csv);
        synth_utt_data_free(&x);
    }
    synth_plan_free(&p);
    return tu_finish("test_roundtrip");
}
