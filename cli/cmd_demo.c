/* gelos demo: the whole pipeline on the built-in sample corpus. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_synth.h"

const cli_cmd cli_cmd_demo = {
    "demo", "demo [options]",
    "run the pipeline on the built-in sample corpus and say where each output is",
    "Synthesises the small sample corpus into DIR/raw, then runs the pipeline into\n"
    "DIR/corpus (ingest, clean, segment, annotate, blinks, train), scoring each stage\n"
    "against the corpus's ground truth in DIR/raw/truth.",
    cmd_demo,
};

int cmd_demo(int argc, char **argv)
{
    cli_opt opts[] = {
        {"dir", 'd', "DIR", "folder for the demo's files", "gelos-demo", NULL, 0},
        {"seed", 's', "N", "random seed of the sample corpus", "1", NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[1];
    int n_pos, r;
    unsigned long long seed;
    char raw[4096], corpus[4096], truth[4200];
    gelos_synth_opts so;
    gelos_diag d;
    gelos_status st;
    cli_progress pr;
    const char *dir;

    r = cli_parse(&cli_cmd_demo, opts, argc, argv, pos, 0, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (cli_get_u64(&cli_cmd_demo, opts, "seed", &seed))
        return CLI_USAGE;
    dir = cli_get(opts, "dir");
    snprintf(raw, sizeof raw, "%s/raw", dir);
    snprintf(corpus, sizeof corpus, "%s/corpus", dir);

    printf("gelos demo: the pipeline on the small synthetic sample corpus\n\n");
    printf("[1] synth: writing the sample corpus (seed %llu)\n", seed);
    gelos_synth_opts_default(&so);
    so.preset = GELOS_SYNTH_SMALL;
    so.seed = seed;
    gelos_diag_init(&d);
    cli_progress_init(&pr);
    st = gelos_synth_corpus(raw, &so, cli_progress_cb, &pr, &d);
    cli_progress_end(&pr);
    if (st) {
        cli_report("demo", st, &d);
        return CLI_FAILED;
    }
    printf("  capture files and audio: %s/\n  ground truth:            %s/truth/\n\n", raw, raw);

    snprintf(truth, sizeof truth, "%s/truth", raw);
    r = cli_run_pipeline("demo", raw, corpus, "avlasyn33", truth, 2);
    if (r)
        return r;
    printf("\ndemo finished; outputs are under %s/\n", dir);
    return CLI_OK;
}
