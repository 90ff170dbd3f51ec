/* gelos — the full-context label formats of the face and head streams:
 * what annotate writes into the HTS corpus and what generation asks the
 * decision trees about. Writer and parser: io/fullctx.c.
 *
 *   face   L-C+R               L, C, R in {A, B, C}, or x before the first
 *                              / after the last unit.      e.g.  x-A+B
 *   head   LL^L-C+R=RR@P_N     LL, L, C, R, RR in {neutral, osc, x} (the
 *                              two units before, the unit, the two after);
 *                              P = 1-based position of an oscillation in its
 *                              laugh, N = oscillations in that laugh, 1..4,
 *                              or 5 for five or more (the paper groups them);
 *                              both x for a neutral unit.
 *                              e.g.  neutral^osc-osc+osc=osc@2_5
 *
 * No label starts with a digit and every label is shorter than
 * GELOS_FULLCTX_MAX bytes (hts_engine's limit is 1024).
 */
#ifndef GELOS_FULLCTX_H
#define GELOS_FULLCTX_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GELOS_FULLCTX_MAX 1024

/* A unit outside the sequence (the "x" context). */
#define GELOS_CTX_NONE (-1)

/* Face classes 0, 1, 2 (segment's GELOS_CLASS_A/B/C) -> "A", "B", "C";
 * anything else "x". */
GELOS_API const char *gelos_face_class_name(int cls);
/* "A" / "B" / "C" -> 0 / 1 / 2 from the n bytes at s; -1 otherwise. */
GELOS_API int gelos_face_class_parse(const char *s, size_t n);

/* Head units 0 (neutral), 1 (osc) -> "neutral", "osc"; -1 -> "x". */
GELOS_API const char *gelos_head_ctx_name(int cls);
/* "neutral" / "osc" -> 0 / 1; -1 otherwise. */
GELOS_API int gelos_head_ctx_parse(const char *s, size_t n);

/* The oscillation count as the labels carry it: 5 for five or more. */
static inline unsigned gelos_fullctx_osc_group(unsigned count)
{
    return count >= 5 ? 5u : count;
}

/* Face label of class c between left and right (GELOS_CTX_NONE for x)
 * into buf[size]; returns the length it needed (as snprintf). */
GELOS_API size_t gelos_fullctx_face(int left, int c, int right, char *buf, size_t size);

/* Head label into buf[size]: ctx[0..4] = LL, L, C, R, RR (0 neutral, 1
 * osc, GELOS_CTX_NONE x); pos and count are written for an oscillation
 * (count grouped at 5), x for a neutral unit. Returns the length needed. */
GELOS_API size_t gelos_fullctx_head(const int ctx[5], unsigned pos, unsigned count, char *buf,
                                    size_t size);

/* One head label read back. */
typedef struct gelos_fullctx_head_label {
    int ctx[5];     /* LL, L, C, R, RR: 0, 1 or GELOS_CTX_NONE */
    unsigned pos;   /* 0 for x */
    unsigned count; /* 1..5, 0 for x */
} gelos_fullctx_head_label;

/* Parse a face label "L-C+R" (*left, *c, *right receive the classes,
 * GELOS_CTX_NONE for x; C must be a class). GELOS_ERR_FORMAT otherwise. */
GELOS_API gelos_status gelos_fullctx_face_parse(const char *label, int *left, int *c, int *right);
/* Parse a head label. GELOS_ERR_FORMAT when it is not of the form above
 * (C must be a unit; an oscillation needs P >= 1 and N in 1..5, a neutral
 * unit x and x). */
GELOS_API gelos_status gelos_fullctx_head_parse(const char *label, gelos_fullctx_head_label *out);

#ifdef __cplusplus
}
#endif
#endif
