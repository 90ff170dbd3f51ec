/* The small corpus the corpus-stage tests start from: gelos synth's takes
 * (C3D only: no Motive CSV, no WAV) ingested with the avlasyn33 marker
 * set, as `gelos synth` then `gelos ingest` make it. Linked into the tests
 * that use it (tests/CMakeLists.txt); the checks stay in the tests. */
#ifndef GELOS_FIXTURE_CORPUS_H
#define GELOS_FIXTURE_CORPUS_H

#include <stddef.h>
#include <stdint.h>

#include "gelos_core.h"

typedef struct fixture_corpus {
    char raw[600];    /* GELOS_TEST_TMP/<name>/raw: synth's takes and truth/ */
    char corpus[600]; /* GELOS_TEST_TMP/<name>/corpus: the ingested corpus (takes/) */
} fixture_corpus;

/* n_utterances takes of synth seed `seed` written to fc->raw and ingested
 * into fc->corpus, both under GELOS_TEST_TMP/<name> and removed first (an
 * earlier run's corpus never stands in for this one). GELOS_OK, or the
 * status of the first step that failed with d saying which step (synth,
 * the marker set, the scan, ingest) and why. */
gelos_status fixture_corpus_make(const char *name, unsigned n_utterances, uint64_t seed,
                                 fixture_corpus *fc, gelos_diag *d);

#endif
