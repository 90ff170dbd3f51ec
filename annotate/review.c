/* Review pictures and their index: CORPUS/review/<utt>.png shows face
 * PC1 and PC2 over time on bands coloured by class (paper Fig. 9) and the
 * oriented head PC1 and PC2 with the oscillation boundaries (Fig. 10);
 * frames whose data was filled are dotted red and frames to review
 * magenta on every curve, described as figures (core/gelos_figure.h) for
 * the caller's sink to draw. CORPUS/review/index.html lists the takes, the
 * ones needing a look first. */
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "annotate_internal.h"
#include "gelos_figure.h"

static void range_of(const double *x, size_t stride, size_t n, double *lo, double *hi)
{
    size_t i;
    *lo = INFINITY;
    *hi = -INFINITY;
    for (i = 0; i < n; i++) {
        double v = x[i * stride];
        if (v < *lo)
            *lo = v;
        if (v > *hi)
            *hi = v;
    }
    if (!(*hi > *lo)) {
        *lo -= 1;
        *hi += 1;
    }
    {
        double pad = 0.05 * (*hi - *lo);
        *lo -= pad;
        *hi += pad;
    }
}

static void panel(gelos_figure *f, const ann_take *t, const double *pc, size_t stride, size_t comp,
                  int row, int head, const char *title, double *xs, double *ys)
{
    double lo, hi, dur = (double)t->n / t->rate;
    size_t i, nf = 0;
    gelos_rgb line = gelos_ink();
    gelos_fig_panel(f, 0, row, 1, 4);
    range_of(pc + comp, stride, t->n, &lo, &hi);
    gelos_fig_axes(f, 0, dur, lo, hi, row == 3 ? "time (s)" : NULL, head ? "head" : "face", title,
                   0);
    if (!head) {
        for (i = 0; i < t->face.n; i++)
            gelos_fig_band(f, (double)t->face.u[i].start / t->rate,
                           (double)t->face.u[i].end / t->rate,
                           gelos_class_colour_index(t->face.u[i].cls), 0.35);
    } else {
        for (i = 0; i < t->head.n; i++)
            if (t->head.u[i].cls == GELOS_HEAD_OSC)
                gelos_fig_band(f, (double)t->head.u[i].start / t->rate,
                               (double)t->head.u[i].end / t->rate,
                               (t->head.u[i].pos % 2) ? gelos_rgb_make(255, 220, 180)
                                                      : gelos_rgb_make(255, 240, 200),
                               0.8);
    }
    gelos_fig_grid(f);
    for (i = 0; i < t->n; i++) {
        xs[i] = (double)i / t->rate;
        ys[i] = pc[i * stride + comp];
    }
    gelos_fig_line(f, xs, ys, t->n, line, 1);
    if (head)
        for (i = 0; i < t->head.n; i++)
            if (t->head.u[i].cls == GELOS_HEAD_OSC) {
                gelos_fig_vline(f, (double)t->head.u[i].start / t->rate,
                                gelos_mark_colour(GELOS_MARK_BOUNDARY), 1);
                if (i + 1 == t->head.n || t->head.u[i + 1].cls != GELOS_HEAD_OSC)
                    gelos_fig_vline(f, (double)t->head.u[i].end / t->rate,
                                    gelos_mark_colour(GELOS_MARK_BOUNDARY), 1);
            }
    if (t->flags) {
        int pass;
        for (pass = 0; pass < 2; pass++) {
            nf = 0;
            for (i = 0; i < t->n; i++)
                if (t->flags[i] & (pass ? ANN_FLAG_REVIEW : ANN_FLAG_FILLED)) {
                    xs[nf] = (double)i / t->rate;
                    ys[nf] = pc[i * stride + comp];
                    nf++;
                }
            if (nf)
                gelos_fig_scatter(f, xs, ys, nf, NULL,
                                  gelos_mark_colour(pass ? GELOS_MARK_REVIEW : GELOS_MARK_FILLED),
                                  pass ? 2.5 : 1.8);
        }
    }
    if (row == 0) {
        const char *names[] = {"filled", "review"};
        gelos_rgb cols[2];
        cols[0] = gelos_mark_colour(GELOS_MARK_FILLED);
        cols[1] = gelos_mark_colour(GELOS_MARK_REVIEW);
        gelos_fig_class_legend(f, names, cols, 2, GELOS_LEGEND_TOP_RIGHT);
    }
}

gelos_status ann_review_take(const ann_corpus *c, const ann_take *t, gelos_diag *d)
{
    char *dir = gelos_asprintf("%s/review", c->dir);
    char *path = gelos_asprintf("%s/review/%s.png", c->dir, t->name);
    double *xs = gelos_mallocarray(t->n + 1, sizeof *xs);
    double *ys = gelos_mallocarray(t->n + 1, sizeof *ys);
    gelos_figure fig;
    char title[256];
    gelos_status st;

    gelos_figure_init(&fig, 1400, 1000);
    if (!dir || !path || !xs || !ys) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        goto done;
    }
    if ((st = gelos_mkdirs(dir, d)) != GELOS_OK)
        goto done;
    gelos_snprintf_c(title, sizeof title, "%s  %s  (%zu frames, %.0f fps)%s%s", t->name, t->seq,
                     t->n, t->rate, t->corrected ? "  corrected" : "",
                     t->stale ? " (data changed)" : "");
    gelos_fig_suptitle(&fig, title);
    panel(&fig, t, c->face_pc + t->off * c->k, c->k, 0, 0, 0, "face PC1 and classes", xs, ys);
    panel(&fig, t, c->face_pc + t->off * c->k, c->k, 1, 1, 0, "face PC2", xs, ys);
    panel(&fig, t, c->head_pc + t->off * c->k, c->k, 0, 2, 1,
          "head PC1 (oriented with pitch) and oscillation boundaries", xs, ys);
    panel(&fig, t, c->head_pc + t->off * c->k, c->k, 1, 3, 1, "head PC2", xs, ys);
    st = fig.status ? gelos_diag_set(d, fig.status, NULL, 0, 0, -1, "out of memory")
                    : c->o->figure_sink(c->o->figure_ud, path, &fig, d);
done:
    gelos_figure_free(&fig);
    gelos_free(dir);
    gelos_free(path);
    gelos_free(xs);
    gelos_free(ys);
    return st;
}

/* The pictures of a corpus are independent and most of their time is the
 * sink's drawing and PNG encoding, so workers take them in turn; each
 * picture's bytes depend only on its take. */
typedef struct review_pool {
    const ann_corpus *c;
    const size_t *idx; /* takes to draw */
    size_t n, next, done;
    gelos_status *st; /* [n] */
    gelos_diag *d;    /* [n] */
    gelos_progress_fn progress;
    void *ud;
    int cancel;
    pthread_mutex_t mu;
} review_pool;

static void *review_worker(void *arg)
{
    review_pool *p = arg;
    for (;;) {
        size_t k;
        pthread_mutex_lock(&p->mu);
        if (p->cancel || p->next >= p->n) {
            pthread_mutex_unlock(&p->mu);
            return NULL;
        }
        k = p->next++;
        pthread_mutex_unlock(&p->mu);
        p->st[k] = ann_review_take(p->c, &p->c->takes[p->idx[k]], &p->d[k]);
        pthread_mutex_lock(&p->mu);
        p->done++;
        if (p->st[k] != GELOS_OK ||
            (p->progress && !p->cancel && p->progress(p->ud, "review pictures", p->done, p->n)))
            p->cancel = 1;
        pthread_mutex_unlock(&p->mu);
    }
}

gelos_status ann_review_takes(const ann_corpus *c, const size_t *idx, size_t n, unsigned threads,
                              gelos_progress_fn progress, void *ud, gelos_diag *d)
{
    review_pool p;
    pthread_t th[ANN_MAX_THREADS];
    unsigned i, started = 0;
    size_t k;
    gelos_status st = GELOS_OK;

    if (n == 0)
        return GELOS_OK;
    if (threads == 0) {
        long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
        threads = ncpu > 0 ? (unsigned)ncpu : 1;
    }
    if (threads > ANN_MAX_THREADS)
        threads = ANN_MAX_THREADS;
    if (threads > n)
        threads = (unsigned)n;
    memset(&p, 0, sizeof p);
    p.c = c;
    p.idx = idx;
    p.n = n;
    p.progress = progress;
    p.ud = ud;
    p.st = gelos_mallocarray(n, sizeof *p.st);
    p.d = gelos_mallocarray(n, sizeof *p.d);
    if (!p.st || !p.d || pthread_mutex_init(&p.mu, NULL) != 0) {
        gelos_free(p.st);
        gelos_free(p.d);
        return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    }
    for (k = 0; k < n; k++) {
        p.st[k] = GELOS_OK;
        gelos_diag_init(&p.d[k]);
    }
    for (i = 1; i < threads; i++)
        if (pthread_create(&th[started], NULL, review_worker, &p) == 0)
            started++;
    review_worker(&p);
    for (i = 0; i < started; i++)
        pthread_join(th[i], NULL);
    pthread_mutex_destroy(&p.mu);
    /* the failure of the first take in order, whichever worker met it */
    for (k = 0; k < n && st == GELOS_OK; k++)
        if (p.st[k] != GELOS_OK) {
            st = p.st[k];
            if (d) {
                *d = p.d[k];
                gelos_diag_prefix(d, "take %s: ", c->takes[idx[k]].name);
            }
        }
    if (st == GELOS_OK && p.cancel)
        st = gelos_diag_set(d, GELOS_ERR_CANCELLED, NULL, 0, 0, -1, "cancelled");
    gelos_free(p.st);
    gelos_free(p.d);
    return st;
}

static const ann_corpus *g_sort; /* qsort has no user data */

static int cmp_need(const void *a, const void *b)
{
    const ann_take *x = &g_sort->takes[*(const size_t *)a], *y = &g_sort->takes[*(const size_t *)b];
    if (x->review_score != y->review_score)
        return x->review_score > y->review_score ? -1 : 1;
    return strcmp(x->name, y->name);
}

static void html_text(FILE *f, const char *s)
{
    for (; *s; s++) {
        if (*s == '<')
            fputs("&lt;", f);
        else if (*s == '>')
            fputs("&gt;", f);
        else if (*s == '&')
            fputs("&amp;", f);
        else
            fputc(*s, f);
    }
}

gelos_status ann_review_index(const ann_corpus *c, gelos_diag *d)
{
    char *dir = gelos_asprintf("%s/review", c->dir);
    char *path = gelos_asprintf("%s/review/index.html", c->dir);
    size_t *order = gelos_mallocarray(c->n_takes + 1, sizeof *order), i, k;
    gelos_afile *af = NULL;
    gelos_status st;
    FILE *f;

    if (!dir || !path || !order) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        goto done;
    }
    if ((st = gelos_mkdirs(dir, d)) != GELOS_OK)
        goto done;
    for (i = 0; i < c->n_takes; i++)
        order[i] = i;
    g_sort = c;
    gelos_sort(order, c->n_takes, sizeof *order, cmp_need);
    if ((st = gelos_afile_open(&af, path, d)) != GELOS_OK)
        goto done;
    f = gelos_afile_stream(af);
    fputs("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>gelos review</title>\n"
          "<style>body{font-family:sans-serif}table{border-collapse:collapse}"
          "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}"
          "td.l{text-align:left}img{width:560px}video{width:400px;display:block}"
          "td.m{vertical-align:top}</style></head><body>\n"
          "<h1>Takes to review</h1>\n<p>Most in need of a look first: the score adds the "
          "share of frames with filled data, twice the share of frames flagged for review, "
          "half a point per laugh without a head oscillation, a quarter for a rare sequence "
          "and one for a correction whose data changed; takes corrected on their current "
          "data come last. Open <code>annotations/&lt;take&gt;.TextGrid</code> in Praat or "
          "<code>.eaf</code> in ELAN, correct the <i>face</i> and <i>head</i> tiers, then run "
          "<code>gelos import CORPUS FILE</code>.</p>\n<table>\n<tr><th>#</th><th>take</th>"
          "<th>sequence</th><th>frames</th><th>laughs</th><th>oscillations</th>"
          "<th>filled %</th><th>review %</th><th>correction</th><th>score</th><th>picture</th>",
          f);
    if (c->o->video_ext)
        fputs("<th>video</th>", f);
    fputs("</tr>\n", f);
    for (i = 0; i < c->n_takes; i++) {
        const ann_take *t = &c->takes[order[i]];
        size_t laughs = 0, osc = 0;
        for (k = 0; k < t->face.n; k++)
            laughs += t->face.u[k].cls == 1;
        for (k = 0; k < t->head.n; k++)
            osc += t->head.u[k].cls == GELOS_HEAD_OSC;
        gelos_fprintf_c(f, "<tr><td>%zu</td><td class=\"l\">", i + 1);
        html_text(f, t->name);
        fputs("</td><td class=\"l\">", f);
        html_text(f, t->seq);
        gelos_fprintf_c(f,
                        "</td><td>%zu</td><td>%zu</td><td>%zu</td><td>%.1f</td><td>%.1f</td>"
                        "<td class=\"l\">%s</td><td>%.2f</td><td class=\"l m\"><a href=\"",
                        t->n, laughs, osc, 100.0 * (double)t->n_filled / (double)(t->n ? t->n : 1),
                        100.0 * (double)t->n_review / (double)(t->n ? t->n : 1),
                        t->stale       ? "data changed"
                        : t->corrected ? "yes"
                                       : "",
                        t->review_score);
        html_text(f, t->name);
        fputs(".png\"><img loading=\"lazy\" alt=\"review picture of ", f);
        html_text(f, t->name);
        fputs("\" src=\"", f);
        html_text(f, t->name);
        fputs(".png\"></a></td>", f);
        if (c->o->video_ext && strcmp(c->o->video_ext, "avi") == 0) {
            /* browsers do not play Motion-JPEG AVI: a link for a player */
            fputs("<td class=\"l m\"><a href=\"", f);
            html_text(f, t->name);
            fputs(".avi\">", f);
            html_text(f, t->name);
            fputs(".avi</a> (Motion-JPEG)</td>", f);
        } else if (c->o->video_ext) {
            fputs("<td class=\"l m\"><video controls preload=\"auto\" src=\"", f);
            html_text(f, t->name);
            gelos_fprintf_c(f, ".%s\" type=\"video/%s\"></video><a href=\"", c->o->video_ext,
                            c->o->video_ext);
            html_text(f, t->name);
            gelos_fprintf_c(f, ".%s\">", c->o->video_ext);
            html_text(f, t->name);
            gelos_fprintf_c(f, ".%s</a></td>", c->o->video_ext);
        }
        fputs("</tr>\n", f);
    }
    fputs("</table>\n</body></html>\n", f);
    st = gelos_afile_commit(af, d);
    af = NULL;
done:
    if (af)
        gelos_afile_abort(af);
    gelos_free(dir);
    gelos_free(path);
    gelos_free(order);
    return st;
}
