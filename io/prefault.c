/* gelos — fresh memory mapped in one call (prefault.h). */
#define _DEFAULT_SOURCE /* madvise, mincore */
#include "prefault.h"

#include <stdint.h>
#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

#if defined(__linux__) && defined(MADV_POPULATE_WRITE)
#define PREFAULT_BATCH 512u /* pages asked of mincore at a time */

static size_t populate(uintptr_t a, size_t pages, size_t pg)
{
    return madvise((void *)a, pages * pg, MADV_POPULATE_WRITE) == 0 ? pages : 0;
}

size_t io_prefault(void *p, size_t n)
{
    long sz = sysconf(_SC_PAGESIZE);
    size_t pg = sz > 0 ? (size_t)sz : 0, pages, done = 0, at;
    uintptr_t a, e;
    unsigned char vec[PREFAULT_BATCH];
    if (!p || !pg || n < pg * 4)
        return 0;
    a = ((uintptr_t)p + pg - 1u) & ~(uintptr_t)(pg - 1u);
    e = ((uintptr_t)p + n) & ~(uintptr_t)(pg - 1u);
    if (e <= a)
        return 0;
    pages = (size_t)(e - a) / pg;
    for (at = 0; at < pages; at += PREFAULT_BATCH) {
        size_t k = pages - at < PREFAULT_BATCH ? pages - at : PREFAULT_BATCH, i = 0;
        uintptr_t b = a + at * pg;
        if (mincore((void *)b, k * pg, vec) != 0) {
            done += populate(b, k, pg);
            continue;
        }
        /* each run of pages not mapped yet, in one call */
        while (i < k) {
            size_t j;
            if (vec[i] & 1u) {
                i++;
                continue;
            }
            for (j = i + 1; j < k && !(vec[j] & 1u); j++)
                ;
            done += populate(b + i * pg, j - i, pg);
            i = j;
        }
    }
    return done;
}
#else
size_t io_prefault(void *p, size_t n)
{
    (void)p;
    (void)n;
    return 0;
}
#endif
