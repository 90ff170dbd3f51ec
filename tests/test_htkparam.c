/* HTK parameter files: golden bytes, round trips through the three doors,
 * a byte-swapped file, corrupt headers. */
#include <string.h>

#include "gelos_htkparam.h"
#include "testutil.h"

static const unsigned char golden[] = {
    0x00, 0x00, 0x00, 0x02, /* nSamples 2 */
    0x00, 0x01, 0x86, 0xA0, /* sampPeriod 100000 (10 ms) */
    0x00, 0x0C,             /* sampSize 12 */
    0x00, 0x09,             /* parmKind USER */
    0x3F, 0x80, 0x00, 0x00, 0x40, 0x00, 0x00, 0x00, 0xBF, 0x00, 0x00, 0x00, /* 1 2 -0.5 */
    0x00, 0x00, 0x00, 0x00, 0x42, 0xC8, 0x00, 0x00, 0x3E, 0x80, 0x00, 0x00, /* 0 100 0.25 */
};

static void test_golden(void)
{
    gelos_htkparam p, q;
    gelos_diag d;
    char path[512];
    FILE *f;
    unsigned char buf[256];
    size_t n;
    static const float v[6] = {1, 2, -0.5f, 0, 100, 0.25f};
    gelos_diag_init(&d);
    CHECK_OK(gelos_htkparam_alloc(&p, 2, 3, 100000, GELOS_HTK_USER), &d);
    memcpy(p.data, v, sizeof v);
    snprintf(path, sizeof path, "%s/golden.cmp", GELOS_TEST_TMP);
    CHECK_OK(gelos_htkparam_write_path(path, &p, &d), &d);
    f = fopen(path, "rb");
    CHECK(f != NULL);
    n = f ? fread(buf, 1, sizeof buf, f) : 0;
    if (f)
        fclose(f);
    CHECK(n == sizeof golden && memcmp(buf, golden, n) == 0);
    CHECK_OK(gelos_htkparam_read_path(path, &q, &d), &d);
    CHECK(q.n_frames == 2 && q.dim == 3 && q.samp_period == 100000 && q.parm_kind == 9);
    CHECK(q.swapped == 0 && memcmp(q.data, v, sizeof v) == 0);
    gelos_htkparam_free(&q);
    f = fopen(path, "rb");
    CHECK_OK(gelos_htkparam_read_file(f, "golden", &q, &d), &d);
    if (f)
        fclose(f);
    CHECK(q.n_frames == 2 && memcmp(q.data, v, sizeof v) == 0);
    gelos_htkparam_free(&q);
    gelos_htkparam_free(&p);
}

static void test_swapped_and_corrupt(void)
{
    unsigned char b[sizeof golden];
    gelos_htkparam q;
    gelos_diag d;
    size_t i;
    /* little-endian writer: every 4-byte word and the two 2-byte fields swapped */
    memcpy(b, golden, sizeof b);
    for (i = 0; i < sizeof b; i += 4) {
        if (i == 8) {
            unsigned char t = b[8];
            b[8] = b[9];
            b[9] = t;
            t = b[10];
            b[10] = b[11];
            b[11] = t;
            continue;
        }
        unsigned char t0 = b[i], t1 = b[i + 1];
        b[i] = b[i + 3];
        b[i + 1] = b[i + 2];
        b[i + 2] = t1;
        b[i + 3] = t0;
    }
    gelos_diag_init(&d);
    CHECK_OK(gelos_htkparam_read_mem(b, sizeof b, "le", &q, &d), &d);
    CHECK(q.swapped == 1 && d.n_warn == 1 && q.data[4] == 100.0f);
    gelos_htkparam_free(&q);

    gelos_diag_init(&d);
    CHECK(gelos_htkparam_read_mem(golden, 7, "short", &q, &d) == GELOS_ERR_TRUNCATED);
    CHECK(gelos_htkparam_read_mem(golden, sizeof golden - 4, "cut", &q, &d) == GELOS_ERR_TRUNCATED);
    CHECK(d.offset == (long long)sizeof golden - 4);
    memcpy(b, golden, sizeof b);
    b[9] = 10; /* sampSize 10 */
    CHECK(gelos_htkparam_read_mem(b, sizeof b, "size", &q, &d) == GELOS_ERR_FORMAT);
    CHECK(d.offset == 8);
    memcpy(b, golden, sizeof b);
    b[10] = 0x04; /* _C compressed */
    CHECK(gelos_htkparam_read_mem(b, sizeof b, "comp", &q, &d) == GELOS_ERR_UNSUPPORTED);
    memcpy(b, golden, sizeof b);
    b[4] = b[5] = b[6] = b[7] = 0;
    CHECK(gelos_htkparam_read_mem(b, sizeof b, "period", &q, &d) == GELOS_ERR_FORMAT);
    CHECK(q.data == NULL);
}

static void test_write_errors(void)
{
    gelos_htkparam p;
    gelos_diag d;
    FILE *f = tmpfile();
    gelos_diag_init(&d);
    CHECK_OK(gelos_htkparam_alloc(&p, 1, 2, 0, GELOS_HTK_USER), &d);
    CHECK(gelos_htkparam_write_file(f, &p, &d) == GELOS_ERR_INVALID);
    p.samp_period = 100000;
    p.data[1] = (float)NAN;
    CHECK(gelos_htkparam_write_file(f, &p, &d) == GELOS_ERR_INVALID);
    gelos_htkparam_free(&p);
    gelos_htkparam_free(NULL);
    if (f)
        fclose(f);
}

int main(void)
{
    test_golden();
    test_swapped_and_corrupt();
    test_write_errors();
    return tu_finish("test_htkparam");
}
