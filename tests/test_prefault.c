/* io_prefault (io/prefault.h): the pages of a range not yet mapped are
 * mapped, the mapped ones and the contents left as they were, ranges
 * under four pages left alone. Mapping is seen with mincore. Skipped (77)
 * where the kernel has no MADV_POPULATE_WRITE (before Linux 5.14) or the
 * build does not ask for it (off Linux). */
#define _DEFAULT_SOURCE /* madvise, mincore, MAP_ANONYMOUS */
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "prefault.h"

static int fails;

#define CHECK(c, ...)                                                                              \
    do {                                                                                           \
        if (!(c)) {                                                                                \
            fails++;                                                                               \
            printf("FAIL %s:%d: ", __FILE__, __LINE__);                                            \
            printf(__VA_ARGS__);                                                                   \
            printf("\n");                                                                          \
        }                                                                                          \
    } while (0)

/* pages of [p, p + n*pg) mapped */
static size_t mapped(unsigned char *p, size_t n, size_t pg)
{
    unsigned char vec[1100];
    size_t i, k = 0;
    if (n > sizeof vec || mincore(p, n * pg, vec) != 0)
        return (size_t)-1;
    for (i = 0; i < n; i++)
        k += vec[i] & 1u;
    return k;
}

int main(void)
{
    size_t pg = (size_t)sysconf(_SC_PAGESIZE), n = 1037, i, got;
    unsigned char *p;
#if !defined(__linux__) || !defined(MADV_POPULATE_WRITE)
    printf("no MADV_POPULATE_WRITE in this build: skipped\n");
    return 77;
#endif
    p = mmap(NULL, n * pg, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) {
        printf("FAIL: mmap of %zu pages\n", n);
        return 1;
    }
    if (madvise(p, pg, MADV_POPULATE_WRITE) != 0) {
        printf("the kernel refuses MADV_POPULATE_WRITE: skipped\n");
        return 77;
    }
    /* page 0 is mapped now; map every third page from 100 on, with
     * contents that must survive */
    for (i = 100; i < n; i += 3)
        memset(p + i * pg, (int)(i & 0xff) | 1, pg);
    CHECK(mapped(p, n, pg) == 1 + (n - 100 + 2) / 3, "%zu pages mapped before", mapped(p, n, pg));
    /* under four pages: nothing */
    got = io_prefault(p + 10 * pg, 3 * pg + pg / 2);
    CHECK(got == 0, "a range of 3.5 pages: %zu pages asked for", got);
    CHECK(mapped(p + 10 * pg, 4, pg) == 0, "a range of 3.5 pages was mapped");
    /* a range starting and ending inside a page: only its whole pages */
    got = io_prefault(p + 20 * pg + 1, 10 * pg);
    CHECK(got == 9, "[20p+1, 30p+1): %zu pages asked for, 9 expected", got);
    CHECK(mapped(p + 20 * pg, 1, pg) == 0 && mapped(p + 21 * pg, 9, pg) == 9 &&
              mapped(p + 30 * pg, 1, pg) == 0,
          "[20p+1, 30p+1): not pages 21-29 alone mapped");
    /* the whole, across more than one batch of mincore: only the pages not
     * mapped yet are asked for */
    got = io_prefault(p, n * pg);
    CHECK(got == n - 1 - 9 - (n - 100 + 2) / 3, "the whole: %zu pages asked for, %zu expected", got,
          n - 1 - 9 - (n - 100 + 2) / 3);
    CHECK(mapped(p, n, pg) == n, "the whole: %zu of %zu pages mapped", mapped(p, n, pg), n);
    for (i = 100; i < n; i += 3)
        CHECK(p[i * pg] == ((i & 0xff) | 1) && p[i * pg + pg - 1] == ((i & 0xff) | 1),
              "page %zu's contents changed", i);
    CHECK(p[50 * pg] == 0 && p[1035 * pg + pg - 1] == 0, "a fresh page is not zero");
    /* all mapped: nothing asked for */
    got = io_prefault(p, n * pg);
    CHECK(got == 0, "all mapped: %zu pages asked for", got);
    CHECK(io_prefault(NULL, n * pg) == 0, "NULL: pages asked for");
    munmap(p, n * pg);
    if (fails)
        return 1;
    printf("ok: io_prefault maps the pages not mapped and only those\n");
    return 0;
}
