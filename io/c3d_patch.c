/* gelos — C3D: the original bytes with only the missing point samples
 * filled (gelos fill).
 *
 * The file is read with the C3D reader (c3d.c) for its layout (processor
 * type, word size and POINT:SCALE as the reader settled them, points per
 * frame, analog words per frame, first data block) and for which samples
 * are missing (a negative residual word, or coordinates that are not
 * finite). The output is a copy of the input in which only the point
 * records of the samples filled are overwritten, in the file's own
 * encoding:
 *
 *   record of point i in frame f, at
 *     (DATA_START - 1) * 512 + f * frame_bytes + i * 4 * word
 *   frame_bytes = (points * 4 + analog words per frame) * word
 *   word = 4 (float, POINT:SCALE < 0) or 2 (int16, coordinates / SCALE)
 *   x, y, z in POINT:UNITS, then the residual/camera word, written 0: no
 *   camera, residual 0, which C3D readers take as an interpolated
 *   (calculated) point rather than a measured one.
 *   Intel: little-endian, IEEE floats; MIPS: big-endian, IEEE; DEC:
 *   little-endian integers and VAX F floats (exponent bias 2 above IEEE's,
 *   the two 16-bit halves in the order sign/exponent first).
 *
 * Header, parameter blocks (every group, events, extra vendor groups),
 * analog samples, and frames the reader did not load (a short data
 * section) are copied byte for byte. One exception, gelos's own files: when
 * the GELOS group keeps per-sample flags in GELOS_FLAGS_k analog channels
 * (c3d.c), the flag byte of each sample filled is set to the take's (FILLED)
 * in its channel, so gelos still tells filled from measured.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "gelos_c3d.h"
#include "patch_internal.h"

#define C3D_BLOCK 512u

/* Millimetres per unit of POINT:UNITS, as the reader converts them; 1 for
 * an absent or unknown unit (the reader keeps those as stored). */
static double unit_mm(const char *u)
{
    static const struct {
        const char *name;
        double mm;
    } units[] = {{"mm", 1.0},  {"m", 1000.0},  {"cm", 10.0},    {"dm", 100.0},
                 {"in", 25.4}, {"inch", 25.4}, {"inches", 25.4}};
    size_t i, k;
    if (!u)
        return 1.0;
    for (i = 0; i < sizeof units / sizeof units[0]; i++) {
        const char *a = u, *b = units[i].name;
        for (k = 0; a[k] && b[k]; k++) {
            char x = a[k] >= 'A' && a[k] <= 'Z' ? (char)(a[k] - 'A' + 'a') : a[k];
            if (x != b[k])
                break;
        }
        if (!a[k] && !b[k])
            return units[i].mm;
    }
    return 1.0;
}

/* Channel index of each GELOS_FLAGS_k (k < (points + 2) / 3) when the file
 * keeps gelos's flags as it writes them (Intel floats, one sample per frame,
 * SCALE 1, OFFSET 0), else 0 with ch untouched. ch: [(points + 2) / 3]. */
static int gelos_flag_channels(const gelos_c3d *c, size_t *ch)
{
    size_t k, j, n = (c->n_points + 2) / 3;
    if (!gelos_c3d_find_param(c, "GELOS", "VERSION") || !c->float_data ||
        c->processor != GELOS_C3D_INTEL || c->analog_per_frame != 1 || !c->analog_labels ||
        c->analog_gen_scale != 1.0)
        return 0;
    for (k = 0; k < n; k++) {
        char lab[48];
        snprintf(lab, sizeof lab, "GELOS_FLAGS_%zu", k);
        for (j = 0; j < c->n_analog; j++)
            if (strcmp(c->analog_labels[j], lab) == 0)
                break;
        if (j == c->n_analog || c->analog_scale[j] != 1.0 || c->analog_offset[j] != 0.0)
            return 0;
        ch[k] = j;
    }
    return n > 0;
}

/* A data-section write of len bytes at byte off that would land in the
 * header or the parameter section: the reader takes a DATA_START that
 * points there as it comes (with a warning), but a sample written there
 * would change them. Fills d and returns GELOS_ERR_FORMAT, else GELOS_OK. */
static gelos_status check_overlap(const gelos_c3d *c, const char *name, uint64_t off, uint64_t len,
                                  size_t point, size_t frame, gelos_diag *d)
{
    int in_header = off < C3D_BLOCK;
    if (!in_header && !(off < c->param_end && off + len > c->param_offset))
        return GELOS_OK;
    return gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, (long long)off,
                          "point %zu of frame %zu would be filled inside the %s (bytes "
                          "%llu-%llu): the data section (block %u) overlaps it",
                          point, frame, in_header ? "header" : "parameter section",
                          in_header ? 0ull : (unsigned long long)c->param_offset,
                          in_header ? (unsigned long long)C3D_BLOCK - 1
                                    : (unsigned long long)c->param_end - 1,
                          (unsigned)(off / C3D_BLOCK + 1));
}

static void put16(unsigned char *p, uint16_t v, int proc)
{
    if (proc == GELOS_C3D_MIPS) {
        p[0] = (unsigned char)(v >> 8);
        p[1] = (unsigned char)(v & 0xffu);
    } else {
        p[0] = (unsigned char)(v & 0xffu);
        p[1] = (unsigned char)(v >> 8);
    }
}

static void put_float(unsigned char *p, float f, int proc)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    if (proc == GELOS_C3D_DEC) {
        /* VAX F: value = (1 + f/2^23) 2^(e - 129), IEEE's (1 + f/2^23)
         * 2^(E - 127): e = E + 2 (E = 0, a zero or a denormal, is a zero) */
        uint32_t e = (u >> 23) & 0xffu;
        if (e == 0)
            u = 0;
        else
            u = (u & 0x807fffffu) | ((e + 2u) << 23);
        put16(p, (uint16_t)(u >> 16), GELOS_C3D_INTEL);
        put16(p + 2, (uint16_t)(u & 0xffffu), GELOS_C3D_INTEL);
    } else if (proc == GELOS_C3D_MIPS) {
        put16(p, (uint16_t)(u >> 16), proc);
        put16(p + 2, (uint16_t)(u & 0xffffu), proc);
    } else {
        put16(p, (uint16_t)(u & 0xffffu), proc);
        put16(p + 2, (uint16_t)(u >> 16), proc);
    }
}

/* What filling one sample needs of the file and the take. */
typedef struct patch_ctx {
    const gelos_c3d *c;
    const gelos_take *t;
    const char *name;
    unsigned char *buf; /* the copy being filled */
    uint64_t data_off, frame_bytes, word;
    const size_t *flag_ch;
    int with_flags;
    double unit;
    gelos_diag *d;
} patch_ctx;

/* The reader's DATA_START: header word 9, else POINT:DATA_START. */
static uint64_t patch_data_off(const gelos_c3d *c)
{
    uint32_t v = c->header.data_start;
    if (v == 0) {
        const gelos_c3d_param *p = gelos_c3d_find_param(c, "POINT", "DATA_START");
        double x = gelos_c3d_param_num(p, 0);
        if (p && x == x)
            v = (uint16_t)(int16_t)x;
    }
    return ((uint64_t)v - 1u) * C3D_BLOCK;
}

/* The take's coordinates as the file's scaled 16-bit words into rec. */
static gelos_status put_int_coords(const patch_ctx *px, unsigned char *rec, const double *v,
                                   size_t i, size_t f)
{
    const gelos_c3d *c = px->c;
    for (size_t j = 0; j < 3; j++) {
        double raw = floor(v[j] / px->unit / c->point_scale + 0.5);
        if (!(raw >= -32768.0 && raw <= 32767.0))
            return gelos_diag_set(
                px->d, GELOS_ERR_RANGE, px->name, 0, 0, (long long)(rec - px->buf),
                "the value filled for point %zu at frame %zu "
                "(%g %s) does not fit the file's 16-bit words "
                "with scale %g",
                i, f, v[j] / px->unit, c->point_units ? c->point_units : "", c->point_scale);
        put16(rec + 2 * j, (uint16_t)(int16_t)raw, c->processor);
    }
    put16(rec + 6, 0, c->processor);
    return GELOS_OK;
}

/* The take's flags of point i at frame f into the packed flags of points
 * 3k..3k+2, an Intel float. */
static gelos_status patch_flag(const patch_ctx *px, size_t f, size_t i)
{
    const gelos_c3d *c = px->c;
    unsigned char *q = px->buf + px->data_off + f * px->frame_bytes +
                       ((uint64_t)c->n_points * 4u + px->flag_ch[i / 3]) * px->word;
    uint32_t u = (uint32_t)q[0] | (uint32_t)q[1] << 8 | (uint32_t)q[2] << 16 | (uint32_t)q[3] << 24,
             bits;
    float fv;
    unsigned sh = 8u * (unsigned)(i % 3);
    gelos_status st;
    if ((st = check_overlap(c, px->name, (uint64_t)(q - px->buf), 4u, i, f, px->d)) != GELOS_OK)
        return st;
    memcpy(&fv, &u, sizeof fv);
    bits = fv >= 0 && fv < 16777216.0f ? (uint32_t)fv : 0;
    bits = (bits & ~(0xffu << sh)) | ((uint32_t)px->t->flags[f * px->t->n_markers + i] << sh);
    put_float(q, (float)bits, GELOS_C3D_INTEL);
    return GELOS_OK;
}

/* Point i at frame f: a sample the file has must be the take's; a missing
 * one the take has is written (with its flags). */
static gelos_status patch_sample(const patch_ctx *px, size_t f, size_t i,
                                 gelos_c3d_patch_stats *stats)
{
    const gelos_c3d *c = px->c;
    const gelos_take *t = px->t;
    const float *pt = c->points + (f * c->n_points + i) * 4;
    const double *v = gelos_take_xyz(t, f, i);
    unsigned char *rec = px->buf + px->data_off + f * px->frame_bytes + i * 4u * px->word;
    int missing = pt[3] < 0 || !isfinite(pt[0]) || !isfinite(pt[1]) || !isfinite(pt[2]);
    int has = t->mask[f * t->n_markers + i] != 0;
    size_t j;
    gelos_status st;
    if (!missing) {
        for (j = 0; j < 3 && has; j++)
            if (v[j] != (double)pt[j] * px->unit)
                break;
        if (!has || j < 3)
            return gelos_diag_set(px->d, GELOS_ERR_INVALID, px->name, 0, 0, -1,
                                  "the take's marker %zu at frame %zu differs from the "
                                  "file's sample",
                                  i, f);
        return GELOS_OK;
    }
    stats->n_missing++;
    if (!has)
        return GELOS_OK;
    if ((st = check_overlap(c, px->name, (uint64_t)(rec - px->buf), 4u * px->word, i, f, px->d)) !=
        GELOS_OK)
        return st;
    if (c->float_data) {
        for (j = 0; j < 3; j++)
            put_float(rec + 4 * j, (float)(v[j] / px->unit), c->processor);
        put_float(rec + 12, 0.0f, c->processor);
    } else if ((st = put_int_coords(px, rec, v, i, f)) != GELOS_OK) {
        return st;
    }
    if (px->with_flags && (st = patch_flag(px, f, i)) != GELOS_OK)
        return st;
    stats->n_written++;
    return GELOS_OK;
}

gelos_status gelos_c3d_patch_mem(const void *data, size_t n, const char *name,
                                 const gelos_c3d_read_opts *o, const gelos_take *t,
                                 unsigned char **out, size_t *out_n, gelos_c3d_patch_stats *stats,
                                 gelos_diag *d)
{
    gelos_c3d *c = NULL;
    gelos_c3d_patch_stats local;
    gelos_diag rd;
    unsigned char *buf = NULL;
    size_t f, i, *flag_ch = NULL;
    patch_ctx px;
    gelos_status st;

    if (!stats)
        stats = &local;
    memset(stats, 0, sizeof *stats);
    if (!name)
        name = "<c3d>";
    if (!t || !out || !out_n || (n && !data))
        return gelos_diag_set(d, GELOS_ERR_INVALID, name, 0, 0, -1,
                              "gelos_c3d_patch_mem: NULL argument");
    *out = NULL;
    *out_n = 0;
    gelos_diag_init(&rd); /* the caller read the file already and saw its warnings */
    if ((st = gelos_c3d_read_mem_opts(data, n, name, o, &c, &rd)) != GELOS_OK) {
        gelos_diag_set(d, st, name, 0, 0, -1, "%s", rd.message);
        return st;
    }
    if (t->n_markers != c->n_points || t->n_frames != c->n_frames) {
        st = gelos_diag_set(d, GELOS_ERR_INVALID, name, 0, 0, -1,
                            "the take (%zu markers, %zu frames) is not this file's (%zu points, "
                            "%zu frames)",
                            t->n_markers, t->n_frames, c->n_points, c->n_frames);
        goto done;
    }
    memset(&px, 0, sizeof px);
    px.c = c;
    px.t = t;
    px.name = name;
    px.d = d;
    px.data_off = patch_data_off(c);
    px.word = c->float_data ? 4u : 2u;
    px.frame_bytes = ((uint64_t)c->n_points * 4u + c->header.n_analog) * px.word;
    if (c->n_frames &&
        (px.data_off > n || (uint64_t)c->n_frames * px.frame_bytes > n - px.data_off)) {
        st = gelos_diag_set(d, GELOS_ERR_INVALID, name, 0, 0, (long long)px.data_off,
                            "the data section does not hold the %zu frames read", c->n_frames);
        goto done;
    }
    px.unit = unit_mm(c->point_units);
    buf = gelos_malloc(n ? n : 1);
    flag_ch = gelos_calloc(c->n_points / 3 + 2, sizeof *flag_ch);
    if (!buf || !flag_ch) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, name, 0, 0, -1, "out of memory");
        goto done;
    }
    if (n)
        memcpy(buf, data, n);
    px.buf = buf;
    px.flag_ch = flag_ch;
    px.with_flags = gelos_flag_channels(c, flag_ch);
    for (f = 0; f < c->n_frames; f++)
        for (i = 0; i < c->n_points; i++)
            if ((st = patch_sample(&px, f, i, stats)) != GELOS_OK)
                goto done;
    *out = buf;
    *out_n = n;
    buf = NULL;
done:
    gelos_free(buf);
    gelos_free(flag_ch);
    gelos_c3d_free(c);
    return st;
}

gelos_status gelos_c3d_patch_path(const char *in_path, const gelos_c3d_read_opts *o,
                                  const gelos_take *t, const char *out_path,
                                  gelos_c3d_patch_stats *stats, gelos_diag *d)
{
    unsigned char *in = NULL, *out = NULL;
    size_t n = 0, out_n = 0;
    gelos_status st;
    if ((st = gelos_patch_slurp(in_path, &in, &n, d)) != GELOS_OK)
        return st;
    st = gelos_c3d_patch_mem(in, n, in_path, o, t, &out, &out_n, stats, d);
    gelos_free(in);
    if (st == GELOS_OK)
        st = gelos_write_file_atomic(out_path, out, out_n, d);
    gelos_free(out);
    return st;
}
