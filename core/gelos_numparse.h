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
 *
 * gelos_decimal_back16 (x86-64) reads the same shape in one pass of SSE2
 * over the 16 bytes that END at `end`, so a parser that knows where a cell
 * ends needs neither a loop nor a table: the load puts the last digit in
 * the last lane whatever the length, the point's lane is closed up by one
 * byte shift, and the digits are weighted 10/100/10^4/10^8 pairwise.
 * [s, end) is the text, 1 to 16 bytes: [+-]digits[.digits] with at least
 * one digit on each side of the point (or no point), its digits read as
 * one integer at most 2^53; bytes [end - 16, end) must be readable.
 * 0 and the correctly rounded value (an exact integer divided by an exact
 * power of ten, Clinger's fast path), or -1 for any other text, which
 * gelos_decimal_to_double then reads or refuses.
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

#if defined(__x86_64__) && defined(__SSE2__) && FLT_EVAL_METHOD == 0
#include <emmintrin.h>
#define GELOS_DECIMAL_BACK16 1

static inline int gelos_decimal_back16(const char *s, const char *end, double *out)
{
    static const double p10[16] = {1e0, 1e1, 1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                   1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};
    static const unsigned char from[32] = {0,    0,    0,    0,    0,    0,    0,    0,
                                           0,    0,    0,    0,    0,    0,    0,    0,
                                           0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff,
                                           0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff};
    __m128i v = _mm_loadu_si128((const __m128i *)(const void *)(end - 16)), d, keep, frac;
    int sign = *s == '-' || *s == '+', ds = 16 - (int)(end - s) + sign, pp, low;
    unsigned cell = (0xffffu << ds) & 0xffffu, pm, dig, need;
    uint64_t hi, lo, w;
    double x;
    /* the point: none or one, with a digit on each side */
    pm = (unsigned)_mm_movemask_epi8(_mm_cmpeq_epi8(v, _mm_set1_epi8('.'))) & cell;
    if (pm & (pm - 1u))
        return -1;
    pp = pm ? __builtin_ctz(pm) : -1;
    if (pm && (pp == ds || pp == 15))
        return -1;
    /* every other byte of the cell a digit, and at least one */
    d = _mm_sub_epi8(v, _mm_set1_epi8('0'));
    dig = (unsigned)_mm_movemask_epi8(
        _mm_cmpeq_epi8(_mm_max_epu8(d, _mm_set1_epi8(9)), _mm_set1_epi8(9)));
    need = cell & ~pm;
    if (!need || (dig & need) != need)
        return -1;
    /* close up the point: the integer digits one lane up, then only the
     * digits kept (lanes from i on: the 16 bytes at from + 16 - i) */
    frac = _mm_loadu_si128((const __m128i *)(const void *)(from + 16 - (pp + 1)));
    d = _mm_or_si128(_mm_and_si128(frac, d), _mm_andnot_si128(frac, _mm_slli_si128(d, 1)));
    low = ds + (pm != 0);
    keep = _mm_loadu_si128((const __m128i *)(const void *)(from + 16 - low));
    d = _mm_and_si128(d, keep);
    /* pairs of digits, then fours, then eights */
    d = _mm_add_epi16(_mm_mullo_epi16(_mm_and_si128(d, _mm_set1_epi16(0xff)), _mm_set1_epi16(10)),
                      _mm_srli_epi16(d, 8));
    d = _mm_madd_epi16(d, _mm_setr_epi16(100, 1, 100, 1, 100, 1, 100, 1));
    d = _mm_add_epi64(_mm_mul_epu32(d, _mm_set1_epi32(10000)), _mm_srli_epi64(d, 32));
    hi = (uint64_t)_mm_cvtsi128_si64(d);
    lo = (uint64_t)_mm_cvtsi128_si64(_mm_unpackhi_epi64(d, d));
    w = hi * 100000000u + lo;
    if (w > ((uint64_t)1 << 53))
        return -1;
    x = (double)w / p10[pm ? 15 - pp : 0];
    /* the sign without a branch: a random sign is a branch mispredicted
     * every other cell */
    *out = *s == '-' ? -x : x;
    return 0;
}
#endif

#endif
