/* HTK label files (.lab) and master label files (.mlf).
 *
 * Format (HTK Book, section 6.2 "Label File Formats", HTK format):
 *
 *   [start [end]] name [score] {auxname [auxscore]} [comment]
 *
 * one segment per line, fields separated by blanks; start and end are
 * integers in 100 ns units. gelos reads the forms that HTK and HTS tools
 * write: "name", "start end name" and "start end name score"; auxiliary
 * fields are ignored with a warning. A line of "///" separates alternative
 * label levels, which gelos does not use (GELOS_ERR_UNSUPPORTED).
 *
 * MLF (HTK Book 6.3): the header line "#!MLF!#", then per file a quoted
 * pattern "\"*" "/name.lab\"" followed by its label lines and a line with a
 * single ".".
 */
#include <limits.h>
#include <string.h>

#include "gelos_htk.h"
#include "gelos_text.h"

#define MAX_LABEL 4096

void gelos_htk_lab_init(gelos_htk_lab *lab)
{
    memset(lab, 0, sizeof *lab);
}

void gelos_htk_lab_free(gelos_htk_lab *lab)
{
    size_t i;
    if (!lab)
        return;
    for (i = 0; i < lab->n; i++)
        gelos_free(lab->segs[i].label);
    gelos_free(lab->segs);
    memset(lab, 0, sizeof *lab);
}

static int label_ok(const char *s)
{
    if (!s || !*s)
        return 0;
    for (; *s; s++)
        if (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r')
            return 0;
    return 1;
}

/* Append with the label already allocated (taken over on success). */
static gelos_status lab_push(gelos_htk_lab *lab, long long start, long long end, char *label)
{
    if (lab->n == lab->cap) {
        gelos_htk_seg *ns = gelos_grow(lab->segs, &lab->cap, lab->cap + 1, sizeof *ns, 16);
        if (!ns)
            return GELOS_ERR_NOMEM;
        lab->segs = ns;
    }
    lab->segs[lab->n].start = start;
    lab->segs[lab->n].end = end;
    lab->segs[lab->n].label = label;
    lab->segs[lab->n].score = 0;
    lab->segs[lab->n].has_score = 0;
    lab->segs[lab->n].line = 0;
    lab->n++;
    return GELOS_OK;
}

gelos_status gelos_htk_lab_add(gelos_htk_lab *lab, long long start, long long end,
                               const char *label)
{
    char *copy;
    gelos_status st;
    if (!label_ok(label))
        return GELOS_ERR_INVALID;
    if (!(start == -1 && end == -1) && (start < 0 || end < start))
        return GELOS_ERR_INVALID;
    copy = gelos_strdup(label);
    if (!copy)
        return GELOS_ERR_NOMEM;
    st = lab_push(lab, start, end, copy);
    if (st != GELOS_OK)
        gelos_free(copy);
    return st;
}

static int is_time_word(gelos_span w)
{
    size_t i;
    if (w.n == 0)
        return 0;
    for (i = 0; i < w.n; i++)
        if (!((w.p[i] >= '0' && w.p[i] <= '9') || (i == 0 && (w.p[i] == '-' || w.p[i] == '+'))))
            return 0;
    return !(w.n == 1 && (w.p[0] == '-' || w.p[0] == '+'));
}

static gelos_status parse_time(gelos_span w, long long *out, const char *name, unsigned long lineno,
                               unsigned long col, const char *what, gelos_diag *d)
{
    long v;
    char shown[64];
    int e = gelos_span_to_long(w, &v, 0, LONG_MAX);
    if (e == GELOS_TEXT_RANGE)
        return gelos_diag_set(d, GELOS_ERR_RANGE, name, lineno, col, -1,
                              "%s time %s is negative or too large", what,
                              gelos_span_show(w, shown, sizeof shown));
    if (e)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, lineno, col, -1,
                              "expected an integer %s time in 100 ns units, found \"%s\"", what,
                              gelos_span_show(w, shown, sizeof shown));
    *out = v;
    return GELOS_OK;
}

/* One non-blank line into lab. */
static gelos_status parse_line(const char *line, size_t len, unsigned long lineno, const char *name,
                               gelos_htk_lab *lab, gelos_diag *d)
{
    gelos_cursor c;
    gelos_span w[5];
    unsigned long col[5];
    size_t nw = 0, extra = 0, k = 0;
    long long start = -1, end = -1;
    char shown[64];
    char *label = NULL;
    gelos_status st;

    gelos_cursor_init(&c, line, len);
    for (;;) {
        gelos_span tmp;
        int e;
        gelos_cursor_skip_blanks(&c);
        if (gelos_cursor_eof(&c))
            break;
        if (*c.p == '\r' && c.p + 1 == c.end)
            break;
        e = gelos_cursor_word(&c, &tmp, MAX_LABEL);
        if (e == GELOS_TEXT_TOOLONG)
            return gelos_diag_set(d, GELOS_ERR_FORMAT, name, lineno, gelos_cursor_column(&c, line),
                                  -1, "field longer than %d bytes", MAX_LABEL);
        if (e) /* a lone CR inside the line: treat as a blank */
        {
            c.p++;
            continue;
        }
        if (nw < 5) {
            w[nw] = tmp;
            col[nw] = (unsigned long)(tmp.p - line) + 1;
            nw++;
        } else {
            extra++;
        }
    }
    if (nw == 0)
        return GELOS_OK;
    if (nw == 1 && gelos_span_eq(w[0], "///"))
        return gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, name, lineno, col[0], -1,
                              "alternative label levels (\"///\") are not supported");
    if (is_time_word(w[0]) && nw >= 2) {
        if (nw < 3)
            return gelos_diag_set(d, GELOS_ERR_FORMAT, name, lineno,
                                  (unsigned long)(w[1].p - line) + 1, -1,
                                  is_time_word(w[1]) ? "expected a label after the end time"
                                                     : "expected an end time, found \"%s\"",
                                  gelos_span_show(w[1], shown, sizeof shown));
        st = parse_time(w[0], &start, name, lineno, col[0], "start", d);
        if (st == GELOS_OK)
            st = parse_time(w[1], &end, name, lineno, col[1], "end", d);
        if (st != GELOS_OK)
            return st;
        if (end < start)
            return gelos_diag_set(d, GELOS_ERR_FORMAT, name, lineno, col[1], -1,
                                  "end time %lld before start time %lld", end, start);
        k = 2;
    } else if (nw >= 2) {
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, lineno, col[0], -1,
                              "expected a start time, found \"%s\"",
                              gelos_span_show(w[0], shown, sizeof shown));
    }
    label = gelos_span_dup(w[k]);
    if (!label)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, name, lineno, 0, -1, "out of memory");
    st = lab_push(lab, start, end, label);
    if (st != GELOS_OK) {
        gelos_free(label);
        return gelos_diag_set(d, st, name, lineno, 0, -1, "out of memory");
    }
    lab->segs[lab->n - 1].line = lineno;
    if (nw > k + 1) {
        double score;
        if (gelos_span_to_double(w[k + 1], &score))
            return gelos_diag_set(d, GELOS_ERR_FORMAT, name, lineno, col[k + 1], -1,
                                  "expected a score after the label, found \"%s\"",
                                  gelos_span_show(w[k + 1], shown, sizeof shown));
        lab->segs[lab->n - 1].score = score;
        lab->segs[lab->n - 1].has_score = 1;
        if (nw > k + 2 || extra)
            gelos_diag_warn(d, "%s:%lu: auxiliary label fields ignored", name, lineno);
    }
    return GELOS_OK;
}

gelos_status gelos_htk_lab_read_src(gelos_src *s, gelos_htk_lab *lab, gelos_diag *d)
{
    const char *line;
    size_t len;
    unsigned long lineno = 0;
    gelos_status st = GELOS_OK;
    int r;

    gelos_htk_lab_init(lab);
    while ((r = gelos_src_getline(s, &line, &len)) == 1) {
        lineno++;
        if (lineno == 1 && len >= 3 && (unsigned char)line[0] == 0xEF &&
            (unsigned char)line[1] == 0xBB && (unsigned char)line[2] == 0xBF) {
            line += 3;
            len -= 3;
        }
        if (memchr(line, '\0', len)) {
            st = gelos_diag_set(d, GELOS_ERR_FORMAT, gelos_src_name(s), lineno,
                                (unsigned long)((const char *)memchr(line, '\0', len) - line) + 1,
                                -1, "NUL byte in a label file");
            goto fail;
        }
        st = parse_line(line, len, lineno, gelos_src_name(s), lab, d);
        if (st != GELOS_OK)
            goto fail;
    }
    if (r < 0) {
        st = gelos_diag_set(d, gelos_src_error(s) ? GELOS_ERR_IO : GELOS_ERR_NOMEM,
                            gelos_src_name(s), lineno + 1, 0, -1, "cannot read line");
        goto fail;
    }
    return GELOS_OK;
fail:
    gelos_htk_lab_free(lab);
    return st;
}

gelos_status gelos_htk_lab_read_path(const char *path, gelos_htk_lab *lab, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    gelos_htk_lab_init(lab);
    st = gelos_src_open_path(&s, path, d);
    if (st != GELOS_OK)
        return st;
    st = gelos_htk_lab_read_src(s, lab, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_htk_lab_read_file(FILE *f, const char *name, gelos_htk_lab *lab, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    gelos_htk_lab_init(lab);
    st = gelos_src_open_file(&s, f, name, d);
    if (st != GELOS_OK)
        return st;
    st = gelos_htk_lab_read_src(s, lab, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_htk_lab_read_mem(const void *data, size_t n, const char *name,
                                    gelos_htk_lab *lab, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    gelos_htk_lab_init(lab);
    st = gelos_src_open_mem(&s, data, n, name, d);
    if (st != GELOS_OK)
        return st;
    st = gelos_htk_lab_read_src(s, lab, d);
    gelos_src_close(s);
    return st;
}

static gelos_status write_segs(FILE *f, const gelos_htk_lab *lab, gelos_diag *d)
{
    size_t i;
    for (i = 0; i < lab->n; i++) {
        const gelos_htk_seg *g = &lab->segs[i];
        int r;
        if (!label_ok(g->label))
            return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                  "segment %zu has an empty label or one with blanks", i);
        if (g->start < 0 && g->end < 0)
            r = fprintf(f, "%s\n", g->label);
        else if (g->start < 0 || g->end < g->start)
            return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                  "segment %zu runs from %lld to %lld", i, g->start, g->end);
        else
            r = fprintf(f, "%lld %lld %s\n", g->start, g->end, g->label);
        if (r < 0)
            return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "write error");
    }
    return GELOS_OK;
}

gelos_status gelos_htk_lab_write_file(FILE *f, const gelos_htk_lab *lab, gelos_diag *d)
{
    return write_segs(f, lab, d);
}

static gelos_status lab_write_cb(FILE *f, const void *ctx, gelos_diag *d)
{
    return write_segs(f, ctx, d);
}

gelos_status gelos_htk_lab_write_path(const char *path, const gelos_htk_lab *lab, gelos_diag *d)
{
    return gelos_write_atomic(path, lab_write_cb, lab, d);
}

gelos_status gelos_htk_mlf_write_file(FILE *f, const char *const *names, const gelos_htk_lab *labs,
                                      size_t n, gelos_diag *d)
{
    size_t i;
    if (fputs("#!MLF!#\n", f) < 0)
        return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "write error");
    for (i = 0; i < n; i++) {
        gelos_status st;
        if (!label_ok(names[i]) || strchr(names[i], '"'))
            return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                  "MLF entry %zu has an unusable name", i);
        if (fprintf(f, "\"*/%s.lab\"\n", names[i]) < 0)
            return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "write error");
        st = write_segs(f, &labs[i], d);
        if (st != GELOS_OK)
            return st;
        if (fputs(".\n", f) < 0)
            return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "write error");
    }
    return GELOS_OK;
}

typedef struct mlf_args {
    const char *const *names;
    const gelos_htk_lab *labs;
    size_t n;
} mlf_args;

static gelos_status mlf_write_cb(FILE *f, const void *ctx, gelos_diag *d)
{
    const mlf_args *a = ctx;
    return gelos_htk_mlf_write_file(f, a->names, a->labs, a->n, d);
}

gelos_status gelos_htk_mlf_write_path(const char *path, const char *const *names,
                                      const gelos_htk_lab *labs, size_t n, gelos_diag *d)
{
    mlf_args a = {names, labs, n};
    return gelos_write_atomic(path, mlf_write_cb, &a, d);
}

/* Seconds of a time in 100 ns units, for messages. */
static double secs(long long t)
{
    return (double)t / (double)GELOS_HTK_UNITS_PER_SECOND;
}

gelos_status gelos_htk_lab_check_tiling(const gelos_htk_lab *lab, const char *name, long long end,
                                        long long tol, const char *const *allowed, gelos_diag *d)
{
    size_t i, k;
    long long prev_start = 0, prev_end = 0;
    for (i = 0; i < lab->n; i++) {
        const gelos_htk_seg *sg = &lab->segs[i];
        unsigned long ln = sg->line;
        if (allowed) {
            for (k = 0; allowed[k] && strcmp(allowed[k], sg->label) != 0; k++)
                ;
            if (!allowed[k]) {
                char list[256] = "";
                size_t len = 0;
                for (k = 0; allowed[k] && len < sizeof list; k++)
                    len += (size_t)snprintf(list + len, sizeof list - len, "%s%s",
                                            k ? (allowed[k + 1] ? ", " : " or ") : "", allowed[k]);
                return gelos_diag_set(d, GELOS_ERR_FORMAT, name, ln, 0, -1,
                                      "expected the label %s, found \"%s\"", list, sg->label);
            }
        }
        if (sg->start < 0)
            return gelos_diag_set(d, GELOS_ERR_FORMAT, name, ln, 0, -1,
                                  "expected start and end times before the label \"%s\"",
                                  sg->label);
        if (i > 0 && sg->start < prev_start)
            return gelos_diag_set(d, GELOS_ERR_FORMAT, name, ln, 0, -1,
                                  "segments not in time order: this one starts at %.7g s, before "
                                  "the one above (%.7g s)",
                                  secs(sg->start), secs(prev_start));
        prev_start = sg->start;
    }
    /* in order: now each must start where the one above ended */
    for (i = 0; i < lab->n; i++) {
        const gelos_htk_seg *sg = &lab->segs[i];
        unsigned long ln = sg->line;
        if (sg->start < prev_end - tol)
            return gelos_diag_set(d, GELOS_ERR_FORMAT, name, ln, 0, -1,
                                  "segments overlap: this one starts at %.7g s, before the one "
                                  "above ends (%.7g s)",
                                  secs(sg->start), secs(prev_end));
        if (sg->start > prev_end + tol)
            return gelos_diag_set(d, GELOS_ERR_FORMAT, name, ln, 0, -1,
                                  i ? "a gap: this segment starts at %.7g s, the one above ends "
                                      "at %.7g s"
                                    : "a gap: the first segment starts at %.7g s, expected %.7g s",
                                  secs(sg->start), secs(prev_end));
        if (sg->end > end + tol)
            return gelos_diag_set(d, GELOS_ERR_FORMAT, name, ln, 0, -1,
                                  "segment ends at %.7g s, past the take's end (%.7g s)",
                                  secs(sg->end), secs(end));
        prev_end = sg->end;
    }
    return GELOS_OK;
}
