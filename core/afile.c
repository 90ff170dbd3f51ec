/* Atomic output files: write to a temporary name beside the target, then
 * rename over it. A failure at any point removes the temporary file and
 * leaves whatever was at the target untouched. */
#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include "gelos_core.h"
#include "gelos_guard.h"

struct gelos_afile {
    FILE *f;
    char *path;
    char *tmp;
    int slot; /* in the cleanup registry, -1 if not kept there */
};

gelos_status gelos_afile_open(gelos_afile **out, const char *path, gelos_diag *d)
{
    gelos_afile *af = NULL;
    int fd = -1;
    mode_t um;
    *out = NULL;
    af = gelos_calloc(1, sizeof *af);
    if (!af)
        goto nomem;
    af->slot = -1;
    af->path = gelos_strdup(path);
    /* the pid tells a later run whether the writer is gone (gelos_sweep_leftovers) */
    af->tmp = gelos_asprintf("%s.tmp-%ld-XXXXXX", path, (long)getpid());
    if (!af->path || !af->tmp)
        goto nomem;
    /* created and registered as one step (a handler on another thread
     * waits for it, then removes what is registered) */
    if (gelos_cleanup_enter(path, d) != GELOS_OK) {
        gelos_free(af->tmp);
        af->tmp = NULL;
        gelos_afile_abort(af);
        return GELOS_ERR_CANCELLED;
    }
    fd = mkstemp(af->tmp);
    if (fd >= 0)
        af->slot = gelos_cleanup_add(af->tmp, 0);
    gelos_cleanup_leave();
    if (fd < 0) {
        int e = errno;
        gelos_free(af->tmp);
        af->tmp = NULL;
        gelos_afile_abort(af);
        return gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "cannot create a file here: %s",
                              strerror(e));
    }
    /* mkstemp creates 0600; give the file the permissions a plain fopen would. */
    um = umask(0);
    umask(um);
    if (fchmod(fd, 0666 & ~um) != 0) {
        /* not fatal: the file is still ours */
    }
    af->f = fdopen(fd, "wb");
    if (!af->f) {
        int e = errno;
        close(fd);
        gelos_afile_abort(af);
        return gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "cannot open for writing: %s",
                              strerror(e));
    }
    *out = af;
    return GELOS_OK;
nomem:
    gelos_afile_abort(af);
    return gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory opening for writing");
}

FILE *gelos_afile_stream(gelos_afile *af)
{
    return af->f;
}

gelos_status gelos_afile_commit(gelos_afile *af, gelos_diag *d)
{
    gelos_status st = GELOS_OK;
    int e = 0;
    if (fflush(af->f) != 0 || ferror(af->f) || fsync(fileno(af->f)) != 0) {
        e = errno;
        st = GELOS_ERR_IO;
    }
    if (fclose(af->f) != 0 && st == GELOS_OK) {
        e = errno;
        st = GELOS_ERR_IO;
    }
    af->f = NULL;
    /* renamed as one step: a handler waits for it, so a target that is a
     * registered temporary itself (eval's C3D files) is removed after */
    if (st == GELOS_OK) {
        if (gelos_cleanup_enter(af->path, d) != GELOS_OK) {
            gelos_afile_abort(af);
            return GELOS_ERR_CANCELLED;
        }
        if (rename(af->tmp, af->path) != 0) {
            e = errno;
            st = GELOS_ERR_IO;
        }
        gelos_cleanup_leave();
    }
    if (st != GELOS_OK) {
        gelos_diag_set(d, st, af->path, 0, 0, -1,
                       "writing failed: %s; the previous file, if any, is unchanged", strerror(e));
        gelos_afile_abort(af);
        return st;
    }
    gelos_cleanup_remove(af->slot);
    gelos_commit_note(af->path);
    gelos_free(af->tmp);
    gelos_free(af->path);
    gelos_free(af);
    return GELOS_OK;
}

void gelos_afile_abort(gelos_afile *af)
{
    if (!af)
        return;
    if (af->f)
        fclose(af->f);
    if (af->tmp)
        remove(af->tmp);
    gelos_cleanup_remove(af->slot);
    gelos_free(af->tmp);
    gelos_free(af->path);
    gelos_free(af);
}

gelos_status gelos_write_atomic(const char *path, gelos_write_fn fn, const void *ctx, gelos_diag *d)
{
    gelos_afile *af;
    gelos_status st = gelos_afile_open(&af, path, d);
    if (st)
        return st;
    st = fn(gelos_afile_stream(af), ctx, d);
    if (st) {
        gelos_afile_abort(af);
        if (d)
            snprintf(d->path, sizeof d->path, "%s", path);
        return st;
    }
    return gelos_afile_commit(af, d);
}

gelos_status gelos_afile_check_writable(const char *path, gelos_diag *d)
{
    struct stat sb;
    if (stat(path, &sb) != 0 || (sb.st_mode & 0222))
        return GELOS_OK;
    return gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1,
                          "the file is read-only (mode %04o), so it is not replaced; make it "
                          "writable (chmod u+w) to let gelos rewrite it",
                          (unsigned)(sb.st_mode & 07777));
}

gelos_status gelos_write_file_atomic(const char *path, const void *data, size_t n, gelos_diag *d)
{
    gelos_afile *af;
    gelos_status st = gelos_afile_open(&af, path, d);
    if (st)
        return st;
    if (n && fwrite(data, 1, n, gelos_afile_stream(af)) != n) {
        int e = errno;
        gelos_afile_abort(af);
        return gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "writing failed: %s", strerror(e));
    }
    return gelos_afile_commit(af, d);
}

gelos_status gelos_mkdirs(const char *path, gelos_diag *d)
{
    char *p = gelos_strdup(path);
    size_t i, len;
    struct stat sb;
    if (!p)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
    len = strlen(p);
    for (i = 1; i <= len; i++) {
        if (p[i] == '/' || p[i] == '\0') {
            char c = p[i];
            p[i] = '\0';
            if (mkdir(p, 0777) != 0 && errno != EEXIST) {
                int e = errno;
                gelos_diag_set(d, GELOS_ERR_IO, p, 0, 0, -1, "cannot create folder: %s",
                               strerror(e));
                gelos_free(p);
                return GELOS_ERR_IO;
            }
            p[i] = c;
        }
    }
    gelos_free(p);
    if (stat(path, &sb) != 0 || !S_ISDIR(sb.st_mode))
        return gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "exists and is not a folder");
    return GELOS_OK;
}

static int cmp_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

void gelos_list_free(char **names, size_t n)
{
    while (names && n)
        gelos_free(names[--n]);
    gelos_free(names);
}

gelos_status gelos_list_names(const char *dir, const char *suffix, char ***names, size_t *n)
{
    DIR *dp;
    struct dirent *e;
    char **v = NULL;
    size_t cap = 0, m = 0, ls = strlen(suffix);
    *names = NULL;
    *n = 0;
    if (!(dp = opendir(dir)))
        return GELOS_OK;
    while ((e = readdir(dp)) != NULL) {
        size_t len = strlen(e->d_name);
        if (e->d_name[0] == '.' || len <= ls || strcmp(e->d_name + len - ls, suffix) != 0)
            continue;
        if (m == cap) {
            char **nv = gelos_grow(v, &cap, cap + 1, sizeof *nv, 64);
            if (!nv)
                goto nomem;
            v = nv;
        }
        if (!(v[m] = gelos_strndup(e->d_name, len - ls)))
            goto nomem;
        m++;
    }
    closedir(dp);
    gelos_sort(v, m, sizeof *v, cmp_name);
    *names = v;
    *n = m;
    return GELOS_OK;
nomem:
    closedir(dp);
    gelos_list_free(v, m);
    return GELOS_ERR_NOMEM;
}

gelos_status gelos_file_fnv1a(const char *path, uint64_t *hash, gelos_diag *d)
{
    unsigned char buf[65536];
    uint64_t h = 0xcbf29ce484222325ull; /* the FNV-1a 64 offset basis */
    size_t n, i;
    int e = 0;
    FILE *f = fopen(path, "rb");
    *hash = 0;
    if (!f)
        return gelos_diag_set(d, errno == ENOENT ? GELOS_ERR_NOT_FOUND : GELOS_ERR_IO, path, 0, 0,
                              -1, "cannot open: %s", strerror(errno));
    while ((n = fread(buf, 1, sizeof buf, f)) > 0)
        for (i = 0; i < n; i++) {
            h ^= buf[i];
            h *= 0x100000001b3ull;
        }
    if (ferror(f))
        e = errno ? errno : EIO;
    fclose(f);
    if (e)
        return gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "read error: %s", strerror(e));
    *hash = h;
    return GELOS_OK;
}
