/* gelos ingest and gelos pipeline. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_ingest.h"
#include "gelos_json.h"
#include "gelos_markerset.h"

const cli_cmd cli_cmd_ingest = {
    "ingest",
    "ingest [options] FILE|FOLDER... -o CORPUS",
    "read Motive CSV / C3D captures (and WAVs) into canonical takes",
    "Folders are searched recursively (folders named 'truth' and hidden ones are\n"
    "skipped). Writes CORPUS/takes/<utt>.c3d, CORPUS/manifest.json and\n"
    "CORPUS/ingest_report.txt. The session of a take is the part of its file\n"
    "name before the first '_'. Each take holds the marker set's face markers in\n"
    "the head frame, and the head pose from the file's rigid body or solved from\n"
    "the head markers. Every input is read: each bad file is reported with where\n"
    "it went wrong, and nothing is written unless --keep-going is given, which\n"
    "writes the takes that read (the exit code is 1 whenever one failed).\n"
    "Warnings are shown one line each, repeats counted.",
    cmd_ingest,
};

const cli_cmd cli_cmd_pipeline = {
    "pipeline",
    "pipeline [options] RAW_DIR -o CORPUS",
    "run every stage on a folder of recordings",
    "The stages run in order: ingest, clean, segment, annotate, blinks, train (see each\n"
    "command's help for what it writes into CORPUS). RAW_DIR holds Motive CSV / C3D\n"
    "files and WAVs, as 'gelos synth' writes them; --truth RAW_DIR/truth scores the\n"
    "stages against a synthetic corpus's ground truth.",
    cmd_pipeline,
};

typedef struct file_report {
    const char *cmd;
    gelos_json *j; /* NULL: report on stderr */
} file_report;

/* Each input's outcome as it comes: its error and warnings on stderr, or a
 * JSON entry. */
static void on_file(void *ud, const char *path, gelos_status st, const gelos_diag *d)
{
    const file_report *fr = ud;
    if (fr->j) {
        char buf[2048];
        gelos_json_begin_object(fr->j, NULL);
        gelos_json_str(fr->j, "path", path);
        gelos_json_bool(fr->j, "ok", st == GELOS_OK);
        if (st) {
            gelos_diag_format(d, buf, sizeof buf);
            gelos_json_str(fr->j, "error", buf);
        }
        cli_json_warnings(fr->j, "warnings", d);
        gelos_json_end_object(fr->j);
        return;
    }
    if (st)
        cli_report(fr->cmd, st, d);
    cli_print_warnings(fr->cmd, d);
}

static int run_ingest(const char *cmd, const char *const *inputs, size_t n,
                      const cli_ingest_opts *co)
{
    gelos_markerset ms;
    gelos_ingest_list l;
    gelos_ingest_summary s;
    gelos_ingest_opts o;
    gelos_diag d;
    gelos_status st;
    cli_progress pr;
    gelos_json j;
    file_report fr;
    const char *out = co->out;
    gelos_diag_init(&d);
    memset(&ms, 0, sizeof ms);
    memset(&o, 0, sizeof o);
    if (co->markerset && (st = gelos_markerset_load(co->markerset, &ms, &d)) != GELOS_OK) {
        cli_report(cmd, st, &d);
        return CLI_FAILED;
    }
    st = gelos_ingest_scan_excluding(inputs, n, out, &l, &d);
    if (st) {
        cli_report(cmd, st, &d);
        gelos_markerset_free(&ms);
        return CLI_FAILED;
    }
    if (!co->json)
        cli_print_warnings(cmd, &d);
    gelos_diag_init(&d);
    fr.cmd = cmd;
    fr.j = co->json ? &j : NULL;
    if (co->json) {
        gelos_json_init(&j, stdout, 1);
        gelos_json_begin_object(&j, NULL);
        gelos_json_str(&j, "corpus", out);
        gelos_json_begin_array(&j, "files");
    }
    o.ms = co->markerset ? &ms : NULL;
    o.keep_going = co->keep_going;
    o.point_scale = co->point_scale;
    o.columns = co->columns;
    o.on_file = on_file;
    o.on_file_ud = &fr;
    cli_progress_init(&pr);
    st = gelos_ingest_run_opts(&l, out, &o, cli_progress_cb, &pr, &s, &d);
    cli_progress_end(&pr);
    gelos_ingest_list_free(&l);
    gelos_markerset_free(&ms);
    if (co->json) {
        char buf[2048];
        gelos_json_end_array(&j);
        gelos_json_bool(&j, "ok", st == GELOS_OK);
        if (st) {
            gelos_diag_format(&d, buf, sizeof buf);
            gelos_json_str(&j, "error", buf);
        }
        gelos_json_int(&j, "takes", (long long)s.n_takes);
        gelos_json_int(&j, "failed", (long long)s.n_failed);
        gelos_json_int(&j, "sessions", (long long)s.n_sessions);
        gelos_json_numf(&j, "seconds", s.seconds, 6);
        gelos_json_int(&j, "with_audio", (long long)s.n_with_audio);
        gelos_json_int(&j, "missing_samples", (long long)s.n_missing);
        gelos_json_int(&j, "samples", (long long)s.n_samples);
        gelos_json_bool(&j, "written", s.n_takes > 0 && (st == GELOS_OK || co->keep_going));
        gelos_json_end_object(&j);
        gelos_json_finish(&j);
        return st ? CLI_FAILED : CLI_OK;
    }
    if (st && !s.n_failed) {
        /* not one input's fault (cancelled, out of memory, a write) */
        cli_report(cmd, st, &d);
        return CLI_FAILED;
    }
    if (s.n_failed) {
        if (co->keep_going && s.n_takes)
            fprintf(
                stderr,
                "gelos %s: %zu of %zu capture files failed; the %zu that read are written to %s\n",
                cmd, s.n_failed, s.n_failed + s.n_takes, s.n_takes, out);
        else
            fprintf(stderr, "gelos %s: %zu of %zu capture files failed; nothing written%s\n", cmd,
                    s.n_failed, s.n_failed + s.n_takes,
                    s.n_takes ? " (--keep-going writes the takes that read)" : "");
        if (!(co->keep_going && s.n_takes))
            return CLI_FAILED;
    }
    if (!co->quiet)
        printf("ingest: %zu takes from %zu session%s, %.1f s of capture, %zu with audio; "
               "%.2f%% of marker samples missing\n"
               "  takes:    %s/takes/\n  manifest: %s/manifest.json\n  report:   "
               "%s/ingest_report.txt\n",
               s.n_takes, s.n_sessions, s.n_sessions == 1 ? "" : "s", s.seconds, s.n_with_audio,
               s.n_samples ? 100.0 * (double)s.n_missing / (double)s.n_samples : 0.0, out, out,
               out);
    return s.n_failed ? CLI_FAILED : CLI_OK;
}

/* Ingest under the corpus's writer lock, the corpus folder made first. */
int cli_run_ingest_opts(const char *cmd, const char *const *inputs, size_t n,
                        const cli_ingest_opts *co)
{
    const char *stage = cli_stage_name(cmd, "ingest");
    int r = cli_corpus_begin(cmd, co->out, stage, 1);
    if (r)
        return r;
    r = run_ingest(cmd, inputs, n, co);
    cli_corpus_end(co->out, stage, r == CLI_OK);
    return r;
}

/* Shared by pipeline and demo: returns a CLI exit code. */
int cli_run_ingest(const char *cmd, const char *const *inputs, size_t n, const char *out,
                   const char *markerset, int quiet)
{
    cli_ingest_opts co;
    memset(&co, 0, sizeof co);
    co.out = out;
    co.markerset = markerset;
    co.quiet = quiet;
    return cli_run_ingest_opts(cmd, inputs, n, &co);
}

int cmd_ingest(int argc, char **argv)
{
    cli_opt opts[] = {
        {"output", 'o', "CORPUS", "corpus folder to write (created)", NULL, NULL, 0},
        {"markerset", 'm', "NAME|FILE",
         "marker set: 'avlasyn33', 'arena-facial' or a marker-set file", "avlasyn33", NULL, 0},
        {"raw", 0, NULL, "keep every marker in the lab frame (no marker set, no head frame)", NULL,
         NULL, 0},
        {"keep-going", 'k', NULL,
         "write the takes that read even when some files fail (exit 1 still)", NULL, NULL, 0},
        {"point-scale", 0, "S",
         "C3D: read coordinates with this scale instead of the file's (< 0: float data)", NULL,
         NULL, 0},
        {"columns", 0, "SPEC", CLI_COLUMNS_HELP, NULL, NULL, 0},
        {"json", 0, NULL, "print each file's outcome and the summary as JSON", NULL, NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[4096];
    int n_pos, r;
    cli_ingest_opts co;
    r = cli_parse(&cli_cmd_ingest, opts, argc, argv, pos, 4096, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (!cli_get(opts, "output"))
        return cli_usage_error(&cli_cmd_ingest, "a corpus folder is needed (-o CORPUS)");
    if (n_pos == 0)
        return cli_usage_error(&cli_cmd_ingest, "no input file or folder given");
    memset(&co, 0, sizeof co);
    if ((r = cli_get_point_scale(&cli_cmd_ingest, opts, &co.point_scale)) != 0)
        return r;
    if ((r = cli_get_columns(&cli_cmd_ingest, opts, &co.columns)) != 0)
        return r;
    co.out = cli_get(opts, "output");
    co.markerset = cli_flag(opts, "raw") ? NULL : cli_get(opts, "markerset");
    co.keep_going = cli_flag(opts, "keep-going");
    co.json = cli_flag(opts, "json");
    return cli_run_ingest_opts("ingest", pos, (size_t)n_pos, &co);
}

int cmd_pipeline(int argc, char **argv)
{
    cli_opt opts[] = {
        {"output", 'o', "CORPUS", "corpus folder to write (created)", NULL, NULL, 0},
        {"markerset", 'm', "NAME|FILE",
         "marker set: 'avlasyn33', 'arena-facial' or a marker-set file", "avlasyn33", NULL, 0},
        {"truth", 't', "DIR", "ground truth of a synthetic corpus (RAW_DIR/truth) to score against",
         NULL, NULL, 0},
        {"columns", 0, "SPEC", CLI_COLUMNS_HELP, NULL, NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[1];
    const char *columns = NULL;
    int n_pos, r;
    r = cli_parse(&cli_cmd_pipeline, opts, argc, argv, pos, 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos != 1)
        return cli_usage_error(&cli_cmd_pipeline, "exactly one RAW_DIR is needed");
    if (!cli_get(opts, "output"))
        return cli_usage_error(&cli_cmd_pipeline, "a corpus folder is needed (-o CORPUS)");
    if ((r = cli_get_columns(&cli_cmd_pipeline, opts, &columns)) != 0)
        return r;
    return cli_run_pipeline_columns("pipeline", pos[0], cli_get(opts, "output"),
                                    cli_get(opts, "markerset"), cli_get(opts, "truth"), 1, columns);
}
