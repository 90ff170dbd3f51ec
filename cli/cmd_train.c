/* gelos train: HSMMs of a corpus's face and head streams (paper section 5),
 * and gelos voice: their .htsvoice export. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_hsmm.h"
#include "gelos_json.h"

const cli_cmd cli_cmd_train = {
    "train",
    "train [options] CORPUS",
    "train the face and head HSMMs of a corpus (CORPUS/models/<stream>/)",
    "Reads CORPUS/hts/<stream>/ as 'gelos annotate' writes it and trains, as the\n"
    "HTS 2.3 demo does: global variance floors, monophones (segmental k-means,\n"
    "Baum-Welch), embedded HSMM re-estimation, clone to full context, MDL decision\n"
    "trees per state and for the durations, re-estimation, and a second pass\n"
    "(untie, re-cluster, re-estimate). Each label's states share exactly its\n"
    "frames. The test takes of manifest.json's test_split are never trained on;\n"
    "those of scp/test.scp are scored as held-out data in the log. Writes\n"
    "CORPUS/models/<stream>/ (voice.gelos, trees.inf, contexts.txt, log.txt,\n"
    "log.json) and CORPUS/models/<stream>.htsvoice for hts_engine.\n\n"
    "Sharded, for corpora larger than one machine (HERest -p style), one stream at a\n"
    "time, pass by pass: each shard runs 'gelos train CORPUS -s face --accumulate\n"
    "SHARD.scp -o STATS' (any machine that sees CORPUS); then 'gelos train CORPUS -s\n"
    "face --merge STATS...' sums them and runs the pass; repeat until merge says\n"
    "done. The model is byte for byte the one a single process trains.",
    cmd_train,
};

const cli_cmd cli_cmd_voice = {
    "voice",
    "voice [options] CORPUS",
    "write the trained models of a corpus as .htsvoice files for hts_engine",
    "Reads CORPUS/models/<stream>/voice.gelos and writes CORPUS/models/<stream>.htsvoice\n"
    "(hts_engine API 1.10: SAMPLING_FREQUENCY 100, FRAME_PERIOD 1). /usr/bin/hts_engine\n"
    "wants two or three streams, so a 1-dimensional constant stream is added after\n"
    "the model's own unless --no-pad.",
    cmd_voice,
};

static const char *const streams_all[] = {"face", "head"};

static int parse_streams(const cli_cmd *cmd, const char *v, const char **out, size_t *n)
{
    if (!v || strcmp(v, "all") == 0) {
        out[0] = streams_all[0];
        out[1] = streams_all[1];
        *n = 2;
        return 0;
    }
    if (strcmp(v, "face") == 0 || strcmp(v, "head") == 0 || strcmp(v, "method2") == 0) {
        out[0] = v;
        *n = 1;
        return 0;
    }
    return cli_usage_error(cmd, "--stream: expected face, head, method2 or all, found '%s'", v);
}

static int run_train(const char *cmd, const char *corpus, const char *const *streams, size_t n,
                     const gelos_train_opts *o, const gelos_train_corpus_run *run, int json)
{
    gelos_json j;
    if (json) {
        gelos_json_init(&j, stdout, 1);
        gelos_json_begin_object(&j, NULL);
        gelos_json_str(&j, "corpus", corpus);
        gelos_json_begin_array(&j, "streams");
    }
    for (size_t i = 0; i < n; i++) {
        gelos_train_corpus_summary s;
        gelos_train_opts opts = *o;
        cli_progress pr;
        gelos_diag d;
        gelos_status st;
        const gelos_train_log *l = &s.log;
        double last = 0;

        gelos_diag_init(&d);
        cli_progress_init(&pr);
        opts.progress = cli_progress_cb;
        opts.progress_ud = &pr;
        st = gelos_train_corpus(corpus, streams[i], &opts, run, &s, &d);
        cli_progress_end(&pr);
        if (st) {
            cli_report(cmd, st, &d);
            return CLI_FAILED;
        }
        cli_print_warnings(cmd, &d);
        if (!s.done) {
            if (json) {
                gelos_json_begin_object(&j, NULL);
                gelos_json_str(&j, "stream", s.stream);
                gelos_json_bool(&j, "done", 0);
                gelos_json_int(&j, "pass", (long long)s.pass);
                gelos_json_int(&j, "takes", (long long)s.n_stats_takes);
                gelos_json_str(&j, "next", s.next);
                gelos_json_int(&j, "next_iter", s.next_iter);
                gelos_json_end_object(&j);
            } else if (run->accumulate) {
                printf("train %s: pass %zu (%s %u): records of %zu takes in %s\n", s.stream, s.pass,
                       s.next, s.next_iter, s.n_stats_takes, run->stats);
            } else {
                printf("train %s: pass %zu merged from %zu takes; next: %s %u\n", s.stream, s.pass,
                       s.n_stats_takes, s.next, s.next_iter);
            }
            gelos_train_log_free(&s.log);
            continue;
        }
        if (l->n_iter)
            last = l->iter[l->n_iter - 1].ll_per_frame;
        if (json) {
            gelos_json_begin_object(&j, NULL);
            gelos_json_str(&j, "stream", s.stream);
            gelos_json_bool(&j, "done", 1);
            gelos_json_int(&j, "states", (long long)s.n_states);
            gelos_json_int(&j, "features", (long long)s.dim);
            gelos_json_int(&j, "takes", (long long)s.n_train);
            gelos_json_int(&j, "frames", (long long)l->n_frames);
            gelos_json_int(&j, "contexts", (long long)l->n_contexts);
            gelos_json_num(&j, "ll_per_frame", last);
            gelos_json_begin_array(&j, "leaves");
            for (size_t k = 0; k <= s.n_states; k++)
                gelos_json_int(&j, NULL, (long long)s.leaves[k]);
            gelos_json_end_array(&j);
            if (l->has_heldout) {
                gelos_json_num(&j, "heldout_ll_per_frame_mono", l->heldout_ll_mono);
                gelos_json_num(&j, "heldout_ll_per_frame", l->heldout_ll);
            }
            gelos_json_num(&j, "seconds", s.seconds);
            gelos_json_str(&j, "models", s.out_dir);
            gelos_json_end_object(&j);
        } else {
            printf("train %s: %zu takes, %zu frames, %zu contexts, %zu states x %zu features; "
                   "log-likelihood %.3f per frame\n",
                   s.stream, s.n_train, l->n_frames, l->n_contexts, s.n_states, s.dim, last);
            printf("  leaves per state:");
            for (size_t k = 0; k < s.n_states; k++)
                printf(" %zu", s.leaves[k]);
            printf("; durations: %zu\n", s.leaves[s.n_states]);
            if (l->has_heldout)
                printf("  held-out (%zu frames): %.3f per frame clustered, %.3f monophones\n",
                       l->heldout_frames, l->heldout_ll, l->heldout_ll_mono);
            printf("  models: %s/ (%.1f s)\n", s.out_dir, s.seconds);
            if (run->htsvoice)
                printf("  voice:  %s/models/%s.htsvoice\n", corpus, s.stream);
        }
        gelos_train_log_free(&s.log);
    }
    if (json) {
        gelos_json_end_array(&j);
        gelos_json_end_object(&j);
        return gelos_json_finish(&j) ? CLI_FAILED : CLI_OK;
    }
    return CLI_OK;
}

int cmd_train(int argc, char **argv)
{
    cli_opt opts[] = {
        {"stream", 's', "face|head|method2|all",
         "which models to train (all: face and head; method2: the paper's Method 2, one model of "
         "face and head)",
         "all", NULL, 0},
        {"states", 0, "N",
         "emitting states per model (3..7); default: the corpus's (face 5, head 7)", NULL, NULL, 0},
        {"mdl-factor", 0, "A",
         "MDL factor of the tree clustering; default 1 for the face, 4 for the head", NULL, NULL,
         0},
        {"jobs", 'j', "N", "threads", "2", NULL, 0},
        {"no-htsvoice", 0, NULL, "do not write CORPUS/models/<stream>.htsvoice", NULL, NULL, 0},
        {"accumulate", 0, "SHARD.scp",
         "sharded: write the records of these takes for the next pass (-o)", NULL, NULL, 0},
        {"output", 'o', "STATS", "where --accumulate writes", NULL, NULL, 0},
        {"merge", 0, NULL, "sharded: sum the STATS files given after CORPUS and run the pass", NULL,
         NULL, 0},
        {"json", 0, NULL, "print the summary as JSON", NULL, NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[257], *streams[2];
    size_t n_streams = 0;
    int n_pos, r;
    gelos_train_opts o;
    gelos_train_corpus_run run;
    double states = 0, jobs = 2;

    r = cli_parse(&cli_cmd_train, opts, argc, argv, pos, 257, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    memset(&run, 0, sizeof run);
    run.htsvoice = !cli_flag(opts, "no-htsvoice");
    run.accumulate = cli_get(opts, "accumulate");
    run.stats = cli_get(opts, "output");
    if (cli_flag(opts, "merge")) {
        if (n_pos < 2)
            return cli_usage_error(&cli_cmd_train, "--merge needs CORPUS and the STATS files");
        run.merge = pos + 1;
        run.n_merge = (size_t)(n_pos - 1);
    } else if (n_pos != 1) {
        return cli_usage_error(&cli_cmd_train, "exactly one CORPUS folder is needed");
    }
    if (run.accumulate && (!run.stats || run.n_merge))
        return cli_usage_error(&cli_cmd_train, "--accumulate needs -o STATS and no --merge");
    if (!run.accumulate && run.stats)
        return cli_usage_error(&cli_cmd_train, "-o goes with --accumulate");
    gelos_train_opts_default(&o);
    if (parse_streams(&cli_cmd_train, cli_get(opts, "stream"), streams, &n_streams) ||
        cli_get_double(&cli_cmd_train, opts, "states", 3, 7, &states) ||
        cli_get_double(&cli_cmd_train, opts, "mdl-factor", 0.001, 1000, &o.mdl_factor) ||
        cli_get_double(&cli_cmd_train, opts, "jobs", 1, 64, &jobs))
        return CLI_USAGE;
    if ((run.accumulate || run.n_merge) && n_streams != 1)
        return cli_usage_error(&cli_cmd_train, "sharded training takes one --stream, face or head");
    if (states != (double)(size_t)states || jobs != (double)(size_t)jobs)
        return cli_usage_error(&cli_cmd_train, "--states and --jobs take whole numbers");
    o.n_states = (size_t)states;
    o.jobs = (size_t)jobs;
    return cli_run_train("train", pos[0], streams, n_streams, &o, &run, cli_flag(opts, "json"));
}

int cmd_voice(int argc, char **argv)
{
    cli_opt opts[] = {
        {"stream", 's', "face|head|all", "which models to export", "all", NULL, 0},
        {"no-pad", 0, NULL, "do not add the constant second stream", NULL, NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[1], *streams[2];
    size_t n_streams = 0;
    int n_pos, r;

    r = cli_parse(&cli_cmd_voice, opts, argc, argv, pos, 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos != 1)
        return cli_usage_error(&cli_cmd_voice, "exactly one CORPUS folder is needed");
    if (parse_streams(&cli_cmd_voice, cli_get(opts, "stream"), streams, &n_streams))
        return CLI_USAGE;
    if ((r = cli_corpus_begin("voice", pos[0], "voice", 0)) != CLI_OK)
        return r;
    for (size_t i = 0; i < n_streams; i++) {
        gelos_voice v;
        gelos_diag d;
        gelos_status st;
        char *in = gelos_asprintf("%s/models/%s/voice.gelos", pos[0], streams[i]),
             *out = gelos_asprintf("%s/models/%s.htsvoice", pos[0], streams[i]);
        gelos_diag_init(&d);
        st = in && out ? gelos_voice_read_path(in, &v, &d) : GELOS_ERR_NOMEM;
        if (st == GELOS_OK) {
            st = gelos_htsvoice_write_path(out, &v, !cli_flag(opts, "no-pad"), &d);
            gelos_voice_free(&v);
        }
        if (st == GELOS_OK)
            printf("voice: %s\n", out);
        gelos_free(in);
        gelos_free(out);
        if (st) {
            cli_report("voice", st, &d);
            cli_corpus_end(pos[0], "voice", 0);
            return CLI_FAILED;
        }
    }
    cli_corpus_end(pos[0], "voice", 1);
    return CLI_OK;
}

/* The stage under the corpus's writer lock (cli_corpus_begin). */
int cli_run_train(const char *cmd, const char *corpus, const char *const *streams, size_t n,
                  const gelos_train_opts *o, const gelos_train_corpus_run *run, int json)
{
    const char *stage = cli_stage_name(cmd, "train");
    int r;
    /* a shard's accumulation reads the corpus and writes its STATS elsewhere:
     * many run at once, and a pass's --merge is the writer */
    if (run && run->accumulate)
        return run_train(cmd, corpus, streams, n, o, run, json);
    r = cli_corpus_begin(cmd, corpus, stage, 0);
    if (r)
        return r;
    r = run_train(cmd, corpus, streams, n, o, run, json);
    cli_corpus_end(corpus, stage, r == CLI_OK);
    return r;
}
