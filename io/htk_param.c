/* HTK parameter files.
 *
 * Format (HTK Book 3.4, section 5.10.1 "HTK Format Parameter Files"):
 *
 *   byte 0   nSamples    int32   number of frames
 *   byte 4   sampPeriod  int32   frame period in 100 ns units
 *   byte 8   sampSize    int16   bytes per frame
 *   byte 10  parmKind    int16   basic kind (low 6 bits) | qualifiers
 *   byte 12  nSamples frames of sampSize bytes
 *
 * All big-endian ("HTK format files are always big-endian", whatever the
 * machine; HTK only swaps on input when NATURALREADORDER is set, which HTS
 * does not do). Float kinds store sampSize / 4 IEEE-754 float32 values per
 * frame. Compressed files (_C) store int16 values with a scale/offset
 * table instead and are not read here; a CRC (_K) is two bytes after the
 * last frame.
 *
 * HTS .cmp files: parmKind USER (9), one stream of static + delta +
 * delta-delta per frame, written by the HTS demo with sampPeriod in 100 ns
 * units. */
#include <math.h>
#include <string.h>

#include "gelos_htkparam.h"

void gelos_htkparam_free(gelos_htkparam *p)
{
    if (!p)
        return;
    gelos_free(p->data);
    memset(p, 0, sizeof *p);
}

gelos_status gelos_htkparam_alloc(gelos_htkparam *p, size_t n_frames, size_t dim,
                                  int32_t samp_period, uint16_t parm_kind)
{
    size_t n;
    memset(p, 0, sizeof *p);
    if (gelos_mul_overflow(n_frames, dim, &n))
        return GELOS_ERR_OVERFLOW;
    p->data = gelos_calloc(n ? n : 1, sizeof *p->data);
    if (!p->data)
        return GELOS_ERR_NOMEM;
    p->n_frames = n_frames;
    p->dim = dim;
    p->samp_period = samp_period;
    p->parm_kind = parm_kind;
    return GELOS_OK;
}

static uint32_t be32(const unsigned char *b)
{
    return ((uint32_t)b[0] << 24) | ((uint32_t)b[1] << 16) | ((uint32_t)b[2] << 8) | b[3];
}

static uint32_t le32(const unsigned char *b)
{
    return ((uint32_t)b[3] << 24) | ((uint32_t)b[2] << 16) | ((uint32_t)b[1] << 8) | b[0];
}

static void put32(unsigned char *b, uint32_t v)
{
    b[0] = (unsigned char)(v >> 24);
    b[1] = (unsigned char)(v >> 16);
    b[2] = (unsigned char)(v >> 8);
    b[3] = (unsigned char)v;
}

typedef struct hdr {
    int32_t n, period;
    int16_t size;
    uint16_t kind;
} hdr;

static void decode(const unsigned char *b, int swapped, hdr *h)
{
    if (!swapped) {
        h->n = (int32_t)be32(b);
        h->period = (int32_t)be32(b + 4);
        h->size = (int16_t)(uint16_t)((b[8] << 8) | b[9]);
        h->kind = (uint16_t)((b[10] << 8) | b[11]);
    } else {
        h->n = (int32_t)le32(b);
        h->period = (int32_t)le32(b + 4);
        h->size = (int16_t)(uint16_t)((b[9] << 8) | b[8]);
        h->kind = (uint16_t)((b[11] << 8) | b[10]);
    }
}

/* Bytes of frame data and checksum the header implies, or 0 if the
 * header is not plausible for `total` bytes of file. */
static int plausible(const hdr *h, uint64_t total)
{
    uint64_t need;
    if (h->n < 0 || h->period <= 0 || h->size <= 0)
        return 0;
    need = 12 + (uint64_t)h->n * (uint64_t)(uint16_t)h->size;
    if (h->kind & GELOS_HTK_QUAL_K)
        need += 2;
    return need == total;
}

gelos_status gelos_htkparam_read_src(gelos_src *s, gelos_htkparam *p, gelos_diag *d)
{
    unsigned char b[12];
    unsigned char *raw = NULL;
    const char *name = gelos_src_name(s);
    uint64_t total = gelos_src_size(s);
    int swapped = 0;
    size_t dim, n, nbytes, i;
    unsigned basic;
    hdr h;
    gelos_status st;

    memset(p, 0, sizeof *p);
    if (gelos_src_read(s, b, 12) != 12)
        return gelos_diag_set(d, gelos_src_error(s) ? GELOS_ERR_IO : GELOS_ERR_TRUNCATED, name, 0,
                              0, (long long)gelos_src_tell(s),
                              "expected a 12-byte HTK header, the file has %llu bytes",
                              (unsigned long long)total);
    decode(b, 0, &h);
    if (!plausible(&h, total)) {
        hdr hs;
        decode(b, 1, &hs);
        if (plausible(&hs, total)) {
            h = hs;
            swapped = 1;
            gelos_diag_warn(d,
                            "%s: little-endian HTK header (not HTK's byte order); read "
                            "byte-swapped",
                            name);
        }
    }
    basic = h.kind & 077u;
    if (h.kind & (GELOS_HTK_QUAL_C | GELOS_HTK_QUAL_V) || basic == GELOS_HTK_DISCRETE ||
        basic == GELOS_HTK_WAVEFORM)
        return gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, name, 0, 0, 10,
                              "parmKind 0%o (compressed, VQ, discrete or waveform) is not "
                              "supported; only float frames are",
                              (unsigned)h.kind);
    if (h.n < 0)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, 0, "negative nSamples %ld",
                              (long)h.n);
    if (h.period <= 0)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, 4, "sampPeriod %ld is not positive",
                              (long)h.period);
    if (h.size <= 0 || h.size % 4)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, 8,
                              "sampSize %d is not a positive multiple of 4 (float32 values)",
                              (int)h.size);
    dim = (size_t)h.size / 4;
    n = (size_t)h.n;
    if (gelos_mul_overflow(n, (size_t)h.size, &nbytes))
        return gelos_diag_set(d, GELOS_ERR_OVERFLOW, name, 0, 0, 0, "file too large");
    if (total < 12 + (uint64_t)nbytes)
        return gelos_diag_set(d, GELOS_ERR_TRUNCATED, name, 0, 0, (long long)total,
                              "header promises %zu frames of %d bytes (%llu bytes in all), "
                              "the file has %llu",
                              n, (int)h.size, (unsigned long long)(12 + (uint64_t)nbytes),
                              (unsigned long long)total);
    if (total != 12 + (uint64_t)nbytes + ((h.kind & GELOS_HTK_QUAL_K) ? 2u : 0u))
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, (long long)(12 + nbytes),
                              "%llu bytes after the last frame the header announces",
                              (unsigned long long)(total - 12 - nbytes));
    st = gelos_htkparam_alloc(p, n, dim, h.period, h.kind);
    if (st != GELOS_OK)
        return gelos_diag_set(d, st, name, 0, 0, -1, "out of memory for %zu x %zu floats", n, dim);
    p->swapped = swapped;
    raw = gelos_malloc(nbytes ? nbytes : 1);
    if (!raw) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, name, 0, 0, -1, "out of memory");
        goto fail;
    }
    if (gelos_src_read(s, raw, nbytes) != nbytes) {
        st = gelos_diag_set(d, gelos_src_error(s) ? GELOS_ERR_IO : GELOS_ERR_TRUNCATED, name, 0, 0,
                            (long long)gelos_src_tell(s), "short read of the frames");
        goto fail;
    }
    for (i = 0; i < n * dim; i++) {
        uint32_t u = swapped ? le32(raw + 4 * i) : be32(raw + 4 * i);
        float f;
        memcpy(&f, &u, sizeof f);
        p->data[i] = f;
    }
    gelos_free(raw);
    return GELOS_OK;
fail:
    gelos_free(raw);
    gelos_htkparam_free(p);
    return st;
}

gelos_status gelos_htkparam_read_path(const char *path, gelos_htkparam *p, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    memset(p, 0, sizeof *p);
    if ((st = gelos_src_open_path(&s, path, d)) != GELOS_OK)
        return st;
    st = gelos_htkparam_read_src(s, p, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_htkparam_read_file(FILE *f, const char *name, gelos_htkparam *p, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    memset(p, 0, sizeof *p);
    if ((st = gelos_src_open_file(&s, f, name, d)) != GELOS_OK)
        return st;
    st = gelos_htkparam_read_src(s, p, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_htkparam_read_mem(const void *data, size_t n, const char *name,
                                     gelos_htkparam *p, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    memset(p, 0, sizeof *p);
    if ((st = gelos_src_open_mem(&s, data, n, name, d)) != GELOS_OK)
        return st;
    st = gelos_htkparam_read_src(s, p, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_htkparam_write_file(FILE *f, const gelos_htkparam *p, gelos_diag *d)
{
    unsigned char b[4096];
    size_t i, k = 12, total;

    if (p->n_frames > 0x7FFFFFFF || p->dim == 0 || p->dim > 0x7FFF / 4)
        return gelos_diag_set(d, GELOS_ERR_RANGE, NULL, 0, 0, -1,
                              "%zu frames of %zu values do not fit an HTK header", p->n_frames,
                              p->dim);
    if (p->samp_period <= 0)
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                              "sampPeriod %ld is not positive", (long)p->samp_period);
    if (p->parm_kind & (GELOS_HTK_QUAL_C | GELOS_HTK_QUAL_K | GELOS_HTK_QUAL_V))
        return gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, NULL, 0, 0, -1,
                              "writing parmKind 0%o (compressed, checksum or VQ) is not supported",
                              (unsigned)p->parm_kind);
    total = p->n_frames * p->dim;
    for (i = 0; i < total; i++)
        if (!isfinite(p->data[i]))
            return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                  "frame %zu, value %zu is not finite", i / p->dim, i % p->dim);
    put32(b, (uint32_t)p->n_frames);
    put32(b + 4, (uint32_t)p->samp_period);
    b[8] = (unsigned char)((p->dim * 4) >> 8);
    b[9] = (unsigned char)(p->dim * 4);
    b[10] = (unsigned char)(p->parm_kind >> 8);
    b[11] = (unsigned char)p->parm_kind;
    for (i = 0; i < total; i++) {
        uint32_t u;
        memcpy(&u, &p->data[i], sizeof u);
        put32(b + k, u);
        k += 4;
        if (k == sizeof b) {
            if (fwrite(b, 1, k, f) != k)
                return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "write error");
            k = 0;
        }
    }
    if (k && fwrite(b, 1, k, f) != k)
        return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "write error");
    return GELOS_OK;
}

static gelos_status write_cb(FILE *f, const void *ctx, gelos_diag *d)
{
    return gelos_htkparam_write_file(f, ctx, d);
}

gelos_status gelos_htkparam_write_path(const char *path, const gelos_htkparam *p, gelos_diag *d)
{
    return gelos_write_atomic(path, write_cb, p, d);
}
