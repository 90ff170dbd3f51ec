/* gelos — the C locale for the library's own text, whatever the host set.
 *
 * setlocale() is process-wide, and a host program (any GUI toolkit) may call
 * it, even from another thread while gelos is writing. uselocale() installs
 * a locale for the calling thread only, and a thread with its own locale is
 * not affected by setlocale() anywhere else; so every printf or strtod whose
 * text reaches a file or is read back runs between gelos_clocale_enter and
 * gelos_clocale_leave, and sees '.' as the decimal point. The locale object
 * is made once (pthread_once); glibc's newlocale() for "C" returns its
 * built-in object without allocating, and should it fail anyway the callers
 * fall back to swapping the decimal point by hand.
 */
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "clocale.h"
#include "gelos_core.h"
#include "gelos_text.h"

static pthread_once_t c_once = PTHREAD_ONCE_INIT;
static locale_t c_loc = (locale_t)0;

static void c_make(void)
{
    c_loc = newlocale(LC_ALL_MASK, "C", (locale_t)0);
}

int gelos_clocale_enter(locale_t *old)
{
    locale_t prev;
    if (pthread_once(&c_once, c_make) != 0 || c_loc == (locale_t)0)
        return 0;
    prev = uselocale(c_loc);
    if (prev == (locale_t)0)
        return 0;
    *old = prev;
    return 1;
}

void gelos_clocale_leave(locale_t old)
{
    uselocale(old);
}

int gelos_vsnprintf_c(char *buf, size_t n, const char *fmt, va_list ap)
{
    locale_t old;
    int in = gelos_clocale_enter(&old), r;
    r = vsnprintf(buf, n, fmt, ap);
    if (in)
        gelos_clocale_leave(old);
    return r;
}

int gelos_snprintf_c(char *buf, size_t n, const char *fmt, ...)
{
    va_list ap;
    int r;
    va_start(ap, fmt);
    r = gelos_vsnprintf_c(buf, n, fmt, ap);
    va_end(ap);
    return r;
}

int gelos_vfprintf_c(FILE *f, const char *fmt, va_list ap)
{
    locale_t old;
    int in = gelos_clocale_enter(&old), r;
    r = vfprintf(f, fmt, ap);
    if (in)
        gelos_clocale_leave(old);
    return r;
}

int gelos_fprintf_c(FILE *f, const char *fmt, ...)
{
    va_list ap;
    int r;
    va_start(ap, fmt);
    r = gelos_vfprintf_c(f, fmt, ap);
    va_end(ap);
    return r;
}

double gelos_strtod_c(const char *s, char **end)
{
    locale_t old;
    int in = gelos_clocale_enter(&old);
    double v = strtod(s, end);
    if (in)
        gelos_clocale_leave(old);
    return v;
}
