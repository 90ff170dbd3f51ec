/* gelos demo: the whole pipeline on the built-in sample corpus. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "cli_render.h"
#include "gelos_synth.h"

const cli_cmd cli_cmd_demo = {
    "demo",
    "demo [options]",
    "run the pipeline on the built-in sample corpus and say where each output is",
    "Synthesises the small sample corpus into DIR/raw, then runs the pipeline into\n"
    "DIR/corpus (ingest, clean, segment, annotate, blinks, train), scoring each stage\n"
    "against the corpus's ground truth in DIR/raw/truth, and ends with DIR/laugh.mp4\n"
    "(.avi without ffmpeg): the first clean take beside an 8 s A-B-A laugh generated\n"
    "from the trained models.",
    cmd_demo,
};

/* An original take beside a generated laugh, through gelos render. */
static int side_by_side(const char *dir, const char *corpus)
{
    char clean[4200], take[8400], out[4200], **names = NULL;
    char *argv[16];
    size_t n = 0;
    int argc = 0, r;
    snprintf(clean, sizeof clean, "%s/clean", corpus);
    if (gelos_list_names(clean, ".c3d", &names, &n) || n == 0) {
        gelos_list_free(names, n);
        fprintf(stderr, "gelos demo: no clean take in %s\n", clean);
        return CLI_FAILED;
    }
    snprintf(take, sizeof take, "%s/%s.c3d", clean, names[0]);
    gelos_list_free(names, n);
    snprintf(out, sizeof out, "%s/laugh.%s", dir, cli_render_review_ext());
    printf("\n[video] an original take beside a generated laugh\n");
    fflush(stdout);
    argv[argc++] = "render";
    argv[argc++] = "--generated";
    argv[argc++] = (char *)corpus;
    argv[argc++] = "--face";
    argv[argc++] = "A-B-A";
    /* 8 s: the models' own durations give the sample corpus 14 s, and below
     * 6 s its B is too short for a head oscillation */
    argv[argc++] = "--duration";
    argv[argc++] = "8";
    argv[argc++] = "--titles";
    argv[argc++] = "original,generated A-B-A";
    argv[argc++] = "--no-audio";
    argv[argc++] = take;
    argv[argc++] = "-o";
    argv[argc++] = out;
    argv[argc] = NULL;
    r = cmd_render(argc, argv);
    return r;
}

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
    if ((r = side_by_side(dir, corpus)))
        return r;
    printf("\ndemo finished; outputs are under %s/\n", dir);
    return CLI_OK;
}
