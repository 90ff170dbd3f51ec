/* gelos — a bounded text cursor for every text parser (HTK labels,
 * TextGrid, Motive CSV, ...), in the spirit of curl's strparse.
 *
 * A gelos_cursor walks [p, end) and never reads past `end`, never needs a
 * NUL terminator and never allocates. A gelos_span is a piece of text that
 * is not NUL-terminated. Parsing functions return 0 on success and a
 * non-zero gelos_text_err otherwise, so steps chain with `||`:
 *
 *     gelos_cursor c;  gelos_span w;  long n;
 *     gelos_cursor_init(&c, line, len);
 *     if (gelos_cursor_word(&c, &w, 32) || gelos_span_to_long(w, &n, 0, 100))
 *         ... report an error at gelos_cursor_column(&c, line) ...
 *
 * On failure a cursor function leaves the cursor where it was, unless its
 * contract says otherwise.
 *
 * Numbers are parsed the same way whatever the C locale: '.' is the decimal
 * point, no thousands separators, no leading or trailing blanks, no hex.
 */
#ifndef GELOS_TEXT_H
#define GELOS_TEXT_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gelos_span {
    const char *p; /* first byte; may be NULL when n == 0 */
    size_t n;      /* length in bytes */
} gelos_span;

typedef struct gelos_cursor {
    const char *p;   /* next byte to read */
    const char *end; /* one past the last byte */
} gelos_cursor;

typedef enum gelos_text_err {
    GELOS_TEXT_OK = 0,
    GELOS_TEXT_EMPTY,  /* nothing where something was expected */
    GELOS_TEXT_SYNTAX, /* text that is not of the expected form */
    GELOS_TEXT_RANGE,  /* a well-formed number outside the allowed range */
    GELOS_TEXT_TOOLONG /* more than the allowed number of bytes */
} gelos_text_err;

/* ---- spans --------------------------------------------------------------- */

static inline gelos_span gelos_span_make(const char *p, size_t n)
{
    gelos_span s;
    s.p = p;
    s.n = n;
    return s;
}

/* Span over a NUL-terminated string (NULL gives the empty span). */
GELOS_API gelos_span gelos_span_cstr(const char *s);

/* Spaces, tabs, CR and LF removed from both ends. */
GELOS_API gelos_span gelos_span_trim(gelos_span s);

/* 1 when the span equals `lit` byte for byte (eq) or ignoring ASCII case
 * (ieq); 0 otherwise. `lit` is NUL-terminated. */
GELOS_API int gelos_span_eq(gelos_span s, const char *lit);
GELOS_API int gelos_span_ieq(gelos_span s, const char *lit);
/* 1 when both spans are equal ignoring ASCII case. */
GELOS_API int gelos_span_ieq_span(gelos_span a, gelos_span b);
/* 1 when the span begins with `lit`, ignoring ASCII case. */
GELOS_API int gelos_span_istarts(gelos_span s, const char *lit);

/* Whole span as a finite double: [+-]digits[.digits][(e|E)[+-]digits],
 * with at least one digit before or after the point. Returns
 * GELOS_TEXT_EMPTY for an empty span, GELOS_TEXT_SYNTAX for anything else
 * that is not of that form (blanks included: trim first), GELOS_TEXT_RANGE
 * when the value overflows a double, GELOS_TEXT_TOOLONG above 400 bytes.
 * Underflow gives 0 or a subnormal.
 * *out is set only on success. Locale independent. */
GELOS_API int gelos_span_to_double(gelos_span s, double *out);

/* The same number, read faster and exactly: the double nearest to the
 * decimal value of [s, s + n), ties to even (strtod's result in the C
 * locale), with gelos_span_to_double's grammar and return codes.
 * `readable` (>= n) is how many bytes from s may be read, not used: a
 * parser that knows more bytes follow its cell (a CSV line) passes more,
 * so digits are read eight at a time. Locale independent, thread-safe.
 * core/numparse.c says how. */
GELOS_API int gelos_decimal_to_double(const char *s, size_t n, size_t readable, double *out);

/* strtod(s, end) in the C locale of the calling thread, whatever setlocale()
 * the host program made, here or in another thread. For a format whose own
 * grammar has already checked the number and that allows any number of
 * digits (JSON); everything else uses gelos_span_to_double. */
GELOS_API double gelos_strtod_c(const char *s, char **end);

/* Whole span as a decimal integer [+-]digits within [min, max]. Errors as
 * gelos_span_to_double; GELOS_TEXT_RANGE outside [min, max]. */
GELOS_API int gelos_span_to_long(gelos_span s, long *out, long min, long max);

/* Whole span as an unsigned decimal integer (optional '+', no '-') not above
 * `max`. */
GELOS_API int gelos_span_to_ulong(gelos_span s, unsigned long *out, unsigned long max);

/* Same as gelos_span_to_ulong into a size_t. */
GELOS_API int gelos_span_to_size(gelos_span s, size_t *out, size_t max);

/* Fresh NUL-terminated copy (gelos_malloc; free with gelos_free), NULL when
 * out of memory. */
GELOS_API char *gelos_span_dup(gelos_span s);

/* Fresh copy of a CSV cell's content with every doubled quote `""` turned
 * into one `"` (the form gelos_cursor_csv_cell returns). NULL when out of
 * memory. */
GELOS_API char *gelos_span_dup_csv(gelos_span s);

/* Printable rendering of a span for diagnostics: at most n-1 bytes into buf
 * (always NUL-terminated when n > 0), control bytes as \xNN, cut with "..."
 * when too long. Returns buf. */
GELOS_API char *gelos_span_show(gelos_span s, char *buf, size_t n);

/* ---- numbers out ---------------------------------------------------------
 * Every number gelos writes to a file goes through these, so a host program
 * that set a comma-decimal locale (setlocale(LC_ALL, "de_DE.UTF-8")) still
 * gets '.' and text the readers above take back. */

/* Room for any text gelos_fmt_double writes, with its NUL. */
#define GELOS_FMT_DOUBLE_MAX 32

/* The shortest decimal (%g style, at most 17 significant digits) that reads
 * back as exactly x, '.' as the decimal point whatever the locale: "0.1",
 * "1e+300", "-2.5". NaN gives "nan", infinities "inf" / "-inf". At most
 * n - 1 bytes into buf (n >= GELOS_FMT_DOUBLE_MAX always suffices), always
 * NUL-terminated when n > 0; returns the length of the text. */
GELOS_API size_t gelos_fmt_double(char *buf, size_t n, double x);

/* x as %.*g with `digits` significant digits (1..17), '.' as the decimal
 * point whatever the locale. Same buffer rules and return value. */
GELOS_API size_t gelos_fmt_double_g(char *buf, size_t n, double x, int digits);

/* ---- cursors ------------------------------------------------------------- */

static inline void gelos_cursor_init(gelos_cursor *c, const char *p, size_t n)
{
    c->p = p;
    c->end = p ? p + n : p;
}

static inline int gelos_cursor_eof(const gelos_cursor *c)
{
    return c->p >= c->end;
}

static inline size_t gelos_cursor_left(const gelos_cursor *c)
{
    return c->p < c->end ? (size_t)(c->end - c->p) : 0;
}

/* 1-based column of the cursor in a text that starts at `base` (bytes, not
 * characters). */
static inline unsigned long gelos_cursor_column(const gelos_cursor *c, const char *base)
{
    return (unsigned long)(c->p - base) + 1;
}

/* The rest of the input as a span (the cursor does not move). */
GELOS_API gelos_span gelos_cursor_rest(const gelos_cursor *c);

/* Skip a UTF-8 byte order mark (EF BB BF) at the cursor. Returns 1 when
 * one was skipped, 0 otherwise. */
GELOS_API int gelos_cursor_skip_bom(gelos_cursor *c);

/* Skip spaces and tabs. Returns how many bytes were skipped. */
GELOS_API size_t gelos_cursor_skip_blanks(gelos_cursor *c);

/* Skip spaces, tabs, CR and LF. Returns how many bytes were skipped. */
GELOS_API size_t gelos_cursor_skip_space(gelos_cursor *c);

/* Consume `ch` if it is the next byte: 0, else GELOS_TEXT_SYNTAX (or
 * GELOS_TEXT_EMPTY at the end). */
GELOS_API int gelos_cursor_char(gelos_cursor *c, char ch);

/* Consume the literal `lit` if the input continues with it (exact case). */
GELOS_API int gelos_cursor_lit(gelos_cursor *c, const char *lit);

/* A run of bytes that are not space, tab, CR or LF, at most `max` bytes
 * long: GELOS_TEXT_EMPTY if the cursor is at a blank or the end,
 * GELOS_TEXT_TOOLONG if longer than max (the cursor does not move). Blanks
 * before the word are not skipped. */
GELOS_API int gelos_cursor_word(gelos_cursor *c, gelos_span *w, size_t max);

/* Everything up to (not including) the next `delim` or the end; the
 * delimiter itself is not consumed. Never fails; *w may be empty. */
GELOS_API void gelos_cursor_until(gelos_cursor *c, gelos_span *w, char delim);

/* One line: everything up to LF (a CR before it is dropped from the span),
 * the LF consumed. GELOS_TEXT_EMPTY only when the cursor was already at the
 * end. */
GELOS_API int gelos_cursor_line(gelos_cursor *c, gelos_span *line);

/* One CSV cell of a line (RFC 4180 style). A cell that starts with '"' runs
 * to the matching closing quote, `""` inside standing for one quote; the
 * span is then the text between the quotes (still with `""` doubled: copy it
 * with gelos_span_dup_csv) and *quoted is set to 1 (2 if it holds a doubled
 * quote). Otherwise the cell runs to the next `delim` and *quoted is 0.
 * The delimiter after the cell is consumed and *more says whether there was
 * one, i.e. whether another cell follows (an empty one at the end of a
 * line ending in `delim`). Reading an empty line gives one empty cell.
 * Errors: GELOS_TEXT_SYNTAX for an unterminated quote or bytes between a
 * closing quote and the delimiter; the cursor is then left on the
 * offending byte (so gelos_cursor_column points at it). `quoted` and
 * `more` may be NULL. */
GELOS_API int gelos_cursor_csv_cell(gelos_cursor *c, gelos_span *cell, char delim, int *quoted,
                                    int *more);

#ifdef __cplusplus
}
#endif
#endif
