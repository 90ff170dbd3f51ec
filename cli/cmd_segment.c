/* gelos segment: PCA of face and head, GMM segmentation, sequence
 * statistics and the test split of a corpus. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_render.h"
#include "gelos_hts.h"
#include "gelos_json.h"
#include "gelos_segment.h"
#include "gelos_text.h"

const cli_cmd cli_cmd_segment = {
    "segment",
    "segment [options] CORPUS",
    "PCA of face and head, GMM segmentation into A/B/C, sequence statistics",
    "Reads CORPUS/clean/ (or CORPUS/takes/, removing a per-session neutral face)\n"
    "and writes CORPUS/segment/: pca_face.txt, pca_head.txt, labels/<utt>.face.lab,\n"
    "report.txt, report.json and pictures; the test split goes into\n"
    "CORPUS/manifest.json (\"test_split\"). The GMM (3 full-covariance\n"
    "components, k-means++ restarts) runs on face PC1-PC2 of every frame; its\n"
    "classes are named A (neutral), B (laugh), C (shaky neutral), smoothed over\n"
    "time with a switching penalty and held for a minimum duration.\n"
    "With --truth DIR the labels are scored against DIR/<utt>.face.lab for all four\n"
    "variants (frame-wise GMM, + minimum duration, Viterbi, Viterbi + minimum) and\n"
    "the refined model (default): a 4-component GMM on the same PC1-PC2, named by\n"
    "the 'near A' rule (C = components around A's mean), Viterbi (a change between\n"
    "A and C costs --neutral-penalty), minimum duration. Takes are flagged for\n"
    "review when their sequence is unusual or an A/C run is unsure.",
    cmd_segment,
};

/* Take names from a file, one per line ('#' comments, blanks ignored):
 * io's list reader, its comment lines dropped. */
static int read_subset(const char *path, char ***names, size_t *n)
{
    gelos_diag d;
    size_t i, kept = 0;
    gelos_diag_init(&d);
    if (gelos_hts_list_read_path(path, names, n, &d)) {
        cli_report("segment", d.status, &d);
        return CLI_FAILED;
    }
    for (i = 0; i < *n; i++) {
        if ((*names)[i][0] == '#')
            gelos_free((*names)[i]);
        else
            (*names)[kept++] = (*names)[i];
    }
    *n = kept;
    return 0;
}

static void print_json(const char *corpus, const gelos_segment_opts *o,
                       const gelos_segment_summary *s)
{
    gelos_json j;
    size_t k;
    gelos_json_init(&j, stdout, 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "corpus", corpus);
    gelos_json_int(&j, "takes", (long long)s->n_takes);
    gelos_json_int(&j, "frames", (long long)s->n_frames);
    gelos_json_int(&j, "face_dims", (long long)s->face_dim);
    gelos_json_begin_array(&j, "face_cumulative_variance");
    for (k = 0; k < 10; k++)
        gelos_json_num(&j, NULL, s->face_cumvar[k]);
    gelos_json_end_array(&j);
    gelos_json_begin_array(&j, "head_cumulative_variance");
    for (k = 0; k < 6; k++)
        gelos_json_num(&j, NULL, s->head_cumvar[k]);
    gelos_json_end_array(&j);
    gelos_json_num(&j, "head_rotation_scale", s->head_rot_scale);
    gelos_json_num(&j, "gmm_lower_bound", s->gmm_lower_bound);
    gelos_json_begin_object(&j, "sequences");
    for (k = 0; k < GELOS_N_SEQ; k++)
        gelos_json_int(&j, gelos_seq_category_name((int)k), (long long)s->seq_count[k]);
    gelos_json_end_object(&j);
    gelos_json_int(&j, "flagged", (long long)s->n_flagged);
    gelos_json_int(&j, "test_takes", (long long)s->n_test);
    gelos_json_str(&j, "labels_variant", s->variants[s->chosen_variant].name);
    if (s->scored) {
        gelos_json_begin_object(&j, "truth");
        gelos_json_str(&j, "dir", o->truth_dir);
        for (k = 0; k < 5; k++) {
            gelos_json_begin_object(&j, s->variants[k].name);
            gelos_json_num(&j, "frame_agreement", s->variants[k].frame_agreement);
            gelos_json_num(&j, "sequence_accuracy", s->variants[k].sequence_accuracy);
            gelos_json_int(&j, "sequences_right", (long long)s->variants[k].n_seq_correct);
            gelos_json_end_object(&j);
        }
        gelos_json_end_object(&j);
    }
    gelos_json_int(&j, "gmm_iterations", (long long)s->gmm_all_iter);
    gelos_json_int(&j, "refine_iterations", (long long)s->refine_all_iter);
    gelos_json_begin_object(&j, "seconds");
    gelos_json_numf(&j, "load", s->seconds_load, 4);
    gelos_json_numf(&j, "pca", s->seconds_pca, 4);
    gelos_json_numf(&j, "gmm", s->seconds_gmm, 4);
    gelos_json_numf(&j, "labels", s->seconds_label, 4);
    gelos_json_numf(&j, "refine", s->seconds_refine, 4);
    gelos_json_numf(&j, "report", s->seconds_report, 4);
    gelos_json_end_object(&j);
    gelos_json_end_object(&j);
    gelos_json_finish(&j);
    fputc('\n', stdout);
}

/* Shared with the demo and the pipeline: prints the Table 2 analogue.
 * Returns a CLI exit code. */
static int run_segment(const char *cmd, const char *corpus, const gelos_segment_opts *o, int json,
                       int quiet)
{
    gelos_segment_summary s;
    gelos_segment_opts so = *o;
    gelos_diag d;
    gelos_status st;
    cli_progress pr;
    size_t k;
    static const size_t paper[GELOS_N_SEQ] = {36, 124, 21, 23, 46};
    gelos_diag_init(&d);
    cli_progress_init(&pr);
    /* the stage describes its pictures; render draws them */
    if (!so.figure_sink)
        so.figure_sink = gelos_figure_sink_png;
    st = gelos_segment_corpus(corpus, &so, cli_progress_cb, &pr, &s, &d);
    cli_progress_end(&pr);
    if (st) {
        cli_report(cmd, st, &d);
        return CLI_FAILED;
    }
    cli_print_warnings(cmd, &d);
    if (json) {
        print_json(corpus, o, &s);
        return CLI_OK;
    }
    if (quiet)
        return CLI_OK;
    printf("segment: %zu takes, %zu frames; face PCA %zu dims: PC1 %.1f %%, 4 PCs %.1f %%, "
           "10 PCs %.1f %%; head 4 PCs %.1f %%\n",
           s.n_takes, s.n_frames, s.face_dim, 100 * s.face_cumvar[0], 100 * s.face_cumvar[3],
           100 * s.face_cumvar[9], 100 * s.head_cumvar[3]);
    printf("  sequences (labels: %s)   takes   paper\n", s.variants[s.chosen_variant].name);
    for (k = 0; k < GELOS_N_SEQ; k++)
        printf("    %-8s %20zu %7zu\n", gelos_seq_category_name((int)k), s.seq_count[k], paper[k]);
    printf("    %-8s %20zu %7d\n", "total", s.n_takes, 250);
    printf("  flagged for review: %zu takes; test split: %zu takes\n", s.n_flagged, s.n_test);
    if (s.scored) {
        printf("  against the truth in %s:\n", o->truth_dir);
        for (k = 0; k < 5; k++)
            printf("    %-12s frames %6.2f %%   right sequence %6.2f %% (%zu)%s\n",
                   s.variants[k].name, 100 * s.variants[k].frame_agreement,
                   100 * s.variants[k].sequence_accuracy, s.variants[k].n_seq_correct,
                   (int)k == s.chosen_variant ? "  <- labels" : "");
    }
    printf("  report:   %s/segment/report.txt\n  labels:   %s/segment/labels/\n"
           "  models:   %s/segment/pca_face.txt, pca_head.txt\n",
           corpus, corpus, corpus);
    return CLI_OK;
}

int cmd_segment(int argc, char **argv)
{
    cli_opt opts[] = {
        {"truth", 't', "DIR", "score the labels against DIR/<utt>.face.lab", NULL, NULL, 0},
        {"json", 0, NULL, "print the summary as JSON", NULL, NULL, 0},
        {"source", 0, "WHICH", "'auto', 'clean' or 'takes'", "auto", NULL, 0},
        {"fit-on", 0, "FILE", "fit PCA and GMM on the takes named in FILE (one a line)", NULL, NULL,
         0},
        {"smoothing", 0, "WHICH",
         "'refined', 'viterbi' or 'none' (frame-wise GMM classes, as the paper)", "refined", NULL,
         0},
        {"penalty", 0, "NATS", "Viterbi cost of a class change", "300", NULL, 0},
        {"neutral-penalty", 0, "NATS", "refined labels: cost of a change between A and C", "3000",
         NULL, 0},
        {"min-duration", 0, "SEC", "minimum class duration (0: none)", "0.3", NULL, 0},
        {"refine-k", 0, "N", "components of the refined GMM (2..64)", "4", NULL, 0},
        {"restarts", 0, "N", "GMM k-means++ restarts", "10", NULL, 0},
        {"tol", 0, "X", "EM stops when the mean log-likelihood gains less", "1e-6", NULL, 0},
        {"seed", 's', "N", "GMM random seed", "1", NULL, 0},
        {"test-takes", 0, "N", "takes of the test split", "19", NULL, 0},
        {"split-seed", 0, "N", "seed of the test split", "1", NULL, 0},
        {"no-pictures", 0, NULL, "do not draw the PNG pictures", NULL, NULL, 0},
        {"dump", 0, "DIR",
         "write the matrices (face, head, PC1-2, GMM components) and the PCA and GMM fits", NULL,
         NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[1];
    int n_pos, r;
    unsigned long long u;
    gelos_segment_opts o;
    char **subset = NULL;
    size_t n_subset = 0, i;
    const char *v;

    r = cli_parse(&cli_cmd_segment, opts, argc, argv, pos, 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos != 1)
        return cli_usage_error(&cli_cmd_segment, "expected one corpus folder");
    gelos_segment_opts_default(&o);
    v = cli_get(opts, "source");
    if (strcmp(v, "auto") == 0)
        o.source = GELOS_CORPUS_SOURCE_AUTO;
    else if (strcmp(v, "clean") == 0)
        o.source = GELOS_CORPUS_SOURCE_CLEAN;
    else if (strcmp(v, "takes") == 0)
        o.source = GELOS_CORPUS_SOURCE_TAKES;
    else
        return cli_usage_error(&cli_cmd_segment, "--source: expected auto, clean or takes");
    v = cli_get(opts, "smoothing");
    if (strcmp(v, "refined") == 0)
        o.smoothing = GELOS_SMOOTH_REFINED;
    else if (strcmp(v, "viterbi") == 0)
        o.smoothing = GELOS_SMOOTH_VITERBI;
    else if (strcmp(v, "none") == 0)
        o.smoothing = GELOS_SMOOTH_NONE;
    else
        return cli_usage_error(&cli_cmd_segment, "--smoothing: expected refined, viterbi or none");
    if (cli_get_u64(&cli_cmd_segment, opts, "refine-k", &u))
        return CLI_USAGE;
    if (u < 2 || u > 64)
        return cli_usage_error(&cli_cmd_segment, "--refine-k: expected 2..64");
    o.refine_k = (size_t)u;
    if (cli_get_double(&cli_cmd_segment, opts, "penalty", 0, 1e9, &o.switch_penalty) ||
        cli_get_double(&cli_cmd_segment, opts, "neutral-penalty", 0, 1e9, &o.neutral_penalty) ||
        cli_get_double(&cli_cmd_segment, opts, "min-duration", 0, 3600, &o.min_duration) ||
        cli_get_double(&cli_cmd_segment, opts, "tol", 0, 1, &o.gmm.tol))
        return CLI_USAGE;
    if (cli_get_u64(&cli_cmd_segment, opts, "restarts", &u))
        return CLI_USAGE;
    if (u < 1 || u > 10000)
        return cli_usage_error(&cli_cmd_segment, "--restarts: expected 1..10000");
    o.gmm.n_init = (unsigned)u;
    if (cli_get_u64(&cli_cmd_segment, opts, "seed", &u))
        return CLI_USAGE;
    o.gmm.seed = u;
    if (cli_get_u64(&cli_cmd_segment, opts, "test-takes", &u))
        return CLI_USAGE;
    o.n_test = (size_t)u;
    if (cli_get_u64(&cli_cmd_segment, opts, "split-seed", &u))
        return CLI_USAGE;
    o.split_seed = u;
    o.pictures = !cli_flag(opts, "no-pictures");
    o.truth_dir = cli_get(opts, "truth");
    o.dump_dir = cli_get(opts, "dump");
    if ((v = cli_get(opts, "fit-on")) != NULL) {
        if ((r = read_subset(v, &subset, &n_subset)) != 0)
            goto done;
        o.subset = (const char *const *)subset;
        o.n_subset = n_subset;
    }
    r = cli_run_segment("segment", pos[0], &o, cli_flag(opts, "json"), 0);
done:
    for (i = 0; i < n_subset; i++)
        gelos_free(subset[i]);
    gelos_free(subset);
    return r;
}

/* The stage under the corpus's writer lock (cli_corpus_begin). */
int cli_run_segment(const char *cmd, const char *corpus, const gelos_segment_opts *o, int json,
                    int quiet)
{
    const char *stage = cli_stage_name(cmd, "segment");
    int r = cli_corpus_begin(cmd, corpus, stage, 0);
    if (r)
        return r;
    r = run_segment(cmd, corpus, o, json, quiet);
    cli_corpus_end(corpus, stage, r == CLI_OK);
    return r;
}
