/* gelos — fresh memory mapped in one call. Internal to io/: the capture
 * readers write arrays as large as the file they read into memory just
 * allocated, and on a virtual machine a page fault per page of it is dear
 * (a tenth of the reading time on the project's machine, bench/README.md).
 * io_prefault maps the pages of a range that are not mapped yet with one
 * madvise(MADV_POPULATE_WRITE) per run of them, after asking mincore which
 * they are: memory the allocator hands out again is mostly mapped already,
 * and populating mapped pages walks them for nothing (a tenth of the C3D
 * reader's time on the corpus when every range was populated whole). A
 * hint: where the kernel lacks either call or refuses it, nothing changes
 * (the pages are then mapped as they are written), and the contents of the
 * range are never touched. tests/test_prefault.c holds it. */
#ifndef GELOS_PREFAULT_H
#define GELOS_PREFAULT_H

#include <stddef.h>

/* The whole pages inside [p, p + n); ranges under 4 pages are left alone
 * (the calls would cost what they save). Returns the number of pages it
 * asked the kernel to map (0 where it could not ask). */
size_t io_prefault(void *p, size_t n);

#endif
