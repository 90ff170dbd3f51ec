/* A tiny test harness: CHECK macros that report file:line and keep going,
 * and the exit convention CTest reads (0 pass, 1 fail, 77 skipped). */
#ifndef GELOS_TESTUTIL_H
#define GELOS_TESTUTIL_H

#include <math.h>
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

static inline int tu_finish(const char *name)
{
    printf("%s: %d checks, %d failed\n", name, tu_checks, tu_failures);
    return tu_failures ? 1 : 0;
}

#endif
