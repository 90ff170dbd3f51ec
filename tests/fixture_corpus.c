/* The small synthetic corpus of fixture_corpus.h: synth, then ingest. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixture_corpus.h"
#include "gelos_ingest.h"
#include "gelos_markerset.h"
#include "gelos_synth.h"

gelos_status fixture_corpus_make(const char *name, unsigned n_utterances, uint64_t seed,
                                 fixture_corpus *fc, gelos_diag *d)
{
    const char *in[1];
    gelos_synth_opts so;
    gelos_ingest_list l;
    gelos_markerset ms;
    gelos_status st;
    char cmd[1400];
    snprintf(fc->raw, sizeof fc->raw, "%s/%s/raw", GELOS_TEST_TMP, name);
    snprintf(fc->corpus, sizeof fc->corpus, "%s/%s/corpus", GELOS_TEST_TMP, name);
    /* an earlier run's corpus must not stand in for one that fails to build */
    snprintf(cmd, sizeof cmd, "rm -rf '%s' '%s'", fc->raw, fc->corpus);
    if (system(cmd) != 0)
        return gelos_diag_set(d, GELOS_ERR_IO, fc->raw, 0, 0, -1,
                              "fixture %s: cannot remove the earlier run's folders", name);
    gelos_synth_opts_default(&so);
    so.n_utterances = n_utterances;
    so.seed = seed;
    so.write_csv = 0;
    so.write_wav = 0;
    if ((st = gelos_synth_corpus(fc->raw, &so, NULL, NULL, d))) {
        gelos_diag_prefix(d, "fixture %s: synth: ", name);
        return st;
    }
    in[0] = fc->raw;
    memset(&ms, 0, sizeof ms);
    l.n = 0;
    l.items = NULL;
    if ((st = gelos_markerset_load("avlasyn33", &ms, d)))
        gelos_diag_prefix(d, "fixture %s: the marker set: ", name);
    else if ((st = gelos_ingest_scan(in, 1, &l, d)))
        gelos_diag_prefix(d, "fixture %s: scan: ", name);
    else if ((st = gelos_ingest_run(&l, fc->corpus, &ms, NULL, NULL, NULL, d)))
        gelos_diag_prefix(d, "fixture %s: ingest: ", name);
    gelos_ingest_list_free(&l);
    gelos_markerset_free(&ms);
    return st;
}
