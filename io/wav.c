/* WAV (RIFF/WAVE) reader and writer.
 *
 * Layout (all integers little-endian; Microsoft "Multimedia Programming
 * Interface and Data Specifications 1.0" and the WAVE_FORMAT_EXTENSIBLE
 * note):
 *
 *   offset size  field
 *   0      4     "RIFF"
 *   4      4     RIFF size = file size - 8 (often wrong in the wild: ignored)
 *   8      4     "WAVE"
 *   12     ...   chunks: id[4] size[4] payload[size] pad[size & 1]
 *
 *   "fmt " chunk (16, 18 or 40 bytes):
 *   0  2  wFormatTag      1 PCM, 3 IEEE float, 0xFFFE extensible
 *   2  2  nChannels
 *   4  4  nSamplesPerSec
 *   8  4  nAvgBytesPerSec (not trusted)
 *   12 2  nBlockAlign     channels * container bytes
 *   14 2  wBitsPerSample  container size in bits
 *   16 2  cbSize          extension size (22 for extensible)
 *   18 2  wValidBitsPerSample
 *   20 4  dwChannelMask
 *   24 16 SubFormat GUID; its first two bytes are the real format tag
 *
 *   "data" chunk: frames of nBlockAlign bytes, channels interleaved.
 *
 * Quirks handled: odd-sized chunks are followed by a pad byte that is not
 * counted in their size (LIST chunks written by some editors are odd);
 * chunks other than fmt/data (LIST, bext, fact, cue, JUNK, id3) are skipped;
 * a data size of 0xFFFFFFFF or one running past the end of the file (an
 * interrupted recorder, or a streamed file whose header was never patched)
 * is clamped to what is there, with a warning.
 */
#include <math.h>
#include <string.h>

#include "gelos_wav.h"

#define FMT_PCM 1u
#define FMT_FLOAT 3u
#define FMT_EXTENSIBLE 0xFFFEu

static uint32_t rd_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static unsigned rd_u16(const unsigned char *p)
{
    return (unsigned)p[0] | ((unsigned)p[1] << 8);
}

static void wr_u32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)(v & 0xFF);
    p[1] = (unsigned char)((v >> 8) & 0xFF);
    p[2] = (unsigned char)((v >> 16) & 0xFF);
    p[3] = (unsigned char)((v >> 24) & 0xFF);
}

static void wr_u16(unsigned char *p, unsigned v)
{
    p[0] = (unsigned char)(v & 0xFF);
    p[1] = (unsigned char)((v >> 8) & 0xFF);
}

void gelos_wav_free(gelos_wav *w)
{
    if (!w)
        return;
    gelos_free(w->samples);
    memset(w, 0, sizeof *w);
}

/* One container-sized sample at p as a 16-bit value. */
static int16_t to_s16(const unsigned char *p, unsigned bytes, int is_float)
{
    if (is_float) {
        union {
            uint32_t u;
            float f;
        } v;
        double x;
        v.u = rd_u32(p);
        x = v.f;
        if (!(x == x))
            return 0;
        x = x * 32768.0;
        if (x > 32767.0)
            x = 32767.0;
        if (x < -32768.0)
            x = -32768.0;
        return (int16_t)lrint(x);
    }
    switch (bytes) {
    case 1:
        return (int16_t)(((int)p[0] - 128) * 256);
    case 2:
        return (int16_t)(uint16_t)rd_u16(p);
    case 3:
        /* keep the top 16 bits of the 24 */
        return (int16_t)(uint16_t)rd_u16(p + 1);
    default:
        return (int16_t)(uint16_t)rd_u16(p + 2);
    }
}

typedef struct wav_fmt {
    unsigned tag, channels, block_align, bits;
    uint32_t rate;
    int seen;
} wav_fmt;

static gelos_status parse_fmt(const unsigned char *b, uint32_t size, uint64_t at, const char *name,
                              wav_fmt *f, gelos_diag *d)
{
    if (size < 16)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, (long long)at,
                              "fmt chunk of %lu bytes, expected at least 16", (unsigned long)size);
    f->tag = rd_u16(b);
    f->channels = rd_u16(b + 2);
    f->rate = rd_u32(b + 4);
    f->block_align = rd_u16(b + 12);
    f->bits = rd_u16(b + 14);
    if (f->tag == FMT_EXTENSIBLE) {
        if (size < 40)
            return gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, (long long)at,
                                  "extensible fmt chunk of %lu bytes, expected 40",
                                  (unsigned long)size);
        f->tag = rd_u16(b + 24);
    }
    if (f->tag != FMT_PCM && f->tag != FMT_FLOAT)
        return gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, name, 0, 0, (long long)at + 8,
                              "audio format 0x%04x: only PCM and IEEE float are read", f->tag);
    if (f->channels == 0)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, (long long)at + 10, "0 channels");
    if (f->rate == 0)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, (long long)at + 12, "sample rate 0");
    if (f->tag == FMT_FLOAT ? f->bits != 32
                            : (f->bits != 8 && f->bits != 16 && f->bits != 24 && f->bits != 32))
        return gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, name, 0, 0, (long long)at + 22,
                              "%u bits per sample%s", f->bits,
                              f->tag == FMT_FLOAT ? " float: only 32-bit float is read" : "");
    if (f->block_align != f->channels * (f->bits / 8))
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, (long long)at + 20,
                              "block align %u, expected %u channels x %u bytes", f->block_align,
                              f->channels, f->bits / 8);
    f->seen = 1;
    return GELOS_OK;
}

/* The 12-byte RIFF header: "RIFF", a size, "WAVE". */
static gelos_status read_riff(gelos_src *s, const char *name, uint64_t size, gelos_diag *d)
{
    unsigned char hdr[12];
    if (gelos_src_seek(s, 0) != GELOS_OK || gelos_src_read(s, hdr, 12) != 12) {
        if (gelos_src_error(s))
            return gelos_diag_set(d, GELOS_ERR_IO, name, 0, 0, 0, "read error");
        return gelos_diag_set(d, GELOS_ERR_TRUNCATED, name, 0, 0, (long long)size,
                              "file of %llu bytes ends inside the 12-byte RIFF header",
                              (unsigned long long)size);
    }
    if (memcmp(hdr, "RIFF", 4) != 0)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, 0,
                              "expected \"RIFF\" at the start of a WAV file");
    if (memcmp(hdr + 8, "WAVE", 4) != 0)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, 8,
                              "expected \"WAVE\" after the RIFF size");
    return GELOS_OK;
}

/* The fmt chunk whose 8-byte header is at byte pos (csize its declared
 * size): its first 40 bytes at most, parsed into *fmt; a second one is an
 * error. */
static gelos_status read_fmt_chunk(gelos_src *s, const char *name, uint64_t size, uint64_t pos,
                                   uint32_t csize, wav_fmt *fmt, gelos_diag *d)
{
    unsigned char fmtbuf[40];
    size_t want = csize < sizeof fmtbuf ? csize : sizeof fmtbuf;
    if (fmt->seen)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, (long long)pos, "second fmt chunk");
    if (pos + 8 + want > size)
        return gelos_diag_set(d, GELOS_ERR_TRUNCATED, name, 0, 0, (long long)size,
                              "file ends inside the fmt chunk at byte %llu",
                              (unsigned long long)pos);
    if (gelos_src_read(s, fmtbuf, want) != want)
        return gelos_diag_set(d, GELOS_ERR_IO, name, 0, 0, (long long)pos + 8, "read error");
    return parse_fmt(fmtbuf, (uint32_t)want, pos, name, fmt, d);
}

/* The chunks after the RIFF header, in order: the fmt chunk into *fmt and
 * the first data chunk's extent into *data_at, *data_len (cut, with a
 * warning, to what the file holds); other chunks are skipped. Both must be
 * there. */
static gelos_status scan_chunks(gelos_src *s, const char *name, uint64_t size, wav_fmt *fmt,
                                uint64_t *data_at, uint64_t *data_len, gelos_diag *d)
{
    uint64_t pos = 12;
    int have_data = 0;
    gelos_status st;
    while (pos + 8 <= size) {
        unsigned char ch[8];
        uint32_t csize;
        if (gelos_src_seek(s, pos) != GELOS_OK || gelos_src_read(s, ch, 8) != 8)
            return gelos_diag_set(d, GELOS_ERR_IO, name, 0, 0, (long long)pos, "read error");
        csize = rd_u32(ch + 4);
        if (memcmp(ch, "fmt ", 4) == 0) {
            if ((st = read_fmt_chunk(s, name, size, pos, csize, fmt, d)) != GELOS_OK)
                return st;
        } else if (memcmp(ch, "data", 4) == 0 && !have_data) {
            have_data = 1;
            *data_at = pos + 8;
            *data_len = csize;
            if (csize == 0xFFFFFFFFu || *data_at + *data_len > size) {
                gelos_diag_warn(d, "%s: data chunk at byte %llu declares %lu bytes, %llu present",
                                name, (unsigned long long)pos, (unsigned long)csize,
                                (unsigned long long)(size - *data_at));
                *data_len = size - *data_at;
            }
        }
        pos += 8 + (uint64_t)csize + (csize & 1u);
    }
    if (!fmt->seen)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, 12, "no fmt chunk");
    if (!have_data)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, 12, "no data chunk");
    return GELOS_OK;
}

/* The whole frames of the data chunk (data_len bytes at data_at) as 16-bit
 * samples into w->samples (fresh) and w->n_frames. On failure w->samples
 * may be set; the caller frees it. */
static gelos_status read_samples(gelos_src *s, const char *name, const wav_fmt *fmt,
                                 uint64_t data_at, uint64_t data_len, gelos_wav *w, gelos_diag *d)
{
    size_t n_frames = (size_t)(data_len / fmt->block_align);
    size_t n_samp, nbytes, i;
    unsigned bytes = fmt->bits / 8;
    unsigned char *raw;
    if ((uint64_t)n_frames != data_len / fmt->block_align ||
        gelos_mul_overflow(n_frames, fmt->channels, &n_samp) ||
        gelos_mul_overflow(n_frames, fmt->block_align, &nbytes))
        return gelos_diag_set(d, GELOS_ERR_OVERFLOW, name, 0, 0, (long long)data_at,
                              "data chunk too large for this machine");
    if (data_len % fmt->block_align)
        gelos_diag_warn(d, "%s: data chunk ends inside a frame", name);
    w->samples = gelos_mallocarray(n_samp ? n_samp : 1, sizeof *w->samples);
    raw = gelos_malloc(nbytes ? nbytes : 1);
    if (!w->samples || !raw) {
        gelos_free(raw);
        return gelos_diag_set(d, GELOS_ERR_NOMEM, name, 0, 0, -1, "out of memory for %zu samples",
                              n_samp);
    }
    if (gelos_src_seek(s, data_at) != GELOS_OK || gelos_src_read(s, raw, nbytes) != nbytes) {
        gelos_free(raw);
        return gelos_diag_set(d, GELOS_ERR_IO, name, 0, 0, (long long)data_at, "read error");
    }
    for (i = 0; i < n_samp; i++)
        w->samples[i] = to_s16(raw + i * bytes, bytes, fmt->tag == FMT_FLOAT);
    w->n_frames = n_frames;
    gelos_free(raw);
    return GELOS_OK;
}

gelos_status gelos_wav_read_src(gelos_src *s, gelos_wav *w, gelos_diag *d)
{
    const char *name = gelos_src_name(s);
    uint64_t size = gelos_src_size(s);
    wav_fmt fmt;
    gelos_status st;
    uint64_t data_at = 0, data_len = 0;

    memset(w, 0, sizeof *w);
    memset(&fmt, 0, sizeof fmt);
    if ((st = read_riff(s, name, size, d)) != GELOS_OK ||
        (st = scan_chunks(s, name, size, &fmt, &data_at, &data_len, d)) != GELOS_OK)
        return st;
    if ((st = read_samples(s, name, &fmt, data_at, data_len, w, d)) != GELOS_OK) {
        gelos_wav_free(w);
        return st;
    }
    w->rate = fmt.rate;
    w->channels = fmt.channels;
    w->src_bits = fmt.bits;
    w->src_float = fmt.tag == FMT_FLOAT;
    return GELOS_OK;
}

static gelos_status wav_read(gelos_src *s, void *out, gelos_diag *d)
{
    return gelos_wav_read_src(s, out, d);
}

GELOS_READER_DOORS(gelos_wav, gelos_wav, wav_read)

gelos_status gelos_wav_write_file(FILE *f, const int16_t *samples, size_t n_frames,
                                  unsigned channels, unsigned rate, gelos_diag *d)
{
    unsigned char hdr[44];
    unsigned char buf[4096];
    size_t n_samp, nbytes, i, k = 0;

    if (channels == 0 || channels > 65535u || rate == 0)
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1, "WAV with %u channels at %u Hz",
                              channels, rate);
    if (gelos_mul_overflow(n_frames, channels, &n_samp) || gelos_mul_overflow(n_samp, 2, &nbytes) ||
        nbytes > 0xFFFFFFFFu - 36u)
        return gelos_diag_set(d, GELOS_ERR_RANGE, NULL, 0, 0, -1,
                              "%zu frames do not fit a 4 GiB RIFF file", n_frames);
    memcpy(hdr, "RIFF", 4);
    wr_u32(hdr + 4, (uint32_t)(36 + nbytes));
    memcpy(hdr + 8, "WAVEfmt ", 8);
    wr_u32(hdr + 16, 16);
    wr_u16(hdr + 20, FMT_PCM);
    wr_u16(hdr + 22, channels);
    wr_u32(hdr + 24, rate);
    wr_u32(hdr + 28, (uint32_t)rate * channels * 2u);
    wr_u16(hdr + 32, channels * 2u);
    wr_u16(hdr + 34, 16);
    memcpy(hdr + 36, "data", 4);
    wr_u32(hdr + 40, (uint32_t)nbytes);
    if (fwrite(hdr, 1, sizeof hdr, f) != sizeof hdr)
        return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, 0, "write error");
    for (i = 0; i < n_samp; i++) {
        wr_u16(buf + k, (unsigned)(uint16_t)samples[i]);
        k += 2;
        if (k == sizeof buf || i + 1 == n_samp) {
            if (fwrite(buf, 1, k, f) != k)
                return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, (long long)(44 + 2 * i),
                                      "write error");
            k = 0;
        }
    }
    return GELOS_OK;
}

typedef struct wav_args {
    const int16_t *samples;
    size_t n_frames;
    unsigned channels, rate;
} wav_args;

static gelos_status wav_write_cb(FILE *f, const void *ctx, gelos_diag *d)
{
    const wav_args *a = ctx;
    return gelos_wav_write_file(f, a->samples, a->n_frames, a->channels, a->rate, d);
}

gelos_status gelos_wav_write_path(const char *path, const int16_t *samples, size_t n_frames,
                                  unsigned channels, unsigned rate, gelos_diag *d)
{
    wav_args a = {samples, n_frames, channels, rate};
    return gelos_write_atomic(path, wav_write_cb, &a, d);
}
