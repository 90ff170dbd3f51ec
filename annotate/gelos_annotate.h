/* gelos — annotate: head-oscillation units inside laughs, full-context
 * labels, the HTS-ready corpus, review pictures, and the annotator's round
 * trip through Praat TextGrid and ELAN EAF (Çakmak & Dutoit, sections 4.2
 * and 5).
 *
 * Stages, each callable alone:
 *   gelos_osc_minima        oriented head PC1 of a laugh -> oscillation boundaries
 *   gelos_head_units        + face classes -> neutral / osc units of a take
 *   gelos_face_units        face classes -> A / B / C units
 *   gelos_face_full_label,
 *   gelos_head_full_label   a unit and its neighbours -> full-context label
 *   gelos_face_questions,
 *   gelos_head_questions    question sets for decision-tree clustering
 *   gelos_dynamic_features  statics -> statics, delta, delta-delta
 *   gelos_osc_score_take    found head units vs ground truth
 * and the corpus-level calls gelos_annotate_corpus and
 * gelos_annotate_import.
 *
 * Head PC1 orientation. The paper puts oscillation boundaries at the local
 * minima of head PC1 (the maxima of PC2). The sign of a principal
 * component is arbitrary, so gelos orients PC1 to correlate positively
 * with head pitch (gelos Euler convention: a forward nod is positive, a
 * backward tilt negative; core/gelos_take.h). A laugh tilts the head back
 * and each shake is a forward bounce between two moments of greatest
 * backward tilt: those moments, the minima of the oriented PC1, are the
 * boundaries. The sign used is reported (summary.head_sign).
 *
 * PC1 also carries the head's translations (the tilt turns about the neck,
 * the body bounces with each laugh pulse), and the minima of a shake are
 * flat, so PC1's lowest frame can sit a few frames from the moment of
 * greatest tilt (on the synthetic corpus, within 3 frames only 86-91 % of
 * the time). By default PC1 decides which minima are boundaries, as in the
 * paper, and each boundary is then placed at the pitch minimum within
 * 80 ms (GELOS_OSC_PC1_PITCH); GELOS_OSC_PC1 keeps PC1's frames.
 *
 * Full-context label formats (no label starts with a digit; every label is
 * shorter than 1024 bytes, hts_engine's limit):
 *
 *   face   L-C+R               L, C, R in {A, B, C}, or x before the first
 *                              / after the last unit.      e.g.  x-A+B
 *   head   LL^L-C+R=RR@P_N     LL, L, C, R, RR in {neutral, osc, x} (the
 *                              two units before, the unit, the two after);
 *                              P = 1-based position of an oscillation in its
 *                              laugh, N = oscillations in that laugh, 1..4,
 *                              or 5 for five or more (the paper groups them);
 *                              both x for a neutral unit.
 *                              e.g.  neutral^osc-osc+osc=osc@2_5
 *
 * An oscillation's laugh is the run of consecutive osc units it belongs to.
 */
#ifndef GELOS_ANNOTATE_H
#define GELOS_ANNOTATE_H

#include "gelos_figure.h"
#include "gelos_hts.h"
#include "gelos_htk.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- oscillations ------------------------------------------------------------ */

typedef struct gelos_osc_opts {
    double min_period;     /* s between two boundaries, default 0.2 */
    double min_prominence; /* a minimum must lie this far below the maxima on both sides,
                              as a fraction of the laugh's robust PC1 range, default 0.06 */
    double margin;         /* s: minima this far outside the face's B run still count
                              (the face's B onset lags the head's first tilt), default 0.3 */
    double smooth;         /* s: width of the moving average applied first, default 0.05 */
    double refine;         /* s: a boundary moves to the lowest point of the refining
                              signal (pitch) within this distance, default 0.08 */
} gelos_osc_opts;

/* What the corpus stage detects boundaries on. */
typedef enum gelos_osc_signal {
    GELOS_OSC_PC1_PITCH = 0, /* minima of oriented head PC1 (the paper), each moved to the
                                nearest pitch minimum within opts.refine (default) */
    GELOS_OSC_PC1 = 1,       /* minima of oriented head PC1 alone */
    GELOS_OSC_PITCH = 2      /* minima of head pitch alone */
} gelos_osc_signal;

GELOS_API void gelos_osc_opts_default(gelos_osc_opts *o);

/* Oscillation boundaries of one laugh: local minima of s (oriented head
 * PC1, n frames at `rate`) in [b0 - margin, b1 + margin), kept when their
 * prominence is at least min_prominence x the laugh's range (5th to 95th
 * percentile) and no deeper minimum lies within min_period. Frame indices in
 * increasing order into minima[max]; *n_min receives how many there are (it
 * may exceed max, then only max are stored). GELOS_ERR_INVALID for b0 >= b1
 * or b1 > n. */
GELOS_API gelos_status gelos_osc_minima(const double *s, size_t n, double rate, size_t b0,
                                        size_t b1, const gelos_osc_opts *o, size_t *minima,
                                        size_t max, size_t *n_min);

/* ---- units --------------------------------------------------------------------- */

enum { GELOS_HEAD_NEUTRAL = 0, GELOS_HEAD_OSC = 1 };
/* "neutral", "osc" */
GELOS_API const char *gelos_head_unit_name(int cls);

typedef struct gelos_unit {
    size_t start, end; /* frames [start, end) */
    int cls;           /* face: GELOS_CLASS_A/B/C (0/1/2); head: GELOS_HEAD_* */
    unsigned pos;      /* head osc: 1-based position in its laugh, else 0 */
    unsigned count;    /* head osc: oscillations in its laugh, else 0 */
} gelos_unit;

typedef struct gelos_units {
    size_t n, cap;
    gelos_unit *u; /* owned, contiguous, covering [0, n_frames) */
} gelos_units;

GELOS_API void gelos_units_init(gelos_units *u);
GELOS_API void gelos_units_free(gelos_units *u);

/* Face units: the runs of cls[n] (0/1/2). `out` is overwritten. */
GELOS_API gelos_status gelos_face_units(const uint8_t *cls, size_t n, gelos_units *out);

/* Move each boundary minima[i] to the lowest point of r[n] within
 * `window` frames, keeping them in increasing order, at least one frame
 * apart. */
GELOS_API void gelos_osc_refine(const double *r, size_t n, size_t window, size_t *minima,
                                size_t n_min);

/* Head units of a take: inside every B run of face_cls, oscillations
 * between successive boundaries of gelos_osc_minima on s (oriented head
 * PC1 [n]), refined on `refine` [n] (head pitch; NULL: not refined);
 * neutral elsewhere (adjacent neutral stretches merged). `out` is
 * overwritten. */
GELOS_API gelos_status gelos_head_units(const double *s, const double *refine, size_t n,
                                        double rate, const uint8_t *face_cls,
                                        const gelos_osc_opts *o, gelos_units *out);

/* Recompute pos/count of head units from runs of consecutive osc units. */
GELOS_API void gelos_head_units_number(gelos_units *u);

/* Units from a mono label file (face: A/B/C; head: neutral/osc), times
 * rounded to frames at `rate`, clipped to n_frames and made contiguous.
 * GELOS_ERR_FORMAT naming the segment for an unknown label. */
GELOS_API gelos_status gelos_units_from_lab(const gelos_htk_lab *lab, int head, double rate,
                                            size_t n_frames, gelos_units *out, gelos_diag *d);

/* ---- labels -------------------------------------------------------------------- */

/* Full-context label of unit i into buf[size] (formats above); returns the
 * length it needed (a label never needs 1024 bytes). */
GELOS_API size_t gelos_face_full_label(const gelos_units *u, size_t i, char *buf, size_t size);
GELOS_API size_t gelos_head_full_label(const gelos_units *u, size_t i, char *buf, size_t size);

/* HTK label file of the units (100 ns units at `rate` frames per second),
 * mono names or full-context labels. `lab` is overwritten. */
GELOS_API gelos_status gelos_units_to_lab(const gelos_units *u, int head, int full, double rate,
                                          gelos_htk_lab *lab);

/* Question sets (appended to qs). Face: L-, C-, R- of every class and x.
 * Head: LL-, L-, C-, R-, RR- of every unit and x; Pos==k and Pos<=k for
 * k = 1..max_pos; Num==k, Num<=k for k = 1..5; Pos==x, Num==x. */
GELOS_API gelos_status gelos_face_questions(gelos_hts_qset *qs);
GELOS_API gelos_status gelos_head_questions(unsigned max_pos, gelos_hts_qset *qs);

/* ---- features ------------------------------------------------------------------ */

/* out[n][3 * dim] = statics, delta (window -0.5 0 0.5), delta-delta
 * (window 1 -2 1) of x[n][dim]. Edges: a frame outside [0, n) takes the
 * value of the nearest frame (the convention of SPTK's `delta -d`). The
 * dynamic rows are computed in double from the statics rounded to float32,
 * as SPTK computes them from a float file, so they agree bit for bit. */
GELOS_API void gelos_dynamic_features(const double *x, size_t n, size_t dim, float *out);

/* ---- scoring ------------------------------------------------------------------- */

typedef struct gelos_osc_score {
    size_t n_takes;
    size_t n_true, n_found, n_match; /* boundaries */
    double precision, recall, f1;
    size_t n_laughs, n_count_exact; /* laughs of the truth face labels */
    double count_exact_rate;
    size_t table_found[6]; /* laughs with 0, 1, 2, 3, 4, >=5 oscillations found */
    size_t table_true[6];
} gelos_osc_score;

/* Boundaries are the starts and ends of osc units; a found boundary
 * matches at most one true boundary within tol frames (greedy, nearest
 * first). A laugh is a B run of truth_face; its count is the osc units whose
 * middle lies in it (extended by `margin` seconds each side). Adds to acc;
 * call gelos_osc_score_finish to compute the rates. */
GELOS_API gelos_status gelos_osc_score_take(const gelos_units *found, const gelos_units *true_head,
                                            const gelos_units *true_face, double rate, size_t tol,
                                            double margin, gelos_osc_score *acc);
GELOS_API void gelos_osc_score_finish(gelos_osc_score *acc);

/* ---- the corpus stage ---------------------------------------------------------- */

typedef struct gelos_annotate_opts {
    gelos_osc_opts osc;
    gelos_osc_signal signal;       /* default GELOS_OSC_PC1_PITCH */
    const char *face_labels_dir;   /* <utt>.face.lab; NULL: CORPUS/segment/labels */
    const char *truth_dir;         /* score head units against DIR/<utt>.head.lab when set */
    size_t n_pcs;                  /* statics per stream, default 4 */
    int write_hts;                 /* CORPUS/hts/, default 1 */
    int review;                    /* CORPUS/review/, default 1 */
    gelos_figure_sink figure_sink; /* draws the review pictures (render's
                                    * gelos_figure_sink_png); NULL, the default: only
                                    * the index is written */
    void *figure_ud;
    int exports;           /* CORPUS/annotations/, default 1 */
    int textgrid, eaf;     /* export formats, default 1 and 1 */
    size_t n_test;         /* test takes when the manifest has no test_split, 19 */
    uint64_t split_seed;   /* default 1 */
    const char *only;      /* one take, or NULL for all (exports and review) */
    const char *video_ext; /* the index shows review/<utt>.<ext>: "mp4" or "webm" played
                              in the page, "avi" linked; NULL: no videos (default) */
    unsigned threads;      /* review pictures drawn by this many workers at once (the
                              figure sink is called from each), 0 = one per CPU
                              (default); the bytes written do not depend on it */
} gelos_annotate_opts;

GELOS_API void gelos_annotate_opts_default(gelos_annotate_opts *o);

typedef struct gelos_annotate_summary {
    size_t n_takes, n_frames;
    size_t n_laughs, n_osc;
    size_t osc_table[6]; /* laughs with 0, 1, 2, 3, 4, >=5 oscillations (paper Table 3) */
    size_t n_train, n_test;
    size_t n_corrected;              /* takes whose labels come from imported corrections */
    size_t n_stale;                  /* ... whose data changed since the correction was made */
    size_t n_edited_kept;            /* exports left alone: edited since written and not imported */
    size_t n_full_face, n_full_head; /* distinct full-context labels */
    int head_sign;                   /* +1 / -1: sign applied to head PC1 (see above) */
    double head_pitch_corr;          /* correlation of the oriented PC1 with pitch */
    int face_model_from_segment, head_model_from_segment;
    int scored;
    gelos_osc_score score;
} gelos_annotate_summary;

/* Run the stage on a corpus folder. Reads CORPUS/clean/ (or takes/), the
 * PCA models CORPUS/segment/pca_face.txt and pca_head.txt (fitted here when
 * absent), face labels (opts.face_labels_dir or CORPUS/segment/labels),
 * the test split in CORPUS/manifest.json (drawn here like gelos segment
 * does when absent), and CORPUS/corrections/. Writes, as selected:
 *   CORPUS/hts/{face,head}/     HTS demo layout: labels/{mono,full}/<utt>.lab,
 *                               labels/{mono,full}.mlf, lists/{mono,full,full_all}.list,
 *                               questions/questions_qst001.hed, cmp/<utt>.cmp,
 *                               win/pc.win{1,2,3}, scp/{train,test}.scp, manifest.json
 *   CORPUS/hts/report.txt, report.json   oscillations per laugh (Table 3), scores
 *   CORPUS/review/<utt>.png, index.html  pictures, takes sorted by need of review
 *   CORPUS/annotations/<utt>.TextGrid, <utt>.eaf, <utt>.wav   for Praat and ELAN
 * Corrections in CORPUS/corrections/ (gelos_annotate_import) replace the
 * automatic labels of their take and are never written by this call; when
 * the take's data changed since, a warning says so. An export edited since
 * gelos wrote it (and not imported) is left alone, with a warning.
 * `summary` and `progress` may be NULL. */
GELOS_API gelos_status gelos_annotate_corpus(const char *corpus_dir, const gelos_annotate_opts *o,
                                             gelos_progress_fn progress, void *ud,
                                             gelos_annotate_summary *summary, gelos_diag *d);

/* Import a corrected TextGrid or EAF (by extension, else by content) for
 * take `utt` (NULL: the file's stem): its "face" tier (A/B/C) and/or "head"
 * tier (neutral/osc) become CORPUS/corrections/<utt>.face.lab / .head.lab,
 * with <utt>.meta recording the source and a hash of the take's data
 * (CORPUS/clean/<utt>.c3d, else takes/<utt>.c3d). GELOS_ERR_NOT_FOUND when
 * the take or both tiers are missing, GELOS_ERR_FORMAT (with the tier and
 * time) for an unknown label. *tiers (may be NULL) receives 1 face, 2 head,
 * 3 both. */
GELOS_API gelos_status gelos_annotate_import(const char *corpus_dir, const char *path,
                                             const char *utt, int *tiers, gelos_diag *d);

/* 64-bit FNV-1a hash of a file's bytes as 16 hex digits into hex[17]. */
GELOS_API gelos_status gelos_annotate_file_hash(const char *path, char hex[17], gelos_diag *d);

/* CORPUS/corrections/<utt>.meta, what gelos_annotate_import records beside
 * a take's corrections ("key value" lines; format in annotate/meta.c).
 * Plain struct; release with gelos_annotate_meta_free (NULL accepted). */
typedef struct gelos_annotate_meta {
    char data_hash[17];   /* FNV-1a of the take's data when imported; "" absent */
    char source_hash[17]; /* FNV-1a of the imported file; "" absent */
    char *data_file;      /* relative to the corpus; owned, NULL absent */
    char *source;         /* the imported file; owned, NULL absent */
    int tiers;            /* 1 face, 2 head, 3 both */
} gelos_annotate_meta;

GELOS_API void gelos_annotate_meta_free(gelos_annotate_meta *m);
/* The three doors. Errors (GELOS_ERR_FORMAT) give the line and what was
 * expected: a hash not of 16 hex digits, a key twice, an empty path, an
 * unknown tier. Unknown keys are skipped. `m` is overwritten; on failure
 * it is left empty. */
GELOS_API gelos_status gelos_annotate_meta_read_src(gelos_src *s, gelos_annotate_meta *m,
                                                    gelos_diag *d);
GELOS_API gelos_status gelos_annotate_meta_read_path(const char *path, gelos_annotate_meta *m,
                                                     gelos_diag *d);
GELOS_API gelos_status gelos_annotate_meta_read_mem(const void *data, size_t n, const char *name,
                                                    gelos_annotate_meta *m, gelos_diag *d);
/* The file's text for `m` (hashes lower-case), or NULL when out of memory;
 * free with gelos_free. Read back it gives `m` again. */
GELOS_API char *gelos_annotate_meta_format(const gelos_annotate_meta *m);

/* CORPUS/annotations/.gelos/<file>.fnv: the FNV-1a of the version of
 * <file> gelos writes and of the one it replaces (at most two, one per
 * line, lower-cased when read). */
typedef struct gelos_annotate_record {
    size_t n;
    char hash[2][17];
} gelos_annotate_record;

/* `r` is overwritten; left empty (n = 0) on failure (GELOS_ERR_FORMAT with
 * the line for a line that is not 16 hex digits or a third hash). */
GELOS_API gelos_status gelos_annotate_record_read_path(const char *path, gelos_annotate_record *r,
                                                       gelos_diag *d);
GELOS_API gelos_status gelos_annotate_record_read_mem(const void *data, size_t n, const char *name,
                                                      gelos_annotate_record *r, gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
