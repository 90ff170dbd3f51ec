/* The temporaries a process has in flight, for its signal handler, and the
 * hook called after each atomic commit. See gelos_guard.h.
 *
 * A slot goes free -> claimed (its path being written) -> live -> free.
 * gelos_cleanup_run reads live slots only, with no lock and no allocation,
 * so a handler can run it whatever the interrupted thread was doing. */
#define _GNU_SOURCE
#include <fcntl.h>
#include <stdatomic.h>
#include <string.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include "gelos_guard.h"

enum { SLOT_FREE = 0, SLOT_CLAIMED, SLOT_LIVE };

typedef struct slot {
    atomic_int state;
    int is_dir;
    char path[1024];
} slot;

static slot slots[GELOS_CLEANUP_SLOTS];

/* set by gelos_cleanup_run; the steps (gelos_cleanup_enter) under way */
static atomic_int stopping;
static atomic_int in_step;

/* Sequentially consistent: a step that found `stopping` clear had counted
 * itself in `in_step` before, so the run, which sets `stopping` before it
 * reads `in_step`, sees it and waits. */
gelos_status gelos_cleanup_enter(const char *path, gelos_diag *d)
{
    atomic_fetch_add(&in_step, 1);
    if (atomic_load(&stopping)) {
        atomic_fetch_sub(&in_step, 1);
        return gelos_diag_set(d, GELOS_ERR_CANCELLED, path, 0, 0, -1,
                              "not written: the program is being stopped by a signal");
    }
    return GELOS_OK;
}

void gelos_cleanup_leave(void)
{
    atomic_fetch_sub(&in_step, 1);
}

int gelos_cleanup_add(const char *path, int is_dir)
{
    size_t len = strlen(path);
    int i;
    if (len >= sizeof slots[0].path)
        return -1;
    for (i = 0; i < GELOS_CLEANUP_SLOTS; i++) {
        int expect = SLOT_FREE;
        if (atomic_compare_exchange_strong(&slots[i].state, &expect, SLOT_CLAIMED)) {
            memcpy(slots[i].path, path, len + 1);
            slots[i].is_dir = is_dir;
            atomic_store(&slots[i].state, SLOT_LIVE);
            return i;
        }
    }
    return -1;
}

void gelos_cleanup_remove(int id)
{
    if (id >= 0 && id < GELOS_CLEANUP_SLOTS)
        atomic_store(&slots[id].state, SLOT_FREE);
}

struct dirent64_ {
    unsigned long long d_ino;
    long long d_off;
    unsigned short d_reclen;
    unsigned char d_type;
    char d_name[];
};

/* The files directly in folder `path`, then the folder (a staging folder
 * holds files only). */
static int remove_folder(const char *path)
{
    char buf[2048];
    long n;
    int fd = open(path, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (fd >= 0) {
        while ((n = syscall(SYS_getdents64, fd, buf, sizeof buf)) > 0) {
            long off;
            for (off = 0; off < n;) {
                struct dirent64_ *e = (struct dirent64_ *)(void *)(buf + off);
                off += e->d_reclen;
                if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0)
                    unlinkat(fd, e->d_name, 0);
            }
        }
        close(fd);
    }
    return rmdir(path) == 0;
}

size_t gelos_cleanup_run(void)
{
    /* nanosleep is a system call here, safe in a handler */
    const struct timespec ms = {0, 1000000};
    size_t n = 0;
    int i, pass;
    atomic_store(&stopping, 1);
    /* the other threads' steps end in microseconds; the step of the thread
     * the signal interrupted, if any, never does: the wait is bounded */
    for (i = 0; i < 200 && atomic_load(&in_step) > 0; i++)
        nanosleep(&ms, NULL);
    for (pass = 0; pass < 2; pass++)
        for (i = 0; i < GELOS_CLEANUP_SLOTS; i++) {
            if (atomic_load(&slots[i].state) != SLOT_LIVE || slots[i].is_dir != pass)
                continue;
            if (pass ? remove_folder(slots[i].path) : unlink(slots[i].path) == 0)
                n++;
            atomic_store(&slots[i].state, SLOT_FREE);
        }
    return n;
}

/* ---- the commit hook ----------------------------------------------------- */

static _Atomic(gelos_commit_fn) commit_hook;
static atomic_ulong n_commits;

void gelos_set_commit_hook(gelos_commit_fn fn)
{
    atomic_store(&commit_hook, fn);
}

void gelos_commit_note(const char *path)
{
    unsigned long n = atomic_fetch_add(&n_commits, 1) + 1;
    gelos_commit_fn fn = atomic_load(&commit_hook);
    if (fn)
        fn(path, n);
}

unsigned long gelos_commit_count(void)
{
    return atomic_load(&n_commits);
}
