/* core: status texts, diagnostics, allocation hook, byte sources, atomic
 * files, takes and rotations. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "gelos_core.h"
#include "gelos_take.h"
#include "testutil.h"

/* ---- a failing allocator: the k-th allocation (1-based) returns NULL ---- */
typedef struct fail_alloc {
    long count, fail_at, live;
} fail_alloc;

static void *fa_malloc(size_t n, void *ud)
{
    fail_alloc *fa = ud;
    if (++fa->count == fa->fail_at)
        return NULL;
    fa->live++;
    return malloc(n);
}

static void *fa_realloc(void *p, size_t n, void *ud)
{
    fail_alloc *fa = ud;
    if (++fa->count == fa->fail_at)
        return NULL;
    if (!p)
        fa->live++;
    return realloc(p, n);
}

static void fa_free(void *p, void *ud)
{
    fail_alloc *fa = ud;
    fa->live--;
    free(p);
}

static void test_status(void)
{
    int s;
    for (s = 0; s < GELOS_STATUS_COUNT; s++) {
        const char *txt = gelos_status_str((gelos_status)s);
        CHECK(txt && *txt);
        CHECK_MSG(strcmp(txt, "unknown status") != 0, "status %d has no text", s);
    }
    CHECK(strcmp(gelos_status_str((gelos_status)GELOS_STATUS_COUNT), "unknown status") == 0);
    CHECK(strcmp(gelos_status_str(GELOS_OK), "success") == 0);
}

static void test_diag(void)
{
    gelos_diag d;
    char buf[256];
    gelos_diag_init(&d);
    CHECK(d.offset == -1 && d.line == 0 && d.message[0] == 0);
    CHECK(gelos_diag_set(&d, GELOS_ERR_FORMAT, "take_07.csv", 9, 212, -1,
                         "expected a number in column '%s', found \"%s\"", "Face_LipUpper X",
                         "1.2.3") == GELOS_ERR_FORMAT);
    gelos_diag_format(&d, buf, sizeof buf);
    CHECK(
        strcmp(
            buf,
            "take_07.csv:9:212: expected a number in column 'Face_LipUpper X', found \"1.2.3\"") ==
        0);
    gelos_diag_set(&d, GELOS_ERR_TRUNCATED, "a.c3d", 0, 0, 1536, "data block ends early");
    gelos_diag_format(&d, buf, sizeof buf);
    CHECK(strcmp(buf, "a.c3d: byte 1536: data block ends early") == 0);
    gelos_diag_prefix(&d, "take %s: ", "s1_u001");
    gelos_diag_format(&d, buf, sizeof buf);
    CHECK(strcmp(buf, "a.c3d: byte 1536: take s1_u001: data block ends early") == 0);
    gelos_diag_set(&d, GELOS_ERR_IO, "x", 3, 0, -1, "m");
    gelos_diag_format(&d, buf, sizeof buf);
    CHECK(strcmp(buf, "x:3: m") == 0);
    for (int i = 0; i < 20; i++)
        gelos_diag_warn(&d, "w%d", i);
    CHECK(d.n_warn == 20);
    CHECK(strcmp(d.warn[15], "w15") == 0);
    /* a repeated text is counted on its first slot, not kept again */
    {
        gelos_diag r, all;
        gelos_diag_init(&r);
        gelos_diag_init(&all);
        for (int i = 0; i < 5; i++)
            gelos_diag_warn(&r, "frame %d jumps", 7);
        gelos_diag_warn(&r, "other");
        CHECK(r.n_warn == 6 && r.n_kept == 2 && r.warn_times[0] == 5 && r.warn_times[1] == 1);
        CHECK(strcmp(r.warn[1], "other") == 0);
        gelos_diag_take_warnings(&all, &r);
        gelos_diag_take_warnings(&all, &r);
        CHECK(all.n_warn == 12 && all.n_kept == 2 && all.warn_times[0] == 10);
        gelos_diag_take_warnings(&all, &d); /* 20 distinct, 14 fit */
        CHECK(all.n_warn == 32 && all.n_kept == GELOS_DIAG_MAX_WARN);
    }
    /* NULL diagnostics are accepted everywhere */
    CHECK(gelos_diag_set(NULL, GELOS_ERR_IO, "p", 0, 0, -1, "x") == GELOS_ERR_IO);
    gelos_diag_warn(NULL, "x");
    /* a long message is cut, not overflowed */
    {
        char big[3000];
        memset(big, 'a', sizeof big - 1);
        big[sizeof big - 1] = 0;
        gelos_diag_set(&d, GELOS_ERR_FORMAT, big, 1, 1, -1, "%s", big);
        CHECK(strlen(d.message) == sizeof d.message - 1);
        CHECK(gelos_diag_format(&d, buf, sizeof buf) > sizeof buf);
        CHECK(strlen(buf) == sizeof buf - 1);
    }
}

static void test_alloc(void)
{
    size_t out;
    void *p;
    CHECK(gelos_mul_overflow(SIZE_MAX / 2 + 1, 2, &out) == 1);
    CHECK(gelos_mul_overflow(1000, 1000, &out) == 0 && out == 1000000);
    CHECK(gelos_add_overflow(SIZE_MAX, 1, &out) == 1);
    CHECK(gelos_calloc(SIZE_MAX / 4, 8) == NULL);
    CHECK(gelos_mallocarray(SIZE_MAX / 4, 8) == NULL);
    p = gelos_malloc(0);
    CHECK(p != NULL);
    CHECK(gelos_reallocarray(p, SIZE_MAX / 2, 4) == NULL);
    gelos_free(p);
    p = gelos_calloc(10, 10);
    CHECK(p && ((unsigned char *)p)[99] == 0);
    p = gelos_reallocarray(p, 20, 10);
    CHECK(p != NULL);
    gelos_free(p);
    gelos_free(NULL);
    {
        /* a growable array: first size, then doubling, never below need;
         * a failed growth leaves the array and its capacity as they were */
        size_t cap = 0, n, seen_caps[4] = {0, 0, 0, 0}, ns = 0;
        int *v = NULL, *nv, ok = 1;
        for (n = 0; n < 100; n++) {
            size_t was = cap;
            nv = gelos_grow(v, &cap, n + 1, sizeof *v, 16);
            CHECK(nv != NULL);
            if (!nv)
                break;
            /* each growth, whether realloc moved the block or grew it in place */
            if (cap != was && ns < 4)
                seen_caps[ns++] = cap;
            v = nv;
            v[n] = (int)n;
        }
        CHECK(seen_caps[0] == 16 && seen_caps[1] == 32 && seen_caps[2] == 64 && cap == 128);
        for (n = 0; n < 100; n++)
            ok &= v[n] == (int)n;
        CHECK(ok);
        CHECK(gelos_grow(v, &cap, 100, sizeof *v, 16) == v && cap == 128);
        nv = gelos_grow(v, &cap, 1000, sizeof *v, 16);
        CHECK(nv != NULL && cap == 1000);
        if (nv)
            v = nv;
        CHECK(gelos_grow(v, &cap, SIZE_MAX / 2, sizeof *v, 16) == NULL && cap == 1000);
        CHECK(v[99] == 99);
        gelos_free(v);
    }
    {
        char *s = gelos_asprintf("%s-%d", "ab", 12);
        CHECK(s && strcmp(s, "ab-12") == 0);
        gelos_free(s);
        s = gelos_strndup("abcdef", 3);
        CHECK(s && strcmp(s, "abc") == 0);
        gelos_free(s);
    }
}

static int fill_take(gelos_take *t)
{
    double p[3], q[4] = {0.9, 0.1, -0.2, 0.3}, pos[3] = {1, 1200, 3};
    size_t f, m;
    if (gelos_take_alloc(t, 50, 4, 1))
        return 1;
    t->rate = 100;
    for (m = 0; m < 4; m++) {
        char name[16];
        snprintf(name, sizeof name, "M%zu", m);
        if (gelos_take_set_marker_name(t, m, name))
            return 1;
    }
    for (f = 0; f < 50; f++) {
        for (m = 0; m < 4; m++) {
            if ((f + m) % 7 == 0)
                continue;
            p[0] = (double)f;
            p[1] = (double)m;
            p[2] = -(double)(f * m);
            gelos_take_set_sample(t, f, m, p, GELOS_SAMPLE_OBSERVED);
        }
        gelos_take_set_head(t, f, q, pos);
    }
    if (gelos_take_set_meta(t, "subject", "S01") || gelos_take_set_meta(t, "subject", "S02") ||
        gelos_take_add_event(t, "blink", "", 0.25, 0.2) || gelos_take_set_str(&t->name, "u1"))
        return 1;
    return 0;
}

static void test_take(void)
{
    gelos_take t, c;
    gelos_diag d;
    double *p;
    gelos_diag_init(&d);
    CHECK(fill_take(&t) == 0);
    CHECK_OK(gelos_take_validate(&t, &d), &d);
    CHECK(gelos_take_find_marker(&t, "M2") == 2 && gelos_take_find_marker(&t, "X") == -1);
    CHECK(strcmp(gelos_take_get_meta(&t, "subject"), "S02") == 0 && t.n_meta == 1);
    CHECK(gelos_take_count_missing(&t) == 29);
    CHECK_OK(gelos_take_copy(&c, &t), &d);
    CHECK(memcmp(c.mask, t.mask, 200) == 0 && c.n_events == 1 && strcmp(c.name, "u1") == 0);
    CHECK_OK(gelos_take_validate(&c, &d), &d);

    /* each invariant, broken once */
    p = gelos_take_xyz(&c, 1, 1);
    p[0] = NAN;
    CHECK(gelos_take_validate(&c, &d) == GELOS_ERR_INVALID && strstr(d.message, "NaN"));
    p[0] = 1.0;
    c.mask[0] = 0; /* frame 0 marker 0 is missing already (0 % 7): put a value in */
    gelos_take_xyz(&c, 0, 0)[0] = 5;
    CHECK(gelos_take_validate(&c, &d) == GELOS_ERR_INVALID && strstr(d.message, "marked missing"));
    gelos_take_clear_sample(&c, 0, 0);
    CHECK_OK(gelos_take_validate(&c, &d), &d);
    gelos_take_xyz(&c, 2, 1)[2] = 2e4;
    CHECK(gelos_take_validate(&c, &d) == GELOS_ERR_RANGE);
    gelos_take_xyz(&c, 2, 1)[2] = 0;
    gelos_take_set_marker_name(&c, 3, "M1");
    CHECK(gelos_take_validate(&c, &d) == GELOS_ERR_INVALID && strstr(d.message, "used twice"));
    gelos_take_set_marker_name(&c, 3, "M3");
    c.head_quat[4 * 5] = 2.0;
    CHECK(gelos_take_validate(&c, &d) == GELOS_ERR_INVALID && strstr(d.message, "norm"));
    memcpy(c.head_quat + 4 * 5, t.head_quat + 4 * 5, 4 * sizeof(double));
    c.head_euler[3 * 7 + 1] += 1.0;
    CHECK(gelos_take_validate(&c, &d) == GELOS_ERR_INVALID && strstr(d.message, "Euler"));
    c.head_euler[3 * 7 + 1] -= 1.0;
    c.neutral_frame = 50;
    CHECK(gelos_take_validate(&c, &d) == GELOS_ERR_RANGE);
    c.neutral_frame = 10;
    c.events[0].time = 0.6;
    CHECK(gelos_take_validate(&c, &d) == GELOS_ERR_RANGE);
    c.events[0].time = 0.2;
    c.rate = 0;
    CHECK(gelos_take_validate(&c, &d) == GELOS_ERR_INVALID);
    c.rate = 100;
    c.flags[1 * 4 + 2] = GELOS_SAMPLE_FILLED | GELOS_SAMPLE_OBSERVED;
    CHECK_OK(gelos_take_validate(&c, &d), &d);
    gelos_take_clear_sample(&c, 1, 2);
    c.flags[1 * 4 + 2] = GELOS_SAMPLE_SPIKE;
    CHECK(gelos_take_validate(&c, &d) == GELOS_ERR_INVALID && strstr(d.message, "flags"));
    gelos_take_free(&c);
    gelos_take_free(&c); /* twice is harmless */
    gelos_take_free(&t);
    gelos_take_free(NULL);

    CHECK(gelos_take_alloc(&t, SIZE_MAX / 2, 3, 0) == GELOS_ERR_OVERFLOW);
}

static void test_take_alloc_failures(void)
{
    long k;
    int failed_cleanly = 0;
    for (k = 1; k < 200; k++) {
        fail_alloc fa = {0, k, 0};
        gelos_allocator a = {fa_malloc, fa_realloc, fa_free, &fa};
        gelos_take t, c;
        int r;
        gelos_set_allocator(&a);
        r = fill_take(&t);
        if (r == 0) {
            if (gelos_take_copy(&c, &t) == GELOS_OK)
                gelos_take_free(&c);
            else
                failed_cleanly++;
        } else {
            failed_cleanly++;
        }
        gelos_take_free(&t);
        gelos_set_allocator(NULL);
        CHECK_MSG(fa.live == 0, "allocation %ld failing leaks %ld blocks", k, fa.live);
        if (fa.count < k)
            break; /* every allocation point has been exercised */
    }
    CHECK(failed_cleanly > 10);
}

static void test_rotation(void)
{
    int i;
    unsigned seed = 7;
    for (i = 0; i < 2000; i++) {
        double e[3], q[4], e2[3], q2[4], r[9], q3[4];
        seed = seed * 1103515245u + 12345u;
        e[0] = (double)(seed % 36000) / 100.0 - 180.0;
        seed = seed * 1103515245u + 12345u;
        e[1] = (double)(seed % 17800) / 100.0 - 89.0;
        seed = seed * 1103515245u + 12345u;
        e[2] = (double)(seed % 36000) / 100.0 - 180.0;
        gelos_euler_to_quat(e, q);
        gelos_quat_to_euler(q, e2);
        CHECK_NEAR(e2[0], e[0], 1e-9);
        CHECK_NEAR(e2[1], e[1], 1e-9);
        CHECK_NEAR(e2[2], e[2], 1e-9);
        gelos_quat_to_matrix(q, r);
        gelos_matrix_to_quat(r, q3);
        gelos_euler_to_quat(e2, q2);
        CHECK_NEAR(fabs(q[0] * q3[0] + q[1] * q3[1] + q[2] * q3[2] + q[3] * q3[3]), 1.0, 1e-12);
    }
    /* The documented signs: yaw turns forward (+Z) towards the subject's
     * left (+X); positive pitch nods forward (+Z goes down). */
    {
        double q[4], v[3] = {0, 0, 1}, o[3], e[3] = {90, 0, 0};
        gelos_euler_to_quat(e, q);
        gelos_quat_rotate(q, v, o);
        CHECK_NEAR(o[0], 1, 1e-12);
        CHECK_NEAR(o[2], 0, 1e-12);
        e[0] = 0;
        e[1] = 30;
        gelos_euler_to_quat(e, q);
        gelos_quat_rotate(q, v, o);
        CHECK(o[1] < -0.49 && o[1] > -0.51);
        /* gimbal lock */
        e[0] = 40;
        e[1] = 90;
        e[2] = 0;
        gelos_euler_to_quat(e, q);
        gelos_quat_to_euler(q, o);
        CHECK_NEAR(o[1], 90, 1e-6);
        CHECK_NEAR(o[0], 40, 1e-6);
    }
}

static void test_src(void)
{
    const char *text = "line one\r\nline two\n\nlast";
    char path[512], buf[64];
    gelos_src *s;
    gelos_diag d;
    const char *line;
    size_t len;
    FILE *f;
    int door;
    snprintf(path, sizeof path, "%s/src_test.txt", GELOS_TEST_TMP);
    f = fopen(path, "wb");
    CHECK(f != NULL);
    if (!f)
        return;
    fputs(text, f);
    fclose(f);
    for (door = 0; door < 3; door++) {
        FILE *ff = NULL;
        if (door == 0)
            CHECK_OK(gelos_src_open_path(&s, path, &d), &d);
        else if (door == 1) {
            ff = fopen(path, "rb");
            CHECK_OK(gelos_src_open_file(&s, ff, "f", &d), &d);
        } else
            CHECK_OK(gelos_src_open_mem(&s, text, strlen(text), "m", &d), &d);
        CHECK(gelos_src_size(s) == strlen(text));
        CHECK(gelos_src_getline(s, &line, &len) == 1 && len == 8 &&
              memcmp(line, "line one", 8) == 0);
        CHECK(gelos_src_getline(s, &line, &len) == 1 && len == 8 &&
              memcmp(line, "line two", 8) == 0);
        CHECK(gelos_src_getline(s, &line, &len) == 1 && len == 0);
        CHECK(gelos_src_getline(s, &line, &len) == 1 && len == 4 && memcmp(line, "last", 4) == 0);
        CHECK(gelos_src_getline(s, &line, &len) == 0);
        CHECK(gelos_src_seek(s, 5) == GELOS_OK);
        CHECK(gelos_src_read(s, buf, 3) == 3 && memcmp(buf, "one", 3) == 0);
        CHECK(gelos_src_tell(s) == 8);
        CHECK(gelos_src_seek(s, 1000) == GELOS_ERR_TRUNCATED);
        CHECK(gelos_src_seek(s, strlen(text) - 2) == GELOS_OK);
        CHECK(gelos_src_read(s, buf, 10) == 2);
        gelos_src_close(s);
        if (ff)
            fclose(ff);
    }
    CHECK(gelos_src_open_path(&s, "/nonexistent/x", &d) == GELOS_ERR_NOT_FOUND);
    CHECK(strstr(d.path, "/nonexistent/x") != NULL);
    /* a line longer than the 64 KiB window, through the file door */
    {
        size_t n = 200000, i;
        char *big = malloc(n + 2);
        for (i = 0; i < n; i++)
            big[i] = (char)('a' + i % 26);
        big[n] = '\n';
        big[n + 1] = 'z';
        f = fopen(path, "wb");
        fwrite(big, 1, n + 2, f);
        fclose(f);
        CHECK_OK(gelos_src_open_path(&s, path, &d), &d);
        CHECK(gelos_src_getline(s, &line, &len) == 1 && len == n && memcmp(line, big, n) == 0);
        CHECK(gelos_src_getline(s, &line, &len) == 1 && len == 1 && line[0] == 'z');
        gelos_src_close(s);
        free(big);
    }
    /* a pipe: not seekable, read into memory */
    {
        FILE *p = popen("printf 'ab\\ncd'", "r");
        CHECK(p != NULL);
        if (p) {
            CHECK_OK(gelos_src_open_file(&s, p, "pipe", &d), &d);
            CHECK(gelos_src_size(s) == 5);
            CHECK(gelos_src_getline(s, &line, &len) == 1 && len == 2);
            gelos_src_close(s);
            pclose(p);
        }
    }
}

static gelos_status write_hello(FILE *f, const void *ctx, gelos_diag *d)
{
    const int *fail = ctx;
    fputs("hello", f);
    return *fail ? gelos_diag_set(d, GELOS_ERR_RANGE, NULL, 0, 0, -1, "refused") : GELOS_OK;
}

static void test_afile(void)
{
    char path[512], buf[64];
    gelos_afile *af;
    gelos_diag d;
    FILE *f;
    size_t n;
    struct stat sb;
    snprintf(path, sizeof path, "%s/afile.txt", GELOS_TEST_TMP);
    remove(path);
    CHECK_OK(gelos_write_file_atomic(path, "first", 5, &d), &d);
    /* an aborted write leaves the old content and no temporary file */
    CHECK_OK(gelos_afile_open(&af, path, &d), &d);
    fputs("second, half written", gelos_afile_stream(af));
    gelos_afile_abort(af);
    f = fopen(path, "rb");
    n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    CHECK(n == 5 && memcmp(buf, "first", 5) == 0);
    {
        char cmd[700];
        snprintf(cmd, sizeof cmd, "ls %s | grep -c 'afile.txt.tmp' > /dev/null", GELOS_TEST_TMP);
        CHECK(system(cmd) != 0); /* grep finds nothing */
    }
    CHECK_OK(gelos_afile_open(&af, path, &d), &d);
    fputs("second", gelos_afile_stream(af));
    CHECK_OK(gelos_afile_commit(af, &d), &d);
    f = fopen(path, "rb");
    n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    CHECK(n == 6 && memcmp(buf, "second", 6) == 0);
    CHECK(stat(path, &sb) == 0 && (sb.st_mode & 0044) != 0); /* not left 0600 */
    {
        int fail = 1;
        CHECK(gelos_write_atomic(path, write_hello, &fail, &d) == GELOS_ERR_RANGE);
        CHECK(strcmp(d.path, path) == 0 && strcmp(d.message, "refused") == 0);
        f = fopen(path, "rb");
        n = fread(buf, 1, sizeof buf, f);
        fclose(f);
        CHECK(n == 6 && memcmp(buf, "second", 6) == 0); /* untouched */
        fail = 0;
        CHECK_OK(gelos_write_atomic(path, write_hello, &fail, &d), &d);
        f = fopen(path, "rb");
        n = fread(buf, 1, sizeof buf, f);
        fclose(f);
        CHECK(n == 5 && memcmp(buf, "hello", 5) == 0);
    }
    CHECK(gelos_afile_open(&af, "/nonexistent-dir/x", &d) == GELOS_ERR_IO);
    CHECK(strstr(d.message, "cannot create") != NULL);
    snprintf(path, sizeof path, "%s/a/b/c", GELOS_TEST_TMP);
    CHECK_OK(gelos_mkdirs(path, &d), &d);
    CHECK(stat(path, &sb) == 0 && S_ISDIR(sb.st_mode));
}

int main(void)
{
    test_status();
    test_diag();
    test_alloc();
    test_take();
    test_take_alloc_failures();
    test_rotation();
    test_src();
    test_afile();
    return tu_finish("test_core");
}
