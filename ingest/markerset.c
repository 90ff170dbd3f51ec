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

static gelos_status markerset_parse(const char *text, size_t n, const char *name,
                                    gelos_markerset *ms, gelos_diag *d)
{
    gelos_cursor all, c;
    gelos_span line, w;
    unsigned long lineno = 0;
    char shown[80];
    gelos_status st = GELOS_OK;
    const char *where = name ? name : "<marker set>";
    memset(ms, 0, sizeof *ms);
    gelos_cursor_init(&all, text, n);
    gelos_cursor_skip_bom(&all);
    while (gelos_cursor_line(&all, &line) == 0) {
        const char *hash;
        int is_head;
        gelos_marker_def *def;
        lineno++;
        hash = line.n ? memchr(line.p, '#', line.n) : NULL;
        if (hash)
            line.n = (size_t)(hash - line.p);
        gelos_cursor_init(&c, line.p, line.n);
        gelos_cursor_skip_blanks(&c);
        if (gelos_cursor_eof(&c))
            continue;
        if (gelos_cursor_word(&c, &w, 64)) {
            st = gelos_diag_set(d, GELOS_ERR_FORMAT, where, lineno, gelos_cursor_column(&c, line.p),
                                -1, "expected a statement (markerset, rigid_body, face, head)");
            goto fail;
        }
        if (gelos_span_eq(w, "markerset") || gelos_span_eq(w, "rigid_body")) {
            int is_set = gelos_span_eq(w, "markerset");
            char **field = is_set ? &ms->name : &ms->rigid_body;
            gelos_cursor_skip_blanks(&c);
            if (gelos_cursor_word(&c, &w, 256)) {
                st = gelos_diag_set(
                    d, GELOS_ERR_FORMAT, where, lineno, gelos_cursor_column(&c, line.p), -1,
                    "expected a name after '%s'", is_set ? "markerset" : "rigid_body");
                goto fail;
            }
            if (*field) {
                st = gelos_diag_set(d, GELOS_ERR_FORMAT, where, lineno, 1, -1, "'%s' given twice",
                                    is_set ? "markerset" : "rigid_body");
                goto fail;
            }
            if (!(*field = gelos_span_dup(w)))
                goto nomem;
        } else if ((is_head = gelos_span_eq(w, "head")) || gelos_span_eq(w, "face")) {
            gelos_cursor_skip_blanks(&c);
            if (gelos_cursor_word(&c, &w, 256)) {
                st = gelos_diag_set(d, GELOS_ERR_FORMAT, where, lineno,
                                    gelos_cursor_column(&c, line.p), -1,
                                    "expected a marker name after '%s'", is_head ? "head" : "face");
                goto fail;
            }
            if (find_def(ms, w)) {
                st = gelos_diag_set(d, GELOS_ERR_FORMAT, where, lineno,
                                    gelos_cursor_column(&c, line.p) - (unsigned long)w.n, -1,
                                    "marker '%s' is defined twice",
                                    gelos_span_show(w, shown, sizeof shown));
                goto fail;
            }
            if (is_head ? add_def(&ms->head, &ms->n_head, &def)
                        : add_def(&ms->face, &ms->n_face, &def))
                goto nomem;
            if (!(def->name = gelos_span_dup(w)))
                goto nomem;
            for (;;) {
                gelos_cursor_skip_blanks(&c);
                if (gelos_cursor_eof(&c))
                    break;
                if (gelos_cursor_char(&c, '@') == 0) {
                    int k;
                    if (!is_head) {
                        st = gelos_diag_set(
                            d, GELOS_ERR_FORMAT, where, lineno, gelos_cursor_column(&c, line.p) - 1,
                            -1, "a position ('@ X Y Z') is only given for head markers");
                        goto fail;
                    }
                    for (k = 0; k < 3; k++) {
                        unsigned long col;
                        gelos_cursor_skip_blanks(&c);
                        col = gelos_cursor_column(&c, line.p);
                        if (gelos_cursor_word(&c, &w, 64) ||
                            gelos_span_to_double(w, &def->ref[k])) {
                            st = gelos_diag_set(d, GELOS_ERR_FORMAT, where, lineno, col, -1,
                                                "expected three numbers (mm) after '@'");
                            goto fail;
                        }
                    }
                    def->has_ref = 1;
                    gelos_cursor_skip_blanks(&c);
                    if (!gelos_cursor_eof(&c)) {
                        st = gelos_diag_set(d, GELOS_ERR_FORMAT, where, lineno,
                                            gelos_cursor_column(&c, line.p), -1,
                                            "nothing may follow the position");
                        goto fail;
                    }
                    break;
                }
                if (gelos_cursor_word(&c, &w, 256)) {
                    st = gelos_diag_set(d, GELOS_ERR_FORMAT, where, lineno,
                                        gelos_cursor_column(&c, line.p), -1,
                                        "alias longer than 256 bytes");
                    goto fail;
                }
                if (add_alias(def, w))
                    goto nomem;
            }
        } else {
            st = gelos_diag_set(
                d, GELOS_ERR_FORMAT, where, lineno, 1, -1,
                "unknown statement '%s' (expected markerset, rigid_body, face or head)",
                gelos_span_show(w, shown, sizeof shown));
            goto fail;
        }
    }
    if (!ms->name) {
        st = gelos_diag_set(d, GELOS_ERR_FORMAT, where, lineno ? lineno : 1, 0, -1,
                            "no 'markerset NAME' statement");
        goto fail;
    }
    if (ms->n_face == 0) {
        st = gelos_diag_set(d, GELOS_ERR_FORMAT, where, lineno ? lineno : 1, 0, -1,
                            "the marker set defines no face marker");
        goto fail;
    }
    return GELOS_OK;
nomem:
    st = gelos_diag_set(d, GELOS_ERR_NOMEM, where, lineno, 0, -1, "out of memory");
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
