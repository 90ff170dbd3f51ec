/* Pictures of the segment stage, the analogues of the paper's Figs. 4-9,
 * described as figures (core/gelos_figure.h) and handed to the caller's
 * sink, which draws them (render/). */
#include <math.h>
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#include <stdlib.h>
#include <string.h>

#include "gelos_figure.h"
#include "segment_internal.h"

#define CLS_COL(c) gelos_class_colour_index((c) % 3)

/* Hand figure f, named CORPUS/segment/<name>, to the caller's sink. */
static gelos_status save(const gelos_figure *f, const seg_result *r, const char *name,
                         gelos_diag *d)
{
    gelos_status st;
    char *path;
    if (f->status)
        return gelos_diag_set(d, f->status, "", 0, 0, -1, "out of memory");
    if (!(path = gelos_asprintf("%s/%s", r->out_dir, name)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    st = r->o->figure_sink(r->o->figure_ud, path, f, d);
    gelos_free(path);
    return st;
}

/* Cumulative explained variance (left) and RMSE(k) (right) of one model. */
static gelos_status variance_picture(const seg_result *r, const gelos_pca_model *m,
                                     const double *rmse, size_t kmax, const char *what,
                                     const char *unit, const char *file, gelos_diag *d)
{
    gelos_figure f;
    double x[SEG_KMAX_FACE + 1], y[SEG_KMAX_FACE + 1], acc = 0, ymin = 100;
    size_t k;
    char title[160], buf[32];
    gelos_status st;
    gelos_figure_init(&f, 1200, 480);
    snprintf(title, sizeof title, "PCA of the %s: %zu dimensions, %zu frames", what, m->dim,
             m->n_frames);
    gelos_fig_suptitle(&f, title);
    for (k = 0; k < kmax; k++) {
        acc += m->variance[k];
        x[k] = (double)(k + 1);
        y[k] = 100.0 * acc / m->total_variance;
        if (y[k] < ymin)
            ymin = y[k];
    }
    gelos_fig_panel(&f, 0, 0, 2, 1);
    gelos_fig_integer_x(&f);
    gelos_fig_axes(&f, 0.5, (double)kmax + 0.5, floor(ymin / 10) * 10, 100.5,
                   "number of principal components", "cumulative variance (%)",
                   "cumulative explained variance", 0);
    gelos_fig_grid(&f);
    gelos_fig_line(&f, x, y, kmax, gelos_palette(0), 2);
    gelos_fig_scatter(&f, x, y, kmax, NULL, gelos_palette(0), 4);
    /* the values the paper quotes (1, 4 and 10 PCs) and those between the
     * first four, below and right of their points, clear of the rising curve */
    for (k = 0; k < kmax && k < 10; k++) {
        if (k > 3 && k != 9)
            continue;
        gelos_snprintf_c(buf, sizeof buf, "%.1f", y[k]);
        gelos_fig_text(&f, x[k] + 0.15, y[k] - 0.015 * (100.5 - floor(ymin / 10) * 10), buf,
                       gelos_rgb_make(80, 80, 80), GELOS_TEXT_LEFT | GELOS_TEXT_TOP);
    }
    for (k = 0; k <= kmax; k++) {
        x[k] = (double)k;
        y[k] = rmse[k];
    }
    gelos_fig_panel(&f, 1, 0, 2, 1);
    gelos_fig_integer_x(&f);
    snprintf(title, sizeof title, "RMSE (%s)", unit);
    gelos_fig_axes(&f, -0.5, (double)kmax + 0.5, 0, rmse[0] * 1.05,
                   "number of principal components", title, "reconstruction error, Eq. (1)", 0);
    gelos_fig_grid(&f);
    gelos_fig_line(&f, x, y, kmax + 1, gelos_palette(1), 2);
    gelos_fig_scatter(&f, x, y, kmax + 1, NULL, gelos_palette(1), 4);
    (void)r;
    st = save(&f, r, file, d);
    gelos_figure_free(&f);
    return st;
}

/* Bounding box of the X-Y projection of a face, with a margin. */
static void face_box(const double *xyz, size_t n, double box[4])
{
    size_t i;
    box[0] = box[2] = INFINITY;
    box[1] = box[3] = -INFINITY;
    for (i = 0; i < n; i++) {
        box[0] = fmin(box[0], xyz[3 * i]);
        box[1] = fmax(box[1], xyz[3 * i]);
        box[2] = fmin(box[2], xyz[3 * i + 1]);
        box[3] = fmax(box[3], xyz[3 * i + 1]);
    }
}

/* Fig. 7: each of PCs 1-4 alone at its extremes (0.5 and 99.5
 * percentiles, so a single spike does not set the range) and two values
 * between, over the neutral face drawn in grey. */
static gelos_status modes_picture(const seg_result *r, gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    size_t nm = sd->n_markers, fd = sd->face_dim, n = sd->n,
           pcs = r->face.n_comp < 4 ? r->face.n_comp : 4;
    double *tmp = NULL, *faces = NULL, *delta = NULL, q[4][4],
           box[4] = {INFINITY, -INFINITY, INFINITY, -INFINITY};
    size_t c, j, i;
    gelos_figure f;
    gelos_status st;
    gelos_rgb grey = {200, 200, 200};

    gelos_figure_init(&f, 1100, 300 * (int)pcs + 40);
    tmp = gelos_mallocarray(n, sizeof *tmp);
    faces = gelos_mallocarray(16 * fd, sizeof *faces);
    delta = gelos_mallocarray(fd, sizeof *delta);
    if (!tmp || !faces || !delta) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto done;
    }
    for (c = 0; c < pcs; c++) {
        double lo, hi;
        for (i = 0; i < n; i++)
            tmp[i] = r->pc[4 * i + c];
        gelos_sort_doubles(tmp, n);
        lo = tmp[(size_t)(0.005 * (double)(n - 1))];
        hi = tmp[(size_t)(0.995 * (double)(n - 1))];
        for (j = 0; j < 4; j++) {
            double s[4] = {0, 0, 0, 0};
            double *fc = faces + (c * 4 + j) * fd;
            q[c][j] = lo + (hi - lo) * (double)j / 3.0;
            s[c] = q[c][j];
            /* only component c: x = mean + s_c v_c */
            for (i = 0; i < fd; i++)
                delta[i] =
                    (r->face.mean[i] + s[c] * r->face.components[c * fd + i]) / r->face.scale[i];
            for (i = 0; i < fd; i++)
                fc[i] = sd->neutral[i] + delta[i];
            {
                double b[4];
                face_box(fc, nm, b);
                box[0] = fmin(box[0], b[0]);
                box[1] = fmax(box[1], b[1]);
                box[2] = fmin(box[2], b[2]);
                box[3] = fmax(box[3], b[3]);
            }
        }
    }
    gelos_fig_suptitle(&f, "Each of the first PCs alone (Fig. 7): 0.5 %, 1/3, 2/3, 99.5 % of its "
                           "range; neutral face in grey");
    for (c = 0; c < pcs; c++)
        for (j = 0; j < 4; j++) {
            char title[96];
            double pad = 0.06 * (box[1] - box[0]);
            gelos_snprintf_c(title, sizeof title, "PC%zu = %.1f", c + 1, q[c][j]);
            gelos_fig_panel(&f, (int)j, (int)c, 4, (int)pcs);
            gelos_fig_axes_blank(&f, box[0] - pad, box[1] + pad, box[2] - pad, box[3] + pad, title,
                                 1);
            gelos_fig_face(&f, sd->neutral, nm, 0, NULL, grey, 2.5, NULL);
            gelos_fig_face_on(&f, faces + (c * 4 + j) * fd, sd->neutral, nm, 3, NULL,
                              gelos_palette(c), 3.5, NULL);
        }
    st = save(&f, r, "face_pc_modes.png", d);
done:
    gelos_figure_free(&f);
    gelos_free(tmp);
    gelos_free(faces);
    gelos_free(delta);
    return st;
}

/* Fig. 8: markers on the neutral face coloured by how much they move with
 * one PC (green: lowest 20 % of the range of stds, blue: middle, red: top
 * 20 %), labelled with round(100 * std). */
static gelos_status markers_picture(const seg_result *r, gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    size_t nm = sd->n_markers, c, i, pcs = r->face.n_comp < 4 ? r->face.n_comp : 4;
    gelos_rgb *col = NULL;
    char **lab = NULL;
    double box[4];
    gelos_figure f;
    gelos_status st;
    static const gelos_rgb green = {30, 170, 60}, blue = {40, 90, 220}, red = {220, 30, 30};

    gelos_figure_init(&f, 1200, 1140);
    col = gelos_calloc(nm, sizeof *col);
    lab = gelos_calloc(nm, sizeof *lab);
    if (!col || !lab) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto done;
    }
    face_box(sd->neutral, nm, box);
    gelos_fig_suptitle(&f, "Marker variability with one PC (Fig. 8): round(100 x std of the "
                           "marker norm); green low, blue middle, red high");
    for (c = 0; c < pcs; c++) {
        double lo = INFINITY, hi = -INFINITY, pad = 0.08 * (box[1] - box[0]);
        char title[64];
        for (i = 0; i < nm; i++) {
            lo = fmin(lo, r->marker_std[c][i]);
            hi = fmax(hi, r->marker_std[c][i]);
        }
        for (i = 0; i < nm; i++) {
            double s = r->marker_std[c][i], rg = hi - lo;
            col[i] = s <= lo + 0.2 * rg ? green : s <= lo + 0.8 * rg ? blue : red;
            gelos_free(lab[i]);
            lab[i] = gelos_asprintf("%.0f", floor(100.0 * s + 0.5));
        }
        snprintf(title, sizeof title, "PC%zu", c + 1);
        gelos_fig_panel(&f, (int)(c % 2), (int)(c / 2), 2, 2);
        gelos_fig_axes_blank(&f, box[0] - pad, box[1] + 2 * pad, box[2] - pad, box[3] + pad, title,
                             1);
        gelos_fig_face(&f, sd->neutral, nm, 3, col, col[0], 6, (const char *const *)lab);
    }
    st = save(&f, r, "face_pc_markers.png", d);
done:
    if (lab)
        for (i = 0; i < nm; i++)
            gelos_free(lab[i]);
    gelos_free(lab);
    gelos_free(col);
    gelos_figure_free(&f);
    return st;
}

/* PC1-PC2 of (a sample of) every frame coloured by class, with the 2-sd
 * ellipse of each GMM component. */
static gelos_status gmm_picture(const seg_result *r, gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    size_t n = sd->n, step = n / 40000 + 1, m = 0, i, k;
    double *x = NULL, *y = NULL, xr[2] = {INFINITY, -INFINITY}, yr[2] = {INFINITY, -INFINITY};
    gelos_rgb *col = NULL;
    gelos_figure f;
    gelos_status st;
    char title[160];
    gelos_figure_init(&f, 1000, 800);
    x = gelos_mallocarray(n / step + 1, sizeof *x);
    y = gelos_mallocarray(n / step + 1, sizeof *y);
    col = gelos_mallocarray(n / step + 1, sizeof *col);
    if (!x || !y || !col) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto done;
    }
    for (i = 0; i < n; i += step) {
        x[m] = r->pc[4 * i];
        y[m] = r->pc[4 * i + 1];
        col[m] = CLS_COL(r->cls[SEG_V_GMM][i]);
        m++;
    }
    {
        /* range: 0.1 .. 99.9 percentiles, so the picture is not all outliers */
        double *t = gelos_mallocarray(m, sizeof *t);
        if (!t) {
            st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
            goto done;
        }
        memcpy(t, x, m * sizeof *t);
        gelos_sort_doubles(t, m);
        xr[0] = t[(size_t)(0.001 * (double)(m - 1))];
        xr[1] = t[(size_t)(0.999 * (double)(m - 1))];
        memcpy(t, y, m * sizeof *t);
        gelos_sort_doubles(t, m);
        yr[0] = t[(size_t)(0.001 * (double)(m - 1))];
        yr[1] = t[(size_t)(0.999 * (double)(m - 1))];
        gelos_free(t);
    }
    if (step > 1)
        snprintf(title, sizeof title,
                 "GMM on face PC1-PC2: %zu frames (every %zuth shown), "
                 "frame-wise classes, 2-sd ellipses",
                 n, step);
    else
        snprintf(title, sizeof title,
                 "GMM on face PC1-PC2: %zu frames, frame-wise classes, "
                 "2-sd ellipses",
                 n);
    {
        double px = 0.05 * (xr[1] - xr[0]), py = 0.05 * (yr[1] - yr[0]);
        gelos_fig_axes(&f, xr[0] - px, xr[1] + px, yr[0] - py, yr[1] + py, "face PC1", "face PC2",
                       title, 0);
    }
    gelos_fig_grid(&f);
    gelos_fig_scatter(&f, x, y, m, col, col[0], 0.5);
    for (k = 0; k < r->gmm.k; k++) {
        const double *S = r->gmm.covs + 4 * k, *mu = r->gmm.means + 2 * k;
        double tr = S[0] + S[3], det = S[0] * S[3] - S[1] * S[2];
        double l1 = tr / 2 + sqrt(fmax(0, tr * tr / 4 - det)),
               l2 = tr / 2 - sqrt(fmax(0, tr * tr / 4 - det));
        double ang = 0.5 * atan2(2 * S[1], S[0] - S[3]), ex[73], ey[73];
        size_t q;
        for (q = 0; q <= 72; q++) {
            double t = 2 * M_PI * (double)q / 72.0;
            double a = 2 * sqrt(fmax(l1, 0)) * cos(t), b = 2 * sqrt(fmax(l2, 0)) * sin(t);
            ex[q] = mu[0] + a * cos(ang) - b * sin(ang);
            ey[q] = mu[1] + a * sin(ang) + b * cos(ang);
        }
        gelos_fig_line(&f, ex, ey, 73, gelos_rgb_make(0, 0, 0), 2);
        gelos_fig_text(&f, mu[0], mu[1], gelos_class_name(r->cls_of[k]), gelos_rgb_make(0, 0, 0),
                       GELOS_TEXT_CENTER | GELOS_TEXT_MIDDLE);
    }
    gelos_fig_cross(&f, r->neutral_pc[0], r->neutral_pc[1], gelos_rgb_make(0, 0, 0), 7);
    {
        const char *names[1] = {"+ neutral face"};
        gelos_rgb cols[1] = {{0, 0, 0}};
        gelos_fig_class_legend(&f, names, cols, 1, GELOS_LEGEND_TOP_RIGHT);
    }
    st = save(&f, r, "gmm_pc12.png", d);
done:
    gelos_free(x);
    gelos_free(y);
    gelos_free(col);
    gelos_figure_free(&f);
    return st;
}

/* Fig. 9: PC1 and PC2 over time with the class bands of the labels, and
 * the truth as a strip at the top when known. Up to four takes: the first
 * A-B-A, the first C-B-C, and the first takes whose sequence is wrong or
 * rare. */
static gelos_status examples_picture(const seg_result *r, gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    size_t pick[4], np = 0, i, fr;
    gelos_figure f;
    gelos_status st;
    int pass;
    for (pass = 0; pass < 4 && np < 4; pass++)
        for (i = 0; i < sd->n_takes && np < 4; i++) {
            const seg_take *t = &r->takes[i];
            int cat = gelos_seq_category(t->seq[r->chosen]), want, q, dup = 0;
            want = pass == 0   ? cat == GELOS_SEQ_ABA
                   : pass == 1 ? cat == GELOS_SEQ_CBC
                   : pass == 2 ? (t->has_truth && !t->correct[r->chosen])
                               : (t->flag_rare || t->flag_uncertain);
            for (q = 0; q < (int)np; q++)
                dup |= pick[q] == i;
            if (want && !dup) {
                pick[np++] = i;
                if (pass < 2)
                    break;
            }
        }
    if (np == 0)
        return GELOS_OK;
    gelos_figure_init(&f, 1200, 330 * (int)np + 40);
    gelos_fig_suptitle(&f, "Segmentation examples (Fig. 9): face PC1 (dark) and PC2 (light) with "
                           "the label classes; truth in the top strip");
    for (i = 0; i < np; i++) {
        size_t a = sd->offset[pick[i]], n = sd->offset[pick[i] + 1] - a, s;
        double rate = sd->rates[pick[i]], lo = INFINITY, hi = -INFINITY;
        double *tx = gelos_mallocarray(n ? n : 1, sizeof *tx),
               *y1 = gelos_mallocarray(n ? n : 1, sizeof *y1),
               *y2 = gelos_mallocarray(n ? n : 1, sizeof *y2);
        char title[512]; /* a name and two sequences (SEG_SEQ_LEN each) */
        const seg_take *t = &r->takes[pick[i]];
        if (!tx || !y1 || !y2) {
            gelos_free(tx);
            gelos_free(y1);
            gelos_free(y2);
            gelos_figure_free(&f);
            return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        }
        for (fr = 0; fr < n; fr++) {
            tx[fr] = (double)fr / rate;
            y1[fr] = r->pc[4 * (a + fr)];
            y2[fr] = r->pc[4 * (a + fr) + 1];
            lo = fmin(lo, fmin(y1[fr], y2[fr]));
            hi = fmax(hi, fmax(y1[fr], y2[fr]));
        }
        if (t->has_truth)
            snprintf(title, sizeof title, "%s: found %s, truth %s", sd->names[pick[i]],
                     t->seq[r->chosen], t->truth_seq);
        else
            snprintf(title, sizeof title, "%s: %s", sd->names[pick[i]], t->seq[r->chosen]);
        gelos_fig_panel(&f, 0, (int)i, 1, (int)np);
        hi += 0.12 * (hi - lo + 1e-9);
        gelos_fig_axes(&f, 0, (double)n / rate, lo, hi, "time (s)", "face PC", title, 0);
        for (s = 0; s < n;) {
            size_t e = s;
            while (e < n && r->cls[r->chosen][a + e] == r->cls[r->chosen][a + s])
                e++;
            gelos_fig_band(&f, (double)s / rate, (double)e / rate,
                           CLS_COL(r->cls[r->chosen][a + s]), 0.35);
            s = e;
        }
        if (r->truth && t->has_truth)
            for (s = 0; s < n;) {
                size_t e = s;
                while (e < n && r->truth[a + e] == r->truth[a + s])
                    e++;
                gelos_fig_rect(&f, (double)s / rate, hi - 0.06 * (hi - lo), (double)e / rate, hi,
                               CLS_COL(r->truth[a + s]), 1.0);
                s = e;
            }
        gelos_fig_line(&f, tx, y2, n, gelos_rgb_make(150, 150, 150), 1);
        gelos_fig_line(&f, tx, y1, n, gelos_rgb_make(30, 30, 30), 1);
        if (i == 0)
            gelos_fig_class_legend(&f, NULL, NULL, 0, GELOS_LEGEND_TOP_LEFT);
        gelos_free(tx);
        gelos_free(y1);
        gelos_free(y2);
    }
    st = save(&f, r, "segmentation_examples.png", d);
    gelos_figure_free(&f);
    return st;
}

gelos_status seg_write_pictures(seg_result *r, gelos_diag *d)
{
    gelos_status st;
    size_t kf = r->face.n_comp < SEG_KMAX_FACE ? r->face.n_comp : SEG_KMAX_FACE;
    if (!r->o->figure_sink)
        return GELOS_OK;
    st = variance_picture(r, &r->face, r->face_rmse, kf, "face", "mm", "face_variance.png", d);
    if (!st)
        st = variance_picture(r, &r->head, r->head_rmse, 6, "head", "mm and deg",
                              "head_variance.png", d);
    if (!st && r->sd->n_markers <= 341)
        st = modes_picture(r, d);
    if (!st && r->sd->n_markers <= 341)
        st = markers_picture(r, d);
    if (!st)
        st = gmm_picture(r, d);
    if (!st)
        st = examples_picture(r, d);
    return st;
}
