/* Diagnostics: where and why. No heap, so filling one never fails. */
#include <stdio.h>
#include <string.h>

#include "gelos_core.h"

void gelos_diag_init(gelos_diag *d)
{
    if (!d)
        return;
    memset(d, 0, sizeof *d);
    d->offset = -1;
}

gelos_status gelos_diag_vset(gelos_diag *d, gelos_status st, const char *path, unsigned long line,
                             unsigned long column, long long offset, const char *fmt, va_list ap)
{
    if (!d)
        return st;
    d->status = st;
    snprintf(d->path, sizeof d->path, "%s", path ? path : "");
    d->line = line;
    d->column = column;
    d->offset = offset;
    if (fmt)
        gelos_vsnprintf_c(d->message, sizeof d->message, fmt, ap);
    else
        snprintf(d->message, sizeof d->message, "%s", gelos_status_str(st));
    return st;
}

gelos_status gelos_diag_set(gelos_diag *d, gelos_status st, const char *path, unsigned long line,
                            unsigned long column, long long offset, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    gelos_diag_vset(d, st, path, line, column, offset, fmt, ap);
    va_end(ap);
    return st;
}

void gelos_diag_prefix(gelos_diag *d, const char *fmt, ...)
{
    char pre[512];
    char old[sizeof d->message];
    va_list ap;
    if (!d)
        return;
    va_start(ap, fmt);
    gelos_vsnprintf_c(pre, sizeof pre, fmt, ap);
    va_end(ap);
    size_t np = strlen(pre), room = sizeof d->message - 1;
    memcpy(old, d->message, sizeof old);
    if (np > room)
        np = room;
    memcpy(d->message, pre, np);
    size_t no = strnlen(old, sizeof old);
    if (no > room - np)
        no = room - np;
    memcpy(d->message + np, old, no);
    d->message[np + no] = '\0';
}

/* Keep `text` issued `times` times: a repeat of a kept text, a new slot,
 * or only counted when every slot is taken. */
static void warn_keep(gelos_diag *d, const char *text, unsigned times)
{
    unsigned i;
    for (i = 0; i < d->n_kept && i < GELOS_DIAG_MAX_WARN; i++)
        if (strcmp(d->warn[i], text) == 0) {
            d->warn_times[i] += d->warn_times[i] <= (unsigned)-1 - times ? times : 0;
            break;
        }
    if (i == d->n_kept && i < GELOS_DIAG_MAX_WARN) {
        snprintf(d->warn[i], sizeof d->warn[0], "%s", text);
        d->warn_times[i] = times;
        d->n_kept++;
    }
    d->n_warn += d->n_warn <= (unsigned)-1 - times ? times : 0;
}

void gelos_diag_warn(gelos_diag *d, const char *fmt, ...)
{
    char text[sizeof d->warn[0]];
    va_list ap;
    if (!d)
        return;
    va_start(ap, fmt);
    gelos_vsnprintf_c(text, sizeof text, fmt, ap);
    va_end(ap);
    warn_keep(d, text, 1);
}

void gelos_diag_take_warnings(gelos_diag *to, const gelos_diag *from)
{
    unsigned i, kept = 0;
    if (!to || !from || to == from)
        return;
    for (i = 0; i < from->n_kept && i < GELOS_DIAG_MAX_WARN; i++) {
        unsigned times = from->warn_times[i] ? from->warn_times[i] : 1;
        warn_keep(to, from->warn[i], times);
        kept += times;
    }
    if (from->n_warn > kept)
        to->n_warn += to->n_warn <= (unsigned)-1 - (from->n_warn - kept) ? from->n_warn - kept : 0;
}

size_t gelos_diag_format(const gelos_diag *d, char *buf, size_t n)
{
    int len;
    if (!d) {
        len = snprintf(buf, n, "no diagnostic");
    } else if (d->path[0] && d->line && d->column) {
        len = snprintf(buf, n, "%s:%lu:%lu: %s", d->path, d->line, d->column, d->message);
    } else if (d->path[0] && d->line) {
        len = snprintf(buf, n, "%s:%lu: %s", d->path, d->line, d->message);
    } else if (d->path[0] && d->offset >= 0) {
        len = snprintf(buf, n, "%s: byte %lld: %s", d->path, d->offset, d->message);
    } else if (d->path[0]) {
        len = snprintf(buf, n, "%s: %s", d->path, d->message);
    } else if (d->offset >= 0) {
        len = snprintf(buf, n, "byte %lld: %s", d->offset, d->message);
    } else {
        len = snprintf(buf, n, "%s", d->message);
    }
    return len < 0 ? 0 : (size_t)len;
}
