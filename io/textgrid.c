/* Praat TextGrid files (text formats).
 *
 * Praat's "text file" serialisation of a TextGrid is a sequence of values:
 * numbers, quoted strings (a quote inside doubled: "say ""hi"""), and flags
 * in angle brackets. The long format ("Save as text file") puts a label and
 * "=" before each value and index lines such as "item [1]:" between
 * groups; the short format ("Save as short text file") writes the values
 * alone, one per line. Praat's reader skips everything that is not a value,
 * so one grammar covers both (Praat manual, "TextGrid file formats"):
 *
 *   "ooTextFile"            File type    (older files: "ooTextFile short")
 *   "TextGrid"              Object class
 *   xmin xmax               the grid's time domain, seconds
 *   <exists> | <absent>     tiers?
 *   size                    number of tiers (when <exists>)
 *   then per tier:
 *     "IntervalTier" name xmin xmax n   and n times:  xmin xmax "text"
 *     "TextTier"     name xmin xmax n   and n times:  time "mark"
 *
 * Text after "!" up to the end of a line is a comment. Index brackets
 * ("[1]", "[]") are skipped as part of the labels. Praat writes UTF-8 or
 * ASCII when every character allows it and otherwise UTF-16 with a byte
 * order mark (its default "try ASCII, then UTF-16" preference); both are
 * read here. The binary format ("ooBinaryFile") is not.
 *
 * Praat requires the intervals of an interval tier to cover its domain
 * without gaps or overlaps; gelos_textgrid_validate checks that. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "gelos_text.h"
#include "gelos_textgrid.h"

#define MAX_TEXT (1u << 20)

void gelos_textgrid_init(gelos_textgrid *tg, double xmin, double xmax)
{
    memset(tg, 0, sizeof *tg);
    tg->xmin = xmin;
    tg->xmax = xmax;
}

static void tier_free(gelos_tg_tier *t)
{
    size_t i;
    for (i = 0; i < t->n; i++)
        gelos_free(t->items[i].text);
    gelos_free(t->items);
    gelos_free(t->name);
}

void gelos_textgrid_free(gelos_textgrid *tg)
{
    size_t i;
    if (!tg)
        return;
    for (i = 0; i < tg->n_tiers; i++)
        tier_free(&tg->tiers[i]);
    gelos_free(tg->tiers);
    memset(tg, 0, sizeof *tg);
}

gelos_status gelos_textgrid_add_tier(gelos_textgrid *tg, const char *name, int is_point,
                                     size_t *index)
{
    gelos_tg_tier *t;
    if (tg->n_tiers == tg->cap) {
        gelos_tg_tier *nt = gelos_grow(tg->tiers, &tg->cap, tg->cap + 1, sizeof *nt, 4);
        if (!nt)
            return GELOS_ERR_NOMEM;
        tg->tiers = nt;
    }
    t = &tg->tiers[tg->n_tiers];
    memset(t, 0, sizeof *t);
    t->name = gelos_strdup(name ? name : "");
    if (!t->name)
        return GELOS_ERR_NOMEM;
    t->is_point = is_point ? 1 : 0;
    t->xmin = tg->xmin;
    t->xmax = tg->xmax;
    if (index)
        *index = tg->n_tiers;
    tg->n_tiers++;
    return GELOS_OK;
}

/* Append an item, taking over `text` on success. */
static gelos_status tier_push(gelos_tg_tier *t, double xmin, double xmax, char *text)
{
    if (t->n == t->cap) {
        gelos_tg_item *ni = gelos_grow(t->items, &t->cap, t->cap + 1, sizeof *ni, 16);
        if (!ni)
            return GELOS_ERR_NOMEM;
        t->items = ni;
    }
    t->items[t->n].xmin = xmin;
    t->items[t->n].xmax = xmax;
    t->items[t->n].text = text;
    t->n++;
    return GELOS_OK;
}

static gelos_status add_item(gelos_textgrid *tg, size_t tier, int point, double xmin, double xmax,
                             const char *text)
{
    gelos_tg_tier *t;
    char *copy;
    gelos_status st;
    if (tier >= tg->n_tiers)
        return GELOS_ERR_INVALID;
    t = &tg->tiers[tier];
    if (t->is_point != point || !isfinite(xmin) || !isfinite(xmax))
        return GELOS_ERR_INVALID;
    if (!point && (xmin >= xmax || (t->n && t->items[t->n - 1].xmax != xmin)))
        return GELOS_ERR_INVALID;
    if (point && t->n && t->items[t->n - 1].xmin > xmin)
        return GELOS_ERR_INVALID;
    copy = gelos_strdup(text ? text : "");
    if (!copy)
        return GELOS_ERR_NOMEM;
    if ((st = tier_push(t, xmin, xmax, copy)) != GELOS_OK)
        gelos_free(copy);
    return st;
}

gelos_status gelos_textgrid_add_interval(gelos_textgrid *tg, size_t tier, double xmin, double xmax,
                                         const char *text)
{
    return add_item(tg, tier, 0, xmin, xmax, text);
}

gelos_status gelos_textgrid_add_point(gelos_textgrid *tg, size_t tier, double time,
                                      const char *text)
{
    return add_item(tg, tier, 1, time, time, text);
}

long gelos_textgrid_find_tier(const gelos_textgrid *tg, const char *name)
{
    size_t i;
    for (i = 0; i < tg->n_tiers; i++)
        if (strcmp(tg->tiers[i].name, name) == 0)
            return (long)i;
    return -1;
}

gelos_status gelos_textgrid_validate(const gelos_textgrid *tg, gelos_diag *d)
{
    size_t i, k;
    if (!isfinite(tg->xmin) || !isfinite(tg->xmax) || !(tg->xmin < tg->xmax))
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                              "time domain [%g, %g] is empty or not finite", tg->xmin, tg->xmax);
    for (i = 0; i < tg->n_tiers; i++) {
        const gelos_tg_tier *t = &tg->tiers[i];
        if (!(t->xmin < t->xmax) || t->xmin < tg->xmin || t->xmax > tg->xmax)
            return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                  "tier %zu \"%s\": domain [%g, %g] outside the grid's [%g, %g]",
                                  i + 1, t->name, t->xmin, t->xmax, tg->xmin, tg->xmax);
        if (t->is_point) {
            for (k = 0; k < t->n; k++)
                if (t->items[k].xmin < t->xmin || t->items[k].xmin > t->xmax ||
                    (k && t->items[k].xmin <= t->items[k - 1].xmin))
                    return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                          "tier %zu \"%s\": point %zu at %.17g is outside the "
                                          "tier or not after the previous one",
                                          i + 1, t->name, k + 1, t->items[k].xmin);
            continue;
        }
        if (t->n == 0)
            return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                  "interval tier %zu \"%s\" has no interval", i + 1, t->name);
        for (k = 0; k < t->n; k++) {
            const gelos_tg_item *it = &t->items[k];
            double expect = k ? t->items[k - 1].xmax : t->xmin;
            if (it->xmin != expect || !(it->xmax > it->xmin))
                return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                      "tier %zu \"%s\": interval %zu [%.17g, %.17g] should "
                                      "start at %.17g and have a positive length",
                                      i + 1, t->name, k + 1, it->xmin, it->xmax, expect);
        }
        if (t->items[t->n - 1].xmax != t->xmax)
            return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                  "tier %zu \"%s\": the last interval ends at %.17g, the tier "
                                  "at %.17g",
                                  i + 1, t->name, t->items[t->n - 1].xmax, t->xmax);
    }
    return GELOS_OK;
}

/* ---- reading --------------------------------------------------------------- */

typedef struct lexer {
    const char *base, *p, *end;
    const char *line_start;
    unsigned long line;
    const char *name;
    gelos_diag *d;
} lexer;

typedef enum { TOK_END, TOK_NUM, TOK_STR, TOK_FLAG } tok_kind;

typedef struct token {
    tok_kind kind;
    const char *p; /* start (after the opening quote for strings) */
    size_t n;      /* raw length (strings: between the quotes, "" still doubled) */
    unsigned long line, col;
} token;

static int is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

static void newline(lexer *lx, const char *after)
{
    lx->line++;
    lx->line_start = after;
}

/* Next value token, skipping labels, index brackets and comments. */
static gelos_status next_token(lexer *lx, token *t)
{
    for (;;) {
        char c;
        while (lx->p < lx->end && is_space(*lx->p)) {
            if (*lx->p == '\n')
                newline(lx, lx->p + 1);
            lx->p++;
        }
        t->line = lx->line;
        t->col = (unsigned long)(lx->p - lx->line_start) + 1;
        if (lx->p >= lx->end) {
            t->kind = TOK_END;
            t->p = lx->p;
            t->n = 0;
            return GELOS_OK;
        }
        c = *lx->p;
        if (c == '!') {
            while (lx->p < lx->end && *lx->p != '\n')
                lx->p++;
            continue;
        }
        if (c == '"') {
            const char *q = ++lx->p;
            for (;;) {
                if (lx->p >= lx->end)
                    return gelos_diag_set(lx->d, GELOS_ERR_TRUNCATED, lx->name, t->line, t->col, -1,
                                          "string not closed before the end of the file");
                if (*lx->p == '"') {
                    if (lx->p + 1 < lx->end && lx->p[1] == '"') {
                        lx->p += 2;
                        continue;
                    }
                    break;
                }
                if (*lx->p == '\n')
                    newline(lx, lx->p + 1);
                lx->p++;
            }
            t->kind = TOK_STR;
            t->p = q;
            t->n = (size_t)(lx->p - q);
            lx->p++;
            if ((size_t)t->n > MAX_TEXT)
                return gelos_diag_set(lx->d, GELOS_ERR_FORMAT, lx->name, t->line, t->col, -1,
                                      "string longer than %u bytes", MAX_TEXT);
            return GELOS_OK;
        }
        if (c == '<') {
            const char *q = lx->p;
            while (lx->p < lx->end && *lx->p != '>' && *lx->p != '\n')
                lx->p++;
            if (lx->p >= lx->end || *lx->p != '>')
                return gelos_diag_set(lx->d,
                                      lx->p >= lx->end ? GELOS_ERR_TRUNCATED : GELOS_ERR_FORMAT,
                                      lx->name, t->line, t->col, -1, "flag not closed by '>'");
            lx->p++;
            t->kind = TOK_FLAG;
            t->p = q;
            t->n = (size_t)(lx->p - q);
            return GELOS_OK;
        }
        if (c == '[') {
            while (lx->p < lx->end && *lx->p != ']' && *lx->p != '\n')
                lx->p++;
            if (lx->p < lx->end && *lx->p == ']')
                lx->p++;
            continue;
        }
        if ((c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.') {
            const char *q = lx->p;
            while (lx->p < lx->end && !is_space(*lx->p))
                lx->p++;
            t->kind = TOK_NUM;
            t->p = q;
            t->n = (size_t)(lx->p - q);
            return GELOS_OK;
        }
        /* a label word ("xmin", "=", "intervals:", "tiers?") */
        while (lx->p < lx->end && !is_space(*lx->p) && *lx->p != '"' && *lx->p != '<' &&
               *lx->p != '[' && *lx->p != '!')
            lx->p++;
    }
}

static const char *kind_name(tok_kind k)
{
    switch (k) {
    case TOK_END:
        return "the end of the file";
    case TOK_NUM:
        return "a number";
    case TOK_STR:
        return "a string";
    case TOK_FLAG:
        return "a flag";
    }
    return "?";
}

static gelos_status expect(lexer *lx, tok_kind k, const char *what, token *t)
{
    gelos_status st = next_token(lx, t);
    char shown[64];
    if (st != GELOS_OK)
        return st;
    if (t->kind == k)
        return GELOS_OK;
    if (t->kind == TOK_END)
        return gelos_diag_set(lx->d, GELOS_ERR_TRUNCATED, lx->name, t->line, t->col, -1,
                              "file ends where %s was expected", what);
    return gelos_diag_set(lx->d, GELOS_ERR_FORMAT, lx->name, t->line, t->col, -1,
                          "expected %s, found %s \"%s\"", what, kind_name(t->kind),
                          gelos_span_show(gelos_span_make(t->p, t->n), shown, sizeof shown));
}

static gelos_status read_num(lexer *lx, const char *what, double *out)
{
    token t;
    char shown[64];
    gelos_status st = expect(lx, TOK_NUM, what, &t);
    if (st != GELOS_OK)
        return st;
    if (gelos_span_to_double(gelos_span_make(t.p, t.n), out))
        return gelos_diag_set(lx->d, GELOS_ERR_FORMAT, lx->name, t.line, t.col, -1,
                              "expected %s, found \"%s\"", what,
                              gelos_span_show(gelos_span_make(t.p, t.n), shown, sizeof shown));
    return GELOS_OK;
}

static gelos_status read_count(lexer *lx, const char *what, size_t *out)
{
    token t;
    char shown[64];
    gelos_status st = expect(lx, TOK_NUM, what, &t);
    if (st != GELOS_OK)
        return st;
    if (gelos_span_to_size(gelos_span_make(t.p, t.n), out, 100000000))
        return gelos_diag_set(lx->d, GELOS_ERR_FORMAT, lx->name, t.line, t.col, -1,
                              "expected %s (a count), found \"%s\"", what,
                              gelos_span_show(gelos_span_make(t.p, t.n), shown, sizeof shown));
    return GELOS_OK;
}

/* A string token's text with "" undoubled, in a fresh buffer. */
static char *str_dup(const token *t)
{
    char *s = gelos_malloc(t->n + 1);
    size_t i, k = 0;
    if (!s)
        return NULL;
    for (i = 0; i < t->n; i++) {
        s[k++] = t->p[i];
        if (t->p[i] == '"' && i + 1 < t->n && t->p[i + 1] == '"')
            i++;
    }
    s[k] = 0;
    return s;
}

static int str_is(const token *t, const char *lit)
{
    return t->n == strlen(lit) && memcmp(t->p, lit, t->n) == 0;
}

/* Append the UTF-8 encoding of code point u. */
static size_t put_utf8(unsigned char *o, unsigned long u)
{
    if (u < 0x80) {
        o[0] = (unsigned char)u;
        return 1;
    }
    if (u < 0x800) {
        o[0] = (unsigned char)(0xC0 | (u >> 6));
        o[1] = (unsigned char)(0x80 | (u & 0x3F));
        return 2;
    }
    if (u < 0x10000) {
        o[0] = (unsigned char)(0xE0 | (u >> 12));
        o[1] = (unsigned char)(0x80 | ((u >> 6) & 0x3F));
        o[2] = (unsigned char)(0x80 | (u & 0x3F));
        return 3;
    }
    o[0] = (unsigned char)(0xF0 | (u >> 18));
    o[1] = (unsigned char)(0x80 | ((u >> 12) & 0x3F));
    o[2] = (unsigned char)(0x80 | ((u >> 6) & 0x3F));
    o[3] = (unsigned char)(0x80 | (u & 0x3F));
    return 4;
}

/* UTF-16 (after its BOM) to UTF-8; unpaired surrogates become U+FFFD. */
static gelos_status utf16_to_utf8(const unsigned char *b, size_t n, int big, char **out,
                                  size_t *out_n)
{
    size_t cap, i, k = 0;
    unsigned char *o;
    if (gelos_mul_overflow(n / 2 + 1, 3, &cap))
        return GELOS_ERR_OVERFLOW;
    o = gelos_malloc(cap);
    if (!o)
        return GELOS_ERR_NOMEM;
    for (i = 0; i + 1 < n; i += 2) {
        unsigned long u =
            big ? ((unsigned long)b[i] << 8 | b[i + 1]) : ((unsigned long)b[i + 1] << 8 | b[i]);
        if (u >= 0xD800 && u <= 0xDBFF && i + 3 < n) {
            unsigned long lo = big ? ((unsigned long)b[i + 2] << 8 | b[i + 3])
                                   : ((unsigned long)b[i + 3] << 8 | b[i + 2]);
            if (lo >= 0xDC00 && lo <= 0xDFFF) {
                u = 0x10000 + ((u - 0xD800) << 10) + (lo - 0xDC00);
                i += 2;
            } else {
                u = 0xFFFD;
            }
        } else if (u >= 0xD800 && u <= 0xDFFF) {
            u = 0xFFFD;
        }
        k += put_utf8(o + k, u);
    }
    *out = (char *)o;
    *out_n = k;
    return GELOS_OK;
}

static gelos_status parse(lexer *lx, gelos_textgrid *tg)
{
    token t;
    size_t n_tiers = 0, i, k;
    double xmin, xmax;
    gelos_status st;

    if ((st = expect(lx, TOK_STR, "the file type \"ooTextFile\"", &t)) != GELOS_OK)
        return st;
    if (t.n < 10 || memcmp(t.p, "ooTextFile", 10) != 0)
        return gelos_diag_set(lx->d, GELOS_ERR_FORMAT, lx->name, t.line, t.col, -1,
                              "file type is not \"ooTextFile\"");
    if ((st = expect(lx, TOK_STR, "the object class \"TextGrid\"", &t)) != GELOS_OK)
        return st;
    if (!str_is(&t, "TextGrid"))
        return gelos_diag_set(lx->d, GELOS_ERR_FORMAT, lx->name, t.line, t.col, -1,
                              "object class is not \"TextGrid\"");
    if ((st = read_num(lx, "the grid's xmin", &xmin)) ||
        (st = read_num(lx, "the grid's xmax", &xmax)))
        return st;
    gelos_textgrid_init(tg, xmin, xmax);
    if ((st = expect(lx, TOK_FLAG, "<exists> or <absent>", &t)) != GELOS_OK)
        return st;
    if (t.n == 8 && memcmp(t.p, "<exists>", 8) == 0) {
        if ((st = read_count(lx, "the number of tiers", &n_tiers)) != GELOS_OK)
            return st;
    } else if (!(t.n == 8 && memcmp(t.p, "<absent>", 8) == 0)) {
        return gelos_diag_set(lx->d, GELOS_ERR_FORMAT, lx->name, t.line, t.col, -1,
                              "expected <exists> or <absent>");
    }
    for (i = 0; i < n_tiers; i++) {
        token cls, nm;
        int point;
        size_t n_items, idx;
        char *name;
        gelos_tg_tier *tier;
        if ((st = expect(lx, TOK_STR, "a tier class", &cls)) != GELOS_OK)
            return st;
        if (str_is(&cls, "IntervalTier"))
            point = 0;
        else if (str_is(&cls, "TextTier"))
            point = 1;
        else
            return gelos_diag_set(lx->d, GELOS_ERR_FORMAT, lx->name, cls.line, cls.col, -1,
                                  "tier %zu: class is neither \"IntervalTier\" nor \"TextTier\"",
                                  i + 1);
        if ((st = expect(lx, TOK_STR, "a tier name", &nm)) != GELOS_OK)
            return st;
        if (!(name = str_dup(&nm)))
            return gelos_diag_set(lx->d, GELOS_ERR_NOMEM, lx->name, 0, 0, -1, "out of memory");
        st = gelos_textgrid_add_tier(tg, name, point, &idx);
        gelos_free(name);
        if (st != GELOS_OK)
            return gelos_diag_set(lx->d, st, lx->name, 0, 0, -1, "out of memory");
        tier = &tg->tiers[idx];
        if ((st = read_num(lx, "the tier's xmin", &tier->xmin)) ||
            (st = read_num(lx, "the tier's xmax", &tier->xmax)) ||
            (st = read_count(lx, point ? "the number of points" : "the number of intervals",
                             &n_items)))
            return st;
        for (k = 0; k < n_items; k++) {
            double a, b;
            char *text;
            if ((st = read_num(lx, point ? "a point's time" : "an interval's xmin", &a)) !=
                GELOS_OK)
                return st;
            b = a;
            if (!point && (st = read_num(lx, "an interval's xmax", &b)) != GELOS_OK)
                return st;
            if ((st = expect(lx, TOK_STR, point ? "a point's mark" : "an interval's text", &t)))
                return st;
            if (!(text = str_dup(&t)))
                return gelos_diag_set(lx->d, GELOS_ERR_NOMEM, lx->name, 0, 0, -1, "out of memory");
            if ((st = tier_push(tier, a, b, text)) != GELOS_OK) {
                gelos_free(text);
                return gelos_diag_set(lx->d, st, lx->name, 0, 0, -1, "out of memory");
            }
        }
    }
    if ((st = next_token(lx, &t)) != GELOS_OK)
        return st;
    if (t.kind != TOK_END)
        gelos_diag_warn(lx->d, "%s:%lu:%lu: values after the last tier ignored", lx->name, t.line,
                        t.col);
    return GELOS_OK;
}

gelos_status gelos_textgrid_read_src(gelos_src *s, gelos_textgrid *tg, gelos_diag *d)
{
    uint64_t size = gelos_src_size(s);
    unsigned char *raw = NULL;
    char *text = NULL;
    size_t n, tn;
    const char *name = gelos_src_name(s);
    lexer lx;
    gelos_status st;

    memset(tg, 0, sizeof *tg);
    if (size > (uint64_t)1 << 31)
        return gelos_diag_set(d, GELOS_ERR_RANGE, name, 0, 0, -1, "file larger than 2 GiB");
    n = (size_t)size;
    raw = gelos_malloc(n ? n : 1);
    if (!raw)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, name, 0, 0, -1, "out of memory");
    if (gelos_src_read(s, raw, n) != n) {
        st =
            gelos_diag_set(d, GELOS_ERR_IO, name, 0, 0, (long long)gelos_src_tell(s), "read error");
        goto fail;
    }
    if (n >= 12 && memcmp(raw, "ooBinaryFile", 12) == 0) {
        st = gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, name, 0, 0, 0,
                            "Praat binary file: save it from Praat as a text file");
        goto fail;
    }
    if (n >= 2 && ((raw[0] == 0xFE && raw[1] == 0xFF) || (raw[0] == 0xFF && raw[1] == 0xFE))) {
        if ((st = utf16_to_utf8(raw + 2, n - 2, raw[0] == 0xFE, &text, &tn)) != GELOS_OK) {
            gelos_diag_set(d, st, name, 0, 0, -1, "out of memory converting UTF-16");
            goto fail;
        }
    } else {
        size_t off = (n >= 3 && raw[0] == 0xEF && raw[1] == 0xBB && raw[2] == 0xBF) ? 3 : 0;
        text = (char *)raw;
        raw = NULL;
        memmove(text, text + off, n - off);
        tn = n - off;
    }
    lx.base = lx.p = lx.line_start = text;
    lx.end = text + tn;
    lx.line = 1;
    lx.name = name;
    lx.d = d;
    if ((st = parse(&lx, tg)) != GELOS_OK)
        goto fail;
    if ((st = gelos_textgrid_validate(tg, d)) != GELOS_OK) {
        gelos_diag_prefix(d, "%s: ", name);
        if (d)
            snprintf(d->path, sizeof d->path, "%s", name);
        st = GELOS_ERR_FORMAT;
        if (d)
            d->status = st;
        goto fail;
    }
    gelos_free(raw);
    gelos_free(text);
    return GELOS_OK;
fail:
    gelos_free(raw);
    gelos_free(text);
    gelos_textgrid_free(tg);
    return st;
}

gelos_status gelos_textgrid_read_path(const char *path, gelos_textgrid *tg, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    memset(tg, 0, sizeof *tg);
    if ((st = gelos_src_open_path(&s, path, d)) != GELOS_OK)
        return st;
    st = gelos_textgrid_read_src(s, tg, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_textgrid_read_file(FILE *f, const char *name, gelos_textgrid *tg, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    memset(tg, 0, sizeof *tg);
    if ((st = gelos_src_open_file(&s, f, name, d)) != GELOS_OK)
        return st;
    st = gelos_textgrid_read_src(s, tg, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_textgrid_read_mem(const void *data, size_t n, const char *name,
                                     gelos_textgrid *tg, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    memset(tg, 0, sizeof *tg);
    if ((st = gelos_src_open_mem(&s, data, n, name, d)) != GELOS_OK)
        return st;
    st = gelos_textgrid_read_src(s, tg, d);
    gelos_src_close(s);
    return st;
}

/* ---- writing --------------------------------------------------------------- */

/* Shortest %g form that reads back to the same double, '.' whatever the
 * locale. */
static void fmt_num(char *buf, size_t n, double v)
{
    gelos_fmt_double(buf, n, v);
}

static void put_str(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"')
            fputc('"', f);
        fputc(*s, f);
    }
    fputc('"', f);
}

gelos_status gelos_textgrid_write_file(FILE *f, const gelos_textgrid *tg, gelos_diag *d)
{
    char a[40], b[40];
    size_t i, k;
    gelos_status st = gelos_textgrid_validate(tg, d);
    if (st != GELOS_OK)
        return st;
    fmt_num(a, sizeof a, tg->xmin);
    fmt_num(b, sizeof b, tg->xmax);
    fprintf(f, "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n");
    fprintf(f, "xmin = %s \nxmax = %s \n", a, b);
    if (tg->n_tiers == 0) {
        fprintf(f, "tiers? <absent> \n");
    } else {
        fprintf(f, "tiers? <exists> \nsize = %zu \nitem []: \n", tg->n_tiers);
    }
    for (i = 0; i < tg->n_tiers; i++) {
        const gelos_tg_tier *t = &tg->tiers[i];
        fmt_num(a, sizeof a, t->xmin);
        fmt_num(b, sizeof b, t->xmax);
        fprintf(f, "    item [%zu]:\n        class = \"%s\" \n        name = ", i + 1,
                t->is_point ? "TextTier" : "IntervalTier");
        put_str(f, t->name);
        fprintf(f, " \n        xmin = %s \n        xmax = %s \n", a, b);
        fprintf(f, "        %s: size = %zu \n", t->is_point ? "points" : "intervals", t->n);
        for (k = 0; k < t->n; k++) {
            const gelos_tg_item *it = &t->items[k];
            fmt_num(a, sizeof a, it->xmin);
            if (t->is_point) {
                fprintf(f, "        points [%zu]:\n            number = %s \n            mark = ",
                        k + 1, a);
            } else {
                fmt_num(b, sizeof b, it->xmax);
                fprintf(f,
                        "        intervals [%zu]:\n            xmin = %s \n            xmax = %s "
                        "\n            text = ",
                        k + 1, a, b);
            }
            put_str(f, it->text);
            fputs(" \n", f);
        }
    }
    if (ferror(f))
        return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "write error");
    return GELOS_OK;
}

static gelos_status write_cb(FILE *f, const void *ctx, gelos_diag *d)
{
    return gelos_textgrid_write_file(f, ctx, d);
}

gelos_status gelos_textgrid_write_path(const char *path, const gelos_textgrid *tg, gelos_diag *d)
{
    return gelos_write_atomic(path, write_cb, tg, d);
}
