/* gelos — the number cells of a CSV row, eight or more at a time (see
 * csv_wide.h).
 *
 * The row is read in steps of 64 bytes from its first cell on, whatever
 * the cells are, so that the next step's bytes never wait for this step's
 * (a loop that moved on to the end of its last cell would wait, each step,
 * for the load, the compare and the bit count before it):
 *   - the 64 bytes are loaded (masked: only bytes before lim, so nothing
 *     beyond may fault); the ',' and '\n' among them are the separators
 *     (`end`, when it is in these 64 bytes, counts as a '\n'), each one the
 *     end of a cell;
 *   - one compress packs their positions into bytes; a cell's length is its
 *     end less the separator before it (for the first, the last one of the
 *     steps before);
 *   - four cells at a time: lane j of a vector gets the 16 bytes that end at
 *     cell j's end, by one byte permutation of these 64 bytes and the 64
 *     before; the bytes of the cell (its last len_j lanes) are checked as
 *     bit masks -- a '-' only first, at most one '.', with a digit on each
 *     side, every other byte a digit; the integer digits move up one byte
 *     over the point (a shuffle whose control is i - 1 at and below the
 *     point), the digits are weighted pairwise (10, 100, 10^4, 10^8) into
 *     one integer per lane, converted to double, divided by 10^(digits
 *     after the point) (one IEEE division, so correctly rounded; the same
 *     steps as gelos_decimal_back16), negated, scaled and stored; an empty
 *     cell is NaN.
 */
#include "csv_wide.h"

#include <math.h>
#include <stdint.h>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(GELOS_NO_CLONES)
#include <immintrin.h>

#define WIDE_TARGET                                                                                \
    __attribute__((                                                                                \
        target("avx512f,avx512bw,avx512vl,avx512dq,avx512vbmi,avx512vbmi2,avx512bitalg,bmi,"       \
               "bmi2,"                                                                             \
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
             __builtin_cpu_supports("avx512vbmi") && __builtin_cpu_supports("avx512vbmi2") &&
             __builtin_cpu_supports("avx512bitalg") && __builtin_cpu_supports("bmi") &&
             __builtin_cpu_supports("bmi2") && __builtin_cpu_supports("popcnt");
        known = ok;
    }
    return ok;
}

/* Bits of the first k bytes (k 0..64). */
static inline uint64_t low_bits(ptrdiff_t k)
{
    return k >= 64 ? ~(uint64_t)0 : k <= 0 ? 0 : ((uint64_t)1 << k) - 1u;
}

/* The constants of a step, made once per call and kept in registers. */
typedef struct wide_k {
    __m512i comma, nl, point, minus, zero_c, nine, sixteen, one, iota, iota64, sel, back16, prev,
        close6, w10, w100, k4, k8;
    __m512d p10lo, p10hi;
} wide_k;

/* GCC would otherwise make each constant again at each use */
#define WIDE_PIN(v) __asm__("" : "+v"(v))

WIDE_INLINE void wide_k_init(wide_k *k)
{
    k->comma = _mm512_set1_epi8(',');
    k->nl = _mm512_set1_epi8('\n');
    k->point = _mm512_set1_epi8('.');
    k->minus = _mm512_set1_epi8('-');
    k->zero_c = _mm512_set1_epi8('0');
    k->nine = _mm512_set1_epi8(9);
    k->sixteen = _mm512_set1_epi8(16);
    k->one = _mm512_set1_epi8(1);
    k->iota = _mm512_set4_epi32(0x0f0e0d0c, 0x0b0a0908, 0x07060504, 0x03020100);
    /* lane j: byte j */
    k->sel = _mm512_set_epi32(0x03030303, 0x03030303, 0x03030303, 0x03030303, 0x02020202,
                              0x02020202, 0x02020202, 0x02020202, 0x01010101, 0x01010101,
                              0x01010101, 0x01010101, 0, 0, 0, 0);
    /* byte i of lane j: byte 64 + e_j - 16 + i of the step before and this one */
    k->back16 = _mm512_add_epi8(k->iota, _mm512_set1_epi8(48));
    k->iota64 = _mm512_set_epi64(0x3f3e3d3c3b3a3938, 0x3736353433323130, 0x2f2e2d2c2b2a2928,
                                 0x2726252423222120, 0x1f1e1d1c1b1a1918, 0x1716151413121110,
                                 0x0f0e0d0c0b0a0908, 0x0706050403020100);
    /* byte j: byte j - 1 (byte 0: byte 63, masked off where used) */
    k->prev = _mm512_sub_epi8(k->iota64, k->one);
    /* "%.6f" cells: bytes 1..9 take bytes 0..8 (over the point in 9) */
    k->close6 = _mm512_set4_epi32(0x0f0e0d0c, 0x0b0a0807, 0x06050403, 0x020100ff);
    k->w10 = _mm512_set1_epi16(0x010a);
    k->w100 = _mm512_set1_epi32(0x00010064);
    k->k4 = _mm512_set1_epi64(10000);
    k->k8 = _mm512_set1_epi64(100000000);
    k->p10lo = _mm512_setr_pd(1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7);
    k->p10hi = _mm512_setr_pd(1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15);
    WIDE_PIN(k->comma);
    WIDE_PIN(k->nl);
    WIDE_PIN(k->point);
    WIDE_PIN(k->minus);
    WIDE_PIN(k->zero_c);
    WIDE_PIN(k->nine);
    WIDE_PIN(k->sixteen);
    WIDE_PIN(k->one);
    WIDE_PIN(k->iota);
    WIDE_PIN(k->iota64);
    WIDE_PIN(k->sel);
    WIDE_PIN(k->back16);
    WIDE_PIN(k->prev);
    WIDE_PIN(k->close6);
    WIDE_PIN(k->w10);
    WIDE_PIN(k->w100);
    WIDE_PIN(k->k4);
    WIDE_PIN(k->k8);
    WIDE_PIN(k->p10lo);
    WIDE_PIN(k->p10hi);
}

/* The 64 bytes at p, those from lim on zero (and the 64 of the step
 * before); the separators among them (before end; end itself, when among
 * them, in both masks). */
typedef struct wide_chunk {
    __m512i before, at;
    uint64_t sep, nl;
} wide_chunk;

WIDE_INLINE void wide_load(const wide_k *k, wide_chunk *c, const char *p, const char *end,
                           const char *lim)
{
    uint64_t endm = low_bits(end - p);
    c->at = _mm512_maskz_loadu_epi8(low_bits(lim - p), (const void *)p);
    c->nl = _mm512_mask_cmpeq_epi8_mask(endm, c->at, k->nl);
    c->sep = _mm512_mask_cmpeq_epi8_mask(endm, c->at, k->comma) | c->nl;
    if (end - p < 64) {
        c->sep |= (uint64_t)1 << (end - p);
        c->nl |= (uint64_t)1 << (end - p);
    }
}

/* The digits of each 16-byte lane of d (values 0..9, zero elsewhere,
 * right-aligned) as one integer per lane, in 64-bit lanes 0..3:
 * pairs, fours, eights, sixteen. */
WIDE_INLINE __m256i wide_digits(const wide_k *k, __m512i d)
{
    __m512i x = _mm512_maddubs_epi16(d, k->w10);
    x = _mm512_madd_epi16(x, k->w100);
    x = _mm512_add_epi64(_mm512_mul_epu32(x, k->k4), _mm512_srli_epi64(x, 32));
    x = _mm512_add_epi64(_mm512_mul_epu32(x, k->k8), _mm512_bsrli_epi128(x, 8));
    return _mm512_castsi512_si256(
        _mm512_permutexvar_epi64(_mm512_setr_epi64(0, 2, 4, 6, 0, 2, 4, 6), x));
}

/* The lanes' values n4 / p10, negated where `neg`, scaled, NaN where
 * `empty`, stored: all four lanes when `full` (those not used are the next
 * group's, written again then), else the used ones. */
WIDE_INLINE void wide_store(__m256i n4, __m256d p10, __mmask8 neg, __mmask8 empty, unsigned used,
                            int full, const double *scale, double *vals, size_t *n_empty)
{
    __m256d v = _mm256_div_pd(_mm256_cvtepu64_pd(n4), p10);
    v = _mm256_mask_xor_pd(v, neg, v, _mm256_set1_pd(-0.0));
    empty &= (__mmask8)used;
    if (full) { /* a masked store costs several plain ones */
        v = _mm256_mask_mov_pd(_mm256_mul_pd(v, _mm256_loadu_pd(scale)), empty,
                               _mm256_set1_pd(NAN));
        _mm256_storeu_pd(vals, v);
    } else {
        v = _mm256_mul_pd(v, _mm256_maskz_loadu_pd((__mmask8)used, scale));
        v = _mm256_mask_mov_pd(v, empty, _mm256_set1_pd(NAN));
        _mm256_mask_storeu_pd(vals, (__mmask8)used, v);
    }
    *n_empty += (size_t)__builtin_popcount(empty);
}

/* Cells of any plain shape (w, the masks of their bytes as wide_cells
 * made them): the point of each found and closed up, the power of ten
 * looked up. 0, or -1 when a cell is not plain. */
WIDE_INLINE int wide_any(const wide_k *k, __m512i w, uint64_t valid, uint64_t pm, uint64_t mm,
                         uint64_t dm, unsigned used, int full, const double *scale, double *vals,
                         size_t *n_empty)
{
    const __m128i zero = _mm_setzero_si128(), one = _mm_set1_epi16(1);
    uint64_t fv = valid & ~((valid << 1) & 0xfffefffefffefffeu); /* each cell's first byte */
    uint64_t r = valid & ~pm & ~mm, lem;
    uint64_t bad = (r & ~dm) | (mm & ~fv) | (pm & (fv | 0x8000800080008000u)) | ((pm << 1) & ~dm) |
                   ((pm >> 1) & ~dm);
    /* per lane (16-bit lanes of the masks): one point at most, a digit at least */
    __m128i pt = _mm_cvtsi64_si128((long long)pm), va = _mm_cvtsi64_si128((long long)valid);
    __m128i dv = _mm_cvtsi64_si128((long long)(dm & valid)), le, fr;
    __m512i d;
    __m256i n4;
    __mmask8 haspt;
    if (bad || ((_mm_test_epi16_mask(pt, _mm_sub_epi16(pt, one)) |
                 (_mm_cmpeq_epi16_mask(dv, zero) & _mm_cmpneq_epi16_mask(va, zero))) &
                0xfu))
        return -1;
    /* close up the point: the bytes at and below it take the byte before */
    haspt = _mm_cmpneq_epi16_mask(pt, zero);
    le = _mm_maskz_mov_epi16(haspt, _mm_xor_si128(pt, _mm_sub_epi16(pt, one)));
    lem = (uint64_t)_mm_cvtsi128_si64(le);
    fr = _mm_maskz_popcnt_epi16(haspt, _mm_andnot_si128(le, _mm_set1_epi16(-1)));
    d = _mm512_maskz_sub_epi8(r, w, k->zero_c);
    d = _mm512_shuffle_epi8(d, _mm512_mask_sub_epi8(k->iota, lem, k->iota, k->one));
    n4 = wide_digits(k, d);
    if (_mm256_mask_cmpgt_epu64_mask((__mmask8)used, n4, _mm256_set1_epi64x((long long)1 << 53)))
        return -1;
    wide_store(n4,
               _mm512_castpd512_pd256(
                   _mm512_permutex2var_pd(k->p10lo, _mm512_cvtepu16_epi64(fr), k->p10hi)),
               _mm_cmpneq_epi16_mask(_mm_cvtsi64_si128((long long)mm), zero),
               (__mmask8)_mm_cmpeq_epi16_mask(va, zero), used, full, scale, vals, n_empty);
    return 0;
}

typedef struct wide_group {
    __m512i w;
    uint64_t valid, pm, mm, dm;
} wide_group;

WIDE_INLINE void wide_gather(const wide_k *k, const wide_chunk *c, __m512i ends, __m512i lens,
                             int g, wide_group *o)
{
    __m512i sel = _mm512_add_epi8(k->sel, _mm512_set1_epi8((char)(4 * g)));
    o->w = _mm512_permutex2var_epi8(
        c->before, _mm512_add_epi8(_mm512_permutexvar_epi8(sel, ends), k->back16), c->at);
    o->valid = _mm512_cmpge_epu8_mask(_mm512_add_epi8(_mm512_permutexvar_epi8(sel, lens), k->iota),
                                      k->sixteen);
    o->pm = _mm512_mask_cmpeq_epi8_mask(o->valid, o->w, k->point);
    o->mm = _mm512_mask_cmpeq_epi8_mask(o->valid, o->w, k->minus);
    o->dm = _mm512_cmple_epu8_mask(_mm512_sub_epi8(o->w, k->zero_c), k->nine);
}

WIDE_INLINE int wide_is6(const wide_group *o)
{
    const uint64_t bit8 = 0x0100010001000100u, bit15 = 0x8000800080008000u;
    uint64_t v = o->valid, pm6 = (v & bit8) << 1;
    uint64_t fv = v & ~((v << 1) & 0xfffefffefffefffeu);
    return !((o->pm ^ pm6) | (v & bit15 & ~((v & bit8) << 7)) | ((v & ~o->pm & ~o->mm) & ~o->dm) |
             (o->mm & ~fv) | ((pm6 >> 1) & ~o->dm));
}

WIDE_INLINE __m256i wide_int6(const wide_k *k, const wide_group *o, __mmask8 *neg, __mmask8 *empty)
{
    *neg = _mm_cmpneq_epi16_mask(_mm_cvtsi64_si128((long long)o->mm), _mm_setzero_si128());
    *empty = (__mmask8)(~_pext_u64(o->valid, 0x8000800080008000u) & 0xfu);
    return wide_digits(
        k,
        _mm512_shuffle_epi8(_mm512_maskz_sub_epi8(o->valid & ~o->mm, o->w, k->zero_c), k->close6));
}

WIDE_INLINE int wide_cells(const wide_k *k, const wide_chunk *c, __m512i ends, __m512i lens, int g,
                           unsigned used, int full, const double *scale, double *vals,
                           size_t *n_empty)
{
    wide_group o;
    __mmask8 neg, empty;
    __m256i n4;
    wide_gather(k, c, ends, lens, g, &o);
    if (!wide_is6(&o))
        return wide_any(k, o.w, o.valid, o.pm, o.mm, o.dm, used, full, scale, vals, n_empty);
    n4 = wide_int6(k, &o, &neg, &empty);
    wide_store(n4, _mm256_set1_pd(1e6), neg, empty, used, full, scale, vals, n_empty);
    return 0;
}

WIDE_INLINE int wide_cells8(const wide_k *k, const wide_chunk *c, __m512i ends, __m512i lens, int g,
                            unsigned used, int full, const double *scale, double *vals,
                            size_t *n_empty)
{
    wide_group a, b;
    __mmask8 na, ea, nb, eb, neg, empty;
    __m512d v;
    __m512i n8;
    wide_gather(k, c, ends, lens, g, &a);
    wide_gather(k, c, ends, lens, g + 1, &b);
    if (!wide_is6(&a) || !wide_is6(&b)) {
        if (wide_any(k, a.w, a.valid, a.pm, a.mm, a.dm, 0xfu, 1, scale, vals, n_empty))
            return -1;
        return wide_any(k, b.w, b.valid, b.pm, b.mm, b.dm, used >> 4, full, scale + 4, vals + 4,
                        n_empty);
    }
    n8 = _mm512_inserti64x4(_mm512_castsi256_si512(wide_int6(k, &a, &na, &ea)),
                            wide_int6(k, &b, &nb, &eb), 1);
    neg = (__mmask8)(na | nb << 4);
    empty = (__mmask8)((ea | eb << 4) & used);
    v = _mm512_div_pd(_mm512_cvtepu64_pd(n8), _mm512_set1_pd(1e6));
    v = _mm512_mask_xor_pd(v, neg, v, _mm512_set1_pd(-0.0));
    if (full) {
        v = _mm512_mask_mov_pd(_mm512_mul_pd(v, _mm512_loadu_pd(scale)), empty,
                               _mm512_set1_pd(NAN));
        _mm512_storeu_pd(vals, v);
    } else {
        v = _mm512_mul_pd(v, _mm512_maskz_loadu_pd((__mmask8)used, scale));
        v = _mm512_mask_mov_pd(v, empty, _mm512_set1_pd(NAN));
        _mm512_mask_storeu_pd(vals, (__mmask8)used, v);
    }
    *n_empty += (size_t)__builtin_popcount(empty);
    return 0;
}

/* The ends and lengths of the first `take` (>= 1) cells that end in the
 * step, in bytes 0..take-1 of *ends, *lens (the last end moved back by
 * `cr`); `carry` is where the separator before the first is, relative to
 * the step (-1 .. -128). -1 when a cell is over 16 bytes. */
WIDE_INLINE int wide_ends(const wide_k *k, const wide_chunk *c, int take, int cr, int carry,
                          __m512i *ends, __m512i *lens)
{
    uint64_t in = low_bits(take);
    __m512i e = _mm512_maskz_compress_epi8(c->sep, k->iota64), before, l;
    if (cr)
        e = _mm512_mask_sub_epi8(e, (uint64_t)1 << (take - 1), e, k->one);
    /* len_j = e_j - e_(j-1) - 1, e_(-1) = carry */
    before =
        _mm512_mask_mov_epi8(_mm512_permutexvar_epi8(k->prev, e), 1, _mm512_set1_epi8((char)carry));
    l = _mm512_sub_epi8(e, _mm512_add_epi8(before, k->one));
    if (_mm512_mask_cmpgt_epu8_mask(in, l, k->sixteen))
        return -1;
    *ends = e;
    *lens = _mm512_maskz_mov_epi8(in, l); /* the lanes after them: no cell */
    return 0;
}

/* The cells that end in one step, the row's last among them when `last`
 * (then exactly `take` of them, the last at the row's end). 0, or -1. */
WIDE_INLINE int wide_step(const wide_k *k, const wide_chunk *c, const char *base, int take,
                          int last, int carry, const double *scale, double *vals, size_t room,
                          size_t *n_empty, const char **after)
{
    __m512i ends, lens;
    int cr = 0;
    if (last) {
        unsigned e_last = (unsigned)__builtin_ctzll(_pdep_u64((uint64_t)1 << (take - 1), c->sep));
        uint64_t upto = e_last >= 63 ? ~(uint64_t)0 : ((uint64_t)2 << e_last) - 1u;
        int start =
            take > 1 ? __builtin_ctzll(_pdep_u64((uint64_t)1 << (take - 2), c->sep)) : carry;
        /* the row's last cell ends at its line end, and only it */
        if ((c->nl & upto) != (uint64_t)1 << e_last)
            return -1;
        cr = (int)e_last - 1 > start && base[(int)e_last - 1] == '\r';
        *after = base + e_last + 1;
    } else if (c->nl) {
        return -1;
    }
    if (wide_ends(k, c, take, cr, carry, &ends, &lens))
        return -1;
    for (int g = 0; 4 * g < take; g += 2) {
        int nu = take - 4 * g > 8 ? 8 : take - 4 * g;
        if (nu > 4 ? wide_cells8(k, c, ends, lens, g, (1u << nu) - 1u, (size_t)(4 * g + 8) <= room,
                                 scale + 4 * g, vals + 4 * g, n_empty)
                   : wide_cells(k, c, ends, lens, g, (1u << nu) - 1u, (size_t)(4 * g + 4) <= room,
                                scale + 4 * g, vals + 4 * g, n_empty))
            return -1;
    }
    return 0;
}

WIDE_TARGET int gelos_csv_cells_wide(const char *p, const char *end, const char *lim, size_t n,
                                     const double *scale, double *vals, size_t *n_empty,
                                     const char **after)
{
    size_t k = 0, empty = 0;
    int carry = -1; /* the separator before the step's first cell, relative to the step */
    const char *base = p, *stop = NULL;
    wide_k K;
    wide_chunk c;
    wide_k_init(&K);
    c.at = _mm512_setzero_si512();
    for (;;) {
        size_t left = n - k;
        int have, take;
        c.before = c.at;
        wide_load(&K, &c, base, end, lim);
        have = __builtin_popcountll(c.sep);
        take = (size_t)have >= left ? (int)left : have;
        if (take && wide_step(&K, &c, base, take, (size_t)have >= left, carry, scale + k, vals + k,
                              n - k, &empty, &stop))
            return -1;
        k += (size_t)take;
        if (k == n)
            break;
        carry = have ? 63 - __builtin_clzll(c.sep) - 64 : carry - 64;
        if (carry < -128)
            carry = -128; /* a cell of over 16 bytes, whatever its length */
        base += 64;
        if (base > end)
            return -1;
    }
    *after = stop > end ? end : stop;
    *n_empty += empty;
    return 0;
}

WIDE_TARGET void gelos_csv_nan_bits(const double *v, size_t n, uint64_t *bits)
{
    for (size_t w = 0; 64 * w < n; w++) {
        uint64_t x = 0;
        for (size_t j = 0; j < 8 && 64 * w + 8 * j < n; j++) {
            size_t i = 64 * w + 8 * j;
            __mmask8 in = (__mmask8)(n - i >= 8 ? 0xffu : (1u << (n - i)) - 1u);
            __m512d a = _mm512_maskz_loadu_pd(in, v + i);
            x |= (uint64_t)_mm512_mask_cmp_pd_mask(in, a, a, _CMP_UNORD_Q) << (8 * j);
        }
        bits[w] = x;
    }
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

void gelos_csv_nan_bits(const double *v, size_t n, uint64_t *bits)
{
    for (size_t i = 0; i < n; i++) {
        if (i % 64 == 0)
            bits[i / 64] = 0;
        bits[i / 64] |= (uint64_t)(v[i] != v[i]) << (i % 64);
    }
}

#endif
