/* gelos — core: small numerical kernels shared by the stages, header-only
 * so loops over them vectorise (and the x86-64 AVX2 clones of the stages
 * get their own copy inlined). */
#ifndef GELOS_NUMERIC_H
#define GELOS_NUMERIC_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#if defined(__GNUC__) || defined(__clang__)
#define GELOS_NUM_INLINE static inline __attribute__((always_inline))
#else
#define GELOS_NUM_INLINE static inline
#endif

/* e^x for x <= 0, exactly 0 below -40: a term e^-40 (< 2^-57) relative
 * to the largest term of a log-sum-exp changes neither the sum nor any
 * statistic of the M-step in double precision. x = m ln 2 + r with
 * |r| <= ln(2)/2 and e^x = 2^m e^r; e^r by the polynomial of degree 11
 * interpolating it at the Chebyshev nodes of [-ln(2)/2, ln(2)/2]
 * (coefficients computed in 80-digit arithmetic; within 0.72 ulp there
 * in exact arithmetic), 2^m written as exponent bits. Evaluated in doubles
 * the result is within 1.25 ulp of e^x. No branches and no table, so loops
 * over it vectorise. Checked against libm's exp and long double expl on
 * [-40, 0] in test_segment. */
GELOS_NUM_INLINE double gelos_exp_nonpos(double x)
{
    const double shift = 0x1.8p52, log2e = 0x1.71547652b82fep0;
    const double ln2_hi = 0x1.62e42fefa0000p-1, ln2_lo = 0x1.cf79abc9e3b3ap-40;
    double xc = isless(x, -40.0) ? -40.0 : x, m, r, p, scale;
    uint64_t bits;
    /* m = round(x / ln 2) in [-58, 0]: its 6 bits times ln2_hi's 36 are
     * exact */
    m = (xc * log2e + shift) - shift;
    r = (xc - m * ln2_hi) - m * ln2_lo;
    p = 0x1.af631d0059becp-26;
    p = p * r + 0x1.28b4057f44145p-22;
    p = p * r + 0x1.71ddf5749d126p-19;
    p = p * r + 0x1.a01991ac8730ap-16;
    p = p * r + 0x1.a01a01b14378fp-13;
    p = p * r + 0x1.6c16c187fbe02p-10;
    p = p * r + 0x1.111111110f225p-7;
    p = p * r + 0x1.555555554f0cfp-5;
    p = p * r + 0x1.555555555555ap-3;
    p = p * r + 0x1.0000000000011p-1;
    p = p * r + 1.0;
    p = p * r + 1.0;
    bits = (uint64_t)((int32_t)m + 1023) << 52;
    memcpy(&scale, &bits, sizeof scale);
    return isless(x, -40.0) ? 0.0 : p * scale;
}

#endif
