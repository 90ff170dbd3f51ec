/* The one allocation hook. Tests install an allocator that fails the k-th
 * call to check every unwind path. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_core.h"

static void *default_malloc(size_t size, void *ud)
{
    (void)ud;
    return malloc(size);
}

static void *default_realloc(void *ptr, size_t size, void *ud)
{
    (void)ud;
    return realloc(ptr, size);
}

static void default_free(void *ptr, void *ud)
{
    (void)ud;
    free(ptr);
}

static gelos_allocator g_alloc = {default_malloc, default_realloc, default_free, NULL};

void gelos_set_allocator(const gelos_allocator *a)
{
    if (a && a->malloc_fn && a->realloc_fn && a->free_fn)
        g_alloc = *a;
    else
        g_alloc = (gelos_allocator){default_malloc, default_realloc, default_free, NULL};
}

void *gelos_malloc(size_t size)
{
    /* malloc(0) may return NULL legitimately; always ask for one byte so a
     * NULL result means failure. */
    return g_alloc.malloc_fn(size ? size : 1, g_alloc.ud);
}

void *gelos_mallocarray(size_t count, size_t size)
{
    size_t total;
    if (gelos_mul_overflow(count, size, &total))
        return NULL;
    return gelos_malloc(total);
}

void *gelos_calloc(size_t count, size_t size)
{
    size_t total;
    void *p;
    if (gelos_mul_overflow(count, size, &total))
        return NULL;
    p = gelos_malloc(total);
    if (p)
        memset(p, 0, total);
    return p;
}

void *gelos_reallocarray(void *ptr, size_t count, size_t size)
{
    size_t total;
    if (gelos_mul_overflow(count, size, &total))
        return NULL;
    if (!ptr)
        return gelos_malloc(total);
    return g_alloc.realloc_fn(ptr, total ? total : 1, g_alloc.ud);
}

void *gelos_grow(void *v, size_t *cap, size_t need, size_t size, size_t first)
{
    size_t nc;
    void *nv;
    if (need <= *cap)
        return v;
    nc = *cap > SIZE_MAX / 2 ? SIZE_MAX : 2 * *cap;
    if (nc < first)
        nc = first;
    if (nc < need)
        nc = need;
    nv = gelos_reallocarray(v, nc, size);
    if (!nv)
        return NULL;
    *cap = nc;
    return nv;
}

void gelos_free(void *ptr)
{
    if (ptr)
        g_alloc.free_fn(ptr, g_alloc.ud);
}

char *gelos_strndup(const char *s, size_t n)
{
    size_t len = 0;
    char *p;
    if (!s)
        return NULL;
    while (len < n && s[len])
        len++;
    p = gelos_malloc(len + 1);
    if (!p)
        return NULL;
    memcpy(p, s, len);
    p[len] = '\0';
    return p;
}

char *gelos_strdup(const char *s)
{
    return s ? gelos_strndup(s, strlen(s)) : NULL;
}

char *gelos_asprintf(const char *fmt, ...)
{
    va_list ap;
    int len;
    char *p;
    va_start(ap, fmt);
    len = gelos_vsnprintf_c(NULL, 0, fmt, ap);
    va_end(ap);
    if (len < 0)
        return NULL;
    p = gelos_malloc((size_t)len + 1);
    if (!p)
        return NULL;
    va_start(ap, fmt);
    gelos_vsnprintf_c(p, (size_t)len + 1, fmt, ap);
    va_end(ap);
    return p;
}
