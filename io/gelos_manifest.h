/* gelos — the corpus manifest, CORPUS/manifest.json: what later stages add
 * to it.
 *
 * gelos ingest writes the manifest (sessions, takes, their sources and
 * dropouts). Later stages add members to it in place, keeping everything
 * else byte for byte: gelos segment records the test split as
 *
 *   "test_split": {
 *     "stage": "segment",
 *     "seed": 1,
 *     "drawn_from": "takes segmented as A-B-A or C-B-C",
 *     "test": ["s1_u012", ...],
 *     "train": ["s1_u001", ...]
 *   }
 *
 * and gelos annotate reads it from there. A new ingest writes a new
 * manifest without it: the takes changed, so the split must be drawn again.
 */
#ifndef GELOS_MANIFEST_H
#define GELOS_MANIFEST_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A test split. Plain struct the caller owns; release with
 * gelos_split_free. */
typedef struct gelos_split {
    uint64_t seed;
    char *stage;      /* which stage drew it, e.g. "segment" */
    char *drawn_from; /* how the candidates were chosen, for people */
    size_t n_test, n_train;
    char **test;  /* [n_test] take names */
    char **train; /* [n_train] */
} gelos_split;

GELOS_API void gelos_split_free(gelos_split *sp);

/* Record `sp` as the "test_split" member of CORPUS/manifest.json
 * (replacing an older one), rewriting the file atomically. Fails with
 * GELOS_ERR_NOT_FOUND when the corpus has no manifest, GELOS_ERR_FORMAT
 * (with path:line:col) when it is not valid JSON or not an object. */
GELOS_API gelos_status gelos_manifest_set_split(const char *corpus_dir, const gelos_split *sp,
                                                gelos_diag *d);

/* Read the "test_split" member of CORPUS/manifest.json into `sp`
 * (overwritten). GELOS_ERR_NOT_FOUND when there is no manifest or no
 * split in it (d says which), GELOS_ERR_FORMAT when the member is not as
 * above (d names the line). */
GELOS_API gelos_status gelos_manifest_get_split(const char *corpus_dir, gelos_split *sp,
                                                gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
