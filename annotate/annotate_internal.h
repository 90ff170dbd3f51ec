/* annotate/: what corpus.c shares with export.c, review.c and import.c. */
#ifndef GELOS_ANNOTATE_INTERNAL_H
#define GELOS_ANNOTATE_INTERNAL_H

#include "gelos_annotate.h"
#include "gelos_provenance.h"

/* Per-frame review bits. */
enum { ANN_FLAG_FILLED = 1, ANN_FLAG_REVIEW = 2 };

/* One take as the stage sees it. */
typedef struct ann_take {
    const char *name;
    double rate;
    size_t n, off; /* frames, first row in the corpus matrices */
    uint8_t *cls;  /* [n] face classes */
    gelos_units face, head;
    uint8_t *flags;  /* [n] ANN_FLAG_* or NULL when not loaded */
    char *audio;     /* WAV of the take or NULL */
    char *data_path; /* clean/ or takes/ C3D the data came from */
    char data_hash[17];
    int corrected; /* labels from CORPUS/corrections/ */
    int stale;     /* ... made on other data */
    int test, train;
    char seq[128];
    size_t n_filled, n_review; /* frames */
    double review_score;
} ann_take;

/* Everything the writers need about the corpus. */
typedef struct ann_corpus {
    const char *dir;
    const gelos_annotate_opts *o;
    size_t n_takes;
    ann_take *takes;
    size_t k;        /* PCs kept */
    double *face_pc; /* [N][k] */
    double *head_pc; /* [N][k], PC1 oriented (head_sign applied) */
    double *pitch;   /* [N] head pitch */
    double *m2;      /* [N][k + 3]: Method 2 statics (face + head translation PCs,
                        head rotations) */
    int head_sign;
} ann_corpus;

char *ann_path(const char *a, const char *b, const char *c);
int ann_exists(const char *path);

/* annotations/<utt>.TextGrid / .eaf (+ .wav), skipping edited files. */
gelos_status ann_export_take(const ann_corpus *c, ann_take *t, size_t *n_kept, gelos_diag *d);
/* review/<utt>.png */
gelos_status ann_review_take(const ann_corpus *c, const ann_take *t, gelos_diag *d);
/* review/<utt>.png of takes[idx[0..n-1]] on `threads` workers (0: one per
 * CPU, at most ANN_MAX_THREADS), o->figure_sink called from all of them; the
 * first failing take in idx's order gives the status and d. */
#define ANN_MAX_THREADS 16
gelos_status ann_review_takes(const ann_corpus *c, const size_t *idx, size_t n, unsigned threads,
                              gelos_progress_fn progress, void *ud, gelos_diag *d);
/* hts/inputs.json (io/gelos_provenance.h): begun before the HTS corpus is
 * written, committed after it, when the HTS files of takes the corpus no
 * longer has are removed; ann_prov_commit releases p. */
gelos_status ann_prov_begin(const ann_corpus *c, const char *face_dir, gelos_prov **p,
                            gelos_diag *d);
gelos_status ann_prov_commit(const ann_corpus *c, gelos_prov *p, gelos_diag *d);
/* Remove <dirs[i]>/<x><suffixes[i]> under the corpus for every x that is
 * not one of its takes. */
gelos_status ann_prune(const ann_corpus *c, const char *const *dirs, const char *const *suffixes,
                       size_t n, gelos_diag *d);
/* The annotations and their records of takes the corpus no longer has,
 * but for the TextGrid or EAF an annotator edited (kept, counted in
 * *n_kept). */
gelos_status ann_export_prune(const ann_corpus *c, size_t *n_kept, gelos_diag *d);
/* review/index.html */
gelos_status ann_review_index(const ann_corpus *c, gelos_diag *d);

#endif
