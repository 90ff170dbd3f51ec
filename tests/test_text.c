/* Tests of the bounded text cursor (core/gelos_text.h). */
#include <limits.h>
#include <locale.h>
#include <math.h>
#include <string.h>

#include "gelos_text.h"
#include "testutil.h"

static gelos_span S(const char *s)
{
    return gelos_span_cstr(s);
}

static void test_spans(void)
{
    char buf[32];
    gelos_span t = gelos_span_trim(S(" \t a b \r\n"));
    CHECK(gelos_span_eq(t, "a b"));
    CHECK(gelos_span_trim(S("   ")).n == 0);
    CHECK(gelos_span_trim(gelos_span_make(NULL, 0)).n == 0);
    CHECK(gelos_span_ieq(S("Rigid Body"), "rigid BODY"));
    CHECK(!gelos_span_ieq(S("Rigid Body"), "Rigid Bod"));
    CHECK(!gelos_span_eq(S("abc"), "ABC"));
    CHECK(gelos_span_istarts(S("Unlabeled 1036"), "unlabeled"));
    CHECK(!gelos_span_istarts(S("Unl"), "unlabeled"));
    CHECK(gelos_span_ieq_span(S("XyZ"), S("xYz")));
    CHECK(strcmp(gelos_span_show(S("a\tb"), buf, sizeof buf), "a\\x09b") == 0);
    gelos_span_show(S("0123456789012345678901234567890123456789"), buf, 12);
    CHECK(strlen(buf) <= 11 && strstr(buf, "...") != NULL);
    {
        char *d = gelos_span_dup(gelos_span_make("abcdef", 3));
        CHECK(d && strcmp(d, "abc") == 0);
        gelos_free(d);
        d = gelos_span_dup_csv(S("say \"\"hi\"\""));
        CHECK(d && strcmp(d, "say \"hi\"") == 0);
        gelos_free(d);
    }
}

static void test_doubles(void)
{
    double v = 0;
    CHECK(gelos_span_to_double(S("1.5"), &v) == 0 && v == 1.5);
    CHECK(gelos_span_to_double(S("-0.000113"), &v) == 0 && v == -0.000113);
    CHECK(gelos_span_to_double(S("+2659.741943"), &v) == 0 && v == 2659.741943);
    CHECK(gelos_span_to_double(S(".5"), &v) == 0 && v == 0.5);
    CHECK(gelos_span_to_double(S("5."), &v) == 0 && v == 5.0);
    CHECK(gelos_span_to_double(S("1e3"), &v) == 0 && v == 1000.0);
    CHECK(gelos_span_to_double(S("1.25E-2"), &v) == 0 && v == 0.0125);
    CHECK(gelos_span_to_double(S("-0"), &v) == 0 && v == 0 && signbit(v));
    CHECK(gelos_span_to_double(S("12345678901234567890123"), &v) == 0 &&
          v == 12345678901234567890123.0);
    CHECK(gelos_span_to_double(S("0.1000000000000000055511151231257827"), &v) == 0 && v == 0.1);
    CHECK(gelos_span_to_double(S("1e-400"), &v) == 0 && v == 0);
    CHECK(gelos_span_to_double(S(""), &v) == GELOS_TEXT_EMPTY);
    CHECK(gelos_span_to_double(S("1.2.3"), &v) == GELOS_TEXT_SYNTAX);
    CHECK(gelos_span_to_double(S(" 1"), &v) == GELOS_TEXT_SYNTAX);
    CHECK(gelos_span_to_double(S("1 "), &v) == GELOS_TEXT_SYNTAX);
    CHECK(gelos_span_to_double(S("1,5"), &v) == GELOS_TEXT_SYNTAX);
    CHECK(gelos_span_to_double(S("."), &v) == GELOS_TEXT_SYNTAX);
    CHECK(gelos_span_to_double(S("-"), &v) == GELOS_TEXT_SYNTAX);
    CHECK(gelos_span_to_double(S("1e"), &v) == GELOS_TEXT_SYNTAX);
    CHECK(gelos_span_to_double(S("0x10"), &v) == GELOS_TEXT_SYNTAX);
    CHECK(gelos_span_to_double(S("nan"), &v) == GELOS_TEXT_SYNTAX);
    CHECK(gelos_span_to_double(S("inf"), &v) == GELOS_TEXT_SYNTAX);
    CHECK(gelos_span_to_double(S("1e400"), &v) == GELOS_TEXT_RANGE);
    CHECK(gelos_span_to_double(S("-1e99999999999"), &v) == GELOS_TEXT_RANGE);
    /* the span is bounded: bytes after it are not read */
    CHECK(gelos_span_to_double(gelos_span_make("12.5xyz", 4), &v) == 0 && v == 12.5);

    /* agreement with strtod (C locale) on many random fixed-point numbers */
    {
        unsigned seed = 12345;
        int bad = 0;
        for (int i = 0; i < 20000; i++) {
            char txt[64];
            double want, got = 0;
            seed = seed * 1103515245u + 12345u;
            double x = ((double)(seed >> 8) / 16777216.0 - 0.5) * pow(10.0, (int)(seed % 9) - 3);
            snprintf(txt, sizeof txt, i % 3 ? "%.6f" : "%.17g", x);
            want = strtod(txt, NULL);
            if (gelos_span_to_double(S(txt), &got) != 0 || got != want)
                bad++;
        }
        CHECK_MSG(bad == 0, "%d numbers differ from strtod", bad);
    }
}

static void test_fmt_double(void)
{
    static const struct {
        double x;
        const char *text;
    } known[] = {{0.1, "0.1"},
                 {-2.5, "-2.5"},
                 {1e300, "1e+300"},
                 {5e-324, "5e-324"},
                 {0.30000000000000004, "0.30000000000000004"},
                 {100, "100"},
                 {0, "0"}};
    char buf[GELOS_FMT_DOUBLE_MAX], ref[64];
    uint64_t r = 0x9e3779b97f4a7c15ULL;

    for (size_t i = 0; i < sizeof known / sizeof known[0]; i++) {
        gelos_fmt_double(buf, sizeof buf, known[i].x);
        CHECK(strcmp(buf, known[i].text) == 0);
    }
    /* random bit patterns: the text reads back exactly with strtod in the C
     * locale, and no shorter %.*g text does */
    for (int i = 0; i < 200000; i++) {
        double x, back;
        size_t len;
        r ^= r << 13, r ^= r >> 7, r ^= r << 17;
        memcpy(&x, &r, sizeof x);
        if (!isfinite(x))
            continue;
        len = gelos_fmt_double(buf, sizeof buf, x);
        CHECK(len < GELOS_FMT_DOUBLE_MAX && len == strlen(buf));
        back = strtod(buf, NULL);
        CHECK(back == x);
        for (int dg = 1; dg < 17; dg++) {
            snprintf(ref, sizeof ref, "%.*g", dg, x);
            if (strtod(ref, NULL) == x) {
                CHECK(strlen(ref) >= len);
                break;
            }
        }
    }
    gelos_fmt_double_g(buf, sizeof buf, 3.14159, 3);
    CHECK(strcmp(buf, "3.14") == 0);
    gelos_fmt_double(buf, 4, 0.125); /* cut, still terminated */
    CHECK(strcmp(buf, "0.1") == 0);
}

static void test_locale(void)
{
    /* A locale with a decimal comma must not change what a number is. */
    static const char *names[] = {"de_DE.UTF-8", "fr_FR.UTF-8", "de_DE", "fr_FR", NULL};
    const char *ok = NULL;
    double v = 0;
    for (int i = 0; names[i] && !ok; i++)
        if (setlocale(LC_NUMERIC, names[i]))
            ok = names[i];
    if (!ok) {
        fprintf(stderr, "note: no decimal-comma locale installed; locale test reduced\n");
    }
    CHECK(gelos_span_to_double(S("1.5"), &v) == 0 && v == 1.5);
    CHECK(gelos_span_to_double(S("1,5"), &v) == GELOS_TEXT_SYNTAX);
    CHECK(gelos_span_to_double(S("0.12345678901234567890"), &v) == 0 &&
          fabs(v - 0.12345678901234568) < 1e-17);
    setlocale(LC_NUMERIC, "C");
}

static void test_integers(void)
{
    long l = 0;
    unsigned long u = 0;
    size_t z = 0;
    CHECK(gelos_span_to_long(S("-42"), &l, -100, 100) == 0 && l == -42);
    CHECK(gelos_span_to_long(S("+7"), &l, 0, 10) == 0 && l == 7);
    CHECK(gelos_span_to_long(S("101"), &l, -100, 100) == GELOS_TEXT_RANGE);
    CHECK(gelos_span_to_long(S("-9223372036854775808"), &l, LONG_MIN, LONG_MAX) ==
          (LONG_MAX == 9223372036854775807L ? 0 : GELOS_TEXT_RANGE));
    CHECK(gelos_span_to_long(S("99999999999999999999999"), &l, LONG_MIN, LONG_MAX) ==
          GELOS_TEXT_RANGE);
    CHECK(gelos_span_to_long(S("1.0"), &l, 0, 10) == GELOS_TEXT_SYNTAX);
    CHECK(gelos_span_to_long(S(""), &l, 0, 10) == GELOS_TEXT_EMPTY);
    CHECK(gelos_span_to_long(S("-"), &l, -10, 10) == GELOS_TEXT_SYNTAX);
    CHECK(gelos_span_to_ulong(S("4294967296"), &u, ULONG_MAX) == 0 && u == 4294967296ul);
    CHECK(gelos_span_to_ulong(S("-1"), &u, ULONG_MAX) == GELOS_TEXT_SYNTAX);
    CHECK(gelos_span_to_ulong(S("11"), &u, 10) == GELOS_TEXT_RANGE);
    CHECK(gelos_span_to_ulong(S("18446744073709551616"), &u, ULONG_MAX) == GELOS_TEXT_RANGE);
    CHECK(gelos_span_to_size(S("1353"), &z, 100000) == 0 && z == 1353);
}

static void test_cursor(void)
{
    gelos_cursor c;
    gelos_span w, line;
    const char *txt = "\xEF\xBB\xBF  word1\tword2 \r\nline2\nlast";
    gelos_cursor_init(&c, txt, strlen(txt));
    CHECK(gelos_cursor_skip_bom(&c) == 1);
    CHECK(gelos_cursor_skip_bom(&c) == 0);
    CHECK(gelos_cursor_skip_blanks(&c) == 2);
    CHECK(gelos_cursor_word(&c, &w, 3) == GELOS_TEXT_TOOLONG);
    CHECK(gelos_cursor_word(&c, &w, 16) == 0 && gelos_span_eq(w, "word1"));
    CHECK(gelos_cursor_word(&c, &w, 16) == GELOS_TEXT_EMPTY);
    CHECK(gelos_cursor_char(&c, '\t') == 0);
    CHECK(gelos_cursor_lit(&c, "word") == 0);
    CHECK(gelos_cursor_lit(&c, "3") == GELOS_TEXT_SYNTAX);
    CHECK(gelos_cursor_column(&c, txt) == 16);
    CHECK(gelos_cursor_line(&c, &line) == 0 && gelos_span_eq(line, "2 "));
    CHECK(gelos_cursor_line(&c, &line) == 0 && gelos_span_eq(line, "line2"));
    CHECK(gelos_cursor_line(&c, &line) == 0 && gelos_span_eq(line, "last"));
    CHECK(gelos_cursor_line(&c, &line) == GELOS_TEXT_EMPTY);
    CHECK(gelos_cursor_eof(&c) && gelos_cursor_left(&c) == 0);
    CHECK(gelos_cursor_char(&c, 'x') == GELOS_TEXT_EMPTY);

    gelos_cursor_init(&c, "a b", 3);
    gelos_cursor_until(&c, &w, ' ');
    CHECK(gelos_span_eq(w, "a") && *c.p == ' ');
    CHECK(gelos_cursor_skip_space(&c) == 1);
    CHECK(gelos_span_eq(gelos_cursor_rest(&c), "b"));
    gelos_cursor_init(&c, NULL, 0);
    CHECK(gelos_cursor_eof(&c));
    CHECK(gelos_cursor_skip_bom(&c) == 0);
}

static void test_csv(void)
{
    const char *row = "Frame,\"Head:Marker1\",\"say \"\"hi\"\"\",,\"a,b\",x,";
    static const char *want[] = {"Frame", "Head:Marker1", "say \"\"hi\"\"", "", "a,b", "x", ""};
    static const int wq[] = {0, 1, 2, 0, 1, 0, 0};
    gelos_cursor c;
    gelos_span cell;
    int q, more = 1, i = 0;
    gelos_cursor_init(&c, row, strlen(row));
    while (more && i < 10) {
        CHECK(gelos_cursor_csv_cell(&c, &cell, ',', &q, &more) == 0);
        if (i < 7) {
            CHECK_MSG(gelos_span_eq(cell, want[i]), "cell %d", i);
            CHECK(q == wq[i]);
        }
        i++;
    }
    CHECK(i == 7);
    /* an empty line is one empty cell */
    gelos_cursor_init(&c, "", 0);
    CHECK(gelos_cursor_csv_cell(&c, &cell, ',', NULL, &more) == 0 && cell.n == 0 && !more);
    /* errors point at the offending byte */
    {
        const char *bad = "1,\"abc";
        gelos_cursor_init(&c, bad, strlen(bad));
        CHECK(gelos_cursor_csv_cell(&c, &cell, ',', NULL, NULL) == 0);
        CHECK(gelos_cursor_csv_cell(&c, &cell, ',', NULL, NULL) == GELOS_TEXT_SYNTAX);
        CHECK(gelos_cursor_column(&c, bad) == 3);
        bad = "\"ab\"x,2";
        gelos_cursor_init(&c, bad, strlen(bad));
        CHECK(gelos_cursor_csv_cell(&c, &cell, ',', NULL, NULL) == GELOS_TEXT_SYNTAX);
        CHECK(gelos_cursor_column(&c, bad) == 5);
    }
    /* a different delimiter */
    gelos_cursor_init(&c, "a;b", 3);
    CHECK(gelos_cursor_csv_cell(&c, &cell, ';', NULL, &more) == 0 && gelos_span_eq(cell, "a") &&
          more);
}

int main(void)
{
    test_spans();
    test_doubles();
    test_fmt_double();
    test_locale();
    test_integers();
    test_cursor();
    test_csv();
    return tu_finish("test_text");
}
