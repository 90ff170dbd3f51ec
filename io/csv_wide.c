/* gelos — the number cells of a CSV row, four at a time (see csv_wide.h).
 *
 * One step, at the first cell not read yet (p):
 *   - the 64 bytes from p are loaded (masked: only bytes before lim, so
 *     nothing beyond may fault); the ',' and '\n' among them are the
 *     separators (`end`, when it is in these 64 bytes, counts as a '\n');
 *   - the first four separators (fewer at the row's end, or when the cells
 *     are long) end the step's cells: their positions e_j and lengths go
 *     into the bytes of two integers, every 16-byte lane j of a vector gets
 *     e_j in each byte, and one byte permutation puts in lane j the 16
 *     bytes that end at e_j (those before p, which are not the cell's,
 *     come from elsewhere in the 64 and are never looked at);
 *   - lane by lane, the bytes of the cell (its last len_j lanes) are
 *     checked as bit masks: a '-' only first, at most one '.', with a digit
 *     on each side, every other byte a digit;
 *   - the integer digits move up one byte over the point (a shuffle whose
 *     control is i - 1 at and below the point), the digits are weighted
 *     pairwise (10, 100, 10^4, 10^8) into one integer per lane, converted
 *     to double, divided by 10^(digits after the point) (one IEEE division,
 *     so correctly rounded; the same steps as gelos_decimal_back16),
 *     negated, scaled and stored; an empty cell is NaN.
 * A row whose cells are all plain is read without a branch per cell that
 * depends on its digits.
 */
#include "csv_wide.h"

#include <math.h>
#include <stdint.h>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(GELOS_NO_CLONES)
#include <immintrin.h>

#define WIDE_TARGET                                                                                \
    __attribute__((target("avx512f,avx512bw,avx512vl,avx512dq,avx512vbmi,avx512bitalg,bmi,bmi2,"   \
                          "popcnt")))
#define WIDE_INLINE static inline __attribute__((always_inline)) WIDE_TARGET

int gelos_csv_wide_available(void)
{
    static int known = -1; /* the same answer for every thread */
    int ok = known;
    if (ok < 0) {
        __builtin_cpu_init();
        ok = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
             __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512vbmi") && __builtin_cpu_supports("avx512bitalg") &&
             __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2") &&
             __builtin_cpu_supports("popcnt");
        known = ok;
    }
    return ok;
}

/* Bits of the first k bytes (k 0..64). */
static inline uint64_t low_bits(ptrdiff_t k)
{
    return k >= 64 ? ~(uint64_t)0 : k <= 0 ? 0 : ((uint64_t)1 << k) - 1u;
}

/* The 64 bytes at p, those from lim on zero; the separators among them
 * (before end; end itself, when among them, in both masks). */
typedef struct wide_chunk {
    __m512i at;
    uint64_t sep, nl;
} wide_chunk;

WIDE_INLINE void wide_load(wide_chunk *c, const char *p, const char *end, const char *lim)
{
    uint64_t endm = low_bits(end - p);
    c->at = _mm512_maskz_loadu_epi8(low_bits(lim - p), (const void *)p);
    c->nl = _mm512_mask_cmpeq_epi8_mask(endm, c->at, _mm512_set1_epi8('\n'));
    c->sep = _mm512_mask_cmpeq_epi8_mask(endm, c->at, _mm512_set1_epi8(',')) | c->nl;
    if (end - p < 64) {
        c->sep |= (uint64_t)1 << (end - p);
        c->nl |= (uint64_t)1 << (end - p);
    }
}

/* Up to four cells of one step: e[j] the end of cell j (relative to p),
 * len the lengths in the bytes of one integer (lane j in byte j), `used`
 * the lanes that are cells. The values go to vals[0..4) (the used ones).
 * 0, or -1 when a cell is not plain. */
WIDE_INLINE int wide_cells(const wide_chunk *c, uint32_t ends, uint32_t lens, unsigned used,
                           const double *scale, double *vals, size_t *n_empty)
{
    const __m512i lane_byte =
        _mm512_set_epi8(3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 2, 2, 2, 2, 2, 2, 2, 2, 2,
                        2, 2, 2, 2, 2, 2, 2, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0, 0,
                        0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0);
    const __m512i iota = _mm512_set4_epi32(0x0f0e0d0c, 0x0b0a0908, 0x07060504, 0x03020100);
    const __m512d p10lo = _mm512_setr_pd(1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7);
    const __m512d p10hi = _mm512_setr_pd(1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15);
    const __m128i zero = _mm_setzero_si128(), one = _mm_set1_epi16(1);
    __m512i idx, w, d, x, l;
    __m128i pt, va, mi, dv, le, fr;
    __m256i n4;
    __m256d v;
    uint64_t valid, pm, mm, dm, fv, r, bad, lem;
    __mmask8 haspt, neg, empty;

    /* lane j: the 16 bytes that end at e_j (byte e_j - 16 + i, modulo 64) */
    idx = _mm512_add_epi8(_mm512_shuffle_epi8(_mm512_set1_epi32((int)ends), lane_byte),
                          _mm512_sub_epi8(iota, _mm512_set1_epi8(16)));
    w = _mm512_permutexvar_epi8(idx, c->at);
    l = _mm512_shuffle_epi8(_mm512_set1_epi32((int)lens), lane_byte);
    valid = _mm512_cmpge_epu8_mask(_mm512_add_epi8(l, iota), _mm512_set1_epi8(16));

    pm = _mm512_mask_cmpeq_epi8_mask(valid, w, _mm512_set1_epi8('.'));
    mm = _mm512_mask_cmpeq_epi8_mask(valid, w, _mm512_set1_epi8('-'));
    d = _mm512_sub_epi8(w, _mm512_set1_epi8('0'));
    dm = _mm512_cmple_epu8_mask(d, _mm512_set1_epi8(9));
    fv = valid & ~((valid << 1) & 0xfffefffefffefffeu); /* each cell's first byte */
    r = valid & ~pm & ~mm;
    bad = (r & ~dm) | (mm & ~fv) | (pm & (fv | 0x8000800080008000u)) | ((pm << 1) & ~dm) |
          ((pm >> 1) & ~dm);
    /* per lane (16-bit lanes of the masks): one point at most, a digit at least */
    pt = _mm_cvtsi64_si128((long long)pm);
    va = _mm_cvtsi64_si128((long long)valid);
    mi = _mm_cvtsi64_si128((long long)mm);
    dv = _mm_cvtsi64_si128((long long)(dm & valid));
    if (bad || ((_mm_test_epi16_mask(pt, _mm_sub_epi16(pt, one)) |
                 (_mm_cmpeq_epi16_mask(dv, zero) & _mm_cmpneq_epi16_mask(va, zero))) &
                0xfu))
        return -1;

    /* close up the point: the bytes at and below it take the byte before */
    haspt = _mm_cmpneq_epi16_mask(pt, zero);
    le = _mm_maskz_mov_epi16(haspt, _mm_xor_si128(pt, _mm_sub_epi16(pt, one)));
    lem = (uint64_t)_mm_cvtsi128_si64(le);
    fr = _mm_maskz_popcnt_epi16(haspt, _mm_andnot_si128(le, _mm_set1_epi16(-1)));
    d = _mm512_maskz_mov_epi8(r, d);
    d = _mm512_shuffle_epi8(d, _mm512_mask_sub_epi8(iota, lem, iota, _mm512_set1_epi8(1)));

    /* the digits as one integer per lane: pairs, fours, eights, sixteen */
    x = _mm512_maddubs_epi16(d, _mm512_set1_epi16(0x010a));
    x = _mm512_madd_epi16(x, _mm512_set1_epi32(0x00010064));
    x = _mm512_add_epi64(_mm512_mul_epu32(x, _mm512_set1_epi64(10000)), _mm512_srli_epi64(x, 32));
    x = _mm512_add_epi64(_mm512_mul_epu32(x, _mm512_set1_epi64(100000000)),
                         _mm512_bsrli_epi128(x, 8));
    n4 = _mm512_castsi512_si256(
        _mm512_permutexvar_epi64(_mm512_setr_epi64(0, 2, 4, 6, 0, 2, 4, 6), x));
    if (_mm256_mask_cmpgt_epu64_mask((__mmask8)used, n4, _mm256_set1_epi64x((long long)1 << 53)))
        return -1;

    v = _mm256_div_pd(_mm256_cvtepu64_pd(n4), _mm512_castpd512_pd256(_mm512_permutex2var_pd(
                                                  p10lo, _mm512_cvtepu16_epi64(fr), p10hi)));
    neg = _mm_cmpneq_epi16_mask(mi, zero);
    v = _mm256_mask_xor_pd(v, neg, v, _mm256_set1_pd(-0.0));
    v = _mm256_mul_pd(v, _mm256_maskz_loadu_pd((__mmask8)used, scale));
    empty = (__mmask8)(_mm_cmpeq_epi16_mask(va, zero) & used);
    v = _mm256_mask_mov_pd(v, empty, _mm256_set1_pd(NAN));
    _mm256_mask_storeu_pd(vals, (__mmask8)used, v);
    *n_empty += (size_t)__builtin_popcount(empty);
    return 0;
}

/* The ends of the first `take` separators of sep (the rest repeat the
 * last), in the bytes of *ends, and the lengths of the cells they end in
 * the bytes of *lens. -1 when a cell is over 16 bytes. */
WIDE_INLINE int wide_ends(uint64_t sep, int take, int cr, uint32_t *ends, uint32_t *lens)
{
    uint32_t e = 0, s1, used = take >= 4 ? 0xffffffffu : ((uint32_t)1 << (8 * take)) - 1u, l;
    unsigned last = 0;
    for (int j = 0; j < 4; j++) {
        if (j < take) {
            last = (unsigned)__builtin_ctzll(sep);
            sep &= sep - 1u;
            if (j == take - 1 && cr)
                last--; /* the '\r' before the row's '\n' */
        }
        e |= (uint32_t)last << (8 * j);
    }
    s1 = e + 0x01010101u;                        /* e_j + 1: no byte carries (e_j < 64) */
    l = (s1 - (s1 << 8)) - (0x01010101u & used); /* e_j - e_(j-1) - 1, e_(-1) = -1 */
    if ((l + 0x6f6f6f6fu) & 0x80808080u)
        return -1;
    *ends = e;
    *lens = l;
    return 0;
}

WIDE_TARGET int gelos_csv_cells_wide(const char *p, const char *end, const char *lim, size_t n,
                                     const double *scale, double *vals, size_t *n_empty,
                                     const char **after)
{
    size_t k = 0, empty = 0;
    while (k < n) {
        wide_chunk c;
        size_t left = n - k;
        int take = left < 4 ? (int)left : 4, have, cr = 0;
        unsigned e_last;
        uint64_t upto;
        uint32_t ends, lens;
        if (p > end)
            return -1;
        wide_load(&c, p, end, lim);
        have = __builtin_popcountll(c.sep);
        if (have < take)
            take = have;
        if (!take)
            return -1; /* a cell of 64 bytes or more */
        e_last = (unsigned)__builtin_ctzll(_pdep_u64((uint64_t)1 << (take - 1), c.sep));
        upto = e_last >= 63 ? ~(uint64_t)0 : ((uint64_t)2 << e_last) - 1u;
        if (k + (size_t)take == n) {
            /* the row's last cell ends at its line end, and only it */
            unsigned start =
                take > 1
                    ? (unsigned)__builtin_ctzll(_pdep_u64((uint64_t)1 << (take - 2), c.sep)) + 1u
                    : 0u;
            if ((c.nl & upto) != (uint64_t)1 << e_last)
                return -1;
            cr = e_last > start && p[e_last - 1] == '\r';
        } else if (c.nl & upto) {
            return -1;
        }
        if (wide_ends(c.sep, take, cr, &ends, &lens) ||
            wide_cells(&c, ends, lens, (1u << take) - 1u, scale + k, vals + k, &empty))
            return -1;
        k += (size_t)take;
        p += e_last + 1;
    }
    *after = p > end ? end : p;
    *n_empty += empty;
    return 0;
}

#else

int gelos_csv_wide_available(void)
{
    return 0;
}

int gelos_csv_cells_wide(const char *p, const char *end, const char *lim, size_t n,
                         const double *scale, double *vals, size_t *n_empty, const char **after)
{
    (void)p, (void)end, (void)lim, (void)n, (void)scale, (void)vals, (void)n_empty;
    (void)after;
    return -1;
}

#endif
