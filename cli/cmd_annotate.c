/* gelos annotate: head-oscillation units, full-context labels, the
 * HTS-ready corpus, review pictures and TextGrid / EAF exports. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "cli_render.h"
#include "gelos_annotate.h"
#include "gelos_json.h"
#include "gelos_render.h"

const cli_cmd cli_cmd_annotate = {
    "annotate",
    "annotate [options] CORPUS",
    "head-oscillation units, full-context labels, HTS corpus, review, TextGrid/EAF",
    "Reads CORPUS/clean/ (or takes/), the segment stage's PCA models and face\n"
    "labels (CORPUS/segment/) and imported corrections (CORPUS/corrections/), and\n"
    "writes CORPUS/hts/{face,head}/ in the HTS demo layout (labels, MLFs, lists,\n"
    "questions, cmp, win, scp, manifest), CORPUS/hts/report.txt (oscillations per\n"
    "laugh, paper Table 3), CORPUS/review/ (a PNG per take and index.html) and\n"
    "CORPUS/annotations/<utt>.TextGrid, .eaf and .wav for Praat and ELAN.\n"
    "Oscillation boundaries are the local minima of head PC1 (oriented to grow\n"
    "with pitch) inside each laugh (B), kept when at least --min-period apart and\n"
    "--prominence deep.",
    cmd_annotate,
};

static void print_json(const char *corpus, const gelos_annotate_summary *s)
{
    static const char *const rows[6] = {"0", "1", "2", "3", "4", ">=5"};
    gelos_json j;
    size_t k;
    gelos_json_init(&j, stdout, 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "corpus", corpus);
    gelos_json_int(&j, "takes", (long long)s->n_takes);
    gelos_json_int(&j, "frames", (long long)s->n_frames);
    gelos_json_int(&j, "laughs", (long long)s->n_laughs);
    gelos_json_int(&j, "oscillations", (long long)s->n_osc);
    gelos_json_begin_object(&j, "osc_per_laugh");
    for (k = 0; k < 6; k++)
        gelos_json_int(&j, rows[k], (long long)s->osc_table[k]);
    gelos_json_end_object(&j);
    gelos_json_int(&j, "head_sign", s->head_sign);
    gelos_json_num(&j, "head_pitch_corr", s->head_pitch_corr);
    gelos_json_int(&j, "train", (long long)s->n_train);
    gelos_json_int(&j, "test", (long long)s->n_test);
    gelos_json_int(&j, "corrected", (long long)s->n_corrected);
    gelos_json_int(&j, "stale_corrections", (long long)s->n_stale);
    gelos_json_int(&j, "edited_exports_kept", (long long)s->n_edited_kept);
    gelos_json_int(&j, "full_labels_face", (long long)s->n_full_face);
    gelos_json_int(&j, "full_labels_head", (long long)s->n_full_head);
    if (s->scored) {
        gelos_json_begin_object(&j, "truth");
        gelos_json_num(&j, "boundary_f1", s->score.f1);
        gelos_json_num(&j, "precision", s->score.precision);
        gelos_json_num(&j, "recall", s->score.recall);
        gelos_json_int(&j, "true_boundaries", (long long)s->score.n_true);
        gelos_json_int(&j, "found_boundaries", (long long)s->score.n_found);
        gelos_json_int(&j, "matched", (long long)s->score.n_match);
        gelos_json_int(&j, "laughs", (long long)s->score.n_laughs);
        gelos_json_num(&j, "exact_count_rate", s->score.count_exact_rate);
        gelos_json_end_object(&j);
    }
    gelos_json_end_object(&j);
    gelos_json_finish(&j);
    fputc('\n', stdout);
}

static int run_annotate(const char *cmd, const char *corpus, const gelos_annotate_opts *o, int json,
                        int quiet)
{
    static const char *const rows[6] = {"0", "1", "2", "3", "4", ">=5"};
    static const int paper[6] = {0, 13, 24, 23, 39, 164};
    gelos_annotate_summary s;
    gelos_annotate_opts ao = *o;
    gelos_diag d;
    gelos_status st;
    cli_progress pr;
    size_t k;
    gelos_diag_init(&d);
    cli_progress_init(&pr);
    /* the stage describes its review pictures; render draws them */
    if (!ao.figure_sink)
        ao.figure_sink = gelos_figure_sink_png;
    st = gelos_annotate_corpus(corpus, &ao, quiet || json ? NULL : cli_progress_cb, &pr, &s, &d);
    cli_progress_end(&pr);
    if (st) {
        cli_report(cmd, st, &d);
        return CLI_FAILED;
    }
    /* stale corrections and kept edits matter to the person: always shown */
    if (d.n_warn && !cli_verbose)
        for (k = 0; k < d.n_warn && k < GELOS_DIAG_MAX_WARN; k++)
            if (strstr(d.warn[k], "correction") || strstr(d.warn[k], "edited"))
                fprintf(stderr, "gelos %s: warning: %s\n", cmd, d.warn[k]);
    cli_print_warnings(cmd, &d);
    if (json) {
        print_json(corpus, &s);
        return CLI_OK;
    }
    if (quiet)
        return CLI_OK;
    printf("annotate: %zu takes, %zu laughs, %zu head oscillations (head PC1 sign %+d, "
           "correlation with pitch %.2f)\n",
           s.n_takes, s.n_laughs, s.n_osc, s.head_sign, s.head_pitch_corr);
    printf("  oscillations per laugh   laughs   paper\n");
    for (k = 0; k < 6; k++)
        printf("    %-8s %19zu %7d\n", rows[k], s.osc_table[k], paper[k]);
    printf("  split: %zu train, %zu test; corrections: %zu takes (%zu on changed data)\n",
           s.n_train, s.n_test, s.n_corrected, s.n_stale);
    if (s.scored)
        printf("  against the truth: boundary F1 %.4f (P %.4f, R %.4f, +-3 frames); exact "
               "count in %.1f %% of %zu laughs\n",
               s.score.f1, s.score.precision, s.score.recall, 100 * s.score.count_exact_rate,
               s.score.n_laughs);
    if (o->write_hts)
        printf("  HTS corpus: %s/hts/face/, %s/hts/head/ (report: %s/hts/report.txt)\n", corpus,
               corpus, corpus);
    if (o->review)
        printf("  review:     %s/review/index.html\n", corpus);
    if (o->exports)
        printf("  Praat/ELAN: %s/annotations/<take>.TextGrid, .eaf%s\n", corpus,
               s.n_edited_kept ? " (some edited files left alone, see warnings)" : "");
    return CLI_OK;
}

/* Options shared by annotate, review and export. */
static int cli_annotate_common(const cli_cmd *cmd, const cli_opt *opts, gelos_annotate_opts *o)
{
    unsigned long long u;
    gelos_annotate_opts_default(o);
    o->face_labels_dir = cli_get(opts, "face-labels");
    o->truth_dir = cli_get(opts, "truth");
    if (cli_get_double(cmd, opts, "min-period", 0, 10, &o->osc.min_period) ||
        cli_get_double(cmd, opts, "prominence", 0, 1, &o->osc.min_prominence) ||
        cli_get_double(cmd, opts, "margin", 0, 10, &o->osc.margin) ||
        cli_get_double(cmd, opts, "smooth", 0, 2, &o->osc.smooth))
        return CLI_USAGE;
    if (cli_get_u64(cmd, opts, "test-takes", &u))
        return CLI_USAGE;
    o->n_test = (size_t)u;
    if (cli_get_double(cmd, opts, "refine", 0, 1, &o->osc.refine))
        return CLI_USAGE;
    {
        const char *sig = cli_get(opts, "signal");
        if (strcmp(sig, "pc1+pitch") == 0)
            o->signal = GELOS_OSC_PC1_PITCH;
        else if (strcmp(sig, "pc1") == 0)
            o->signal = GELOS_OSC_PC1;
        else if (strcmp(sig, "pitch") == 0)
            o->signal = GELOS_OSC_PITCH;
        else
            return cli_usage_error(cmd, "--signal: 'pc1+pitch', 'pc1' or 'pitch', got '%s'", sig);
    }
    return 0;
}

#define ANNOTATE_COMMON_OPTS                                                                       \
    {"face-labels", 0,    "DIR", "face labels DIR/<utt>.face.lab (default CORPUS/segment/labels)", \
     NULL,          NULL, 0},                                                                      \
        {"truth", 't', "DIR", "score head units against DIR/<utt>.head.lab", NULL, NULL, 0},       \
        {"min-period", 0, "SEC", "shortest oscillation", "0.2", NULL, 0},                          \
        {"prominence", 0,    "FRAC", "depth of a boundary minimum, share of the laugh's range",    \
         "0.06",       NULL, 0},                                                                   \
        {"margin", 0, "SEC", "minima this far outside a laugh still count", "0.3", NULL, 0},       \
        {"smooth", 0, "SEC", "moving average applied to head PC1 first", "0.05", NULL, 0},         \
        {"test-takes", 0, "N", "test takes when the manifest holds no test split", "19", NULL, 0}, \
        {"signal",                                                                                 \
         0,                                                                                        \
         "WHICH",                                                                                  \
         "boundaries on 'pc1+pitch' (PC1 minima placed at the pitch "                              \
         "minimum), 'pc1' or 'pitch'",                                                             \
         "pc1+pitch",                                                                              \
         NULL,                                                                                     \
         0},                                                                                       \
    {                                                                                              \
        "refine", 0, "SEC", "how far pc1+pitch may move a boundary", "0.08", NULL, 0               \
    }

int cmd_annotate(int argc, char **argv)
{
    cli_opt opts[] = {
        ANNOTATE_COMMON_OPTS,
        {"json", 0, NULL, "print the summary as JSON", NULL, NULL, 0},
        {"no-review", 0, NULL, "do not draw the review pictures", NULL, NULL, 0},
        {"no-export", 0, NULL, "do not write TextGrid / EAF exports", NULL, NULL, 0},
        {"videos", 0, NULL, "render each take's video into the review page", NULL, NULL, 0},
        {"threads", 'j', "N", "review pictures drawn at once (0: one per CPU)", "0", NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[1];
    int n_pos, r;
    gelos_annotate_opts o;
    unsigned long long v = 0;
    r = cli_parse(&cli_cmd_annotate, opts, argc, argv, pos, 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos != 1)
        return cli_usage_error(&cli_cmd_annotate, "expected one CORPUS folder");
    if ((r = cli_annotate_common(&cli_cmd_annotate, opts, &o)) != 0)
        return r;
    o.review = !cli_flag(opts, "no-review");
    o.exports = !cli_flag(opts, "no-export");
    if (cli_get_u64(&cli_cmd_annotate, opts, "threads", &v))
        return CLI_USAGE;
    o.threads = v > 16 ? 16 : (unsigned)v;
    if (cli_flag(opts, "videos") && o.review) {
        o.video_ext = cli_render_review_ext();
        if ((r = cli_run_annotate("annotate", pos[0], &o, cli_flag(opts, "json"), 0)) != CLI_OK)
            return r;
        return cli_render_review_videos("annotate", pos[0], NULL, 25, o.video_ext);
    }
    return cli_run_annotate("annotate", pos[0], &o, cli_flag(opts, "json"), 0);
}

/* The stage under the corpus's writer lock (cli_corpus_begin). */
int cli_run_annotate(const char *cmd, const char *corpus, const gelos_annotate_opts *o, int json,
                     int quiet)
{
    const char *stage = cli_stage_name(cmd, "annotate");
    int r = cli_corpus_begin(cmd, corpus, stage, 0);
    if (r)
        return r;
    r = run_annotate(cmd, corpus, o, json, quiet);
    cli_corpus_end(corpus, stage, r == CLI_OK);
    return r;
}
