/* Inside the OpenCV module (gelos-opencv.so): the few gelos calls that
 * cv_adapter.cc makes, forwarded to the host table render hands over when
 * it loads the module (cv_backend.h). The module's version script keeps
 * these local, so they never stand in for the program's own. */
#include <stdarg.h>

#include "cv_backend.h"

static const rnd_cv_host *host;

void rnd_cv_host_set(const rnd_cv_host *h);
void rnd_cv_host_set(const rnd_cv_host *h)
{
    host = h;
}

gelos_status gelos_diag_set(gelos_diag *d, gelos_status st, const char *path, unsigned long line,
                            unsigned long column, long long offset, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    st = host->diag_vset(d, st, path, line, column, offset, fmt, ap);
    va_end(ap);
    return st;
}

void *gelos_malloc(size_t size)
{
    return host->malloc_fn(size);
}
void *gelos_calloc(size_t count, size_t size)
{
    return host->calloc_fn(count, size);
}
void gelos_free(void *ptr)
{
    host->free_fn(ptr);
}

gelos_status gelos_write_file_atomic(const char *path, const void *data, size_t n, gelos_diag *d)
{
    return host->write_file_atomic(path, data, n, d);
}

gelos_video_kind gelos_video_kind_of(const char *path)
{
    return host->video_kind_of(path);
}
