/* The writer lock of a corpus and the removal of what interrupted runs left
 * in it. See gelos_guard.h.
 *
 * The lock is flock(2) on CORPUS/.lock: it belongs to the open file
 * description, so the kernel drops it when the holder dies however it dies,
 * and it is the lock the flock(1) tool takes, so a script can hold a corpus
 * too. The sweep uses system calls only (openat, getdents64, unlinkat,
 * renameat, kill) on stack buffers, so a signal handler may run it. */
#define _GNU_SOURCE
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/types.h>
#include <unistd.h>

#include "gelos_guard.h"

struct gelos_lock {
    int fd;
};

gelos_status gelos_lock_acquire(gelos_lock **out, const char *dir, const char *who, gelos_diag *d)
{
    char *path = gelos_asprintf("%s/.lock", dir);
    gelos_lock *l = gelos_calloc(1, sizeof *l);
    gelos_status st = GELOS_OK;
    int tries, fd = -1;
    *out = NULL;
    if (!path || !l) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, dir, 0, 0, -1, "out of memory");
        goto done;
    }
    /* A lock file removed and created again between our open and our lock
     * would give two holders two files: lock, then check that the name still
     * leads to the file locked, else try again. */
    for (tries = 0; tries < 16; tries++) {
        struct stat a, b;
        fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0666);
        if (fd < 0) {
            st = gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "cannot create the lock file: %s",
                                strerror(errno));
            goto done;
        }
        if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
            int e = errno;
            char holder[256];
            ssize_t n;
            if (e != EWOULDBLOCK) {
                st =
                    gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "cannot lock: %s", strerror(e));
                goto done;
            }
            n = pread(fd, holder, sizeof holder - 1, 0);
            holder[n > 0 ? n : 0] = '\0';
            holder[strcspn(holder, "\n")] = '\0';
            if (n > 0 && holder[0]) {
                char *sp = strchr(holder, ' ');
                if (sp) {
                    *sp = '\0';
                    st = gelos_diag_set(d, GELOS_ERR_BUSY, dir, 0, 0, -1,
                                        "the corpus is being written by another process: pid %s "
                                        "(%s) holds %s",
                                        holder, sp + 1, path);
                } else {
                    st = gelos_diag_set(d, GELOS_ERR_BUSY, dir, 0, 0, -1,
                                        "the corpus is being written by another process: pid %s "
                                        "holds %s",
                                        holder, path);
                }
            } else {
                st = gelos_diag_set(d, GELOS_ERR_BUSY, dir, 0, 0, -1,
                                    "the corpus is being written by another process, which holds "
                                    "%s (it has not written its name there)",
                                    path);
            }
            goto done;
        }
        if (fstat(fd, &a) == 0 && stat(path, &b) == 0 && a.st_dev == b.st_dev &&
            a.st_ino == b.st_ino)
            break;
        close(fd);
        fd = -1;
    }
    if (fd < 0) {
        st = gelos_diag_set(d, GELOS_ERR_BUSY, dir, 0, 0, -1,
                            "the lock file %s keeps being replaced by another process", path);
        goto done;
    }
    {
        char *text = gelos_asprintf("%ld %s\n", (long)getpid(), who && *who ? who : "gelos");
        size_t len = text ? strlen(text) : 0;
        /* the name is for people; failing to write it does not lose the lock */
        if (text && ftruncate(fd, 0) == 0 && pwrite(fd, text, len, 0) == (ssize_t)len) {
        }
        gelos_free(text);
    }
    l->fd = fd;
    fd = -1;
    *out = l;
    l = NULL;
done:
    if (fd >= 0)
        close(fd);
    gelos_free(l);
    gelos_free(path);
    return st;
}

void gelos_lock_release(gelos_lock *l)
{
    if (!l)
        return;
    if (l->fd >= 0)
        close(l->fd);
    gelos_free(l);
}

void gelos_lock_release_remove(gelos_lock *l, const char *dir)
{
    char *path;
    if (!l)
        return;
    /* unlinked while still held: a process that opened it meanwhile finds
     * its name gone after locking and opens the new one */
    if ((path = gelos_asprintf("%s/.lock", dir)) != NULL)
        unlink(path);
    gelos_free(path);
    gelos_lock_release(l);
    rmdir(dir);
}

/* ---- leftovers ----------------------------------------------------------- */

struct linux_dirent64_ {
    unsigned long long d_ino;
    long long d_off;
    unsigned short d_reclen;
    unsigned char d_type;
    char d_name[];
};

/* The pid in "<digits>-..." at s, or 0 when s does not start so. */
static long pid_at(const char *s)
{
    long pid = 0;
    const char *p = s;
    while (*p >= '0' && *p <= '9' && p - s < 10)
        pid = pid * 10 + (*p++ - '0');
    return p > s && *p == '-' ? pid : 0;
}

/* 1 when the leftover named with pid `pid` (0: none) may be removed. */
static int owner_gone(long pid, int mine_too)
{
    if (pid <= 0)
        return 1;
    if (pid == (long)getpid())
        return mine_too;
    return kill((pid_t)pid, 0) != 0 && errno == ESRCH;
}

static int is_dir_at(int dfd, const struct linux_dirent64_ *e)
{
    struct stat sb;
    if (e->d_type == DT_DIR)
        return 1;
    if (e->d_type != DT_UNKNOWN)
        return 0;
    return fstatat(dfd, e->d_name, &sb, AT_SYMLINK_NOFOLLOW) == 0 && S_ISDIR(sb.st_mode);
}

/* Remove folder `name` in dfd with everything in it (links not followed). */
static void rm_tree(int dfd, const char *name, int depth)
{
    char buf[2048];
    int fd;
    long n;
    if (depth > 32)
        return;
    fd = openat(dfd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0)
        return;
    while ((n = syscall(SYS_getdents64, fd, buf, sizeof buf)) > 0) {
        long off;
        for (off = 0; off < n;) {
            struct linux_dirent64_ *e = (struct linux_dirent64_ *)(void *)(buf + off);
            off += e->d_reclen;
            if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
                continue;
            if (is_dir_at(fd, e))
                rm_tree(fd, e->d_name, depth + 1);
            else
                unlinkat(fd, e->d_name, 0);
        }
    }
    close(fd);
    unlinkat(dfd, name, AT_REMOVEDIR);
}

static void sweep_fd(int fd, int mine_too, gelos_sweep_counts *c, int depth)
{
    char buf[2048];
    long n;
    if (depth > 16)
        return;
    while ((n = syscall(SYS_getdents64, fd, buf, sizeof buf)) > 0) {
        long off;
        for (off = 0; off < n;) {
            struct linux_dirent64_ *e = (struct linux_dirent64_ *)(void *)(buf + off);
            const char *nm = e->d_name, *t;
            off += e->d_reclen;
            if (strcmp(nm, ".") == 0 || strcmp(nm, "..") == 0)
                continue;
            if (!is_dir_at(fd, e)) {
                if (e->d_type == DT_LNK)
                    continue;
                if ((t = strstr(nm, ".tmp-")) != NULL && owner_gone(pid_at(t + 5), mine_too) &&
                    unlinkat(fd, nm, 0) == 0)
                    c->files++;
                continue;
            }
            if (strncmp(nm, ".ingest-", 8) == 0) {
                if (owner_gone(pid_at(nm + 8), mine_too)) {
                    rm_tree(fd, nm, 0);
                    c->folders++;
                }
                continue;
            }
            if (nm[0] == '.' && (t = strstr(nm, ".tmp-")) != NULL && t > nm) {
                if (owner_gone(pid_at(t + 5), mine_too)) {
                    rm_tree(fd, nm, 0);
                    c->folders++;
                }
                continue;
            }
            if (nm[0] == '.' && (t = strstr(nm, ".old-")) != NULL && t > nm + 1 &&
                (size_t)(t - nm) < 256) {
                char orig[256];
                struct stat sb;
                memcpy(orig, nm + 1, (size_t)(t - nm - 1));
                orig[t - nm - 1] = '\0';
                if (!owner_gone(pid_at(t + 5), mine_too))
                    continue;
                if (fstatat(fd, orig, &sb, AT_SYMLINK_NOFOLLOW) == 0) {
                    rm_tree(fd, nm, 0);
                    c->folders++;
                } else if (renameat(fd, nm, fd, orig) == 0) {
                    c->restored++;
                }
                continue;
            }
            {
                int sub = openat(fd, nm, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
                if (sub >= 0) {
                    sweep_fd(sub, mine_too, c, depth + 1);
                    close(sub);
                }
            }
        }
    }
}

int gelos_sweep_leftovers(const char *dir, int mine_too, gelos_sweep_counts *c)
{
    gelos_sweep_counts local = {0, 0, 0};
    int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (c)
        *c = local;
    if (fd < 0)
        return -1;
    sweep_fd(fd, mine_too, &local, 0);
    close(fd);
    if (c)
        *c = local;
    return 0;
}
