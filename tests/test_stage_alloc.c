/* Allocation failures at every stage entry point: clean, segment,
 * annotate, blinks, train, generation (models loaded, a laugh generated
 * and written as C3D), and the TextGrid, EAF and PCA model files (read and
 * written back). For each, a run with a counting allocator gives the
 * number N of allocations it makes; then the k-th allocation is made to
 * fail, for every k up to 48 and at spread points up to N, on a fresh copy
 * of the corpus. Each failing run must return an error status (or, when
 * the call could do without the allocation, write everything exactly as a
 * successful run does), leave no block allocated through the hook (ASan
 * catches the rest at exit), leave no temporary (".tmp-") behind, and
 * every file it leaves must be either as it was before the run or exactly
 * as a successful run writes it: no half-written file.
 * usage: test_stage_alloc GELOS TMPDIR */
#define _XOPEN_SOURCE 700
#include <execinfo.h>
#include <ftw.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_annotate.h"
#include "gelos_c3d.h"
#include "gelos_clean.h"
#include "gelos_eaf.h"
#include "gelos_hmm.h"
#include "gelos_hsmm.h"
#include "gelos_laugh.h"
#include "gelos_pca.h"
#include "gelos_segment.h"
#include "gelos_textgrid.h"
#include "testutil.h"

/* ---- the failing allocator (atomic: stages may run worker threads) ----- */

static atomic_long fa_count, fa_live;
static long fa_fail_at; /* 0: never */
static void *fa_bt[16]; /* where the allocation made to fail was asked for */
static int fa_nbt;

static int fa_fails(void)
{
    if (atomic_fetch_add(&fa_count, 1) + 1 != fa_fail_at)
        return 0;
    fa_nbt = backtrace(fa_bt, 16);
    return 1;
}

#if defined(__has_include)
#if __has_include(<sanitizer/common_interface_defs.h>) && defined(__SANITIZE_ADDRESS__)
#include <sanitizer/common_interface_defs.h>
#define HAVE_SYMBOLIZE 1
#endif
#endif

/* The call chain of the failed allocation, for a failure nobody saw. */
static void fa_print_where(void)
{
    int i;
    for (i = 2; i < fa_nbt && i < 9; i++) {
#ifdef HAVE_SYMBOLIZE
        char buf[512];
        __sanitizer_symbolize_pc(fa_bt[i], "%F %S", buf, sizeof buf);
        fprintf(stderr, "    %s\n", buf);
#else
        fprintf(stderr, "    %p\n", fa_bt[i]);
#endif
    }
}

static void *fa_malloc(size_t n, void *ud)
{
    void *p;
    (void)ud;
    if (fa_fails())
        return NULL;
    if ((p = malloc(n ? n : 1)))
        atomic_fetch_add(&fa_live, 1);
    return p;
}

static void *fa_realloc(void *p, size_t n, void *ud)
{
    void *q;
    (void)ud;
    if (fa_fails())
        return NULL;
    q = realloc(p, n ? n : 1);
    if (q && !p)
        atomic_fetch_add(&fa_live, 1);
    return q;
}

static void fa_free(void *p, void *ud)
{
    (void)ud;
    if (p)
        atomic_fetch_sub(&fa_live, 1);
    free(p);
}

static void fa_install(long fail_at)
{
    static const gelos_allocator a = {fa_malloc, fa_realloc, fa_free, NULL};
    atomic_store(&fa_count, 0);
    atomic_store(&fa_live, 0);
    fa_fail_at = fail_at;
    gelos_set_allocator(&a);
}

/* ---- snapshots of a folder: relative path and FNV-1a of each file ----- */

typedef struct snap {
    size_t n;
    char **path;
    uint64_t *hash;
} snap;

static snap *walk_into;
static size_t walk_root;
static int walk_tmp; /* temporaries seen */

static uint64_t file_hash(const char *p)
{
    uint64_t h = 1469598103934665603ull;
    int c;
    FILE *f = fopen(p, "rb");
    if (!f)
        return 0;
    while ((c = getc(f)) != EOF) {
        h ^= (unsigned char)c;
        h *= 1099511628211ull;
    }
    fclose(f);
    return h;
}

static int walk_fn(const char *p, const struct stat *st, int type, struct FTW *ftw)
{
    snap *s = walk_into;
    (void)st;
    (void)ftw;
    if (strstr(p + walk_root, ".tmp-") || strstr(p + walk_root, "/.ingest-")) {
        fprintf(stderr, "  left behind: %s\n", p + walk_root);
        walk_tmp++;
    }
    if (type != FTW_F)
        return 0;
    s->path = realloc(s->path, (s->n + 1) * sizeof *s->path);
    s->hash = realloc(s->hash, (s->n + 1) * sizeof *s->hash);
    s->path[s->n] = strdup(p + walk_root);
    s->hash[s->n] = file_hash(p);
    s->n++;
    return 0;
}

static void snap_take(const char *dir, snap *s)
{
    memset(s, 0, sizeof *s);
    walk_into = s;
    walk_root = strlen(dir);
    walk_tmp = 0;
    nftw(dir, walk_fn, 16, FTW_PHYS);
}

static void snap_free(snap *s)
{
    size_t i;
    for (i = 0; i < s->n; i++)
        free(s->path[i]);
    free(s->path);
    free(s->hash);
    memset(s, 0, sizeof *s);
}

/* A stage's record of what it read (*inputs.json) marked incomplete: what
 * a run that failed after its first output leaves by design, so that the
 * next stage says the last run did not finish. */
static int incomplete_record(const char *dir, const char *rel)
{
    char p[4096], buf[512];
    size_t n, len = strlen(rel);
    FILE *f;
    if (len < 11 || strcmp(rel + len - 11, "inputs.json") != 0)
        return 0;
    snprintf(p, sizeof p, "%s%s", dir, rel);
    if (!(f = fopen(p, "rb")))
        return 0;
    n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    return strstr(buf, "\"complete\": false") != NULL;
}

/* 1 found with that hash, 0 found with another, -1 absent */
static int snap_has(const snap *s, const char *path, uint64_t h)
{
    size_t i;
    for (i = 0; i < s->n; i++)
        if (strcmp(s->path[i], path) == 0)
            return s->hash[i] == h;
    return -1;
}

/* work := a fresh copy of base */
static void fresh_copy(const char *work, const char *base)
{
    char cmd[8192];
    snprintf(cmd, sizeof cmd, "rm -rf '%s' && cp -a '%s' '%s'", work, base, work);
    if (system(cmd) != 0)
        fprintf(stderr, "FAIL: %s\n", cmd);
}

/* ---- one stage: a function of the working folder ---------------------- */

typedef gelos_status (*stage_fn)(const char *dir, gelos_diag *d);

static gelos_status run_clean(const char *dir, gelos_diag *d)
{
    gelos_clean_opts o;
    gelos_clean_summary s;
    gelos_clean_opts_default(&o);
    o.threads = 1;
    return gelos_clean_corpus(dir, &o, NULL, NULL, &s, d);
}

static gelos_status run_segment(const char *dir, gelos_diag *d)
{
    gelos_segment_opts o;
    gelos_segment_summary s;
    gelos_segment_opts_default(&o);
    o.gmm.threads = 1;
    o.gmm.n_init = 2;
    return gelos_segment_corpus(dir, &o, NULL, NULL, &s, d);
}

static gelos_status run_annotate(const char *dir, gelos_diag *d)
{
    gelos_annotate_opts o;
    gelos_annotate_summary s;
    gelos_annotate_opts_default(&o);
    o.review = 0;
    return gelos_annotate_corpus(dir, &o, NULL, NULL, &s, d);
}

static gelos_status run_blinks(const char *dir, gelos_diag *d)
{
    gelos_blink_corpus_summary s;
    return gelos_blink_corpus(dir, NULL, NULL, &s, d);
}

static gelos_status run_train(const char *dir, gelos_diag *d)
{
    gelos_train_opts o;
    gelos_train_corpus_run run;
    gelos_train_corpus_summary s;
    gelos_status st = GELOS_OK;
    int i;
    gelos_train_opts_default(&o);
    o.n_reest = 1;
    o.init_iter = 2;
    o.rest_iter = 1;
    o.second_pass = 0;
    memset(&run, 0, sizeof run);
    for (i = 0; i < 2 && !st; i++) {
        memset(&s, 0, sizeof s);
        st = gelos_train_corpus(dir, i ? "head" : "face", &o, &run, &s, d);
        gelos_train_log_free(&s.log);
    }
    return st;
}

static gelos_status run_generate(const char *dir, gelos_diag *d)
{
    gelos_laugh_models m;
    gelos_laugh_opts o;
    gelos_laugh g;
    char path[4096];
    gelos_status st;
    gelos_laugh_init(&g);
    if ((st = gelos_laugh_models_load(dir, &m, d)))
        return st;
    gelos_laugh_opts_default(&o);
    o.n_osc = 2;
    if (!(st = gelos_laugh_generate(&m, "A-B-A", &o, &g, d))) {
        snprintf(path, sizeof path, "%s/gen/laugh.c3d", dir);
        st = gelos_c3d_write_take_path(path, &g.take, d);
    }
    gelos_laugh_free(&g);
    gelos_laugh_models_free(&m);
    return st;
}

static char first_utt[256];

static gelos_status run_textgrid(const char *dir, gelos_diag *d)
{
    gelos_textgrid tg;
    char in[4096], out[4096];
    gelos_status st;
    snprintf(in, sizeof in, "%s/annotations/%s.TextGrid", dir, first_utt);
    snprintf(out, sizeof out, "%s/gen/copy.TextGrid", dir);
    if ((st = gelos_textgrid_read_path(in, &tg, d)))
        return st;
    st = gelos_textgrid_write_path(out, &tg, d);
    gelos_textgrid_free(&tg);
    return st;
}

static gelos_status run_eaf(const char *dir, gelos_diag *d)
{
    gelos_eaf e;
    char in[4096], out[4096];
    gelos_status st;
    snprintf(in, sizeof in, "%s/annotations/%s.eaf", dir, first_utt);
    snprintf(out, sizeof out, "%s/gen/copy.eaf", dir);
    if ((st = gelos_eaf_read_path(in, &e, d)))
        return st;
    st = gelos_eaf_write_path(out, &e, d);
    gelos_eaf_free(&e);
    return st;
}

static gelos_status run_pca(const char *dir, gelos_diag *d)
{
    gelos_pca_model m;
    char in[4096], out[4096];
    gelos_status st;
    snprintf(in, sizeof in, "%s/segment/pca_face.txt", dir);
    snprintf(out, sizeof out, "%s/gen/pca_face.txt", dir);
    if ((st = gelos_pca_model_read_path(in, &m, d)))
        return st;
    st = gelos_pca_model_write_path(out, &m, d);
    gelos_pca_model_free(&m);
    return st;
}

/* Sweep one stage. base: the corpus before it; work: scratch. After the
 * sweep, work holds the successful run (the next stage's base). */
static void sweep(const char *name, stage_fn fn, const char *base, const char *work, int points)
{
    snap s0, s1, s2, s;
    gelos_diag d;
    gelos_status st;
    long n, k;
    long *ks = malloc((size_t)(points + 64) * sizeof *ks);
    int nk = 0, i, bad_status = 0, bad_files = 0, leaks = 0, left = 0, tolerated = 0;
    size_t j;

    snap_take(base, &s0);
    /* two successful runs: what the stage writes, and which files differ
     * between runs (times in reports) */
    fresh_copy(work, base);
    gelos_diag_init(&d);
    fa_install(0);
    st = fn(work, &d);
    gelos_set_allocator(NULL);
    n = atomic_load(&fa_count);
    CHECK_OK(st, &d);
    CHECK_MSG(atomic_load(&fa_live) == 0, "%s: %ld blocks live after a good run", name,
              (long)atomic_load(&fa_live));
    snap_take(work, &s1);
    fresh_copy(work, base);
    gelos_diag_init(&d);
    CHECK_OK(fn(work, &d), &d);
    snap_take(work, &s2);

    for (k = 1; k <= n && k <= 48; k++)
        ks[nk++] = k;
    for (i = 1; i <= points && n > 48; i++) {
        /* spread geometrically between 48 and n */
        double x = 48.0 * pow((double)n / 48.0, (double)i / points);
        k = (long)x;
        if (k > ks[nk - 1])
            ks[nk++] = k;
    }
    for (i = 0; i < nk; i++) {
        k = ks[i];
        fresh_copy(work, base);
        gelos_diag_init(&d);
        fa_install(k);
        st = fn(work, &d);
        gelos_set_allocator(NULL);
        if (atomic_load(&fa_live) != 0) {
            fprintf(stderr, "%s: allocation %ld failing leaves %ld blocks\n", name, k,
                    (long)atomic_load(&fa_live));
            leaks++;
        }
        snap_take(work, &s);
        left += walk_tmp;
        if (st == GELOS_OK && atomic_load(&fa_count) >= k) {
            /* a failure the call did without (a buffer it has a slower
             * path for, a cache the phase does not use) is fine only if
             * the output is all there, as a good run writes it */
            size_t a, differ = 0;
            for (a = 0; a < s1.n; a++)
                if (snap_has(&s, s1.path[a], s1.hash[a]) != 1 &&
                    snap_has(&s2, s1.path[a], s1.hash[a]) == 1) {
                    if (differ++ < 3)
                        fprintf(stderr,
                                "%s: allocation %ld of %ld failed, status OK, and %s is not "
                                "what a good run writes\n",
                                name, k, n, s1.path[a]);
                }
            if (differ) {
                fprintf(stderr, "  the allocation was asked for in\n");
                fa_print_where();
                bad_status++;
            } else {
                tolerated++;
            }
        }
        for (j = 0; j < s.n; j++) {
            int was = snap_has(&s0, s.path[j], s.hash[j]);
            int good = snap_has(&s1, s.path[j], s.hash[j]);
            if (was == 1 || good == 1 || (st != GELOS_OK && incomplete_record(work, s.path[j])))
                continue;
            /* a file two good runs write differently (timings) */
            {
                size_t a, b;
                int volatile_file = 0;
                for (a = 0; a < s1.n; a++)
                    if (strcmp(s1.path[a], s.path[j]) == 0)
                        for (b = 0; b < s2.n; b++)
                            if (strcmp(s2.path[b], s.path[j]) == 0 && s1.hash[a] != s2.hash[b])
                                volatile_file = 1;
                if (volatile_file)
                    continue;
            }
            fprintf(stderr,
                    "%s: allocation %ld failing leaves %s neither as it was nor as a good "
                    "run writes it\n",
                    name, k, s.path[j]);
            bad_files++;
        }
        snap_free(&s);
    }
    /* leave the good run in work */
    fresh_copy(work, base);
    gelos_diag_init(&d);
    CHECK_OK(fn(work, &d), &d);
    printf("%-9s %8ld allocations, %3d failure points: %d done without (output whole), %d with "
           "status OK and output short, %d leaking, %d temporaries left, %d files half-written\n",
           name, n, nk, tolerated, bad_status, leaks, left, bad_files);
    CHECK_MSG(bad_status == 0, "%s", name);
    CHECK_MSG(leaks == 0, "%s", name);
    CHECK_MSG(left == 0, "%s", name);
    CHECK_MSG(bad_files == 0, "%s", name);
    CHECK_MSG(nk >= 2, "%s: %d failure points", name, nk);
    snap_free(&s0);
    snap_free(&s1);
    snap_free(&s2);
    free(ks);
}

int main(int argc, char **argv)
{
    char raw[1024], a[1024], b[1024], cmd[16384];
    FILE *p;
    if (argc != 3) {
        fprintf(stderr, "usage: test_stage_alloc GELOS TMPDIR\n");
        return 2;
    }
    snprintf(raw, sizeof raw, "%s/stage_alloc/raw", argv[2]);
    snprintf(a, sizeof a, "%s/stage_alloc/a", argv[2]);
    snprintf(b, sizeof b, "%s/stage_alloc/b", argv[2]);
    snprintf(
        cmd, sizeof cmd,
        "rm -rf '%s/stage_alloc' && '%s' synth --preset small -n 3 --seed 3 --no-audio -o '%s' "
        "> /dev/null && '%s' ingest '%s' -o '%s' > /dev/null && mkdir -p '%s/gen'",
        argv[2], argv[1], raw, argv[1], raw, a, a);
    if (system(cmd) != 0) {
        fprintf(stderr, "FAIL: %s\n", cmd);
        return 1;
    }
    sweep("clean", run_clean, a, b, 24);
    sweep("segment", run_segment, b, a, 24);
    sweep("annotate", run_annotate, a, b, 24);
    snprintf(cmd, sizeof cmd, "ls '%s/annotations' | sed -n 's/\\.TextGrid$//p' | head -1", b);
    if ((p = popen(cmd, "r"))) {
        if (!fgets(first_utt, sizeof first_utt, p))
            first_utt[0] = 0;
        first_utt[strcspn(first_utt, "\n")] = 0;
        pclose(p);
    }
    CHECK(first_utt[0] != 0);
    /* the file formats on the annotated corpus, before the slow stages */
    sweep("textgrid", run_textgrid, b, a, 24);
    sweep("eaf", run_eaf, a, b, 24);
    sweep("pca", run_pca, b, a, 24);
    sweep("blinks", run_blinks, a, b, 16);
    sweep("train", run_train, b, a, 8);
    sweep("generate", run_generate, a, b, 16);
    return tu_finish("test_stage_alloc");
}
