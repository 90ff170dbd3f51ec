/* gelos ingest and gelos pipeline. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_ingest.h"
#include "gelos_markerset.h"

const cli_cmd cli_cmd_ingest = {
    "ingest", "ingest [options] FILE|FOLDER... -o CORPUS",
    "read Motive CSV / C3D captures (and WAVs) into canonical takes",
    "Folders are searched recursively (folders named 'truth' and hidden ones are\n"
    "skipped). Writes CORPUS/takes/<utt>.c3d, CORPUS/manifest.json and\n"
    "CORPUS/ingest_report.txt. The session of a take is the part of its file\n"
    "name before the first '_'. Each take holds the marker set's face markers in\n"
    "the head frame, and the head pose from the file's rigid body or solved from\n"
    "the head markers.",
    cmd_ingest,
};

const cli_cmd cli_cmd_pipeline = {
    "pipeline", "pipeline [options] RAW_DIR -o CORPUS",
    "run every stage on a folder of recordings",
    "The stages run in order: ingest, clean, segment, annotate, blinks, train (see each\n"
    "command's help for what it writes into CORPUS). RAW_DIR holds Motive CSV / C3D\n"
    "files and WAVs, as 'gelos synth' writes them; --truth RAW_DIR/truth scores the\n"
    "stages against a synthetic corpus's ground truth.",
    cmd_pipeline,
};

/* Shared by ingest, pipeline and demo: returns a CLI exit code. */
int cli_run_ingest(const char *cmd, const char *const *inputs, size_t n, const char *out,
                   const char *markerset, int quiet)
{
    gelos_markerset ms;
    gelos_ingest_list l;
    gelos_ingest_summary s;
    gelos_diag d;
    gelos_status st;
    cli_progress pr;
    gelos_diag_init(&d);
    memset(&ms, 0, sizeof ms);
    if (markerset && (st = gelos_markerset_load(markerset, &ms, &d)) != GELOS_OK) {
        cli_report(cmd, st, &d);
        return CLI_FAILED;
    }
    st = gelos_ingest_scan(inputs, n, &l, &d);
    if (st) {
        cli_report(cmd, st, &d);
        gelos_markerset_free(&ms);
        return CLI_FAILED;
    }
    cli_progress_init(&pr);
    st = gelos_ingest_run(&l, out, markerset ? &ms : NULL, cli_progress_cb, &pr, &s, &d);
    cli_progress_end(&pr);
    gelos_ingest_list_free(&l);
    gelos_markerset_free(&ms);
    if (st) {
        cli_report(cmd, st, &d);
        return CLI_FAILED;
    }
    cli_print_warnings(cmd, &d);
    if (!quiet)
        printf("ingest: %zu takes from %zu session%s, %.1f s of capture, %zu with audio; "
               "%.2f%% of marker samples missing\n"
               "  takes:    %s/takes/\n  manifest: %s/manifest.json\n  report:   %s/ingest_report.txt\n",
               s.n_takes, s.n_sessions, s.n_sessions == 1 ? "" : "s", s.seconds, s.n_with_audio,
               s.n_samples ? 100.0 * (double)s.n_missing / (double)s.n_samples : 0.0, out, out, out);
    return CLI_OK;
}

int cmd_ingest(int argc, char **argv)
{
    cli_opt opts[] = {
        {"output", 'o', "CORPUS", "corpus folder to write (created)", NULL, NULL, 0},
        {"markerset", 'm', "NAME|FILE", "marker set: 'avlasyn33', 'arena-facial' or a marker-set file", "avlasyn33", NULL, 0},
        {"raw", 0, NULL, "keep every marker in the lab frame (no marker set, no head frame)", NULL, NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[4096];
    int n_pos, r;
    r = cli_parse(&cli_cmd_ingest, opts, argc, argv, pos, 4096, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (!cli_get(opts, "output"))
        return cli_usage_error(&cli_cmd_ingest, "a corpus folder is needed (-o CORPUS)");
    if (n_pos == 0)
        return cli_usage_error(&cli_cmd_ingest, "no input file or folder given");
    return cli_run_ingest("ingest", pos, (size_t)n_pos, cli_get(opts, "output"),
                          cli_flag(opts, "raw") ? NULL : cli_get(opts, "markerset"), 0);
}

int cmd_pipeline(int argc, char **argv)
{
    cli_opt opts[] = {
        {"output", 'o', "CORPUS", "corpus folder to write (created)", NULL, NULL, 0},
        {"markerset", 'm', "NAME|FILE", "marker set: 'avlasyn33', 'arena-facial' or a marker-set file", "avlasyn33", NULL, 0},
        {"truth", 't', "DIR", "ground truth of a synthetic corpus (RAW_DIR/truth) to score against", NULL, NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[1];
    int n_pos, r;
    r = cli_parse(&cli_cmd_pipeline, opts, argc, argv, pos, 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos != 1)
        return cli_usage_error(&cli_cmd_pipeline, "exactly one RAW_DIR is needed");
    if (!cli_get(opts, "output"))
        return cli_usage_error(&cli_cmd_pipeline, "a corpus folder is needed (-o CORPUS)");
    return cli_run_pipeline("pipeline", pos[0], cli_get(opts, "output"), cli_get(opts, "markerset"),
                            cli_get(opts, "truth"), 1);
}
