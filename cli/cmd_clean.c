/* gelos clean: repair and normalise the takes of a corpus. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_clean.h"

const cli_cmd cli_cmd_clean = {
    "clean",
    "clean [options] CORPUS",
    "fill gaps, repair spikes and swaps, subtract the neutral face (CORPUS/clean/)",
    "Reads CORPUS/takes/*.c3d (written by 'gelos ingest') and writes CORPUS/clean/:\n"
    "one C3D per take (face as deltas from the session's neutral face, head\n"
    "translation minus the neutral's, Euler rotations scaled so their range matches\n"
    "the translations'; every filled or repaired sample flagged), neutral.json,\n"
    "report.json and report.txt. Gaps longer than --max-gap and frames where the\n"
    "whole face is lost stay missing and flagged for review. --neutral gives the\n"
    "neutral frame of sessions as SESSION=UTT:FRAME[,SESSION=UTT:FRAME...];\n"
    "otherwise it is the quietest, least-deformed stretch of the session.",
    cmd_clean,
};

/* Shared by clean, pipeline and demo: returns a CLI exit code. */
static int run_clean(const char *cmd, const char *corpus, const gelos_clean_opts *o, int quiet,
                     int json)
{
    gelos_clean_summary s;
    gelos_diag d;
    gelos_status st;
    cli_progress pr;
    gelos_diag_init(&d);
    cli_progress_init(&pr);
    st = gelos_clean_corpus(corpus, o, cli_progress_cb, &pr, &s, &d);
    cli_progress_end(&pr);
    if (st) {
        cli_report(cmd, st, &d);
        return CLI_FAILED;
    }
    cli_print_warnings(cmd, &d);
    if (json) {
        printf("{\"takes\": %zu, \"sessions\": %zu, \"frames\": %zu, \"samples\": %zu, "
               "\"missing\": %zu, \"filled\": %zu, \"left\": %zu, \"spikes\": %zu, "
               "\"swaps\": %zu, \"review\": %zu, \"rotation_scale\": %.9g, \"seconds\": %.3f}\n",
               s.n_takes, s.n_sessions, s.n_frames, s.n_samples, s.n_missing, s.n_filled, s.n_left,
               s.n_spikes, s.n_swaps, s.n_review, s.rot_scale, s.seconds);
    } else if (!quiet) {
        printf("clean: %zu takes, %zu session%s, %zu frames in %.1f s\n"
               "  missing %zu of %zu samples (%.3f%%): %zu filled, %zu left missing\n"
               "  spikes %zu, swaps %zu repaired; %zu take%s for review; rotation scale %.4g\n"
               "  cleaned takes: %s/clean/\n  neutral faces: %s/clean/neutral.json\n"
               "  report:        %s/clean/report.txt (and report.json)\n",
               s.n_takes, s.n_sessions, s.n_sessions == 1 ? "" : "s", s.n_frames, s.seconds,
               s.n_missing, s.n_samples,
               s.n_samples ? 100.0 * (double)s.n_missing / (double)s.n_samples : 0.0, s.n_filled,
               s.n_left, s.n_spikes, s.n_swaps, s.n_review, s.n_review == 1 ? "" : "s", s.rot_scale,
               corpus, corpus, corpus);
    }
    return CLI_OK;
}

int cmd_clean(int argc, char **argv)
{
    cli_opt opts[] = {
        {"max-gap", 0, "SECONDS", "longest gap filled; longer ones stay missing", "2", NULL, 0},
        {"short-gap", 0, "FRAMES", "gaps up to this length are filled by a cubic spline", "4", NULL,
         0},
        {"neutral", 0, "SPEC", "neutral frames SESSION=UTT:FRAME[,...] (default: automatic)", NULL,
         NULL, 0},
        {"no-spikes", 0, NULL, "do not look for spikes", NULL, NULL, 0},
        {"no-swaps", 0, NULL, "do not look for marker swaps", NULL, NULL, 0},
        {"no-normalize", 0, NULL,
         "keep absolute positions (no neutral subtraction, no rotation scale)", NULL, NULL, 0},
        {"threads", 'j', "N", "worker threads", "2", NULL, 0},
        {"json", 0, NULL, "print the summary as JSON", NULL, NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[1];
    int n_pos, r;
    unsigned long long v;
    gelos_clean_opts o;
    r = cli_parse(&cli_cmd_clean, opts, argc, argv, pos, 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos != 1)
        return cli_usage_error(&cli_cmd_clean, "exactly one CORPUS folder is needed");
    gelos_clean_opts_default(&o);
    if (cli_get_double(&cli_cmd_clean, opts, "max-gap", 0, 1e6, &o.max_gap_s))
        return CLI_USAGE;
    if (cli_get_u64(&cli_cmd_clean, opts, "short-gap", &v))
        return CLI_USAGE;
    o.short_gap = (size_t)v;
    if (cli_get_u64(&cli_cmd_clean, opts, "threads", &v))
        return CLI_USAGE;
    o.threads = v > 16 ? 16 : (unsigned)v;
    o.neutral = cli_get(opts, "neutral");
    o.detect_spikes = !cli_flag(opts, "no-spikes");
    o.detect_swaps = !cli_flag(opts, "no-swaps");
    o.normalize = !cli_flag(opts, "no-normalize");
    return cli_run_clean("clean", pos[0], &o, 0, cli_flag(opts, "json"));
}

/* The stage under the corpus's writer lock (cli_corpus_begin). */
int cli_run_clean(const char *cmd, const char *corpus, const gelos_clean_opts *o, int quiet,
                  int json)
{
    const char *stage = cli_stage_name(cmd, "clean");
    int r = cli_corpus_begin(cmd, corpus, stage, 0);
    if (r)
        return r;
    r = run_clean(cmd, corpus, o, quiet, json);
    cli_corpus_end(corpus, stage, r == CLI_OK);
    return r;
}
