/* gelos — WAV audio (RIFF/WAVE, PCM), reader and writer. Spec: io/wav.c.
 *
 * The writer writes what gelos produces: 16-bit PCM, any channel count.
 * The reader takes what recording tools produce: PCM 8/16/24/32-bit and
 * 32-bit float, WAVE_FORMAT_EXTENSIBLE, odd-sized chunks with their pad
 * byte, LIST/INFO/bext/fact/cue chunks before or after the data, and a data
 * chunk whose declared size runs past the end of the file (recorders that
 * were interrupted) — the last one with a warning. Samples are converted to
 * 16-bit on reading.
 */
#ifndef GELOS_WAV_H
#define GELOS_WAV_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Audio as a plain struct the caller owns; release with gelos_wav_free. */
typedef struct gelos_wav {
    unsigned rate;     /* samples per second per channel */
    unsigned channels; /* >= 1 */
    unsigned src_bits; /* bits per sample in the file read (16 for written files) */
    int src_float;     /* 1 when the file held IEEE float samples */
    size_t n_frames;   /* samples per channel */
    int16_t *samples;  /* [n_frames][channels] interleaved; gelos_malloc'd */
} gelos_wav;

/* The three doors. `w` is overwritten; on failure it is left empty (nothing
 * to free) and the diagnostic holds the byte offset of the offending chunk
 * or field. Errors: GELOS_ERR_FORMAT (not RIFF/WAVE, bad fmt chunk, no data
 * chunk), GELOS_ERR_TRUNCATED (file ends inside the header or fmt chunk),
 * GELOS_ERR_UNSUPPORTED (compressed formats, other sample sizes),
 * GELOS_ERR_NOMEM, GELOS_ERR_IO. */
GELOS_API gelos_status gelos_wav_read_src(gelos_src *s, gelos_wav *w, gelos_diag *d);
GELOS_API gelos_status gelos_wav_read_path(const char *path, gelos_wav *w, gelos_diag *d);
GELOS_API gelos_status gelos_wav_read_file(FILE *f, const char *name, gelos_wav *w, gelos_diag *d);
GELOS_API gelos_status gelos_wav_read_mem(const void *data, size_t n, const char *name,
                                          gelos_wav *w, gelos_diag *d);

/* Release the samples and zero the struct. NULL is accepted. */
GELOS_API void gelos_wav_free(gelos_wav *w);

/* Write n_frames * channels interleaved samples as canonical 44-byte-header
 * PCM 16-bit little-endian WAV. Fails with GELOS_ERR_RANGE when the data
 * would not fit the 32-bit RIFF size, GELOS_ERR_INVALID for rate 0 or
 * channels 0, GELOS_ERR_IO on a write error. The path variant writes
 * atomically (temporary file + rename). */
GELOS_API gelos_status gelos_wav_write_file(FILE *f, const int16_t *samples, size_t n_frames,
                                            unsigned channels, unsigned rate, gelos_diag *d);
GELOS_API gelos_status gelos_wav_write_path(const char *path, const int16_t *samples,
                                            size_t n_frames, unsigned channels, unsigned rate,
                                            gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
