/* Reports of the segment stage: the PCA models, report.txt (for a person),
 * report.json (for machines; the same facts) and the test split in the
 * corpus manifest. */
#include <math.h>
#include <string.h>

#include "gelos_json.h"
#include "gelos_manifest.h"
#include "segment_internal.h"

static const char *const variant_name[SEG_N_VARIANTS] = {"gmm", "gmm+min", "viterbi", "viterbi+min",
                                                         "refined"};
static const char *const variant_desc[SEG_N_VARIANTS] = {
    "frame-wise GMM classes (the paper)", "GMM classes + minimum duration (the paper's rule)",
    "Viterbi smoothing (switching penalty)", "Viterbi smoothing + minimum duration",
    "refined GMM (more components, 'near A' naming) + Viterbi (A-C changes dearer) + minimum "
    "duration"};

static double cumvar(const gelos_pca_model *m, size_t k)
{
    double s = 0;
    size_t i;
    for (i = 0; i < k && i < m->n_comp; i++)
        s += m->variance[i];
    return m->total_variance > 0 ? s / m->total_variance : 0;
}

/* ---- report.txt ---------------------------------------------------------------- */

/* The component of each class of the 3-component GMM. */
static void class_components(const seg_result *r, size_t comp[3])
{
    size_t k;
    for (k = 0; k < 3; k++)
        comp[r->cls_of[k]] = k;
}

/* Separation of two classes, in words, by their Bhattacharyya distance
 * D: the densities' overlap coefficient exp(-D) is below 0.14 from D = 2,
 * above 0.6 below D = 0.5. */
static const char *separation_words(double dist)
{
    return !(dist == dist) ? "unknown"
           : dist >= 2.0   ? "well apart"
           : dist >= 0.5   ? "overlapping"
                           : "mixed";
}

/* The three markers PC1 moves most (Fig. 8's column), as "a, b, c". */
static void pc1_markers(const seg_result *r, char *buf, size_t size)
{
    const gelos_corpus_data *sd = r->sd;
    size_t top[3] = {0, 0, 0}, nt = 0, i, q;
    buf[0] = 0;
    if (sd->n_markers > 341)
        return;
    for (i = 0; i < sd->n_markers; i++) {
        for (q = nt < 3 ? nt : 3; q > 0 && r->marker_std[0][top[q - 1]] < r->marker_std[0][i]; q--)
            if (q < 3)
                top[q] = top[q - 1];
        if (q < 3) {
            top[q] = i;
            if (nt < 3)
                nt++;
        }
    }
    for (q = 0; q < nt; q++) {
        size_t used = strlen(buf);
        snprintf(buf + used, size - used, "%s%s", q ? ", " : "", sd->marker_names[top[q]]);
    }
}

/* What the GMM finds in the data, for a person: where the classes lie,
 * how far apart (Bhattacharyya distance), and what that makes of B and C
 * (the paper: B a laugh mode far from neutral, C a neutral with more
 * variance, close to A). */
static void finding(FILE *f, const seg_result *r)
{
    size_t c[3];
    double ab, ac, bc;
    char moves[256];
    class_components(r, c);
    ab = gelos_gmm_bhattacharyya(&r->gmm, c[GELOS_CLASS_A], c[GELOS_CLASS_B]);
    ac = gelos_gmm_bhattacharyya(&r->gmm, c[GELOS_CLASS_A], c[GELOS_CLASS_C]);
    bc = gelos_gmm_bhattacharyya(&r->gmm, c[GELOS_CLASS_B], c[GELOS_CLASS_C]);
    pc1_markers(r, moves, sizeof moves);
    gelos_fprintf_c(
        f,
        "  what it finds: B holds %.1f %% of the frames, centred at PC1 %.1f, PC2 %.1f%s%s%s; "
        "A %.1f %% and C %.1f %% lie nearer the neutral face\n",
        100.0 * r->gmm.weights[c[GELOS_CLASS_B]], r->gmm.means[2 * c[GELOS_CLASS_B]],
        r->gmm.means[2 * c[GELOS_CLASS_B] + 1], moves[0] ? " (PC1 moves mostly " : "", moves,
        moves[0] ? ")" : "", 100.0 * r->gmm.weights[c[GELOS_CLASS_A]],
        100.0 * r->gmm.weights[c[GELOS_CLASS_C]]);
    gelos_fprintf_c(f, "  Bhattacharyya distances: A-B %.2f (%s), C-B %.2f (%s), A-C %.2f (%s)\n",
                    ab, separation_words(ab), bc, separation_words(bc), ac, separation_words(ac));
    if (ab >= 2.0 && bc >= 2.0)
        gelos_fprintf_c(f,
                        "  B is a deformation mode of its own, apart from both neutral classes;");
    else if (ab >= 2.0)
        gelos_fprintf_c(
            f, "  B is apart from A but overlaps C: C also holds intermediate deformations "
               "(onsets and offsets, small expressions);");
    else
        gelos_fprintf_c(
            f, "  no deformation mode stands apart: the classes divide one continuous spread "
               "of expressions, and B need not mean laughter here;");
    if (ac < 0.5 * ab)
        gelos_fprintf_c(f,
                        " C lies much nearer A than B does: a neutral-like class, as the paper's "
                        "shaky neutral\n");
    else
        gelos_fprintf_c(f,
                        " C is about as far from A as B is: not a shaky neutral, an expression of "
                        "its own\n");
}

/* The data: takes, frames, markers, where from. */
static void txt_data(FILE *f, const seg_result *r)
{
    const gelos_corpus_data *sd = r->sd;
    const gelos_segment_opts *o = r->o;
    gelos_fprintf_c(f, "gelos segment report: %s\n\n", r->corpus_dir);
    gelos_fprintf_c(
        f, "data: %zu takes, %zu frames (%.1f min), %zu face markers (%zu dims), from %s/\n",
        sd->n_takes, sd->n, (double)sd->n / r->rate / 60.0, sd->n_markers, sd->face_dim,
        sd->from_clean ? "clean" : "takes");
    if (!sd->from_clean)
        gelos_fprintf_c(f,
                        "  neutral face removed here (per session: a named neutral frame, else the "
                        "median frame); %zu missing face samples interpolated\n",
                        sd->n_filled);
    gelos_fprintf_c(f, "  models fitted on %zu frames%s\n\n", r->n_fit,
                    o->subset ? " (the given subset)" : " (all)");
}

/* PCA of the face and of the head: explained variance and RMSE(k). */
static void txt_pca(FILE *f, const seg_result *r)
{
    const gelos_corpus_data *sd = r->sd;
    size_t k, kf = sd->face_dim < SEG_KMAX_FACE ? sd->face_dim : SEG_KMAX_FACE;
    gelos_fprintf_c(
        f, "PCA of the face (Figs. 4-5): cumulative explained variance and RMSE(k), Eq. (1)\n");
    gelos_fprintf_c(f, "  %3s %10s %10s %10s\n", "k", "var %", "cum %", "RMSE mm");
    gelos_fprintf_c(f, "  %3d %10s %10s %10.4f\n", 0, "", "", r->face_rmse[0]);
    for (k = 1; k <= kf; k++)
        gelos_fprintf_c(f, "  %3zu %10.3f %10.3f %10.4f\n", k,
                        100.0 * r->face.variance[k - 1] / r->face.total_variance,
                        100.0 * cumvar(&r->face, k), r->face_rmse[k]);
    gelos_fprintf_c(f, "  paper: PC1 ~75 %%, 4 PCs 92 %%, 10 PCs > 97 %%\n\n");

    gelos_fprintf_c(f,
                    "PCA of the head (Fig. 6): translations mm, rotations deg x %.4g (range "
                    "normalisation)\n",
                    r->head.scale[3]);
    gelos_fprintf_c(f, "  %3s %10s %10s %10s\n", "k", "var %", "cum %", "RMSE");
    for (k = 1; k <= 6; k++)
        gelos_fprintf_c(f, "  %3zu %10.3f %10.3f %10.4f\n", k,
                        100.0 * r->head.variance[k - 1] / r->head.total_variance,
                        100.0 * cumvar(&r->head, k), r->head_rmse[k]);
    gelos_fprintf_c(f, "  paper: 4 PCs ~99 %%\n\n");
}

/* Per-marker variability with one PC (Fig. 8). */
static void txt_markers(FILE *f, const seg_result *r)
{
    const gelos_corpus_data *sd = r->sd;
    size_t i, k;
    if (sd->n_markers <= 341) {
        gelos_fprintf_c(
            f, "Per-marker variability with one PC (Fig. 8): round(100 * std of the marker's "
               "norm), mm/100\n");
        gelos_fprintf_c(f, "  %-18s %6s %6s %6s %6s\n", "marker", "PC1", "PC2", "PC3", "PC4");
        for (i = 0; i < sd->n_markers; i++) {
            gelos_fprintf_c(f, "  %-18s", sd->marker_names[i]);
            for (k = 0; k < 4 && k < r->face.n_comp; k++)
                gelos_fprintf_c(f, " %6.0f", floor(100.0 * r->marker_std[k][i] + 0.5));
            fputc('\n', f);
        }
        fputc('\n', f);
    }
}

/* The GMM and its classes (and the refined GMM). */
static void txt_gmm(FILE *f, const seg_result *r)
{
    const gelos_segment_opts *o = r->o;
    size_t k;
    static const char *const cls = "ABC";
    gelos_fprintf_c(f,
                    "GMM on face PC1-PC2 (%zu frames): %zu full-covariance components, k-means++, "
                    "%u restarts, tol %g\n",
                    r->n_fit, r->gmm.k, o->gmm.n_init, o->gmm.tol);
    gelos_fprintf_c(f, "  kept restart %u: mean log-likelihood %.6f after %u EM iterations (%s)\n",
                    r->gmm.best_init + 1, r->gmm.lower_bound, r->gmm.n_iter,
                    r->gmm.converged ? "converged" : "not converged");
    gelos_fprintf_c(f, "  neutral face at PC1 %.3f, PC2 %.3f\n", r->neutral_pc[0],
                    r->neutral_pc[1]);
    gelos_fprintf_c(f, "  %5s %6s %8s %10s %10s %10s %10s %10s\n", "comp", "class", "weight",
                    "mean PC1", "mean PC2", "sd PC1", "sd PC2", "corr");
    for (k = 0; k < r->gmm.k; k++) {
        const double *S = r->gmm.covs + k * 4;
        gelos_fprintf_c(f, "  %5zu %6c %8.4f %10.3f %10.3f %10.3f %10.3f %10.3f\n", k + 1,
                        cls[r->cls_of[k]], r->gmm.weights[k], r->gmm.means[2 * k],
                        r->gmm.means[2 * k + 1], sqrt(S[0]), sqrt(S[3]), S[1] / sqrt(S[0] * S[3]));
    }
    gelos_fprintf_c(f,
                    "  classes: B = the component furthest from the neutral face; of the others, A "
                    "= the smaller covariance determinant, C = the larger\n");
    if (r->gmm.k == 3)
        finding(f, r);
    if (r->gmm_refined.k) {
        gelos_fprintf_c(
            f,
            "  refined GMM (%zu components, same restarts): A = smallest determinant, C = "
            "components whose 2.5-sd ellipse holds A's mean, B = the rest\n",
            r->gmm_refined.k);
        for (k = 0; k < r->gmm_refined.k; k++) {
            const double *S = r->gmm_refined.covs + k * 4;
            gelos_fprintf_c(f, "  %5zu %6c %8.4f %10.3f %10.3f %10.3f %10.3f %10.3f\n", k + 1,
                            cls[r->cls_refined[k]], r->gmm_refined.weights[k],
                            r->gmm_refined.means[2 * k], r->gmm_refined.means[2 * k + 1],
                            sqrt(S[0]), sqrt(S[3]), S[1] / sqrt(S[0] * S[3]));
        }
    }
    fputc('\n', f);
}

/* The labelling variant and the sequences found (Table 2). */
static void txt_sequences(FILE *f, const seg_result *r)
{
    const gelos_corpus_data *sd = r->sd;
    const gelos_segment_opts *o = r->o;
    size_t k;
    gelos_fprintf_c(f,
                    "Labelling: %s; minimum class duration %.3g s (%zu frames); switching penalty "
                    "%.3g nats%s",
                    variant_desc[r->chosen], o->min_duration, r->min_frames, o->switch_penalty,
                    r->chosen == SEG_V_REFINED ? "" : "\n");
    if (r->chosen == SEG_V_REFINED)
        gelos_fprintf_c(
            f, ", %.3g between A and C (both neutral: a stretch between laughs keeps one)\n",
            o->neutral_penalty);
    gelos_fprintf_c(f, "  labels/<utt>.face.lab hold variant '%s'\n\n", variant_name[r->chosen]);

    gelos_fprintf_c(f, "Sequences (Table 2 analogue, variant '%s'):\n", variant_name[r->chosen]);
    {
        static const size_t paper[GELOS_N_SEQ] = {36, 124, 21, 23, 46};
        gelos_fprintf_c(f, "  %-8s %6s %8s\n", "sequence", "takes", "paper");
        for (k = 0; k < GELOS_N_SEQ; k++)
            gelos_fprintf_c(f, "  %-8s %6zu %8zu\n", gelos_seq_category_name((int)k),
                            r->seq_count[k], paper[k]);
        gelos_fprintf_c(f, "  %-8s %6zu %8d\n", "total", sd->n_takes, 250);
    }
    gelos_fprintf_c(f, "  every sequence found:");
    for (k = 0; k < r->n_distinct; k++)
        gelos_fprintf_c(f, "%s %s %zu", k ? "," : "", r->distinct[k].seq, r->distinct[k].count);
    gelos_fprintf_c(f, "\n\n");
}

/* Scores against the ground truth, when given. */
static void txt_truth(FILE *f, const seg_result *r)
{
    const gelos_corpus_data *sd = r->sd;
    const gelos_segment_opts *o = r->o;
    size_t i, k, v;
    static const char *const cls = "ABC";
    if (r->n_truth_takes) {
        gelos_fprintf_c(f, "Against the ground truth in %s (%zu takes, %zu frames):\n",
                        o->truth_dir, r->n_truth_takes, r->score[0].n_frames);
        gelos_fprintf_c(f, "  %-12s %16s %20s  %s\n", "variant", "frame agreement",
                        "right sequence", "");
        for (v = 0; v < SEG_N_VARIANTS; v++)
            gelos_fprintf_c(f, "  %-12s %15.2f%% %11zu = %5.1f%%  %s%s\n", variant_name[v],
                            100.0 * r->score[v].frame_agreement, r->score[v].n_seq_correct,
                            100.0 * r->score[v].sequence_accuracy, variant_desc[v],
                            (int)v == r->chosen ? " [labels]" : "");
        gelos_fprintf_c(f, "  paper: 92 %% of files right, 94.8 %% with a minimum class length\n");
        {
            const gelos_segment_score_result *s = &r->score[r->chosen];
            gelos_fprintf_c(f, "  confusion of '%s' (rows truth, columns found, frames):\n",
                            variant_name[r->chosen]);
            gelos_fprintf_c(f, "  %6s %10s %10s %10s\n", "", "A", "B", "C");
            for (k = 0; k < 3; k++)
                gelos_fprintf_c(f, "  %6c %10zu %10zu %10zu\n", cls[k], s->confusion[k][0],
                                s->confusion[k][1], s->confusion[k][2]);
        }
        gelos_fprintf_c(f, "  takes with a wrong sequence ('%s'):\n", variant_name[r->chosen]);
        for (i = 0; i < sd->n_takes; i++) {
            const seg_take *t = &r->takes[i];
            if (t->has_truth && !t->correct[r->chosen])
                gelos_fprintf_c(f, "    %-12s truth %-12s found %s\n", sd->names[i], t->truth_seq,
                                t->seq[r->chosen]);
        }
        fputc('\n', f);
    }
}

/* The takes flagged for review. */
static void txt_flagged(FILE *f, const seg_result *r)
{
    const gelos_corpus_data *sd = r->sd;
    const gelos_segment_opts *o = r->o;
    size_t i;
    gelos_fprintf_c(
        f,
        "Flagged for review: %zu takes (unusual: a sequence other than one neutral class "
        "alternating with B, seen fewer than %zu times; A/C unsure: an A or C run whose "
        "mean log-likelihood ratio of A to C is below %.3g nats per frame)\n",
        r->n_flagged, o->rare_count, o->flag_margin);
    gelos_fprintf_c(f,
                    "  take         sequence       why                  A/C margin  frames below "
                    "posterior %.2f\n",
                    o->uncertain_posterior);
    for (i = 0; i < sd->n_takes; i++) {
        const seg_take *t = &r->takes[i];
        char why[64];
        if (!t->flag_rare && !t->flag_uncertain)
            continue;
        snprintf(why, sizeof why, "%s%s%s", t->flag_rare ? "unusual" : "",
                 t->flag_rare && t->flag_uncertain ? ", " : "",
                 t->flag_uncertain ? "A/C unsure" : "");
        gelos_fprintf_c(f, "  %-12s %-14s %-20s ", sd->names[i], t->seq[r->chosen], why);
        if (isfinite(t->neutral_margin))
            gelos_fprintf_c(f, "%10.2f", t->neutral_margin);
        else
            gelos_fprintf_c(f, "%10s", "-");
        gelos_fprintf_c(f, "  %5.0f %%", 100.0 * t->uncertain);
        if (t->has_truth && !t->correct[r->chosen])
            gelos_fprintf_c(f, "  wrong: truth %s", t->truth_seq);
        fputc('\n', f);
    }
    if (r->n_truth_takes) {
        size_t wrong = 0, caught = 0;
        for (i = 0; i < sd->n_takes; i++) {
            const seg_take *t = &r->takes[i];
            if (!t->has_truth || t->correct[r->chosen])
                continue;
            wrong++;
            caught += t->flag_rare || t->flag_uncertain;
        }
        gelos_fprintf_c(
            f, "  against the truth: %zu of the %zu takes with a wrong sequence are flagged\n",
            caught, wrong);
    }
    fputc('\n', f);
}

/* The test split, the pictures and the time taken. */
static void txt_split(FILE *f, const seg_result *r)
{
    const gelos_corpus_data *sd = r->sd;
    const gelos_segment_opts *o = r->o;
    size_t i;
    gelos_fprintf_c(f,
                    "Test split (\"test_split\" in manifest.json): %zu takes drawn with seed %llu "
                    "among the A-B-A and C-B-C takes:\n ",
                    r->n_test, (unsigned long long)o->split_seed);
    for (i = 0; i < sd->n_takes; i++)
        if (r->takes[i].test)
            gelos_fprintf_c(f, " %s", sd->names[i]);
    gelos_fprintf_c(f, "\n\n");
    if (o->pictures && o->figure_sink)
        gelos_fprintf_c(f,
                        "Pictures: face_variance.png (Figs. 4-5), head_variance.png (Fig. 6), "
                        "face_pc_modes.png (Fig. 7), face_pc_markers.png (Fig. 8), gmm_pc12.png, "
                        "segmentation_examples.png (Fig. 9)\n");
    gelos_fprintf_c(f, "Time: load %.2f s, PCA %.2f s, GMM %.2f s, labels %.2f s\n", r->seconds[0],
                    r->seconds[1], r->seconds[2], r->seconds[3]);
}

static void txt_report(FILE *f, const seg_result *r)
{
    txt_data(f, r);
    txt_pca(f, r);
    txt_markers(f, r);
    txt_gmm(f, r);
    txt_sequences(f, r);
    txt_truth(f, r);
    txt_flagged(f, r);
    txt_split(f, r);
}

/* ---- report.json ------------------------------------------------------------- */

static void json_pca(gelos_json *j, const char *key, const gelos_pca_model *m, const double *rmse,
                     size_t kmax)
{
    size_t k;
    gelos_json_begin_object(j, key);
    gelos_json_int(j, "dim", (long long)m->dim);
    gelos_json_int(j, "frames", (long long)m->n_frames);
    gelos_json_num(j, "total_variance", m->total_variance);
    gelos_json_begin_array(j, "variance");
    for (k = 0; k < m->n_comp; k++)
        gelos_json_num(j, NULL, m->variance[k]);
    gelos_json_end_array(j);
    gelos_json_begin_array(j, "explained_variance_ratio");
    for (k = 0; k < m->n_comp; k++)
        gelos_json_num(j, NULL, m->variance[k] / m->total_variance);
    gelos_json_end_array(j);
    gelos_json_begin_array(j, "cumulative");
    for (k = 1; k <= m->n_comp; k++)
        gelos_json_num(j, NULL, cumvar(m, k));
    gelos_json_end_array(j);
    gelos_json_begin_array(j, "rmse");
    for (k = 0; k <= kmax; k++)
        gelos_json_num(j, NULL, rmse[k]);
    gelos_json_end_array(j);
    gelos_json_begin_array(j, "scale");
    for (k = 0; k < m->dim; k++)
        gelos_json_num(j, NULL, m->scale[k]);
    gelos_json_end_array(j);
    gelos_json_end_object(j);
}

/* report.json's "gmm" object: the fit's settings and outcome, the
 * distances between the classes' components and each cluster. */
static void json_gmm(gelos_json *j, const seg_result *r)
{
    const gelos_segment_opts *o = r->o;
    size_t i, k;
    gelos_json_begin_object(j, "gmm");
    gelos_json_int(j, "components", (long long)r->gmm.k);
    gelos_json_int(j, "restarts", (long long)o->gmm.n_init);
    gelos_json_num(j, "tol", o->gmm.tol);
    gelos_json_int(j, "seed", (long long)o->gmm.seed);
    gelos_json_int(j, "kept_restart", (long long)r->gmm.best_init);
    gelos_json_num(j, "lower_bound", r->gmm.lower_bound);
    gelos_json_int(j, "iterations", (long long)r->gmm.n_iter);
    gelos_json_bool(j, "converged", r->gmm.converged);
    if (r->gmm.k == 3) {
        size_t c[3];
        class_components(r, c);
        gelos_json_begin_object(j, "bhattacharyya");
        gelos_json_num(j, "A-B", gelos_gmm_bhattacharyya(&r->gmm, c[0], c[1]));
        gelos_json_num(j, "C-B", gelos_gmm_bhattacharyya(&r->gmm, c[2], c[1]));
        gelos_json_num(j, "A-C", gelos_gmm_bhattacharyya(&r->gmm, c[0], c[2]));
        gelos_json_end_object(j);
    }
    gelos_json_begin_array(j, "neutral_pc12");
    gelos_json_num(j, NULL, r->neutral_pc[0]);
    gelos_json_num(j, NULL, r->neutral_pc[1]);
    gelos_json_end_array(j);
    gelos_json_begin_array(j, "clusters");
    for (k = 0; k < r->gmm.k; k++) {
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "class", gelos_class_name(r->cls_of[k]));
        gelos_json_num(j, "weight", r->gmm.weights[k]);
        gelos_json_begin_array(j, "mean");
        gelos_json_num(j, NULL, r->gmm.means[2 * k]);
        gelos_json_num(j, NULL, r->gmm.means[2 * k + 1]);
        gelos_json_end_array(j);
        gelos_json_begin_array(j, "covariance");
        for (i = 0; i < 4; i++)
            gelos_json_num(j, NULL, r->gmm.covs[4 * k + i]);
        gelos_json_end_array(j);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
    gelos_json_end_object(j);
}

/* report.json's "truth" object, when there were truth takes to score
 * against: each variant's agreement with them. */
static void json_truth(gelos_json *j, const seg_result *r)
{
    size_t v;
    if (!r->n_truth_takes)
        return;
    gelos_json_begin_object(j, "truth");
    gelos_json_str(j, "dir", r->o->truth_dir);
    gelos_json_int(j, "takes", (long long)r->n_truth_takes);
    gelos_json_begin_object(j, "variants");
    for (v = 0; v < SEG_N_VARIANTS; v++) {
        gelos_json_begin_object(j, variant_name[v]);
        gelos_json_num(j, "frame_agreement", r->score[v].frame_agreement);
        gelos_json_num(j, "sequence_accuracy", r->score[v].sequence_accuracy);
        gelos_json_int(j, "sequences_right", (long long)r->score[v].n_seq_correct);
        gelos_json_end_object(j);
    }
    gelos_json_end_object(j);
    gelos_json_end_object(j);
}

/* report.json's "takes" array: per take its sequence in each variant, its
 * truth when known, and why it was flagged. */
static void json_takes(gelos_json *j, const seg_result *r)
{
    const gelos_corpus_data *sd = r->sd;
    size_t i, v;
    gelos_json_begin_array(j, "takes");
    for (i = 0; i < sd->n_takes; i++) {
        const seg_take *t = &r->takes[i];
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "name", sd->names[i]);
        gelos_json_int(j, "frames", (long long)(sd->offset[i + 1] - sd->offset[i]));
        gelos_json_str(j, "sequence", t->seq[r->chosen]);
        gelos_json_begin_object(j, "variants");
        for (v = 0; v < SEG_N_VARIANTS; v++)
            gelos_json_str(j, variant_name[v], t->seq[v]);
        gelos_json_end_object(j);
        if (t->has_truth)
            gelos_json_str(j, "truth", t->truth_seq);
        gelos_json_numf(j, "uncertain_frames", t->uncertain, 4);
        gelos_json_numf(j, "mean_posterior", t->mean_post, 4);
        gelos_json_numf(j, "neutral_margin", t->neutral_margin, 4);
        gelos_json_bool(j, "flag_rare", t->flag_rare);
        gelos_json_bool(j, "flag_uncertain", t->flag_uncertain);
        gelos_json_bool(j, "test", t->test);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
}

static void json_report(FILE *f, const seg_result *r)
{
    const gelos_corpus_data *sd = r->sd;
    const gelos_segment_opts *o = r->o;
    gelos_json j;
    size_t i, k, kf = sd->face_dim < SEG_KMAX_FACE ? sd->face_dim : SEG_KMAX_FACE;

    gelos_json_init(&j, f, 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "generator", "gelos " GELOS_VERSION_STRING);
    gelos_json_str(&j, "stage", "segment");
    gelos_json_str(&j, "corpus", r->corpus_dir);
    gelos_json_str(&j, "source", sd->from_clean ? "clean" : "takes");
    gelos_json_int(&j, "takes", (long long)sd->n_takes);
    gelos_json_int(&j, "frames", (long long)sd->n);
    gelos_json_int(&j, "fit_frames", (long long)r->n_fit);
    gelos_json_int(&j, "face_markers", (long long)sd->n_markers);
    gelos_json_int(&j, "filled_samples", (long long)sd->n_filled);
    json_pca(&j, "pca_face", &r->face, r->face_rmse, kf);
    json_pca(&j, "pca_head", &r->head, r->head_rmse, 6);
    if (sd->n_markers <= 341) {
        gelos_json_begin_array(&j, "marker_std");
        for (i = 0; i < sd->n_markers; i++) {
            gelos_json_begin_object(&j, NULL);
            gelos_json_str(&j, "marker", sd->marker_names[i]);
            gelos_json_begin_array(&j, "pc1_4");
            for (k = 0; k < 4 && k < r->face.n_comp; k++)
                gelos_json_num(&j, NULL, r->marker_std[k][i]);
            gelos_json_end_array(&j);
            gelos_json_end_object(&j);
        }
        gelos_json_end_array(&j);
    }
    json_gmm(&j, r);

    gelos_json_begin_object(&j, "labels");
    gelos_json_str(&j, "variant", variant_name[r->chosen]);
    gelos_json_num(&j, "min_duration_s", o->min_duration);
    gelos_json_num(&j, "switch_penalty", o->switch_penalty);
    gelos_json_num(&j, "neutral_penalty", o->neutral_penalty);
    gelos_json_end_object(&j);

    gelos_json_begin_object(&j, "sequences");
    for (k = 0; k < GELOS_N_SEQ; k++)
        gelos_json_int(&j, gelos_seq_category_name((int)k), (long long)r->seq_count[k]);
    gelos_json_end_object(&j);
    gelos_json_begin_object(&j, "distinct_sequences");
    for (k = 0; k < r->n_distinct; k++)
        gelos_json_int(&j, r->distinct[k].seq, (long long)r->distinct[k].count);
    gelos_json_end_object(&j);
    json_truth(&j, r);
    json_takes(&j, r);
    gelos_json_begin_object(&j, "seconds");
    gelos_json_numf(&j, "load", r->seconds[0], 4);
    gelos_json_numf(&j, "pca", r->seconds[1], 4);
    gelos_json_numf(&j, "gmm", r->seconds[2], 4);
    gelos_json_numf(&j, "labels", r->seconds[3], 4);
    gelos_json_end_object(&j);
    gelos_json_end_object(&j);
    fputc('\n', f);
}

/* The test split into the corpus manifest. */
static gelos_status record_split(const seg_result *r, gelos_diag *d)
{
    const gelos_corpus_data *sd = r->sd;
    gelos_split sp;
    gelos_diag md;
    gelos_status st;
    size_t i;
    memset(&sp, 0, sizeof sp);
    sp.seed = r->o->split_seed;
    sp.stage = (char *)"segment";
    sp.drawn_from = (char *)"takes segmented as A-B-A or C-B-C";
    sp.test = gelos_mallocarray(sd->n_takes + 1, sizeof *sp.test);
    sp.train = gelos_mallocarray(sd->n_takes + 1, sizeof *sp.train);
    if (!sp.test || !sp.train) {
        gelos_free(sp.test);
        gelos_free(sp.train);
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    }
    for (i = 0; i < sd->n_takes; i++) {
        if (r->takes[i].test)
            sp.test[sp.n_test++] = sd->names[i];
        else
            sp.train[sp.n_train++] = sd->names[i];
    }
    gelos_diag_init(&md);
    st = gelos_manifest_set_split(r->corpus_dir, &sp, &md);
    gelos_free(sp.test); /* the names are borrowed */
    gelos_free(sp.train);
    if (st == GELOS_ERR_NOT_FOUND) {
        gelos_diag_warn(d, "%s/manifest.json: no manifest, so the test split is not recorded",
                        r->corpus_dir);
        return GELOS_OK;
    }
    if (st && d)
        *d = md;
    return st;
}

typedef void (*writer_fn)(FILE *f, const seg_result *r);

static gelos_status write_with(const seg_result *r, const char *name, writer_fn fn, gelos_diag *d)
{
    gelos_afile *af;
    gelos_status st;
    char *path = gelos_asprintf("%s/%s", r->out_dir, name);
    if (!path)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    st = gelos_afile_open(&af, path, d);
    if (!st) {
        fn(gelos_afile_stream(af), r);
        st = gelos_afile_commit(af, d);
    }
    gelos_free(path);
    return st;
}

gelos_status seg_write_reports(seg_result *r, gelos_diag *d)
{
    gelos_status st;
    char *p = gelos_asprintf("%s/pca_face.txt", r->out_dir);
    char *q = gelos_asprintf("%s/pca_head.txt", r->out_dir);
    if (!p || !q) {
        gelos_free(p);
        gelos_free(q);
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    }
    st = gelos_pca_model_write_path(p, &r->face, d);
    if (!st)
        st = gelos_pca_model_write_path(q, &r->head, d);
    gelos_free(p);
    gelos_free(q);
    if (!st)
        st = write_with(r, "report.txt", txt_report, d);
    if (!st)
        st = write_with(r, "report.json", json_report, d);
    if (!st)
        st = record_split(r, d);
    return st;
}

/* ---- provenance (io/gelos_provenance.h) ------------------------------------ */

gelos_status seg_prov_begin(seg_result *r, gelos_prov **p, gelos_diag *d)
{
    const gelos_segment_opts *o = r->o;
    const gelos_corpus_data *sd = r->sd;
    gelos_status st;
    size_t i;
    /* what changes the labels, the split and the reports; not the threads */
    char *text = gelos_asprintf(
        "source=%d gmm.k=%zu gmm.n_init=%u gmm.max_iter=%u gmm.tol=%.17g gmm.reg_covar=%.17g "
        "gmm.seed=%llu smoothing=%d switch_penalty=%.17g neutral_penalty=%.17g "
        "min_duration=%.17g refine_k=%zu rare_count=%zu flag_margin=%.17g "
        "uncertain_posterior=%.17g n_test=%zu split_seed=%llu subset=%zu",
        (int)o->source, o->gmm.k, o->gmm.n_init, o->gmm.max_iter, o->gmm.tol, o->gmm.reg_covar,
        (unsigned long long)o->gmm.seed, (int)o->smoothing, o->switch_penalty, o->neutral_penalty,
        o->min_duration, o->refine_k, o->rare_count, o->flag_margin, o->uncertain_posterior,
        o->n_test, (unsigned long long)o->split_seed, o->subset ? o->n_subset : 0);
    for (i = 0; text && o->subset && i < o->n_subset; i++) {
        char *t = gelos_asprintf("%s%s%s", text, i ? "," : ":", o->subset[i]);
        gelos_free(text);
        text = t;
    }
    if (!text)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, r->corpus_dir, 0, 0, -1, "out of memory");
    st = gelos_prov_begin_takes(r->corpus_dir, "segment", text, sd->from_clean ? "clean" : "takes",
                                sd->names, sd->n_takes, p, d);
    gelos_free(text);
    return st;
}

gelos_status seg_prov_commit(seg_result *r, gelos_prov *p, gelos_diag *d)
{
    /* labels/ holds the takes read and nothing else */
    char *dir = gelos_asprintf("%s/labels", r->out_dir);
    gelos_status st =
        dir ? gelos_prov_prune(dir, ".face.lab", (const char *const *)r->sd->names, r->sd->n_takes,
                               d)
            : gelos_diag_set(d, GELOS_ERR_NOMEM, r->out_dir, 0, 0, -1, "out of memory");
    gelos_free(dir);
    if (st) {
        gelos_prov_free(p);
        return st;
    }
    return gelos_prov_commit(p, d);
}
