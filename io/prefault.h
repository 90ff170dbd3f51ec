/* gelos — fresh memory mapped in one call. Internal to io/: the capture
 * readers write arrays as large as the file they read into memory just
 * allocated, and on a virtual machine a page fault per page of it is dear
 * (a tenth of the reading time on the project's machine, bench/README.md);
 * madvise(MADV_POPULATE_WRITE) maps the pages of a range in one call. A
 * hint: where the kernel lacks it or refuses it, nothing changes (the
 * pages are then mapped as they are written, as before), and the contents
 * of the range are never touched. */
#ifndef GELOS_PREFAULT_H
#define GELOS_PREFAULT_H

#include <stddef.h>
#include <stdint.h>
#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

/* The whole pages inside [p, p + n); ranges under 4 pages are left alone
 * (the call would cost what it saves). */
static inline void io_prefault(void *p, size_t n)
{
#if defined(__linux__) && defined(MADV_POPULATE_WRITE)
    long pg = sysconf(_SC_PAGESIZE);
    uintptr_t a, e;
    if (!p || pg <= 0 || n < (size_t)pg * 4)
        return;
    a = ((uintptr_t)p + (uintptr_t)pg - 1u) & ~((uintptr_t)pg - 1u);
    e = ((uintptr_t)p + n) & ~((uintptr_t)pg - 1u);
    if (e > a)
        (void)madvise((void *)a, e - a, MADV_POPULATE_WRITE);
#else
    (void)p;
    (void)n;
#endif
}

#endif
