/* Internal interface of segment/: what the corpus stage computes, handed
 * to the report writers. Not installed. */
#ifndef GELOS_SEGMENT_INTERNAL_H
#define GELOS_SEGMENT_INTERNAL_H

#include "gelos_provenance.h"
#include "gelos_segment.h"

#define SEG_N_VARIANTS 5
#define SEG_KMAX_FACE 15
#define SEG_SEQ_LEN 128

enum { SEG_V_GMM = 0, SEG_V_GMM_MIN, SEG_V_VITERBI, SEG_V_VITERBI_MIN, SEG_V_REFINED };

/* The EM's branch-free e^x for x <= 0 (0 below -40), for the tests. */
double seg_exp_nonpos(double x);

typedef struct seg_take {
    char seq[SEG_N_VARIANTS][SEG_SEQ_LEN]; /* class sequence of each variant */
    double uncertain;      /* share of frames whose best posterior is below the threshold */
    double mean_post;      /* mean best posterior */
    double neutral_margin; /* refined labels: the smallest |mean log-likelihood ratio of
                            * A to C| (nats per frame) over the take's A and C runs;
                            * INFINITY when it has none */
    int flag_rare, flag_uncertain;
    int has_truth;
    char truth_seq[SEG_SEQ_LEN];
    int correct[SEG_N_VARIANTS];
    size_t agree[SEG_N_VARIANTS]; /* frames agreeing with the truth */
    int test;                     /* in the test split */
} seg_take;

typedef struct seg_distinct {
    char seq[SEG_SEQ_LEN];
    size_t count;
} seg_distinct;

typedef struct seg_result {
    const gelos_segment_opts *o;
    const char *corpus_dir;
    char *out_dir;
    const gelos_corpus_data *sd; /* the index; no matrices */
    size_t n_fit;                /* frames the models were fitted on */
    gelos_pca_model face, head;
    double face_rmse[SEG_KMAX_FACE + 1];
    double head_rmse[7];
    double marker_std[4][1024 / 3 + 1]; /* per PC 1..4, per marker (<= 341 markers) */
    double *pc;                         /* [n][4] face PC1..PC4 of every frame */
    gelos_gmm gmm;
    int cls_of[3];
    gelos_gmm gmm_refined; /* refine_k components (k = 0 when off) */
    int cls_refined[64];
    double neutral_pc[2];         /* PC1-PC2 of the neutral face */
    uint8_t *cls[SEG_N_VARIANTS]; /* [n] frame classes of each variant */
    uint8_t *truth;               /* [n] truth classes, NULL without truth */
    int chosen;                   /* variant written to labels/ */
    seg_take *takes;              /* [n_takes] */
    size_t n_distinct;
    seg_distinct *distinct; /* sequences of the chosen variant, most frequent first */
    size_t seq_count[GELOS_N_SEQ];
    size_t n_flagged, n_test;
    gelos_segment_score_result score[SEG_N_VARIANTS];
    size_t n_truth_takes;
    size_t min_frames;     /* minimum duration in frames at the corpus rate */
    double rate;           /* frames per second of the first take */
    double seconds[5];     /* load, pca, gmm, label, report */
    double seconds_refine; /* the refined GMM's fit, part of seconds[3] */
} seg_result;

gelos_status seg_write_reports(seg_result *r, gelos_diag *d);
gelos_status seg_write_pictures(seg_result *r, gelos_diag *d);
/* The record of what segment read (io/gelos_provenance.h): begun before
 * the labels are written; committed (after labels of takes no longer read
 * are removed) after the last output. seg_prov_commit releases p. */
gelos_status seg_prov_begin(seg_result *r, gelos_prov **p, gelos_diag *d);
gelos_status seg_prov_commit(seg_result *r, gelos_prov *p, gelos_diag *d);

#endif
