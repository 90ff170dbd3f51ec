/* WAV and HTK label files: round trips through the three doors, tolerant
 * WAV reading (extensible, odd LIST chunk, 24-bit, float, interrupted data
 * chunk), corrupt inputs with their byte offsets and line:column, and a
 * golden HTK label file. */
#include "gelos_core.h"
#include "gelos_htk.h"
#include "gelos_wav.h"
#include "testutil.h"

static void put16(unsigned char *p, unsigned v)
{
    p[0] = (unsigned char)(v & 255);
    p[1] = (unsigned char)(v >> 8);
}

static void put32(unsigned char *p, unsigned long v)
{
    put16(p, (unsigned)(v & 0xFFFF));
    put16(p + 2, (unsigned)(v >> 16));
}

static void test_wav_roundtrip(void)
{
    int16_t s[1000];
    gelos_wav w;
    gelos_diag d;
    char path[512];
    size_t i, n;
    char *bytes;
    FILE *f;

    for (i = 0; i < 1000; i++)
        s[i] = (int16_t)((long)(i * 7919 % 65536) - 32768);
    snprintf(path, sizeof path, "%s/wav_rt.wav", GELOS_TEST_TMP);
    gelos_diag_init(&d);
    CHECK_OK(gelos_wav_write_path(path, s, 500, 2, 22050, &d), &d);
    bytes = tu_slurp(path, &n);
    CHECK(bytes && n == 44 + 2000);
    if (bytes) {
        CHECK(memcmp(bytes, "RIFF", 4) == 0 && memcmp(bytes + 8, "WAVEfmt ", 8) == 0);
        CHECK(memcmp(bytes + 36, "data", 4) == 0);
        CHECK_OK(gelos_wav_read_mem(bytes, n, "rt.wav", &w, &d), &d);
        CHECK(w.rate == 22050 && w.channels == 2 && w.n_frames == 500 && w.src_bits == 16);
        CHECK(w.samples && memcmp(w.samples, s, sizeof s) == 0);
        gelos_wav_free(&w);
        free(bytes);
    }
    CHECK_OK(gelos_wav_read_path(path, &w, &d), &d);
    CHECK(w.n_frames == 500 && w.samples && w.samples[999] == s[999]);
    gelos_wav_free(&w);
    f = fopen(path, "rb");
    CHECK(f != NULL);
    if (f) {
        CHECK_OK(gelos_wav_read_file(f, "stream", &w, &d), &d);
        CHECK(w.n_frames == 500);
        gelos_wav_free(&w);
        fclose(f);
    }
    gelos_wav_free(NULL);
    /* invalid arguments */
    CHECK(gelos_wav_write_path(path, s, 10, 0, 16000, &d) == GELOS_ERR_INVALID);
    CHECK(gelos_wav_write_path(path, s, 10, 1, 0, &d) == GELOS_ERR_INVALID);
}

/* An extensible 24-bit mono file with an odd-sized LIST chunk (and its pad
 * byte) before the data and a "fact" chunk after it. */
static void test_wav_tolerant(void)
{
    unsigned char b[256];
    size_t p = 0;
    gelos_wav w;
    gelos_diag d;
    gelos_diag_init(&d);
    memcpy(b, "RIFF", 4);
    memcpy(b + 8, "WAVE", 4);
    p = 12;
    memcpy(b + p, "fmt ", 4);
    put32(b + p + 4, 40);
    put16(b + p + 8, 0xFFFE);
    put16(b + p + 10, 1);
    put32(b + p + 12, 48000);
    put32(b + p + 16, 48000 * 3);
    put16(b + p + 20, 3);
    put16(b + p + 22, 24);
    put16(b + p + 24, 22);
    put16(b + p + 26, 24);
    put32(b + p + 28, 4);
    memset(b + p + 32, 0, 16);
    put16(b + p + 32, 1); /* KSDATAFORMAT_SUBTYPE_PCM begins 01 00 */
    p += 48;
    memcpy(b + p, "LIST", 4);
    put32(b + p + 4, 5);
    memcpy(b + p + 8, "INFOx", 5);
    b[p + 13] = 0; /* pad */
    p += 14;
    memcpy(b + p, "data", 4);
    put32(b + p + 4, 9);
    /* 3 samples: 0x7FFF00 -> 32767, 0x800000 -> -32768, 0x000100 -> 1 */
    b[p + 8] = 0x00;
    b[p + 9] = 0xFF;
    b[p + 10] = 0x7F;
    b[p + 11] = 0x00;
    b[p + 12] = 0x00;
    b[p + 13] = 0x80;
    b[p + 14] = 0x00;
    b[p + 15] = 0x01;
    b[p + 16] = 0x00;
    b[p + 17] = 0; /* pad of the odd data chunk */
    p += 18;
    memcpy(b + p, "fact", 4);
    put32(b + p + 4, 4);
    put32(b + p + 8, 3);
    p += 12;
    put32(b + 4, (unsigned long)(p - 8));
    CHECK_OK(gelos_wav_read_mem(b, p, "ext.wav", &w, &d), &d);
    CHECK(w.rate == 48000 && w.channels == 1 && w.n_frames == 3 && w.src_bits == 24);
    CHECK(w.samples && w.samples[0] == 32767 && w.samples[1] == -32768 && w.samples[2] == 1);
    gelos_wav_free(&w);

    /* an interrupted recording: the data chunk claims more than the file has */
    put32(b + 12 + 48 + 14 + 4, 3000);
    gelos_diag_init(&d);
    CHECK_OK(gelos_wav_read_mem(b, 12 + 48 + 14 + 8 + 6, "cut.wav", &w, &d), &d);
    CHECK(w.n_frames == 2 && d.n_warn == 1);
    gelos_wav_free(&w);

    /* 32-bit float */
    {
        unsigned char c[64];
        float v[2] = {0.5f, -1.0f};
        memcpy(c, "RIFF", 4);
        put32(c + 4, 36 + 8);
        memcpy(c + 8, "WAVEfmt ", 8);
        put32(c + 16, 16);
        put16(c + 20, 3);
        put16(c + 22, 1);
        put32(c + 24, 8000);
        put32(c + 28, 32000);
        put16(c + 32, 4);
        put16(c + 34, 32);
        memcpy(c + 36, "data", 4);
        put32(c + 40, 8);
        memcpy(c + 44, v, 8); /* little-endian host assumed by this fixture */
        CHECK_OK(gelos_wav_read_mem(c, 52, "float.wav", &w, &d), &d);
        CHECK(w.n_frames == 2 && w.src_float && w.samples[0] == 16384 && w.samples[1] == -32768);
        gelos_wav_free(&w);
    }
}

static void test_wav_corrupt(void)
{
    gelos_wav w;
    gelos_diag d;
    unsigned char b[64];
    int16_t s[4] = {1, 2, 3, 4};
    char path[512];
    size_t n;
    char *bytes;

    gelos_diag_init(&d);
    CHECK(gelos_wav_read_mem("RIFF", 4, "short.wav", &w, &d) == GELOS_ERR_TRUNCATED);
    CHECK(w.samples == NULL);
    memset(b, 0, sizeof b);
    memcpy(b, "RIFX\0\0\0\0WAVE", 12);
    CHECK(gelos_wav_read_mem(b, 12, "be.wav", &w, &d) == GELOS_ERR_FORMAT && d.offset == 0);
    memcpy(b, "RIFF\0\0\0\0WAVX", 12);
    CHECK(gelos_wav_read_mem(b, 12, "x.wav", &w, &d) == GELOS_ERR_FORMAT && d.offset == 8);
    memcpy(b, "RIFF\0\0\0\0WAVE", 12);
    CHECK(gelos_wav_read_mem(b, 12, "empty.wav", &w, &d) == GELOS_ERR_FORMAT);
    CHECK(strstr(d.message, "fmt") != NULL);

    snprintf(path, sizeof path, "%s/wav_c.wav", GELOS_TEST_TMP);
    CHECK_OK(gelos_wav_write_path(path, s, 4, 1, 16000, &d), &d);
    bytes = tu_slurp(path, &n);
    if (!bytes)
        return;
    /* ADPCM: unsupported, pointing at the format tag */
    put16((unsigned char *)bytes + 20, 2);
    CHECK(gelos_wav_read_mem(bytes, n, "adpcm.wav", &w, &d) == GELOS_ERR_UNSUPPORTED);
    CHECK(d.offset == 20);
    put16((unsigned char *)bytes + 20, 1);
    /* 12 bits per sample */
    put16((unsigned char *)bytes + 34, 12);
    CHECK(gelos_wav_read_mem(bytes, n, "12bit.wav", &w, &d) == GELOS_ERR_UNSUPPORTED);
    put16((unsigned char *)bytes + 34, 16);
    /* block align disagreeing with channels x bytes */
    put16((unsigned char *)bytes + 32, 3);
    CHECK(gelos_wav_read_mem(bytes, n, "align.wav", &w, &d) == GELOS_ERR_FORMAT && d.offset == 32);
    put16((unsigned char *)bytes + 32, 2);
    /* cut inside the fmt chunk */
    CHECK(gelos_wav_read_mem(bytes, 30, "cutfmt.wav", &w, &d) == GELOS_ERR_TRUNCATED);
    /* data chunk renamed: no data */
    memcpy(bytes + 36, "date", 4);
    CHECK(gelos_wav_read_mem(bytes, n, "nodata.wav", &w, &d) == GELOS_ERR_FORMAT);
    free(bytes);
    snprintf(path, sizeof path, "%s/does-not-exist.wav", GELOS_TEST_TMP);
    CHECK(gelos_wav_read_path(path, &w, &d) == GELOS_ERR_NOT_FOUND);
}

static const char golden_lab[] = "0 3500000 A\n3500000 12000000 B\n12000000 15000000 A\n";

static void test_htk_golden(void)
{
    gelos_htk_lab lab, back;
    gelos_diag d;
    char path[512];
    size_t n;
    char *bytes;
    const char *names[2] = {"s1_u001", "s1_u002"};
    gelos_htk_lab labs[2];

    gelos_diag_init(&d);
    gelos_htk_lab_init(&lab);
    CHECK(gelos_htk_lab_add(&lab, 0, 3500000, "A") == GELOS_OK);
    CHECK(gelos_htk_lab_add(&lab, 3500000, 12000000, "B") == GELOS_OK);
    CHECK(gelos_htk_lab_add(&lab, 12000000, 15000000, "A") == GELOS_OK);
    CHECK(gelos_htk_lab_add(&lab, 0, 1, "two words") == GELOS_ERR_INVALID);
    CHECK(gelos_htk_lab_add(&lab, 5, 1, "X") == GELOS_ERR_INVALID);
    CHECK(gelos_htk_lab_add(&lab, 0, 1, "") == GELOS_ERR_INVALID);
    snprintf(path, sizeof path, "%s/golden.lab", GELOS_TEST_TMP);
    CHECK_OK(gelos_htk_lab_write_path(path, &lab, &d), &d);
    bytes = tu_slurp(path, &n);
    CHECK(bytes && n == strlen(golden_lab) && memcmp(bytes, golden_lab, n) == 0);
    free(bytes);
    CHECK_OK(gelos_htk_lab_read_path(path, &back, &d), &d);
    CHECK(back.n == 3 && back.segs[1].start == 3500000 && back.segs[1].end == 12000000 &&
          strcmp(back.segs[1].label, "B") == 0);
    gelos_htk_lab_free(&back);

    labs[0] = lab;
    gelos_htk_lab_init(&labs[1]);
    CHECK(gelos_htk_lab_add(&labs[1], 0, 100000, "x^A-B+C=osc@1_2") == GELOS_OK);
    snprintf(path, sizeof path, "%s/golden.mlf", GELOS_TEST_TMP);
    CHECK_OK(gelos_htk_mlf_write_path(path, names, labs, 2, &d), &d);
    bytes = tu_slurp(path, &n);
    CHECK(bytes && strcmp(bytes, "#!MLF!#\n\"*/s1_u001.lab\"\n0 3500000 A\n3500000 12000000 B\n"
                                 "12000000 15000000 A\n.\n\"*/s1_u002.lab\"\n0 100000 "
                                 "x^A-B+C=osc@1_2\n.\n") == 0);
    free(bytes);
    gelos_htk_lab_free(&labs[1]);
    gelos_htk_lab_free(&lab);
    gelos_htk_lab_free(NULL);
}

static void test_htk_read_forms(void)
{
    static const char text[] = "\xEF\xBB\xBF"
                               "0 100000 sil\r\n"
                               "\n"
                               "100000 250000 a -12.5\r\n"
                               "  250000\t300000  b  -1 aux 2\n"
                               "c\n";
    gelos_htk_lab lab;
    gelos_diag d;
    FILE *f;
    gelos_diag_init(&d);
    CHECK_OK(gelos_htk_lab_read_mem(text, sizeof text - 1, "forms.lab", &lab, &d), &d);
    CHECK(lab.n == 4);
    if (lab.n == 4) {
        CHECK(strcmp(lab.segs[0].label, "sil") == 0 && lab.segs[0].end == 100000);
        CHECK(lab.segs[1].has_score && lab.segs[1].score == -12.5);
        CHECK(strcmp(lab.segs[2].label, "b") == 0 && lab.segs[2].start == 250000);
        CHECK(lab.segs[3].start == -1 && lab.segs[3].end == -1 &&
              strcmp(lab.segs[3].label, "c") == 0);
    }
    CHECK(d.n_warn == 1);
    gelos_htk_lab_free(&lab);
    f = tmpfile();
    if (f) {
        fputs("0 5 x\n5 9 y\n", f);
        rewind(f);
        CHECK_OK(gelos_htk_lab_read_file(f, "tmp.lab", &lab, &d), &d);
        CHECK(lab.n == 2 && lab.segs[1].end == 9);
        gelos_htk_lab_free(&lab);
        fclose(f);
    }
}

static void expect_err(const char *text, gelos_status st, unsigned long line, unsigned long col)
{
    gelos_htk_lab lab;
    gelos_diag d;
    gelos_status got;
    gelos_diag_init(&d);
    got = gelos_htk_lab_read_mem(text, strlen(text), "bad.lab", &lab, &d);
    CHECK_MSG(got == st, "\"%s\": status %s, expected %s", text, gelos_status_str(got),
              gelos_status_str(st));
    CHECK_MSG(d.line == line && d.column == col, "\"%s\": at %lu:%lu, expected %lu:%lu (%s)", text,
              d.line, d.column, line, col, d.message);
    CHECK(lab.n == 0 && lab.segs == NULL);
    CHECK(strcmp(d.path, "bad.lab") == 0);
}

static void test_htk_corrupt(void)
{
    expect_err("0 100 A\n100 1x0 B\n", GELOS_ERR_FORMAT, 2, 5);
    expect_err("0 100 A\n100 50 B\n", GELOS_ERR_FORMAT, 2, 5);
    expect_err("-5 100 A\n", GELOS_ERR_RANGE, 1, 1);
    expect_err("0 100\n", GELOS_ERR_FORMAT, 1, 3);
    expect_err("0 x A\n", GELOS_ERR_FORMAT, 1, 3);
    expect_err("A B\n", GELOS_ERR_FORMAT, 1, 1);
    expect_err("0 1 A\n1 2 B\n2 3 C notascore\n", GELOS_ERR_FORMAT, 3, 7);
    expect_err("0 1 A\n///\n1 2 B\n", GELOS_ERR_UNSUPPORTED, 2, 1);
    {
        static const char nul[] = "0 1 A\n1 2 B\0x\n";
        gelos_htk_lab lab;
        gelos_diag d;
        gelos_diag_init(&d);
        CHECK(gelos_htk_lab_read_mem(nul, sizeof nul - 1, "nul.lab", &lab, &d) == GELOS_ERR_FORMAT);
        CHECK(d.line == 2 && d.column == 6);
    }
}

int main(void)
{
    test_wav_roundtrip();
    test_wav_tolerant();
    test_wav_corrupt();
    test_htk_golden();
    test_htk_read_forms();
    test_htk_corrupt();
    return tu_finish("test_wav_htk");
}
