/* Marker sets: parsing, the shipped sets, label matching and mapping. */
#include <string.h>

#include "gelos_markerset.h"
#include "gelos_text.h"

#include "markersets_builtin.h"

void gelos_markerset_free(gelos_markerset *ms)
{
    size_t i, k;
    gelos_marker_def *lists[2];
    size_t counts[2];
    int l;
    if (!ms)
        return;
    lists[0] = ms->face;
    lists[1] = ms->head;
    counts[0] = ms->n_face;
    counts[1] = ms->n_head;
    for (l = 0; l < 2; l++) {
        for (i = 0; i < counts[l]; i++) {
            gelos_free(lists[l][i].name);
            for (k = 0; k < lists[l][i].n_alias; k++)
                gelos_free(lists[l][i].alias[k]);
            gelos_free(lists[l][i].alias);
        }
        gelos_free(lists[l]);
    }
    gelos_free(ms->name);
    gelos_free(ms->rigid_body);
    memset(ms, 0, sizeof *ms);
}

static gelos_status add_def(gelos_marker_def **v, size_t *n, gelos_marker_def **out)
{
    gelos_marker_def *nv = gelos_reallocarray(*v, *n + 1, sizeof **v);
    if (!nv)
        return GELOS_ERR_NOMEM;
    *v = nv;
    memset(&nv[*n], 0, sizeof nv[*n]);
    *out = &nv[(*n)++];
    return GELOS_OK;
}

static gelos_status add_alias(gelos_marker_def *def, gelos_span w)
{
    char **na = gelos_reallocarray(def->alias, def->n_alias + 1, sizeof *na);
    if (!na)
        return GELOS_ERR_NOMEM;
    def->alias = na;
    if (!(na[def->n_alias] = gelos_span_dup(w)))
        return GELOS_ERR_NOMEM;
    def->n_alias++;
    return GELOS_OK;
}

static int find_def(const gelos_markerset *ms, gelos_span w)
{
    size_t i;
    for (i = 0; i < ms->n_face; i++)
        if (gelos_span_ieq(w, ms->face[i].name))
            return 1;
    for (i = 0; i < ms->n_head; i++)
        if (gelos_span_ieq(w, ms->head[i].name))
            return 1;
    return 0;
}

/* Where a marker-set statement stands, for its messages. */
typedef struct ms_line {
    const char *where; /* the file's name */
    unsigned long lineno;
    const char *p; /* the line's first byte */
    gelos_diag *d;
} ms_line;

static gelos_status ms_err(const ms_line *l, unsigned long col, const char *msg)
{
    return gelos_diag_set(l->d, GELOS_ERR_FORMAT, l->where, l->lineno, col, -1, "%s", msg);
}

static gelos_status ms_nomem(const ms_line *l)
{
    return gelos_diag_set(l->d, GELOS_ERR_NOMEM, l->where, l->lineno, 0, -1, "out of memory");
}

/* "markerset NAME" (is_set) or "rigid_body NAME", the cursor after the
 * keyword: each given once. */
static gelos_status ms_name_stmt(const ms_line *l, gelos_cursor *c, int is_set, gelos_markerset *ms)
{
    char **field = is_set ? &ms->name : &ms->rigid_body;
    gelos_span w;
    gelos_cursor_skip_blanks(c);
    if (gelos_cursor_word(c, &w, 256))
        return gelos_diag_set(l->d, GELOS_ERR_FORMAT, l->where, l->lineno,
                              gelos_cursor_column(c, l->p), -1, "expected a name after '%s'",
                              is_set ? "markerset" : "rigid_body");
    if (*field)
        return gelos_diag_set(l->d, GELOS_ERR_FORMAT, l->where, l->lineno, 1, -1,
                              "'%s' given twice", is_set ? "markerset" : "rigid_body");
    if (!(*field = gelos_span_dup(w)))
        return ms_nomem(l);
    return GELOS_OK;
}

/* A head marker's "@ X Y Z" (mm), the cursor after the '@': three numbers
 * into def->ref, the end of the line after them. */
static gelos_status ms_position(const ms_line *l, gelos_cursor *c, gelos_marker_def *def)
{
    gelos_span w;
    int k;
    for (k = 0; k < 3; k++) {
        unsigned long col;
        gelos_cursor_skip_blanks(c);
        col = gelos_cursor_column(c, l->p);
        if (gelos_cursor_word(c, &w, 64) || gelos_span_to_double(w, &def->ref[k]))
            return ms_err(l, col, "expected three numbers (mm) after '@'");
    }
    def->has_ref = 1;
    gelos_cursor_skip_blanks(c);
    if (!gelos_cursor_eof(c))
        return ms_err(l, gelos_cursor_column(c, l->p), "nothing may follow the position");
    return GELOS_OK;
}

/* "face NAME ALIAS..." or "head NAME ALIAS... [@ X Y Z]" (is_head), the
 * cursor after the keyword: a marker not defined before, appended to its
 * list with its aliases. */
static gelos_status ms_marker_stmt(const ms_line *l, gelos_cursor *c, int is_head,
                                   gelos_markerset *ms)
{
    gelos_marker_def *def;
    gelos_span w;
    char shown[80];
    gelos_cursor_skip_blanks(c);
    if (gelos_cursor_word(c, &w, 256))
        return gelos_diag_set(l->d, GELOS_ERR_FORMAT, l->where, l->lineno,
                              gelos_cursor_column(c, l->p), -1, "expected a marker name after '%s'",
                              is_head ? "head" : "face");
    if (find_def(ms, w))
        return gelos_diag_set(l->d, GELOS_ERR_FORMAT, l->where, l->lineno,
                              gelos_cursor_column(c, l->p) - (unsigned long)w.n, -1,
                              "marker '%s' is defined twice",
                              gelos_span_show(w, shown, sizeof shown));
    if (is_head ? add_def(&ms->head, &ms->n_head, &def) : add_def(&ms->face, &ms->n_face, &def))
        return ms_nomem(l);
    if (!(def->name = gelos_span_dup(w)))
        return ms_nomem(l);
    for (;;) {
        gelos_cursor_skip_blanks(c);
        if (gelos_cursor_eof(c))
            return GELOS_OK;
        if (gelos_cursor_char(c, '@') == 0) {
            if (!is_head)
                return ms_err(l, gelos_cursor_column(c, l->p) - 1,
                              "a position ('@ X Y Z') is only given for head markers");
            return ms_position(l, c, def);
        }
        if (gelos_cursor_word(c, &w, 256))
            return ms_err(l, gelos_cursor_column(c, l->p), "alias longer than 256 bytes");
        if (add_alias(def, w))
            return ms_nomem(l);
    }
}

/* One line of a marker-set file: blank, a '#' comment, or a statement
 * (a comment may end it). */
static gelos_status ms_statement(const ms_line *l, gelos_span line, gelos_markerset *ms)
{
    gelos_cursor c;
    gelos_span w;
    char shown[80];
    int is_head;
    const char *hash = line.n ? memchr(line.p, '#', line.n) : NULL;
    if (hash)
        line.n = (size_t)(hash - line.p);
    gelos_cursor_init(&c, line.p, line.n);
    gelos_cursor_skip_blanks(&c);
    if (gelos_cursor_eof(&c))
        return GELOS_OK;
    if (gelos_cursor_word(&c, &w, 64))
        return ms_err(l, gelos_cursor_column(&c, line.p),
                      "expected a statement (markerset, rigid_body, face, head)");
    if (gelos_span_eq(w, "markerset") || gelos_span_eq(w, "rigid_body"))
        return ms_name_stmt(l, &c, gelos_span_eq(w, "markerset"), ms);
    if ((is_head = gelos_span_eq(w, "head")) || gelos_span_eq(w, "face"))
        return ms_marker_stmt(l, &c, is_head, ms);
    return gelos_diag_set(l->d, GELOS_ERR_FORMAT, l->where, l->lineno, 1, -1,
                          "unknown statement '%s' (expected markerset, rigid_body, face or head)",
                          gelos_span_show(w, shown, sizeof shown));
}

static gelos_status markerset_parse(const char *text, size_t n, const char *name,
                                    gelos_markerset *ms, gelos_diag *d)
{
    gelos_cursor all;
    gelos_span line;
    ms_line l;
    gelos_status st = GELOS_OK;
    memset(ms, 0, sizeof *ms);
    l.where = name ? name : "<marker set>";
    l.lineno = 0;
    l.d = d;
    gelos_cursor_init(&all, text, n);
    gelos_cursor_skip_bom(&all);
    while (gelos_cursor_line(&all, &line) == 0) {
        l.lineno++;
        l.p = line.p;
        if ((st = ms_statement(&l, line, ms)) != GELOS_OK)
            goto fail;
    }
    if (!ms->name) {
        st = gelos_diag_set(d, GELOS_ERR_FORMAT, l.where, l.lineno ? l.lineno : 1, 0, -1,
                            "no 'markerset NAME' statement");
        goto fail;
    }
    if (ms->n_face == 0) {
        st = gelos_diag_set(d, GELOS_ERR_FORMAT, l.where, l.lineno ? l.lineno : 1, 0, -1,
                            "the marker set defines no face marker");
        goto fail;
    }
    return GELOS_OK;
fail:
    gelos_markerset_free(ms);
    return st;
}

/* A marker-set file is parsed from one buffer: the source's memory or a
 * copy of the file (at most 16 MiB). */
static gelos_status markerset_read(gelos_src *s, void *ms, gelos_diag *d)
{
    const unsigned char *data;
    unsigned char *owned;
    size_t n;
    gelos_status st =
        gelos_src_whole(s, (size_t)1 << 24, "a marker-set file", &data, &n, &owned, d);
    if (st == GELOS_OK)
        st = markerset_parse((const char *)data, n, gelos_src_name(s), ms, d);
    gelos_free(owned);
    return st;
}

GELOS_READER_DOORS(gelos_markerset, gelos_markerset, markerset_read)

const char *gelos_markerset_builtin(const char *name)
{
    size_t i;
    for (i = 0; i < sizeof builtin_sets / sizeof builtin_sets[0]; i++)
        if (strcmp(builtin_sets[i].name, name) == 0)
            return builtin_sets[i].text;
    return NULL;
}

gelos_status gelos_markerset_load(const char *name_or_path, gelos_markerset *ms, gelos_diag *d)
{
    const char *text = gelos_markerset_builtin(name_or_path);
    if (text)
        return gelos_markerset_read_mem(text, strlen(text), name_or_path, ms, d);
    return gelos_markerset_read_path(name_or_path, ms, d);
}

/* Glob match with '*' and '?', ASCII case folded. Iterative with one
 * backtrack point, so it is linear-ish and cannot blow the stack. */
static int glob_ieq(const char *pat, const char *s, size_t n)
{
    const char *star = NULL;
    size_t i = 0, star_i = 0;
    while (i < n) {
        char pc = *pat, sc = s[i];
        if (pc >= 'A' && pc <= 'Z')
            pc = (char)(pc - 'A' + 'a');
        if (sc >= 'A' && sc <= 'Z')
            sc = (char)(sc - 'A' + 'a');
        if (*pat == '*') {
            star = ++pat;
            star_i = i;
        } else if (*pat && (*pat == '?' || pc == sc)) {
            pat++;
            i++;
        } else if (star) {
            pat = star;
            i = ++star_i;
        } else {
            return 0;
        }
    }
    while (*pat == '*')
        pat++;
    return *pat == '\0';
}

static int match_one(const char *pat, const char *label)
{
    const char *colon = strrchr(label, ':');
    if (glob_ieq(pat, label, strlen(label)))
        return 1;
    return colon && glob_ieq(pat, colon + 1, strlen(colon + 1));
}

int gelos_markerset_match(const gelos_marker_def *def, const char *label)
{
    size_t k;
    if (match_one(def->name, label))
        return 1;
    for (k = 0; k < def->n_alias; k++)
        if (match_one(def->alias[k], label))
            return 1;
    return 0;
}

/* Append to a bounded message buffer; once full, the list ends in "...". */
static void msg_add(char *buf, size_t cap, size_t *len, const char *s)
{
    size_t n = strlen(s), i;
    if (*len >= cap - 4)
        return;
    if (n > cap - 4 - *len) {
        for (i = 0; i < 3; i++)
            buf[(*len)++] = '.';
        buf[*len] = '\0';
        *len = cap; /* nothing more fits */
        return;
    }
    memcpy(buf + *len, s, n);
    *len += n;
    buf[*len] = '\0';
}

gelos_status gelos_markerset_map(const gelos_markerset *ms, const gelos_take *t, long *face_idx,
                                 long *head_idx, gelos_diag *d)
{
    size_t i, m;
    char missing[600] = "", twice[300] = "", unmapped[600] = "";
    size_t nl_missing = 0, nl_twice = 0, nl_unmapped = 0;
    size_t n_missing = 0, n_twice = 0, n_unmapped = 0;
    uint8_t *used = gelos_calloc(t->n_markers ? t->n_markers : 1, 1);
    if (!used)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, t->name, 0, 0, -1, "out of memory");
    for (i = 0; i < ms->n_face + ms->n_head; i++) {
        int is_head = i >= ms->n_face;
        const gelos_marker_def *def = is_head ? &ms->head[i - ms->n_face] : &ms->face[i];
        long *slot = is_head ? &head_idx[i - ms->n_face] : &face_idx[i];
        *slot = -1;
        /* An exact name match wins over a pattern, so "LipUpper" is not
         * stolen by an alias "*Upper" of another marker. */
        for (m = 0; m < t->n_markers && *slot < 0; m++)
            if (!used[m] && match_one(def->name, t->marker_names[m]))
                *slot = (long)m;
        for (m = 0; m < t->n_markers; m++) {
            if (used[m] || (long)m == *slot || !gelos_markerset_match(def, t->marker_names[m]))
                continue;
            if (*slot < 0) {
                *slot = (long)m;
            } else if (!is_head) {
                n_twice++;
                if (n_twice > 1)
                    msg_add(twice, sizeof twice, &nl_twice, ", ");
                msg_add(twice, sizeof twice, &nl_twice, def->name);
                break;
            }
        }
        if (*slot >= 0)
            used[*slot] = 1;
        else if (!is_head) {
            if (n_missing++)
                msg_add(missing, sizeof missing, &nl_missing, ", ");
            msg_add(missing, sizeof missing, &nl_missing, def->name);
        }
    }
    for (m = 0; m < t->n_markers; m++) {
        if (used[m])
            continue;
        if (n_unmapped++)
            msg_add(unmapped, sizeof unmapped, &nl_unmapped, ", ");
        msg_add(unmapped, sizeof unmapped, &nl_unmapped, t->marker_names[m]);
    }
    gelos_free(used);
    if (n_missing || n_twice)
        return gelos_diag_set(
            d, GELOS_ERR_NOT_FOUND, t->name, 0, 0, -1,
            "marker set '%s': %zu face marker%s not found%s%s%s%s%s; labels not mapped: %s",
            ms->name, n_missing, n_missing == 1 ? "" : "s", n_missing ? " (" : "", missing,
            n_missing ? ")" : "", n_twice ? "; matched by several labels: " : "", twice,
            n_unmapped ? unmapped : "none");
    return GELOS_OK;
}
