/* The pipeline: every stage in order on one corpus folder, shared by
 * `gelos pipeline` and `gelos demo`. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_annotate.h"
#include "gelos_clean.h"
#include "gelos_hsmm.h"
#include "gelos_segment.h"

int cli_run_pipeline(const char *cmd, const char *raw_dir, const char *corpus,
                     const char *markerset, const char *truth_dir, int numbered)
{
    return cli_run_pipeline_columns(cmd, raw_dir, corpus, markerset, truth_dir, numbered, NULL);
}

static int run_pipeline(const char *cmd, const char *raw_dir, const char *corpus,
                        const char *markerset, const char *truth_dir, int numbered,
                        const char *columns)
{
    const char *inputs[1];
    cli_ingest_opts io;
    gelos_clean_opts co;
    gelos_segment_opts so;
    gelos_annotate_opts ao;
    int r, step = numbered;

    if (step)
        printf("[%d] ingest: reading the captures into takes\n", step++);
    inputs[0] = raw_dir;
    memset(&io, 0, sizeof io);
    io.out = corpus;
    io.markerset = markerset;
    io.columns = columns;
    r = cli_run_ingest_opts(cmd, inputs, 1, &io);
    if (r)
        return r;

    if (step)
        printf("\n[%d] clean: gaps, spikes, swaps, neutral face\n", step++);
    gelos_clean_opts_default(&co);
    r = cli_run_clean(cmd, corpus, &co, 0, 0);
    if (r)
        return r;

    if (step)
        printf("\n[%d] segment: PCA, GMM into A (neutral) / B (laugh) / C (shaky neutral)\n",
               step++);
    gelos_segment_opts_default(&so);
    so.truth_dir = truth_dir;
    r = cli_run_segment(cmd, corpus, &so, 0, 0);
    if (r)
        return r;

    if (step)
        printf("\n[%d] annotate: head oscillations, full-context labels, HTS corpus, review\n",
               step++);
    gelos_annotate_opts_default(&ao);
    ao.truth_dir = truth_dir;
    r = cli_run_annotate(cmd, corpus, &ao, 0, 0);
    if (r)
        return r;

    if (step)
        printf("\n[%d] blinks: eye blinks and the blink model\n", step++);
    r = cli_run_blinks(cmd, corpus, NULL, truth_dir, 0, 1);
    if (r)
        return r;

    if (step)
        printf("\n[%d] train: face and head HSMMs, MDL trees, duration models, voices\n", step++);
    {
        static const char *const streams[2] = {"face", "head"};
        gelos_train_opts to;
        gelos_train_corpus_run run;
        gelos_train_opts_default(&to);
        to.n_states = 0; /* the corpus's: face 5, head 7 */
        to.jobs = 2;
        memset(&run, 0, sizeof run);
        run.htsvoice = 1;
        r = cli_run_train(cmd, corpus, streams, 2, &to, &run, 0);
        if (r)
            return r;
    }

    if (step)
        printf("\n[%d] eval: Table 4's methods on the held-out takes\n", step++);
    {
        cli_eval_opts eo;
        cli_eval_opts_default(&eo);
        eo.optional = 1;
        if (numbered) /* the demo: a short run, its video drawn after */
            eo.resamples = 200, eo.n_plots = 1, eo.videos = 0;
        return cli_run_eval(cmd, corpus, &eo);
    }
}

/* Every stage under one hold of the corpus's writer lock: no other writer
 * comes in between two stages. */
int cli_run_pipeline_columns(const char *cmd, const char *raw_dir, const char *corpus,
                             const char *markerset, const char *truth_dir, int numbered,
                             const char *columns)
{
    int r = cli_corpus_begin(cmd, corpus, "ingest", 1);
    if (r)
        return r;
    r = run_pipeline(cmd, raw_dir, corpus, markerset, truth_dir, numbered, columns);
    cli_corpus_end(corpus, "", r == CLI_OK);
    return r;
}
