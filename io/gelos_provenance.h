/* gelos — provenance: what each stage's outputs were made from, so a corpus
 * is always what its inputs say.
 *
 * gelos ingest records in CORPUS/manifest.json, per take, its frames and
 * the FNV-1a 64 hash of takes/<utt>.c3d ("fnv1a64"). Every later stage
 * writes beside its outputs the record of what it read:
 *
 *   clean     CORPUS/clean/inputs.json
 *   segment   CORPUS/segment/inputs.json
 *   annotate  CORPUS/hts/inputs.json
 *   blinks    CORPUS/models/blinks.inputs.json
 *   train     CORPUS/models/<stream>.inputs.json  (stage "train-<stream>":
 *             face, head, method2)
 *
 *   {
 *     "stage": "clean",
 *     "generator": "gelos 0.1.0",
 *     "complete": true,
 *     "options": "max_gap_s=2 short_gap=4 ...",
 *     "takes": [ { "name": "s1_u001", "read": { "takes/s1_u001.c3d": "9f0c..." } }, ... ],
 *     "corpus": { "hts/face/scp/train.scp": "..." }
 *   }
 *
 * paths relative to the corpus, hashes as 16 hex digits. A run writes the
 * record with "complete": false before it writes anything else and the
 * whole record after its last output, so a run that stopped half-way is
 * seen as such.
 *
 * Before a stage reads, gelos_prov_check checks every stage below it, in
 * pipeline order: each take of takes/ is in the manifest with its hash
 * (else its frames in the file against the manifest's are named), and
 * each record holds exactly the takes of takes/, each file it read still
 * with the hash it had. The first stale stage is named with the take and
 * the file, and the command to run again. A record that does not exist
 * (a corpus from an older gelos, a stage not run) is not checked; neither
 * is a manifest take without "fnv1a64".
 */
#ifndef GELOS_PROVENANCE_H
#define GELOS_PROVENANCE_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A record being built. Opaque; gelos_prov_commit or gelos_prov_free. */
typedef struct gelos_prov gelos_prov;

/* Start the record of `stage` ("clean", "segment", "annotate", "blinks",
 * "train-<stream>") for the corpus: its file is replaced by one marked
 * incomplete (its folder created). `options` is the text of the options
 * that change the stage's output (may be NULL). GELOS_ERR_INVALID for an
 * unknown stage, GELOS_ERR_IO when the record cannot be written. */
GELOS_API gelos_status gelos_prov_begin(const char *corpus_dir, const char *stage,
                                        const char *options, gelos_prov **out, gelos_diag *d);

/* Record that the stage read CORPUS/<rel> for take `take` (NULL: for the
 * whole corpus); the file is hashed now. A missing file is
 * GELOS_ERR_NOT_FOUND. */
GELOS_API gelos_status gelos_prov_add(gelos_prov *p, const char *take, const char *rel,
                                      gelos_diag *d);
/* The same with the path made by printf from fmt. */
GELOS_API gelos_status gelos_prov_addf(gelos_prov *p, const char *take, gelos_diag *d,
                                       const char *fmt, ...) GELOS_PRINTF(4, 5);

/* gelos_prov_begin, then gelos_prov_add of "<dir>/<name>.c3d" for each of
 * names[n] (a stage that read one take file per take). */
GELOS_API gelos_status gelos_prov_begin_takes(const char *corpus_dir, const char *stage,
                                              const char *options, const char *dir,
                                              char *const *names, size_t n, gelos_prov **out,
                                              gelos_diag *d);

/* Record that the stage ran for `take` while reading nothing of its own
 * for it (so the take is in the record's take set). */
GELOS_API gelos_status gelos_prov_add_take(gelos_prov *p, const char *take, gelos_diag *d);

/* Write the whole record (atomically) and release p, whatever happens. */
GELOS_API gelos_status gelos_prov_commit(gelos_prov *p, gelos_diag *d);

/* Release a record without writing it (the incomplete one stays). NULL is
 * accepted. */
GELOS_API void gelos_prov_free(gelos_prov *p);

/* Check what `stage` ("clean", ..., "train", "eval") is about to read (see
 * the top of this file): GELOS_OK
 * when every stage below it is current, GELOS_ERR_STALE naming the first
 * stale take and what to run, GELOS_ERR_FORMAT for a record or manifest
 * that cannot be read. */
GELOS_API gelos_status gelos_prov_check(const char *corpus_dir, const char *stage, gelos_diag *d);

/* The takes of the corpus: takes/<utt>.c3d names, sorted (gelos_list_free). */
GELOS_API gelos_status gelos_prov_takes(const char *corpus_dir, char ***names, size_t *n,
                                        gelos_diag *d);

/* Remove DIR/<x><suffix> for every x that is not one of keep[n_keep]
 * (outputs of takes the corpus no longer has). A folder that does not
 * exist holds nothing. GELOS_ERR_IO when one cannot be removed. */
GELOS_API gelos_status gelos_prov_prune(const char *dir, const char *suffix,
                                        const char *const *keep, size_t n_keep, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
