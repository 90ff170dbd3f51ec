/* The blink stage of a corpus: detect the blinks of every take, fit the
 * model, write CORPUS/models/blinks.json and blinks.txt, and score the
 * detection against a synthetic corpus's truth. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "gelos_c3d.h"
#include "gelos_hmm.h"
#include "gelos_provenance.h"
#include "gelos_text.h"

typedef struct blink_take {
    char *name;
    double *open;
    size_t n;
    gelos_blink *b;
    size_t nb;
} blink_take;

/* The take of `name` among the n takes (sorted by name, as listed), or n. */
static size_t find_take(const blink_take *t, size_t n, gelos_span name)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        int c = strncmp(t[mid].name, name.p, name.n);
        if (c == 0 && t[mid].name[name.n] != 0)
            c = 1;
        if (c == 0)
            return mid;
        if (c < 0)
            lo = mid + 1;
        else
            hi = mid;
    }
    return n;
}

/* truth_dir/blinks.csv, read once: the onsets and lengths of each take's
 * true blinks into want[i][nw[i]] (rows of other takes skipped). */
static gelos_status truth_blinks(const char *path, const blink_take *t, size_t n,
                                 gelos_blink **want, size_t *nw, gelos_diag *d)
{
    gelos_src *s;
    const char *line;
    size_t len, lineno = 0, *cap;
    gelos_status st;
    int r;
    if (!(cap = gelos_calloc(n, sizeof *cap)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
    if ((st = gelos_src_open_path(&s, path, d))) {
        gelos_free(cap);
        return st;
    }
    while ((r = gelos_src_getline(s, &line, &len)) == 1) {
        gelos_cursor c;
        gelos_span utt, on, fr;
        size_t onset, frames, i;
        lineno++;
        if (lineno == 1)
            continue; /* the header */
        gelos_cursor_init(&c, line, len);
        gelos_cursor_until(&c, &utt, ',');
        if ((i = find_take(t, n, utt)) == n)
            continue;
        if (gelos_cursor_char(&c, ','))
            goto bad;
        gelos_cursor_until(&c, &on, ',');
        if (gelos_cursor_char(&c, ','))
            goto bad;
        gelos_cursor_until(&c, &fr, ',');
        if (gelos_span_to_size(on, &onset, (size_t)1 << 40) ||
            gelos_span_to_size(fr, &frames, (size_t)1 << 40))
            goto bad;
        if (nw[i] == cap[i]) {
            gelos_blink *nb = gelos_grow(want[i], &cap[i], cap[i] + 1, sizeof *nb, 16);
            if (!nb) {
                st = gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
                goto done;
            }
            want[i] = nb;
        }
        want[i][nw[i]].start = onset;
        want[i][nw[i]].len = frames;
        nw[i]++;
    }
    if (r < 0)
        st = gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "read error");
    goto done;
bad:
    st = gelos_diag_set(d, GELOS_ERR_FORMAT, path, lineno, 0, -1,
                        "expected utterance,onset_frame,frames,... with whole numbers");
done:
    gelos_src_close(s);
    gelos_free(cap);
    return st;
}

/* Matches of true blinks by found ones (onset within 5 frames). */
static void score(const gelos_blink *want, size_t nw, const gelos_blink *found, size_t nf,
                  gelos_blink_corpus_summary *s, double *onset_sum, double *len_sum)
{
    size_t i, j, used_from = 0;
    for (i = 0; i < nw; i++) {
        for (j = used_from; j < nf; j++) {
            long diff = (long)found[j].start - (long)want[i].start;
            if (diff < -5)
                continue;
            if (diff <= 5) {
                s->n_found_true++;
                *onset_sum += (double)diff;
                *len_sum += (double)found[j].len - (double)want[i].len;
                used_from = j + 1;
            }
            break;
        }
    }
}

static void write_report(FILE *f, const char *corpus_dir, const gelos_blink_model *m,
                         const gelos_blink_corpus_summary *s)
{
    size_t k;
    gelos_fprintf_c(f, "gelos blinks report: %s\n\n", corpus_dir);
    gelos_fprintf_c(f, "data: %zu takes, %zu frames (%.1f min), from takes/\n", s->n_takes,
                    s->n_frames, (double)s->n_frames / m->rate / 60.0);
    gelos_fprintf_c(
        f,
        "blinks found: %zu; mean delay between blinks %.2f s (%zu delays, KDE bandwidth "
        "%.3f s); mean duration %.3f s (KDE bandwidth %.3f s)\n",
        s->n_blinks, s->mean_delay_s, m->n_delay, m->delay_bw, s->mean_duration_s, m->dur_bw);
    gelos_fprintf_c(f,
                    "generic blink (paper Fig. 13): %zu frames, factor on the eyelid opening:\n ",
                    m->shape_len);
    for (k = 0; k < m->shape_len; k++)
        gelos_fprintf_c(f, " %.2f", m->shape[k]);
    fputc('\n', f);
    if (s->scored)
        gelos_fprintf_c(f,
                        "against the truth: %zu true blinks, precision %.3f, recall %.3f; onsets "
                        "%+.2f frames and lengths %+.2f frames off on average\n",
                        s->n_true, s->precision, s->recall, s->mean_onset_error,
                        s->mean_length_error);
    gelos_fprintf_c(f, "model: models/blinks.json\n");
}

static gelos_status report_fn(FILE *f, const void *ud, gelos_diag *d)
{
    const void *const *a = ud;
    write_report(f, a[0], a[1], a[2]);
    return ferror(f) ? gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "write error") : GELOS_OK;
}

static gelos_status out_of_memory(gelos_diag *d)
{
    return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
}

/* Take `name` of dir read into *t: its eyelid opening and the blinks
 * found in it; *rate is the corpus's frame rate (set by the first take,
 * which the others must share). t->name is not set. */
static gelos_status load_take(const char *dir, const char *name, const gelos_blink_detect_opts *o,
                              double *rate, blink_take *t, gelos_diag *d)
{
    char *path = gelos_asprintf("%s/%s.c3d", dir, name);
    gelos_take take;
    gelos_status st;
    if (!path)
        return out_of_memory(d);
    if ((st = gelos_c3d_load_take(path, &take, d)))
        goto done;
    if (*rate == 0)
        *rate = take.rate;
    if (take.rate != *rate) {
        st = gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, path, 0, 0, -1,
                            "%g frames per second where the other takes have %g", take.rate, *rate);
        gelos_take_free(&take);
        goto done;
    }
    t->n = take.n_frames;
    if (!(t->open = gelos_mallocarray(take.n_frames + 1, sizeof *t->open))) {
        gelos_take_free(&take);
        st = out_of_memory(d);
        goto done;
    }
    st = gelos_blink_opening(&take, t->open, d);
    gelos_take_free(&take);
    if (st) {
        gelos_diag_prefix(d, "%s: ", path);
        goto done;
    }
    if (gelos_blink_detect(t->open, t->n, *rate, o, &t->b, &t->nb))
        st = out_of_memory(d);
done:
    gelos_free(path);
    return st;
}

/* The blinks found in the n takes t scored against truth_dir/blinks.csv:
 * the counts, precision, recall and mean errors of s, s->scored set. */
static gelos_status score_truth(const char *truth_dir, const blink_take *t, size_t n,
                                gelos_blink_corpus_summary *s, gelos_diag *d)
{
    char *truth = gelos_asprintf("%s/blinks.csv", truth_dir);
    gelos_blink **want = NULL;
    size_t *nw = NULL, i, n_found = 0;
    double onset_sum = 0, len_sum = 0;
    gelos_status st;
    if (!truth)
        return out_of_memory(d);
    want = gelos_calloc(n, sizeof *want);
    nw = gelos_calloc(n, sizeof *nw);
    if (!want || !nw)
        st = out_of_memory(d);
    else
        st = truth_blinks(truth, t, n, want, nw, d);
    for (i = 0; !st && i < n; i++) {
        s->n_true += nw[i];
        n_found += t[i].nb;
        score(want[i], nw[i], t[i].b, t[i].nb, s, &onset_sum, &len_sum);
    }
    for (i = 0; want && i < n; i++)
        gelos_free(want[i]);
    gelos_free(want);
    gelos_free(nw);
    gelos_free(truth);
    if (st)
        return st;
    s->scored = 1;
    s->precision = n_found ? (double)s->n_found_true / (double)n_found : 0;
    s->recall = s->n_true ? (double)s->n_found_true / (double)s->n_true : 0;
    s->mean_onset_error = s->n_found_true ? onset_sum / (double)s->n_found_true : 0;
    s->mean_length_error = s->n_found_true ? len_sum / (double)s->n_found_true : 0;
    return GELOS_OK;
}

/* models/blinks.json and blinks.txt, then the stage's record of the n
 * takes it read (names) committed. */
static gelos_status write_outputs(const char *corpus_dir, const gelos_blink_detect_opts *o,
                                  char **names, size_t n, const gelos_blink_model *m,
                                  const gelos_blink_corpus_summary *s, gelos_diag *d)
{
    char *path = gelos_asprintf("%s/models", corpus_dir), *text = NULL;
    gelos_prov *prov = NULL;
    gelos_status st;
    if (!path)
        return out_of_memory(d);
    if ((st = gelos_mkdirs(path, d)))
        goto done;
    text = o ? gelos_asprintf("window_s=%.17g close=%.17g edge=%.17g min_s=%.17g "
                              "max_s=%.17g",
                              o->window_s, o->close, o->edge, o->min_s, o->max_s)
             : gelos_strdup("defaults");
    if (!text)
        goto nomem;
    if ((st = gelos_prov_begin_takes(corpus_dir, "blinks", text, "takes", names, n, &prov, d)))
        goto done;
    gelos_free(path);
    if (!(path = gelos_asprintf("%s/models/blinks.json", corpus_dir)))
        goto nomem;
    if ((st = gelos_blink_model_write_path(path, m, d)))
        goto done;
    gelos_free(path);
    if (!(path = gelos_asprintf("%s/models/blinks.txt", corpus_dir)))
        goto nomem;
    {
        const void *args[3] = {corpus_dir, m, s};
        st = gelos_write_atomic(path, report_fn, args, d);
    }
    if (!st)
        st = gelos_prov_commit(prov, d);
    prov = NULL;
    goto done;
nomem:
    st = out_of_memory(d);
done:
    gelos_prov_free(prov);
    gelos_free(text);
    gelos_free(path);
    return st;
}

/* The stages: each take's blinks found (load_take), the model fitted,
 * the detection scored against the truth when there is one, the outputs
 * written. */
gelos_status gelos_blink_corpus(const char *corpus_dir, const gelos_blink_detect_opts *o,
                                const char *truth_dir, gelos_blink_corpus_summary *s, gelos_diag *d)
{
    char *dir = gelos_asprintf("%s/takes", corpus_dir);
    char **names = NULL;
    size_t n = 0, i;
    blink_take *t = NULL;
    const double **opens = NULL;
    const gelos_blink **bls = NULL;
    size_t *lens = NULL, *nbs = NULL;
    gelos_blink_model m;
    double rate = 0;
    gelos_status st;
    memset(s, 0, sizeof *s);
    memset(&m, 0, sizeof m);
    if (!dir)
        return out_of_memory(d);
    if ((st = gelos_list_names(dir, ".c3d", &names, &n)))
        goto nomem;
    if (n == 0) {
        st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, dir, 0, 0, -1,
                            "no .c3d take found (run 'gelos ingest' first)");
        goto done;
    }
    if ((st = gelos_prov_check(corpus_dir, "blinks", d)))
        goto done;
    t = gelos_calloc(n, sizeof *t);
    opens = gelos_calloc(n, sizeof *opens);
    bls = gelos_calloc(n, sizeof *bls);
    lens = gelos_calloc(n, sizeof *lens);
    nbs = gelos_calloc(n, sizeof *nbs);
    if (!t || !opens || !bls || !lens || !nbs)
        goto nomem;
    for (i = 0; i < n; i++) {
        t[i].name = names[i];
        if ((st = load_take(dir, names[i], o, &rate, &t[i], d)))
            goto done;
        opens[i] = t[i].open;
        bls[i] = t[i].b;
        lens[i] = t[i].n;
        nbs[i] = t[i].nb;
        s->n_frames += t[i].n;
        s->n_blinks += t[i].nb;
    }
    s->n_takes = n;
    if ((st = gelos_blink_model_fit(opens, lens, bls, nbs, n, rate, &m, d)))
        goto done;
    for (i = 0; i < m.n_delay; i++)
        s->mean_delay_s += m.delay[i] / (double)m.n_delay;
    for (i = 0; i < m.n_dur; i++)
        s->mean_duration_s += m.dur[i] / (double)m.n_dur;
    s->shape_len = m.shape_len;
    if (truth_dir && (st = score_truth(truth_dir, t, n, s, d)))
        goto done;
    st = write_outputs(corpus_dir, o, names, n, &m, s, d);
    goto done;
nomem:
    st = out_of_memory(d);
done:
    for (i = 0; t && i < n; i++) {
        gelos_free(t[i].open);
        gelos_free(t[i].b);
    }
    gelos_free(t);
    gelos_free(opens);
    gelos_free(bls);
    gelos_free(lens);
    gelos_free(nbs);
    gelos_list_free(names, n);
    gelos_blink_model_free(&m);
    gelos_free(dir);
    return st;
}
