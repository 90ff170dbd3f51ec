/* gelos — the common shape of a decimal, read inline (core/numparse.c).
 *
 * gelos_decimal_short reads [+-]digits[.digits] with 1 to 7 digits on each
 * side (what "%.6f" writes) in a few branches, eight digits at a time (up
 * to 8 digits with the point among them: the point's byte dropped and all
 * read as one number), for
 * a parser whose inner loop is one cell after another (the Motive CSV
 * rows): 0 and the correctly rounded value in *out (both numbers exact
 * doubles, one IEEE division), or -1 when the text is of another shape or
 * too near `lim`; gelos_decimal_to_double (gelos_text.h) then reads it.
 * [s, end) is the text; bytes up to lim (>= end) may be read.
 */
#ifndef GELOS_NUMPARSE_H
#define GELOS_NUMPARSE_H

#include <float.h>
#include <stdint.h>
#include <string.h>

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__ && defined(__GNUC__) &&   \
    FLT_EVAL_METHOD == 0
#define GELOS_DECIMAL_SWAR 1

static inline uint64_t gelos_decimal_load8(const char *p)
{
    uint64_t v;
    memcpy(&v, p, sizeof v);
    return v;
}

/* How many of the 8 bytes (first byte in the low bits) are leading ASCII
 * digits. A byte is a digit when its high nibble is 3 and adding 6 leaves it
 * 3; a carry out of a non-digit byte can only spoil the bytes after it. */
static inline int gelos_decimal_run8(uint64_t v)
{
    uint64_t x = ((v & 0xf0f0f0f0f0f0f0f0u) ^ 0x3030303030303030u) |
                 (((v + 0x0606060606060606u) & 0xf0f0f0f0f0f0f0f0u) ^ 0x3030303030303030u);
    uint64_t nz = (((x & 0x7f7f7f7f7f7f7f7fu) + 0x7f7f7f7f7f7f7f7fu) | x) & 0x8080808080808080u;
    return nz ? __builtin_ctzll(nz) >> 3 : 8;
}

/* The value of the first `run` (1..8) digit bytes of v. */
static inline uint64_t gelos_decimal_digits8(uint64_t v, int run)
{
    v -= 0x3030303030303030u;
    v <<= 8 * (8 - run); /* the digits to the high bytes, zeros before them */
    v = (v * 10 + (v >> 8)) & 0x00ff00ff00ff00ffu;
    v = (v * 100 + (v >> 16)) & 0x0000ffff0000ffffu;
    return (v * 10000 + (v >> 32)) & 0xffffffffu;
}

static inline int gelos_decimal_short(const char *s, const char *end, const char *lim, double *out)
{
    static const uint64_t p10u[8] = {1, 10, 100, 1000, 10000, 100000, 1000000, 10000000};
    static const double p10[9] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8};
    const char *p = s + (*s == '-' || *s == '+'), *f;
    uint64_t a, b, w;
    int ri, rf;
    double v;
    if (lim - p < 9)
        return -1;
    a = gelos_decimal_load8(p);
    if (end - p >= 2 && end - p <= 9) {
        /* at most 8 digits and a point in 9 bytes: drop the point's byte,
         * read the digits as one number */
        uint64_t z = a ^ 0x2e2e2e2e2e2e2e2eu;
        uint64_t dm = (z - 0x0101010101010101u) & ~z & 0x8080808080808080u;
        int pd = dm ? __builtin_ctzll(dm) >> 3 : 8, nd = (int)(end - p) - 1;
        if (pd < nd + 1 && pd < 8) {
            uint64_t lm = ((uint64_t)1 << (8 * pd)) - 1u;
            uint64_t x = (a & lm) | ((a >> 8) & ~lm) | ((uint64_t)(unsigned char)p[8] << 56);
            if (gelos_decimal_run8(x) < nd)
                return -1;
            v = (double)gelos_decimal_digits8(x, nd) / p10[nd - pd];
            *out = *s == '-' ? -v : v;
            return 0;
        }
    }
    ri = gelos_decimal_run8(a);
    if (ri == 0 || ri == 8 || ri > end - p)
        return -1;
    w = gelos_decimal_digits8(a, ri);
    f = p + ri;
    if (f == end) {
        v = (double)w;
    } else {
        if (*f != '.' || lim - ++f < 8)
            return -1;
        b = gelos_decimal_load8(f);
        rf = gelos_decimal_run8(b);
        if (rf != end - f || rf == 8)
            return -1;
        if (rf) {
            /* at most 14 digits: below 2^53, so exact, as is 10^rf */
            w = w * p10u[rf] + gelos_decimal_digits8(b, rf);
            v = (double)w / p10[rf];
        } else {
            v = (double)w;
        }
    }
    *out = *s == '-' ? -v : v;
    return 0;
}
#else
static inline int gelos_decimal_short(const char *s, const char *end, const char *lim, double *out)
{
    (void)s, (void)end, (void)lim, (void)out;
    return -1;
}
#endif

#endif
