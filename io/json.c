/* JSON (RFC 8259): a streaming writer for manifests and reports, and a
 * reader that gives a document as a tree.
 *
 * The writer escapes '"', '\\', LF, CR and TAB by name and the other
 * control characters as \u00XX; other bytes, invalid UTF-8 included, are
 * passed through unchanged (gelos only writes names it read or made).
 *
 * The reader takes RFC 8259 and nothing else:
 *
 *   text    = ws value ws                  (a UTF-8 BOM before it is skipped)
 *   value   = object / array / string / number / "true" / "false" / "null"
 *   object  = "{" ws [ member *( ws "," ws member ) ] ws "}"
 *   member  = string ws ":" ws value
 *   array   = "[" ws [ value *( ws "," ws value ) ] ws "]"
 *   number  = [ "-" ] ( "0" / %x31-39 *DIGIT ) [ "." 1*DIGIT ] [ exp ]
 *   exp     = ( "e" / "E" ) [ "+" / "-" ] 1*DIGIT
 *   string  = %x22 *( escape / UTF-8 from U+0020, but not '"' or '\\' ) %x22
 *   escape  = "\\" ( %x22 / "\\" / "/" / "b" / "f" / "n" / "r" / "t" / "u" 4HEXDIG )
 *   ws      = *( %x20 / %x09 / %x0A / %x0D )
 *
 * UTF-8 is checked against RFC 3629 (no overlong forms, no surrogates, nothing
 * above U+10FFFF). Lines are counted at LF (CRLF is one line break); columns
 * are bytes from the start of the line, the BOM not counted. Numbers are kept
 * as their source text as well as converted with strtod in the C locale
 * (whatever the host program set), so what was read
 * is written back unchanged. gelos's own limits: a key may not hold U+0000
 * (keys are NUL-terminated), and nesting stops at GELOS_JSON_MAX_DEPTH - 1
 * levels so that the writer can write every tree read. Duplicate keys are
 * refused rather than resolved (RFC 8259 4 leaves them undefined).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_json.h"
#include "gelos_text.h"

void gelos_json_init(gelos_json *j, FILE *f, int pretty)
{
    memset(j, 0, sizeof *j);
    j->f = f;
    j->pretty = pretty;
}

static void put_indent(gelos_json *j)
{
    int i;
    if (!j->pretty)
        return;
    fputc('\n', j->f);
    for (i = 0; i < j->depth; i++)
        fputs("  ", j->f);
}

/* n bytes of s as a JSON string (an embedded NUL becomes \u0000). */
static void put_string_n(gelos_json *j, const char *s, size_t n)
{
    const unsigned char *p = (const unsigned char *)s, *end = p + n;
    fputc('"', j->f);
    for (; p < end; p++) {
        switch (*p) {
        case '"':
            fputs("\\\"", j->f);
            break;
        case '\\':
            fputs("\\\\", j->f);
            break;
        case '\n':
            fputs("\\n", j->f);
            break;
        case '\r':
            fputs("\\r", j->f);
            break;
        case '\t':
            fputs("\\t", j->f);
            break;
        default:
            if (*p < 0x20)
                fprintf(j->f, "\\u%04x", *p);
            else
                fputc(*p, j->f);
        }
    }
    fputc('"', j->f);
}

static void put_string(gelos_json *j, const char *s)
{
    put_string_n(j, s, strlen(s));
}

/* Separator, indentation and key before a value. */
static void begin_value(gelos_json *j, const char *key)
{
    if (j->depth > 0) {
        if (j->n_items[j->depth])
            fputc(',', j->f);
        j->n_items[j->depth] = 1;
        put_indent(j);
    }
    if (key) {
        put_string(j, key);
        fputs(j->pretty ? ": " : ":", j->f);
    }
}

static void open_(gelos_json *j, const char *key, char c)
{
    begin_value(j, key);
    fputc(c, j->f);
    if (j->depth + 1 >= GELOS_JSON_MAX_DEPTH) {
        j->err = 1;
        return;
    }
    j->depth++;
    j->n_items[j->depth] = 0;
}

static void close_(gelos_json *j, char c)
{
    int had = j->n_items[j->depth];
    if (j->depth == 0) {
        j->err = 1;
        return;
    }
    j->depth--;
    if (had)
        put_indent(j);
    fputc(c, j->f);
    if (j->depth == 0 && j->pretty)
        fputc('\n', j->f);
}

void gelos_json_begin_object(gelos_json *j, const char *key)
{
    open_(j, key, '{');
}
void gelos_json_end_object(gelos_json *j)
{
    close_(j, '}');
}
void gelos_json_begin_array(gelos_json *j, const char *key)
{
    open_(j, key, '[');
}
void gelos_json_end_array(gelos_json *j)
{
    close_(j, ']');
}

void gelos_json_str(gelos_json *j, const char *key, const char *value)
{
    begin_value(j, key);
    if (value)
        put_string(j, value);
    else
        fputs("null", j->f);
}

void gelos_json_numf(gelos_json *j, const char *key, double value, int digits)
{
    begin_value(j, key);
    if (!isfinite(value))
        fputs("null", j->f);
    else {
        /* a whole number below 1e15 has at most 15 digits, which %.17g
         * writes in full, as "%.0f" would */
        char buf[GELOS_FMT_DOUBLE_MAX];
        if (value == floor(value) && fabs(value) < 1e15)
            digits = 17;
        gelos_fmt_double_g(buf, sizeof buf, value, digits);
        fputs(buf, j->f);
    }
}

void gelos_json_num(gelos_json *j, const char *key, double value)
{
    gelos_json_numf(j, key, value, 17);
}

void gelos_json_int(gelos_json *j, const char *key, long long value)
{
    begin_value(j, key);
    fprintf(j->f, "%lld", value);
}

/* A number's text as it was read (already checked against the grammar). */
static void put_raw_number(gelos_json *j, const char *key, const char *text)
{
    begin_value(j, key);
    fputs(text, j->f);
}

void gelos_json_bool(gelos_json *j, const char *key, int value)
{
    begin_value(j, key);
    fputs(value ? "true" : "false", j->f);
}

void gelos_json_null(gelos_json *j, const char *key)
{
    begin_value(j, key);
    fputs("null", j->f);
}

gelos_status gelos_json_commit(gelos_json *j, gelos_afile *af, const char *path, const char *what,
                               gelos_diag *d)
{
    gelos_status st = gelos_json_finish(j);
    if (st) {
        gelos_afile_abort(af);
        return gelos_diag_set(d, st, path, 0, 0, -1, "cannot write %s", what);
    }
    return gelos_afile_commit(af, d);
}

gelos_status gelos_json_finish(gelos_json *j)
{
    if (j->err || j->depth != 0)
        return GELOS_ERR_INVALID;
    if (fflush(j->f) != 0 || ferror(j->f))
        return GELOS_ERR_IO;
    return GELOS_OK;
}

/* ---- reading ---------------------------------------------------------------- */

typedef struct parser {
    const unsigned char *base, *p, *end;
    const unsigned char *line_start;
    unsigned long line;
    long long origin; /* offset of base in the source */
    const char *name;
    gelos_diag *d;
    unsigned char *buf; /* the string being decoded */
    size_t len, cap;
} parser;

static unsigned long column_of(const parser *ps, const unsigned char *at)
{
    return (unsigned long)(at - ps->line_start) + 1;
}

/* A GELOS_ERR_FORMAT at `at`, which is always on the current line: errors
 * are found inside one token or right after whitespace. */
static gelos_status fail_at(parser *ps, const unsigned char *at, const char *fmt, ...)
    GELOS_PRINTF(3, 4);
static gelos_status fail_at(parser *ps, const unsigned char *at, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    gelos_diag_vset(ps->d, GELOS_ERR_FORMAT, ps->name, ps->line, column_of(ps, at),
                    ps->origin + (long long)(at - ps->base), fmt, ap);
    va_end(ap);
    return GELOS_ERR_FORMAT;
}

static gelos_status no_memory(parser *ps)
{
    return gelos_diag_set(ps->d, GELOS_ERR_NOMEM, ps->name, ps->line, column_of(ps, ps->p),
                          ps->origin + (long long)(ps->p - ps->base), "out of memory reading JSON");
}

/* Length of the well-formed UTF-8 sequence at p (RFC 3629, section 4), 0 if
 * there is none. */
static size_t utf8_seq(const unsigned char *p, const unsigned char *end)
{
    size_t left = (size_t)(end - p), n, k;
    unsigned char lo = 0x80, hi = 0xBF;
    if (left == 0 || p[0] < 0x80)
        return left ? 1 : 0;
    if (p[0] < 0xC2 || p[0] > 0xF4)
        return 0;
    if (p[0] < 0xE0) {
        n = 2;
    } else if (p[0] < 0xF0) {
        n = 3;
        if (p[0] == 0xE0)
            lo = 0xA0; /* overlong below U+0800 */
        else if (p[0] == 0xED)
            hi = 0x9F; /* U+D800..U+DFFF */
    } else {
        n = 4;
        if (p[0] == 0xF0)
            lo = 0x90; /* overlong below U+10000 */
        else if (p[0] == 0xF4)
            hi = 0x8F; /* above U+10FFFF */
    }
    if (left < n || p[1] < lo || p[1] > hi)
        return 0;
    for (k = 2; k < n; k++)
        if ((p[k] & 0xC0) != 0x80)
            return 0;
    return n;
}

static int is_digit(unsigned char c)
{
    return c >= '0' && c <= '9';
}

static int is_alnum(unsigned char c)
{
    return is_digit(c) || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
}

/* What stands at `at`, for "found ...": a word, a character or a byte. */
static const char *found(const parser *ps, const unsigned char *at, char *buf, size_t n)
{
    size_t k;
    if (at >= ps->end)
        return "the end of the input";
    if (*at < 0x20 || *at == 0x7F) {
        snprintf(buf, n, "the control character U+%04X", (unsigned)*at);
    } else if (is_alnum(*at) && !is_digit(*at)) {
        /* a misspelt literal or a bare word (NaN, Infinity, undefined) */
        for (k = 0; at + k < ps->end && k < 24 && is_alnum(at[k]); k++)
            ;
        snprintf(buf, n, "'%.*s%s'", (int)k, (const char *)at,
                 at + k < ps->end && is_alnum(at[k]) ? "..." : "");
    } else if ((k = utf8_seq(at, ps->end)) != 0) {
        snprintf(buf, n, "'%.*s'", (int)k, (const char *)at);
    } else {
        snprintf(buf, n, "the byte 0x%02X, which is not UTF-8", (unsigned)*at);
    }
    return buf;
}

static void skip_ws(parser *ps)
{
    while (ps->p < ps->end) {
        unsigned char c = *ps->p;
        if (c == '\n') {
            ps->line++;
            ps->line_start = ps->p + 1;
        } else if (c != ' ' && c != '\t' && c != '\r') {
            break;
        }
        ps->p++;
    }
}

static int buf_put(parser *ps, const void *s, size_t n)
{
    if (n > ps->cap - ps->len) {
        size_t cap = ps->cap ? ps->cap : 64;
        unsigned char *nb;
        while (cap - ps->len < n) {
            if (cap > SIZE_MAX / 2)
                return -1;
            cap *= 2;
        }
        nb = gelos_reallocarray(ps->buf, cap, 1);
        if (!nb)
            return -1;
        ps->buf = nb;
        ps->cap = cap;
    }
    if (n)
        memcpy(ps->buf + ps->len, s, n);
    ps->len += n;
    return 0;
}

/* Four hex digits at p into *out. */
static gelos_status hex4(parser *ps, const unsigned char *p, unsigned long *out)
{
    char shown[64];
    unsigned long x = 0;
    int i;
    for (i = 0; i < 4; i++) {
        unsigned char c = p + i < ps->end ? p[i] : 0;
        unsigned v;
        if (is_digit(c))
            v = (unsigned)(c - '0');
        else if (c >= 'a' && c <= 'f')
            v = (unsigned)(c - 'a' + 10);
        else if (c >= 'A' && c <= 'F')
            v = (unsigned)(c - 'A' + 10);
        else
            return fail_at(ps, p + i, "expected 4 hex digits after \\u, found %s",
                           found(ps, p + i, shown, sizeof shown));
        x = x * 16 + v;
    }
    *out = x;
    return GELOS_OK;
}

/* The escape at ps->p (a backslash) appended to the buffer, UTF-8 encoded. */
static gelos_status parse_escape(parser *ps, int in_key)
{
    const unsigned char *esc = ps->p;
    unsigned char out[4];
    size_t n = 1;
    unsigned long cp = 0, lo = 0;
    char shown[64];
    gelos_status st;

    switch (esc + 1 < ps->end ? esc[1] : 0) {
    case '"':
    case '\\':
    case '/':
        out[0] = esc[1];
        break;
    case 'b':
        out[0] = '\b';
        break;
    case 'f':
        out[0] = '\f';
        break;
    case 'n':
        out[0] = '\n';
        break;
    case 'r':
        out[0] = '\r';
        break;
    case 't':
        out[0] = '\t';
        break;
    case 'u':
        if ((st = hex4(ps, esc + 2, &cp)) != GELOS_OK)
            return st;
        ps->p = esc + 6;
        if (cp >= 0xDC00 && cp <= 0xDFFF)
            return fail_at(ps, esc,
                           "expected a high surrogate (\\uD800-\\uDBFF) before the low "
                           "surrogate \\u%04lX, found the low surrogate alone",
                           cp);
        if (cp >= 0xD800 && cp <= 0xDBFF) {
            if (ps->end - ps->p < 2 || ps->p[0] != '\\' || ps->p[1] != 'u')
                return fail_at(ps, esc,
                               "expected a low surrogate (\\uDC00-\\uDFFF) after the high "
                               "surrogate \\u%04lX, found %s",
                               cp, found(ps, ps->p, shown, sizeof shown));
            if ((st = hex4(ps, ps->p + 2, &lo)) != GELOS_OK)
                return st;
            if (lo < 0xDC00 || lo > 0xDFFF)
                return fail_at(ps, esc,
                               "expected a low surrogate (\\uDC00-\\uDFFF) after the high "
                               "surrogate \\u%04lX, found \\u%04lX",
                               cp, lo);
            ps->p += 6;
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
        }
        if (cp == 0 && in_key)
            return fail_at(ps, esc,
                           "expected a key without U+0000 (gelos keeps keys "
                           "NUL-terminated), found \\u0000");
        if (cp < 0x80) {
            out[0] = (unsigned char)cp;
        } else if (cp < 0x800) {
            out[0] = (unsigned char)(0xC0 | (cp >> 6));
            out[1] = (unsigned char)(0x80 | (cp & 0x3F));
            n = 2;
        } else if (cp < 0x10000) {
            out[0] = (unsigned char)(0xE0 | (cp >> 12));
            out[1] = (unsigned char)(0x80 | ((cp >> 6) & 0x3F));
            out[2] = (unsigned char)(0x80 | (cp & 0x3F));
            n = 3;
        } else {
            out[0] = (unsigned char)(0xF0 | (cp >> 18));
            out[1] = (unsigned char)(0x80 | ((cp >> 12) & 0x3F));
            out[2] = (unsigned char)(0x80 | ((cp >> 6) & 0x3F));
            out[3] = (unsigned char)(0x80 | (cp & 0x3F));
            n = 4;
        }
        if (buf_put(ps, out, n))
            return no_memory(ps);
        return GELOS_OK;
    default:
        return fail_at(ps, esc + 1,
                       "expected an escape (\\\" \\\\ \\/ \\b \\f \\n \\r \\t or \\uXXXX) after "
                       "'\\', found %s",
                       found(ps, esc + 1, shown, sizeof shown));
    }
    ps->p = esc + 2;
    if (buf_put(ps, out, n))
        return no_memory(ps);
    return GELOS_OK;
}

/* The string at ps->p (its opening quote) decoded into a fresh
 * NUL-terminated block *out of *out_len bytes. */
static gelos_status parse_string(parser *ps, char **out, size_t *out_len, int in_key)
{
    unsigned long line = ps->line, col = column_of(ps, ps->p);
    char shown[64];
    char *s;
    gelos_status st;

    ps->len = 0;
    ps->p++;
    for (;;) {
        const unsigned char *run = ps->p;
        unsigned char c;
        while (ps->p < ps->end) {
            size_t k;
            c = *ps->p;
            if (c < 0x80) {
                if (c < 0x20 || c == '"' || c == '\\')
                    break;
                ps->p++;
            } else if ((k = utf8_seq(ps->p, ps->end)) != 0) {
                ps->p += k;
            } else {
                break;
            }
        }
        if (buf_put(ps, run, (size_t)(ps->p - run)))
            return no_memory(ps);
        if (ps->p >= ps->end)
            return fail_at(ps, ps->p,
                           "expected '\"' to close the string opened at %lu:%lu, found the end "
                           "of the input",
                           line, col);
        c = *ps->p;
        if (c == '"')
            break;
        if (c == '\\') {
            if ((st = parse_escape(ps, in_key)) != GELOS_OK)
                return st;
            continue;
        }
        if (c < 0x20)
            return fail_at(ps, ps->p,
                           "expected a character or an escape in the string opened at %lu:%lu, "
                           "found the control character U+%04X (it must be escaped)",
                           line, col, (unsigned)c);
        return fail_at(ps, ps->p, "expected UTF-8 text in the string opened at %lu:%lu, found %s",
                       line, col, found(ps, ps->p, shown, sizeof shown));
    }
    ps->p++;
    s = gelos_malloc(ps->len + 1);
    if (!s)
        return no_memory(ps);
    if (ps->len)
        memcpy(s, ps->buf, ps->len);
    s[ps->len] = '\0';
    *out = s;
    *out_len = ps->len;
    return GELOS_OK;
}

static gelos_status parse_number(parser *ps, gelos_jvalue *v)
{
    const unsigned char *start = ps->p, *p = ps->p, *end = ps->end;
    char shown[64];
    char *text;
    size_t n;
    double x;

    if (*p == '-')
        p++;
    if (p >= end || !is_digit(*p))
        return fail_at(ps, p, "expected a digit after '-', found %s",
                       found(ps, p, shown, sizeof shown));
    if (*p == '0') {
        p++;
        if (p < end && is_digit(*p))
            return fail_at(ps, p,
                           "expected '.', 'e' or the end of the number after its leading 0, "
                           "found '%c' (JSON numbers have no leading zeros)",
                           *p);
    } else {
        while (p < end && is_digit(*p))
            p++;
    }
    if (p < end && *p == '.') {
        p++;
        if (p >= end || !is_digit(*p))
            return fail_at(ps, p, "expected a digit after the decimal point, found %s",
                           found(ps, p, shown, sizeof shown));
        while (p < end && is_digit(*p))
            p++;
    }
    if (p < end && (*p == 'e' || *p == 'E')) {
        p++;
        if (p < end && (*p == '+' || *p == '-'))
            p++;
        if (p >= end || !is_digit(*p))
            return fail_at(ps, p, "expected a digit in the exponent, found %s",
                           found(ps, p, shown, sizeof shown));
        while (p < end && is_digit(*p))
            p++;
    }
    n = (size_t)(p - start);
    text = gelos_malloc(n + 1);
    if (!text)
        return no_memory(ps);
    memcpy(text, start, n);
    text[n] = '\0';
    /* the text is a JSON number, which strtod reads whole in the C locale;
     * JSON allows any number of digits, hence not gelos_span_to_double */
    x = gelos_strtod_c(text, NULL);
    if (isinf(x)) {
        fail_at(ps, start, "number out of range: %.40s%s is beyond the largest double (%s1.8e308)",
                text, n > 40 ? "..." : "", text[0] == '-' ? "-" : "");
        gelos_free(text);
        return GELOS_ERR_FORMAT;
    }
    v->type = GELOS_JSON_NUMBER;
    v->num = x;
    v->text = text;
    ps->p = p;
    return GELOS_OK;
}

/* Room for one more member of a container being read; the capacity
 * doubles and is kept in *cap while the container is open. */
static int room_for_one(gelos_jvalue *v, size_t *cap)
{
    size_t nc;
    gelos_jvalue *items;
    if (v->n < *cap)
        return 0;
    if (*cap > SIZE_MAX / 2 / sizeof *items)
        return -1;
    nc = *cap ? *cap * 2 : 4;
    items = gelos_reallocarray(v->items, nc, sizeof *items);
    if (!items)
        return -1;
    v->items = items;
    if (v->type == GELOS_JSON_OBJECT) {
        char **keys = gelos_reallocarray(v->keys, nc, sizeof *keys);
        if (!keys)
            return -1;
        v->keys = keys;
    }
    *cap = nc;
    return 0;
}

/* Duplicate-key check: a linear scan for small objects, beyond that an
 * open-addressing table of key indexes + 1 (0 = empty), so that an object
 * of many members is not quadratic. */
#define KEYS_SCANNED 8

typedef struct keyset {
    size_t *slot;
    size_t cap; /* a power of two, or 0 */
} keyset;

static size_t key_hash(const char *s)
{
    uint64_t h = 0xcbf29ce484222325ull; /* FNV-1a */
    for (; *s; s++)
        h = (h ^ (unsigned char)*s) * 0x100000001b3ull;
    return (size_t)(h ^ (h >> 32));
}

/* Place index i of obj's keys in the table (known absent). */
static void keyset_place(keyset *ks, const gelos_jvalue *obj, size_t i)
{
    size_t at = key_hash(obj->keys[i]) & (ks->cap - 1);
    while (ks->slot[at])
        at = (at + 1) & (ks->cap - 1);
    ks->slot[at] = i + 1;
}

/* 1 when `key` is among obj's n keys, else 0 (and, past the linear scan,
 * obj->n recorded as its index: the caller stores it there next); -1 when
 * out of memory. */
static int keyset_seen(keyset *ks, const gelos_jvalue *obj, const char *key)
{
    size_t i, at;
    if (obj->n < KEYS_SCANNED) {
        for (i = 0; i < obj->n; i++)
            if (strcmp(obj->keys[i], key) == 0)
                return 1;
        return 0;
    }
    if (ks->cap / 2 < obj->n + 1) {
        size_t cap = ks->cap ? ks->cap : 16;
        while (cap / 2 < obj->n + 1) {
            if (cap > SIZE_MAX / 2 / sizeof *ks->slot)
                return -1;
            cap *= 2;
        }
        gelos_free(ks->slot);
        ks->slot = gelos_calloc(cap, sizeof *ks->slot);
        ks->cap = ks->slot ? cap : 0;
        if (!ks->slot)
            return -1;
        for (i = 0; i < obj->n; i++)
            keyset_place(ks, obj, i);
    }
    for (at = key_hash(key) & (ks->cap - 1); ks->slot[at]; at = (at + 1) & (ks->cap - 1))
        if (strcmp(obj->keys[ks->slot[at] - 1], key) == 0)
            return 1;
    ks->slot[at] = obj->n + 1;
    return 0;
}

/* A key for a diagnostic: control bytes as \xNN, cut at a character
 * boundary with "..." when long. */
static const char *show_key(const char *key, char *buf, size_t n)
{
    size_t o = 0;
    const unsigned char *p = (const unsigned char *)key;
    for (; *p && o + 8 < n; p++) {
        if (*p < 0x20 || *p == 0x7F)
            o += (size_t)snprintf(buf + o, n - o, "\\x%02X", (unsigned)*p);
        else
            buf[o++] = (char)*p;
    }
    if (*p) {
        while (o > 0 && ((unsigned char)buf[o - 1] & 0xC0) == 0x80)
            o--;
        if (o > 0 && (unsigned char)buf[o - 1] >= 0xC0)
            o--;
        memcpy(buf + o, "...", 3);
        o += 3;
    }
    buf[o] = '\0';
    return buf;
}

static gelos_status parse_value(parser *ps, gelos_jvalue *v, int depth);

static gelos_status parse_array(parser *ps, gelos_jvalue *v, int depth)
{
    unsigned long line = ps->line, col = column_of(ps, ps->p);
    size_t cap = 0;
    char shown[64];
    gelos_status st;

    v->type = GELOS_JSON_ARRAY;
    ps->p++;
    skip_ws(ps);
    if (ps->p < ps->end && *ps->p == ']') {
        ps->p++;
        return GELOS_OK;
    }
    for (;;) {
        if (room_for_one(v, &cap)) {
            st = no_memory(ps);
            goto fail;
        }
        memset(&v->items[v->n], 0, sizeof v->items[0]);
        v->n++;
        if ((st = parse_value(ps, &v->items[v->n - 1], depth)) != GELOS_OK)
            goto fail;
        skip_ws(ps);
        if (ps->p < ps->end && *ps->p == ']') {
            ps->p++;
            return GELOS_OK;
        }
        if (ps->p >= ps->end || *ps->p != ',') {
            st = fail_at(ps, ps->p,
                         "expected ',' or ']' after an element of the array opened at %lu:%lu, "
                         "found %s",
                         line, col, found(ps, ps->p, shown, sizeof shown));
            goto fail;
        }
        ps->p++;
        skip_ws(ps);
        if (ps->p < ps->end && *ps->p == ']') {
            st = fail_at(ps, ps->p,
                         "expected a value after ',' in the array opened at %lu:%lu, found ']' "
                         "(JSON has no trailing commas)",
                         line, col);
            goto fail;
        }
    }
fail:
    gelos_jvalue_free(v);
    return st;
}

static gelos_status parse_object(parser *ps, gelos_jvalue *v, int depth)
{
    unsigned long line = ps->line, col = column_of(ps, ps->p);
    size_t cap = 0, klen;
    keyset ks = {NULL, 0};
    char shown[64], kshown[96];
    char *key = NULL;
    gelos_status st;
    int seen;

    v->type = GELOS_JSON_OBJECT;
    ps->p++;
    skip_ws(ps);
    if (ps->p < ps->end && *ps->p == '}') {
        ps->p++;
        return GELOS_OK;
    }
    for (;;) {
        const unsigned char *at = ps->p;
        if (at >= ps->end || *at != '"') {
            st = fail_at(
                ps, at, "expected a string key%s in the object opened at %lu:%lu, found %s",
                v->n ? " after ','" : " or '}'", line, col, found(ps, at, shown, sizeof shown));
            goto fail;
        }
        if (room_for_one(v, &cap)) {
            st = no_memory(ps);
            goto fail;
        }
        if ((st = parse_string(ps, &key, &klen, 1)) != GELOS_OK)
            goto fail;
        seen = keyset_seen(&ks, v, key);
        if (seen) {
            st = seen < 0 ? no_memory(ps)
                          : fail_at(ps, at, "duplicate key \"%s\" in the object opened at %lu:%lu",
                                    show_key(key, kshown, sizeof kshown), line, col);
            goto fail;
        }
        memset(&v->items[v->n], 0, sizeof v->items[0]);
        v->keys[v->n++] = key;
        key = NULL;
        skip_ws(ps);
        if (ps->p >= ps->end || *ps->p != ':') {
            st = fail_at(ps, ps->p,
                         "expected ':' after the key \"%s\" in the object opened at "
                         "%lu:%lu, found %s",
                         show_key(v->keys[v->n - 1], kshown, sizeof kshown), line, col,
                         found(ps, ps->p, shown, sizeof shown));
            goto fail;
        }
        ps->p++;
        skip_ws(ps);
        if ((st = parse_value(ps, &v->items[v->n - 1], depth)) != GELOS_OK)
            goto fail;
        skip_ws(ps);
        if (ps->p < ps->end && *ps->p == '}') {
            ps->p++;
            break;
        }
        if (ps->p >= ps->end || *ps->p != ',') {
            st = fail_at(ps, ps->p,
                         "expected ',' or '}' after a member of the object opened at %lu:%lu, "
                         "found %s",
                         line, col, found(ps, ps->p, shown, sizeof shown));
            goto fail;
        }
        ps->p++;
        skip_ws(ps);
    }
    gelos_free(ks.slot);
    return GELOS_OK;
fail:
    gelos_free(key);
    gelos_free(ks.slot);
    gelos_jvalue_free(v);
    return st;
}

/* One value at ps->p inside `depth` open arrays and objects. On failure v
 * holds nothing to free. */
static gelos_status parse_value(parser *ps, gelos_jvalue *v, int depth)
{
    const unsigned char *at = ps->p;
    char shown[64];
    size_t left = (size_t)(ps->end - at);

    v->line = ps->line;
    v->column = column_of(ps, at);
    if (left && (*at == '[' || *at == '{') && depth + 1 > GELOS_JSON_MAX_DEPTH - 1)
        return fail_at(ps, at,
                       "expected at most %d nested arrays and objects, found '%c' opening "
                       "one more",
                       GELOS_JSON_MAX_DEPTH - 1, *at);
    switch (left ? *at : 0) {
    case '[':
        return parse_array(ps, v, depth + 1);
    case '{':
        return parse_object(ps, v, depth + 1);
    case '"': {
        gelos_status st = parse_string(ps, &v->text, &v->len, 0);
        if (st == GELOS_OK)
            v->type = GELOS_JSON_STRING;
        return st;
    }
    case '-':
    case '0':
    case '1':
    case '2':
    case '3':
    case '4':
    case '5':
    case '6':
    case '7':
    case '8':
    case '9':
        return parse_number(ps, v);
    case 't':
    case 'f':
    case 'n': {
        static const char *const lit[] = {"true", "false", "null"};
        static const gelos_jtype type[] = {GELOS_JSON_TRUE, GELOS_JSON_FALSE, GELOS_JSON_NULL};
        int i = *at == 't' ? 0 : *at == 'f' ? 1 : 2;
        size_t n = strlen(lit[i]);
        if (left >= n && memcmp(at, lit[i], n) == 0) {
            v->type = type[i];
            ps->p += n;
            return GELOS_OK;
        }
        break;
    }
    default:
        break;
    }
    return fail_at(ps, at,
                   "expected a value (an object, array, string, number, true, false or null), "
                   "found %s",
                   found(ps, at, shown, sizeof shown));
}

gelos_status gelos_jvalue_read(gelos_src *src, gelos_jvalue *v, gelos_diag *d)
{
    parser ps;
    gelos_jvalue root;
    const unsigned char *data;
    unsigned char *owned = NULL;
    uint64_t pos = gelos_src_tell(src), size = gelos_src_size(src);
    char shown[64];
    size_t n;
    gelos_status st;

    memset(v, 0, sizeof *v);
    memset(&root, 0, sizeof root);
    memset(&ps, 0, sizeof ps);
    ps.name = gelos_src_name(src);
    ps.d = d;
    if (size - (pos < size ? pos : size) > SIZE_MAX - 1)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, ps.name, 0, 0, -1,
                              "JSON document too large to hold in memory");
    n = (size_t)(size - (pos < size ? pos : size));
    data = gelos_src_data(src);
    if (data) {
        data += pos;
        gelos_src_seek(src, pos + n);
    } else {
        owned = gelos_malloc(n);
        if (!owned)
            return gelos_diag_set(d, GELOS_ERR_NOMEM, ps.name, 0, 0, -1,
                                  "out of memory reading JSON");
        if (gelos_src_read(src, owned, n) != n) {
            st = gelos_diag_set(d, GELOS_ERR_IO, ps.name, 0, 0, (long long)gelos_src_tell(src),
                                "read failed");
            goto done;
        }
        data = owned;
    }
    ps.base = ps.p = ps.line_start = data;
    ps.end = data + n;
    ps.line = 1;
    ps.origin = (long long)pos;
    if (n >= 3 && data[0] == 0xEF && data[1] == 0xBB && data[2] == 0xBF)
        ps.p = ps.line_start = data + 3;
    skip_ws(&ps);
    st = parse_value(&ps, &root, 0);
    if (st == GELOS_OK) {
        skip_ws(&ps);
        if (ps.p < ps.end)
            st = fail_at(&ps, ps.p, "expected the end of the input after the value, found %s",
                         found(&ps, ps.p, shown, sizeof shown));
    }
    if (st == GELOS_OK)
        *v = root;
    else
        gelos_jvalue_free(&root);
done:
    gelos_free(ps.buf);
    gelos_free(owned);
    return st;
}

gelos_status gelos_jvalue_read_path(const char *path, gelos_jvalue *v, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    memset(v, 0, sizeof *v);
    st = gelos_src_open_path(&s, path, d);
    if (st != GELOS_OK)
        return st;
    st = gelos_jvalue_read(s, v, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_jvalue_read_mem(const void *data, size_t n, const char *name, gelos_jvalue *v,
                                   gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    memset(v, 0, sizeof *v);
    st = gelos_src_open_mem(&s, data, n, name, d);
    if (st != GELOS_OK)
        return st;
    st = gelos_jvalue_read(s, v, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_json_read_tree(gelos_src *s, gelos_json_tree_fn from_tree, void *out,
                                  gelos_diag *d)
{
    gelos_jvalue root;
    gelos_status st = gelos_jvalue_read(s, &root, d);
    if (st == GELOS_OK)
        st = from_tree(&root, gelos_src_name(s), out, d);
    gelos_jvalue_free(&root);
    return st;
}

/* ---- trees -------------------------------------------------------------------- */

void gelos_jvalue_free(gelos_jvalue *v)
{
    size_t i;
    if (!v)
        return;
    if (v->type == GELOS_JSON_ARRAY || v->type == GELOS_JSON_OBJECT) {
        for (i = 0; i < v->n; i++) {
            gelos_jvalue_free(&v->items[i]);
            if (v->keys)
                gelos_free(v->keys[i]);
        }
    }
    gelos_free(v->items);
    gelos_free(v->keys);
    gelos_free(v->text);
    memset(v, 0, sizeof *v);
}

static long find_key(const gelos_jvalue *obj, const char *key)
{
    size_t i;
    if (!obj || obj->type != GELOS_JSON_OBJECT || !key)
        return -1;
    for (i = 0; i < obj->n; i++)
        if (strcmp(obj->keys[i], key) == 0)
            return (long)i;
    return -1;
}

const gelos_jvalue *gelos_jvalue_get(const gelos_jvalue *obj, const char *key)
{
    long i = find_key(obj, key);
    return i < 0 ? NULL : &obj->items[i];
}

gelos_jvalue *gelos_jvalue_get_mut(gelos_jvalue *obj, const char *key)
{
    long i = find_key(obj, key);
    return i < 0 ? NULL : &obj->items[i];
}

void gelos_jvalue_init(gelos_jvalue *v, gelos_jtype type)
{
    memset(v, 0, sizeof *v);
    v->type = type;
}

gelos_status gelos_jvalue_string(gelos_jvalue *v, const char *s)
{
    size_t n;
    memset(v, 0, sizeof *v);
    if (!s)
        return GELOS_ERR_INVALID;
    n = strlen(s);
    v->text = gelos_malloc(n + 1);
    if (!v->text)
        return GELOS_ERR_NOMEM;
    memcpy(v->text, s, n + 1);
    v->len = n;
    v->type = GELOS_JSON_STRING;
    return GELOS_OK;
}

void gelos_jvalue_number(gelos_jvalue *v, double x)
{
    memset(v, 0, sizeof *v);
    v->type = GELOS_JSON_NUMBER;
    v->num = x;
}

/* Members grow one at a time: a tree built by hand is small, and this way
 * any struct with n allocated members is valid to extend. */
gelos_status gelos_jvalue_push(gelos_jvalue *arr, gelos_jvalue *val)
{
    gelos_jvalue *items;
    gelos_status st;
    if (!val)
        return GELOS_ERR_INVALID;
    if (!arr || arr->type != GELOS_JSON_ARRAY || arr->n == SIZE_MAX) {
        st = GELOS_ERR_INVALID;
        goto fail;
    }
    items = gelos_reallocarray(arr->items, arr->n + 1, sizeof *items);
    if (!items) {
        st = GELOS_ERR_NOMEM;
        goto fail;
    }
    arr->items = items;
    items[arr->n++] = *val;
    memset(val, 0, sizeof *val);
    return GELOS_OK;
fail:
    gelos_jvalue_free(val);
    return st;
}

gelos_status gelos_jvalue_set(gelos_jvalue *obj, const char *key, gelos_jvalue *val)
{
    gelos_jvalue *items, *old;
    char **keys, *k = NULL;
    gelos_status st = GELOS_ERR_NOMEM;
    if (!val)
        return GELOS_ERR_INVALID;
    if (!obj || obj->type != GELOS_JSON_OBJECT || !key || obj->n == SIZE_MAX) {
        st = GELOS_ERR_INVALID;
        goto fail;
    }
    if ((old = gelos_jvalue_get_mut(obj, key)) != NULL) {
        gelos_jvalue_free(old);
        *old = *val;
        memset(val, 0, sizeof *val);
        return GELOS_OK;
    }
    if (!(k = gelos_strdup(key)))
        goto fail;
    if (!(items = gelos_reallocarray(obj->items, obj->n + 1, sizeof *items)))
        goto fail;
    obj->items = items;
    if (!(keys = gelos_reallocarray(obj->keys, obj->n + 1, sizeof *keys)))
        goto fail;
    obj->keys = keys;
    keys[obj->n] = k;
    items[obj->n] = *val;
    obj->n++;
    memset(val, 0, sizeof *val);
    return GELOS_OK;
fail:
    gelos_free(k);
    gelos_jvalue_free(val);
    return st;
}

int gelos_jvalue_remove(gelos_jvalue *obj, const char *key)
{
    long found_at = find_key(obj, key);
    size_t i, rest;
    if (found_at < 0)
        return 0;
    i = (size_t)found_at;
    rest = obj->n - i - 1;
    gelos_jvalue_free(&obj->items[i]);
    gelos_free(obj->keys[i]);
    memmove(&obj->items[i], &obj->items[i + 1], rest * sizeof obj->items[0]);
    memmove(&obj->keys[i], &obj->keys[i + 1], rest * sizeof obj->keys[0]);
    obj->n--;
    return 1;
}

void gelos_json_value(gelos_json *j, const char *key, const gelos_jvalue *v)
{
    size_t i;
    /* after an error (a tree nested too deeply) the document is lost
     * anyway: stop rather than descend further */
    if (j->err)
        return;
    if (!v) {
        gelos_json_null(j, key);
        return;
    }
    switch (v->type) {
    case GELOS_JSON_NULL:
        gelos_json_null(j, key);
        break;
    case GELOS_JSON_FALSE:
    case GELOS_JSON_TRUE:
        gelos_json_bool(j, key, v->type == GELOS_JSON_TRUE);
        break;
    case GELOS_JSON_NUMBER:
        if (v->text)
            put_raw_number(j, key, v->text);
        else
            gelos_json_num(j, key, v->num);
        break;
    case GELOS_JSON_STRING:
        begin_value(j, key);
        put_string_n(j, v->text ? v->text : "", v->text ? v->len : 0);
        break;
    case GELOS_JSON_ARRAY:
        gelos_json_begin_array(j, key);
        for (i = 0; i < v->n && !j->err; i++)
            gelos_json_value(j, NULL, &v->items[i]);
        if (!j->err)
            gelos_json_end_array(j);
        break;
    case GELOS_JSON_OBJECT:
        gelos_json_begin_object(j, key);
        for (i = 0; i < v->n && !j->err; i++)
            gelos_json_value(j, v->keys[i], &v->items[i]);
        if (!j->err)
            gelos_json_end_object(j);
        break;
    }
}

gelos_status gelos_jvalue_write_mem(const gelos_jvalue *v, int pretty, char **text, size_t *n)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    gelos_json j;
    gelos_status st;
    *text = NULL;
    *n = 0;
    if (!f)
        return GELOS_ERR_NOMEM;
    gelos_json_init(&j, f, pretty);
    gelos_json_value(&j, NULL, v);
    st = gelos_json_finish(&j);
    if (fclose(f) != 0 && !st)
        st = GELOS_ERR_NOMEM;
    /* into gelos's allocator, so that the caller frees it like the rest */
    if (!st && !(*text = gelos_malloc(len + 1)))
        st = GELOS_ERR_NOMEM;
    if (!st) {
        memcpy(*text, buf, len);
        (*text)[len] = 0;
        *n = len;
    }
    free(buf);
    return st == GELOS_OK ? GELOS_OK : st == GELOS_ERR_NOMEM ? st : GELOS_ERR_INVALID;
}
