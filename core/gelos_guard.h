/* gelos — core: what keeps a corpus what its inputs say when several
 * processes, signals or crashes meet it.
 *
 *  - the writer lock: CORPUS/.lock, an advisory lock on an open file
 *    description (released by the kernel when the process dies, so a crash
 *    never leaves a corpus locked), with the holder's pid and command in it;
 *  - leftovers: the temporary files and staging folders an interrupted run
 *    left in a corpus, found by their names and removed by the next writer;
 *  - the cleanup registry: the temporaries a process has in flight, which a
 *    signal handler of the program removes before it exits
 *    (gelos_cleanup_run is async-signal-safe);
 *  - the commit hook: called after every atomic commit, so a program (and
 *    the tests' deterministic kill points) can act between two commits.
 *
 * The library prints nothing and installs no signal handler: the program
 * (cli/) decides. */
#ifndef GELOS_GUARD_H
#define GELOS_GUARD_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- the writer lock ---------------------------------------------------- */

typedef struct gelos_lock gelos_lock;

/* Take the writer lock of folder `dir` (which must exist): CORPUS/.lock is
 * created if needed, locked without waiting, and filled with "pid command\n"
 * (`who` is the command, e.g. "gelos pipeline"). The lock belongs to the
 * returned handle's open file description: a second gelos_lock_acquire on
 * the same folder fails even in the same process.
 * Errors: GELOS_ERR_BUSY when another holder has it — d's message names the
 * holder ("held by pid 1234 (gelos pipeline)"); GELOS_ERR_IO. */
GELOS_API gelos_status gelos_lock_acquire(gelos_lock **out, const char *dir, const char *who,
                                          gelos_diag *d);
/* Release and free; NULL is accepted. The lock file stays (removing it would
 * let two processes lock two different files of the same name). */
GELOS_API void gelos_lock_release(gelos_lock *l);
/* Remove `dir`/.lock and release; for a folder the locking run created and
 * leaves otherwise empty (then `dir` is removed too). NULL is accepted. */
GELOS_API void gelos_lock_release_remove(gelos_lock *l, const char *dir);

/* ---- leftovers of interrupted runs --------------------------------------
 * A leftover is, anywhere under the folder (symbolic links not followed):
 *  - a file whose name holds ".tmp-" (the atomic writer's
 *    "<path>.tmp-<pid>-XXXXXX" and the renderers' temporaries);
 *  - a folder ".ingest-<pid>-XXXXXX" (ingest's staging) or ".<name>.tmp-*"
 *    (training's staging);
 *  - a folder ".<name>.old-*" (training's previous models, moved aside): put
 *    back as <name> when <name> is missing, removed otherwise.
 * Names carrying a pid are left alone while that process is alive (another
 * program writing beside the corpus), unless it is this process and
 * `mine_too`. */
typedef struct gelos_sweep_counts {
    size_t files;    /* temporary files removed */
    size_t folders;  /* staging folders removed */
    size_t restored; /* folders put back under their name */
} gelos_sweep_counts;

/* Remove the leftovers under `dir`. Async-signal-safe (system calls on
 * stack buffers only), so a signal handler may call it. Fills *c (may be
 * NULL); returns 0, or -1 when `dir` cannot be opened. */
GELOS_API int gelos_sweep_leftovers(const char *dir, int mine_too, gelos_sweep_counts *c);

/* ---- the cleanup registry ------------------------------------------------
 * Temporaries in flight: the atomic writer registers each temporary file
 * from creation to commit or abort, ingest its staging folder. Thread-safe;
 * a full registry (GELOS_CLEANUP_SLOTS entries) or a longer path is not an
 * error: the entry is not kept (the next run's sweep finds it). */
#define GELOS_CLEANUP_SLOTS 256

/* Register `path` (a file, or with is_dir a folder whose files are removed
 * with it); returns the slot to pass to gelos_cleanup_remove, or -1. */
GELOS_API int gelos_cleanup_add(const char *path, int is_dir);
/* Forget slot `id` (-1 is accepted). */
GELOS_API void gelos_cleanup_remove(int id);
/* Remove every registered file, then every registered folder with the files
 * in it. Async-signal-safe. Returns how many entries were removed.
 * From its first call on, gelos_cleanup_enter refuses: no thread creates or
 * commits a temporary any more. It waits first (200 ms at most) for the
 * steps other threads are in to end, so a temporary one of them has just
 * made is registered, and removed, before the program exits. */
GELOS_API size_t gelos_cleanup_run(void);

/* A temporary's creation and registration, or its rename into place, as one
 * step for gelos_cleanup_run: a thread calls gelos_cleanup_enter before it
 * and, when that returned GELOS_OK, gelos_cleanup_leave after. Once
 * gelos_cleanup_run has begun (the program is being stopped) it returns
 * GELOS_ERR_CANCELLED with the reason in *d for `path` (the file not
 * written): do not start the step. A signal handler runs on any thread of
 * the process, while the others go on; without the step, another thread
 * could make a file after the handler removed what was registered, and
 * leave it when the program exits. */
GELOS_API gelos_status gelos_cleanup_enter(const char *path, gelos_diag *d);
GELOS_API void gelos_cleanup_leave(void);

/* ---- the commit hook ---------------------------------------------------- */

/* Called after each atomic commit of this process (gelos_afile_commit, and
 * a staged file moved into place) with the committed path and the count of
 * commits so far (1, 2, ...). The hook must be quick and thread-safe; NULL
 * removes it. */
typedef void (*gelos_commit_fn)(const char *path, unsigned long n);
GELOS_API void gelos_set_commit_hook(gelos_commit_fn fn);
/* Count one commit of `path` and call the hook (used by the writers). */
GELOS_API void gelos_commit_note(const char *path);
/* Commits so far in this process. */
GELOS_API unsigned long gelos_commit_count(void);

#ifdef __cplusplus
}
#endif
#endif
