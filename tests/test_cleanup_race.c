/* The cleanup registry against a thread that goes on writing while a
 * signal handler (on another thread) runs gelos_cleanup_run, as happens
 * when SIGTERM reaches a worker thread of gelos eval and the main thread
 * resumes: once the run has begun, no thread creates a temporary or renames
 * one into place, and what was in flight is removed. Without that, a file
 * the main thread made after the handler's sweep was left when the program
 * exited (tempfiles_cli saw one, once). */
#define _GNU_SOURCE
#include <dirent.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "gelos_core.h"
#include "gelos_guard.h"
#include "testutil.h"

static char dir[512];
static atomic_int commits, run_done, stopped_with, opened_after_run;

static void nap_us(long us)
{
    struct timespec ts = {0, us * 1000};
    nanosleep(&ts, NULL);
}

/* Write dir/out_<k> over and over through the atomic writer, each file
 * held open a while, until the writer refuses. */
static void *writer(void *arg)
{
    int k;
    (void)arg;
    for (k = 0; k < 100000; k++) {
        char path[600];
        gelos_afile *af;
        gelos_diag d;
        int before = atomic_load(&run_done);
        gelos_status st;
        gelos_diag_init(&d);
        snprintf(path, sizeof path, "%s/out_%d", dir, k % 8);
        if ((st = gelos_afile_open(&af, path, &d)) != GELOS_OK) {
            atomic_store(&stopped_with, (int)st);
            return NULL;
        }
        if (before)
            atomic_store(&opened_after_run, 1);
        fputs("laugh\n", gelos_afile_stream(af));
        nap_us(200);
        if (gelos_afile_commit(af, &d) == GELOS_OK)
            atomic_fetch_add(&commits, 1);
    }
    return NULL;
}

static size_t temporaries(void)
{
    size_t n = 0;
    struct dirent *e;
    DIR *dp = opendir(dir);
    if (!dp)
        return 0;
    while ((e = readdir(dp)) != NULL)
        if (strstr(e->d_name, ".tmp-"))
            n++;
    closedir(dp);
    return n;
}

int main(void)
{
    pthread_t th;
    gelos_afile *held;
    gelos_diag d;
    char target[600];
    size_t left = 0;
    int i;
    snprintf(dir, sizeof dir, "%s/cleanup_race_%ld", GELOS_TEST_TMP, (long)getpid());
    mkdir(dir, 0777);
    gelos_diag_init(&d);

    /* a temporary that is itself a registered target, as eval's C3D files:
     * opened before the run, committed after */
    snprintf(target, sizeof target, "%s/take.c3d.tmp-%ld-method2.c3d", dir, (long)getpid());
    CHECK(gelos_cleanup_add(target, 0) >= 0);
    CHECK_OK(gelos_afile_open(&held, target, &d), &d);

    CHECK(pthread_create(&th, NULL, writer, NULL) == 0);
    for (i = 0; i < 5000 && atomic_load(&commits) < 20; i++)
        nap_us(1000);
    CHECK_MSG(atomic_load(&commits) >= 20, "the writer committed %d files", atomic_load(&commits));

    /* what the handler does, on this thread, while the writer goes on */
    gelos_cleanup_run();
    atomic_store(&run_done, 1);
    for (i = 0; i < 50; i++) {
        left += temporaries();
        nap_us(1000);
    }
    CHECK(pthread_join(th, NULL) == 0);
    CHECK_MSG(left == 0, "temporaries seen after the run: %zu", left);
    CHECK_MSG(temporaries() == 0, "temporaries left: %zu", temporaries());
    CHECK_MSG(atomic_load(&opened_after_run) == 0, "a temporary was created after the run");
    CHECK_MSG(atomic_load(&stopped_with) == GELOS_ERR_CANCELLED,
              "the writer stopped with status %d, not GELOS_ERR_CANCELLED",
              atomic_load(&stopped_with));

    /* the one opened before: its temporary went with the run, and its
     * commit is refused rather than renamed into the registered target */
    fputs("laugh\n", gelos_afile_stream(held));
    CHECK(gelos_afile_commit(held, &d) == GELOS_ERR_CANCELLED);
    CHECK(strstr(d.message, "stopped by a signal") != NULL);
    CHECK(access(target, F_OK) != 0);
    CHECK(temporaries() == 0);
    return tu_finish("test_cleanup_race");
}
