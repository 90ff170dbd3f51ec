/* gelos — HTK parameter files (.cmp, .mfc, ...). Spec: io/htk_param.c.
 *
 * A parameter file is a 12-byte header and n_frames vectors of `dim`
 * 32-bit IEEE floats, everything big-endian (HTK's and HTS's byte order on
 * every platform; HTS's training tools read .cmp files big-endian). gelos
 * writes parmKind USER (9) without qualifiers, as the HTS demo does for its
 * .cmp files, and sampPeriod in 100 ns units (100 fps = 100000).
 *
 * A gelos_htkparam is a plain struct the caller owns; release it with
 * gelos_htkparam_free.
 */
#ifndef GELOS_HTKPARAM_H
#define GELOS_HTKPARAM_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Basic parameter kinds (low 6 bits of parmKind), HTK Book 5.10. */
enum {
    GELOS_HTK_WAVEFORM = 0,
    GELOS_HTK_LPC = 1,
    GELOS_HTK_MFCC = 6,
    GELOS_HTK_FBANK = 7,
    GELOS_HTK_USER = 9,
    GELOS_HTK_DISCRETE = 10,
    GELOS_HTK_PLP = 11
};
/* Qualifier bits (octal in the HTK Book). */
enum {
    GELOS_HTK_QUAL_E = 0000100, /* energy */
    GELOS_HTK_QUAL_N = 0000200, /* absolute energy suppressed */
    GELOS_HTK_QUAL_D = 0000400, /* delta coefficients */
    GELOS_HTK_QUAL_A = 0001000, /* acceleration coefficients */
    GELOS_HTK_QUAL_C = 0002000, /* compressed */
    GELOS_HTK_QUAL_Z = 0004000, /* zero mean */
    GELOS_HTK_QUAL_K = 0010000, /* CRC checksum */
    GELOS_HTK_QUAL_0 = 0020000, /* 0th cepstral coefficient */
    GELOS_HTK_QUAL_V = 0040000, /* VQ data */
    GELOS_HTK_QUAL_T = 0100000  /* third differential */
};

typedef struct gelos_htkparam {
    size_t n_frames;
    size_t dim;          /* floats per frame (sampSize / 4) */
    int32_t samp_period; /* 100 ns units */
    uint16_t parm_kind;  /* basic kind | qualifiers */
    int swapped;         /* read: the file was little-endian (a non-HTK writer) */
    float *data;         /* [n_frames][dim], owned */
} gelos_htkparam;

GELOS_API void gelos_htkparam_free(gelos_htkparam *p);

/* Allocate n_frames x dim zeros with the given period and kind. `p` is
 * overwritten. */
GELOS_API gelos_status gelos_htkparam_alloc(gelos_htkparam *p, size_t n_frames, size_t dim,
                                            int32_t samp_period, uint16_t parm_kind);

/* The three doors. Float frames only: compressed (_C), VQ (_V), DISCRETE
 * and WAVEFORM files are GELOS_ERR_UNSUPPORTED; a _K checksum is skipped.
 * A header that only makes sense byte-swapped is accepted as little-endian
 * (swapped = 1, with a warning). Errors give the byte offset:
 * GELOS_ERR_FORMAT for an inconsistent header (sampSize not a multiple of
 * 4, non-positive period, size disagreeing with the file length beyond a
 * checksum), GELOS_ERR_TRUNCATED for a short file. `p` is overwritten;
 * on failure it is left empty. */
GELOS_API gelos_status gelos_htkparam_read_src(gelos_src *s, gelos_htkparam *p, gelos_diag *d);
GELOS_API gelos_status gelos_htkparam_read_path(const char *path, gelos_htkparam *p, gelos_diag *d);
GELOS_API gelos_status gelos_htkparam_read_file(FILE *f, const char *name, gelos_htkparam *p,
                                                gelos_diag *d);
GELOS_API gelos_status gelos_htkparam_read_mem(const void *data, size_t n, const char *name,
                                               gelos_htkparam *p, gelos_diag *d);

/* Write header and frames big-endian. GELOS_ERR_RANGE when n_frames or
 * 4 * dim do not fit the header's int32 / int16 fields, GELOS_ERR_INVALID
 * for a non-positive period or a non-finite value. The path variant writes
 * atomically. */
GELOS_API gelos_status gelos_htkparam_write_file(FILE *f, const gelos_htkparam *p, gelos_diag *d);
GELOS_API gelos_status gelos_htkparam_write_path(const char *path, const gelos_htkparam *p,
                                                 gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
