/* gelos — the take replayer: a gelos_serve_source that plays a corpus's
 * takes as laughs, so the server runs (and is tested) without trained
 * models. */
#include "gelos_serve.h"

#include <dirent.h>
#include <math.h>
#include <string.h>

#include "gelos_c3d.h"

/* Per frame: head position (3), Euler angles (3), markers (3 n), as float:
 * a take's values are stored as C3D floats anyway. */
typedef struct clip {
    char *name;
    size_t n_frames;
    float *v;
} clip;

typedef struct replayer {
    size_t n_clips, n_markers, stride;
    clip *clips;
    /* playback */
    size_t cur; /* clip of the laugh, or of the neutral frame */
    int laughing;
    size_t len, done; /* frames of the laugh, frames given */
    double step;      /* clip frames per output frame */
} replayer;

static uint64_t splitmix64(uint64_t x)
{
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

static void rp_free(replayer *r)
{
    size_t i;
    if (!r)
        return;
    for (i = 0; i < r->n_clips; i++) {
        gelos_free(r->clips[i].name);
        gelos_free(r->clips[i].v);
    }
    gelos_free(r->clips);
    gelos_free(r);
}

static void rp_close(void *ud)
{
    rp_free(ud);
}

static double wrap180(double a)
{
    while (a > 180.0)
        a -= 360.0;
    while (a <= -180.0)
        a += 360.0;
    return a;
}

/* Frame at clip position x (0 <= x <= n_frames - 1), interpolated. */
static void clip_frame(const replayer *r, const clip *c, double x, gelos_serve_frame *f)
{
    size_t i0 = (size_t)x, i1, j;
    double w = x - (double)i0;
    const float *a, *b;
    if (i0 >= c->n_frames - 1) {
        i0 = c->n_frames - 1;
        w = 0;
    }
    i1 = w > 0 ? i0 + 1 : i0;
    a = c->v + i0 * r->stride;
    b = c->v + i1 * r->stride;
    for (j = 0; j < 3; j++) {
        f->head_pos[j] = a[j] + w * ((double)b[j] - a[j]);
        f->head_euler[j] =
            w > 0 ? wrap180(a[3 + j] + w * wrap180((double)b[3 + j] - a[3 + j])) : (double)a[3 + j];
    }
    for (j = 0; j < r->n_markers; j++) {
        size_t k;
        for (k = 0; k < 3; k++) {
            double p = a[6 + 3 * j + k], q = b[6 + 3 * j + k];
            f->markers[j][k] = w > 0 ? p + w * (q - p) : p;
        }
    }
    for (; j < GELOS_SERVE_MAX_MARKERS; j++)
        f->markers[j][0] = f->markers[j][1] = f->markers[j][2] = 0;
    memset(f->pcs, 0, sizeof f->pcs);
}

static gelos_status rp_start(void *ud, const gelos_serve_laugh *p, size_t *n_frames, gelos_diag *d)
{
    replayer *r = ud;
    size_t pick = (size_t)(splitmix64(p->seed) % r->n_clips), n = r->clips[pick].n_frames, len;
    double speed = p->speed > 0 ? p->speed : 1.0;
    if (p->duration > 0) {
        double f = nearbyint(p->duration * GELOS_SERVE_RATE);
        len = f < 1 ? 1 : (size_t)f;
    } else {
        len = (size_t)floor((double)(n - 1) / speed + 1e-9) + 1;
    }
    if (len > 100u * 60 * GELOS_SERVE_RATE)
        return gelos_diag_set(d, GELOS_ERR_RANGE, NULL, 0, 0, -1,
                              "a laugh of %zu frames is longer than 100 minutes", len);
    r->cur = pick;
    r->len = len;
    r->step = len > 1 ? (double)(n - 1) / (double)(len - 1) : 0;
    r->done = 0;
    r->laughing = 1;
    *n_frames = len;
    return GELOS_OK;
}

static gelos_status rp_pull(void *ud, gelos_serve_frame *out, size_t max, size_t *n, gelos_diag *d)
{
    replayer *r = ud;
    const clip *c = &r->clips[r->cur];
    size_t i;
    for (i = 0; i < max; i++) {
        gelos_serve_frame *f = &out[i];
        if (r->laughing && r->done < r->len) {
            double x = (double)r->done * r->step;
            if (r->done == r->len - 1)
                x = (double)(c->n_frames - 1);
            clip_frame(r, c, x, f);
            f->laughing = 1;
            f->laugh_frame = (uint32_t)r->done;
            r->done++;
        } else {
            r->laughing = 0;
            clip_frame(r, c, 0, f);
            f->laughing = 0;
            f->laugh_frame = 0;
        }
    }
    *n = max;
    return GELOS_OK;
}

static void rp_stop(void *ud)
{
    replayer *r = ud;
    r->laughing = 0;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Names of the .c3d files of `dir`, sorted; *names owned by the caller. */
static gelos_status list_takes(const char *dir, char ***names, size_t *n, gelos_diag *d)
{
    DIR *dp = opendir(dir);
    struct dirent *e;
    char **v = NULL;
    size_t cap = 0, k = 0, i;
    if (!dp)
        return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, dir, 0, 0, -1,
                              "cannot open the takes folder (is this a corpus from gelos ingest?)");
    while ((e = readdir(dp)) != NULL) {
        size_t l = strlen(e->d_name);
        if (l < 5 || strcmp(e->d_name + l - 4, ".c3d") != 0 || e->d_name[0] == '.')
            continue;
        if (k == cap) {
            char **nv = gelos_grow(v, &cap, cap + 1, sizeof *v, 64);
            if (!nv)
                goto nomem;
            v = nv;
        }
        if (!(v[k] = gelos_strdup(e->d_name)))
            goto nomem;
        k++;
    }
    closedir(dp);
    gelos_sort(v, k, sizeof *v, cmp_str);
    *names = v;
    *n = k;
    return GELOS_OK;
nomem:
    closedir(dp);
    for (i = 0; i < k; i++)
        gelos_free(v[i]);
    gelos_free(v);
    return gelos_diag_set(d, GELOS_ERR_NOMEM, dir, 0, 0, -1, "out of memory");
}

static gelos_status load_clip(replayer *r, const char *path, const char *name, clip *c,
                              gelos_diag *d)
{
    gelos_take t;
    gelos_status st;
    size_t f, j, n;
    memset(&t, 0, sizeof t);
    if ((st = gelos_c3d_load_take(path, &t, d)))
        return st;
    if (t.coords != GELOS_COORDS_HEAD || !t.has_head) {
        st = gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, path, 0, 0, -1,
                            "expected a take in the head frame with its head pose, as gelos "
                            "ingest writes");
        goto done;
    }
    if (fabs(t.rate - GELOS_SERVE_RATE) > 1e-6) {
        st = gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, path, 0, 0, -1,
                            "expected %d frames/s, found %g", GELOS_SERVE_RATE, t.rate);
        goto done;
    }
    if (t.n_frames < 1 || t.n_markers < 1 || t.n_markers > GELOS_SERVE_MAX_MARKERS) {
        st = gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, path, 0, 0, -1,
                            "expected 1 to %d markers and at least one frame, found %zu markers "
                            "and %zu frames",
                            GELOS_SERVE_MAX_MARKERS, t.n_markers, t.n_frames);
        goto done;
    }
    if (r->n_markers == 0) {
        r->n_markers = t.n_markers;
        r->stride = 6 + 3 * t.n_markers;
    } else if (t.n_markers != r->n_markers) {
        st = gelos_diag_set(d, GELOS_ERR_FORMAT, path, 0, 0, -1,
                            "%zu markers, where the first take has %zu", t.n_markers, r->n_markers);
        goto done;
    }
    if (gelos_mul_overflow(t.n_frames, r->stride, &n) ||
        !(c->v = gelos_mallocarray(n, sizeof *c->v)) || !(c->name = gelos_strdup(name))) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
        goto done;
    }
    for (f = 0; f < t.n_frames; f++) {
        float *v = c->v + f * r->stride;
        for (j = 0; j < 3; j++) {
            v[j] = t.head_mask[f] ? (float)t.head_pos[3 * f + j] : NAN;
            v[3 + j] = t.head_mask[f] ? (float)t.head_euler[3 * f + j] : NAN;
        }
        for (j = 0; j < 3 * t.n_markers; j++)
            v[6 + j] = (float)t.xyz[f * 3 * t.n_markers + j];
    }
    c->n_frames = t.n_frames;
done:
    gelos_take_free(&t);
    return st;
}

gelos_status gelos_serve_take_source_open(gelos_serve_source *src, const char *corpus,
                                          gelos_diag *d)
{
    replayer *r = NULL;
    char **names = NULL, *dir = NULL;
    size_t n = 0, i;
    gelos_status st;
    memset(src, 0, sizeof *src);
    if (!(dir = gelos_asprintf("%s/takes", corpus)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, corpus, 0, 0, -1, "out of memory");
    if ((st = list_takes(dir, &names, &n, d)))
        goto done;
    if (n == 0) {
        st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, dir, 0, 0, -1, "no .c3d takes in the folder");
        goto done;
    }
    if (!(r = gelos_calloc(1, sizeof *r)) || !(r->clips = gelos_calloc(n, sizeof *r->clips))) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, corpus, 0, 0, -1, "out of memory");
        goto done;
    }
    for (i = 0; i < n; i++) {
        char *path = gelos_asprintf("%s/%s", dir, names[i]);
        size_t l = strlen(names[i]);
        names[i][l - 4] = '\0';
        if (!path) {
            st = gelos_diag_set(d, GELOS_ERR_NOMEM, corpus, 0, 0, -1, "out of memory");
            goto done;
        }
        r->n_clips = i + 1;
        st = load_clip(r, path, names[i], &r->clips[i], d);
        gelos_free(path);
        if (st)
            goto done;
    }
    src->ud = r;
    src->n_markers = r->n_markers;
    src->n_pcs = 0;
    src->start = rp_start;
    src->pull = rp_pull;
    src->stop = rp_stop;
    src->close = rp_close;
    r = NULL;
done:
    rp_free(r);
    for (i = 0; i < n; i++)
        gelos_free(names[i]);
    gelos_free(names);
    gelos_free(dir);
    return st;
}

size_t gelos_serve_take_source_count(const gelos_serve_source *src)
{
    const replayer *r = src && src->start == rp_start ? src->ud : NULL;
    return r ? r->n_clips : 0;
}

const char *gelos_serve_take_source_name(const gelos_serve_source *src, size_t i)
{
    const replayer *r = src && src->start == rp_start ? src->ud : NULL;
    return r && i < r->n_clips ? r->clips[i].name : NULL;
}
