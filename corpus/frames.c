/* The corpus as matrices: every frame of every take, face deltas from the
 * session's neutral face and head pose, concatenated in take order.
 *
 * Until every corpus has a clean/ folder, takes/ is accepted too: the
 * neutral face is then removed here (neutral_from_session) and missing
 * samples interpolated (fill_gaps) — both deliberately simple, and kept
 * apart so that clean/ data bypasses them. */
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "gelos_c3d.h"
#include "gelos_corpus.h"
#include "gelos_neutral.h"

void gelos_corpus_data_free(gelos_corpus_data *sd)
{
    size_t i;
    if (!sd)
        return;
    for (i = 0; i < sd->n_takes; i++) {
        if (sd->names)
            gelos_free(sd->names[i]);
        if (sd->sessions)
            gelos_free(sd->sessions[i]);
    }
    for (i = 0; i < sd->n_markers && sd->marker_names; i++)
        gelos_free(sd->marker_names[i]);
    gelos_free(sd->names);
    gelos_free(sd->sessions);
    gelos_free(sd->rates);
    gelos_free(sd->offset);
    gelos_free(sd->marker_names);
    gelos_free(sd->face);
    gelos_free(sd->head);
    gelos_free(sd->neutral);
    memset(sd, 0, sizeof *sd);
}

/* The k-th smallest of v[0..n) (reordered): quickselect with a
 * median-of-three pivot, O(n) on average. */
static double select_kth(double *v, size_t n, size_t k)
{
    size_t lo = 0, hi = n - 1;
    while (hi > lo) {
        size_t mid = lo + (hi - lo) / 2, i = lo, j = hi;
        double a = v[lo], b = v[mid], c = v[hi], piv, t;
        piv = a < b ? (b < c ? b : a < c ? c : a) : (a < c ? a : b < c ? c : b);
        while (i <= j) {
            while (v[i] < piv)
                i++;
            while (v[j] > piv)
                j--;
            if (i <= j) {
                t = v[i];
                v[i] = v[j];
                v[j] = t;
                i++;
                if (j == 0)
                    break;
                j--;
            }
        }
        if (k <= j && j != (size_t)-1)
            hi = j;
        else if (k >= i)
            lo = i;
        else
            return v[k];
    }
    return v[k];
}

/* Median of the finite values of v[n] (reordered); NaN when none. */
static double median_of(double *v, size_t n)
{
    size_t m = 0, i;
    double hi, lo;
    for (i = 0; i < n; i++)
        if (isfinite(v[i]))
            v[m++] = v[i];
    if (m == 0)
        return NAN;
    hi = select_kth(v, m, m / 2);
    if (m % 2)
        return hi;
    /* the other middle value is the largest of the lower part */
    lo = v[0];
    for (i = 1; i < m / 2; i++)
        if (v[i] > lo)
            lo = v[i];
    return 0.5 * (lo + hi);
}

/* Linear interpolation over the NaN samples of each column of the rows
 * x[n][cols], held at the ends; a column with no value becomes `fallback`.
 * The rows are walked once in order (a column at a time would stride
 * through the whole take once per column); last[cols] is scratch. Returns
 * how many samples were filled. */
static size_t fill_columns(double *x, size_t n, size_t cols, double fallback, size_t *last)
{
    const size_t none = (size_t)-1;
    size_t i, j, c, filled = 0;
    for (c = 0; c < cols; c++)
        last[c] = none;
    for (i = 0; i < n; i++) {
        const double *row = x + i * cols;
        for (c = 0; c < cols; c++) {
            size_t l = last[c];
            if (!isfinite(row[c]))
                continue;
            if (l == none) {
                for (j = 0; j < i; j++)
                    x[j * cols + c] = row[c];
                filled += i;
            } else if (i > l + 1) {
                double a = x[l * cols + c], b = row[c];
                for (j = l + 1; j < i; j++)
                    x[j * cols + c] = a + (b - a) * (double)(j - l) / (double)(i - l);
                filled += i - l - 1;
            }
            last[c] = i;
        }
    }
    for (c = 0; c < cols; c++) {
        size_t l = last[c];
        if (l == none) {
            for (i = 0; i < n; i++)
                x[i * cols + c] = fallback;
            filled += n;
            continue;
        }
        for (i = l + 1; i < n; i++)
            x[i * cols + c] = x[l * cols + c];
        filled += n - 1 - l;
    }
    return filled;
}

/* The matrices are built take by take (so a corpus never has to be in
 * memory twice), then the neutral is removed and the gaps filled. */
typedef struct builder {
    gelos_corpus_data *sd;
    size_t cap_takes, cap_frames;
    long *neutral_frame; /* [n_takes] */
    int fill_on_add;     /* no neutral to remove: each take's gaps filled as it comes,
                            while its rows are in the cache */
    size_t *last;        /* fill_columns' scratch */
} builder;

/* The gaps of take i's rows: per coordinate, linear in time; a marker
 * never seen in a take is the neutral face itself (delta 0). */
static gelos_status fill_take(builder *b, size_t i)
{
    gelos_corpus_data *sd = b->sd;
    size_t len = sd->offset[i + 1] - sd->offset[i], fd = sd->face_dim;
    if (len == 0)
        return GELOS_OK;
    if (!b->last && !(b->last = gelos_mallocarray(fd > 6 ? fd : 6, sizeof *b->last)))
        return GELOS_ERR_NOMEM;
    sd->n_filled += fill_columns(sd->face + sd->offset[i] * fd, len, fd, 0.0, b->last);
    (void)fill_columns(sd->head + sd->offset[i] * 6, len, 6, 0.0, b->last);
    return GELOS_OK;
}

static gelos_status builder_add(builder *b, const gelos_take *t, gelos_diag *d)
{
    gelos_corpus_data *sd = b->sd;
    size_t j, f, nm, fd, need, i = sd->n_takes;
    if (sd->n_takes == 0) {
        nm = t->n_markers;
        if (nm == 0)
            return gelos_diag_set(d, GELOS_ERR_INVALID, t->name ? t->name : "", 0, 0, -1,
                                  "take has no face markers");
        sd->n_markers = nm;
        sd->face_dim = 3 * nm;
        sd->marker_names = gelos_calloc(nm, sizeof *sd->marker_names);
        sd->neutral = gelos_calloc(3 * nm, sizeof *sd->neutral);
        sd->offset = gelos_calloc(1, sizeof *sd->offset);
        if (!sd->marker_names || !sd->neutral || !sd->offset)
            return GELOS_ERR_NOMEM;
        for (j = 0; j < nm; j++)
            if (!(sd->marker_names[j] = gelos_strdup(t->marker_names[j] ? t->marker_names[j] : "")))
                return GELOS_ERR_NOMEM;
    }
    nm = sd->n_markers;
    fd = sd->face_dim;
    if (t->n_markers != nm)
        return gelos_diag_set(d, GELOS_ERR_INVALID, t->name ? t->name : "", 0, 0, -1,
                              "take has %zu face markers, the first take has %zu", t->n_markers,
                              nm);
    for (j = 0; j < nm; j++)
        if (strcmp(t->marker_names[j] ? t->marker_names[j] : "", sd->marker_names[j]) != 0)
            return gelos_diag_set(d, GELOS_ERR_INVALID, t->name ? t->name : "", 0, 0, -1,
                                  "face marker %zu is '%s', the first take's is '%s'", j + 1,
                                  t->marker_names[j], sd->marker_names[j]);
    if (i == b->cap_takes) {
        size_t nc = b->cap_takes ? b->cap_takes * 2 : 64;
        char **nn = gelos_reallocarray(sd->names, nc, sizeof *nn);
        if (!nn)
            return GELOS_ERR_NOMEM;
        sd->names = nn;
        nn = gelos_reallocarray(sd->sessions, nc, sizeof *nn);
        if (!nn)
            return GELOS_ERR_NOMEM;
        sd->sessions = nn;
        {
            double *nr = gelos_reallocarray(sd->rates, nc, sizeof *nr);
            size_t *no;
            long *nf;
            if (!nr)
                return GELOS_ERR_NOMEM;
            sd->rates = nr;
            no = gelos_reallocarray(sd->offset, nc + 1, sizeof *no);
            if (!no)
                return GELOS_ERR_NOMEM;
            sd->offset = no;
            nf = gelos_reallocarray(b->neutral_frame, nc, sizeof *nf);
            if (!nf)
                return GELOS_ERR_NOMEM;
            b->neutral_frame = nf;
        }
        b->cap_takes = nc;
    }
    if (gelos_add_overflow(sd->n, t->n_frames, &need))
        return GELOS_ERR_OVERFLOW;
    if (need > b->cap_frames) {
        size_t nc = b->cap_frames ? b->cap_frames : 4096, tmp;
        double *nf, *nh;
        while (nc < need)
            nc *= 2;
        if (gelos_mul_overflow(nc, fd, &tmp) || gelos_mul_overflow(nc, 6, &tmp))
            return GELOS_ERR_OVERFLOW;
        nf = gelos_reallocarray(sd->face, nc * fd, sizeof *nf);
        if (!nf)
            return GELOS_ERR_NOMEM;
        sd->face = nf;
        nh = gelos_reallocarray(sd->head, nc * 6, sizeof *nh);
        if (!nh)
            return GELOS_ERR_NOMEM;
        sd->head = nh;
        b->cap_frames = nc;
    }
    sd->names[i] = gelos_strdup(t->name ? t->name : "");
    sd->sessions[i] = gelos_strdup(t->session ? t->session : "");
    if (!sd->names[i] || !sd->sessions[i]) {
        gelos_free(sd->names[i]);
        gelos_free(sd->sessions[i]);
        return GELOS_ERR_NOMEM;
    }
    sd->rates[i] = t->rate;
    b->neutral_frame[i] = t->neutral_frame;
    memcpy(sd->face + sd->n * fd, t->xyz, t->n_frames * fd * sizeof(double));
    for (f = 0; f < t->n_frames; f++) {
        double *h = sd->head + (sd->n + f) * 6;
        if (t->has_head && t->head_mask[f]) {
            memcpy(h, t->head_pos + f * 3, 3 * sizeof(double));
            memcpy(h + 3, t->head_euler + f * 3, 3 * sizeof(double));
        } else {
            for (j = 0; j < 6; j++)
                h[j] = t->has_head ? NAN : 0.0;
        }
    }
    sd->n = need;
    sd->n_takes = i + 1;
    sd->offset[i + 1] = need;
    return b->fill_on_add ? fill_take(b, i) : GELOS_OK;
}

/* Neutral face and head position of one session: the named neutral frame
 * of a take when there is one with every marker present, else the
 * per-coordinate median of the session's frames (most frames of a laughter
 * corpus are neutral or near it). */
static gelos_status neutral_of_session(const builder *b, const char *session, double *col,
                                       double *face_neutral, double head_neutral[3])
{
    const gelos_corpus_data *sd = b->sd;
    size_t i, f, j, k, fd = sd->face_dim;
    for (i = 0; i < sd->n_takes; i++) {
        const double *p;
        long nf = b->neutral_frame[i];
        if (strcmp(sd->sessions[i], session) != 0 || nf < 0 ||
            (size_t)nf >= sd->offset[i + 1] - sd->offset[i])
            continue;
        p = sd->face + (sd->offset[i] + (size_t)nf) * fd;
        for (j = 0; j < fd && isfinite(p[j]); j++)
            ;
        if (j < fd)
            continue;
        memcpy(face_neutral, p, fd * sizeof *p);
        for (j = 0; j < 3; j++)
            head_neutral[j] = sd->head[(sd->offset[i] + (size_t)nf) * 6 + j];
        return GELOS_OK;
    }
    for (j = 0; j < fd + 3; j++) {
        k = 0;
        for (i = 0; i < sd->n_takes; i++) {
            if (strcmp(sd->sessions[i], session) != 0)
                continue;
            for (f = sd->offset[i]; f < sd->offset[i + 1]; f++)
                col[k++] = j < fd ? sd->face[f * fd + j] : sd->head[f * 6 + (j - fd)];
        }
        if (j < fd)
            face_neutral[j] = median_of(col, k);
        else
            head_neutral[j - fd] = median_of(col, k);
    }
    for (j = 0; j < fd; j++)
        if (!isfinite(face_neutral[j]))
            face_neutral[j] = 0; /* a marker never seen in the session */
    for (j = 0; j < 3; j++)
        if (!isfinite(head_neutral[j]))
            head_neutral[j] = 0;
    return GELOS_OK;
}

static gelos_status builder_finish(builder *b, int neutral_removed)
{
    gelos_corpus_data *sd = b->sd;
    size_t i, j, f, q, fd = sd->face_dim, n_sess = 0;
    double *fneu = NULL, *col = NULL;
    double hneu[3];
    gelos_status st = GELOS_OK;
    sd->from_clean = neutral_removed;
    if (!neutral_removed) {
        fneu = gelos_mallocarray(fd, sizeof *fneu);
        col = gelos_mallocarray(sd->n ? sd->n : 1, sizeof *col);
        if (!fneu || !col) {
            st = GELOS_ERR_NOMEM;
            goto done;
        }
        for (i = 0; i < sd->n_takes; i++) {
            const char *s = sd->sessions[i];
            for (q = 0; q < i && strcmp(sd->sessions[q], s) != 0; q++)
                ;
            if (q < i)
                continue; /* session done already */
            neutral_of_session(b, s, col, fneu, hneu);
            for (j = 0; j < fd; j++)
                sd->neutral[j] += fneu[j];
            n_sess++;
            for (q = i; q < sd->n_takes; q++) {
                if (strcmp(sd->sessions[q], s) != 0)
                    continue;
                for (f = sd->offset[q]; f < sd->offset[q + 1]; f++) {
                    double *x = sd->face + f * fd, *h = sd->head + f * 6;
                    for (j = 0; j < fd; j++)
                        x[j] -= fneu[j];
                    for (j = 0; j < 3; j++)
                        h[j] -= hneu[j];
                }
            }
        }
        for (j = 0; j < fd; j++)
            sd->neutral[j] /= (double)n_sess;
    }
    /* the gaps after the neutral is removed (when there was one to remove) */
    for (i = 0; !b->fill_on_add && i < sd->n_takes; i++)
        if ((st = fill_take(b, i)) != GELOS_OK)
            goto done;
    sd->n_filled /= 3;
done:
    gelos_free(fneu);
    gelos_free(col);
    return st;
}

gelos_status gelos_corpus_data_from_takes(const gelos_take *takes, size_t n, int neutral_removed,
                                          gelos_corpus_data *sd, gelos_diag *d)
{
    builder b;
    size_t i;
    gelos_status st = GELOS_OK;
    memset(sd, 0, sizeof *sd);
    memset(&b, 0, sizeof b);
    b.sd = sd;
    if (n == 0)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "no takes to segment");
    b.fill_on_add = neutral_removed;
    for (i = 0; i < n && !st; i++)
        st = builder_add(&b, &takes[i], d);
    if (!st)
        st = builder_finish(&b, neutral_removed);
    gelos_free(b.neutral_frame);
    gelos_free(b.last);
    if (st) {
        if (st == GELOS_ERR_NOMEM || st == GELOS_ERR_OVERFLOW)
            gelos_diag_set(d, st, "", 0, 0, -1, "out of memory assembling the corpus matrix");
        gelos_corpus_data_free(sd);
    }
    return st;
}

/* ---- reading a corpus folder --------------------------------------------- */

/* Data from clean/ are deltas: the neutral face the pictures draw them on
 * is the mean of the sessions' faces in clean/neutral.json. Without that
 * file, or with other markers, it stays at the origin. */
static void neutral_from_clean(const char *dir, gelos_corpus_data *sd)
{
    gelos_neutral_file nf;
    gelos_diag d;
    char *path = gelos_asprintf("%s/neutral.json", dir);
    size_t i, j, used = 0;
    memset(&nf, 0, sizeof nf);
    gelos_diag_init(&d);
    if (path && gelos_neutral_file_read_path(path, &nf, &d) == GELOS_OK) {
        for (i = 0; i < nf.n_sessions; i++)
            used += nf.sessions[i].n_markers == sd->n_markers && nf.sessions[i].face;
        for (i = 0; used && i < nf.n_sessions; i++)
            if (nf.sessions[i].n_markers == sd->n_markers && nf.sessions[i].face)
                for (j = 0; j < sd->face_dim; j++)
                    sd->neutral[j] += nf.sessions[i].face[j] / (double)used;
    }
    gelos_neutral_file_free(&nf);
    gelos_free(path);
}

/* Takes read ahead: a second thread loads the next takes (up to
 * READ_AHEAD of them) while the matrices are built from the ones before,
 * handed over strictly in order, so the result and the first failure are
 * those of reading them one after the other. Without a thread each take
 * is read when it is asked for. */
#define READ_AHEAD 3

typedef struct read_slot {
    gelos_take take;
    gelos_status st;
    gelos_diag d;
} read_slot;

typedef struct take_reader {
    const char *dir;
    char *const *stems;
    const size_t *pick; /* stems to read, in order */
    size_t n, produced, consumed;
    int stop, threaded;
    read_slot slot[READ_AHEAD];
    pthread_mutex_t mu;
    pthread_cond_t cv;
    pthread_t th;
} take_reader;

static void read_one(take_reader *r, size_t k, read_slot *sl)
{
    char *path = gelos_asprintf("%s/%s.c3d", r->dir, r->stems[r->pick[k]]);
    memset(&sl->take, 0, sizeof sl->take);
    gelos_diag_init(&sl->d);
    if (!path) {
        sl->st = gelos_diag_set(&sl->d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        return;
    }
    sl->st = gelos_c3d_load_take(path, &sl->take, &sl->d);
    if (sl->st == GELOS_OK && !sl->take.name &&
        gelos_take_set_str(&sl->take.name, r->stems[r->pick[k]]))
        sl->st = gelos_diag_set(&sl->d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    gelos_free(path);
}

static void *reader_main(void *arg)
{
    take_reader *r = arg;
    size_t k;
    for (k = 0; k < r->n; k++) {
        pthread_mutex_lock(&r->mu);
        while (!r->stop && r->produced - r->consumed == READ_AHEAD)
            pthread_cond_wait(&r->cv, &r->mu);
        if (r->stop) {
            pthread_mutex_unlock(&r->mu);
            break;
        }
        pthread_mutex_unlock(&r->mu);
        read_one(r, k, &r->slot[k % READ_AHEAD]);
        pthread_mutex_lock(&r->mu);
        r->produced++;
        pthread_cond_broadcast(&r->cv);
        pthread_mutex_unlock(&r->mu);
    }
    return NULL;
}

static void reader_start(take_reader *r)
{
    r->threaded = 0;
    if (r->n < 2 || pthread_mutex_init(&r->mu, NULL) != 0)
        return;
    if (pthread_cond_init(&r->cv, NULL) != 0) {
        pthread_mutex_destroy(&r->mu);
        return;
    }
    r->threaded = pthread_create(&r->th, NULL, reader_main, r) == 0;
    if (!r->threaded) {
        pthread_cond_destroy(&r->cv);
        pthread_mutex_destroy(&r->mu);
    }
}

/* The k-th take (k counts up from 0, one call each); the caller frees it
 * with reader_done. */
static read_slot *reader_get(take_reader *r, size_t k)
{
    read_slot *sl = &r->slot[k % READ_AHEAD];
    if (!r->threaded) {
        read_one(r, k, sl);
        return sl;
    }
    pthread_mutex_lock(&r->mu);
    while (r->produced <= k)
        pthread_cond_wait(&r->cv, &r->mu);
    pthread_mutex_unlock(&r->mu);
    return sl;
}

static void reader_done(take_reader *r, read_slot *sl)
{
    gelos_take_free(&sl->take);
    if (!r->threaded)
        return;
    pthread_mutex_lock(&r->mu);
    r->consumed++;
    pthread_cond_broadcast(&r->cv);
    pthread_mutex_unlock(&r->mu);
}

/* Stops the thread and frees the takes it read ahead. */
static void reader_stop(take_reader *r)
{
    size_t k;
    if (!r->threaded)
        return;
    pthread_mutex_lock(&r->mu);
    r->stop = 1;
    pthread_cond_broadcast(&r->cv);
    pthread_mutex_unlock(&r->mu);
    pthread_join(r->th, NULL);
    for (k = r->consumed; k < r->produced; k++)
        gelos_take_free(&r->slot[k % READ_AHEAD].take);
    pthread_cond_destroy(&r->cv);
    pthread_mutex_destroy(&r->mu);
    r->threaded = 0;
}

/* d takes sl's warnings, and its failure when it has one. */
static gelos_status reader_status(const read_slot *sl, gelos_diag *d)
{
    gelos_diag_take_warnings(d, &sl->d);
    if (sl->st != GELOS_OK && d) {
        d->status = sl->d.status;
        memcpy(d->path, sl->d.path, sizeof d->path);
        d->line = sl->d.line;
        d->column = sl->d.column;
        d->offset = sl->d.offset;
        memcpy(d->message, sl->d.message, sizeof d->message);
    }
    return sl->st;
}

gelos_status gelos_corpus_load(const char *corpus_dir, gelos_corpus_source source,
                               const char *const *subset, size_t n_subset,
                               gelos_progress_fn progress, void *ud, gelos_corpus_data *sd,
                               gelos_diag *d)
{
    char *dir = NULL, *path = NULL;
    char **stems = NULL;
    size_t n_stems = 0, i, k;
    take_reader rd;
    size_t *pick = NULL, n_pick = 0;
    builder b;
    gelos_status st = GELOS_OK;
    int clean = 0;

    memset(sd, 0, sizeof *sd);
    memset(&b, 0, sizeof b);
    memset(&rd, 0, sizeof rd);
    b.sd = sd;
    if (source != GELOS_CORPUS_SOURCE_TAKES) {
        if (!(dir = gelos_asprintf("%s/clean", corpus_dir)))
            goto nomem;
        if ((st = gelos_list_names(dir, ".c3d", &stems, &n_stems)))
            goto nomem;
        clean = n_stems > 0;
        if (!clean && source == GELOS_CORPUS_SOURCE_CLEAN) {
            st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, dir, 0, 0, -1,
                                "no clean takes (*.c3d); run 'gelos clean' first");
            goto done;
        }
    }
    if (!clean) {
        gelos_free(dir);
        if (!(dir = gelos_asprintf("%s/takes", corpus_dir)))
            goto nomem;
        if ((st = gelos_list_names(dir, ".c3d", &stems, &n_stems)))
            goto nomem;
        if (n_stems == 0) {
            st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, dir, 0, 0, -1,
                                "no takes (*.c3d); run 'gelos ingest' first");
            goto done;
        }
    }
    for (k = 0; subset && k < n_subset; k++) {
        for (i = 0; i < n_stems && strcmp(subset[k], stems[i]) != 0; i++)
            ;
        if (i == n_stems) {
            st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, dir, 0, 0, -1, "no take named '%s'",
                                subset[k]);
            goto done;
        }
    }
    if (!(pick = gelos_mallocarray(n_stems + 1, sizeof *pick)))
        goto nomem;
    for (i = 0; i < n_stems; i++) {
        if (subset) {
            int found = 0;
            for (k = 0; k < n_subset && !found; k++)
                found = strcmp(subset[k], stems[i]) == 0;
            if (!found)
                continue;
        }
        pick[n_pick++] = i;
    }
    b.fill_on_add = clean;
    memset(&rd, 0, sizeof rd);
    rd.dir = dir;
    rd.stems = stems;
    rd.pick = pick;
    rd.n = n_pick;
    reader_start(&rd);
    for (k = 0; k < n_pick; k++) {
        read_slot *sl = reader_get(&rd, k);
        i = pick[k];
        if ((st = reader_status(sl, d)) != GELOS_OK) {
            reader_done(&rd, sl);
            goto done;
        }
        st = builder_add(&b, &sl->take, d);
        reader_done(&rd, sl);
        if (st) {
            if (st == GELOS_ERR_NOMEM || st == GELOS_ERR_OVERFLOW)
                goto nomem;
            gelos_free(path);
            if (!(path = gelos_asprintf("%s/%s.c3d", dir, stems[i])))
                goto nomem;
            gelos_diag_prefix(d, "%s: ", path);
            goto done;
        }
        if (progress && progress(ud, "loading takes", i + 1, n_stems)) {
            st = gelos_diag_set(d, GELOS_ERR_CANCELLED, "", 0, 0, -1, "cancelled");
            goto done;
        }
    }
    if (sd->n_takes == 0) {
        st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, dir, 0, 0, -1, "no takes selected");
        goto done;
    }
    if ((st = builder_finish(&b, clean)))
        goto nomem;
    if (clean)
        neutral_from_clean(dir, sd);
    goto done;
nomem:
    st = gelos_diag_set(d, GELOS_ERR_NOMEM, corpus_dir, 0, 0, -1, "out of memory");
done:
    reader_stop(&rd);
    gelos_free(pick);
    gelos_free(b.neutral_frame);
    gelos_free(b.last);
    if (st)
        gelos_corpus_data_free(sd);
    for (i = 0; i < n_stems; i++)
        gelos_free(stems[i]);
    gelos_free(stems);
    gelos_free(dir);
    gelos_free(path);
    return st;
}
