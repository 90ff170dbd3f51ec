/* gelos_clean_corpus: every take of a corpus, session by session, and the
 * reports.
 *
 * Order of work: load every take; per session, learn a model from the
 * complete frames of its takes, repair swaps and spikes in each take with
 * it, learn the model again from the repaired takes, fill each take's gaps,
 * and choose the session's neutral; then the rotation scale over the whole
 * corpus; then normalise and write each take, the neutral file and the
 * reports. Per-take work runs on a small pool of threads; each take's
 * result depends only on the take and its session's model, so the output
 * does not depend on the number of threads or their timing.
 *
 * The automatic neutral: the mode of the session's frames in the space of
 * the model's first principal components (mean shift from the median), as
 * a neutral face is the state a face returns to between expressions; then
 * the stretch of neutral_window_s whose frames are nearest that mode and
 * move least (score = RMS distance to the mode + 10 x RMS speed per frame,
 * both in mm: the speed weighs as the distance covered in 0.1 s at 100 fps).
 * The neutral face is the mean of that stretch; its centre frame is
 * recorded.
 */
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "clean_internal.h"
#include "gelos_c3d.h"
#include "gelos_json.h"
#include "gelos_neutral.h"

#define MODE_PCS 4
#define MODE_ITER 40

typedef struct take_job {
    char *path;
    gelos_take t;
    gelos_gap *gaps; /* before any repair */
    size_t n_gaps;
    gelos_clean_take_report rep;
    size_t sess;
    gelos_status st;
    gelos_diag d;
    size_t *left;       /* [n_markers] samples still missing, once written */
    long long spill_at; /* its arrays' place in the spill file, -1 before */
    int parked;         /* its arrays are there, not in memory */
} take_job;

/* The takes wait between their session's repair and the corpus's rotation
 * scale: their arrays parked in
 * an unnamed temporary file (tmpfile: removed when closed or when the
 * process ends, however it ends), the same bytes read back, so one
 * session's takes are in memory at a time. Without such a file they stay
 * in memory. */
typedef struct spill {
    FILE *f;
    long long end; /* bytes handed out */
    pthread_mutex_t mu;
} spill;

typedef struct run {
    const gelos_clean_opts *o;
    take_job *jobs;
    size_t n_jobs;
    size_t *order; /* jobs of the current phase */
    size_t n_order;
    int phase;                 /* 0 load, 1 swaps + spikes, 2 fill */
    gelos_face_model **models; /* per session */
    size_t next, done_count, total;
    int cancel;
    gelos_progress_fn progress;
    void *ud;
    pthread_mutex_t mu;
    spill spill_file;
    spill *sp; /* &spill_file, NULL without one */
} run;

/* The spill file, NULL when none can be made (the takes stay in memory). */
static spill *spill_open(spill *sp)
{
    if (!(sp->f = tmpfile()))
        return NULL;
    if (pthread_mutex_init(&sp->mu, NULL) != 0) {
        fclose(sp->f);
        sp->f = NULL;
        return NULL;
    }
    return sp;
}

static void spill_close(spill *sp)
{
    if (!sp)
        return;
    pthread_mutex_destroy(&sp->mu);
    fclose(sp->f);
}

/* The parked arrays of a take: pointer, bytes. */
static size_t park_arrays(gelos_take *t, void ***ptr, size_t *len)
{
    size_t n = t->n_frames, nm = t->n_markers, k = 0;
    ptr[k] = (void **)&t->xyz;
    len[k++] = n * nm * 3 * sizeof(double);
    ptr[k] = (void **)&t->mask;
    len[k++] = n * nm;
    ptr[k] = (void **)&t->flags;
    len[k++] = n * nm;
    if (t->has_head) {
        ptr[k] = (void **)&t->head_pos;
        len[k++] = n * 3 * sizeof(double);
        ptr[k] = (void **)&t->head_quat;
        len[k++] = n * 4 * sizeof(double);
        ptr[k] = (void **)&t->head_euler;
        len[k++] = n * 3 * sizeof(double);
        ptr[k] = (void **)&t->head_mask;
        len[k++] = n;
    }
    return k;
}

/* Take j's arrays to the spill file (its place there kept for the next
 * time), freed. GELOS_OK and nothing done without a spill file. */
static gelos_status park(spill *sp, take_job *j, gelos_diag *d)
{
    void **ptr[7];
    size_t len[7], na, a, total = 0;
    long long at;
    if (!sp || !sp->f || j->parked)
        return GELOS_OK;
    na = park_arrays(&j->t, ptr, len);
    for (a = 0; a < na; a++)
        total += len[a];
    if (j->spill_at < 0) {
        pthread_mutex_lock(&sp->mu);
        j->spill_at = sp->end;
        sp->end += (long long)total;
        pthread_mutex_unlock(&sp->mu);
    }
    for (a = 0, at = j->spill_at; a < na; at += (long long)len[a], a++)
        if (len[a] && pwrite(fileno(sp->f), *ptr[a], len[a], (off_t)at) != (ssize_t)len[a])
            return gelos_diag_set(d, GELOS_ERR_IO, "", 0, 0, -1,
                                  "take %s: the temporary file it waits in: write failed",
                                  j->t.name ? j->t.name : j->path);
    for (a = 0; a < na; a++) {
        gelos_free(*ptr[a]);
        *ptr[a] = NULL;
    }
    j->parked = 1;
    return GELOS_OK;
}

/* Take j's arrays back from the spill file. */
static gelos_status unpark(spill *sp, take_job *j, gelos_diag *d)
{
    void **ptr[7];
    size_t len[7], na, a;
    long long at;
    if (!j->parked)
        return GELOS_OK;
    na = park_arrays(&j->t, ptr, len);
    for (a = 0; a < na; a++)
        if (!(*ptr[a] = gelos_malloc(len[a] ? len[a] : 1)))
            return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1,
                                  "out of memory cleaning the corpus");
    for (a = 0, at = j->spill_at; a < na; at += (long long)len[a], a++)
        if (len[a] && pread(fileno(sp->f), *ptr[a], len[a], (off_t)at) != (ssize_t)len[a])
            return gelos_diag_set(d, GELOS_ERR_IO, "", 0, 0, -1,
                                  "take %s: the temporary file it waits in: read failed",
                                  j->t.name ? j->t.name : j->path);
    j->parked = 0;
    return GELOS_OK;
}

/* Takes order[0..n) parked (park = 1) or back (0). */
static gelos_status park_all(spill *sp, take_job *jobs, const size_t *order, size_t n, int in,
                             gelos_diag *d)
{
    size_t i;
    gelos_status st = GELOS_OK;
    for (i = 0; i < n && !st; i++)
        st = in ? park(sp, &jobs[order[i]], d) : unpark(sp, &jobs[order[i]], d);
    return st;
}

static void do_job(run *r, take_job *j, cl_donor_cache *cache)
{
    const gelos_clean_opts *o = r->o;
    gelos_diag_init(&j->d);
    if (r->phase == 0) {
        j->st = gelos_c3d_load_take(j->path, &j->t, &j->d);
        if (j->st == GELOS_OK)
            j->st = gelos_gaps_find(&j->t, &j->gaps, &j->n_gaps, &j->d);
        if (j->st == GELOS_OK)
            j->st = park(r->sp, j, &j->d);
        return;
    }
    if (r->phase == 1) {
        const gelos_face_model *m = r->models[j->sess];
        size_t f, s, n = 0, miss = 0;
        for (f = 0; f < j->t.n_frames; f++)
            for (s = 0; s < m->n_mod; s++) {
                n++;
                miss += !j->t.mask[cl_idx(&j->t, f, m->mod[s])];
            }
        j->rep.missing_before = n ? (double)miss / (double)n : 0;
        j->st = GELOS_OK;
        if (o->detect_swaps)
            j->st = gelos_swaps_repair(&j->t, m, o, &j->rep.swaps, &j->d);
        if (j->st == GELOS_OK && o->detect_spikes)
            j->st = gelos_spikes_remove(&j->t, o, &j->rep.spikes, &j->d);
        return;
    }
    {
        const gelos_face_model *m = r->models[j->sess];
        size_t i, f, s, n = 0, miss = 0;
        j->st = cl_fill(&j->t, o, GELOS_FILL_AUTO, m, cache, &j->rep.fill, &j->d);
        if (j->st)
            return;
        for (i = 0; i < j->t.n_frames * j->t.n_markers; i++)
            if (!j->t.mask[i] && (j->t.flags[i] & GELOS_SAMPLE_SPIKE))
                j->t.flags[i] = GELOS_SAMPLE_REVIEW;
        for (f = 0; f < j->t.n_frames; f++)
            for (s = 0; s < m->n_mod; s++) {
                n++;
                miss += !j->t.mask[cl_idx(&j->t, f, m->mod[s])];
            }
        j->rep.missing_after = n ? (double)miss / (double)n : 0;
        if (j->rep.missing_before > o->review_missing) {
            j->rep.review = 1;
            gelos_snprintf_c(j->rep.review_reason, sizeof j->rep.review_reason,
                             "%.1f%% of the face samples were missing",
                             100.0 * j->rep.missing_before);
        } else if (j->rep.missing_after > o->review_left) {
            j->rep.review = 1;
            gelos_snprintf_c(j->rep.review_reason, sizeof j->rep.review_reason,
                             "%.1f%% of the face samples are still missing",
                             100.0 * j->rep.missing_after);
        }
        if (j->rep.review && gelos_take_set_meta(&j->t, "clean.review", j->rep.review_reason))
            j->st = gelos_diag_set(&j->d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    }
}

static void *worker(void *arg)
{
    run *r = arg;
    cl_donor_cache *cache = NULL;
    if (cl_donor_cache_new(&cache) != GELOS_OK)
        cache = NULL;
    for (;;) {
        size_t k;
        take_job *j;
        pthread_mutex_lock(&r->mu);
        if (r->cancel || r->next >= r->n_order) {
            pthread_mutex_unlock(&r->mu);
            break;
        }
        k = r->next++;
        pthread_mutex_unlock(&r->mu);
        j = &r->jobs[r->order[k]];
        if (r->phase == 2 && !cache) {
            j->st = gelos_diag_set(&j->d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        } else {
            do_job(r, j, cache);
        }
        pthread_mutex_lock(&r->mu);
        r->done_count++;
        if (r->progress && !r->cancel &&
            r->progress(r->ud, r->phase == 0 ? "loading takes" : "cleaning takes", r->done_count,
                        r->total))
            r->cancel = 1;
        pthread_mutex_unlock(&r->mu);
    }
    cl_donor_cache_free(cache);
    return NULL;
}

/* Run the current phase over r->order with n_threads workers. */
static void run_phase(run *r, unsigned n_threads)
{
    pthread_t th[16];
    unsigned i, started = 0;
    r->next = 0;
    if (n_threads > 16)
        n_threads = 16;
    for (i = 1; i < n_threads; i++)
        if (pthread_create(&th[started], NULL, worker, r) == 0)
            started++;
    worker(r);
    for (i = 0; i < started; i++)
        pthread_join(th[i], NULL);
}

/* ---- neutral ------------------------------------------------------------------ */

static int frame_full(const gelos_take *t, const gelos_face_model *m, size_t f)
{
    size_t s;
    for (s = 0; s < m->n_mod; s++)
        if (!t->mask[cl_idx(t, f, m->mod[s])])
            return 0;
    return !t->has_head || t->head_mask[f];
}

static gelos_status neutral_fill(gelos_neutral *nt, const gelos_take *t, const gelos_face_model *m,
                                 size_t f0, size_t f1)
{
    size_t f, mk, k, cnt = 0, hc = 0;
    nt->n_markers = t->n_markers;
    nt->face = gelos_calloc(t->n_markers * 3, sizeof *nt->face);
    if (!nt->face)
        return GELOS_ERR_NOMEM;
    memset(nt->head_pos, 0, sizeof nt->head_pos);
    for (f = f0; f < f1; f++) {
        if (!frame_full(t, m, f))
            continue;
        cnt++;
        for (mk = 0; mk < t->n_markers; mk++)
            for (k = 0; k < 3; k++)
                if (t->mask[cl_idx(t, f, mk)])
                    nt->face[mk * 3 + k] += gelos_take_xyz(t, f, mk)[k];
        if (t->has_head && t->head_mask[f]) {
            for (k = 0; k < 3; k++)
                nt->head_pos[k] += t->head_pos[f * 3 + k];
            hc++;
        }
    }
    if (!cnt)
        return GELOS_ERR_NOT_FOUND;
    for (mk = 0; mk < t->n_markers; mk++)
        for (k = 0; k < 3; k++)
            nt->face[mk * 3 + k] /= (double)cnt;
    if (hc)
        for (k = 0; k < 3; k++)
            nt->head_pos[k] /= (double)hc;
    /* unmodelled markers have no neutral value: leave them unchanged (0) */
    for (mk = 0; mk < t->n_markers; mk++)
        if (m->slot[mk] < 0)
            nt->face[mk * 3] = nt->face[mk * 3 + 1] = nt->face[mk * 3 + 2] = 0;
    return GELOS_OK;
}

/* Scores on the first P components of every step-th complete frame of
 * jobs[idx[0..n)], sc[n_s][MODE_PCS]; returns n_s. */
static size_t mode_scores(const take_job *jobs, const size_t *idx, size_t n,
                          const gelos_face_model *m, size_t P, size_t step, double *sc)
{
    size_t i, f, p, c, n_s = 0;
    for (i = 0; i < n; i++) {
        const gelos_take *t = &jobs[idx[i]].t;
        for (f = 0; f < t->n_frames; f += step) {
            if (!frame_full(t, m, f))
                continue;
            for (p = 0; p < P; p++) {
                double z = 0;
                for (c = 0; c < m->dim; c++)
                    z += m->w[c * m->rank + p] *
                         (gelos_take_xyz(t, f, m->mod[c / 3])[c % 3] - m->mean[c]);
                sc[n_s * MODE_PCS + p] = z;
            }
            n_s++;
        }
    }
    return n_s;
}

/* The densest point of the scores: mean shift with a Gaussian kernel from
 * the per-component medians (tmp[n_s] scratch), mode[P]. */
static void mode_of_scores(const gelos_face_model *m, const double *sc, size_t n_s, size_t P,
                           double *tmp, double mode[MODE_PCS])
{
    size_t i, p, it;
    double h2;
    for (p = 0; p < P; p++) {
        for (i = 0; i < n_s; i++)
            tmp[i] = sc[i * MODE_PCS + p];
        gelos_sort_doubles(tmp, n_s);
        mode[p] = tmp[n_s / 2];
    }
    /* bandwidth: a quarter of the spread of PC1 */
    h2 = P ? 0.0625 * (m->lam[0] + m->sigma2) : 1.0;
    for (it = 0; it < MODE_ITER && P; it++) {
        double acc[MODE_PCS] = {0}, ws = 0;
        for (i = 0; i < n_s; i++) {
            double e = 0, w;
            for (p = 0; p < P; p++) {
                double v = sc[i * MODE_PCS + p] - mode[p];
                e += v * v;
            }
            w = exp(-0.5 * e / h2);
            ws += w;
            for (p = 0; p < P; p++)
                acc[p] += w * sc[i * MODE_PCS + p];
        }
        if (!(ws > 0))
            break;
        for (p = 0; p < P; p++)
            mode[p] = acc[p] / ws;
    }
}

/* Per frame of t: dev[f], the mean squared distance of the modelled
 * markers from the mode face modex, and spd[f], their mean squared step
 * from the frame before; NaN for a frame not complete. */
static void frame_dev_speed(const gelos_take *t, const gelos_face_model *m, const double *modex,
                            double *dev, double *spd)
{
    size_t f, s, k;
    for (f = 0; f < t->n_frames; f++) {
        double e = 0, v = 0;
        if (!frame_full(t, m, f)) {
            dev[f] = NAN;
            spd[f] = NAN;
            continue;
        }
        for (s = 0; s < m->n_mod; s++)
            for (k = 0; k < 3; k++) {
                double x = gelos_take_xyz(t, f, m->mod[s])[k];
                double q = x - modex[s * 3 + k];
                e += q * q;
                if (f > 0 && t->mask[cl_idx(t, f - 1, m->mod[s])]) {
                    double u = x - gelos_take_xyz(t, f - 1, m->mod[s])[k];
                    v += u * u;
                }
            }
        dev[f] = e / (double)m->n_mod;
        spd[f] = f > 0 ? v / (double)m->n_mod : 0;
    }
}

/* The quietest complete stretch of win frames of t nearest the mode face
 * (every second start), when it scores below *best: *best and *best_f set,
 * 1 returned; 0 when none does, -1 out of memory. */
static int quietest_stretch(const gelos_take *t, const gelos_face_model *m, const double *modex,
                            size_t win, double *best, size_t *best_f)
{
    double *dev, *spd;
    size_t f, k;
    int found = 0;
    if (t->n_frames < win)
        return 0;
    dev = gelos_mallocarray(t->n_frames, sizeof *dev);
    spd = gelos_mallocarray(t->n_frames, sizeof *spd);
    if (!dev || !spd) {
        gelos_free(dev);
        gelos_free(spd);
        return -1;
    }
    frame_dev_speed(t, m, modex, dev, spd);
    for (f = 0; f + win <= t->n_frames; f += 2) {
        double sd = 0, ss = 0, score;
        int ok = 1;
        for (k = f; k < f + win; k++) {
            if (dev[k] != dev[k]) {
                ok = 0;
                break;
            }
            sd += dev[k];
            ss += spd[k];
        }
        if (!ok)
            continue;
        score = sqrt(sd / (double)win) + 10.0 * sqrt(ss / (double)win);
        if (score < *best) {
            *best = score;
            *best_f = f;
            found = 1;
        }
    }
    gelos_free(dev);
    gelos_free(spd);
    return found;
}

/* Automatic neutral of the takes jobs[idx[0..n)] (one session): the mode
 * of the frames' scores on the first components, then the quietest
 * stretch nearest that face. */
static gelos_status neutral_auto(take_job *jobs, const size_t *idx, size_t n,
                                 const gelos_face_model *m, const gelos_clean_opts *o,
                                 gelos_neutral *nt, gelos_diag *d)
{
    size_t P = m->rank < MODE_PCS ? m->rank : MODE_PCS, i, p, c, n_s, cap = 0;
    double *sc = NULL, mode[MODE_PCS] = {0}, *tmp = NULL, *modex = NULL;
    double best = HUGE_VAL;
    size_t best_j = 0, best_f = 0, win;
    gelos_status st = GELOS_OK;
    const size_t step = 5;

    for (i = 0; i < n; i++)
        cap += jobs[idx[i]].t.n_frames / step + 1;
    sc = gelos_mallocarray(cap, MODE_PCS * sizeof *sc);
    tmp = gelos_mallocarray(cap, sizeof *tmp);
    modex = gelos_mallocarray(m->dim, sizeof *modex);
    if (!sc || !tmp || !modex) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto done;
    }
    n_s = mode_scores(jobs, idx, n, m, P, step, sc);
    if (n_s == 0) {
        st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, "", 0, 0, -1,
                            "session %s has no complete frame for a neutral face", nt->session);
        goto done;
    }
    mode_of_scores(m, sc, n_s, P, tmp, mode);
    for (c = 0; c < m->dim; c++) {
        modex[c] = m->mean[c];
        for (p = 0; p < P; p++)
            modex[c] += m->w[c * m->rank + p] * mode[p];
    }
    win = (size_t)(o->neutral_window_s * jobs[idx[0]].t.rate + 0.5);
    if (win < 1)
        win = 1;
    for (i = 0; i < n; i++) {
        int r = quietest_stretch(&jobs[idx[i]].t, m, modex, win, &best, &best_f);
        if (r < 0) {
            st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
            goto done;
        }
        if (r)
            best_j = idx[i];
    }
    if (!(best < HUGE_VAL)) {
        st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, "", 0, 0, -1,
                            "session %s has no complete stretch of %zu frames for a neutral face",
                            nt->session, win);
        goto done;
    }
    nt->automatic = 1;
    nt->score = best;
    nt->frame = (long)(best_f + win / 2);
    nt->take = gelos_strdup(jobs[best_j].t.name ? jobs[best_j].t.name : "");
    if (!nt->take || neutral_fill(nt, &jobs[best_j].t, m, best_f, best_f + win) != GELOS_OK)
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    else
        jobs[best_j].t.neutral_frame = nt->frame;
done:
    gelos_free(sc);
    gelos_free(tmp);
    gelos_free(modex);
    return st;
}

/* "SESSION=UTT:FRAME,..." entry for `session`: 1 found, 0 not, -1 malformed. */
static int neutral_spec(const char *spec, const char *session, char *utt, size_t n_utt, long *frame)
{
    const char *p = spec;
    size_t sl = strlen(session);
    while (p && *p) {
        const char *end = strchr(p, ','), *eq = strchr(p, '='), *colon;
        size_t len = end ? (size_t)(end - p) : strlen(p);
        if (!eq || eq >= p + len)
            return -1;
        colon = memchr(eq, ':', len - (size_t)(eq - p));
        if (!colon)
            return -1;
        if ((size_t)(eq - p) == sl && strncmp(p, session, sl) == 0) {
            size_t ul = (size_t)(colon - eq - 1);
            char num[32];
            size_t nl = len - (size_t)(colon - p) - 1;
            char *e2;
            if (ul + 1 > n_utt || nl == 0 || nl >= sizeof num)
                return -1;
            memcpy(utt, eq + 1, ul);
            utt[ul] = '\0';
            memcpy(num, colon + 1, nl);
            num[nl] = '\0';
            *frame = strtol(num, &e2, 10);
            if (*e2 || *frame < 0)
                return -1;
            return 1;
        }
        p = end ? end + 1 : NULL;
    }
    return 0;
}

/* ---- reports ------------------------------------------------------------------ */

static void json_hist(gelos_json *j, const char *key, const size_t *h)
{
    size_t b;
    gelos_json_begin_array(j, key);
    for (b = 0; b < GELOS_GAP_BINS; b++) {
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "frames", gelos_gap_bin_label(b));
        gelos_json_int(j, "gaps", (long long)h[b]);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
}

/* neutral.json: each session's neutral face and head position. */
static gelos_status write_neutral_json(const char *dir, const take_job *jobs, gelos_neutral *neu,
                                       size_t n_sess, double rot_scale, double trange,
                                       double rrange, gelos_diag *d)
{
    gelos_neutral_file nf;
    gelos_status st;
    char *path = gelos_asprintf("%s/neutral.json", dir);
    size_t s;

    memset(&nf, 0, sizeof nf);
    nf.sessions = gelos_calloc(n_sess ? n_sess : 1, sizeof *nf.sessions);
    if (!path || !nf.sessions) {
        gelos_free(nf.sessions);
        gelos_free(path);
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    }
    nf.head_rotation_scale = rot_scale;
    nf.translation_range_mm = trange;
    nf.rotation_range_deg = rrange;
    nf.n_sessions = n_sess;
    for (s = 0; s < n_sess; s++) {
        gelos_neutral_session *ns = &nf.sessions[s];
        ns->id = neu[s].session;
        ns->take = neu[s].take;
        ns->frame = neu[s].frame;
        ns->automatic = neu[s].automatic;
        ns->score_mm = neu[s].score;
        ns->head_rotation_scale = rot_scale;
        memcpy(ns->head_pos, neu[s].head_pos, sizeof ns->head_pos);
        ns->n_markers = neu[s].n_markers;
        ns->names = jobs[0].t.marker_names;
        ns->face = neu[s].face;
    }
    /* the sessions lend their strings and arrays: only the array is ours */
    st = gelos_neutral_file_write_path(path, &nf, d);
    gelos_free(nf.sessions);
    gelos_free(path);
    return st;
}

/* The gaps of each marker of take jb that had any, and what is left. */
static void json_take_markers(gelos_json *j, const take_job *jb)
{
    size_t k, q;
    gelos_json_begin_array(j, "markers");
    for (k = 0; k < jb->t.n_markers; k++) {
        size_t ng = 0, miss = 0, longest = 0;
        for (q = 0; q < jb->n_gaps; q++)
            if (jb->gaps[q].marker == k) {
                ng++;
                miss += jb->gaps[q].len;
                if (jb->gaps[q].len > longest)
                    longest = jb->gaps[q].len;
            }
        if (!ng)
            continue;
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "marker", jb->t.marker_names[k]);
        gelos_json_int(j, "gaps", (long long)ng);
        gelos_json_int(j, "missing", (long long)miss);
        gelos_json_int(j, "longest", (long long)longest);
        gelos_json_int(j, "left", (long long)jb->left[k]);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
}

/* The spikes and swaps repaired in take jb. */
static void json_take_artefacts(gelos_json *j, const take_job *jb)
{
    size_t k;
    gelos_json_begin_array(j, "spikes");
    for (k = 0; k < jb->rep.spikes.n; k++) {
        const gelos_artefact_hit *h = &jb->rep.spikes.v[k];
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "marker", jb->t.marker_names[h->marker]);
        gelos_json_int(j, "first", (long long)h->first);
        gelos_json_int(j, "length", (long long)h->len);
        gelos_json_numf(j, "magnitude_mm", h->magnitude, 4);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
    gelos_json_begin_array(j, "swaps");
    for (k = 0; k < jb->rep.swaps.n; k++) {
        const gelos_artefact_hit *h = &jb->rep.swaps.v[k];
        gelos_json_begin_object(j, NULL);
        gelos_json_begin_array(j, "markers");
        gelos_json_str(j, NULL, jb->t.marker_names[h->marker]);
        gelos_json_str(j, NULL, jb->t.marker_names[h->marker2]);
        gelos_json_end_array(j);
        gelos_json_int(j, "first", (long long)h->first);
        gelos_json_int(j, "length", (long long)h->len);
        gelos_json_numf(j, "distance_mm", h->magnitude, 4);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
}

/* One take's entry of report.json. */
static void json_take(gelos_json *j, const take_job *jb)
{
    const gelos_fill_stats *fs = &jb->rep.fill;
    size_t th[GELOS_GAP_BINS] = {0}, k;
    gelos_json_begin_object(j, NULL);
    gelos_json_str(j, "name", jb->t.name);
    gelos_json_str(j, "session", jb->t.session);
    gelos_json_int(j, "frames", (long long)jb->t.n_frames);
    gelos_json_numf(j, "missing_share", jb->rep.missing_before, 6);
    gelos_json_numf(j, "left_share", jb->rep.missing_after, 6);
    gelos_json_int(j, "gaps", (long long)jb->n_gaps);
    for (k = 0; k < jb->n_gaps; k++)
        th[gelos_gap_bin(jb->gaps[k].len)]++;
    json_hist(j, "gap_lengths", th);
    gelos_json_int(j, "to_fill", (long long)fs->n_missing);
    gelos_json_int(j, "filled", (long long)fs->n_filled);
    gelos_json_int(j, "filled_spline", (long long)fs->n_filled_spline);
    gelos_json_int(j, "filled_solve", (long long)fs->n_filled_solve);
    gelos_json_int(j, "windows", (long long)fs->n_windows);
    gelos_json_int(j, "left", (long long)fs->n_left);
    gelos_json_int(j, "left_long", (long long)fs->n_left_long);
    gelos_json_int(j, "left_face_lost", (long long)fs->n_left_face_lost);
    gelos_json_int(j, "left_other", (long long)fs->n_left_other);
    gelos_json_bool(j, "review", jb->rep.review);
    if (jb->rep.review)
        gelos_json_str(j, "review_reason", jb->rep.review_reason);
    json_take_markers(j, jb);
    json_take_artefacts(j, jb);
    gelos_json_end_object(j);
}

/* report.json: the options, totals, gap lengths, takes for review and
 * every take's repairs. */
static gelos_status write_report_json(const char *dir, const take_job *jobs, size_t n,
                                      const gelos_clean_summary *sum, const size_t *hist,
                                      const gelos_clean_opts *o, gelos_diag *d)
{
    char *path = gelos_asprintf("%s/report.json", dir);
    gelos_afile *af = NULL;
    gelos_json j;
    gelos_status st;
    size_t i;

    if (!path)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    if ((st = gelos_afile_open(&af, path, d)) != GELOS_OK)
        goto done;
    gelos_json_init(&j, gelos_afile_stream(af), 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "generator", "gelos clean");
    gelos_json_begin_object(&j, "options");
    gelos_json_num(&j, "max_gap_s", o->max_gap_s);
    gelos_json_int(&j, "short_gap", (long long)o->short_gap);
    gelos_json_num(&j, "review_missing", o->review_missing);
    gelos_json_num(&j, "review_left", o->review_left);
    gelos_json_bool(&j, "spikes", o->detect_spikes);
    gelos_json_bool(&j, "swaps", o->detect_swaps);
    gelos_json_str(&j, "neutral", o->neutral ? o->neutral : "automatic");
    gelos_json_end_object(&j);
    gelos_json_begin_object(&j, "totals");
    gelos_json_int(&j, "takes", (long long)sum->n_takes);
    gelos_json_int(&j, "sessions", (long long)sum->n_sessions);
    gelos_json_int(&j, "frames", (long long)sum->n_frames);
    gelos_json_int(&j, "samples", (long long)sum->n_samples);
    gelos_json_int(&j, "missing", (long long)sum->n_missing);
    gelos_json_int(&j, "filled", (long long)sum->n_filled);
    gelos_json_int(&j, "left", (long long)sum->n_left);
    gelos_json_int(&j, "spikes", (long long)sum->n_spikes);
    gelos_json_int(&j, "swaps", (long long)sum->n_swaps);
    gelos_json_int(&j, "takes_for_review", (long long)sum->n_review);
    gelos_json_end_object(&j);
    json_hist(&j, "gap_lengths", hist);
    gelos_json_begin_array(&j, "review");
    for (i = 0; i < n; i++)
        if (jobs[i].rep.review) {
            gelos_json_begin_object(&j, NULL);
            gelos_json_str(&j, "take", jobs[i].t.name);
            gelos_json_str(&j, "reason", jobs[i].rep.review_reason);
            gelos_json_end_object(&j);
        }
    gelos_json_end_array(&j);
    gelos_json_begin_array(&j, "takes");
    for (i = 0; i < n; i++)
        json_take(&j, &jobs[i]);
    gelos_json_end_array(&j);
    gelos_json_end_object(&j);
    st = gelos_json_commit(&j, af, path, "the report", d);
done:
    gelos_free(path);
    return st;
}

/* report.txt: the totals, gap lengths, neutral faces and a line per take. */
static gelos_status write_report_txt(const char *dir, const take_job *jobs, size_t n,
                                     const gelos_neutral *neu, size_t n_sess, double rot_scale,
                                     double trange, double rrange, const gelos_clean_summary *sum,
                                     const size_t *hist, gelos_diag *d)
{
    char *path = gelos_asprintf("%s/report.txt", dir);
    gelos_afile *af = NULL;
    gelos_status st;
    FILE *fp;
    size_t i, k, s;

    if (!path)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    if ((st = gelos_afile_open(&af, path, d)) != GELOS_OK)
        goto done;
    fp = gelos_afile_stream(af);
    gelos_fprintf_c(fp, "gelos clean report\n\n");
    gelos_fprintf_c(fp, "takes %zu, sessions %zu, frames %zu\n", sum->n_takes, sum->n_sessions,
                    sum->n_frames);
    gelos_fprintf_c(fp, "face samples %zu: missing %zu (%.3f%%), filled %zu, left missing %zu\n",
                    sum->n_samples, sum->n_missing,
                    sum->n_samples ? 100.0 * (double)sum->n_missing / (double)sum->n_samples : 0.0,
                    sum->n_filled, sum->n_left);
    gelos_fprintf_c(fp, "spikes repaired %zu, swaps repaired %zu, takes for review %zu\n",
                    sum->n_spikes, sum->n_swaps, sum->n_review);
    gelos_fprintf_c(
        fp, "head rotation scale %.6g (translation range %.3f mm, rotation range %.3f deg)\n\n",
        rot_scale, trange, rrange);
    gelos_fprintf_c(fp, "gap lengths (frames)  gaps\n");
    for (k = 0; k < GELOS_GAP_BINS; k++)
        gelos_fprintf_c(fp, "  %-18s %6zu\n", gelos_gap_bin_label(k), hist[k]);
    gelos_fprintf_c(fp, "\nneutral faces\n");
    for (s = 0; s < n_sess; s++)
        gelos_fprintf_c(fp, "  session %-8s %s frame %ld (%s)\n", neu[s].session, neu[s].take,
                        neu[s].frame, neu[s].automatic ? "automatic" : "given");
    gelos_fprintf_c(fp, "\ntakes for review\n");
    for (i = 0; i < n; i++)
        if (jobs[i].rep.review)
            gelos_fprintf_c(fp, "  %-16s %s\n", jobs[i].t.name, jobs[i].rep.review_reason);
    if (!sum->n_review)
        gelos_fprintf_c(fp, "  none\n");
    gelos_fprintf_c(fp, "\n%-16s %-8s %7s %6s %8s %8s %6s %6s %5s\n", "take", "session", "frames",
                    "gaps", "missing", "filled", "left", "spikes", "swaps");
    for (i = 0; i < n; i++)
        gelos_fprintf_c(fp, "%-16s %-8s %7zu %6zu %7.3f%% %8zu %6zu %6zu %5zu%s\n", jobs[i].t.name,
                        jobs[i].t.session, jobs[i].t.n_frames, jobs[i].n_gaps,
                        100.0 * jobs[i].rep.missing_before, jobs[i].rep.fill.n_filled,
                        jobs[i].rep.fill.n_left, jobs[i].rep.spikes.n, jobs[i].rep.swaps.n,
                        jobs[i].rep.review ? "  review" : "");
    st = ferror(fp) ? GELOS_ERR_IO : GELOS_OK;
    if (st) {
        gelos_afile_abort(af);
        st = gelos_diag_set(d, st, path, 0, 0, -1, "cannot write the report");
        goto done;
    }
    st = gelos_afile_commit(af, d);
done:
    gelos_free(path);
    return st;
}

static gelos_status write_reports(const char *dir, take_job *jobs, size_t n, gelos_neutral *neu,
                                  size_t n_sess, double rot_scale, double trange, double rrange,
                                  const gelos_clean_summary *sum, const size_t *hist,
                                  const gelos_clean_opts *o, gelos_diag *d)
{
    gelos_status st;
    if ((st = write_neutral_json(dir, jobs, neu, n_sess, rot_scale, trange, rrange, d)) !=
            GELOS_OK ||
        (st = write_report_json(dir, jobs, n, sum, hist, o, d)) != GELOS_OK)
        return st;
    return write_report_txt(dir, jobs, n, neu, n_sess, rot_scale, trange, rrange, sum, hist, d);
}

/* ---- the corpus ---------------------------------------------------------------- */

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The failure of the lowest-numbered job, if any. */
static gelos_status first_failure(take_job *jobs, const size_t *order, size_t n, gelos_diag *d)
{
    size_t i;
    for (i = 0; i < n; i++) {
        take_job *j = &jobs[order[i]];
        if (j->st != GELOS_OK) {
            if (d) {
                *d = j->d;
                gelos_diag_prefix(d, "take %s: ", j->t.name ? j->t.name : j->path);
            }
            return j->st;
        }
    }
    return GELOS_OK;
}

/* Repairs of session s's takes (order[0..n_in)): the face model learnt,
 * swaps and spikes repaired, the model learnt again on the repaired takes,
 * gaps filled. */
static gelos_status repair_session(run *r, size_t s, size_t *order, size_t n_in, unsigned n_threads,
                                   const char *session, gelos_diag *d)
{
    const gelos_take **tk = gelos_mallocarray(n_in ? n_in : 1, sizeof *tk);
    gelos_status st = GELOS_OK;
    size_t i;
    int pass;
    if (!tk)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1,
                              "out of memory cleaning the corpus");
    for (pass = 1; pass <= 2 && !st; pass++) {
        for (i = 0; i < n_in; i++)
            tk[i] = &r->jobs[order[i]].t;
        gelos_face_model_free(r->models[s]);
        r->models[s] = NULL;
        if ((st = gelos_face_model_learn(tk, n_in, r->o, &r->models[s], d)) != GELOS_OK) {
            gelos_diag_prefix(d, "session %s: ", session);
            break;
        }
        r->phase = pass;
        r->order = order;
        r->n_order = n_in;
        run_phase(r, n_threads);
        if (r->cancel)
            st = gelos_diag_set(d, GELOS_ERR_CANCELLED, "", 0, 0, -1, "cancelled");
        else
            st = first_failure(r->jobs, order, n_in, d);
    }
    gelos_free(tk);
    return st;
}

/* Session s's neutral: the frame o->neutral names for it, else found by
 * neutral_auto. */
static gelos_status session_neutral(run *r, size_t s, const size_t *order, size_t n_in,
                                    gelos_neutral *nt, gelos_diag *d)
{
    const gelos_clean_opts *o = r->o;
    take_job *jobs = r->jobs;
    char utt[256];
    long fr = -1;
    size_t q;
    int got;
    if (!o->neutral)
        return neutral_auto(jobs, order, n_in, r->models[s], o, nt, d);
    got = neutral_spec(o->neutral, nt->session, utt, sizeof utt, &fr);
    if (got < 0)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "neutral \"%s\": expected SESSION=UTT:FRAME[,...]", o->neutral);
    if (!got)
        return neutral_auto(jobs, order, n_in, r->models[s], o, nt, d);
    for (q = 0; q < n_in; q++)
        if (jobs[order[q]].t.name && strcmp(jobs[order[q]].t.name, utt) == 0)
            break;
    if (q == n_in || (size_t)fr >= jobs[order[q]].t.n_frames)
        return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, "", 0, 0, -1,
                              "neutral of session %s: no frame %ld in a take %s", nt->session, fr,
                              utt);
    nt->frame = fr;
    if (!(nt->take = gelos_strdup(utt)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1,
                              "out of memory cleaning the corpus");
    if (neutral_fill(nt, &jobs[order[q]].t, r->models[s], (size_t)fr, (size_t)fr + 1) != GELOS_OK)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "neutral of session %s: frame %ld of %s is not complete", nt->session,
                              fr, utt);
    jobs[order[q]].t.neutral_frame = fr;
    return GELOS_OK;
}

/* Ranges of the head translations (from each session's neutral) and of
 * the rotations, per axis: lo[0..2] translations, lo[3..5] rotations,
 * widened by takes order[0..n). */
static void head_ranges(const take_job *jobs, const size_t *order, size_t n,
                        const gelos_neutral *neu, double lo[6], double hi[6])
{
    size_t i, f, k;
    for (i = 0; i < n; i++) {
        const take_job *jb = &jobs[order[i]];
        const gelos_take *t = &jb->t;
        if (!t->has_head)
            continue;
        for (f = 0; f < t->n_frames; f++) {
            if (!t->head_mask[f])
                continue;
            for (k = 0; k < 3; k++) {
                double p = t->head_pos[f * 3 + k] - neu[jb->sess].head_pos[k];
                double e = t->head_euler[f * 3 + k];
                if (p < lo[k])
                    lo[k] = p;
                if (p > hi[k])
                    hi[k] = p;
                if (e < lo[3 + k])
                    lo[3 + k] = e;
                if (e > hi[3 + k])
                    hi[3 + k] = e;
            }
        }
    }
}

/* Each session in turn: its takes back in memory, repaired, its neutral
 * found, the head's ranges widened (lo, hi as head_ranges), its model
 * released, the takes parked again. */
static gelos_status clean_sessions(run *r, size_t *order, unsigned n_threads, char **sessions,
                                   size_t n_sess, gelos_neutral *neu, double lo[6], double hi[6],
                                   gelos_diag *d)
{
    size_t s, i;
    gelos_status st;
    for (i = 0; i < 6; i++) {
        lo[i] = HUGE_VAL;
        hi[i] = -HUGE_VAL;
    }
    for (s = 0; s < n_sess; s++) {
        size_t n_in = 0;
        for (i = 0; i < r->n_jobs; i++)
            if (r->jobs[i].sess == s)
                order[n_in++] = i;
        if ((st = park_all(r->sp, r->jobs, order, n_in, 0, d)) != GELOS_OK ||
            (st = repair_session(r, s, order, n_in, n_threads, sessions[s], d)) != GELOS_OK)
            return st;
        if (!(neu[s].session = gelos_strdup(sessions[s])))
            return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1,
                                  "out of memory cleaning the corpus");
        if ((st = session_neutral(r, s, order, n_in, &neu[s], d)) != GELOS_OK)
            return st;
        head_ranges(r->jobs, order, n_in, neu, lo, hi);
        /* the session's model serves its takes only */
        gelos_face_model_free(r->models[s]);
        r->models[s] = NULL;
        if ((st = park_all(r->sp, r->jobs, order, n_in, 1, d)) != GELOS_OK)
            return st;
    }
    return GELOS_OK;
}

/* The rotation scale, once for the corpus: the widest translation range
 * over the widest rotation range (*trange, *rrange), as the paper does,
 * from the ranges lo, hi of head_ranges. */
static double rotation_scale(const double lo[6], const double hi[6], double *trange, double *rrange,
                             gelos_diag *d)
{
    const double *tr_lo = lo, *tr_hi = hi, *ro_lo = lo + 3, *ro_hi = hi + 3;
    double rot_scale, cap = INFINITY;
    size_t k;
    *trange = *rrange = 0;
    for (k = 0; k < 3; k++) {
        if (tr_hi[k] >= tr_lo[k] && tr_hi[k] - tr_lo[k] > *trange)
            *trange = tr_hi[k] - tr_lo[k];
        if (ro_hi[k] >= ro_lo[k] && ro_hi[k] - ro_lo[k] > *rrange)
            *rrange = ro_hi[k] - ro_lo[k];
    }
    rot_scale = *trange > 0 && *rrange > 0 ? *trange / *rrange : 1.0;
    /* The scaled rotations are kept as rotations (through the quaternion),
     * so no pitch may reach 90 degrees nor a yaw or roll 180. When the
     * paper's factor would take one there (a capture with large head
     * turns), a smaller factor is used: segment and annotate scale the
     * rotations they read by their own range factor, so they still see the
     * paper's normalisation. */
    for (k = 0; k < 3; k++) {
        double a = fabs(ro_lo[k]) > fabs(ro_hi[k]) ? fabs(ro_lo[k]) : fabs(ro_hi[k]);
        double lim = k == 1 ? 89.0 : 179.0;
        if (ro_hi[k] >= ro_lo[k] && a > 0 && lim / a < cap)
            cap = lim / a;
    }
    if (rot_scale > cap) {
        gelos_diag_warn(d,
                        "head rotations scaled by %.4g rather than the paper's %.4g (the "
                        "translation range over the rotation range), so that every angle "
                        "stays a rotation; segment and annotate rescale by their own ranges",
                        cap, rot_scale);
        rot_scale = cap;
    }
    return rot_scale;
}

/* A written take's arrays freed. */
static void drop_arrays(take_job *j)
{
    void **ptr[7];
    size_t len[7], na = park_arrays(&j->t, ptr, len), a;
    for (a = 0; a < na; a++) {
        gelos_free(*ptr[a]);
        *ptr[a] = NULL;
    }
}

/* Every take's counts into sum and hist, normalised and written to
 * out_dir/<name>.c3d, the take it was made from recorded in prov. */
static gelos_status write_takes(const char *out_dir, spill *sp, take_job *jobs, char **names,
                                size_t n, const gelos_neutral *neu, double rot_scale,
                                const gelos_clean_opts *o, gelos_prov *prov,
                                gelos_progress_fn progress, void *ud, gelos_clean_summary *sum,
                                size_t *hist, gelos_diag *d)
{
    size_t i, k, f, mk;
    gelos_status st;
    if ((st = gelos_mkdirs(out_dir, d)) != GELOS_OK)
        return st;
    for (i = 0; i < n; i++) {
        take_job *j = &jobs[i];
        char *path;
        if ((st = unpark(sp, j, d)) != GELOS_OK)
            return st;
        sum->n_frames += j->t.n_frames;
        for (f = 0; f < j->t.n_frames; f++)
            for (mk = 0; mk < j->t.n_markers; mk++)
                sum->n_samples++;
        for (k = 0; k < j->n_gaps; k++) {
            sum->n_missing += j->gaps[k].len;
            hist[gelos_gap_bin(j->gaps[k].len)]++;
        }
        sum->n_filled += j->rep.fill.n_filled;
        sum->n_left += gelos_take_count_missing(&j->t);
        sum->n_spikes += j->rep.spikes.n;
        sum->n_swaps += j->rep.swaps.n;
        sum->n_review += (size_t)j->rep.review;
        if (o->normalize &&
            (st = gelos_clean_normalize_take(&j->t, &neu[j->sess], rot_scale, d)) != GELOS_OK) {
            gelos_diag_prefix(d, "take %s: ", j->t.name ? j->t.name : "");
            return st;
        }
        if (!(path = gelos_asprintf("%s/%s.c3d", out_dir, names[i])))
            return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1,
                                  "out of memory cleaning the corpus");
        st = gelos_c3d_write_take_path(path, &j->t, d);
        gelos_free(path);
        if (!st)
            st = gelos_prov_addf(prov, names[i], d, "takes/%s.c3d", names[i]);
        if (st)
            return st;
        if (!(j->left = gelos_calloc(j->t.n_markers + 1, sizeof *j->left)))
            return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1,
                                  "out of memory cleaning the corpus");
        for (f = 0; f < j->t.n_frames; f++)
            for (mk = 0; mk < j->t.n_markers; mk++)
                j->left[mk] += !j->t.mask[cl_idx(&j->t, f, mk)];
        if (sp && sp->f)
            drop_arrays(j); /* written: the reports need only its counts */
        if (progress && progress(ud, "writing takes", 3 * n + i + 1, 4 * n))
            return gelos_diag_set(d, GELOS_ERR_CANCELLED, "", 0, 0, -1, "cancelled");
    }
    return GELOS_OK;
}

/* Load every take (r->phase 0 on the workers), check they share one marker
 * set, and number their sessions in order of first appearance. */
static gelos_status load_takes(run *r, size_t *order, unsigned n_threads, char **sessions,
                               size_t *n_sess, gelos_diag *d)
{
    take_job *jobs = r->jobs;
    size_t i, s, n = r->n_jobs;
    gelos_status st;
    r->phase = 0;
    r->order = order;
    r->n_order = n;
    run_phase(r, n_threads);
    if (r->cancel)
        return gelos_diag_set(d, GELOS_ERR_CANCELLED, "", 0, 0, -1, "cancelled");
    if ((st = first_failure(jobs, order, n, d)) != GELOS_OK)
        return st;
    for (i = 1; i < n; i++)
        if (jobs[i].t.n_markers != jobs[0].t.n_markers)
            return gelos_diag_set(d, GELOS_ERR_INVALID, jobs[i].path, 0, 0, -1,
                                  "%zu markers where %s has %zu: the takes of a corpus share "
                                  "one marker set",
                                  jobs[i].t.n_markers, jobs[0].path, jobs[0].t.n_markers);
    for (i = 0; i < n; i++) {
        const char *sid = jobs[i].t.session ? jobs[i].t.session : "";
        for (s = 0; s < *n_sess; s++)
            if (strcmp(sessions[s], sid) == 0)
                break;
        if (s == *n_sess && !(sessions[(*n_sess)++] = gelos_strdup(sid)))
            return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1,
                                  "out of memory cleaning the corpus");
        jobs[i].sess = s;
    }
    return GELOS_OK;
}

static void free_jobs(take_job *jobs, size_t n)
{
    size_t i;
    for (i = 0; jobs && i < n; i++) {
        gelos_free(jobs[i].path);
        gelos_take_free(&jobs[i].t);
        gelos_free(jobs[i].gaps);
        gelos_free(jobs[i].left);
        gelos_clean_take_report_free(&jobs[i].rep);
    }
    gelos_free(jobs);
}

/* A job per take, takes_dir/<name>.c3d; NULL when out of memory. */
static take_job *new_jobs(const char *takes_dir, char **names, size_t n)
{
    take_job *jobs = gelos_calloc(n, sizeof *jobs);
    size_t i;
    for (i = 0; jobs && i < n; i++)
        jobs[i].spill_at = -1;
    for (i = 0; jobs && i < n; i++)
        if (!(jobs[i].path = gelos_asprintf("%s/%s.c3d", takes_dir, names[i]))) {
            free_jobs(jobs, n);
            return NULL;
        }
    return jobs;
}

/* The run's mutex and what its workers read; -1 when the mutex cannot be
 * made. */
static int run_start(run *r, const gelos_clean_opts *o, take_job *jobs, size_t n,
                     gelos_progress_fn progress, void *ud)
{
    if (pthread_mutex_init(&r->mu, NULL) != 0)
        return -1;
    r->o = o;
    r->jobs = jobs;
    r->n_jobs = n;
    r->progress = progress;
    r->ud = ud;
    r->total = 4 * n;
    r->sp = spill_open(&r->spill_file);
    return 0;
}

/* 0, 1, ..., n - 1 in a fresh array (gelos_free), NULL when out of memory. */
static size_t *identity_order(size_t n)
{
    size_t i, *order = gelos_mallocarray(n, sizeof *order);
    for (i = 0; order && i < n; i++)
        order[i] = i;
    return order;
}

/* The reports, the outputs of takes the corpus no longer has removed
 * (clean/ holds the takes of takes/ and nothing else), and clean/inputs.json
 * committed; prov is released either way. */
static gelos_status finish_outputs(const char *out_dir, take_job *jobs, char **names, size_t n,
                                   gelos_neutral *neu, size_t n_sess, double rot_scale,
                                   double trange, double rrange, gelos_clean_summary *sum,
                                   size_t *hist, const gelos_clean_opts *o, gelos_prov *prov,
                                   gelos_diag *d)
{
    gelos_status st =
        write_reports(out_dir, jobs, n, neu, n_sess, rot_scale, trange, rrange, sum, hist, o, d);
    if (!st)
        st = gelos_prov_prune(out_dir, ".c3d", (const char *const *)names, n, d);
    if (st) {
        gelos_prov_free(prov);
        return st;
    }
    return gelos_prov_commit(prov, d);
}

gelos_status gelos_clean_corpus(const char *corpus_dir, const gelos_clean_opts *o,
                                gelos_progress_fn progress, void *ud, gelos_clean_summary *summary,
                                gelos_diag *d)
{
    gelos_clean_opts def;
    gelos_clean_summary sum;
    char *takes_dir = NULL, *out_dir = NULL, **names = NULL, **sessions = NULL;
    size_t n_names = 0, s, n_sess = 0;
    size_t hist[GELOS_GAP_BINS] = {0};
    take_job *jobs = NULL;
    gelos_neutral *neu = NULL;
    size_t *order = NULL;
    run r;
    gelos_status st = GELOS_OK;
    unsigned n_threads;
    double t0 = now_s(), rot_scale = 1, trange = 0, rrange = 0, lo[6], hi[6];
    int mutex_ok = 0;
    gelos_prov *prov = NULL;

    memset(&sum, 0, sizeof sum);
    memset(&r, 0, sizeof r);
    if (!o) {
        gelos_clean_opts_default(&def);
        o = &def;
    }
    if (!corpus_dir)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "no corpus folder given");
    n_threads = o->threads ? o->threads : 2;
    takes_dir = gelos_asprintf("%s/takes", corpus_dir);
    out_dir = gelos_asprintf("%s/clean", corpus_dir);
    if (!takes_dir || !out_dir)
        goto nomem;
    if (gelos_list_names(takes_dir, ".c3d", &names, &n_names))
        goto nomem;
    if (n_names == 0) {
        st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, takes_dir, 0, 0, -1,
                            "no .c3d take found (run 'gelos ingest' first)");
        goto done;
    }
    if ((st = gelos_prov_check(corpus_dir, "clean", d)) != GELOS_OK)
        goto done;
    jobs = new_jobs(takes_dir, names, n_names);
    order = identity_order(n_names);
    sessions = gelos_calloc(n_names, sizeof *sessions);
    if (!jobs || !order || !sessions)
        goto nomem;
    if (run_start(&r, o, jobs, n_names, progress, ud) != 0) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "cannot create a mutex");
        goto done;
    }
    mutex_ok = 1;

    if ((st = load_takes(&r, order, n_threads, sessions, &n_sess, d)) != GELOS_OK)
        goto done;
    r.models = gelos_calloc(n_sess, sizeof *r.models);
    neu = gelos_calloc(n_sess, sizeof *neu);
    if (!r.models || !neu)
        goto nomem;
    if ((st = clean_sessions(&r, order, n_threads, sessions, n_sess, neu, lo, hi, d)) != GELOS_OK)
        goto done;
    rot_scale = rotation_scale(lo, hi, &trange, &rrange, d);
    if ((st = gelos_mkdirs(out_dir, d)) != GELOS_OK ||
        (st = cl_prov_begin(corpus_dir, o, &prov, d)) != GELOS_OK ||
        (st = write_takes(out_dir, r.sp, jobs, names, n_names, neu, rot_scale, o, prov, progress,
                          ud, &sum, hist, d)) != GELOS_OK)
        goto done;
    sum.n_takes = n_names;
    sum.n_sessions = n_sess;
    sum.rot_scale = rot_scale;
    sum.seconds = now_s() - t0;
    st = finish_outputs(out_dir, jobs, names, n_names, neu, n_sess, rot_scale, trange, rrange, &sum,
                        hist, o, prov, d);
    prov = NULL;
    if (st)
        goto done;
    sum.seconds = now_s() - t0;
    if (summary)
        *summary = sum;
    goto done;
nomem:
    st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory cleaning the corpus");
done:
    gelos_prov_free(prov);
    if (mutex_ok)
        pthread_mutex_destroy(&r.mu);
    spill_close(r.sp);
    free_jobs(jobs, n_names);
    for (s = 0; s < n_sess; s++) {
        if (r.models)
            gelos_face_model_free(r.models[s]);
        if (neu)
            gelos_neutral_free(&neu[s]);
        gelos_free(sessions[s]);
    }
    gelos_list_free(names, n_names);
    gelos_free(sessions);
    gelos_free(r.models);
    gelos_free(neu);
    gelos_free(order);
    gelos_free(takes_dir);
    gelos_free(out_dir);
    return st;
}
