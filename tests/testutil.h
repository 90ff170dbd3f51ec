/* A tiny test harness: CHECK macros that report file:line and keep going,
 * and the exit convention CTest reads (0 pass, 1 fail, 77 skipped); the
 * seeded generators and the whole-file read the tests share. */
#ifndef GELOS_TESTUTIL_H
#define GELOS_TESTUTIL_H

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int tu_failures = 0;
static int tu_checks = 0;

#define CHECK(cond)                                                                                \
    do {                                                                                           \
        tu_checks++;                                                                               \
        if (!(cond)) {                                                                             \
            tu_failures++;                                                                         \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);               \
        }                                                                                          \
    } while (0)

#define CHECK_MSG(cond, ...)                                                                       \
    do {                                                                                           \
        tu_checks++;                                                                               \
        if (!(cond)) {                                                                             \
            tu_failures++;                                                                         \
            fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond);               \
            fprintf(stderr, __VA_ARGS__);                                                          \
            fputc('\n', stderr);                                                                   \
        }                                                                                          \
    } while (0)

/* A call returning gelos_status that must succeed; prints the diagnostic. */
#define CHECK_OK(call, diagp)                                                                      \
    do {                                                                                           \
        tu_checks++;                                                                               \
        gelos_status tu_st_ = (call);                                                              \
        if (tu_st_ != GELOS_OK) {                                                                  \
            char tu_buf_[2048];                                                                    \
            tu_failures++;                                                                         \
            gelos_diag_format((diagp), tu_buf_, sizeof tu_buf_);                                   \
            fprintf(stderr, "%s:%d: %s failed: %s: %s\n", __FILE__, __LINE__, #call,               \
                    gelos_status_str(tu_st_), tu_buf_);                                            \
        }                                                                                          \
    } while (0)

#define CHECK_NEAR(a, b, tol)                                                                      \
    do {                                                                                           \
        double tu_a_ = (a), tu_b_ = (b);                                                           \
        tu_checks++;                                                                               \
        if (!(fabs(tu_a_ - tu_b_) <= (tol))) {                                                     \
            tu_failures++;                                                                         \
            fprintf(stderr, "%s:%d: CHECK_NEAR failed: %s = %.9g, %s = %.9g (tol %g)\n", __FILE__, \
                    __LINE__, #a, tu_a_, #b, tu_b_, (double)(tol));                                \
        }                                                                                          \
    } while (0)

#define TU_SKIP 77

#ifdef GELOS_SHARED_DATA /* tests declared by gelos_test() */
/* Path of ../shared/data/<sub>, or NULL (and a message) when absent. */
static inline const char *tu_shared_data(const char *sub, char *buf, size_t n)
{
    snprintf(buf, n, "%s/%s", GELOS_SHARED_DATA, sub);
    FILE *f = fopen(buf, "rb");
    if (!f) {
        fprintf(stderr, "skipped: %s not found (the shared real-data folder is absent)\n", buf);
        return NULL;
    }
    fclose(f);
    return buf;
}
#endif

/* ---- seeded generators ---------------------------------------------------
 * Each test keeps its own state (and seed), so the numbers it draws do not
 * depend on what other tests draw. */

/* Marsaglia's xorshift64 (shifts 13, 7, 17): steps *s and returns the new
 * state. *s must not be 0. */
static inline uint64_t tu_xorshift64(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return *s;
}

/* The next tu_xorshift64 state's top 53 bits as a double in [0, 1). */
static inline double tu_xorshift64_unit(uint64_t *s)
{
    return (double)(tu_xorshift64(s) >> 11) / 9007199254740992.0;
}

/* The next tu_xorshift64 state's top 53 bits and a half, over 2^53: the
 * middle of one of 2^53 equal steps of (0, 1), so never 0 (a log of it is
 * finite). */
static inline double tu_xorshift64_mid(uint64_t *s)
{
    return ((double)(tu_xorshift64(s) >> 11) + 0.5) * 0x1.0p-53;
}

/* A standard normal by Box-Muller from two tu_xorshift64_unit draws (the
 * first moved off 0 by 1e-300 so its log is finite); the cosine half only. */
static inline double tu_xorshift64_normal(uint64_t *s)
{
    double u = tu_xorshift64_unit(s) + 1e-300, v = tu_xorshift64_unit(s);
    return sqrt(-2 * log(u)) * cos(2 * 3.14159265358979323846 * v);
}

/* Vigna's xorshift64* (shifts 12, 25, 27, then the multiplier
 * 2685821657736338717): steps *s and returns the scrambled output (the
 * state itself is not the output). *s must not be 0. */
static inline uint64_t tu_xorshift64star(uint64_t *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return *s * 2685821657736338717ull;
}

/* The next tu_xorshift64star output's top 53 bits as a double in [0, 1). */
static inline double tu_xorshift64star_unit(uint64_t *s)
{
    return (double)(tu_xorshift64star(s) >> 11) / 9007199254740992.0;
}

/* ---- whole files ---------------------------------------------------------- */

/* The file at path read whole into a malloc'd buffer of its length plus pad
 * bytes (at least 1 byte allocated), the pad bytes 0. Returns the buffer
 * (the caller frees it) with its length in *n (when n is not NULL), or NULL
 * with *n = 0 when the file cannot be opened, sized or read in full. */
static inline void *tu_slurp_pad(const char *path, size_t *n, size_t pad)
{
    FILE *f = fopen(path, "rb");
    unsigned char *b = NULL;
    long len = -1;
    if (n)
        *n = 0;
    if (!f)
        return NULL;
    if (fseek(f, 0, SEEK_END) == 0 && (len = ftell(f)) >= 0 && fseek(f, 0, SEEK_SET) == 0)
        b = malloc((size_t)len + pad > 0 ? (size_t)len + pad : 1);
    if (b && fread(b, 1, (size_t)len, f) != (size_t)len) {
        free(b);
        b = NULL;
    }
    fclose(f);
    if (!b)
        return NULL;
    memset(b + len, 0, pad);
    if (n)
        *n = (size_t)len;
    return b;
}

/* A text file read whole (tu_slurp_pad with one pad byte): the buffer is
 * NUL-terminated, so string functions may read it; *n excludes the NUL. */
static inline void *tu_slurp(const char *path, size_t *n)
{
    return tu_slurp_pad(path, n, 1);
}

/* A file read whole into a buffer of exactly its length (tu_slurp_pad with
 * no pad), so that AddressSanitizer reports a reader that reads past its end. */
static inline void *tu_slurp_exact(const char *path, size_t *n)
{
    return tu_slurp_pad(path, n, 0);
}

static inline int tu_finish(const char *name)
{
    printf("%s: %d checks, %d failed\n", name, tu_checks, tu_failures);
    return tu_failures ? 1 : 0;
}

#endif
