/* One writer per corpus, and what an interrupted run leaves behind.
 *
 * Every command that writes a corpus takes its lock through
 * cli_corpus_begin (the pipeline once for all its stages: the lock is held
 * per process, so a stage inside the pipeline takes it again for free). The
 * writer that holds the lock also removes the leftovers of runs that died
 * (gelos_sweep_leftovers). SIGINT and SIGTERM remove this run's temporaries
 * and staging folders, say on one line what was left complete, and exit
 * 128 + the signal's number (130, 143).
 *
 * GELOS_TEST_KILL_AFTER=N makes the process raise GELOS_TEST_KILL_SIGNAL
 * (KILL, the default; TERM, INT or STOP) right after its Nth atomic commit:
 * the tests' kill points, at an exact place rather than after a delay. */
#define _GNU_SOURCE
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "gelos_guard.h"

typedef struct held {
    char path[4096];
    dev_t dev;
    ino_t ino;
    gelos_lock *lock;
    int depth;
    int created; /* the folder did not exist before this run */
} held;

enum { MAX_HELD = 4 };
static held helds[MAX_HELD];

/* Read by the signal handler: written with the signals blocked. */
static char sig_cmd[64] = "gelos";
static char sig_corpus[4096];
static char sig_stage[64];
static char sig_done[256];
static unsigned long sig_commits0;

static unsigned long kill_after;
static int kill_signal = SIGKILL;

static void block(sigset_t *old)
{
    sigset_t s;
    sigemptyset(&s);
    sigaddset(&s, SIGINT);
    sigaddset(&s, SIGTERM);
    sigprocmask(SIG_BLOCK, &s, old);
}

static void unblock(const sigset_t *old)
{
    sigprocmask(SIG_SETMASK, old, NULL);
}

/* ---- the signal handler (async-signal-safe only) ------------------------- */

static size_t put(char *b, size_t n, size_t cap, const char *s)
{
    while (*s && n + 1 < cap)
        b[n++] = *s++;
    return n;
}

static size_t put_ul(char *b, size_t n, size_t cap, unsigned long v)
{
    char t[24];
    size_t k = 0;
    do
        t[k++] = (char)('0' + v % 10);
    while ((v /= 10) && k < sizeof t);
    while (k && n + 1 < cap)
        b[n++] = t[--k];
    return n;
}

static void on_signal(int sig)
{
    char line[1024];
    size_t n = 0;
    unsigned long written = gelos_commit_count() - sig_commits0;
    gelos_cleanup_run();
    if (sig_corpus[0])
        gelos_sweep_leftovers(sig_corpus, 1, NULL);
    n = put(line, n, sizeof line, "gelos ");
    n = put(line, n, sizeof line, sig_cmd);
    n = put(line, n, sizeof line, sig == SIGINT ? ": stopped by SIGINT" : ": stopped by SIGTERM");
    if (sig_stage[0]) {
        n = put(line, n, sizeof line, " during ");
        n = put(line, n, sizeof line, sig_stage);
    }
    if (sig_corpus[0]) {
        n = put(line, n, sizeof line, "; complete in ");
        n = put(line, n, sizeof line, sig_corpus);
        n = put(line, n, sizeof line, ": ");
        n = put(line, n, sizeof line, sig_done[0] ? sig_done : "what it held before this run");
        n = put(line, n, sizeof line, "; ");
        n = put_ul(line, n, sizeof line, written);
        n = put(line, n, sizeof line, written == 1 ? " file" : " files");
        n = put(line, n, sizeof line,
                " committed whole, none half-written; run it again to finish");
    }
    n = put(line, n, sizeof line, "; temporary files removed\n");
    if (write(STDERR_FILENO, line, n) < 0) {
        /* nothing else to tell */
    }
    _exit(128 + sig);
}

/* The tests' kill point. */
static void on_commit(const char *path, unsigned long n)
{
    (void)path;
    if (kill_after && n == kill_after)
        raise(kill_signal);
}

void cli_guard_install(const char *cmd)
{
    struct sigaction sa;
    const char *k = getenv("GELOS_TEST_KILL_AFTER");
    snprintf(sig_cmd, sizeof sig_cmd, "%s", cmd);
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaddset(&sa.sa_mask, SIGINT);
    sigaddset(&sa.sa_mask, SIGTERM);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    if (k && *k) {
        const char *s = getenv("GELOS_TEST_KILL_SIGNAL");
        kill_after = strtoul(k, NULL, 10);
        if (s && strcmp(s, "TERM") == 0)
            kill_signal = SIGTERM;
        else if (s && strcmp(s, "INT") == 0)
            kill_signal = SIGINT;
        else if (s && strcmp(s, "STOP") == 0)
            kill_signal = SIGSTOP;
        gelos_set_commit_hook(on_commit);
    }
}

/* ---- the lock ------------------------------------------------------------ */

const char *cli_stage_name(const char *cmd, const char *stage)
{
    return strcmp(cmd, "pipeline") == 0 || strcmp(cmd, "demo") == 0 ? stage : cmd;
}

static void add_done(const char *stage)
{
    size_t len = strlen(sig_done);
    if (strstr(sig_done, stage))
        return;
    snprintf(sig_done + len, sizeof sig_done - len, "%s%s", len ? ", " : "", stage);
}

int cli_corpus_begin(const char *cmd, const char *corpus, const char *stage, int create)
{
    struct stat sb;
    gelos_diag d;
    gelos_status st;
    gelos_sweep_counts c;
    sigset_t old;
    held *h = NULL;
    int i, created = 0;
    char who[128];
    gelos_diag_init(&d);
    if (stat(corpus, &sb) != 0) {
        if (!create) {
            fprintf(stderr, "gelos %s: error: %s: no such corpus folder\n", cmd, corpus);
            return CLI_FAILED;
        }
        if ((st = gelos_mkdirs(corpus, &d)) != GELOS_OK) {
            cli_report(cmd, st, &d);
            return CLI_FAILED;
        }
        created = 1;
        if (stat(corpus, &sb) != 0) {
            fprintf(stderr, "gelos %s: error: %s: %s\n", cmd, corpus, strerror(errno));
            return CLI_FAILED;
        }
    }
    if (!S_ISDIR(sb.st_mode)) {
        fprintf(stderr, "gelos %s: error: %s: not a corpus folder\n", cmd, corpus);
        return CLI_FAILED;
    }
    for (i = 0; i < MAX_HELD; i++)
        if (helds[i].lock && helds[i].dev == sb.st_dev && helds[i].ino == sb.st_ino) {
            h = &helds[i];
            break;
        }
    if (!h) {
        for (i = 0; i < MAX_HELD && helds[i].lock; i++)
            ;
        if (i == MAX_HELD) {
            fprintf(stderr, "gelos %s: error: %s: too many corpora open at once\n", cmd, corpus);
            return CLI_FAILED;
        }
        snprintf(who, sizeof who, "gelos %s", cmd);
        if ((st = gelos_lock_acquire(&helds[i].lock, corpus, who, &d)) != GELOS_OK) {
            cli_report(cmd, st, &d);
            if (created)
                rmdir(corpus);
            return CLI_FAILED;
        }
        h = &helds[i];
        snprintf(h->path, sizeof h->path, "%s", corpus);
        h->dev = sb.st_dev;
        h->ino = sb.st_ino;
        h->depth = 0;
        h->created = created;
        /* the only writer now: what dead runs left can go */
        if (gelos_sweep_leftovers(corpus, 0, &c) == 0 && c.files + c.folders + c.restored)
            fprintf(stderr,
                    "gelos %s: removed what an interrupted run left in %s: %zu temporary "
                    "file%s, %zu staging folder%s%s\n",
                    cmd, corpus, c.files, c.files == 1 ? "" : "s", c.folders,
                    c.folders == 1 ? "" : "s",
                    c.restored ? ", and put back the models it had moved aside" : "");
    }
    h->depth++;
    block(&old);
    if (h->depth == 1 || !sig_corpus[0]) {
        snprintf(sig_corpus, sizeof sig_corpus, "%s", corpus);
        sig_commits0 = gelos_commit_count();
    }
    snprintf(sig_stage, sizeof sig_stage, "%s", stage);
    unblock(&old);
    return CLI_OK;
}

void cli_corpus_end(const char *corpus, const char *stage, int ok)
{
    struct stat sb;
    sigset_t old;
    int i;
    if (stat(corpus, &sb) != 0)
        sb.st_dev = 0, sb.st_ino = 0;
    block(&old);
    if (ok)
        add_done(stage);
    sig_stage[0] = '\0';
    unblock(&old);
    for (i = 0; i < MAX_HELD; i++) {
        held *h = &helds[i];
        if (!h->lock || strcmp(h->path, corpus) != 0)
            continue;
        if (--h->depth > 0)
            return;
        block(&old);
        if (strcmp(sig_corpus, corpus) == 0)
            sig_corpus[0] = '\0';
        unblock(&old);
        /* a folder made for a run that wrote nothing goes again */
        if (h->created && !ok)
            gelos_lock_release_remove(h->lock, corpus);
        else
            gelos_lock_release(h->lock);
        h->lock = NULL;
        return;
    }
}
