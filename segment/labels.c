/* From GMM components to labels: naming the classes, temporal smoothing
 * (Viterbi with a switching penalty), the minimum class duration, runs,
 * sequences, HTK label files and scoring against ground truth. */
#include <dirent.h>
#include <math.h>
#include <string.h>

#include "gelos_segment.h"

static double det_of(const double *S, size_t dim)
{
    /* the determinant from the Cholesky factor would need the factor; the
     * covariances here are small, so expand directly for 1-3 dims and use
     * the product of the Cholesky diagonal otherwise */
    if (dim == 1)
        return S[0];
    if (dim == 2)
        return S[0] * S[3] - S[1] * S[2];
    return NAN;
}

gelos_status gelos_gmm_map_classes(const gelos_gmm *g, const double *neutral, int cls_of[3])
{
    size_t c, j, b = 0, dim = g->dim;
    double best = -1, gv[3];
    int rest[2], nr = 0;
    if (g->k != 3)
        return GELOS_ERR_INVALID;
    for (c = 0; c < 3; c++) {
        double dd = 0;
        for (j = 0; j < dim; j++) {
            double e = g->means[c * dim + j] - (neutral ? neutral[j] : 0.0);
            dd += e * e;
        }
        if (dd > best) {
            best = dd;
            b = c;
        }
        gv[c] = det_of(g->covs + c * dim * dim, dim);
        if (!isfinite(gv[c])) {
            const double *L = g->chol + c * dim * dim;
            double p = 1;
            for (j = 0; j < dim; j++)
                p *= L[j * dim + j] * L[j * dim + j];
            gv[c] = p;
        }
    }
    for (c = 0; c < 3; c++)
        if (c != b)
            rest[nr++] = (int)c;
    cls_of[b] = GELOS_CLASS_B;
    if (gv[rest[0]] <= gv[rest[1]]) {
        cls_of[rest[0]] = GELOS_CLASS_A;
        cls_of[rest[1]] = GELOS_CLASS_C;
    } else {
        cls_of[rest[1]] = GELOS_CLASS_A;
        cls_of[rest[0]] = GELOS_CLASS_C;
    }
    return GELOS_OK;
}

gelos_status gelos_gmm_map_classes_near(const gelos_gmm *g, int *cls_of)
{
    size_t c, a = 0, i, j, dim = g->dim;
    double best = INFINITY, y[64];
    if (g->k < 2 || dim > 64)
        return GELOS_ERR_INVALID;
    for (c = 0; c < g->k; c++) {
        const double *L = g->chol + c * dim * dim;
        double ld = 0;
        for (j = 0; j < dim; j++)
            ld += 2 * log(L[j * dim + j]);
        if (ld < best) {
            best = ld;
            a = c;
        }
    }
    for (c = 0; c < g->k; c++) {
        const double *L = g->chol + c * dim * dim, *mu = g->means + c * dim;
        const double *ma = g->means + a * dim;
        double m2 = 0;
        if (c == a) {
            cls_of[c] = GELOS_CLASS_A;
            continue;
        }
        /* Mahalanobis distance of A's mean under component c */
        for (i = 0; i < dim; i++) {
            double v = ma[i] - mu[i];
            for (j = 0; j < i; j++)
                v -= L[i * dim + j] * y[j];
            y[i] = v / L[i * dim + i];
            m2 += y[i] * y[i];
        }
        cls_of[c] = sqrt(m2) < 2.5 ? GELOS_CLASS_C : GELOS_CLASS_B;
    }
    return GELOS_OK;
}

void gelos_gmm_class_scores(const double *joint, size_t n, size_t k, const int *cls_of,
                            double *score)
{
    size_t i, c;
    int q;
    for (i = 0; i < n; i++) {
        const double *jr = joint + i * k;
        for (q = 0; q < 3; q++) {
            double mx = -INFINITY, s = 0;
            for (c = 0; c < k; c++)
                if (cls_of[c] == q && jr[c] > mx)
                    mx = jr[c];
            if (mx == -INFINITY) {
                score[i * 3 + q] = -1e300;
                continue;
            }
            for (c = 0; c < k; c++)
                if (cls_of[c] == q)
                    s += exp(jr[c] - mx);
            score[i * 3 + q] = mx + log(s);
        }
    }
}

gelos_status gelos_seg_viterbi_pairs(const double *score, size_t n, const double *penalty,
                                     uint8_t *path)
{
    uint8_t *back;
    double v[3], nv[3];
    size_t t;
    int s, p;
    if (n == 0)
        return GELOS_OK;
    back = gelos_mallocarray(n * 3, sizeof *back);
    if (!back)
        return GELOS_ERR_NOMEM;
    for (s = 0; s < 3; s++) {
        v[s] = score[s];
        back[s] = (uint8_t)s;
    }
    for (t = 1; t < n; t++) {
        for (s = 0; s < 3; s++) {
            double bestv = -INFINITY;
            int bp = s;
            for (p = 0; p < 3; p++) {
                double c = v[p] - (p == s ? 0.0 : penalty[p * 3 + s]);
                if (c > bestv) {
                    bestv = c;
                    bp = p;
                }
            }
            nv[s] = bestv + score[t * 3 + s];
            back[t * 3 + s] = (uint8_t)bp;
        }
        for (s = 0; s < 3; s++)
            v[s] = nv[s];
    }
    s = 0;
    for (p = 1; p < 3; p++)
        if (v[p] > v[s])
            s = p;
    for (t = n; t-- > 0;) {
        path[t] = (uint8_t)s;
        s = back[t * 3 + s];
    }
    gelos_free(back);
    return GELOS_OK;
}

gelos_status gelos_seg_viterbi(const double *score, size_t n, double penalty, uint8_t *path)
{
    const double pen[9] = {0, penalty, penalty, penalty, 0, penalty, penalty, penalty, 0};
    return gelos_seg_viterbi_pairs(score, n, pen, path);
}

void gelos_seg_min_duration(uint8_t *cls, size_t n, const double *score, size_t min_frames)
{
    /* On the list of runs: the shortest run under the minimum is given to a
     * neighbour, and equal neighbours are merged; repeat. Runs only grow, so
     * this ends; it costs O(runs^2), not O(runs * frames). */
    gelos_seg_run *r;
    size_t nr, i, f;
    if (n == 0 || min_frames < 2)
        return;
    nr = gelos_seg_runs(cls, n, NULL, 0);
    r = gelos_mallocarray(nr, sizeof *r);
    if (!r)
        return; /* out of memory: the classes stay as they were */
    gelos_seg_runs(cls, n, r, nr);
    while (nr > 1) {
        size_t j = nr, best = (size_t)-1, lo, hi;
        uint8_t to;
        for (i = 0; i < nr; i++) {
            size_t len = r[i].end - r[i].start;
            if (len < min_frames && len < best) {
                best = len;
                j = i;
            }
        }
        if (j == nr)
            break;
        if (j > 0 && j + 1 < nr && r[j - 1].cls != r[j + 1].cls) {
            uint8_t cl = r[j - 1].cls, cr = r[j + 1].cls;
            if (score) {
                double sl = 0, sr = 0;
                for (f = r[j].start; f < r[j].end; f++) {
                    sl += score[f * 3 + cl];
                    sr += score[f * 3 + cr];
                }
                to = sl >= sr ? cl : cr;
            } else {
                to = r[j - 1].end - r[j - 1].start >= r[j + 1].end - r[j + 1].start ? cl : cr;
            }
        } else {
            to = j > 0 ? r[j - 1].cls : r[j + 1].cls;
        }
        r[j].cls = to;
        /* merge j with equal neighbours */
        lo = j > 0 && r[j - 1].cls == to ? j - 1 : j;
        hi = j + 1 < nr && r[j + 1].cls == to ? j + 1 : j;
        r[lo].end = r[hi].end;
        memmove(r + lo + 1, r + hi + 1, (nr - hi - 1) * sizeof *r);
        nr -= hi - lo;
    }
    for (i = 0; i < nr; i++)
        for (f = r[i].start; f < r[i].end; f++)
            cls[f] = r[i].cls;
    gelos_free(r);
}

/* ---- scoring ---------------------------------------------------------------- */

gelos_status gelos_segment_score_take(const uint8_t *cls, size_t n, double rate,
                                      const gelos_htk_lab *truth, gelos_segment_score_result *r,
                                      gelos_diag *d)
{
    uint8_t *tc;
    size_t i, agree = 0;
    char s1[256], s2[256];
    gelos_status st;
    if (n == 0)
        return GELOS_OK;
    tc = gelos_mallocarray(n, 1);
    if (!tc)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    st = gelos_seg_from_lab(truth, rate, tc, n, d);
    if (st) {
        gelos_free(tc);
        return st;
    }
    for (i = 0; i < n; i++) {
        agree += tc[i] == cls[i];
        r->confusion[tc[i]][cls[i] < 3 ? cls[i] : 0]++;
    }
    gelos_seg_sequence(tc, n, s1, sizeof s1);
    gelos_seg_sequence(cls, n, s2, sizeof s2);
    r->n_takes++;
    r->n_frames += n;
    r->n_frames_agree += agree;
    r->n_seq_correct += strcmp(s1, s2) == 0;
    r->frame_agreement = r->n_frames ? (double)r->n_frames_agree / (double)r->n_frames : 0;
    r->sequence_accuracy = r->n_takes ? (double)r->n_seq_correct / (double)r->n_takes : 0;
    gelos_free(tc);
    return GELOS_OK;
}

static int ends_with(const char *s, const char *suffix)
{
    size_t a = strlen(s), b = strlen(suffix);
    return a >= b && strcmp(s + a - b, suffix) == 0;
}

gelos_status gelos_segment_score(const char *labels_dir, const char *truth_dir, double rate,
                                 gelos_segment_score_result *r, gelos_diag *d)
{
    DIR *dp;
    struct dirent *e;
    gelos_status st = GELOS_OK;
    memset(r, 0, sizeof *r);
    dp = opendir(labels_dir);
    if (!dp)
        return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, labels_dir, 0, 0, -1,
                              "cannot read the labels folder");
    while (st == GELOS_OK && (e = readdir(dp)) != NULL) {
        char *pl = NULL, *pt = NULL;
        gelos_htk_lab found, truth;
        uint8_t *cls = NULL;
        size_t n;
        if (e->d_name[0] == '.' || !ends_with(e->d_name, ".face.lab"))
            continue;
        gelos_htk_lab_init(&found);
        gelos_htk_lab_init(&truth);
        pl = gelos_asprintf("%s/%s", labels_dir, e->d_name);
        pt = gelos_asprintf("%s/%s", truth_dir, e->d_name);
        if (!pl || !pt) {
            st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        } else if ((st = gelos_htk_lab_read_path(pl, &found, d)) == GELOS_OK) {
            gelos_diag td;
            gelos_diag_init(&td);
            if (gelos_htk_lab_read_path(pt, &truth, &td) != GELOS_OK) {
                r->n_missing++;
            } else if (found.n == 0 || found.segs[found.n - 1].end <= 0) {
                st = gelos_diag_set(d, GELOS_ERR_FORMAT, pl, 0, 0, -1, "no timed segment");
            } else {
                n = (size_t)llround((double)found.segs[found.n - 1].end * rate /
                                    (double)GELOS_HTK_UNITS_PER_SECOND);
                cls = gelos_mallocarray(n ? n : 1, 1);
                if (!cls)
                    st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
                else if ((st = gelos_seg_from_lab(&found, rate, cls, n, d)) != GELOS_OK)
                    gelos_diag_prefix(d, "%s: ", pl);
                else if ((st = gelos_segment_score_take(cls, n, rate, &truth, r, d)) != GELOS_OK)
                    gelos_diag_prefix(d, "%s: ", pt);
            }
        }
        gelos_free(cls);
        gelos_free(pl);
        gelos_free(pt);
        gelos_htk_lab_free(&found);
        gelos_htk_lab_free(&truth);
    }
    closedir(dp);
    return st;
}
