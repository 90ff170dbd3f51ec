/* The corpus generator's driver: options, one utterance from plan to takes,
 * and the loop over utterances (two worker threads when there is more
 * than one utterance; every utterance has its own random stream, so the
 * output does not depend on the scheduling).
 */
#include <pthread.h>
#include <string.h>

#include "synth_internal.h"

void gelos_synth_opts_default(gelos_synth_opts *o)
{
    memset(o, 0, sizeof *o);
    o->preset = GELOS_SYNTH_SMALL;
    o->seed = 1;
    o->write_csv = 1;
    o->write_c3d = 1;
    o->write_wav = 1;
    o->audio_rate = 16000;
}

void synth_utt_data_free(synth_utt_data *x)
{
    if (!x)
        return;
    synth_latents_free(&x->lat);
    gelos_take_free(&x->clean);
    gelos_take_free(&x->observed);
    synth_artefacts_free(&x->art);
    gelos_free(x->audio);
    memset(x, 0, sizeof *x);
}

static gelos_status clean_take(const synth_plan *p, size_t ui, synth_utt_data *x)
{
    const synth_utt *u = &p->utt[ui];
    const synth_session *ss = &p->sess[u->session - 1];
    const char *const *fn = gelos_synth_face_marker_names();
    const char *const *bn = gelos_synth_headband_marker_names();
    const double *band = gelos_synth_headband_positions();
    gelos_take *t = &x->clean;
    char buf[64];
    size_t f, m, k;
    gelos_status st;

    st = gelos_take_alloc(t, u->n_frames, SYN_N_MARKERS, 1);
    if (st != GELOS_OK)
        return st;
    t->rate = SYN_RATE;
    t->coords = GELOS_COORDS_LAB;
    t->start_time = 0;
    t->neutral_frame = u->neutral_frame;
    snprintf(buf, sizeof buf, "s%u", u->session);
    if ((st = gelos_take_set_str(&t->name, u->name)) != GELOS_OK ||
        (st = gelos_take_set_str(&t->session, buf)) != GELOS_OK)
        return st;
    snprintf(buf, sizeof buf, "%s.wav", u->name);
    if ((st = gelos_take_set_str(&t->audio_path, buf)) != GELOS_OK)
        return st;
    for (m = 0; m < GELOS_SYNTH_N_FACE; m++)
        if ((st = gelos_take_set_marker_name(t, m, fn[m])) != GELOS_OK)
            return st;
    for (m = 0; m < GELOS_SYNTH_N_HEADBAND; m++)
        if ((st = gelos_take_set_marker_name(t, GELOS_SYNTH_N_FACE + m, bn[m])) != GELOS_OK)
            return st;
    for (f = 0; f < u->n_frames; f++) {
        double face[GELOS_SYNTH_N_FACE][3], q[4], pos[3];
        gelos_euler_to_quat(&x->lat.euler[f * 3], q);
        memcpy(pos, &x->lat.pos[f * 3], sizeof pos);
        synth_face_pose(&p->model, &x->lat.lat[f * LAT_COUNT], (const double(*)[3])ss->offset,
                        &x->lat.jitter[f * GELOS_SYNTH_N_FACE * 3], face);
        for (m = 0; m < SYN_N_MARKERS; m++) {
            const double *ph =
                m < GELOS_SYNTH_N_FACE ? face[m] : &band[(m - GELOS_SYNTH_N_FACE) * 3];
            double pl[3];
            gelos_quat_rotate(q, ph, pl);
            for (k = 0; k < 3; k++)
                pl[k] += pos[k];
            gelos_take_set_sample(t, f, m, pl, 0);
        }
        gelos_take_set_head(t, f, q, pos);
    }
    for (k = 0; k < x->lat.n_blink; k++) {
        st = gelos_take_add_event(t, "blink", "", (double)x->lat.blink[k].onset / SYN_RATE,
                                  (double)x->lat.blink[k].len / SYN_RATE);
        if (st != GELOS_OK)
            return st;
    }
    if ((st = gelos_take_set_meta(t, "generator", "gelos synth")) != GELOS_OK ||
        (st = gelos_take_set_meta(t, "sequence", u->seq)) != GELOS_OK)
        return st;
    return GELOS_OK;
}

gelos_status synth_utt_generate(const synth_plan *p, size_t ui, synth_utt_data *x, gelos_diag *d)
{
    const synth_utt *u = &p->utt[ui];
    gelos_status st;

    memset(x, 0, sizeof *x);
    st = synth_latents_make(p, ui, &x->lat);
    if (st == GELOS_OK)
        st = clean_take(p, ui, x);
    if (st == GELOS_OK)
        st = synth_observe(p, ui, &x->lat, &x->clean, &x->observed, &x->art);
    if (st == GELOS_OK && p->opts.write_wav)
        st = synth_audio(p, ui, &x->lat, p->opts.audio_rate ? p->opts.audio_rate : 16000, &x->audio,
                         &x->n_audio);
    if (st != GELOS_OK) {
        gelos_diag_set(d, st, NULL, 0, 0, -1, "utterance %s: %s", u->name, gelos_status_str(st));
        synth_utt_data_free(x);
    }
    return st;
}

/* ---- the corpus loop --------------------------------------------------------- */

#define N_WORKERS 4

typedef struct corpus_job {
    const char *dir;
    const synth_plan *plan;
    synth_utt_summary *sum;
    pthread_mutex_t lock;
    pthread_cond_t cond;
    size_t next;       /* next utterance to take */
    size_t *done_flag; /* [n_utt] 1 when written */
    int failed, cancelled;
    gelos_status st;
    gelos_diag diag;
} corpus_job;

static gelos_status do_one(corpus_job *J, size_t i, gelos_diag *d)
{
    synth_utt_data x;
    synth_utt_summary *s = &J->sum[i];
    gelos_status st = synth_utt_generate(J->plan, i, &x, d);
    if (st != GELOS_OK)
        return st;
    st = synth_write_utt(J->dir, J->plan, i, &x, d);
    if (st == GELOS_OK) {
        s->n_blink = x.lat.n_blink;
        s->blink = x.lat.blink;
        x.lat.blink = NULL;
        x.lat.n_blink = 0;
        s->art = x.art;
        memset(&x.art, 0, sizeof x.art);
    }
    synth_utt_data_free(&x);
    return st;
}

static void *worker(void *arg)
{
    corpus_job *J = arg;
    for (;;) {
        size_t i;
        gelos_diag d;
        gelos_status st;
        pthread_mutex_lock(&J->lock);
        if (J->failed || J->cancelled || J->next >= J->plan->n_utt) {
            pthread_mutex_unlock(&J->lock);
            break;
        }
        i = J->next++;
        pthread_mutex_unlock(&J->lock);
        gelos_diag_init(&d);
        st = do_one(J, i, &d);
        pthread_mutex_lock(&J->lock);
        if (st != GELOS_OK && !J->failed) {
            J->failed = 1;
            J->st = st;
            J->diag = d;
        }
        J->done_flag[i] = 1;
        pthread_cond_broadcast(&J->cond);
        pthread_mutex_unlock(&J->lock);
    }
    return NULL;
}

static void summaries_free(synth_utt_summary *s, size_t n)
{
    size_t i;
    if (!s)
        return;
    for (i = 0; i < n; i++) {
        gelos_free(s[i].blink);
        synth_artefacts_free(&s[i].art);
    }
    gelos_free(s);
}

/* The output folder and its truth/ (and c3d/ when C3D files are written)
 * subfolders; a failure is described in d. */
static gelos_status make_dirs(const char *out_dir, const gelos_synth_opts *opts, gelos_diag *d)
{
    char *sub = NULL;
    gelos_status st = gelos_mkdirs(out_dir, d);
    if (st == GELOS_OK) {
        sub = gelos_asprintf("%s/truth", out_dir);
        st = sub ? gelos_mkdirs(sub, d) : GELOS_ERR_NOMEM;
        gelos_free(sub);
    }
    if (st == GELOS_OK && opts->write_c3d) {
        sub = gelos_asprintf("%s/c3d", out_dir);
        st = sub ? gelos_mkdirs(sub, d) : GELOS_ERR_NOMEM;
        gelos_free(sub);
    }
    if (st == GELOS_ERR_NOMEM)
        gelos_diag_set(d, st, out_dir, 0, 0, -1, "out of memory");
    return st;
}

/* Every utterance of J->plan made by up to N_WORKERS threads (or by the
 * calling thread when there is one utterance or no thread starts), with
 * progress reported in utterance order from the calling thread; a progress
 * callback returning nonzero sets J->cancelled. Returns how many
 * utterances were reported done; J->failed and J->cancelled say how it
 * ended. */
static size_t run_workers(corpus_job *J, gelos_progress_fn progress, void *ud)
{
    const synth_plan *plan = J->plan;
    pthread_t th[N_WORKERS];
    size_t n_threads = 0, i, reported = 0;

    pthread_mutex_init(&J->lock, NULL);
    pthread_cond_init(&J->cond, NULL);
    if (plan->n_utt > 1)
        for (i = 0; i < N_WORKERS; i++) {
            if (pthread_create(&th[n_threads], NULL, worker, J) != 0)
                break;
            n_threads++;
        }
    if (n_threads == 0) {
        worker(J);
    }
    /* progress, in utterance order, from the calling thread */
    pthread_mutex_lock(&J->lock);
    while (reported < plan->n_utt) {
        while (reported < plan->n_utt && J->done_flag[reported]) {
            const char *name = plan->utt[reported].name;
            reported++;
            if (progress && !J->failed && !J->cancelled) {
                int stop;
                pthread_mutex_unlock(&J->lock);
                stop = progress(ud, name, reported, plan->n_utt);
                pthread_mutex_lock(&J->lock);
                if (stop)
                    J->cancelled = 1;
            }
        }
        if (J->failed || J->cancelled)
            break;
        if (reported < plan->n_utt)
            pthread_cond_wait(&J->cond, &J->lock);
    }
    pthread_mutex_unlock(&J->lock);
    for (i = 0; i < n_threads; i++)
        pthread_join(th[i], NULL);
    pthread_mutex_destroy(&J->lock);
    pthread_cond_destroy(&J->cond);
    return reported;
}

gelos_status gelos_synth_corpus(const char *out_dir, const gelos_synth_opts *o,
                                gelos_progress_fn progress, void *ud, gelos_diag *d)
{
    synth_plan plan;
    gelos_synth_opts opts;
    corpus_job J;
    size_t reported;
    gelos_status st;

    if (!out_dir || !*out_dir)
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1, "no output folder");
    if (o)
        opts = *o;
    else
        gelos_synth_opts_default(&opts);
    if (opts.preset != GELOS_SYNTH_SMALL && opts.preset != GELOS_SYNTH_FULL)
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1, "unknown preset %d",
                              (int)opts.preset);
    if (opts.audio_rate == 0)
        opts.audio_rate = 16000;
    if (opts.audio_rate < 1000 || opts.audio_rate > 192000)
        return gelos_diag_set(d, GELOS_ERR_RANGE, NULL, 0, 0, -1,
                              "audio rate %u Hz: expected 1000 to 192000", opts.audio_rate);
    st = synth_plan_make(&plan, &opts, d);
    if (st != GELOS_OK)
        return st;

    memset(&J, 0, sizeof J);
    J.dir = out_dir;
    J.plan = &plan;
    J.sum = gelos_calloc(plan.n_utt, sizeof *J.sum);
    J.done_flag = gelos_calloc(plan.n_utt, sizeof *J.done_flag);
    if (!J.sum || !J.done_flag) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, out_dir, 0, 0, -1, "out of memory");
        goto out;
    }
    if ((st = make_dirs(out_dir, &opts, d)) != GELOS_OK)
        goto out;
    reported = run_workers(&J, progress, ud);
    if (J.failed) {
        st = J.st;
        if (d)
            *d = J.diag;
        goto out;
    }
    if (J.cancelled) {
        st = gelos_diag_set(d, GELOS_ERR_CANCELLED, out_dir, 0, 0, -1,
                            "cancelled after %zu of %zu utterances", reported, plan.n_utt);
        goto out;
    }
    st = synth_write_truth(out_dir, &plan, J.sum, d);
out:
    summaries_free(J.sum, plan.n_utt);
    gelos_free(J.done_flag);
    synth_plan_free(&plan);
    return st;
}
