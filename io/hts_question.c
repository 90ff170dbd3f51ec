/* HTS question files, model lists and window files.
 *
 * Question files (HTK Book 10.5, HHEd "QS"; hts_engine API HTS_model.c,
 * HTS_Question_load): a question is
 *
 *   QS name { pattern, pattern, ... }
 *
 * where name and patterns may be written in double quotes. hts_engine's
 * tokenizer takes a quoted token whole and otherwise stops at blanks, ','
 * and '}', so gelos quotes every name and pattern and keeps '"', ',', '}'
 * and blanks out of them. HTK patterns use '*' (any run) and '?' (one
 * character) and must match the whole label.
 *
 * List files (HTS demo data/lists/mono.list, full.list, full_all.list):
 * one model name per line.
 *
 * Window files (HTS demo data/win/): "n c_1 ... c_n" on one line, the
 * coefficients of a dynamic-feature window centred on the current frame
 * (static "1 1", delta "3 -0.5 0 0.5", delta-delta "3 1 -2 1"). */
#define _GNU_SOURCE /* memmem */
#include <stdlib.h>
#include <string.h>

#include "gelos_hts.h"
#include "gelos_text.h"

void gelos_hts_qset_init(gelos_hts_qset *qs)
{
    memset(qs, 0, sizeof *qs);
}

static void question_free(gelos_hts_question *q)
{
    size_t i;
    for (i = 0; i < q->n; i++)
        gelos_free(q->patterns[i]);
    gelos_free(q->patterns);
    gelos_free(q->name);
}

void gelos_hts_qset_free(gelos_hts_qset *qs)
{
    size_t i;
    if (!qs)
        return;
    for (i = 0; i < qs->n; i++)
        question_free(&qs->q[i]);
    gelos_free(qs->q);
    memset(qs, 0, sizeof *qs);
}

static int token_ok(const char *s, size_t n)
{
    size_t i;
    if (n == 0)
        return 0;
    for (i = 0; i < n; i++)
        if (s[i] == '"' || s[i] == ',' || s[i] == '}' || s[i] == '{' || s[i] == ' ' ||
            s[i] == '\t' || s[i] == '\n' || s[i] == '\r' || s[i] == '\0')
            return 0; /* a NUL would cut the name short (found by fuzz_hts_question) */
    return 1;
}

static gelos_status qset_push(gelos_hts_qset *qs, gelos_hts_question *q)
{
    if (qs->n == qs->cap) {
        gelos_hts_question *nq = gelos_grow(qs->q, &qs->cap, qs->cap + 1, sizeof *nq, 32);
        if (!nq)
            return GELOS_ERR_NOMEM;
        qs->q = nq;
    }
    qs->q[qs->n++] = *q;
    return GELOS_OK;
}

gelos_status gelos_hts_qset_add(gelos_hts_qset *qs, const char *name, const char *const *patterns,
                                size_t n)
{
    gelos_hts_question q;
    size_t i;
    gelos_status st = GELOS_ERR_NOMEM;
    if (n == 0 || !token_ok(name, strlen(name)))
        return GELOS_ERR_INVALID;
    for (i = 0; i < n; i++)
        if (!token_ok(patterns[i], strlen(patterns[i])))
            return GELOS_ERR_INVALID;
    memset(&q, 0, sizeof q);
    if (!(q.name = gelos_strdup(name)) || !(q.patterns = gelos_calloc(n, sizeof *q.patterns)))
        goto fail;
    for (q.n = 0; q.n < n; q.n++)
        if (!(q.patterns[q.n] = gelos_strdup(patterns[q.n])))
            goto fail;
    if ((st = qset_push(qs, &q)) != GELOS_OK)
        goto fail;
    return GELOS_OK;
fail:
    question_free(&q);
    return st;
}

int gelos_hts_pattern_match(const char *p, const char *s)
{
    const char *star = NULL, *resume = NULL;
    if (p[0] == '*') { /* "*text*", most questions' form: a substring search */
        size_t n = strcspn(p + 1, "*?");
        if (n && p[1 + n] == '*' && p[2 + n] == 0)
            return memmem(s, strlen(s), p + 1, n) != NULL;
    }
    while (*s) {
        if (*p == '*') {
            star = p++;
            resume = s;
        } else if (*p == '?' || *p == *s) {
            p++;
            s++;
        } else if (star) {
            p = star + 1;
            s = ++resume;
        } else {
            return 0;
        }
    }
    while (*p == '*')
        p++;
    return *p == 0;
}

int gelos_hts_question_match(const gelos_hts_question *q, const char *label)
{
    size_t i;
    for (i = 0; i < q->n; i++)
        if (gelos_hts_pattern_match(q->patterns[i], label))
            return 1;
    return 0;
}

/* ---- reading ------------------------------------------------------------------ */

typedef struct qlex {
    const char *p, *end, *ls;
    unsigned long line;
} qlex;

static void q_space(qlex *x)
{
    while (x->p < x->end && (*x->p == ' ' || *x->p == '\t' || *x->p == '\r' || *x->p == '\n')) {
        if (*x->p == '\n') {
            x->line++;
            x->ls = x->p + 1;
        }
        x->p++;
    }
}

/* A name or pattern: quoted, or up to a blank, ',' or '}'. */
static int q_token(qlex *x, gelos_span *t)
{
    q_space(x);
    if (x->p >= x->end)
        return 0;
    if (*x->p == '"') {
        const char *q = ++x->p;
        while (x->p < x->end && *x->p != '"' && *x->p != '\n')
            x->p++;
        if (x->p >= x->end || *x->p != '"')
            return 0;
        *t = gelos_span_make(q, (size_t)(x->p - q));
        x->p++;
        return 1;
    }
    {
        const char *q = x->p;
        while (x->p < x->end && *x->p != ' ' && *x->p != '\t' && *x->p != '\r' && *x->p != '\n' &&
               *x->p != ',' && *x->p != '}' && *x->p != '{')
            x->p++;
        *t = gelos_span_make(q, (size_t)(x->p - q));
        return t->n > 0;
    }
}

static unsigned long q_col(const qlex *x)
{
    return (unsigned long)(x->p - x->ls) + 1;
}

static gelos_status qset_parse(const void *data, size_t n, const char *name, gelos_hts_qset *qs,
                               gelos_diag *d)
{
    qlex x;
    gelos_hts_question q;
    gelos_status st = GELOS_OK;

    gelos_hts_qset_init(qs);
    memset(&q, 0, sizeof q);
    x.p = x.ls = data;
    x.end = x.p + n;
    x.line = 1;
    for (;;) {
        gelos_span w;
        size_t cap = 0;
        q_space(&x);
        if (x.p >= x.end)
            break;
        if (!(x.end - x.p >= 2 && x.p[0] == 'Q' && x.p[1] == 'S' &&
              (x.end - x.p == 2 || x.p[2] == ' ' || x.p[2] == '\t'))) {
            while (x.p < x.end && *x.p != '\n') /* another HHEd command: skipped */
                x.p++;
            continue;
        }
        x.p += 2;
        memset(&q, 0, sizeof q);
        if (!q_token(&x, &w) || !token_ok(w.p, w.n)) {
            st = gelos_diag_set(d, GELOS_ERR_FORMAT, name, x.line, q_col(&x), -1,
                                "expected a question name after QS");
            goto fail;
        }
        if (!(q.name = gelos_span_dup(w))) {
            st = gelos_diag_set(d, GELOS_ERR_NOMEM, name, 0, 0, -1, "out of memory");
            goto fail;
        }
        q_space(&x);
        if (x.p >= x.end || *x.p != '{') {
            st = gelos_diag_set(d, GELOS_ERR_FORMAT, name, x.line, q_col(&x), -1,
                                "expected '{' after the name of question \"%s\"", q.name);
            goto fail;
        }
        x.p++;
        for (;;) {
            if (!q_token(&x, &w) || !token_ok(w.p, w.n)) {
                st = gelos_diag_set(d, x.p >= x.end ? GELOS_ERR_TRUNCATED : GELOS_ERR_FORMAT, name,
                                    x.line, q_col(&x), -1, "expected a pattern in question \"%s\"",
                                    q.name);
                goto fail;
            }
            if (q.n == cap) {
                char **np = gelos_grow(q.patterns, &cap, cap + 1, sizeof *np, 8);
                if (!np) {
                    st = gelos_diag_set(d, GELOS_ERR_NOMEM, name, 0, 0, -1, "out of memory");
                    goto fail;
                }
                q.patterns = np;
            }
            if (!(q.patterns[q.n] = gelos_span_dup(w))) {
                st = gelos_diag_set(d, GELOS_ERR_NOMEM, name, 0, 0, -1, "out of memory");
                goto fail;
            }
            q.n++;
            q_space(&x);
            if (x.p < x.end && *x.p == ',') {
                x.p++;
                continue;
            }
            if (x.p < x.end && *x.p == '}') {
                x.p++;
                break;
            }
            st = gelos_diag_set(d, x.p >= x.end ? GELOS_ERR_TRUNCATED : GELOS_ERR_FORMAT, name,
                                x.line, q_col(&x), -1, "expected ',' or '}' in question \"%s\"",
                                q.name);
            goto fail;
        }
        if ((st = qset_push(qs, &q)) != GELOS_OK) {
            gelos_diag_set(d, st, name, 0, 0, -1, "out of memory");
            goto fail;
        }
        memset(&q, 0, sizeof q);
    }
    return GELOS_OK;
fail:
    question_free(&q);
    gelos_hts_qset_free(qs);
    return st;
}

/* A question file is parsed from one buffer: the source's memory or a
 * copy of the file (at most 1 GiB). */
static gelos_status qset_read(gelos_src *s, void *qs, gelos_diag *d)
{
    const unsigned char *data;
    unsigned char *owned;
    size_t n;
    gelos_status st = gelos_src_whole(s, (size_t)1 << 30, "a question file", &data, &n, &owned, d);
    if (st == GELOS_OK)
        st = qset_parse(data, n, gelos_src_name(s), qs, d);
    gelos_free(owned);
    return st;
}

gelos_status gelos_hts_qset_read_src(gelos_src *s, gelos_hts_qset *qs, gelos_diag *d)
{
    gelos_hts_qset_init(qs);
    return qset_read(s, qs, d);
}

GELOS_READER_DOORS(gelos_hts_qset, gelos_hts_qset, qset_read)

/* ---- writing ------------------------------------------------------------------ */

gelos_status gelos_hts_qset_write_file(FILE *f, const gelos_hts_qset *qs, gelos_diag *d)
{
    size_t i, k;
    for (i = 0; i < qs->n; i++) {
        fprintf(f, "QS \"%s\" { ", qs->q[i].name);
        for (k = 0; k < qs->q[i].n; k++)
            fprintf(f, "%s\"%s\"", k ? "," : "", qs->q[i].patterns[k]);
        fputs(" }\n", f);
    }
    if (ferror(f))
        return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "write error");
    return GELOS_OK;
}

static gelos_status qset_fn(FILE *f, const void *ud, gelos_diag *d)
{
    return gelos_hts_qset_write_file(f, ud, d);
}

gelos_status gelos_hts_qset_write_path(const char *path, const gelos_hts_qset *qs, gelos_diag *d)
{
    return gelos_write_atomic(path, qset_fn, qs, d);
}

typedef struct list_ud {
    const char *const *names;
    size_t n;
} list_ud;

static gelos_status list_fn(FILE *f, const void *ud, gelos_diag *d)
{
    const list_ud *l = ud;
    size_t i;
    for (i = 0; i < l->n; i++) {
        if (!l->names[i][0] || strpbrk(l->names[i], " \t\r\n"))
            return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                  "model name \"%s\" is empty or holds a blank", l->names[i]);
        fprintf(f, "%s\n", l->names[i]);
    }
    if (ferror(f))
        return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "write error");
    return GELOS_OK;
}

gelos_status gelos_hts_list_write_path(const char *path, const char *const *names, size_t n,
                                       gelos_diag *d)
{
    list_ud l;
    l.names = names;
    l.n = n;
    return gelos_write_atomic(path, list_fn, &l, d);
}

/* The list from an open source, closed here; `name` for messages. */
static gelos_status list_read(gelos_src *s, const char *name, char ***names, size_t *n,
                              gelos_diag *d)
{
    const char *line;
    size_t len, cap = 0;
    int r;
    while ((r = gelos_src_getline(s, &line, &len)) == 1) {
        gelos_span w = gelos_span_trim(gelos_span_make(line, len));
        if (w.n == 0)
            continue;
        if (*n == cap) {
            char **nn = gelos_grow(*names, &cap, cap + 1, sizeof *nn, 64);
            if (!nn)
                break;
            *names = nn;
        }
        if (!((*names)[*n] = gelos_span_dup(w)))
            break;
        (*n)++;
    }
    gelos_src_close(s);
    if (r != 0) {
        size_t i;
        for (i = 0; i < *n; i++)
            gelos_free((*names)[i]);
        gelos_free(*names);
        *names = NULL;
        *n = 0;
        return gelos_diag_set(d, GELOS_ERR_NOMEM, name, 0, 0, -1, "out of memory or read error");
    }
    return GELOS_OK;
}

gelos_status gelos_hts_list_read_path(const char *path, char ***names, size_t *n, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    *names = NULL;
    *n = 0;
    if ((st = gelos_src_open_path(&s, path, d)) != GELOS_OK)
        return st;
    return list_read(s, path, names, n, d);
}

gelos_status gelos_hts_list_read_mem(const void *data, size_t size, const char *name, char ***names,
                                     size_t *n, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    *names = NULL;
    *n = 0;
    if ((st = gelos_src_open_mem(&s, data, size, name, d)) != GELOS_OK)
        return st;
    return list_read(s, name ? name : "", names, n, d);
}

gelos_status gelos_hts_list_read_file(FILE *f, const char *name, char ***names, size_t *n,
                                      gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    *names = NULL;
    *n = 0;
    if ((st = gelos_src_open_file(&s, f, name, d)) != GELOS_OK)
        return st;
    return list_read(s, name ? name : "<stream>", names, n, d);
}

typedef struct win_ud {
    const double *c;
    size_t n;
} win_ud;

/* The fewest significant digits that read back to x exactly ("-0.5",
 * "0.3333333333333333"), '.' whatever the locale. */
static void put_shortest(FILE *f, double x)
{
    char buf[GELOS_FMT_DOUBLE_MAX];
    gelos_fmt_double(buf, sizeof buf, x);
    fputs(buf, f);
}

static gelos_status win_fn(FILE *f, const void *ud, gelos_diag *d)
{
    const win_ud *w = ud;
    size_t i;
    fprintf(f, "%zu", w->n);
    for (i = 0; i < w->n; i++) {
        fputc(' ', f);
        put_shortest(f, w->c[i]);
    }
    fputc('\n', f);
    if (ferror(f))
        return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "write error");
    return GELOS_OK;
}

gelos_status gelos_hts_win_write_path(const char *path, const double *coef, size_t n, gelos_diag *d)
{
    win_ud w;
    if (n == 0 || n % 2 == 0)
        return gelos_diag_set(d, GELOS_ERR_INVALID, path, 0, 0, -1,
                              "a window needs an odd number of coefficients, got %zu", n);
    w.c = coef;
    w.n = n;
    return gelos_write_atomic(path, win_fn, &w, d);
}

/* A window file: the count, then that many numbers, separated by any
 * white space (HTS writes one line); nothing else but white space after
 * them. */
gelos_status gelos_hts_win_read_src(gelos_src *src, double *coef, size_t max, size_t *n,
                                    gelos_diag *d)
{
    const char *name = gelos_src_name(src), *base, *line_start;
    unsigned char *data = NULL;
    uint64_t size = gelos_src_size(src);
    unsigned long line = 1;
    gelos_cursor c;
    gelos_span w;
    size_t count = 0, i;
    char shown[64];
    gelos_status st = GELOS_OK;
    *n = 0;
    if (size > (1u << 20))
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, -1,
                              "a window file of %llu bytes: expected a few numbers",
                              (unsigned long long)size);
    if (!(data = gelos_malloc((size_t)size + 1)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, name, 0, 0, -1, "out of memory");
    if (gelos_src_read(src, data, (size_t)size) != (size_t)size) {
        gelos_free(data);
        return gelos_diag_set(d, GELOS_ERR_IO, name, 0, 0, -1, "read error");
    }
    base = line_start = (const char *)data;
    gelos_cursor_init(&c, base, (size_t)size);
    gelos_cursor_skip_bom(&c);
    for (i = 0;; i++) {
        /* white space, counting lines */
        while (!gelos_cursor_eof(&c) &&
               (*c.p == ' ' || *c.p == '\t' || *c.p == '\r' || *c.p == '\n')) {
            if (*c.p == '\n') {
                line++;
                line_start = c.p + 1;
            }
            c.p++;
        }
        if (i > count)
            break;
        if (gelos_cursor_word(&c, &w, 64) != GELOS_TEXT_OK) {
            const char *what =
                gelos_cursor_eof(&c) ? "the end of the file" : "a word over 64 bytes";
            unsigned long col = (unsigned long)(c.p - line_start) + 1;
            if (i == 0)
                st = gelos_diag_set(d, GELOS_ERR_FORMAT, name, line, col, (long long)(c.p - base),
                                    "expected the number of coefficients, found %s", what);
            else
                st = gelos_diag_set(d, GELOS_ERR_FORMAT, name, line, col, (long long)(c.p - base),
                                    "expected coefficient %zu of %zu, found %s", i, count, what);
            break;
        }
        if (i == 0) {
            if (gelos_span_to_size(w, &count, 1000) || count == 0 || count % 2 == 0 ||
                count > max) {
                st = gelos_diag_set(d, GELOS_ERR_FORMAT, name, line,
                                    (unsigned long)(w.p - line_start) + 1, (long long)(w.p - base),
                                    "expected an odd number of coefficients up to %zu, found "
                                    "'%s'",
                                    max, gelos_span_show(w, shown, sizeof shown));
                break;
            }
        } else if (gelos_span_to_double(w, &coef[i - 1])) {
            st = gelos_diag_set(d, GELOS_ERR_FORMAT, name, line,
                                (unsigned long)(w.p - line_start) + 1, (long long)(w.p - base),
                                "expected coefficient %zu of %zu as a number, found '%s'", i, count,
                                gelos_span_show(w, shown, sizeof shown));
            break;
        }
    }
    if (!st && !gelos_cursor_eof(&c)) {
        st = gelos_diag_set(d, GELOS_ERR_FORMAT, name, line, (unsigned long)(c.p - line_start) + 1,
                            (long long)(c.p - base),
                            "expected the end of the file after %zu coefficients, found '%s'",
                            count, gelos_span_show(gelos_cursor_rest(&c), shown, 16));
    }
    if (!st)
        *n = count;
    gelos_free(data);
    return st;
}

gelos_status gelos_hts_win_read_path(const char *path, double *coef, size_t max, size_t *n,
                                     gelos_diag *d)
{
    gelos_src *s;
    gelos_status st = gelos_src_open_path(&s, path, d);
    *n = 0;
    if (st)
        return st;
    st = gelos_hts_win_read_src(s, coef, max, n, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_hts_win_read_mem(const void *data, size_t size, const char *name, double *coef,
                                    size_t max, size_t *n, gelos_diag *d)
{
    gelos_src *s;
    gelos_status st = gelos_src_open_mem(&s, data, size, name, d);
    *n = 0;
    if (st)
        return st;
    st = gelos_hts_win_read_src(s, coef, max, n, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_hts_win_read_file(FILE *f, const char *name, double *coef, size_t max, size_t *n,
                                     gelos_diag *d)
{
    gelos_src *s;
    gelos_status st = gelos_src_open_file(&s, f, name, d);
    *n = 0;
    if (st)
        return st;
    st = gelos_hts_win_read_src(s, coef, max, n, d);
    gelos_src_close(s);
    return st;
}
