/* gelos_decimal_to_double (core/numparse.c) against strtod in the C locale,
 * bit for bit, on random and adversarial decimal strings.
 *
 *   test_numparse [COUNT [SEED]]     (default 3,000,000 strings, seed 1)
 *
 * The program never calls setlocale, so strtod reads in the C locale. Every
 * string is parsed twice: with readable == n and with readable == n + 16,
 * the 16 bytes after it being digits or random bytes (so the eight-at-a-
 * time digit reader must stop at n); those gelos_decimal_short takes are
 * checked through it too, and those of at most 16 bytes through
 * gelos_decimal_back16 after 16 random bytes. Strings outside the grammar
 * are checked against gelos_span_to_double's return code (and
 * gelos_decimal_back16 must refuse them).
 *
 * Kinds of strings (the share of each is fixed):
 *   0 random finite doubles (every exponent) as %.{1..17}g, %.{0..25}e,
 *     %.{0..30}f (when short enough)
 *   1 Motive cells: %.6f of values within +-10 m, small integers
 *   2 random digit strings: 1..40 digits (sometimes up to 330), leading
 *     zeros, a point anywhere or none, an exponent in [-400, 400] with sign
 *     and leading zeros or none, a sign or none
 *   3 halfway points between neighbouring doubles (normal and subnormal;
 *     exact in long double) written with 17..390 significant digits, and
 *     the same with the last digit one up or down
 *   4 19- and 20-digit mantissas with exponents across the whole range
 *   5 malformed strings (both parsers must refuse them the same way)
 * plus a fixed list of edge cases (the limits of the double range).
 */
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_numparse.h"
#include "gelos_text.h"
#include "testutil.h"

static uint64_t rng_s = 88172645463325252u;

static uint64_t rnd(void)
{
    return tu_xorshift64(&rng_s);
}

static unsigned rndu(unsigned n)
{
    return (unsigned)(rnd() % n);
}

static double rnd_double(void)
{
    for (;;) {
        uint64_t b = rnd();
        double x;
        memcpy(&x, &b, sizeof x);
        if (isfinite(x))
            return x;
    }
}

static unsigned long n_checked, n_bad, n_short, n_back16;

static void report(const char *s, size_t n, const char *why)
{
    n_bad++;
    if (n_bad <= 20)
        fprintf(stderr, "mismatch (%s): \"%.*s\"\n", why, (int)n, s);
}

/* gelos_decimal_back16 on s (at most 16 bytes) placed after random bytes,
 * as in a row of cells; -1 when it does not take it (or is not built). */
static int back16(const char *s, size_t n, double *out)
{
#if defined(GELOS_DECIMAL_BACK16)
    char buf[32];
    if (n == 0 || n > 16)
        return -1;
    for (size_t i = 0; i < sizeof buf; i++)
        buf[i] = rndu(2) ? (char)rnd() : ",.-+0123456789e"[rndu(15)];
    memcpy(buf + 16, s, n);
    return gelos_decimal_back16(buf + 16, buf + 16 + n, out);
#else
    (void)s, (void)n, (void)out;
    return -1;
#endif
}

/* One string of the grammar: compare with strtod. */
static void check_valid(const char *s)
{
    size_t n = strlen(s);
    char pad[512];
    char *end;
    double ref, v = 0, v2 = 0;
    int r, r2;
    uint64_t br, bv;

    if (n > 400) /* both refuse it as too long */
        return;
    errno = 0;
    ref = strtod(s, &end);
    if (end != s + n) {
        report(s, n, "the test made a string strtod does not read whole");
        return;
    }
    memcpy(pad, s, n);
    for (size_t i = 0; i < 16; i++)
        pad[n + i] = rndu(2) ? (char)('0' + rndu(10)) : (char)rnd();
    r = gelos_decimal_to_double(s, n, n, &v);
    r2 = gelos_decimal_to_double(pad, n, n + 16, &v2);
    n_checked++;
    if (isinf(ref)) {
        if (r != GELOS_TEXT_RANGE || r2 != GELOS_TEXT_RANGE)
            report(s, n, "expected a range error");
        return;
    }
    if (r != GELOS_TEXT_OK || r2 != GELOS_TEXT_OK) {
        report(s, n, "refused");
        return;
    }
    memcpy(&br, &ref, 8);
    memcpy(&bv, &v, 8);
    if (br != bv) {
        char msg[128];
        snprintf(msg, sizeof msg, "strtod %a, gelos %a", ref, v);
        report(s, n, msg);
        return;
    }
    memcpy(&bv, &v2, 8);
    if (br != bv)
        report(s, n, "differs when more bytes follow");
    /* the inline common shape, where it takes the text */
    if (gelos_decimal_short(pad, pad + n, pad + n + 16, &v2) == 0) {
        n_short++;
        memcpy(&bv, &v2, 8);
        if (br != bv)
            report(s, n, "gelos_decimal_short differs");
    }
    if (back16(s, n, &v2) == 0) {
        n_back16++;
        memcpy(&bv, &v2, 8);
        if (br != bv)
            report(s, n, "gelos_decimal_back16 differs");
    }
}

/* A string that may be outside the grammar: same return code as
 * gelos_span_to_double, same value when accepted. */
static void check_any(const char *s, size_t n)
{
    double a = 0, b = 0;
    int ra = gelos_span_to_double(gelos_span_make(s, n), &a);
    int rb = gelos_decimal_to_double(s, n, n, &b);
    n_checked++;
    if (ra != rb || (ra == 0 && memcmp(&a, &b, 8) != 0))
        report(s, n, "differs from gelos_span_to_double");
    /* the 16-byte reader takes only what the grammar takes, as it reads */
    if (back16(s, n, &b) == 0 && (ra != 0 || memcmp(&a, &b, 8) != 0))
        report(s, n, "gelos_decimal_back16 takes what gelos_span_to_double does not");
}

static void kind_printf(char *buf, size_t cap)
{
    double x = rnd_double();
    switch (rndu(3)) {
    case 0:
        snprintf(buf, cap, "%.*g", 1 + (int)rndu(17), x);
        break;
    case 1:
        snprintf(buf, cap, "%.*e", (int)rndu(26), x);
        break;
    default:
        if (fabs(x) < 1e40 && fabs(x) > 1e-20)
            snprintf(buf, cap, "%.*f", (int)rndu(31), x);
        else
            snprintf(buf, cap, "%.17g", x);
    }
}

static void kind_motive(char *buf, size_t cap)
{
    double x = ((double)(rnd() >> 11) / 9007199254740992.0 - 0.5) * 20.0;
    if (rndu(8) == 0)
        snprintf(buf, cap, "%u", rndu(100000));
    else if (rndu(4) == 0)
        snprintf(buf, cap, "%.6f", x / 1000.0);
    else
        snprintf(buf, cap, "%.6f", x);
}

static void kind_digits(char *buf, size_t cap)
{
    size_t k = 0, nd = rndu(10) == 0 ? 1 + rndu(330) : 1 + rndu(40), nz = rndu(4) ? 0 : rndu(30);
    size_t point = rndu(3) ? rndu((unsigned)(nd + nz + 1)) : (size_t)-1;
    if (rndu(3) == 0)
        buf[k++] = rndu(2) ? '-' : '+';
    for (size_t i = 0; i < nz + nd && k < cap - 20; i++) {
        if (i == point)
            buf[k++] = '.';
        buf[k++] = i < nz ? '0' : (char)('0' + rndu(10));
    }
    if (point == nz + nd)
        buf[k++] = '.';
    if (rndu(3)) {
        int e = (int)rndu(801) - 400;
        buf[k++] = rndu(2) ? 'e' : 'E';
        if (e < 0)
            buf[k++] = '-';
        else if (rndu(2))
            buf[k++] = '+';
        k += (size_t)snprintf(buf + k, cap - k, "%0*d", (int)rndu(5), abs(e));
    }
    buf[k] = '\0';
}

static void kind_halfway(char *buf, size_t cap)
{
#if LDBL_MANT_DIG >= 64
    double x = rnd_double(), y;
    long double mid;
    int prec;
    size_t n;
    if (rndu(4) == 0) { /* subnormal or near the least normal */
        uint64_t b = rnd() & 0x001fffffffffffffu;
        memcpy(&x, &b, sizeof x);
    }
    x = fabs(x);
    y = nextafter(x, INFINITY);
    if (!isfinite(y))
        y = x, x = nextafter(y, 0);
    mid = (long double)x + ((long double)y - (long double)x) / 2;
    prec = rndu(2) ? 16 + (int)rndu(25) : 16 + (int)rndu(375);
    snprintf(buf, cap, "%.*Le", prec, mid);
    n = strlen(buf);
    if (rndu(3) == 0) {
        /* the last mantissa digit one up or down (no carry: skip 0 and 9) */
        char *e = strchr(buf, 'e');
        if (e && e > buf + 2) {
            char *d = e - 1;
            if (*d > '0' && *d < '9')
                *d = (char)(*d + (rndu(2) ? 1 : -1));
        }
    }
    (void)n;
#else
    kind_printf(buf, cap);
#endif
}

static void kind_19(char *buf, size_t cap)
{
    uint64_t w = 1000000000000000000u + rnd() % 9000000000000000000u;
    int e = (int)rndu(700) - 360;
    if (rndu(2))
        snprintf(buf, cap, "%llue%d", (unsigned long long)w, e);
    else
        snprintf(buf, cap, "%llu%ue%d", (unsigned long long)w, rndu(10), e);
}

static void kind_bad(char *buf, size_t cap)
{
    static const char alphabet[] = "0123456789.eE+- x,\"";
    size_t n = 1 + rndu(12), i;
    for (i = 0; i < n && i < cap - 1; i++)
        buf[i] = alphabet[rndu(sizeof alphabet - 1)];
    buf[i] = '\0';
}

static const char *const edges[] = {
    "0",
    "-0",
    "+0",
    "0.0",
    "-0.000000",
    "0e999999999",
    "-0e-999999",
    "1e-400",
    "-1e-400",
    "1e400",
    "-1e400",
    "1e99999999999999",
    "1e-99999999999999",
    "1.7976931348623157e308",
    "1.7976931348623158e308",
    "1.797693134862315807e308",
    "1.7976931348623158079e308",
    "1.797693134862315708145274237317043567981e308",
    "1.797693134862315708145274237317043567980e308",
    "179769313486231580793728971405301e276",
    "2.2250738585072011e-308",
    "2.2250738585072012e-308",
    "2.2250738585072014e-308",
    "2.225073858507201136057409796709131975934819546351645648e-308",
    "4.9406564584124654e-324",
    "2.4703282292062327e-324",
    "2.4703282292062328e-324",
    "2.47032822920623272088284396434110686182529901307162382212792841250337753635104375932649"
    "91e-324",
    "2.47032822920623272088284396434110686182529901307162382212792841250337753635104375932649"
    "92e-324",
    "4.9e-324",
    "5e-324",
    "3e-324",
    "2e-324",
    "1e-323",
    "7.4109846876186982e-324",
    "9007199254740992",
    "9007199254740993",
    "9007199254740994",
    "9007199254740995",
    "9007199254740993.0000000000000000000000001",
    "9007199254740992.9999999999999999999999",
    "18446744073709551615",
    "18446744073709551616",
    "18446744073709551617",
    "9999999999999999999",
    "10000000000000000000",
    "99999999999999999999e-20",
    "0.1",
    "0.2",
    "0.3",
    "1.1",
    "123456789012345678901234567890",
    "1e23",
    "8.41e21",
    "1e22",
    "1e-22",
    "4503599627370496.5",
    "4503599627370497.5",
    "2.5",
    "3.5",
    "0.000000000000000000000000000000000000000000000000000000000000000000000000001",
    "00000000000000000000000000000000000000001.5",
    "+.5",
    "-5.",
    "1E+0005",
    "1e-0005",
    "7.2057594037927933e16",
    "5.0216813883093451685872615018317116712748411717802652598273e58",
    "6.1e-308",
    "3.4028236692093846346e38",
    "1.00000000000000011102230246251565404236316680908203125",
    "1.00000000000000011102230246251565404236316680908203124",
    "1.00000000000000011102230246251565404236316680908203126",
};

int main(int argc, char **argv)
{
    unsigned long count = argc > 1 ? strtoul(argv[1], NULL, 10) : 3000000ul;
    unsigned long seed = argc > 2 ? strtoul(argv[2], NULL, 10) : 1ul;
    char buf[1024];
    size_t i;

    rng_s ^= seed * 0x9e3779b97f4a7c15u;
    if (!rng_s)
        rng_s = 1;
    for (i = 0; i < sizeof edges / sizeof edges[0]; i++) {
        check_valid(edges[i]);
        check_any(edges[i], strlen(edges[i]));
    }
    /* every power of ten, and 2^k written out exactly */
    for (int e = -360; e <= 320; e++) {
        snprintf(buf, sizeof buf, "1e%d", e);
        check_valid(buf);
    }
    for (int k = -1074; k <= 1023; k += 1) {
        snprintf(buf, sizeof buf, "%.*e", 60, ldexp(1.0, k));
        check_valid(buf);
    }
    for (unsigned long t = 0; t < count; t++) {
        unsigned kind = (unsigned)(t % 16);
        if (kind < 3)
            kind_printf(buf, sizeof buf);
        else if (kind < 6)
            kind_motive(buf, sizeof buf);
        else if (kind < 10)
            kind_digits(buf, sizeof buf);
        else if (kind < 13)
            kind_halfway(buf, sizeof buf);
        else if (kind < 15)
            kind_19(buf, sizeof buf);
        else {
            kind_bad(buf, sizeof buf);
            check_any(buf, strlen(buf));
            continue;
        }
        check_valid(buf);
        if ((t & 7) == 0)
            check_any(buf, strlen(buf));
    }
    printf("test_numparse: %lu strings checked (seed %lu, %lu of them also by "
           "gelos_decimal_short, %lu by gelos_decimal_back16), %lu mismatches\n",
           n_checked, seed, n_short, n_back16, n_bad);
#if defined(GELOS_DECIMAL_BACK16)
    CHECK(n_back16 > count / 8); /* the Motive cells at least */
#endif
    CHECK(n_bad == 0);
    return tu_failures ? 1 : 0;
}
