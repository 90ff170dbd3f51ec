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
 * memory twice), then the neutral is removed and the gaps filled. A
 * stream's builder (one_take) keeps only the take just read, at row 0,
 * beside the index of every take. */
typedef struct builder {
    gelos_corpus_data *sd;
    size_t cap_takes, cap_frames;
    long *neutral_frame; /* [n_takes] */
    int fill_on_add;     /* no neutral to remove: each take's gaps filled as it comes,
                            while its rows are in the cache */
    int one_take;        /* face and head hold the last take, from row 0 */
    size_t *last;        /* fill_columns' scratch */
} builder;

/* The gaps of a take's rows face[len][face_dim], head[len][6]: per
 * coordinate, linear in time; a marker never seen in a take is the
 * neutral face itself (delta 0). *filled counts the face samples. */
static gelos_status fill_rows(builder *b, double *face, double *head, size_t len, size_t *filled)
{
    size_t fd = b->sd->face_dim;
    if (len == 0)
        return GELOS_OK;
    if (!b->last && !(b->last = gelos_mallocarray(fd > 6 ? fd : 6, sizeof *b->last)))
        return GELOS_ERR_NOMEM;
    *filled += fill_columns(face, len, fd, 0.0, b->last);
    (void)fill_columns(head, len, 6, 0.0, b->last);
    return GELOS_OK;
}

static gelos_status fill_take(builder *b, size_t i)
{
    gelos_corpus_data *sd = b->sd;
    size_t a = sd->offset[i];
    return fill_rows(b, sd->face + a * sd->face_dim, sd->head + a * 6, sd->offset[i + 1] - a,
                     &sd->n_filled);
}

/* The first take sets the face markers; every other must have the same. */
static gelos_status builder_markers(builder *b, const gelos_take *t, gelos_diag *d)
{
    gelos_corpus_data *sd = b->sd;
    size_t j, nm;
    if (sd->n_takes == 0 && !sd->marker_names) {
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
    if (t->n_markers != nm)
        return gelos_diag_set(d, GELOS_ERR_INVALID, t->name ? t->name : "", 0, 0, -1,
                              "take has %zu face markers, the first take has %zu", t->n_markers,
                              nm);
    for (j = 0; j < nm; j++)
        if (strcmp(t->marker_names[j] ? t->marker_names[j] : "", sd->marker_names[j]) != 0)
            return gelos_diag_set(d, GELOS_ERR_INVALID, t->name ? t->name : "", 0, 0, -1,
                                  "face marker %zu is '%s', the first take's is '%s'", j + 1,
                                  t->marker_names[j], sd->marker_names[j]);
    return GELOS_OK;
}

/* Room for one more take in the index. */
static gelos_status builder_grow_index(builder *b)
{
    gelos_corpus_data *sd = b->sd;
    size_t nc;
    char **nn;
    double *nr;
    size_t *no;
    long *nf;
    if (sd->n_takes < b->cap_takes)
        return GELOS_OK;
    nc = b->cap_takes ? b->cap_takes * 2 : 64;
    if (!(nn = gelos_reallocarray(sd->names, nc, sizeof *nn)))
        return GELOS_ERR_NOMEM;
    sd->names = nn;
    if (!(nn = gelos_reallocarray(sd->sessions, nc, sizeof *nn)))
        return GELOS_ERR_NOMEM;
    sd->sessions = nn;
    if (!(nr = gelos_reallocarray(sd->rates, nc, sizeof *nr)))
        return GELOS_ERR_NOMEM;
    sd->rates = nr;
    if (!(no = gelos_reallocarray(sd->offset, nc + 1, sizeof *no)))
        return GELOS_ERR_NOMEM;
    sd->offset = no;
    if (!(nf = gelos_reallocarray(b->neutral_frame, nc, sizeof *nf)))
        return GELOS_ERR_NOMEM;
    b->neutral_frame = nf;
    b->cap_takes = nc;
    return GELOS_OK;
}

/* Room for `need` rows in face and head (doubling). */
static gelos_status builder_grow_rows(builder *b, size_t need)
{
    gelos_corpus_data *sd = b->sd;
    size_t nc = b->cap_frames ? b->cap_frames : 4096, tmp;
    double *nf, *nh;
    if (need <= b->cap_frames && sd->face)
        return GELOS_OK;
    while (nc < need)
        nc *= 2;
    if (gelos_mul_overflow(nc, sd->face_dim, &tmp) || gelos_mul_overflow(nc, 6, &tmp))
        return GELOS_ERR_OVERFLOW;
    if (!(nf = gelos_reallocarray(sd->face, nc * sd->face_dim, sizeof *nf)))
        return GELOS_ERR_NOMEM;
    sd->face = nf;
    if (!(nh = gelos_reallocarray(sd->head, nc * 6, sizeof *nh)))
        return GELOS_ERR_NOMEM;
    sd->head = nh;
    b->cap_frames = nc;
    return GELOS_OK;
}

/* t's face rows and head pose from row `row0` on (room made already). */
static void builder_rows(builder *b, const gelos_take *t, size_t row0)
{
    gelos_corpus_data *sd = b->sd;
    size_t f, j, fd = sd->face_dim;
    memcpy(sd->face + row0 * fd, t->xyz, t->n_frames * fd * sizeof(double));
    for (f = 0; f < t->n_frames; f++) {
        double *h = sd->head + (row0 + f) * 6;
        if (t->has_head && t->head_mask[f]) {
            memcpy(h, t->head_pos + f * 3, 3 * sizeof(double));
            memcpy(h + 3, t->head_euler + f * 3, 3 * sizeof(double));
        } else {
            for (j = 0; j < 6; j++)
                h[j] = t->has_head ? NAN : 0.0;
        }
    }
}

static gelos_status builder_add(builder *b, const gelos_take *t, gelos_diag *d)
{
    gelos_corpus_data *sd = b->sd;
    size_t need, row0, i = sd->n_takes;
    gelos_status st;
    if ((st = builder_markers(b, t, d)) || (st = builder_grow_index(b)))
        return st;
    if (gelos_add_overflow(sd->n, t->n_frames, &need))
        return GELOS_ERR_OVERFLOW;
    row0 = b->one_take ? 0 : sd->n;
    if ((st = builder_grow_rows(b, row0 + t->n_frames)))
        return st;
    sd->names[i] = gelos_strdup(t->name ? t->name : "");
    sd->sessions[i] = gelos_strdup(t->session ? t->session : "");
    if (!sd->names[i] || !sd->sessions[i]) {
        gelos_free(sd->names[i]);
        gelos_free(sd->sessions[i]);
        return GELOS_ERR_NOMEM;
    }
    sd->rates[i] = t->rate;
    b->neutral_frame[i] = t->neutral_frame;
    builder_rows(b, t, row0);
    sd->n = need;
    sd->n_takes = i + 1;
    sd->offset[i + 1] = need;
    if (!b->fill_on_add)
        return GELOS_OK;
    if (b->one_take)
        return fill_rows(b, sd->face, sd->head, t->n_frames, &sd->n_filled);
    return fill_take(b, i);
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

/* ---- the corpus take by take ---------------------------------------------
 *
 * A stream reads the takes of a pass in corpus order (read ahead on the
 * second thread), each made into the rows gelos_corpus_load would put in
 * its matrices: the same values, one take in memory. The first full pass
 * builds the index. Takes from takes/ need their session's neutral face
 * first: it is found when the stream opens, one session in memory at a
 * time, as builder_finish finds it. */
struct gelos_corpus_stream {
    char *corpus_dir, *dir;
    char **stems;
    size_t n_stems, *pick, n_pick;
    int clean;
    take_reader rd;
    int reading; /* rd started for this pass */
    size_t k;    /* takes of this pass handed out */
    int indexed; /* the index is complete (a pass is over) */
    int counted; /* the filled samples are counted (a filling pass is over) */
    builder b;   /* b.sd = &sd */
    gelos_corpus_data sd;
    size_t *take_sess; /* [n_pick] session of each take (takes/) */
    double *neu_face;  /* [n_sess][face_dim] each session's neutral (takes/) */
    double *neu_head;  /* [n_sess][3] */
    gelos_progress_fn progress;
    void *ud;
};

const gelos_corpus_data *gelos_corpus_stream_index(const gelos_corpus_stream *s)
{
    return &s->sd;
}

size_t gelos_corpus_stream_takes(const gelos_corpus_stream *s)
{
    return s->n_pick;
}

void gelos_corpus_stream_close(gelos_corpus_stream *s)
{
    size_t i;
    if (!s)
        return;
    reader_stop(&s->rd);
    gelos_corpus_data_free(&s->sd);
    gelos_free(s->b.neutral_frame);
    gelos_free(s->b.last);
    for (i = 0; i < s->n_stems; i++)
        gelos_free(s->stems[i]);
    gelos_free(s->stems);
    gelos_free(s->pick);
    gelos_free(s->take_sess);
    gelos_free(s->neu_face);
    gelos_free(s->neu_head);
    gelos_free(s->dir);
    gelos_free(s->corpus_dir);
    gelos_free(s);
}

/* The folder (clean/ or takes/) and its takes, sorted by name. */
static gelos_status stream_list(gelos_corpus_stream *s, gelos_corpus_source source, gelos_diag *d)
{
    if (source != GELOS_CORPUS_SOURCE_TAKES) {
        if (!(s->dir = gelos_asprintf("%s/clean", s->corpus_dir)) ||
            gelos_list_names(s->dir, ".c3d", &s->stems, &s->n_stems))
            return GELOS_ERR_NOMEM;
        s->clean = s->n_stems > 0;
        if (!s->clean && source == GELOS_CORPUS_SOURCE_CLEAN)
            return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, s->dir, 0, 0, -1,
                                  "no clean takes (*.c3d); run 'gelos clean' first");
    }
    if (!s->clean) {
        gelos_free(s->dir);
        if (!(s->dir = gelos_asprintf("%s/takes", s->corpus_dir)) ||
            gelos_list_names(s->dir, ".c3d", &s->stems, &s->n_stems))
            return GELOS_ERR_NOMEM;
        if (s->n_stems == 0)
            return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, s->dir, 0, 0, -1,
                                  "no takes (*.c3d); run 'gelos ingest' first");
    }
    return GELOS_OK;
}

/* The takes to read: all, or those the subset names (each must exist). */
static gelos_status stream_pick(gelos_corpus_stream *s, const char *const *subset, size_t n_subset,
                                gelos_diag *d)
{
    size_t i, k;
    for (k = 0; subset && k < n_subset; k++) {
        for (i = 0; i < s->n_stems && strcmp(subset[k], s->stems[i]) != 0; i++)
            ;
        if (i == s->n_stems)
            return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, s->dir, 0, 0, -1, "no take named '%s'",
                                  subset[k]);
    }
    if (!(s->pick = gelos_mallocarray(s->n_stems + 1, sizeof *s->pick)))
        return GELOS_ERR_NOMEM;
    for (i = 0; i < s->n_stems; i++) {
        int found = !subset;
        for (k = 0; subset && k < n_subset && !found; k++)
            found = strcmp(subset[k], s->stems[i]) == 0;
        if (found)
            s->pick[s->n_pick++] = i;
    }
    if (s->n_pick == 0)
        return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, s->dir, 0, 0, -1, "no takes selected");
    return GELOS_OK;
}

/* A take read again on a later pass: the same take as the index says,
 * its rows at row 0. */
static gelos_status builder_again(builder *b, const gelos_take *t, size_t i, gelos_diag *d)
{
    gelos_corpus_data *sd = b->sd;
    gelos_status st;
    size_t dummy = 0;
    if ((st = builder_markers(b, t, d)))
        return st;
    if (t->n_frames != sd->offset[i + 1] - sd->offset[i])
        return gelos_diag_set(d, GELOS_ERR_STALE, t->name ? t->name : "", 0, 0, -1,
                              "take has %zu frames, %zu when it was read before", t->n_frames,
                              sd->offset[i + 1] - sd->offset[i]);
    if ((st = builder_grow_rows(b, t->n_frames)))
        return st;
    builder_rows(b, t, 0);
    return b->fill_on_add ? fill_rows(b, sd->face, sd->head, t->n_frames, &dummy) : GELOS_OK;
}

/* The k-th take of the pass into the builder's rows (the index grown on
 * the first pass). Errors name the take's file. */
static gelos_status stream_read(gelos_corpus_stream *s, gelos_diag *d)
{
    read_slot *sl;
    gelos_status st;
    char *path;
    if (!s->reading) {
        memset(&s->rd, 0, sizeof s->rd);
        s->rd.dir = s->dir;
        s->rd.stems = s->stems;
        s->rd.pick = s->pick;
        s->rd.n = s->n_pick;
        reader_start(&s->rd);
        s->reading = 1;
    }
    sl = reader_get(&s->rd, s->k);
    if ((st = reader_status(sl, d)) != GELOS_OK) {
        reader_done(&s->rd, sl);
        return st;
    }
    st = s->indexed ? builder_again(&s->b, &sl->take, s->k, d) : builder_add(&s->b, &sl->take, d);
    reader_done(&s->rd, sl);
    if (st == GELOS_ERR_NOMEM || st == GELOS_ERR_OVERFLOW)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, s->corpus_dir, 0, 0, -1, "out of memory");
    if (st) {
        if (!(path = gelos_asprintf("%s/%s.c3d", s->dir, s->stems[s->pick[s->k]])))
            return gelos_diag_set(d, GELOS_ERR_NOMEM, s->corpus_dir, 0, 0, -1, "out of memory");
        gelos_diag_prefix(d, "%s: ", path);
        gelos_free(path);
    }
    return st;
}

/* The end of a pass: the index complete, the filled samples counted. */
static void stream_pass_done(gelos_corpus_stream *s)
{
    reader_stop(&s->rd);
    s->reading = 0;
    if (!s->indexed && s->clean)
        neutral_from_clean(s->dir, &s->sd);
    s->indexed = 1;
    if (!s->counted && (s->clean || s->neu_face)) {
        s->sd.n_filled /= 3;
        s->counted = 1;
    }
}

/* takes/: the session's neutral taken off the take's rows, then its gaps
 * filled — builder_finish's order. */
static gelos_status stream_neutral_fill(gelos_corpus_stream *s, size_t len)
{
    gelos_corpus_data *sd = &s->sd;
    size_t f, j, q = s->take_sess[s->k], fd = sd->face_dim, dummy = 0;
    const double *fneu = s->neu_face + q * fd, *hneu = s->neu_head + q * 3;
    for (f = 0; f < len; f++) {
        double *x = sd->face + f * fd, *h = sd->head + f * 6;
        for (j = 0; j < fd; j++)
            x[j] -= fneu[j];
        for (j = 0; j < 3; j++)
            h[j] -= hneu[j];
    }
    return fill_rows(&s->b, sd->face, sd->head, len, s->counted ? &dummy : &sd->n_filled);
}

gelos_status gelos_corpus_stream_next(gelos_corpus_stream *s, gelos_corpus_take *t, int *got,
                                      gelos_diag *d)
{
    gelos_corpus_data *sd = &s->sd;
    size_t len;
    gelos_status st;
    *got = 0;
    if (s->k == s->n_pick) {
        stream_pass_done(s);
        return GELOS_OK;
    }
    if ((st = stream_read(s, d)))
        return st;
    len = sd->offset[s->k + 1] - sd->offset[s->k];
    if (s->neu_face && (st = stream_neutral_fill(s, len)))
        return gelos_diag_set(d, st, s->corpus_dir, 0, 0, -1, "out of memory");
    if (!s->indexed && s->progress &&
        s->progress(s->ud, "loading takes", s->pick[s->k] + 1, s->n_stems))
        return gelos_diag_set(d, GELOS_ERR_CANCELLED, "", 0, 0, -1, "cancelled");
    t->index = s->k;
    t->first = sd->offset[s->k];
    t->n = len;
    t->name = sd->names[s->k];
    t->session = sd->sessions[s->k];
    t->rate = sd->rates[s->k];
    t->face = sd->face;
    t->head = sd->head;
    s->k++;
    *got = 1;
    return GELOS_OK;
}

gelos_status gelos_corpus_stream_rewind(gelos_corpus_stream *s)
{
    if (!s->indexed)
        return GELOS_ERR_INVALID;
    reader_stop(&s->rd);
    s->reading = 0;
    s->k = 0;
    return GELOS_OK;
}

/* One session's neutral (face, head translation) from its takes read
 * into a whole matrix: neutral_of_session over them. */
static gelos_status session_neutral(gelos_corpus_stream *s, size_t q, const size_t *sub,
                                    size_t n_sub, double *col, gelos_diag *d)
{
    gelos_corpus_data sd;
    builder b;
    take_reader rd;
    size_t k, fd = s->sd.face_dim;
    gelos_status st = GELOS_OK;
    memset(&sd, 0, sizeof sd);
    memset(&b, 0, sizeof b);
    memset(&rd, 0, sizeof rd);
    b.sd = &sd;
    rd.dir = s->dir;
    rd.stems = s->stems;
    rd.pick = sub;
    rd.n = n_sub;
    reader_start(&rd);
    for (k = 0; k < n_sub && !st; k++) {
        read_slot *sl = reader_get(&rd, k);
        if (!(st = reader_status(sl, d)))
            st = builder_add(&b, &sl->take, d);
        reader_done(&rd, sl);
    }
    reader_stop(&rd);
    if (!st)
        st = neutral_of_session(&b, sd.sessions[0], col, s->neu_face + q * fd, s->neu_head + q * 3);
    gelos_free(b.neutral_frame);
    gelos_free(b.last);
    gelos_corpus_data_free(&sd);
    return st;
}

/* takes/: a pass for the index (sessions, frames), then every session's
 * neutral, sessions in the order they first appear; the corpus's neutral
 * their mean. */
static gelos_status stream_neutrals(gelos_corpus_stream *s, gelos_diag *d)
{
    gelos_corpus_data *sd = &s->sd;
    gelos_corpus_take t;
    size_t i, q, k, n_sess = 0, n_sub, fd, max_sess = 0, *sub = NULL;
    double *col = NULL;
    int got = 1;
    gelos_status st = GELOS_OK;
    while (!st && got)
        st = gelos_corpus_stream_next(s, &t, &got, d);
    if (st || (st = gelos_corpus_stream_rewind(s)))
        return st;
    fd = sd->face_dim;
    s->take_sess = gelos_mallocarray(s->n_pick, sizeof *s->take_sess);
    s->neu_face = gelos_calloc(s->n_pick * fd, sizeof *s->neu_face);
    s->neu_head = gelos_calloc(s->n_pick * 3, sizeof *s->neu_head);
    sub = gelos_mallocarray(s->n_pick, sizeof *sub);
    if (!s->take_sess || !s->neu_face || !s->neu_head || !sub)
        goto nomem;
    for (i = 0; i < s->n_pick; i++) {
        for (q = 0; q < i && strcmp(sd->sessions[q], sd->sessions[i]) != 0; q++)
            ;
        s->take_sess[i] = q < i ? s->take_sess[q] : n_sess++;
    }
    for (q = 0; q < n_sess; q++) {
        size_t frames = 0;
        for (i = 0, n_sub = 0; i < s->n_pick; i++)
            if (s->take_sess[i] == q) {
                sub[n_sub++] = s->pick[i];
                frames += sd->offset[i + 1] - sd->offset[i];
            }
        if (frames > max_sess) {
            double *nc = gelos_reallocarray(col, frames, sizeof *nc);
            if (!nc)
                goto nomem;
            col = nc;
            max_sess = frames;
        }
        if (!col && !(col = gelos_mallocarray(1, sizeof *col)))
            goto nomem;
        if ((st = session_neutral(s, q, sub, n_sub, col, d)))
            goto done;
        for (k = 0; k < fd; k++)
            sd->neutral[k] += s->neu_face[q * fd + k];
    }
    for (k = 0; k < fd; k++)
        sd->neutral[k] /= (double)n_sess;
    goto done;
nomem:
    st = gelos_diag_set(d, GELOS_ERR_NOMEM, s->corpus_dir, 0, 0, -1, "out of memory");
done:
    gelos_free(sub);
    gelos_free(col);
    return st;
}

gelos_status gelos_corpus_stream_open(const char *corpus_dir, gelos_corpus_source source,
                                      const char *const *subset, size_t n_subset,
                                      gelos_progress_fn progress, void *ud,
                                      gelos_corpus_stream **out, gelos_diag *d)
{
    gelos_corpus_stream *s;
    gelos_status st;
    *out = NULL;
    if (!(s = gelos_calloc(1, sizeof *s)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, corpus_dir, 0, 0, -1, "out of memory");
    s->b.sd = &s->sd;
    s->b.one_take = 1;
    s->progress = progress;
    s->ud = ud;
    if (!(s->corpus_dir = gelos_strdup(corpus_dir)))
        st = GELOS_ERR_NOMEM;
    else
        st = stream_list(s, source, d);
    if (!st)
        st = stream_pick(s, subset, n_subset, d);
    s->b.fill_on_add = s->clean;
    s->sd.from_clean = s->clean;
    if (!st && !s->clean)
        st = stream_neutrals(s, d);
    if (st == GELOS_ERR_NOMEM)
        gelos_diag_set(d, st, corpus_dir, 0, 0, -1, "out of memory");
    if (st) {
        gelos_corpus_stream_close(s);
        return st;
    }
    *out = s;
    return GELOS_OK;
}

/* Rows [n, n + len) of the whole matrices: room (doubling) and a copy. */
static gelos_status load_append(gelos_corpus_data *all, size_t *cap, const gelos_corpus_take *t,
                                size_t fd)
{
    size_t need = all->n + t->n, nc = *cap ? *cap : 4096, tmp;
    if (need > *cap || !all->face) {
        double *nf, *nh;
        while (nc < need)
            nc *= 2;
        if (gelos_mul_overflow(nc, fd, &tmp) || gelos_mul_overflow(nc, 6, &tmp))
            return GELOS_ERR_OVERFLOW;
        if (!(nf = gelos_reallocarray(all->face, nc * fd, sizeof *nf)))
            return GELOS_ERR_NOMEM;
        all->face = nf;
        if (!(nh = gelos_reallocarray(all->head, nc * 6, sizeof *nh)))
            return GELOS_ERR_NOMEM;
        all->head = nh;
        *cap = nc;
    }
    memcpy(all->face + all->n * fd, t->face, t->n * fd * sizeof *t->face);
    memcpy(all->head + all->n * 6, t->head, t->n * 6 * sizeof *t->head);
    all->n = need;
    return GELOS_OK;
}

gelos_status gelos_corpus_load(const char *corpus_dir, gelos_corpus_source source,
                               const char *const *subset, size_t n_subset,
                               gelos_progress_fn progress, void *ud, gelos_corpus_data *sd,
                               gelos_diag *d)
{
    gelos_corpus_stream *s = NULL;
    gelos_corpus_data all;
    gelos_corpus_take t;
    size_t cap = 0;
    int got = 1;
    gelos_status st;
    memset(sd, 0, sizeof *sd);
    memset(&all, 0, sizeof all);
    st = gelos_corpus_stream_open(corpus_dir, source, subset, n_subset, progress, ud, &s, d);
    while (!st && got && !(st = gelos_corpus_stream_next(s, &t, &got, d)) && got)
        if ((st = load_append(&all, &cap, &t, s->sd.face_dim)))
            st = gelos_diag_set(d, GELOS_ERR_NOMEM, corpus_dir, 0, 0, -1, "out of memory");
    if (!st) {
        /* the index is the stream's, the matrices these */
        gelos_free(s->sd.face);
        gelos_free(s->sd.head);
        *sd = s->sd;
        sd->face = all.face;
        sd->head = all.head;
        memset(&s->sd, 0, sizeof s->sd);
    } else {
        gelos_free(all.face);
        gelos_free(all.head);
    }
    gelos_corpus_stream_close(s);
    return st;
}
