/* Byte sources: one reading interface over a path, a FILE* or memory.
 *
 * File-backed sources read through a 64 KiB window so that both binary
 * readers (gelos_src_read) and line readers (gelos_src_getline) stay fast;
 * memory sources hand out pointers into the caller's block. A FILE* that
 * cannot seek (a pipe) is read whole into memory first.
 */
#define _FILE_OFFSET_BITS 64
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>

#include "gelos_core.h"

#define SRC_WINDOW 65536

struct gelos_src {
    FILE *f; /* NULL for memory sources */
    int owns_file;
    const unsigned char *data; /* memory sources */
    unsigned char *owned;      /* slurped pipe content, freed at close */
    uint64_t size;
    uint64_t pos; /* logical position */
    int err;
    char *name;
    /* window over the file: bytes [win_start, win_start + win_len) */
    unsigned char *win;
    uint64_t win_start;
    size_t win_len;
    uint64_t fpos; /* where the FILE is, UINT64_MAX when not known */
    /* getline's buffer for lines that straddle windows */
    char *line;
    size_t line_cap;
};

static gelos_status src_new(gelos_src **out, const char *name, gelos_diag *d)
{
    gelos_src *s = gelos_calloc(1, sizeof *s);
    if (!s)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, name, 0, 0, -1,
                              "out of memory opening the input");
    s->fpos = UINT64_MAX;
    s->name = gelos_strdup(name ? name : "<stream>");
    if (!s->name) {
        gelos_free(s);
        return gelos_diag_set(d, GELOS_ERR_NOMEM, name, 0, 0, -1,
                              "out of memory opening the input");
    }
    *out = s;
    return GELOS_OK;
}

/* Read the rest of a non-seekable stream into memory. */
static gelos_status src_slurp(gelos_src *s, gelos_diag *d)
{
    size_t cap = SRC_WINDOW, len = 0;
    unsigned char *buf = gelos_malloc(cap);
    if (!buf)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, s->name, 0, 0, -1,
                              "out of memory reading the input");
    for (;;) {
        size_t got;
        if (len == cap) {
            unsigned char *nb;
            if (cap > SIZE_MAX / 2) {
                gelos_free(buf);
                return gelos_diag_set(d, GELOS_ERR_OVERFLOW, s->name, 0, 0, (long long)len,
                                      "input too large");
            }
            nb = gelos_reallocarray(buf, cap, 2);
            if (!nb) {
                gelos_free(buf);
                return gelos_diag_set(d, GELOS_ERR_NOMEM, s->name, 0, 0, (long long)len,
                                      "out of memory reading the input");
            }
            buf = nb;
            cap *= 2;
        }
        got = fread(buf + len, 1, cap - len, s->f);
        len += got;
        if (got == 0) {
            if (ferror(s->f)) {
                gelos_free(buf);
                return gelos_diag_set(d, GELOS_ERR_IO, s->name, 0, 0, (long long)len,
                                      "read failed: %s", strerror(errno));
            }
            break;
        }
    }
    s->owned = buf;
    s->data = buf;
    s->size = len;
    s->f = NULL;
    return GELOS_OK;
}

/* The size of a stream that can seek, and its window; a stream that
 * cannot is read whole. A file this source opened itself is at its start
 * and has no buffer of its own (the window is the buffer): a regular one
 * is sized by fstat, without the seeks to its end and back (which the C
 * library pays for with a read of the file's last block). */
static gelos_status src_init_file(gelos_src *s, int opened, gelos_diag *d)
{
    off_t end;
    struct stat st;
    if (opened && fstat(fileno(s->f), &st) == 0 && S_ISREG(st.st_mode) && st.st_size >= 0) {
        s->size = (uint64_t)st.st_size;
        s->fpos = 0;
    } else if (fseeko(s->f, 0, SEEK_END) != 0 || (end = ftello(s->f)) < 0 ||
               fseeko(s->f, 0, SEEK_SET) != 0) {
        clearerr(s->f);
        return src_slurp(s, d);
    } else {
        s->size = (uint64_t)end;
    }
    s->win = gelos_malloc(SRC_WINDOW);
    if (!s->win)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, s->name, 0, 0, -1,
                              "out of memory opening the input");
    return GELOS_OK;
}

gelos_status gelos_src_open_path(gelos_src **out, const char *path, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    *out = NULL;
    st = src_new(&s, path, d);
    if (st)
        return st;
    s->f = fopen(path, "rb");
    if (!s->f) {
        int e = errno;
        gelos_src_close(s);
        return gelos_diag_set(d, e == ENOENT ? GELOS_ERR_NOT_FOUND : GELOS_ERR_IO, path, 0, 0, -1,
                              "cannot open for reading: %s", strerror(e));
    }
    s->owns_file = 1;
    setvbuf(s->f, NULL, _IONBF, 0);
    st = src_init_file(s, 1, d);
    if (st) {
        gelos_src_close(s);
        return st;
    }
    *out = s;
    return GELOS_OK;
}

gelos_status gelos_src_open_file(gelos_src **out, FILE *f, const char *name, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    *out = NULL;
    if (!f)
        return gelos_diag_set(d, GELOS_ERR_INVALID, name, 0, 0, -1, "no stream given");
    st = src_new(&s, name, d);
    if (st)
        return st;
    s->f = f;
    st = src_init_file(s, 0, d);
    if (st) {
        gelos_src_close(s);
        return st;
    }
    *out = s;
    return GELOS_OK;
}

gelos_status gelos_src_open_mem(gelos_src **out, const void *data, size_t n, const char *name,
                                gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    *out = NULL;
    if (!data && n)
        return gelos_diag_set(d, GELOS_ERR_INVALID, name, 0, 0, -1, "no data given");
    st = src_new(&s, name ? name : "<memory>", d);
    if (st)
        return st;
    s->data = data ? data : (const unsigned char *)"";
    s->size = n;
    *out = s;
    return GELOS_OK;
}

void gelos_src_close(gelos_src *s)
{
    if (!s)
        return;
    if (s->owns_file && s->f)
        fclose(s->f);
    gelos_free(s->owned);
    gelos_free(s->win);
    gelos_free(s->line);
    gelos_free(s->name);
    gelos_free(s);
}

/* Make the window cover s->pos; returns the bytes available from pos. */
static size_t src_fill(gelos_src *s)
{
    size_t got, want;
    if (s->pos >= s->win_start && s->pos < s->win_start + s->win_len)
        return (size_t)(s->win_start + s->win_len - s->pos);
    if (s->pos >= s->size)
        return 0;
    if (s->pos != s->fpos && fseeko(s->f, (off_t)s->pos, SEEK_SET) != 0) {
        s->err = 1;
        s->fpos = UINT64_MAX;
        return 0;
    }
    /* no more than the file holds: the C library would ask again for the
     * rest, and find the end, with another read */
    want = s->size - s->pos < SRC_WINDOW ? (size_t)(s->size - s->pos) : SRC_WINDOW;
    got = fread(s->win, 1, want, s->f);
    if (got == 0 && ferror(s->f))
        s->err = 1;
    s->fpos = got ? s->pos + got : UINT64_MAX;
    s->win_start = s->pos;
    s->win_len = got;
    return got;
}

/* A read of at least a window's size that starts past the window goes
 * straight into the caller's buffer (no copy through the window, no seek
 * when the file is already there). Returns the bytes read. */
static size_t src_read_direct(gelos_src *s, unsigned char *out, size_t n)
{
    size_t got;
    if (s->pos >= s->size)
        return 0;
    if (n > s->size - s->pos)
        n = (size_t)(s->size - s->pos);
    if (s->pos != s->fpos && fseeko(s->f, (off_t)s->pos, SEEK_SET) != 0) {
        s->err = 1;
        s->fpos = UINT64_MAX;
        return 0;
    }
    got = fread(out, 1, n, s->f);
    if (got < n && ferror(s->f))
        s->err = 1;
    s->fpos = got ? s->pos + got : UINT64_MAX;
    s->pos += got;
    return got;
}

size_t gelos_src_read(gelos_src *s, void *buf, size_t n)
{
    unsigned char *out = buf;
    size_t done = 0;
    if (!s->f) {
        uint64_t left = s->pos < s->size ? s->size - s->pos : 0;
        size_t k = left < n ? (size_t)left : n;
        if (k)
            memcpy(out, s->data + s->pos, k);
        s->pos += k;
        return k;
    }
    while (done < n) {
        size_t avail, k;
        if (n - done >= SRC_WINDOW &&
            !(s->pos >= s->win_start && s->pos < s->win_start + s->win_len)) {
            k = src_read_direct(s, out + done, n - done);
            done += k;
            if (k == 0 || s->err)
                break;
            continue;
        }
        avail = src_fill(s);
        if (!avail)
            break;
        k = avail < n - done ? avail : n - done;
        memcpy(out + done, s->win + (s->pos - s->win_start), k);
        done += k;
        s->pos += k;
    }
    return done;
}

gelos_status gelos_src_seek(gelos_src *s, uint64_t offset)
{
    if (offset > s->size)
        return GELOS_ERR_TRUNCATED;
    s->pos = offset;
    return GELOS_OK;
}

uint64_t gelos_src_tell(const gelos_src *s)
{
    return s->pos;
}
uint64_t gelos_src_size(const gelos_src *s)
{
    return s->size;
}
int gelos_src_error(const gelos_src *s)
{
    return s->err;
}
const char *gelos_src_name(const gelos_src *s)
{
    return s->name;
}
const unsigned char *gelos_src_data(const gelos_src *s)
{
    return s->f ? NULL : s->data;
}

static int line_reserve(gelos_src *s, size_t need)
{
    size_t cap = s->line_cap ? s->line_cap : 256;
    char *nl;
    if (need <= s->line_cap)
        return 0;
    while (cap < need) {
        if (cap > SIZE_MAX / 2)
            return -1;
        cap *= 2;
    }
    nl = gelos_reallocarray(s->line, cap, 1);
    if (!nl)
        return -1;
    s->line = nl;
    s->line_cap = cap;
    return 0;
}

int gelos_src_getline(gelos_src *s, const char **line, size_t *len)
{
    size_t n = 0;
    if (s->pos >= s->size)
        return 0;
    if (!s->f) {
        const unsigned char *p = s->data + s->pos;
        size_t left = (size_t)(s->size - s->pos);
        const unsigned char *nl = memchr(p, '\n', left);
        n = nl ? (size_t)(nl - p) : left;
        s->pos += n + (nl ? 1 : 0);
        if (n && p[n - 1] == '\r')
            n--;
        *line = (const char *)p;
        *len = n;
        return 1;
    }
    for (;;) {
        size_t avail = src_fill(s), k;
        const unsigned char *p, *nl;
        if (!avail) {
            if (s->err)
                return -1;
            break;
        }
        p = s->win + (s->pos - s->win_start);
        nl = memchr(p, '\n', avail);
        k = nl ? (size_t)(nl - p) : avail;
        if (n == 0 && nl) {
            /* whole line inside the window: no copy */
            s->pos += k + 1;
            if (k && p[k - 1] == '\r')
                k--;
            *line = (const char *)p;
            *len = k;
            return 1;
        }
        if (line_reserve(s, n + k + 1) != 0)
            return -1;
        memcpy(s->line + n, p, k);
        n += k;
        s->pos += k + (nl ? 1 : 0);
        if (nl)
            break;
    }
    if (line_reserve(s, n + 1) != 0)
        return -1;
    if (n && s->line[n - 1] == '\r')
        n--;
    s->line[n] = '\0';
    *line = s->line;
    *len = n;
    return 1;
}

/* ---- the three doors over one reader ---------------------------------------------- */

/* Run the reader on an opened source and close it. (The source is passed
 * by address: an argument list does not order the open before a read of
 * the pointer it sets.) */
static gelos_status read_with(gelos_status st, gelos_src **s, gelos_read_fn fn, void *out,
                              gelos_diag *d)
{
    if (st != GELOS_OK)
        return st;
    st = fn(*s, out, d);
    gelos_src_close(*s);
    return st;
}

gelos_status gelos_read_path(const char *path, gelos_read_fn fn, void *out, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st = gelos_src_open_path(&s, path, d);
    return read_with(st, &s, fn, out, d);
}

gelos_status gelos_read_file(FILE *f, const char *name, gelos_read_fn fn, void *out, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st = gelos_src_open_file(&s, f, name, d);
    return read_with(st, &s, fn, out, d);
}

gelos_status gelos_read_mem(const void *data, size_t n, const char *name, gelos_read_fn fn,
                            void *out, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st = gelos_src_open_mem(&s, data, n, name, d);
    return read_with(st, &s, fn, out, d);
}

gelos_status gelos_src_whole(gelos_src *s, size_t max, const char *what, const unsigned char **data,
                             size_t *n, unsigned char **owned, gelos_diag *d)
{
    uint64_t pos = gelos_src_tell(s), size = gelos_src_size(s), left = size > pos ? size - pos : 0;
    const unsigned char *mem = gelos_src_data(s);
    unsigned char *buf;
    *data = NULL;
    *n = 0;
    *owned = NULL;
    if (left > (uint64_t)max)
        return gelos_diag_set(d, GELOS_ERR_RANGE, s->name, 0, 0, -1,
                              "%llu bytes is too large for %s", (unsigned long long)left, what);
    if (mem) {
        *data = mem + pos;
        *n = (size_t)left;
        gelos_src_seek(s, pos + left);
        return GELOS_OK;
    }
    buf = gelos_malloc((size_t)left + 1);
    if (!buf)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, s->name, 0, 0, -1, "out of memory");
    if (gelos_src_read(s, buf, (size_t)left) != (size_t)left) {
        gelos_free(buf);
        return gelos_diag_set(d, GELOS_ERR_IO, s->name, 0, 0, (long long)gelos_src_tell(s),
                              "read failed");
    }
    buf[left] = 0;
    *data = *owned = buf;
    *n = (size_t)left;
    return GELOS_OK;
}
