/* gelos blinks: the eye-blink model of a corpus (paper section 6). */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_hmm.h"
#include "gelos_json.h"
#include "gelos_render.h"

const cli_cmd cli_cmd_blinks = {
    "blinks",
    "blinks [options] CORPUS",
    "detect the eye blinks of a corpus and fit the blink model (CORPUS/models/blinks.json)",
    "Reads CORPUS/takes/*.c3d (absolute marker positions, as 'gelos ingest' writes\n"
    "them) and measures the eyelid opening (EyelidUpper/EyelidLower, both eyes).\n"
    "A blink is where the opening falls below --close of its open level (the running\n"
    "median over --window) and lasts --min to --max; it runs while the opening is\n"
    "below 95 % of the level. The model is the generic blink shape (the mean blink\n"
    "resampled to the mean length, scaled to 0..1: the factor on the opening) and\n"
    "Gaussian kernel densities of the delays between blinks and of their durations;\n"
    "generation draws from them. With --truth DIR the detection is scored against\n"
    "DIR/blinks.csv. CORPUS/models/blinks.png shows the shape and the two densities\n"
    "over the corpus's histograms (the paper's Figs. 13-15).",
    cmd_blinks,
};

int cmd_blinks(int argc, char **argv)
{
    cli_opt opts[] = {
        {"truth", 't', "DIR", "score the detection against DIR/blinks.csv", NULL, NULL, 0},
        {"close", 0, "SHARE", "a blink closes the eye below this share of its open level", "0.5",
         NULL, 0},
        {"window", 0, "SECONDS", "the open level is the median opening over this window", "1", NULL,
         0},
        {"min", 0, "SECONDS", "shortest blink", "0.05", NULL, 0},
        {"max", 0, "SECONDS", "longest blink", "0.6", NULL, 0},
        {"json", 0, NULL, "print the summary as JSON", NULL, NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[1];
    int n_pos, r;
    gelos_blink_detect_opts o;
    r = cli_parse(&cli_cmd_blinks, opts, argc, argv, pos, 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos != 1)
        return cli_usage_error(&cli_cmd_blinks, "exactly one CORPUS folder is needed");
    gelos_blink_detect_opts_default(&o);
    if (cli_get_double(&cli_cmd_blinks, opts, "close", 0.01, 0.99, &o.close) ||
        cli_get_double(&cli_cmd_blinks, opts, "window", 0.1, 60, &o.window_s) ||
        cli_get_double(&cli_cmd_blinks, opts, "min", 0.01, 5, &o.min_s) ||
        cli_get_double(&cli_cmd_blinks, opts, "max", 0.01, 5, &o.max_s))
        return CLI_USAGE;
    if (o.min_s > o.max_s)
        return cli_usage_error(&cli_cmd_blinks, "--min is longer than --max");
    return cli_run_blinks("blinks", pos[0], &o, cli_get(opts, "truth"), cli_flag(opts, "json"), 0);
}

/* CORPUS/models/blinks.png from the model just written. */
static gelos_status blinks_picture(const char *corpus, gelos_diag *d)
{
    char *model = gelos_asprintf("%s/models/blinks.json", corpus);
    char *png = gelos_asprintf("%s/models/blinks.png", corpus);
    gelos_blink_model m;
    gelos_figure f;
    gelos_status st;
    memset(&m, 0, sizeof m);
    gelos_figure_init(&f, 0, 0);
    if (!model || !png)
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    else if ((st = gelos_blink_model_read_path(model, &m, d)) == GELOS_OK) {
        st = gelos_blink_model_figure(&m, &f);
        if (st)
            gelos_diag_set(d, st, model, 0, 0, -1, "cannot draw the blink model: %s",
                           gelos_status_str(st));
        else
            st = gelos_figure_write_png(&f, png, d);
    }
    gelos_figure_free(&f);
    gelos_blink_model_free(&m);
    gelos_free(model);
    gelos_free(png);
    return st;
}

static int run_blinks(const char *cmd, const char *corpus, const gelos_blink_detect_opts *o,
                      const char *truth_dir, int json, int optional)
{
    gelos_blink_corpus_summary s;
    gelos_diag d;
    gelos_status st;
    gelos_diag_init(&d);
    st = gelos_blink_corpus(corpus, o, truth_dir, &s, &d);
    if (st && optional && (st == GELOS_ERR_NOT_FOUND || st == GELOS_ERR_INVALID)) {
        char why[1600];
        gelos_diag_format(&d, why, sizeof why);
        printf("blinks: skipped (%s)\n", why);
        return CLI_OK;
    }
    if (st) {
        cli_report(cmd, st, &d);
        return CLI_FAILED;
    }
    cli_print_warnings(cmd, &d);
    if ((st = blinks_picture(corpus, &d))) {
        cli_report(cmd, st, &d);
        return CLI_FAILED;
    }
    if (json) {
        gelos_json j;
        gelos_json_init(&j, stdout, 1);
        gelos_json_begin_object(&j, NULL);
        gelos_json_str(&j, "corpus", corpus);
        gelos_json_int(&j, "takes", (long long)s.n_takes);
        gelos_json_int(&j, "frames", (long long)s.n_frames);
        gelos_json_int(&j, "blinks", (long long)s.n_blinks);
        gelos_json_num(&j, "mean_delay_s", s.mean_delay_s);
        gelos_json_num(&j, "mean_duration_s", s.mean_duration_s);
        gelos_json_int(&j, "shape_frames", (long long)s.shape_len);
        if (s.scored) {
            gelos_json_begin_object(&j, "truth");
            gelos_json_int(&j, "blinks", (long long)s.n_true);
            gelos_json_num(&j, "precision", s.precision);
            gelos_json_num(&j, "recall", s.recall);
            gelos_json_num(&j, "mean_onset_error_frames", s.mean_onset_error);
            gelos_json_num(&j, "mean_length_error_frames", s.mean_length_error);
            gelos_json_end_object(&j);
        }
        gelos_json_end_object(&j);
        return gelos_json_finish(&j) ? CLI_FAILED : CLI_OK;
    }
    printf("blinks: %zu takes, %zu blinks; mean delay %.2f s, mean duration %.3f s; generic "
           "blink %zu frames\n",
           s.n_takes, s.n_blinks, s.mean_delay_s, s.mean_duration_s, s.shape_len);
    if (s.scored)
        printf("  against the truth: %zu blinks, precision %.3f, recall %.3f (onsets %+.2f, "
               "lengths %+.2f frames)\n",
               s.n_true, s.precision, s.recall, s.mean_onset_error, s.mean_length_error);
    printf("  model:  %s/models/blinks.json\n  report: %s/models/blinks.txt\n"
           "  picture: %s/models/blinks.png\n",
           corpus, corpus, corpus);
    return CLI_OK;
}

/* The stage under the corpus's writer lock (cli_corpus_begin). */
int cli_run_blinks(const char *cmd, const char *corpus, const gelos_blink_detect_opts *o,
                   const char *truth_dir, int json, int optional)
{
    const char *stage = cli_stage_name(cmd, "blinks");
    int r = cli_corpus_begin(cmd, corpus, stage, 0);
    if (r)
        return r;
    r = run_blinks(cmd, corpus, o, truth_dir, json, optional);
    cli_corpus_end(corpus, stage, r == CLI_OK);
    return r;
}
