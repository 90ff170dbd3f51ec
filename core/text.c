/* gelos — bounded text cursor (see gelos_text.h).
 *
 * Numbers: the syntax is checked here byte by byte, so the C locale never
 * decides what a number is. The value of a decimal with at most 15
 * significant digits and a small exponent is computed exactly (Clinger's
 * fast path: both the integer mantissa and the power of ten are exact
 * doubles, so one multiplication or division rounds correctly); anything
 * else goes to strtod in the C locale of the calling thread (clocale.c).
 */
#include <errno.h>
#include <float.h>
#include <limits.h>
#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "clocale.h"
#include "gelos_text.h"

/* Longest number text accepted; Motive writes at most ~20 bytes. */
#define TEXT_NUM_MAX 400

static int is_blank(char ch)
{
    return ch == ' ' || ch == '\t';
}

static int is_space(char ch)
{
    return ch == ' ' || ch == '\t' || ch == '\r' || ch == '\n';
}

static int is_digit(char ch)
{
    return ch >= '0' && ch <= '9';
}

static char lower(char ch)
{
    return (ch >= 'A' && ch <= 'Z') ? (char)(ch - 'A' + 'a') : ch;
}

gelos_span gelos_span_cstr(const char *s)
{
    return gelos_span_make(s, s ? strlen(s) : 0);
}

gelos_span gelos_span_trim(gelos_span s)
{
    while (s.n && is_space(s.p[0])) {
        s.p++;
        s.n--;
    }
    while (s.n && is_space(s.p[s.n - 1]))
        s.n--;
    return s;
}

int gelos_span_eq(gelos_span s, const char *lit)
{
    size_t n = strlen(lit);
    return s.n == n && (n == 0 || memcmp(s.p, lit, n) == 0);
}

int gelos_span_ieq_span(gelos_span a, gelos_span b)
{
    if (a.n != b.n)
        return 0;
    for (size_t i = 0; i < a.n; i++)
        if (lower(a.p[i]) != lower(b.p[i]))
            return 0;
    return 1;
}

int gelos_span_ieq(gelos_span s, const char *lit)
{
    return gelos_span_ieq_span(s, gelos_span_cstr(lit));
}

int gelos_span_istarts(gelos_span s, const char *lit)
{
    size_t n = strlen(lit);
    if (s.n < n)
        return 0;
    return gelos_span_ieq_span(gelos_span_make(s.p, n), gelos_span_make(lit, n));
}

/* Check the syntax of a decimal number; fill the pieces the fast path
 * needs. Returns 0 or a gelos_text_err. */
static int scan_number(gelos_span s, int *neg, uint64_t *mant, int *exact, long *exp10)
{
    size_t i = 0, sig = 0;
    long e = 0, dropped = 0;
    uint64_t m = 0;
    int any = 0;

    *neg = 0;
    if (i < s.n && (s.p[i] == '+' || s.p[i] == '-')) {
        *neg = s.p[i] == '-';
        i++;
    }
    for (; i < s.n && is_digit(s.p[i]); i++) {
        any = 1;
        if (m == 0 && s.p[i] == '0')
            continue;
        if (sig < 19) {
            m = m * 10 + (uint64_t)(s.p[i] - '0');
            sig++;
        } else {
            dropped++;
        }
    }
    if (i < s.n && s.p[i] == '.') {
        i++;
        for (; i < s.n && is_digit(s.p[i]); i++) {
            any = 1;
            if (m == 0 && s.p[i] == '0') {
                e--;
                continue;
            }
            if (sig < 19) {
                m = m * 10 + (uint64_t)(s.p[i] - '0');
                sig++;
                e--;
            } else if (s.p[i] != '0') {
                dropped++;
            }
        }
    }
    if (!any)
        return GELOS_TEXT_SYNTAX;
    if (i < s.n && (s.p[i] == 'e' || s.p[i] == 'E')) {
        int eneg = 0;
        long ev = 0;
        size_t edig = 0;
        i++;
        if (i < s.n && (s.p[i] == '+' || s.p[i] == '-')) {
            eneg = s.p[i] == '-';
            i++;
        }
        for (; i < s.n && is_digit(s.p[i]); i++, edig++)
            if (ev < 100000)
                ev = ev * 10 + (s.p[i] - '0');
        if (edig == 0)
            return GELOS_TEXT_SYNTAX;
        e += eneg ? -ev : ev;
    }
    if (i != s.n)
        return GELOS_TEXT_SYNTAX;
    *mant = m;
    *exp10 = e;
    /* Dropped digits (more than 19 significant ones) go the slow way. */
    *exact = dropped == 0 && m <= ((uint64_t)1 << 53) && e >= -22 && e <= 22;
    return 0;
}

/* strtod in the C locale of this thread (clocale.c), so a setlocale() made
 * meanwhile by another thread cannot change what it reads. Should the C
 * locale object be missing, '.' is swapped for the current locale's decimal
 * point instead, which is right unless the locale changes in between. */
static int slow_double(gelos_span s, double *out)
{
    char buf[TEXT_NUM_MAX + 16];
    const char *dp = ".";
    size_t dpn, k = 0;
    char *end = NULL;
    locale_t old;
    int in = gelos_clocale_enter(&old);
    double v;

    if (!in) {
        struct lconv *lc = localeconv();
        if (lc && lc->decimal_point && lc->decimal_point[0])
            dp = lc->decimal_point;
    }
    dpn = strlen(dp);
    if (dpn > 8) {
        if (in)
            gelos_clocale_leave(old);
        return GELOS_TEXT_SYNTAX;
    }
    for (size_t i = 0; i < s.n; i++) {
        if (s.p[i] == '.') {
            memcpy(buf + k, dp, dpn);
            k += dpn;
        } else {
            buf[k++] = s.p[i];
        }
    }
    buf[k] = '\0';
    errno = 0;
    v = strtod(buf, &end);
    if (in)
        gelos_clocale_leave(old);
    if (end != buf + k)
        return GELOS_TEXT_SYNTAX;
    if (isinf(v) || isnan(v))
        return GELOS_TEXT_RANGE;
    *out = v;
    return 0;
}

int gelos_span_to_double(gelos_span s, double *out)
{
    static const double p10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                   1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                   1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    int neg, exact, r;
    uint64_t m;
    long e;
    double v;

    if (s.n == 0)
        return GELOS_TEXT_EMPTY;
    if (s.n > TEXT_NUM_MAX)
        return GELOS_TEXT_TOOLONG;
    r = scan_number(s, &neg, &m, &exact, &e);
    if (r)
        return r;
    if (!exact)
        return slow_double(s, out);
    v = (double)m;
    v = e < 0 ? v / p10[-e] : v * p10[e];
    *out = neg ? -v : v;
    return 0;
}

/* The digits from s.p[i] to the end as an unsigned decimal; *over set when
 * the value does not fit an unsigned long. */
static int scan_ulong(gelos_span s, size_t i, unsigned long *out, int *over)
{
    unsigned long v = 0;
    size_t start = i;
    *over = 0;
    for (; i < s.n && is_digit(s.p[i]); i++) {
        unsigned d = (unsigned)(s.p[i] - '0');
        if (v > (ULONG_MAX - d) / 10)
            *over = 1;
        else
            v = v * 10 + d;
    }
    if (i == start || i != s.n)
        return GELOS_TEXT_SYNTAX;
    *out = v;
    return 0;
}

int gelos_span_to_ulong(gelos_span s, unsigned long *out, unsigned long max)
{
    unsigned long v;
    int over, r;
    size_t i = 0;
    if (s.n == 0)
        return GELOS_TEXT_EMPTY;
    if (s.p[0] == '+')
        i = 1;
    r = scan_ulong(s, i, &v, &over);
    if (r)
        return r;
    if (over || v > max)
        return GELOS_TEXT_RANGE;
    *out = v;
    return 0;
}

int gelos_span_to_size(gelos_span s, size_t *out, size_t max)
{
    unsigned long v;
    unsigned long lim = max > ULONG_MAX ? ULONG_MAX : (unsigned long)max;
    int r = gelos_span_to_ulong(s, &v, lim);
    if (r)
        return r;
    *out = (size_t)v;
    return 0;
}

int gelos_span_to_long(gelos_span s, long *out, long min, long max)
{
    unsigned long v;
    int over, r, neg = 0;
    size_t i = 0;
    long x;
    if (s.n == 0)
        return GELOS_TEXT_EMPTY;
    if (s.p[0] == '+' || s.p[0] == '-') {
        neg = s.p[0] == '-';
        i = 1;
    }
    r = scan_ulong(s, i, &v, &over);
    if (r)
        return r;
    if (over)
        return GELOS_TEXT_RANGE;
    if (neg) {
        if (v > (unsigned long)LONG_MAX + 1u)
            return GELOS_TEXT_RANGE;
        x = v == (unsigned long)LONG_MAX + 1u ? LONG_MIN : -(long)v;
    } else {
        if (v > (unsigned long)LONG_MAX)
            return GELOS_TEXT_RANGE;
        x = (long)v;
    }
    if (x < min || x > max)
        return GELOS_TEXT_RANGE;
    *out = x;
    return 0;
}

char *gelos_span_dup(gelos_span s)
{
    return gelos_strndup(s.n ? s.p : "", s.n);
}

char *gelos_span_dup_csv(gelos_span s)
{
    char *out;
    size_t k = 0, n1;
    if (gelos_add_overflow(s.n, 1, &n1))
        return NULL;
    out = gelos_malloc(n1);
    if (!out)
        return NULL;
    for (size_t i = 0; i < s.n; i++) {
        out[k++] = s.p[i];
        if (s.p[i] == '"' && i + 1 < s.n && s.p[i + 1] == '"')
            i++;
    }
    out[k] = '\0';
    return out;
}

char *gelos_span_show(gelos_span s, char *buf, size_t n)
{
    static const char hex[] = "0123456789abcdef";
    size_t k = 0;
    if (n == 0)
        return buf;
    for (size_t i = 0; i < s.n; i++) {
        unsigned char ch = (unsigned char)s.p[i];
        size_t need = (ch < 0x20 || ch == 0x7f) ? 4 : 1;
        /* keep room for "..." and the NUL */
        if (k + need + 4 > n) {
            size_t j;
            for (j = 0; j < 3 && k + 1 < n; j++)
                buf[k++] = '.';
            break;
        }
        if (need == 4) {
            buf[k++] = '\\';
            buf[k++] = 'x';
            buf[k++] = hex[ch >> 4];
            buf[k++] = hex[ch & 15];
        } else {
            buf[k++] = (char)ch;
        }
    }
    buf[k] = '\0';
    return buf;
}

gelos_span gelos_cursor_rest(const gelos_cursor *c)
{
    return gelos_span_make(c->p, gelos_cursor_left(c));
}

int gelos_cursor_skip_bom(gelos_cursor *c)
{
    if (gelos_cursor_left(c) >= 3 && (unsigned char)c->p[0] == 0xEF &&
        (unsigned char)c->p[1] == 0xBB && (unsigned char)c->p[2] == 0xBF) {
        c->p += 3;
        return 1;
    }
    return 0;
}

size_t gelos_cursor_skip_blanks(gelos_cursor *c)
{
    const char *start = c->p;
    while (c->p < c->end && is_blank(*c->p))
        c->p++;
    return (size_t)(c->p - start);
}

size_t gelos_cursor_skip_space(gelos_cursor *c)
{
    const char *start = c->p;
    while (c->p < c->end && is_space(*c->p))
        c->p++;
    return (size_t)(c->p - start);
}

int gelos_cursor_char(gelos_cursor *c, char ch)
{
    if (c->p >= c->end)
        return GELOS_TEXT_EMPTY;
    if (*c->p != ch)
        return GELOS_TEXT_SYNTAX;
    c->p++;
    return 0;
}

int gelos_cursor_lit(gelos_cursor *c, const char *lit)
{
    size_t n = strlen(lit);
    if (gelos_cursor_left(c) < n)
        return c->p >= c->end ? GELOS_TEXT_EMPTY : GELOS_TEXT_SYNTAX;
    if (memcmp(c->p, lit, n) != 0)
        return GELOS_TEXT_SYNTAX;
    c->p += n;
    return 0;
}

int gelos_cursor_word(gelos_cursor *c, gelos_span *w, size_t max)
{
    const char *q = c->p;
    while (q < c->end && !is_space(*q))
        q++;
    if (q == c->p)
        return GELOS_TEXT_EMPTY;
    if ((size_t)(q - c->p) > max)
        return GELOS_TEXT_TOOLONG;
    *w = gelos_span_make(c->p, (size_t)(q - c->p));
    c->p = q;
    return 0;
}

void gelos_cursor_until(gelos_cursor *c, gelos_span *w, char delim)
{
    const char *q = c->p;
    size_t left = gelos_cursor_left(c);
    const char *hit = left ? memchr(q, delim, left) : NULL;
    if (!hit)
        hit = c->end > c->p ? c->end : c->p;
    *w = gelos_span_make(c->p, (size_t)(hit - c->p));
    c->p = hit;
}

int gelos_cursor_line(gelos_cursor *c, gelos_span *line)
{
    gelos_span w;
    if (c->p >= c->end)
        return GELOS_TEXT_EMPTY;
    gelos_cursor_until(c, &w, '\n');
    if (c->p < c->end)
        c->p++; /* the LF */
    if (w.n && w.p[w.n - 1] == '\r')
        w.n--;
    *line = w;
    return 0;
}

int gelos_cursor_csv_cell(gelos_cursor *c, gelos_span *cell, char delim, int *quoted, int *more)
{
    int q = 0, m = 0;
    const char *start = c->p;

    if (c->p < c->end && *c->p == '"') {
        const char *p = c->p + 1, *body = p;
        q = 1;
        for (;;) {
            if (p >= c->end) {
                c->p = start; /* unterminated: point at the opening quote */
                return GELOS_TEXT_SYNTAX;
            }
            if (*p == '"') {
                if (p + 1 < c->end && p[1] == '"') {
                    q = 2;
                    p += 2;
                    continue;
                }
                break;
            }
            p++;
        }
        *cell = gelos_span_make(body, (size_t)(p - body));
        p++; /* closing quote */
        if (p < c->end && *p != delim) {
            c->p = p;
            return GELOS_TEXT_SYNTAX;
        }
        c->p = p;
    } else {
        gelos_cursor_until(c, cell, delim);
    }
    if (c->p < c->end && *c->p == delim) {
        c->p++;
        m = 1;
    }
    if (quoted)
        *quoted = q;
    if (more)
        *more = m;
    return 0;
}

/* ---- numbers out ----------------------------------------------------------- */

/* snprintf in this thread's C locale (clocale.c). Without one, %g writes
 * the locale's decimal point and nothing else that depends on the locale
 * (no grouping without the ' flag), so it is swapped for '.'. */
static size_t fmt_g(char *buf, size_t n, double x, int digits)
{
    char tmp[64];
    const char *dp = ".";
    size_t dpn, k = 0;
    locale_t old;
    int in = gelos_clocale_enter(&old);
    int len;

    if (isnan(x))
        len = snprintf(tmp, sizeof tmp, "nan");
    else if (isinf(x))
        len = snprintf(tmp, sizeof tmp, x < 0 ? "-inf" : "inf");
    else
        len = snprintf(tmp, sizeof tmp, "%.*g", digits, x);
    if (in) {
        gelos_clocale_leave(old);
    } else {
        struct lconv *lc = localeconv();
        if (lc && lc->decimal_point && lc->decimal_point[0])
            dp = lc->decimal_point;
    }
    if (len < 0)
        len = 0;
    dpn = strlen(dp);
    for (int i = 0; i < len && tmp[i];) {
        char ch;
        if (dpn && strncmp(tmp + i, dp, dpn) == 0) {
            ch = '.';
            i += (int)dpn;
        } else {
            ch = tmp[i++];
        }
        if (k + 1 < n)
            buf[k] = ch;
        k++;
    }
    if (n)
        buf[k < n ? k : n - 1] = '\0';
    return k;
}

size_t gelos_fmt_double_g(char *buf, size_t n, double x, int digits)
{
    if (digits < 1)
        digits = 1;
    if (digits > 17)
        digits = 17;
    return fmt_g(buf, n, x, digits);
}

size_t gelos_fmt_double(char *buf, size_t n, double x)
{
    char tmp[GELOS_FMT_DOUBLE_MAX];
    size_t len = 0;

    if (!isfinite(x))
        return fmt_g(buf, n, x, 17);
    /* A decimal of at most 15 digits that reads back as x is what %.15g
     * gives (x lies within half an ulp of it, far inside half a unit of its
     * 15th digit), so 15, 16 and 17 are the only counts to try. */
    /* Subnormals carry fewer digits: try every count from 1 for them. */
    for (int digits = fabs(x) < DBL_MIN ? 1 : 15; digits <= 17; digits++) {
        double back;
        len = fmt_g(tmp, sizeof tmp, x, digits);
        if (digits == 17 ||
            (gelos_span_to_double(gelos_span_make(tmp, len), &back) == 0 && back == x))
            break;
    }
    if (n) {
        size_t c = len < n ? len : n - 1;
        memcpy(buf, tmp, c);
        buf[c] = '\0';
    }
    return len;
}
