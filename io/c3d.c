/* C3D: reader (every processor type, integer and float data) and writer
 * (Intel, float) for 3D point trajectories with analog channels.
 *
 * ---- The format (c3d.org "C3D file format user guide") -----------------
 *
 * A file is a sequence of 512-byte blocks, numbered from 1.
 *
 * Block 1, the header; word n (16 bits) starts at byte 2(n-1):
 *   byte 1        first block of the parameter section
 *   byte 2        0x50
 *   word 2        number of 3D points per frame
 *   word 3        analog samples per 3D frame, all channels together
 *   word 4        first frame number (1-based)
 *   word 5        last frame number
 *   word 6        maximum interpolation gap (frames)
 *   words 7-8     scale factor (float); negative means float data
 *   word 9        first block of the data section (DATA_START)
 *   word 10       analog samples per 3D frame of each channel
 *   words 11-12   3D frame rate (float)
 *   words 13-147  reserved
 *   word 148      12345 when a label/range section exists
 *   word 149      its first block
 *   word 150      12345 when event labels are 4 characters
 *   word 151      number of header events (at most 18)
 *   word 152      reserved
 *   words 153-188 event times, 18 floats, seconds
 *   words 189-197 event display flags, 18 bytes (1 on, 0 off)
 *   word 198      reserved
 *   words 199-234 event labels, 18 x 4 characters
 *   words 235-256 reserved
 *
 * Parameter section, from its first block, a 4-byte header then records:
 *   byte 1  reserved (often 1)     byte 2  0x50 (often; not relied on)
 *   byte 3  number of parameter blocks
 *   byte 4  processor type: 84 Intel, 85 DEC, 86 SGI/MIPS
 * Each record:
 *   int8    name length; negative = locked; 0 ends the section
 *   int8    group id: negative = a group, positive = a parameter of group -id
 *   char[n] name
 *   int16   offset from this word to the next record; 0 = last record
 *   group:     uint8 description length, description
 *   parameter: int8 type (-1 char, 1 byte, 2 int16, 4 float), uint8 number
 *              of dimensions (0 = scalar), uint8 dims[], data (column-major,
 *              dims[0] varying fastest), uint8 description length, description
 * Records may come in any order: a parameter may precede its group.
 *
 * Data section, from DATA_START, frame after frame:
 *   points x 4 words: x, y, z, residual/camera word
 *   analog samples: word 3 of the header of them, channel varying fastest
 * Words are int16 when POINT:SCALE > 0 (coordinates multiplied by SCALE) and
 * floats when POINT:SCALE < 0 (coordinates as stored). The residual/camera
 * word, as an integer (for float data, the float's integer part): negative
 * = invalid sample; otherwise high byte = camera bit mask, low byte =
 * residual in units of |SCALE|. Analog value = (raw - ANALOG:OFFSET) x
 * ANALOG:SCALE x ANALOG:GEN_SCALE, per channel; raw is unsigned when
 * ANALOG:FORMAT is "UNSIGNED".
 *
 * Byte order and floats by processor type: 84 little-endian, IEEE; 86
 * big-endian, IEEE; 85 little-endian integers, VAX F-floats: two 16-bit
 * words, the first holding sign, 8-bit exponent (bias 128) and the top 7
 * fraction bits, the mantissa read as 0.1f (binary), so value = (1 + f/2^23)
 * x 2^(e - 129); e = 0 is zero. The header is in the same order, so the
 * processor byte is read first.
 *
 * ---- Quirks handled, and where they come from ---------------------------
 *  - Counts (POINT:USED, ANALOG:USED, POINT:FRAMES, DATA_START, header words)
 *    are read unsigned: 16-bit values above 32767 are common.
 *  - More than 65535 frames: POINT:FRAMES saturates; POINT:LONG_FRAMES (float
 *    or int) or TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD (two uint16 words,
 *    low first) hold the count. Sample36 of c3d.org stores POINT:FRAMES as a
 *    float.
 *  - c3d.org sample02 sgi_int.c3d: the last parameter's 'next' offset is
 *    garbage (16129, 319 byte-swapped); the walk ends at the end of the
 *    parameter blocks whatever 'next' says.
 *  - Labels beyond 255 entries continue in LABELS2, LABELS3, ... (Vicon;
 *    c3d.org sample12); DESCRIPTIONS likewise. Entries beyond POINT:USED are
 *    ignored (sample01 has 48 labels for 26 points).
 *  - NaturalPoint ARENA (sample29) writes only the POINT group; SIMI
 *    (sample16) writes metres without POINT:UNITS.
 *  - A data section shorter than the frame count loads the frames that are
 *    complete, with a warning; not even one complete frame is an error.
 *  - A file without parameters falls back on the header's counts and rate.
 *  - Header scale and POINT:SCALE that disagree (a vendor sample: 0.0551
 *    against 0.0215): see gelos_c3d_scale_from; settled on the data with a
 *    warning, the header winning when the data do not tell.
 *  - A section header giving fewer blocks than the parameters use (records
 *    running on to block 7 of a '3-block' section): read up to the data
 *    section, as btk does; a record beyond the declared blocks that does not
 *    parse ends the parameters with a warning instead of failing.
 *  - A scale beyond +-1000 or a rate outside 0.001..1e6 Hz is refused at its
 *    byte rather than read into 1e26 mm values or a 300-digit duration.
 *  - Every size comes from the file and is checked against the file's size
 *    before anything is allocated for it.
 *
 * ---- What gelos writes --------------------------------------------------
 * Intel, float data, POINT:SCALE -1, one parameter block section starting
 * at block 2, data right after it. Missing samples: x = y = z = 0,
 * residual word -1. Groups POINT, ANALOG, FORCE_PLATFORM (USED 0), TRIAL,
 * EVENT, MANUFACTURER, and GELOS, which keeps what a take holds beyond its
 * points:
 *  - GELOS:VERSION (int16, 1) and GELOS:TEXT, TEXT2, ... (byte arrays of
 *    [255, rows], at most 120 rows each, so a record stays below the 32767
 *    bytes its 'next' offset can span). Their bytes, concatenated, are a
 *    list of NUL-terminated strings: a tag, then its values:
 *      "name" v, "session" v, "audio" v (only when there is one), "rate"
 *      %.17g, "start" %.17g (start_time, both with '.' whatever the locale), "coords" "lab"|"head",
 * "neutral" %ld, "meta" key value, "event" label context time duration and NUL padding after the
 * last. Rate, start time and event times are so kept exactly (POINT:RATE and EVENT:TIMES are
 * floats); events are also written to the EVENT group (at most 255, its dimension limit).
 *  - Per-sample flags and the head pose are per frame, far beyond what a
 *    parameter can hold, so they go in the data as analog channels at the
 *    point rate (one sample per frame, SCALE 1, OFFSET 0): GELOS_FLAGS_k
 *    packs the flag bytes of markers 3k, 3k+1, 3k+2 into one float (exact
 *    below 2^24), written only when some flag differs from what the samples
 *    imply (OBSERVED on present samples, 0 on missing ones); GELOS_HEAD_VALID,
 *    GELOS_HEAD_TX/TY/TZ (mm) and GELOS_HEAD_QW/QX/QY/QZ when the take has a
 *    head pose.
 * Coordinates, head pose and EVENT:TIMES are floats in the file and doubles
 * in a take: a take read back equals the one written to float precision
 * (values are rounded to the nearest float), its strings, flags, masks,
 * rate, start time and events exactly.
 */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "gelos_c3d.h"
#include "gelos_text.h"
#include "prefault.h"

/* The writer's points and the reader's integer and VAX points in SSE2 on
 * little-endian x86-64 (the bytes of a float are the file's, Intel order). */
#if defined(__SSE2__) && defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__ &&   \
    !defined(GELOS_C3D_PORTABLE)
#include <emmintrin.h>
#define C3D_SSE2 1
#else
#define C3D_SSE2 0
#endif
/* and with AVX-512 (eight points a step) when the machine has it, chosen
 * at run time; GELOS_NO_CLONES builds the SSE2 loop alone, GELOS_C3D_PORTABLE
 * the portable one (the tests compare the three) */
#if C3D_SSE2 && defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) &&                \
    !defined(GELOS_NO_CLONES)
#include <immintrin.h>
#define C3D_AVX512 1
#define C3D_AVX512_TARGET "avx512f,avx512bw,avx512vl,avx512dq,bmi2"
#define C3D_HAS_AVX512()                                                                           \
    (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&                    \
     __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&                   \
     __builtin_cpu_supports("bmi2"))
#else
#define C3D_AVX512 0
#define C3D_HAS_AVX512() 0
#endif

#define C3D_BLOCK 512u
#define C3D_KEY 0x50
#define C3D_MAGIC_WORD 12345u
#define C3D_MAX_LABEL 255u    /* a dimension is one byte */
#define C3D_MAX_RECORD 32767u /* the 'next' offset is an int16 */
#define GELOS_TEXT_ROWS 120u
#define C3D_SCALE_MAX 1000.0 /* a 16-bit word times 1000 mm is 32 m; beyond is garbage */
#define C3D_RATE_MIN 1e-3    /* Hz: one frame in 1000 s */
#define C3D_RATE_MAX 1e6
#define C3D_PLAUSIBLE_MM 1e4 /* a capture volume: coordinates within 10 m */
#define GELOS_GROUP_VERSION 1

/* ---- byte order ---------------------------------------------------------- */

static uint16_t get_u16(const unsigned char *p, int proc)
{
    if (proc == GELOS_C3D_MIPS)
        return (uint16_t)((p[0] << 8) | p[1]);
    return (uint16_t)(p[0] | (p[1] << 8));
}

static int16_t get_i16(const unsigned char *p, int proc)
{
    uint16_t u = get_u16(p, proc);
    return u < 0x8000u ? (int16_t)u : (int16_t)((int32_t)u - 65536);
}

static float vax_f_to_float(const unsigned char *p)
{
    /* First word (bytes 0-1, little-endian): sign, exponent, top fraction. */
    uint32_t hi = (uint32_t)p[0] | ((uint32_t)p[1] << 8);
    uint32_t lo = (uint32_t)p[2] | ((uint32_t)p[3] << 8);
    uint32_t bits = (hi << 16) | lo;
    int e = (int)((bits >> 23) & 0xffu);
    uint32_t f = bits & 0x7fffffu;
    double v;
    if (e == 0)
        return 0.0f; /* zero, or the VAX reserved operand: no value */
    v = ldexp(1.0 + (double)f / 8388608.0, e - 129);
    return (float)((bits >> 31) ? -v : v);
}

static float get_f32(const unsigned char *p, int proc)
{
    uint32_t u;
    float f;
    if (proc == GELOS_C3D_DEC)
        return vax_f_to_float(p);
    if (proc == GELOS_C3D_MIPS)
        u = ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | p[3];
    else
        u = (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) |
            ((uint32_t)p[3] << 24);
    memcpy(&f, &u, sizeof f);
    return f;
}

static void put_u16le(unsigned char *p, unsigned v)
{
    p[0] = (unsigned char)(v & 0xffu);
    p[1] = (unsigned char)((v >> 8) & 0xffu);
}

static inline void put_f32le(unsigned char *p, float f)
{
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    memcpy(p, &f, sizeof f);
#else
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    p[0] = (unsigned char)(u & 0xffu);
    p[1] = (unsigned char)((u >> 8) & 0xffu);
    p[2] = (unsigned char)((u >> 16) & 0xffu);
    p[3] = (unsigned char)(u >> 24);
#endif
}

/* ---- small helpers ------------------------------------------------------- */

static int ascii_ieq(const char *a, const char *b)
{
    for (;; a++, b++) {
        int ca = (unsigned char)*a, cb = (unsigned char)*b;
        if (ca >= 'a' && ca <= 'z')
            ca -= 32;
        if (cb >= 'a' && cb <= 'z')
            cb -= 32;
        if (ca != cb)
            return 0;
        if (!ca)
            return 1;
    }
}

/* Trimmed copy of n bytes (blanks and NULs at both ends removed). */
static char *dup_trimmed(const char *s, size_t n)
{
    size_t a = 0;
    while (a < n && (s[a] == ' ' || s[a] == '\0' || s[a] == '\t'))
        a++;
    while (n > a && (s[n - 1] == ' ' || s[n - 1] == '\0' || s[n - 1] == '\t'))
        n--;
    return gelos_strndup(s + a, n - a);
}

static void free_strv(char **v, size_t n)
{
    size_t i;
    if (!v)
        return;
    for (i = 0; i < n; i++)
        gelos_free(v[i]);
    gelos_free(v);
}

/* ---- reader context ------------------------------------------------------ */

typedef struct c3d_reader {
    gelos_src *s;
    const char *name;
    gelos_diag *d;
    uint64_t size;
    int proc;
    gelos_c3d *c;
    const gelos_c3d_read_opts *o;
    size_t declared_len; /* parameter section length byte 3 of its header gives */
    size_t used_end;     /* furthest byte (from the section start) a record used */
    long max_raw;        /* largest |integer coordinate| of a valid sample */
    double hdr_scale;    /* header words 7-8 */
    double par_scale;    /* POINT:SCALE, when have_par */
    int have_par;
    uint64_t par_off;  /* byte of POINT:SCALE */
    int scale_settled; /* a disagreement of the two was decided */
} c3d_reader;

static gelos_status rfail(c3d_reader *r, gelos_status st, uint64_t off, const char *fmt, ...)
    GELOS_PRINTF(4, 5);
static gelos_status rfail(c3d_reader *r, gelos_status st, uint64_t off, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    gelos_diag_vset(r->d, st, r->name, 0, 0, (long long)off, fmt, ap);
    va_end(ap);
    return st;
}

static gelos_status rnomem(c3d_reader *r, uint64_t off)
{
    return rfail(r, GELOS_ERR_NOMEM, off, "out of memory");
}

static void rwarn(c3d_reader *r, uint64_t off, const char *fmt, ...) GELOS_PRINTF(3, 4);
static void rwarn(c3d_reader *r, uint64_t off, const char *fmt, ...)
{
    char msg[224];
    va_list ap;
    va_start(ap, fmt);
    gelos_vsnprintf_c(msg, sizeof msg, fmt, ap);
    va_end(ap);
    gelos_diag_warn(r->d, "%s: byte %llu: %s", r->name, (unsigned long long)off, msg);
}

static gelos_status read_at(c3d_reader *r, uint64_t off, void *buf, size_t n, const char *what)
{
    size_t got;
    if (off > r->size || n > r->size - off)
        return rfail(r, GELOS_ERR_TRUNCATED, off,
                     "%s: expected %zu bytes, the file ends at byte %llu", what, n,
                     (unsigned long long)r->size);
    if (gelos_src_seek(r->s, off) != GELOS_OK)
        return rfail(r, GELOS_ERR_IO, off, "%s: cannot seek", what);
    got = gelos_src_read(r->s, buf, n);
    if (got != n) {
        if (gelos_src_error(r->s))
            return rfail(r, GELOS_ERR_IO, off + got, "%s: read failed", what);
        return rfail(r, GELOS_ERR_TRUNCATED, off + got, "%s: expected %zu bytes, found %zu", what,
                     n, got);
    }
    return GELOS_OK;
}

/* ---- freeing ------------------------------------------------------------- */

static void param_clear(gelos_c3d_param *p)
{
    gelos_free(p->name);
    gelos_free(p->description);
    gelos_free(p->dims);
    gelos_free(p->data);
    memset(p, 0, sizeof *p);
}

void gelos_c3d_free(gelos_c3d *c)
{
    size_t i, j;
    if (!c)
        return;
    for (i = 0; i < c->n_groups; i++) {
        gelos_c3d_group *g = &c->groups[i];
        for (j = 0; j < g->n_params; j++)
            param_clear(&g->params[j]);
        gelos_free(g->params);
        gelos_free(g->name);
        gelos_free(g->description);
    }
    gelos_free(c->groups);
    gelos_free(c->point_units);
    free_strv(c->point_labels, c->n_points);
    free_strv(c->point_descriptions, c->n_points);
    gelos_free(c->points);
    gelos_free(c->cameras);
    gelos_free(c->analog_scale);
    gelos_free(c->analog_offset);
    free_strv(c->analog_labels, c->n_analog);
    free_strv(c->analog_descriptions, c->n_analog);
    free_strv(c->analog_units, c->n_analog);
    gelos_free(c->analog);
    for (i = 0; i < c->n_events; i++) {
        gelos_free(c->events[i].label);
        gelos_free(c->events[i].context);
        gelos_free(c->events[i].description);
    }
    gelos_free(c->events);
    gelos_free(c->name);
    gelos_free(c);
}

/* ---- lookup -------------------------------------------------------------- */

const gelos_c3d_group *gelos_c3d_find_group(const gelos_c3d *c, const char *group)
{
    size_t i;
    if (!c || !group)
        return NULL;
    for (i = 0; i < c->n_groups; i++)
        if (c->groups[i].name && ascii_ieq(c->groups[i].name, group))
            return &c->groups[i];
    return NULL;
}

const gelos_c3d_param *gelos_c3d_find_param(const gelos_c3d *c, const char *group, const char *name)
{
    const gelos_c3d_group *g = gelos_c3d_find_group(c, group);
    size_t i;
    if (!g || !name)
        return NULL;
    for (i = 0; i < g->n_params; i++)
        if (ascii_ieq(g->params[i].name, name))
            return &g->params[i];
    return NULL;
}

double gelos_c3d_param_num(const gelos_c3d_param *p, size_t i)
{
    if (!p || i >= p->n_elems)
        return NAN;
    switch (p->type) {
    case GELOS_C3D_BYTE:
        return ((const uint8_t *)p->data)[i];
    case GELOS_C3D_INT16:
        return ((const int16_t *)p->data)[i];
    case GELOS_C3D_FLOAT:
        return ((const float *)p->data)[i];
    case GELOS_C3D_CHAR:
        return NAN;
    }
    return NAN;
}

/* Number of strings of a CHAR parameter and their length. */
static size_t param_nstr(const gelos_c3d_param *p, size_t *len)
{
    size_t i, n = 1;
    *len = 0;
    if (!p || p->type != GELOS_C3D_CHAR)
        return 0;
    if (p->n_dims == 0) {
        *len = 1;
        return 1;
    }
    *len = p->dims[0];
    for (i = 1; i < p->n_dims; i++)
        n *= p->dims[i]; /* product bounded by n_elems, checked at parse time */
    return *len ? n : 0;
}

int gelos_c3d_param_str(const gelos_c3d_param *p, size_t i, char *buf, size_t n)
{
    size_t len, cnt = param_nstr(p, &len), a, b;
    const char *s;
    if (n)
        buf[0] = '\0';
    if (i >= cnt)
        return -1;
    s = (const char *)p->data + i * len;
    a = 0;
    b = len;
    while (a < b && (s[a] == ' ' || s[a] == '\0'))
        a++;
    while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\0'))
        b--;
    if (n) {
        size_t k = b - a < n - 1 ? b - a : n - 1;
        memcpy(buf, s + a, k);
        buf[k] = '\0';
    }
    return 0;
}

/* Unsigned 16-bit reading of element i (the "counts are unsigned" rule);
 * floats accepted when whole and non-negative. Returns 0 when absent. */
static int param_count(const gelos_c3d_param *p, size_t i, uint32_t *out)
{
    if (!p || i >= p->n_elems)
        return 0;
    switch (p->type) {
    case GELOS_C3D_INT16:
        *out = (uint16_t)((const int16_t *)p->data)[i];
        return 1;
    case GELOS_C3D_BYTE:
        *out = ((const uint8_t *)p->data)[i];
        return 1;
    case GELOS_C3D_FLOAT: {
        float f = ((const float *)p->data)[i];
        if (!(f >= 0.0f) || f > 4294967040.0f)
            return 0;
        *out = (uint32_t)f;
        return 1;
    }
    case GELOS_C3D_CHAR:
        return 0;
    }
    return 0;
}

static const gelos_c3d_param *cfind(const gelos_c3d *c, const char *g, const char *n)
{
    return gelos_c3d_find_param(c, g, n);
}

/* ---- parameter section --------------------------------------------------- */

typedef struct param_tmp {
    gelos_c3d_param *v;
    size_t n, cap;
} param_tmp;

static gelos_c3d_group *group_by_id(gelos_c3d *c, int id)
{
    size_t i;
    for (i = 0; i < c->n_groups; i++)
        if (c->groups[i].id == id)
            return &c->groups[i];
    return NULL;
}

static gelos_c3d_group *group_add(gelos_c3d *c, int id)
{
    gelos_c3d_group *g = gelos_reallocarray(c->groups, c->n_groups + 1, sizeof *c->groups);
    if (!g)
        return NULL;
    c->groups = g;
    g = &c->groups[c->n_groups++];
    memset(g, 0, sizeof *g);
    g->id = id;
    return g;
}

/* Decode `n` elements of `type` from `src` (file order) into fresh host
 * storage. */
static void *decode_param_data(int type, const unsigned char *src, size_t n, int proc)
{
    size_t i;
    void *out;
    switch (type) {
    case GELOS_C3D_CHAR:
        out = gelos_malloc(n + 1);
        if (out) {
            memcpy(out, src, n);
            ((char *)out)[n] = '\0';
        }
        return out;
    case GELOS_C3D_BYTE:
        out = gelos_malloc(n);
        if (out)
            memcpy(out, src, n);
        return out;
    case GELOS_C3D_INT16:
        out = gelos_mallocarray(n, sizeof(int16_t));
        if (out)
            for (i = 0; i < n; i++)
                ((int16_t *)out)[i] = get_i16(src + 2 * i, proc);
        return out;
    default:
        out = gelos_mallocarray(n, sizeof(float));
        if (out)
            for (i = 0; i < n; i++)
                ((float *)out)[i] = get_f32(src + 4 * i, proc);
        return out;
    }
}

static gelos_status parse_param_record(c3d_reader *r, const unsigned char *sec, size_t len,
                                       uint64_t base, size_t pos, size_t b, int gid, char *name,
                                       int locked, param_tmp *tmp)
{
    gelos_c3d_param p;
    size_t nd, i, elems = 1, bytes, at;
    gelos_status st;
    int type;
    memset(&p, 0, sizeof p);
    p.name = name;
    p.group_id = gid;
    p.locked = locked;
    p.offset = base + pos;
    if (b + 2 > len) {
        st = rfail(r, GELOS_ERR_TRUNCATED, base + b,
                   "parameter %s: expected its type and dimension count, the parameter section "
                   "ends at byte %llu",
                   name, (unsigned long long)(base + len));
        goto fail;
    }
    type = (int8_t)sec[b];
    if (type != -1 && type != 1 && type != 2 && type != 4) {
        st = rfail(r, GELOS_ERR_FORMAT, base + b,
                   "parameter %s: expected data type -1, 1, 2 or 4, found %d", name, type);
        goto fail;
    }
    p.type = (gelos_c3d_type)type;
    nd = sec[b + 1];
    if (b + 2 + nd > len) {
        st = rfail(r, GELOS_ERR_TRUNCATED, base + b + 1,
                   "parameter %s: expected %zu dimensions, the parameter section ends at byte %llu",
                   name, nd, (unsigned long long)(base + len));
        goto fail;
    }
    if (nd) {
        p.dims = gelos_mallocarray(nd, sizeof *p.dims);
        if (!p.dims) {
            st = rnomem(r, base + b);
            goto fail;
        }
    }
    for (i = 0; i < nd; i++) {
        p.dims[i] = sec[b + 2 + i];
        if (gelos_mul_overflow(elems, p.dims[i], &elems) || elems > len) {
            /* An element count beyond the section length cannot fit. */
            st = rfail(r, GELOS_ERR_FORMAT, base + b + 2 + i,
                       "parameter %s: its dimensions ask for more data than the %zu-byte "
                       "parameter section holds",
                       name, len);
            goto fail;
        }
    }
    p.n_dims = nd;
    at = b + 2 + nd;
    bytes = elems * (size_t)abs(type);
    if (bytes > len - at) {
        st = rfail(r, GELOS_ERR_TRUNCATED, base + at,
                   "parameter %s: expected %zu bytes of data, the parameter section ends at "
                   "byte %llu",
                   name, bytes, (unsigned long long)(base + len));
        goto fail;
    }
    p.n_elems = elems;
    p.data = decode_param_data(type, sec + at, elems, r->proc);
    if (!p.data) {
        st = rnomem(r, base + at);
        goto fail;
    }
    at += bytes;
    if (at < len) {
        size_t dl = sec[at];
        if (dl > len - at - 1) {
            rwarn(r, base + at,
                  "description of parameter %s runs past the parameter section; "
                  "cut",
                  name);
            dl = len - at - 1;
        }
        p.description = dup_trimmed((const char *)sec + at + 1, dl);
        at += 1 + dl;
    } else {
        p.description = gelos_strdup("");
    }
    if (at > r->used_end)
        r->used_end = at;
    if (!p.description) {
        st = rnomem(r, base + at);
        goto fail;
    }
    if (tmp->n == tmp->cap) {
        gelos_c3d_param *nv = gelos_grow(tmp->v, &tmp->cap, tmp->cap + 1, sizeof *nv, 32);
        if (!nv) {
            st = rnomem(r, base + pos);
            goto fail;
        }
        tmp->v = nv;
    }
    tmp->v[tmp->n++] = p;
    return GELOS_OK;
fail:
    param_clear(&p);
    return st;
}

static gelos_status parse_group_record(c3d_reader *r, const unsigned char *sec, size_t len,
                                       uint64_t base, size_t pos, size_t b, int id, char *name,
                                       int locked)
{
    gelos_c3d_group *g = group_by_id(r->c, id);
    char *desc;
    size_t dl = 0;
    if (g && g->offset) {
        rwarn(r, base + pos, "group id %d defined twice (%s, %s); the second is ignored", id,
              g->name ? g->name : "", name);
        gelos_free(name);
        return GELOS_OK;
    }
    if (b < len) {
        dl = sec[b];
        if (dl > len - b - 1) {
            rwarn(r, base + b, "description of group %s runs past the parameter section; cut",
                  name);
            dl = len - b - 1;
        }
    }
    if (b + 1 + dl > r->used_end)
        r->used_end = b + 1 + dl;
    desc = dl ? dup_trimmed((const char *)sec + b + 1, dl) : gelos_strdup("");
    if (!desc || (!g && !(g = group_add(r->c, id)))) {
        gelos_free(desc);
        gelos_free(name);
        return rnomem(r, base + pos);
    }
    gelos_free(g->name);
    gelos_free(g->description);
    g->name = name;
    g->description = desc;
    g->locked = locked;
    g->offset = base + pos;
    return GELOS_OK;
}

/* Give each parameter to its group (creating an unnamed group when the file
 * never defines it). tmp is emptied whatever happens. */
static gelos_status distribute_params(c3d_reader *r, param_tmp *tmp)
{
    gelos_c3d *c = r->c;
    gelos_status st = GELOS_OK;
    size_t i, k;
    for (i = 0; i < tmp->n; i++) {
        if (!group_by_id(c, tmp->v[i].group_id)) {
            gelos_c3d_group *g = group_add(c, tmp->v[i].group_id);
            if (!g || !(g->name = gelos_strdup("")) || !(g->description = gelos_strdup(""))) {
                st = rnomem(r, tmp->v[i].offset);
                goto done;
            }
            rwarn(r, tmp->v[i].offset,
                  "parameter %s belongs to group id %d, which is not "
                  "defined",
                  tmp->v[i].name, tmp->v[i].group_id);
        }
    }
    for (k = 0; k < c->n_groups; k++) {
        gelos_c3d_group *g = &c->groups[k];
        size_t cnt = 0, j = 0;
        for (i = 0; i < tmp->n; i++)
            cnt += tmp->v[i].group_id == g->id;
        if (!cnt)
            continue;
        g->params = gelos_mallocarray(cnt, sizeof *g->params);
        if (!g->params) {
            st = rnomem(r, g->offset);
            goto done;
        }
        for (i = 0; i < tmp->n; i++)
            if (tmp->v[i].group_id == g->id) {
                g->params[j++] = tmp->v[i];
                tmp->v[i].group_id = 0; /* moved */
            }
        g->n_params = cnt;
    }
done:
    for (i = 0; i < tmp->n; i++)
        if (tmp->v[i].group_id != 0)
            param_clear(&tmp->v[i]);
    gelos_free(tmp->v);
    tmp->v = NULL;
    tmp->n = tmp->cap = 0;
    /* Groups the file defined by their parameters only need a name. */
    for (k = 0; st == GELOS_OK && k < c->n_groups; k++)
        if (!c->groups[k].name || !c->groups[k].description) {
            gelos_free(c->groups[k].name);
            gelos_free(c->groups[k].description);
            c->groups[k].name = gelos_strdup("");
            c->groups[k].description = gelos_strdup("");
            if (!c->groups[k].name || !c->groups[k].description)
                st = rnomem(r, 0);
        }
    return st;
}

/* A record that starts beyond the blocks the section header declares is a
 * guess (the section may run on, or that is padding after a garbage 'next'):
 * when it does not parse, the parameters end before it, with a warning. */
static void demote_error(c3d_reader *r)
{
    char buf[1400];
    if (!r->d)
        return;
    gelos_diag_format(r->d, buf, sizeof buf);
    r->d->status = GELOS_OK;
    r->d->message[0] = '\0';
    r->d->path[0] = '\0';
    r->d->line = r->d->column = 0;
    r->d->offset = -1;
    gelos_diag_warn(r->d, "%.200s; the parameters are taken to end before it", buf);
}

/* Walk the records of the parameter section `sec` (len bytes, starting at
 * file offset base, 4-byte header included; the header declared
 * r->declared_len of them, len may run on to the data). */
static gelos_status parse_params(c3d_reader *r, const unsigned char *sec, size_t len, uint64_t base)
{
    param_tmp tmp = {NULL, 0, 0};
    gelos_status st = GELOS_OK;
    size_t pos = 4;
    while (pos + 2 <= len) {
        int nc = (int8_t)sec[pos];
        int gid = (int8_t)sec[pos + 1];
        size_t n, b, word;
        int next, locked;
        char *name;
        if (nc == 0 || gid == 0)
            break; /* end of the records */
        locked = nc < 0;
        n = (size_t)abs(nc);
        if (pos + 4 + n > len && pos >= r->declared_len)
            break; /* a cut record in the run-on: the parameters ended before */
        if (pos + 4 + n > len) {
            st = rfail(r, GELOS_ERR_TRUNCATED, base + pos,
                       "parameter record: expected a %zu-character name and a 'next' offset, "
                       "the parameter section ends at byte %llu",
                       n, (unsigned long long)(base + len));
            goto done;
        }
        name = gelos_strndup((const char *)sec + pos + 2, n);
        if (!name) {
            st = rnomem(r, base + pos);
            goto done;
        }
        word = pos + 2 + n;
        next = get_i16(sec + word, r->proc);
        b = word + 2;
        if (gid < 0)
            st = parse_group_record(r, sec, len, base, pos, b, -gid, name, locked);
        else
            st = parse_param_record(r, sec, len, base, pos, b, gid, name, locked, &tmp);
        if (st != GELOS_OK && st != GELOS_ERR_NOMEM && pos >= r->declared_len) {
            demote_error(r);
            st = GELOS_OK;
            break;
        }
        if (st != GELOS_OK)
            goto done;
        if (next == 0)
            break;
        if (next < 0) {
            rwarn(r, base + word,
                  "'next' offset %d points backwards; taken as the last "
                  "parameter",
                  next);
            break;
        }
        if (word + (size_t)next > len) {
            rwarn(r, base + word,
                  "'next' offset %d points past the parameter section (%zu "
                  "blocks); taken as the last parameter",
                  next, len / C3D_BLOCK);
            break;
        }
        pos = word + (size_t)next;
    }
done:
    if (st == GELOS_OK)
        return distribute_params(r, &tmp);
    {
        size_t i;
        for (i = 0; i < tmp.n; i++)
            param_clear(&tmp.v[i]);
        gelos_free(tmp.v);
    }
    return st;
}

/* ---- header -------------------------------------------------------------- */

static void parse_header(c3d_reader *r, const unsigned char *h)
{
    gelos_c3d_header *H = &r->c->header;
    int p = r->proc, i;
    H->param_block = h[0];
    H->key = h[1];
    H->n_points = get_u16(h + 2, p);
    H->n_analog = get_u16(h + 4, p);
    H->first_frame = get_u16(h + 6, p);
    H->last_frame = get_u16(h + 8, p);
    H->max_gap = get_u16(h + 10, p);
    H->scale = get_f32(h + 12, p);
    H->data_start = get_u16(h + 16, p);
    H->analog_per_frame = get_u16(h + 18, p);
    H->frame_rate = get_f32(h + 20, p);
    H->label_range_key = get_u16(h + 294, p);
    H->label_range_block = get_u16(h + 296, p);
    H->event_key = get_u16(h + 298, p);
    H->n_events = get_u16(h + 300, p);
    for (i = 0; i < GELOS_C3D_HEADER_EVENTS; i++) {
        H->event_times[i] = get_f32(h + 304 + 4 * i, p);
        H->event_display[i] = h[376 + i];
        memcpy(H->event_labels[i], h + 396 + 4 * i, 4);
        H->event_labels[i][4] = '\0';
    }
    if (H->n_events > GELOS_C3D_HEADER_EVENTS) {
        rwarn(r, 300, "header word 151: %u events, at most %d fit; the first %d kept", H->n_events,
              GELOS_C3D_HEADER_EVENTS, GELOS_C3D_HEADER_EVENTS);
        H->n_events = GELOS_C3D_HEADER_EVENTS;
    }
}

/* ---- strings from parameters --------------------------------------------- */

/* `want` strings from GROUP:BASE, then BASE2, BASE3, ...; "" for missing. */
static gelos_status collect_strings(c3d_reader *r, const char *group, const char *base, size_t want,
                                    char ***out)
{
    char **v = gelos_calloc(want ? want : 1, sizeof *v);
    size_t have = 0, i, k;
    if (!v)
        return rnomem(r, 0);
    for (k = 1; have < want; k++) {
        char pname[64];
        const gelos_c3d_param *p;
        size_t len, cnt;
        if (k == 1)
            snprintf(pname, sizeof pname, "%s", base);
        else
            snprintf(pname, sizeof pname, "%s%zu", base, k);
        p = cfind(r->c, group, pname);
        if (!p)
            break;
        cnt = param_nstr(p, &len);
        for (i = 0; i < cnt && have < want; i++) {
            v[have] = dup_trimmed((const char *)p->data + i * len, len);
            if (!v[have])
                goto nomem;
            have++;
        }
    }
    for (; have < want; have++)
        if (!(v[have] = gelos_strdup("")))
            goto nomem;
    *out = v;
    return GELOS_OK;
nomem:
    free_strv(v, want);
    return rnomem(r, 0);
}

/* ---- reconciling header and parameters ----------------------------------- */

static uint64_t param_off(const gelos_c3d_param *p, uint64_t dflt)
{
    return p ? p->offset : dflt;
}

/* Frame count and first frame, from header, POINT:FRAMES, POINT:LONG_FRAMES
 * and TRIAL:ACTUAL_START/END_FIELD. */
static void reconcile_frames(c3d_reader *r, uint32_t *first, size_t *count)
{
    gelos_c3d *c = r->c;
    const gelos_c3d_header *H = &c->header;
    const gelos_c3d_param *pf = cfind(c, "POINT", "FRAMES");
    const gelos_c3d_param *lf = cfind(c, "POINT", "LONG_FRAMES");
    const gelos_c3d_param *ts = cfind(c, "TRIAL", "ACTUAL_START_FIELD");
    const gelos_c3d_param *te = cfind(c, "TRIAL", "ACTUAL_END_FIELD");
    uint32_t hdr =
        H->last_frame >= H->first_frame ? (uint32_t)H->last_frame - H->first_frame + 1u : 0u;
    uint32_t n = hdr, v, lo, hi, f = H->first_frame;
    uint64_t tstart = 0, tend = 0;
    int have_trial = 0, saturated;
    if (param_count(pf, 0, &v)) {
        if (v != hdr && H->last_frame != 65535u)
            rwarn(r, pf->offset,
                  "POINT:FRAMES = %lu, the header says frames %u..%u; "
                  "POINT:FRAMES used",
                  (unsigned long)v, H->first_frame, H->last_frame);
        n = v;
    }
    if (ts && te && ts->n_elems >= 2 && te->n_elems >= 2 && param_count(ts, 0, &lo) &&
        param_count(ts, 1, &hi) && ts->type == GELOS_C3D_INT16) {
        tstart = lo + ((uint64_t)hi << 16);
        if (param_count(te, 0, &lo) && param_count(te, 1, &hi) && te->type == GELOS_C3D_INT16) {
            tend = lo + ((uint64_t)hi << 16);
            have_trial = tend >= tstart && tstart > 0;
        }
    }
    saturated = n == 65535u || H->last_frame == 65535u || hdr == 0;
    if (saturated && param_count(lf, 0, &v) && v > 0) {
        n = v;
    } else if (saturated && have_trial && tend - tstart + 1 <= UINT32_MAX) {
        n = (uint32_t)(tend - tstart + 1);
    }
    if (have_trial && tstart <= UINT32_MAX && (saturated || tstart == f || f == 65535u))
        f = (uint32_t)tstart;
    if (f == 0)
        f = 1;
    *first = f;
    *count = n;
}

static int scale_usable(double s)
{
    return isfinite(s) && fabs(s) <= C3D_SCALE_MAX;
}

/* Header and POINT:SCALE agree when they are the same float. */
static int scale_same(double a, double b)
{
    return (float)a == (float)b;
}

/* The point scale the data are read with, before the data are seen. A
 * disagreement leaves the header's scale, settled later on the evidence
 * (settle_scale_sign, settle_scale_size). */
static gelos_status reconcile_scale(c3d_reader *r)
{
    gelos_c3d *c = r->c;
    const gelos_c3d_param *p = cfind(c, "POINT", "SCALE");
    int hdr_ok;
    r->hdr_scale = c->header.scale;
    r->have_par = p && p->type != GELOS_C3D_CHAR && p->n_elems > 0;
    if (r->have_par) {
        r->par_scale = gelos_c3d_param_num(p, 0);
        r->par_off = p->offset;
        if (!scale_usable(r->par_scale))
            return rfail(r, GELOS_ERR_RANGE, p->offset,
                         "POINT:SCALE: expected a finite scale within +-%g (its sign choosing "
                         "integer or float data), found %g",
                         C3D_SCALE_MAX, r->par_scale);
    }
    hdr_ok = scale_usable(r->hdr_scale);
    if (r->o && r->o->point_scale != 0) {
        if (!scale_usable(r->o->point_scale))
            return rfail(r, GELOS_ERR_INVALID, 12,
                         "point scale given: expected a finite scale within +-%g, found %g",
                         C3D_SCALE_MAX, r->o->point_scale);
        c->point_scale = r->o->point_scale;
        c->point_scale_from = GELOS_C3D_SCALE_CALLER;
        if (r->have_par)
            rwarn(r, 12,
                  "point scale %g given, used instead of the file's (header %g, "
                  "POINT:SCALE %g)",
                  c->point_scale, r->hdr_scale, r->par_scale);
        else
            rwarn(r, 12, "point scale %g given, used instead of the header's %g", c->point_scale,
                  r->hdr_scale);
        return GELOS_OK;
    }
    if (!r->have_par) {
        if (!hdr_ok)
            return rfail(r, GELOS_ERR_RANGE, 12,
                         "header words 7-8 (scale): expected a finite scale within +-%g and "
                         "no POINT:SCALE holds one, found %g",
                         C3D_SCALE_MAX, r->hdr_scale);
        c->point_scale = r->hdr_scale;
        c->point_scale_from = GELOS_C3D_SCALE_HEADER;
    } else if (!hdr_ok || scale_same(r->hdr_scale, r->par_scale)) {
        if (!hdr_ok)
            rwarn(r, 12, "header words 7-8: scale %g is not usable; POINT:SCALE %g used",
                  r->hdr_scale, r->par_scale);
        c->point_scale = r->par_scale;
        c->point_scale_from = GELOS_C3D_SCALE_PARAMETER;
    } else {
        c->point_scale = r->hdr_scale;
        c->point_scale_from = GELOS_C3D_SCALE_HEADER;
    }
    return GELOS_OK;
}

static int scale_in_conflict(const c3d_reader *r)
{
    return r->have_par && !r->scale_settled && r->c->point_scale_from == GELOS_C3D_SCALE_HEADER &&
           !scale_same(r->hdr_scale, r->par_scale);
}

/* Header and POINT:SCALE of opposite signs: integer or float words. The
 * data section's length says which: the one whose frames fill it. */
static void settle_scale_sign(c3d_reader *r, uint64_t data_off, size_t total)
{
    gelos_c3d *c = r->c;
    double words, n = (double)c->n_frames_declared, have, need_i, need_f;
    int use_float;
    if (!scale_in_conflict(r) || (r->hdr_scale < 0) == (r->par_scale < 0))
        return;
    words = 4.0 * (double)c->n_points + (double)total;
    have = data_off < r->size ? (double)(r->size - data_off) : 0.0;
    need_i = n * words * 2.0;
    need_f = n * words * 4.0;
    use_float = fabs(have - need_f) < fabs(have - need_i);
    c->point_scale = (r->hdr_scale < 0) == use_float ? r->hdr_scale : r->par_scale;
    c->point_scale_from =
        c->point_scale == r->hdr_scale ? GELOS_C3D_SCALE_HEADER : GELOS_C3D_SCALE_EVIDENCE_PARAM;
    c->float_data = use_float;
    r->scale_settled = 1;
    rwarn(r, 12,
          "header scale %g and POINT:SCALE %g differ in sign; the %.0f data bytes fit "
          "%s words, so %s %g is used (--point-scale overrides)",
          r->hdr_scale, r->par_scale, have, use_float ? "float" : "integer",
          c->point_scale_from == GELOS_C3D_SCALE_HEADER ? "the header's" : "POINT:SCALE",
          c->point_scale);
}

/* Millimetres per unit of POINT:UNITS, 0 when unknown. */
static double units_to_mm(const char *u);

/* Header and POINT:SCALE of one sign and different sizes, the data read
 * with the header's. Integer data: a scale that puts the largest
 * coordinate beyond 10 m in POINT:UNITS loses to one that does not;
 * otherwise the header stays (as btk keeps it; ezc3d would take the
 * parameter), since no evidence favours either. Float data: the scale only
 * sizes the residuals, and the header stays. */
static void settle_scale_size(c3d_reader *r)
{
    gelos_c3d *c = r->c;
    const gelos_c3d_param *u = cfind(c, "POINT", "UNITS");
    double unit = 1.0, ext_h, ext_p, k;
    char ubuf[64];
    size_t i, n;
    if (!scale_in_conflict(r))
        return;
    if (c->float_data) {
        rwarn(r, 12,
              "header scale %g and POINT:SCALE %g disagree; the header's sizes the "
              "residuals (float coordinates do not depend on it; --point-scale overrides)",
              r->hdr_scale, r->par_scale);
        return;
    }
    if (u && gelos_c3d_param_str(u, 0, ubuf, sizeof ubuf) == 0 && units_to_mm(ubuf) > 0)
        unit = units_to_mm(ubuf);
    ext_h = (double)r->max_raw * fabs(r->hdr_scale) * unit;
    ext_p = (double)r->max_raw * fabs(r->par_scale) * unit;
    if (ext_h > C3D_PLAUSIBLE_MM && ext_p <= C3D_PLAUSIBLE_MM) {
        c->point_scale = r->par_scale;
        c->point_scale_from = GELOS_C3D_SCALE_EVIDENCE_PARAM;
        k = r->par_scale / r->hdr_scale;
        n = c->n_frames * c->n_points;
        for (i = 0; i < n; i++) {
            float *pt = c->points + 4 * i;
            pt[0] = (float)(pt[0] * k);
            pt[1] = (float)(pt[1] * k);
            pt[2] = (float)(pt[2] * k);
            if (pt[3] >= 0)
                pt[3] = (float)(pt[3] * fabs(k));
        }
    }
    rwarn(r, 12,
          "header scale %g and POINT:SCALE %g disagree; %s used: the coordinates reach "
          "%.0f mm with the header's, %.0f mm with POINT:SCALE (--point-scale overrides)",
          r->hdr_scale, r->par_scale,
          c->point_scale_from == GELOS_C3D_SCALE_HEADER ? "the header's" : "POINT:SCALE", ext_h,
          ext_p);
}

static gelos_status reconcile(c3d_reader *r, uint64_t *data_off, size_t *n_analog_total)
{
    gelos_c3d *c = r->c;
    const gelos_c3d_header *H = &c->header;
    const gelos_c3d_param *p;
    gelos_status st;
    uint32_t v;
    double x;
    size_t total;

    c->n_points = H->n_points;
    p = cfind(c, "POINT", "USED");
    if (param_count(p, 0, &v)) {
        if (v != H->n_points)
            rwarn(r, p->offset, "POINT:USED = %lu, header word 2 says %u; POINT:USED used",
                  (unsigned long)v, H->n_points);
        c->n_points = v;
    }
    if ((st = reconcile_scale(r)) != GELOS_OK)
        return st;
    c->float_data = c->point_scale < 0;
    if (c->point_scale == 0)
        rwarn(r, r->have_par ? r->par_off : 12, "POINT:SCALE is 0: integer coordinates read as 0");
    c->point_rate = H->frame_rate;
    p = cfind(c, "POINT", "RATE");
    x = gelos_c3d_param_num(p, 0);
    if (p && isfinite(x) && x > 0)
        c->point_rate = x;
    else
        p = NULL;
    if (c->point_rate > 0 && !(c->point_rate >= C3D_RATE_MIN && c->point_rate <= C3D_RATE_MAX))
        return rfail(r, GELOS_ERR_RANGE, param_off(p, 20),
                     "%s: expected a frame rate of %g to %g Hz, found %g",
                     p ? "POINT:RATE" : "header words 11-12 (frame rate)", C3D_RATE_MIN,
                     C3D_RATE_MAX, c->point_rate);

    reconcile_frames(r, &c->first_frame, &c->n_frames_declared);

    v = H->data_start;
    p = cfind(c, "POINT", "DATA_START");
    {
        uint32_t pv;
        if (param_count(p, 0, &pv)) {
            if (v == 0)
                v = pv;
            else if (pv != v)
                rwarn(r, p->offset,
                      "POINT:DATA_START = %lu, header word 9 says %lu; the "
                      "header used",
                      (unsigned long)pv, (unsigned long)v);
        }
    }
    if (v == 0)
        return rfail(r, GELOS_ERR_FORMAT, 16,
                     "header word 9 (DATA_START): expected the first data block (>= 1), "
                     "found 0");
    *data_off = ((uint64_t)v - 1u) * C3D_BLOCK;

    /* Analog layout: the header's total per frame is what sits in the data. */
    total = H->n_analog;
    c->n_analog = 0;
    p = cfind(c, "ANALOG", "USED");
    if (param_count(p, 0, &v))
        c->n_analog = v;
    else if (H->analog_per_frame > 0)
        c->n_analog = H->n_analog / H->analog_per_frame;
    if (c->n_analog > 0) {
        if (total % c->n_analog != 0)
            return rfail(r, GELOS_ERR_FORMAT, 4,
                         "header word 3: %zu analog samples per frame is not a multiple of "
                         "the %zu analog channels (ANALOG:USED)",
                         total, c->n_analog);
        c->analog_per_frame = total / c->n_analog;
        if (total == 0)
            rwarn(r, 4,
                  "ANALOG:USED = %zu but header word 3 gives no analog samples per "
                  "frame; analog data left empty",
                  c->n_analog);
    } else if (total > 0) {
        rwarn(r, 4,
              "header word 3 gives %zu analog samples per frame but no channels; "
              "they are skipped",
              total);
    }
    c->analog_rate = c->point_rate * (double)c->analog_per_frame;
    p = cfind(c, "ANALOG", "RATE");
    x = gelos_c3d_param_num(p, 0);
    if (p && isfinite(x) && x > 0)
        c->analog_rate = x;
    *n_analog_total = total;
    return GELOS_OK;
}

static gelos_status read_analog_params(c3d_reader *r)
{
    gelos_c3d *c = r->c;
    const gelos_c3d_param *sc = cfind(c, "ANALOG", "SCALE");
    const gelos_c3d_param *of = cfind(c, "ANALOG", "OFFSET");
    const gelos_c3d_param *gs = cfind(c, "ANALOG", "GEN_SCALE");
    const gelos_c3d_param *fm = cfind(c, "ANALOG", "FORMAT");
    size_t i, n = c->n_analog;
    gelos_status st;
    char fmt[32];
    double g;

    c->analog_gen_scale = 1.0;
    g = gelos_c3d_param_num(gs, 0);
    if (gs && isfinite(g))
        c->analog_gen_scale = g;
    c->analog_unsigned = 0;
    if (fm && gelos_c3d_param_str(fm, 0, fmt, sizeof fmt) == 0 && ascii_ieq(fmt, "UNSIGNED"))
        c->analog_unsigned = 1;
    c->analog_scale = gelos_mallocarray(n ? n : 1, sizeof *c->analog_scale);
    c->analog_offset = gelos_mallocarray(n ? n : 1, sizeof *c->analog_offset);
    if (!c->analog_scale || !c->analog_offset)
        return rnomem(r, 0);
    if (n && sc && sc->n_elems < n)
        rwarn(r, sc->offset, "ANALOG:SCALE has %zu values for %zu channels; 1 for the rest",
              sc->n_elems, n);
    if (n && of && of->n_elems < n)
        rwarn(r, of->offset, "ANALOG:OFFSET has %zu values for %zu channels; 0 for the rest",
              of->n_elems, n);
    for (i = 0; i < n; i++) {
        double s = gelos_c3d_param_num(sc, i), o = gelos_c3d_param_num(of, i);
        c->analog_scale[i] = isfinite(s) ? s : 1.0;
        if (of && of->type == GELOS_C3D_INT16 && i < of->n_elems && c->analog_unsigned)
            o = (uint16_t)((const int16_t *)of->data)[i];
        c->analog_offset[i] = isfinite(o) ? o : 0.0;
    }
    if ((st = collect_strings(r, "ANALOG", "LABELS", n, &c->analog_labels)) != GELOS_OK ||
        (st = collect_strings(r, "ANALOG", "DESCRIPTIONS", n, &c->analog_descriptions)) !=
            GELOS_OK ||
        (st = collect_strings(r, "ANALOG", "UNITS", n, &c->analog_units)) != GELOS_OK)
        return st;
    return GELOS_OK;
}

static gelos_status read_events(c3d_reader *r)
{
    gelos_c3d *c = r->c;
    const gelos_c3d_param *used = cfind(c, "EVENT", "USED");
    const gelos_c3d_param *times = cfind(c, "EVENT", "TIMES");
    const gelos_c3d_param *icons = cfind(c, "EVENT", "ICON_IDS");
    const gelos_c3d_param *gflags = cfind(c, "EVENT", "GENERIC_FLAGS");
    char **labels = NULL, **contexts = NULL, **descs = NULL;
    gelos_status st = GELOS_OK;
    uint32_t n = 0;
    size_t i, ntimes;
    if (!times)
        return GELOS_OK;
    ntimes = times->type == GELOS_C3D_CHAR ? 0 : times->n_elems / 2;
    if (!param_count(used, 0, &n))
        n = (uint32_t)(ntimes > UINT32_MAX ? UINT32_MAX : ntimes);
    if (n > ntimes) {
        rwarn(r, times->offset, "EVENT:USED = %lu but EVENT:TIMES holds %zu events; %zu read",
              (unsigned long)n, ntimes, ntimes);
        n = (uint32_t)ntimes;
    }
    if (n == 0)
        return GELOS_OK;
    if ((st = collect_strings(r, "EVENT", "LABELS", n, &labels)) != GELOS_OK ||
        (st = collect_strings(r, "EVENT", "CONTEXTS", n, &contexts)) != GELOS_OK ||
        (st = collect_strings(r, "EVENT", "DESCRIPTIONS", n, &descs)) != GELOS_OK)
        goto done;
    c->events = gelos_calloc(n, sizeof *c->events);
    if (!c->events) {
        st = rnomem(r, times->offset);
        goto done;
    }
    for (i = 0; i < n; i++) {
        gelos_c3d_event *e = &c->events[i];
        double m = gelos_c3d_param_num(times, 2 * i), s = gelos_c3d_param_num(times, 2 * i + 1);
        double ic = gelos_c3d_param_num(icons, i), gf = gelos_c3d_param_num(gflags, i);
        e->label = labels[i];
        e->context = contexts[i];
        e->description = descs[i];
        labels[i] = contexts[i] = descs[i] = NULL;
        e->time = m * 60.0 + s;
        e->icon_id = isfinite(ic) ? (int)ic : 0;
        e->generic_flag = isfinite(gf) ? (int)gf : 0;
    }
    c->n_events = n;
done:
    free_strv(labels, n);
    free_strv(contexts, n);
    free_strv(descs, n);
    return st;
}

/* ---- data section -------------------------------------------------------- */

/* The residual word of a float point, as the spec asks: its integer part
 * (negative: no sample), cameras in the high byte, the residual in the low
 * byte times the point scale. */
static inline void float_residual(float f3, double ascale, float *res, uint8_t *cam)
{
    long w;
    if (!(f3 >= 0.0f))
        w = -1;
    else
        w = f3 >= 65535.0f ? 65535 : (long)f3;
    *cam = w < 0 ? 0xffu : (uint8_t)((w >> 8) & 0xff);
    *res = w < 0 ? -1.0f : (float)((double)(w & 0xff) * ascale);
}

/* A VAX F float: the IEEE single with the exponent 2 lower, except zero
 * (0.0f, as vax_f_to_float gives it) and the two lowest exponents (IEEE
 * subnormals, left to vax_f_to_float). */
static inline float vax_f_fast(const unsigned char *p)
{
    uint32_t bits = ((uint32_t)p[0] << 16) | ((uint32_t)p[1] << 24) | p[2] | ((uint32_t)p[3] << 8);
    uint32_t e = (bits >> 23) & 0xffu;
    float f;
    /* zero (every present sample's residual word) without the call */
    if (e <= 2)
        return e == 0 ? 0.0f : vax_f_to_float(p);
    bits -= (uint32_t)2 << 23;
    memcpy(&f, &bits, sizeof f);
    return f;
}

#if !(defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__)
static inline uint32_t load_u32le(const unsigned char *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
#endif

#if C3D_SSE2
/* The integer points in SSE2, the same bits as the loop of decode_points:
 * each word to double, times the scale (the residual byte times |scale|),
 * to float; the largest |coordinate| of a sample with a residual kept per
 * 16-bit lane as unsigned (32768 fits), the lanes' largest taken at the
 * end (max_raw starts at 0 or above, so the zeros of other samples change
 * nothing). */
static _Alignas(16) const uint32_t res_keep[2][4] = {{~0u, ~0u, ~0u, ~0u}, {~0u, ~0u, ~0u, 0}};
static _Alignas(16) const uint32_t res_none[2][4] = {{0, 0, 0, 0}, {0, 0, 0, 0xbf800000u}};
static _Alignas(16) const uint16_t res_valid[2][8] = {{0xffff, 0xffff, 0xffff, 0, 0, 0, 0, 0},
                                                      {0, 0, 0, 0, 0, 0, 0, 0}};

static void decode_int_sse2(const unsigned char *q, size_t np, int be, double scale, double ascale,
                            float *pt, uint8_t *cam, long *max_raw)
{
    const __m128i low = _mm_set_epi32(0xff, -1, -1, -1), flip = _mm_set1_epi16(-32768);
    const __m128d s01 = _mm_set1_pd(scale), s23 = _mm_set_pd(ascale, scale);
    __m128i acc = flip; /* unsigned 0 */
    size_t i;
    long mr = *max_raw;
    for (i = 0; i < np; i++, q += 8) {
        __m128i w = _mm_loadl_epi64((const __m128i *)(const void *)q), v, sg;
        __m128 f;
        unsigned u3;
        int neg;
        if (be)
            w = _mm_or_si128(_mm_slli_epi16(w, 8), _mm_srli_epi16(w, 8));
        u3 = (unsigned)_mm_extract_epi16(w, 3);
        neg = (int)(u3 >> 15);
        v = _mm_and_si128(_mm_srai_epi32(_mm_unpacklo_epi16(w, w), 16), low);
        f = _mm_movelh_ps(
            _mm_cvtpd_ps(_mm_mul_pd(_mm_cvtepi32_pd(v), s01)),
            _mm_cvtpd_ps(_mm_mul_pd(_mm_cvtepi32_pd(_mm_shuffle_epi32(v, 0xee)), s23)));
        f = _mm_and_ps(f, _mm_load_ps((const float *)(const void *)res_keep[neg]));
        f = _mm_or_ps(f, _mm_load_ps((const float *)(const void *)res_none[neg]));
        _mm_storeu_ps(pt + 4 * i, f);
        cam[i] = (uint8_t)(u3 >> 8);
        sg = _mm_srai_epi16(w, 15);
        w = _mm_sub_epi16(_mm_xor_si128(w, sg), sg);
        w = _mm_and_si128(w, _mm_load_si128((const __m128i *)(const void *)res_valid[neg]));
        acc = _mm_max_epi16(acc, _mm_xor_si128(w, flip));
    }
    for (i = 0; i < 3; i++) {
        long m = (long)((unsigned)_mm_extract_epi16(acc, (int)0) ^ 0x8000u);
        mr = m > mr ? m : mr;
        acc = _mm_srli_si128(acc, 2);
    }
    *max_raw = mr;
}

#if C3D_AVX512
/* The integer points in AVX-512, eight a step (a frame's last step under
 * masks), the same bits as decode_int_sse2: the 32 words of a step to
 * 32-bit lanes, the residual lanes to their low byte, to double times the
 * scale (|scale| for residuals), to float (in float when the scale is one:
 * the same bits), -1 for the residual of a sample whose residual word is
 * negative; each point's largest |coordinate| taken as unsigned 16-bit
 * lanes (the residual word and the points without a sample zeroed first),
 * the camera byte the top byte of the point's 64 bits. */
__attribute__((target(C3D_AVX512_TARGET))) static void
decode_int_avx512(const unsigned char *q, size_t np, int be, double scale, double ascale, float *pt,
                  uint8_t *cam, long *max_raw)
{
    const __m512i low = _mm512_set4_epi32(0xff, -1, -1, -1);
    const __m512i xyz = _mm512_set1_epi64(0x0000ffffffffffffll);
    const __m512i swap = _mm512_set4_epi32(0x0e0f0c0d, 0x0a0b0809, 0x06070405, 0x02030001);
    const __m512d sc = _mm512_set_pd(ascale, scale, scale, scale, ascale, scale, scale, scale);
    const __m512 none = _mm512_set1_ps(-1.0f);
    /* a scale that is a float (as the file stores it): each word times it in
     * float is the same rounding of the same exact product (at most 40
     * significant bits) as in double */
    const __m512 fsc = _mm512_set4_ps((float)ascale, (float)scale, (float)scale, (float)scale);
    const int single = (double)(float)scale == scale;
    __m512i acc = _mm512_setzero_si512();
    size_t i;
    long m;
    for (i = 0; i < np; i += 8, q += 64) {
        unsigned k = np - i < 8 ? (unsigned)(np - i) : 8u;
        __m512i w, v[2];
        __m512 f[2];
        int h;
        if (k == 8)
            w = _mm512_loadu_si512((const void *)q);
        else
            w = _mm512_maskz_loadu_epi16((__mmask32)((1u << (4 * k)) - 1), q);
        if (be)
            w = _mm512_shuffle_epi8(w, swap);
        acc = _mm512_max_epu16(acc,
                               _mm512_and_si512(_mm512_andnot_si512(_mm512_srai_epi64(w, 63), xyz),
                                                _mm512_abs_epi16(w)));
        v[0] = _mm512_cvtepi16_epi32(_mm512_castsi512_si256(w));
        v[1] = _mm512_cvtepi16_epi32(_mm512_extracti64x4_epi64(w, 1));
        for (h = 0; h < 2; h++) {
            __mmask16 neg = _mm512_cmplt_epi32_mask(v[h], _mm512_setzero_si512()) & 0x8888;
            __m512i a = _mm512_and_si512(v[h], low);
            __m256 lo, hi;
            if (single) {
                f[h] = _mm512_mask_mov_ps(_mm512_mul_ps(_mm512_cvtepi32_ps(a), fsc), neg, none);
                continue;
            }
            lo = _mm512_cvtpd_ps(_mm512_mul_pd(_mm512_cvtepi32_pd(_mm512_castsi512_si256(a)), sc));
            hi = _mm512_cvtpd_ps(
                _mm512_mul_pd(_mm512_cvtepi32_pd(_mm512_extracti64x4_epi64(a, 1)), sc));
            f[h] = _mm512_mask_mov_ps(_mm512_insertf32x8(_mm512_castps256_ps512(lo), hi, 1), neg,
                                      none);
        }
        if (k == 8) {
            _mm512_storeu_ps(pt + 4 * i, f[0]);
            _mm512_storeu_ps(pt + 4 * i + 16, f[1]);
            _mm_storel_epi64((__m128i *)(void *)(cam + i),
                             _mm512_cvtepi64_epi8(_mm512_srli_epi64(w, 56)));
        } else {
            uint32_t st = (uint32_t)((1ull << (4 * k)) - 1);
            _mm512_mask_storeu_ps(pt + 4 * i, (__mmask16)st, f[0]);
            _mm512_mask_storeu_ps(pt + 4 * i + 16, (__mmask16)(st >> 16), f[1]);
            _mm512_mask_cvtepi64_storeu_epi8(cam + i, (__mmask8)((1u << k) - 1),
                                             _mm512_srli_epi64(w, 56));
        }
    }
    acc = _mm512_max_epu32(_mm512_cvtepu16_epi32(_mm512_castsi512_si256(acc)),
                           _mm512_cvtepu16_epi32(_mm512_extracti64x4_epi64(acc, 1)));
    m = (long)_mm512_reduce_max_epu32(acc);
    if (m > *max_raw)
        *max_raw = m;
}
#endif

/* The VAX F points in SSE2, the same bits as vax_f_fast: a point's four
 * words with their 16-bit halves swapped, the exponent 2 lower, zero where
 * the exponent is 0; a point with an exponent of 1 or 2 (IEEE subnormals)
 * by vax_f_fast. */
static void decode_vax_sse2(const unsigned char *q, size_t np, double ascale, float *pt,
                            uint8_t *cam)
{
    const __m128i ff = _mm_set1_epi32(0xff), three = _mm_set1_epi32(3);
    const __m128i two = _mm_set1_epi32(2 << 23), zero = _mm_setzero_si128();
    size_t i;
    for (i = 0; i < np; i++, q += 16) {
        __m128i w = _mm_loadu_si128((const __m128i *)(const void *)q), e, z;
        __m128 f;
        w = _mm_shufflehi_epi16(_mm_shufflelo_epi16(w, 0xb1), 0xb1);
        e = _mm_and_si128(_mm_srli_epi32(w, 23), ff);
        z = _mm_cmpeq_epi32(e, zero);
        if (_mm_movemask_epi8(_mm_andnot_si128(z, _mm_cmplt_epi32(e, three)))) {
            pt[4 * i] = vax_f_fast(q);
            pt[4 * i + 1] = vax_f_fast(q + 4);
            pt[4 * i + 2] = vax_f_fast(q + 8);
            float_residual(vax_f_fast(q + 12), ascale, &pt[4 * i + 3], &cam[i]);
            continue;
        }
        f = _mm_castsi128_ps(_mm_andnot_si128(z, _mm_sub_epi32(w, two)));
        _mm_storeu_ps(pt + 4 * i, f);
        float_residual(_mm_cvtss_f32(_mm_shuffle_ps(f, f, 0xff)), ascale, &pt[4 * i + 3], &cam[i]);
    }
}
#endif

/* The points of one frame: one loop per storage form, so the byte order
 * and the processor's float format are not decided per value. */
static void decode_points(gelos_c3d *c, const unsigned char *q, float *pt, uint8_t *cam, int proc,
                          int avx512, long *max_raw)
{
    size_t i, np = c->n_points;
    double ascale = fabs(c->point_scale);
    if (c->float_data && proc == GELOS_C3D_INTEL) {
        for (i = 0; i < np; i++, q += 16) {
            uint32_t u[4];
            float f[4];
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
            memcpy(f, q, 16);
            (void)u;
#else
            for (int k = 0; k < 4; k++)
                u[k] = load_u32le(q + 4 * k);
            memcpy(f, u, 16);
#endif
            pt[4 * i] = f[0];
            pt[4 * i + 1] = f[1];
            pt[4 * i + 2] = f[2];
            float_residual(f[3], ascale, &pt[4 * i + 3], &cam[i]);
        }
    } else if (c->float_data && proc == GELOS_C3D_MIPS) {
        for (i = 0; i < np; i++, q += 16) {
            float f[4];
            for (int k = 0; k < 4; k++) {
                uint32_t u = ((uint32_t)q[4 * k] << 24) | ((uint32_t)q[4 * k + 1] << 16) |
                             ((uint32_t)q[4 * k + 2] << 8) | q[4 * k + 3];
                memcpy(&f[k], &u, sizeof u);
            }
            pt[4 * i] = f[0];
            pt[4 * i + 1] = f[1];
            pt[4 * i + 2] = f[2];
            float_residual(f[3], ascale, &pt[4 * i + 3], &cam[i]);
        }
    } else if (c->float_data) {
#if C3D_SSE2
        decode_vax_sse2(q, np, ascale, pt, cam);
        return;
#endif
        for (i = 0; i < np; i++, q += 16) {
            pt[4 * i] = vax_f_fast(q);
            pt[4 * i + 1] = vax_f_fast(q + 4);
            pt[4 * i + 2] = vax_f_fast(q + 8);
            float_residual(vax_f_fast(q + 12), ascale, &pt[4 * i + 3], &cam[i]);
        }
    } else {
        int be = proc == GELOS_C3D_MIPS;
        double scale = c->point_scale;
        long mr = *max_raw;
#if C3D_AVX512
        if (mr >= 0 && avx512) {
            decode_int_avx512(q, np, be, scale, ascale, pt, cam, max_raw);
            return;
        }
#endif
        (void)avx512;
#if C3D_SSE2
        if (mr >= 0) {
            decode_int_sse2(q, np, be, scale, ascale, pt, cam, max_raw);
            return;
        }
#endif
        /* no branch per value: the signed word as (u ^ 0x8000) - 0x8000,
         * the largest coordinate of a sample with a residual by selects */
        for (i = 0; i < np; i++, q += 8) {
            unsigned u[4];
            long v[4], m;
            for (int k = 0; k < 4; k++) {
                u[k] = be ? (unsigned)((q[2 * k] << 8) | q[2 * k + 1])
                          : (unsigned)(q[2 * k] | (q[2 * k + 1] << 8));
                v[k] = (long)(u[k] ^ 0x8000u) - 0x8000;
            }
            pt[4 * i] = (float)(v[0] * scale);
            pt[4 * i + 1] = (float)(v[1] * scale);
            pt[4 * i + 2] = (float)(v[2] * scale);
            m = labs(v[0]) > labs(v[1]) ? labs(v[0]) : labs(v[1]);
            m = labs(v[2]) > m ? labs(v[2]) : m;
            mr = v[3] >= 0 && m > mr ? m : mr;
            cam[i] = (uint8_t)((u[3] >> 8) & 0xffu);
            pt[4 * i + 3] = v[3] < 0 ? -1.0f : (float)((double)(v[3] & 0xff) * ascale);
        }
        *max_raw = mr;
    }
}

/* The analog samples of one frame, a[k] = (raw - offset) * scale * gen
 * scale as before, with each sample's channel offset and scale looked up
 * in ko (the offsets of the frame's `total` samples, then their scales;
 * analog_consts), so the loops carry no channel count. */
static void decode_analog(const gelos_c3d *c, const unsigned char *restrict q, double *restrict a,
                          size_t total, int proc, const double *ko)
{
    const double *restrict off = ko, *restrict sc = ko + total;
    double g = c->analog_gen_scale;
    size_t k;
    if (c->float_data && proc == GELOS_C3D_INTEL) {
        for (k = 0; k < total; k++) {
            float f;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
            memcpy(&f, q + 4 * k, sizeof f);
#else
            f = get_f32(q + 4 * k, proc);
#endif
            a[k] = ((double)f - off[k]) * sc[k] * g;
        }
    } else if (c->float_data) {
        for (k = 0; k < total; k++)
            a[k] = ((double)get_f32(q + 4 * k, proc) - off[k]) * sc[k] * g;
    } else if (proc == GELOS_C3D_MIPS) {
        /* signed words as (u ^ 0x8000) - 0x8000, unsigned as they are */
        int flip = c->analog_unsigned ? 0 : 0x8000;
        for (k = 0; k < total; k++) {
            int u = (q[2 * k] << 8) | q[2 * k + 1];
            a[k] = ((double)((u ^ flip) - flip) - off[k]) * sc[k] * g;
        }
    } else {
        int flip = c->analog_unsigned ? 0 : 0x8000;
        k = 0;
#if C3D_SSE2
        /* two words a step, the same arithmetic */
        for (; k + 2 <= total; k += 2) {
            int32_t two;
            __m128i w;
            __m128d v;
            memcpy(&two, q + 2 * k, sizeof two);
            w = _mm_cvtsi32_si128(two);
            w = flip ? _mm_srai_epi32(_mm_unpacklo_epi16(w, w), 16)
                     : _mm_unpacklo_epi16(w, _mm_setzero_si128());
            v = _mm_sub_pd(_mm_cvtepi32_pd(w), _mm_loadu_pd(off + k));
            _mm_storeu_pd(a + k, _mm_mul_pd(_mm_mul_pd(v, _mm_loadu_pd(sc + k)), _mm_set1_pd(g)));
        }
#endif
        for (; k < total; k++) {
            int u = q[2 * k] | (q[2 * k + 1] << 8);
            a[k] = ((double)((u ^ flip) - flip) - off[k]) * sc[k] * g;
        }
    }
}

/* The offsets and scales of a frame's analog samples in their order (the
 * channels in turn), for decode_analog; NULL when out of memory. */
static double *analog_consts(const gelos_c3d *c, size_t total)
{
    double *ko = gelos_mallocarray(2 * total + 1, sizeof *ko);
    size_t k, ch = 0;
    if (!ko)
        return NULL;
    for (k = 0; k < total; k++) {
        ko[k] = c->analog_offset[ch];
        ko[total + k] = c->analog_scale[ch];
        if (++ch == c->n_analog)
            ch = 0;
    }
    return ko;
}

static void decode_frame(gelos_c3d *c, const unsigned char *buf, size_t frame, size_t total,
                         int proc, int avx512, const double *ko, long *max_raw)
{
    size_t np = c->n_points;
    decode_points(c, buf, c->points + frame * np * 4, c->cameras + frame * np, proc, avx512,
                  max_raw);
    if (ko)
        decode_analog(c, buf + np * (c->float_data ? 16 : 8), c->analog + frame * total, total,
                      proc, ko);
}

/* Frames are decoded from the source's memory when it is in memory, else
 * read about 256 KiB at a time into one buffer that stays in the cache
 * (a third of the kernel's time of larger reads into fresh memory); the
 * writer fills about 1 MiB of frames per fwrite. */
#define C3D_READ_CHUNK ((size_t)256 << 10)
#ifndef C3D_WRITE_CHUNK
#define C3D_WRITE_CHUNK ((size_t)1 << 20)
#endif

static gelos_status read_data(c3d_reader *r, uint64_t data_off, size_t total)
{
    gelos_c3d *c = r->c;
    size_t words, wsize = c->float_data ? 4 : 2, frame_bytes, n, f, n_vals, chunk;
    uint64_t avail;
    unsigned char *buf = NULL;
    double *ko = NULL;
    const unsigned char *mem = gelos_src_data(r->s);
    gelos_status st = GELOS_OK;
    int avx512 = C3D_HAS_AVX512();

    if (gelos_mul_overflow(c->n_points, 4, &words) || gelos_add_overflow(words, total, &words) ||
        gelos_mul_overflow(words, wsize, &frame_bytes))
        return rfail(r, GELOS_ERR_OVERFLOW, 2, "frame size of %zu points overflows", c->n_points);
    n = c->n_frames_declared;
    if (frame_bytes == 0 || n == 0) {
        /* Frames without points or analog samples hold nothing to read. */
        c->n_frames = 0;
        c->points = gelos_malloc(1);
        c->cameras = gelos_malloc(1);
        c->analog = gelos_malloc(1);
        if (!c->points || !c->cameras || !c->analog)
            return rnomem(r, data_off);
        return GELOS_OK;
    }
    avail = data_off < r->size ? (r->size - data_off) / frame_bytes : 0;
    if (avail == 0)
        return rfail(r, GELOS_ERR_TRUNCATED, data_off < r->size ? data_off : r->size,
                     "data section (block %llu): expected %zu frames of %zu bytes, the file "
                     "ends at byte %llu before the first is complete",
                     (unsigned long long)(data_off / C3D_BLOCK + 1), n, frame_bytes,
                     (unsigned long long)r->size);
    if (avail < n) {
        rwarn(r, data_off + avail * frame_bytes,
              "data section holds %llu complete frames, the parameters declare %zu; %llu "
              "frames read",
              (unsigned long long)avail, n, (unsigned long long)avail);
        n = (size_t)avail;
    }
    /* n * frame_bytes <= file size, so these products cannot overflow. */
    chunk = frame_bytes >= C3D_READ_CHUNK ? 1 : C3D_READ_CHUNK / frame_bytes;
    if (chunk > n)
        chunk = n;
    c->points = gelos_mallocarray(n * c->n_points * 4 + 1, sizeof *c->points);
    c->cameras = gelos_malloc(n * c->n_points + 1);
    n_vals = c->n_analog && c->analog_per_frame ? n * total : 0;
    c->analog = gelos_mallocarray(n_vals + 1, sizeof *c->analog);
    if (!mem)
        buf = gelos_malloc(chunk * frame_bytes);
    if (n_vals)
        ko = analog_consts(c, total);
    if (!c->points || !c->cameras || !c->analog || (!mem && !buf) || (n_vals && !ko)) {
        st = rnomem(r, data_off);
        goto done;
    }
    io_prefault(c->points, n * c->n_points * 4 * sizeof *c->points);
    io_prefault(c->analog, n_vals * sizeof *c->analog);
    for (f = 0; f < n; f += chunk) {
        size_t k = n - f < chunk ? n - f : chunk, j;
        uint64_t at = data_off + (uint64_t)f * frame_bytes;
        const unsigned char *src = mem ? mem + at : buf;
        if (!mem && (st = read_at(r, at, buf, k * frame_bytes, "frame")) != GELOS_OK)
            goto done;
        for (j = 0; j < k; j++)
            decode_frame(c, src + j * frame_bytes, f + j, total, r->proc, avx512, ko, &r->max_raw);
    }
    c->n_frames = n;
done:
    gelos_free(buf);
    gelos_free(ko);
    return st;
}

/* ---- the reader ---------------------------------------------------------- */

gelos_status gelos_c3d_read_src(gelos_src *s, gelos_c3d **out, gelos_diag *d)
{
    return gelos_c3d_read_src_opts(s, NULL, out, d);
}

/* The header block and the parameter section's 4-byte header: the C3D key,
 * the first parameter block, the processor type. Sets r->proc and the
 * header fields of r->c; *pb_off is the section's byte offset. */
static gelos_status read_headers(c3d_reader *r, unsigned char ph[4], uint64_t *pb_off)
{
    gelos_c3d *c = r->c;
    unsigned char hdr[C3D_BLOCK];
    gelos_status st;
    if ((st = read_at(r, 0, hdr, C3D_BLOCK, "header block")) != GELOS_OK)
        return st;
    if (hdr[1] != C3D_KEY)
        return rfail(r, GELOS_ERR_FORMAT, 1,
                     "header: expected the C3D key 0x50 in byte 2, "
                     "found 0x%02x (not a C3D file)",
                     hdr[1]);
    if (hdr[0] == 0)
        return rfail(r, GELOS_ERR_FORMAT, 0,
                     "header: expected the first parameter block "
                     "(>= 1) in byte 1, found 0");
    *pb_off = ((uint64_t)hdr[0] - 1u) * C3D_BLOCK;
    if ((st = read_at(r, *pb_off, ph, 4, "parameter block header")) != GELOS_OK)
        return st;
    if (ph[3] != GELOS_C3D_INTEL && ph[3] != GELOS_C3D_DEC && ph[3] != GELOS_C3D_MIPS)
        return rfail(r, GELOS_ERR_FORMAT, *pb_off,
                     "parameter block header: expected processor "
                     "type 84, 85 or 86, found %u",
                     ph[3]);
    r->proc = ph[3];
    c->processor = (gelos_c3d_processor)ph[3];
    c->param_blocks = ph[2];
    parse_header(r, hdr);
    return GELOS_OK;
}

/* The bytes of the parameter section to read: its declared blocks, cut at
 * the end of the file, or (0 declared) up to the data. Sets
 * r->declared_len. */
static uint64_t param_section_len(c3d_reader *r, const unsigned char ph[4], uint64_t pb_off)
{
    const gelos_c3d *c = r->c;
    uint64_t sec_len = (uint64_t)ph[2] * C3D_BLOCK;
    uint64_t ds = c->header.data_start ? ((uint64_t)c->header.data_start - 1) * C3D_BLOCK : 0;
    if (sec_len == 0) {
        sec_len = ds > pb_off ? ds - pb_off : C3D_BLOCK;
        rwarn(r, pb_off + 2, "parameter block header: 0 parameter blocks; read up to %llu",
              (unsigned long long)(pb_off + sec_len));
    }
    if (sec_len > r->size - pb_off) {
        rwarn(r, r->size, "parameter section: %llu bytes declared, the file ends after %llu",
              (unsigned long long)sec_len, (unsigned long long)(r->size - pb_off));
        sec_len = r->size - pb_off;
    }
    r->declared_len = (size_t)sec_len;
    /* Writers that miscount the blocks (a '3-block' section whose
     * parameters run on to block 7) are read as btk reads them: the
     * records may continue up to the data section, and the blocks
     * actually used count. */
    if (ds > pb_off + sec_len) {
        uint64_t ext = (ds < r->size ? ds : r->size) - pb_off;
        if (ext > sec_len && ext <= (uint64_t)SIZE_MAX)
            sec_len = ext;
    }
    return sec_len;
}

/* The parameter section as read, warned about: no parameters, records
 * past the declared blocks. */
static void check_params(c3d_reader *r, const unsigned char ph[4], uint64_t pb_off)
{
    if (r->c->n_groups == 0)
        rwarn(r, pb_off + 4, "no parameters; counts, scale and rate from the header");
    if (r->used_end > r->declared_len)
        rwarn(r, pb_off + 2,
              "parameter section header: %u blocks declared, the parameters "
              "run on to block %llu (byte %llu); read as %llu blocks",
              ph[2], (unsigned long long)((pb_off + r->used_end - 1) / C3D_BLOCK + 1),
              (unsigned long long)(pb_off + r->used_end),
              (unsigned long long)((r->used_end + C3D_BLOCK - 1) / C3D_BLOCK));
}

/* The parameter section's extent recorded; a DATA_START inside it or on
 * the header warned about. */
static void check_data_start(c3d_reader *r, uint64_t pb_off, uint64_t data_off)
{
    gelos_c3d *c = r->c;
    size_t used = r->used_end > r->declared_len ? r->used_end : r->declared_len;
    c->param_offset = pb_off;
    c->param_end = pb_off + used;
    if (data_off < pb_off + used && data_off + C3D_BLOCK > pb_off)
        rwarn(r, data_off, "DATA_START block %llu lies inside the parameter section",
              (unsigned long long)(data_off / C3D_BLOCK + 1));
    else if (data_off < C3D_BLOCK)
        rwarn(r, data_off, "DATA_START block 1 is the header");
}

/* POINT:UNITS, the point labels and descriptions, the events. */
static gelos_status read_names(c3d_reader *r)
{
    gelos_c3d *c = r->c;
    const gelos_c3d_param *u = cfind(c, "POINT", "UNITS");
    char buf[64];
    gelos_status st;
    if (u && gelos_c3d_param_str(u, 0, buf, sizeof buf) == 0 &&
        !(c->point_units = gelos_strdup(buf)))
        return rnomem(r, u->offset);
    if ((st = collect_strings(r, "POINT", "LABELS", c->n_points, &c->point_labels)) != GELOS_OK ||
        (st = collect_strings(r, "POINT", "DESCRIPTIONS", c->n_points, &c->point_descriptions)) !=
            GELOS_OK)
        return st;
    return read_events(r);
}

gelos_status gelos_c3d_read_src_opts(gelos_src *s, const gelos_c3d_read_opts *o, gelos_c3d **out,
                                     gelos_diag *d)
{
    c3d_reader r;
    unsigned char ph[4];
    unsigned char *sec = NULL;
    uint64_t pb_off = 0, sec_len, data_off = 0;
    size_t total = 0;
    gelos_status st;
    gelos_c3d *c;

    if (out)
        *out = NULL;
    memset(&r, 0, sizeof r);
    r.s = s;
    r.d = d;
    r.o = o;
    r.name = s ? gelos_src_name(s) : "<c3d>";
    if (!s || !out)
        return gelos_diag_set(d, GELOS_ERR_INVALID, r.name, 0, 0, -1,
                              "gelos_c3d_read_src: NULL argument");
    r.size = gelos_src_size(s);
    c = gelos_calloc(1, sizeof *c);
    if (!c)
        return rnomem(&r, 0);
    r.c = c;
    if (!(c->name = gelos_strdup(r.name))) {
        gelos_free(c);
        return rnomem(&r, 0);
    }
    if ((st = read_headers(&r, ph, &pb_off)) != GELOS_OK)
        goto fail;
    sec_len = param_section_len(&r, ph, pb_off);
    sec = gelos_malloc((size_t)sec_len);
    if (!sec) {
        st = rnomem(&r, pb_off);
        goto fail;
    }
    if ((st = read_at(&r, pb_off, sec, (size_t)sec_len, "parameter section")) != GELOS_OK ||
        (st = parse_params(&r, sec, (size_t)sec_len, pb_off)) != GELOS_OK)
        goto fail;
    check_params(&r, ph, pb_off);
    if ((st = reconcile(&r, &data_off, &total)) != GELOS_OK)
        goto fail;
    check_data_start(&r, pb_off, data_off);
    settle_scale_sign(&r, data_off, total);
    if ((st = read_analog_params(&r)) != GELOS_OK ||
        (st = read_data(&r, data_off, total)) != GELOS_OK)
        goto fail;
    settle_scale_size(&r);
    if ((st = read_names(&r)) != GELOS_OK)
        goto fail;
    gelos_free(sec);
    *out = c;
    return GELOS_OK;
fail:
    gelos_free(sec);
    /* String arrays, when present, always hold their full count. */
    gelos_c3d_free(c);
    return st;
}

gelos_status gelos_c3d_read_path(const char *path, gelos_c3d **out, gelos_diag *d)
{
    return gelos_c3d_read_path_opts(path, NULL, out, d);
}

gelos_status gelos_c3d_read_path_opts(const char *path, const gelos_c3d_read_opts *o,
                                      gelos_c3d **out, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    if (out)
        *out = NULL;
    /* Read through the source: the frames come about 1 MiB at a time
     * straight into one buffer that stays in the cache, which is faster
     * than reading the whole file into fresh memory first. */
    if ((st = gelos_src_open_path(&s, path, d)) != GELOS_OK)
        return st;
    st = gelos_c3d_read_src_opts(s, o, out, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_c3d_read_file(FILE *f, const char *name, gelos_c3d **out, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    if (out)
        *out = NULL;
    if ((st = gelos_src_open_file(&s, f, name, d)) != GELOS_OK)
        return st;
    st = gelos_c3d_read_src(s, out, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_c3d_read_mem(const void *data, size_t n, const char *name, gelos_c3d **out,
                                gelos_diag *d)
{
    return gelos_c3d_read_mem_opts(data, n, name, NULL, out, d);
}

gelos_status gelos_c3d_read_mem_opts(const void *data, size_t n, const char *name,
                                     const gelos_c3d_read_opts *o, gelos_c3d **out, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    if (out)
        *out = NULL;
    if ((st = gelos_src_open_mem(&s, data, n, name, d)) != GELOS_OK)
        return st;
    st = gelos_c3d_read_src_opts(s, o, out, d);
    gelos_src_close(s);
    return st;
}

/* ---- to a take ----------------------------------------------------------- */

/* Analog channels of the GELOS scheme (see the top of this file). */
static const char *const head_labels[8] = {"GELOS_HEAD_VALID", "GELOS_HEAD_TX", "GELOS_HEAD_TY",
                                           "GELOS_HEAD_TZ",    "GELOS_HEAD_QW", "GELOS_HEAD_QX",
                                           "GELOS_HEAD_QY",    "GELOS_HEAD_QZ"};

/* Millimetres per unit of POINT:UNITS, 0 when unknown. */
static double units_to_mm(const char *u)
{
    if (ascii_ieq(u, "mm"))
        return 1.0;
    if (ascii_ieq(u, "m"))
        return 1000.0;
    if (ascii_ieq(u, "cm"))
        return 10.0;
    if (ascii_ieq(u, "dm"))
        return 100.0;
    if (ascii_ieq(u, "in") || ascii_ieq(u, "inch") || ascii_ieq(u, "inches"))
        return 25.4;
    return 0.0;
}

static long analog_channel(const gelos_c3d *c, const char *label)
{
    size_t i;
    if (!c->analog_labels)
        return -1;
    for (i = 0; i < c->n_analog; i++)
        if (strcmp(c->analog_labels[i], label) == 0)
            return (long)i;
    return -1;
}

static double analog_at(const gelos_c3d *c, size_t frame, long ch)
{
    /* Sample 0 of the frame: gelos writes one sample per frame. */
    return c->analog[frame * c->n_analog * c->analog_per_frame + (size_t)ch];
}

/* Concatenated bytes of GELOS:TEXT, TEXT2, ... into *out (NULL when none). */
static gelos_status gelos_text(const gelos_c3d *c, unsigned char **out, size_t *len)
{
    size_t total = 0, k, at = 0;
    unsigned char *b;
    *out = NULL;
    *len = 0;
    for (k = 1;; k++) {
        char nm[32];
        const gelos_c3d_param *p;
        if (k == 1)
            snprintf(nm, sizeof nm, "TEXT");
        else
            snprintf(nm, sizeof nm, "TEXT%zu", k);
        p = cfind(c, "GELOS", nm);
        if (!p || (p->type != GELOS_C3D_BYTE && p->type != GELOS_C3D_CHAR))
            break;
        total += p->n_elems;
    }
    if (!total)
        return GELOS_OK;
    b = gelos_malloc(total + 1);
    if (!b)
        return GELOS_ERR_NOMEM;
    for (k = 1; at < total; k++) {
        char nm[32];
        const gelos_c3d_param *p;
        if (k == 1)
            snprintf(nm, sizeof nm, "TEXT");
        else
            snprintf(nm, sizeof nm, "TEXT%zu", k);
        p = cfind(c, "GELOS", nm);
        memcpy(b + at, p->data, p->n_elems);
        at += p->n_elems;
    }
    b[total] = '\0'; /* the last string always ends */
    *out = b;
    *len = total;
    return GELOS_OK;
}

/* Next NUL-terminated string of the text at *pos, or NULL at the end. */
static const char *text_next(const unsigned char *t, size_t len, size_t *pos)
{
    const char *s;
    if (*pos >= len)
        return NULL;
    s = (const char *)t + *pos;
    *pos += strlen(s) + 1;
    return s;
}

/* The GELOS text holds what text_addg wrote: a plain decimal with '.'. */
static int parse_double(const char *s, double *out)
{
    return gelos_span_to_double(gelos_span_cstr(s), out) == 0;
}

static gelos_status restore_text(const gelos_c3d *c, gelos_take *t, const unsigned char *txt,
                                 size_t len, uint64_t off, gelos_diag *d)
{
    size_t pos = 0;
    const char *tag;
    const char *name = c->name ? c->name : "<c3d>";
    gelos_status st = GELOS_OK;
    /* Events in the text replace those of the EVENT group. */
    while ((tag = text_next(txt, len, &pos)) && *tag) {
        const char *v1 = text_next(txt, len, &pos);
        if (!v1)
            break;
        if (strcmp(tag, "name") == 0)
            st = gelos_take_set_str(&t->name, v1);
        else if (strcmp(tag, "session") == 0)
            st = gelos_take_set_str(&t->session, v1);
        else if (strcmp(tag, "audio") == 0)
            st = gelos_take_set_str(&t->audio_path, v1);
        else if (strcmp(tag, "rate") == 0) {
            double r;
            if (parse_double(v1, &r) && r > 0 && isfinite(r))
                t->rate = r;
        } else if (strcmp(tag, "start") == 0) {
            double s0;
            if (parse_double(v1, &s0) && isfinite(s0))
                t->start_time = s0;
        } else if (strcmp(tag, "coords") == 0)
            t->coords = strcmp(v1, "head") == 0 ? GELOS_COORDS_HEAD : GELOS_COORDS_LAB;
        else if (strcmp(tag, "neutral") == 0) {
            double nf;
            if (parse_double(v1, &nf) && nf >= -1 && nf < (double)t->n_frames)
                t->neutral_frame = (long)nf;
        } else if (strcmp(tag, "meta") == 0) {
            const char *v2 = text_next(txt, len, &pos);
            if (!v2)
                break;
            st = gelos_take_set_meta(t, v1, v2);
        } else if (strcmp(tag, "event") == 0) {
            const char *ctx = text_next(txt, len, &pos);
            const char *tm = ctx ? text_next(txt, len, &pos) : NULL;
            const char *du = tm ? text_next(txt, len, &pos) : NULL;
            double et, ed;
            if (!du)
                break;
            if (!parse_double(tm, &et) || !parse_double(du, &ed)) {
                gelos_diag_warn(d, "%s: byte %llu: GELOS:TEXT: event \"%s\" has a bad time", name,
                                (unsigned long long)off, v1);
                continue;
            }
            st = gelos_take_add_event(t, v1, ctx, et, ed);
        } else {
            gelos_diag_warn(d,
                            "%s: byte %llu: GELOS:TEXT: unknown entry \"%s\"; the rest is "
                            "ignored",
                            name, (unsigned long long)off, tag);
            break;
        }
        if (st != GELOS_OK)
            return st;
    }
    return GELOS_OK;
}

static void free_take_events(gelos_take *t)
{
    size_t i;
    for (i = 0; i < t->n_events; i++) {
        gelos_free(t->events[i].label);
        gelos_free(t->events[i].context);
    }
    gelos_free(t->events);
    t->events = NULL;
    t->n_events = 0;
}

static int text_has_events(const unsigned char *txt, size_t len)
{
    size_t pos = 0;
    const char *tag;
    while ((tag = text_next(txt, len, &pos)) && *tag) {
        if (strcmp(tag, "event") == 0)
            return 1;
        /* skip the values of the known tags */
        if (!text_next(txt, len, &pos))
            return 0;
        if (strcmp(tag, "meta") == 0 && !text_next(txt, len, &pos))
            return 0;
    }
    return 0;
}

/* An open-addressing set of marker names (indices into names), so making
 * names unique stays linear for 65535 markers. */
typedef struct name_set {
    size_t *slot; /* index + 1, 0 = empty */
    size_t mask;
    char **names;
} name_set;

static size_t name_hash(const char *s)
{
    size_t h = 1469598103934665603ull & SIZE_MAX;
    for (; *s; s++)
        h = (h ^ (unsigned char)*s) * (size_t)1099511628211ull;
    return h;
}

static int name_set_has(const name_set *ns, const char *s)
{
    size_t i = name_hash(s) & ns->mask;
    for (; ns->slot[i]; i = (i + 1) & ns->mask)
        if (strcmp(ns->names[ns->slot[i] - 1], s) == 0)
            return 1;
    return 0;
}

static void name_set_add(name_set *ns, size_t idx)
{
    size_t i = name_hash(ns->names[idx]) & ns->mask;
    while (ns->slot[i])
        i = (i + 1) & ns->mask;
    ns->slot[i] = idx + 1;
}

/* Name of marker i: its label, or "M<i+1>" when empty; duplicates get
 * "_2", "_3", ... */
static gelos_status set_marker_names(const gelos_c3d *c, gelos_take *t, gelos_diag *d)
{
    size_t i, cap = 16;
    const char *nm = c->name ? c->name : "<c3d>";
    name_set ns;
    while (cap < 2 * t->n_markers)
        cap *= 2;
    ns.slot = gelos_calloc(cap, sizeof *ns.slot);
    ns.mask = cap - 1;
    ns.names = t->marker_names;
    if (!ns.slot)
        return GELOS_ERR_NOMEM;
    for (i = 0; i < t->n_markers; i++) {
        const char *lab = c->point_labels ? c->point_labels[i] : "";
        char *s;
        unsigned k = 2;
        if (lab[0])
            s = gelos_strdup(lab);
        else
            s = gelos_asprintf("M%03zu", i + 1);
        while (s && name_set_has(&ns, s)) {
            gelos_free(s);
            s = lab[0] ? gelos_asprintf("%s_%u", lab, k) : gelos_asprintf("M%03zu_%u", i + 1, k);
            k++;
        }
        if (!s) {
            gelos_free(ns.slot);
            return GELOS_ERR_NOMEM;
        }
        if (k > 2)
            gelos_diag_warn(d, "%s: marker label \"%s\" used twice; renamed \"%s\"", nm, lab, s);
        t->marker_names[i] = s;
        name_set_add(&ns, i);
    }
    gelos_free(ns.slot);
    return GELOS_OK;
}

/* Millimetres per unit of the points, warned about when unknown. */
static double take_unit(const gelos_c3d *c, const char *nm, gelos_diag *d)
{
    double unit;
    if (!c->point_units) {
        gelos_diag_warn(d, "%s: no POINT:UNITS; coordinates kept as stored (taken as mm)", nm);
        return 1.0;
    }
    unit = units_to_mm(c->point_units);
    if (unit == 0.0) {
        gelos_diag_warn(d, "%s: POINT:UNITS \"%s\" unknown; coordinates kept as stored", nm,
                        c->point_units);
        unit = 1.0;
    }
    return unit;
}

/* The analog channels of the GELOS scheme: the head's 8 (*with_head when
 * all are there) and the sample flags' (*flag_ch, owned by the caller,
 * *nflag_ch = 0 unless all are there). GELOS_ERR_NOMEM. */
static gelos_status gelos_channels(const gelos_c3d *c, long head_ch[8], int *with_head,
                                   long **flag_ch, size_t *nflag_ch)
{
    int all = 1;
    size_t i;
    if (!c->n_analog || !c->analog_per_frame)
        return GELOS_OK;
    for (i = 0; i < 8; i++)
        all &= (head_ch[i] = analog_channel(c, head_labels[i])) >= 0;
    *with_head = all;
    *nflag_ch = (c->n_points + 2) / 3;
    *flag_ch = gelos_mallocarray(*nflag_ch + 1, sizeof **flag_ch);
    if (!*flag_ch)
        return GELOS_ERR_NOMEM;
    for (i = 0; i < *nflag_ch; i++) {
        char lab[48];
        snprintf(lab, sizeof lab, "GELOS_FLAGS_%zu", i);
        if (((*flag_ch)[i] = analog_channel(c, lab)) < 0) {
            *nflag_ch = 0;
            break;
        }
    }
    return GELOS_OK;
}

/* The points (in mm, with their flags when the file has them) and the head
 * pose into the take allocated for them. */
static void take_samples(const gelos_c3d *c, gelos_take *t, double unit, const long *flag_ch,
                         size_t nflag_ch, const long head_ch[8], int with_head)
{
    size_t f, i;
    for (f = 0; f < c->n_frames; f++) {
        for (i = 0; i < c->n_points; i++) {
            const float *p = c->points + (f * c->n_points + i) * 4;
            unsigned fl = GELOS_SAMPLE_OBSERVED;
            double v[3];
            if (nflag_ch) {
                double pk = analog_at(c, f, flag_ch[i / 3]);
                uint32_t bits = pk >= 0 && pk < 16777216.0 ? (uint32_t)pk : 0;
                fl = (bits >> (8 * (i % 3))) & 0xffu;
            }
            if (p[3] < 0 || !isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2])) {
                gelos_take_clear_sample(t, f, i);
                if (nflag_ch)
                    t->flags[f * t->n_markers + i] = (uint8_t)fl;
                continue;
            }
            v[0] = p[0] * unit;
            v[1] = p[1] * unit;
            v[2] = p[2] * unit;
            gelos_take_set_sample(t, f, i, v, fl);
        }
        if (with_head && analog_at(c, f, head_ch[0]) > 0.5) {
            double q[4], pos[3];
            for (i = 0; i < 3; i++)
                pos[i] = analog_at(c, f, head_ch[1 + i]);
            for (i = 0; i < 4; i++)
                q[i] = analog_at(c, f, head_ch[4 + i]);
            gelos_take_set_head(t, f, q, pos);
        }
    }
}

/* The events of the EVENT group, else of the header, into the take. */
static gelos_status take_events(const gelos_c3d *c, gelos_take *t)
{
    size_t i;
    gelos_status st;
    free_take_events(t);
    if (c->n_events) {
        for (i = 0; i < c->n_events; i++) {
            const gelos_c3d_event *e = &c->events[i];
            st = gelos_take_add_event(t, e->label, e->context, e->time - t->start_time, 0.0);
            if (st != GELOS_OK)
                return st;
        }
        return GELOS_OK;
    }
    for (i = 0; i < c->header.n_events; i++) {
        char lab[5];
        size_t n = 4;
        memcpy(lab, c->header.event_labels[i], 5);
        while (n > 0 && (lab[n - 1] == ' ' || lab[n - 1] == '\0'))
            lab[--n] = '\0';
        st =
            gelos_take_add_event(t, lab, "", (double)c->header.event_times[i] - t->start_time, 0.0);
        if (st != GELOS_OK)
            return st;
    }
    return GELOS_OK;
}

gelos_status gelos_c3d_to_take(const gelos_c3d *c, gelos_take *t, gelos_diag *d)
{
    const char *nm = c && c->name ? c->name : "<c3d>";
    const gelos_c3d_param *rate_p, *ver;
    unsigned char *txt = NULL;
    size_t txt_len = 0, nflag_ch = 0;
    long head_ch[8] = {0};
    long *flag_ch = NULL;
    int with_head = 0;
    double unit;
    gelos_status st;

    if (!c || !t)
        return gelos_diag_set(d, GELOS_ERR_INVALID, nm, 0, 0, -1,
                              "gelos_c3d_to_take: NULL argument");
    memset(t, 0, sizeof *t);
    rate_p = cfind(c, "POINT", "RATE");
    if (!(c->point_rate > 0) || !isfinite(c->point_rate))
        return gelos_diag_set(d, GELOS_ERR_FORMAT, nm, 0, 0, (long long)param_off(rate_p, 20),
                              "POINT:RATE: expected a positive frame rate, found %g",
                              c->point_rate);
    unit = take_unit(c, nm, d);
    ver = cfind(c, "GELOS", "VERSION");
    if (ver && ((st = gelos_text(c, &txt, &txt_len)) != GELOS_OK ||
                (st = gelos_channels(c, head_ch, &with_head, &flag_ch, &nflag_ch)) != GELOS_OK))
        goto nomem;
    st = gelos_take_alloc(t, c->n_frames, c->n_points, with_head);
    if (st != GELOS_OK)
        goto fail;
    t->rate = c->point_rate;
    t->start_time = ((double)c->first_frame - 1.0) / c->point_rate;
    if ((st = set_marker_names(c, t, d)) != GELOS_OK)
        goto fail;
    take_samples(c, t, unit, flag_ch, nflag_ch, head_ch, with_head);
    if (c->name && c->name[0] != '<') {
        /* A plain file's take is named after the file: "dir/s1_u003.c3d" ->
         * "s1_u003"; the GELOS group, when present, overrides it. */
        const char *base = strrchr(c->name, '/'), *dot;
        base = base ? base + 1 : c->name;
        dot = strrchr(base, '.');
        t->name = gelos_strndup(base, dot && dot != base ? (size_t)(dot - base) : strlen(base));
        if (!t->name)
            goto nomem;
    }
    if (txt && (st = restore_text(c, t, txt, txt_len, ver->offset, d)) != GELOS_OK)
        goto fail;
    if ((!txt || !text_has_events(txt, txt_len)) && (st = take_events(c, t)) != GELOS_OK)
        goto fail;
    gelos_free(txt);
    gelos_free(flag_ch);
    return GELOS_OK;
nomem:
    st = GELOS_ERR_NOMEM;
fail:
    gelos_free(txt);
    gelos_free(flag_ch);
    gelos_take_free(t);
    if (st == GELOS_ERR_NOMEM)
        return gelos_diag_set(d, st, nm, 0, 0, -1, "out of memory converting C3D to a take");
    return gelos_diag_set(d, st, nm, 0, 0, -1, "converting C3D to a take: %s",
                          gelos_status_str(st));
}

gelos_status gelos_c3d_load_take(const char *path, gelos_take *t, gelos_diag *d)
{
    return gelos_c3d_load_take_opts(path, NULL, t, d);
}

gelos_status gelos_c3d_load_take_opts(const char *path, const gelos_c3d_read_opts *o, gelos_take *t,
                                      gelos_diag *d)
{
    gelos_c3d *c = NULL;
    gelos_status st = gelos_c3d_read_path_opts(path, o, &c, d);
    if (st != GELOS_OK) {
        if (t)
            memset(t, 0, sizeof *t);
        return st;
    }
    st = gelos_c3d_to_take(c, t, d);
    if (st != GELOS_OK && d)
        snprintf(d->path, sizeof d->path, "%s", path);
    gelos_c3d_free(c);
    return st;
}

/* ---- writer -------------------------------------------------------------- */

typedef struct wbuf {
    unsigned char *b;
    size_t len, cap;
    int nomem;
} wbuf;

static void wb_put(wbuf *w, const void *p, size_t n)
{
    if (w->nomem)
        return;
    if (n > w->cap - w->len) {
        size_t nc = w->cap ? w->cap : 1024;
        unsigned char *nb;
        while (nc - w->len < n) {
            if (nc > SIZE_MAX / 2) {
                w->nomem = 1;
                return;
            }
            nc *= 2;
        }
        nb = gelos_reallocarray(w->b, nc, 1);
        if (!nb) {
            w->nomem = 1;
            return;
        }
        w->b = nb;
        w->cap = nc;
    }
    memcpy(w->b + w->len, p, n);
    w->len += n;
}

static void wb_byte(wbuf *w, unsigned v)
{
    unsigned char c = (unsigned char)v;
    wb_put(w, &c, 1);
}

/* Parameter-section builder: records, each 'next' patched when the following
 * one starts. */
typedef struct psec {
    wbuf w;
    size_t last_next; /* position of the previous record's 'next' word, 0 = none */
    int too_big;      /* a record longer than an int16 'next' can span */
} psec;

static void ps_begin_record(psec *p, int nchars, int id, const char *name)
{
    size_t n = strlen(name);
    unsigned char z[2] = {0, 0};
    if (p->last_next) {
        size_t delta = p->w.len - p->last_next;
        if (delta > C3D_MAX_RECORD)
            p->too_big = 1;
        else if (!p->w.nomem)
            put_u16le(p->w.b + p->last_next, (unsigned)delta);
    }
    wb_byte(&p->w, (unsigned)(int8_t)nchars & 0xffu);
    wb_byte(&p->w, (unsigned)(id & 0xff));
    wb_put(&p->w, name, n);
    p->last_next = p->w.len;
    wb_put(&p->w, z, 2);
}

static void ps_desc(psec *p, const char *desc)
{
    size_t n = strlen(desc);
    if (n > 255)
        n = 255;
    wb_byte(&p->w, (unsigned)n);
    wb_put(&p->w, desc, n);
}

static void ps_group(psec *p, const char *name, int id, const char *desc)
{
    ps_begin_record(p, (int)strlen(name), -id, name);
    ps_desc(p, desc);
}

/* `data` is already in file order (little-endian), n_elems * |type| bytes. */
static void ps_param(psec *p, int gid, const char *name, int type, size_t nd, const size_t *dims,
                     const void *data, size_t bytes, const char *desc)
{
    size_t i;
    ps_begin_record(p, (int)strlen(name), gid, name);
    wb_byte(&p->w, (unsigned)(int8_t)type & 0xffu);
    wb_byte(&p->w, (unsigned)nd);
    for (i = 0; i < nd; i++)
        wb_byte(&p->w, (unsigned)dims[i]);
    wb_put(&p->w, data, bytes);
    ps_desc(p, desc);
}

static void ps_int16(psec *p, int gid, const char *name, unsigned v, const char *desc)
{
    unsigned char b[2];
    put_u16le(b, v);
    ps_param(p, gid, name, GELOS_C3D_INT16, 0, NULL, b, 2, desc);
}

static void ps_int16v(psec *p, int gid, const char *name, const unsigned *v, size_t n,
                      const char *desc)
{
    unsigned char b[2 * 255];
    size_t i;
    for (i = 0; i < n; i++)
        put_u16le(b + 2 * i, v[i]);
    ps_param(p, gid, name, GELOS_C3D_INT16, 1, &n, b, 2 * n, desc);
}

static void ps_float(psec *p, int gid, const char *name, float v, const char *desc)
{
    unsigned char b[4];
    put_f32le(b, v);
    ps_param(p, gid, name, GELOS_C3D_FLOAT, 0, NULL, b, 4, desc);
}

static void ps_str(psec *p, int gid, const char *name, const char *s, const char *desc)
{
    size_t n = strlen(s);
    ps_param(p, gid, name, GELOS_C3D_CHAR, 1, &n, s, n, desc);
}

/* Strings as BASE, BASE2, ...: CHAR [len, count], padded with blanks. */
static gelos_status ps_strings(psec *p, int gid, const char *base, const char *const *v, size_t n,
                               const char *desc)
{
    size_t len = 1, i, per, at = 0, k = 1;
    unsigned char *blk;
    for (i = 0; i < n; i++) {
        size_t l = strlen(v[i]);
        if (l > C3D_MAX_LABEL)
            return GELOS_ERR_RANGE;
        if (l > len)
            len = l;
    }
    per = (C3D_MAX_RECORD - 600) / len;
    if (per > 255)
        per = 255;
    blk = gelos_malloc(len * per);
    if (!blk)
        return GELOS_ERR_NOMEM;
    do {
        size_t cnt = n - at < per ? n - at : per, dims[2];
        char nm[64];
        memset(blk, ' ', len * per);
        for (i = 0; i < cnt; i++)
            memcpy(blk + i * len, v[at + i], strlen(v[at + i]));
        if (k == 1)
            snprintf(nm, sizeof nm, "%s", base);
        else
            snprintf(nm, sizeof nm, "%s%zu", base, k);
        dims[0] = len;
        dims[1] = cnt;
        ps_param(p, gid, nm, GELOS_C3D_CHAR, 2, dims, blk, len * cnt, desc);
        at += cnt;
        k++;
    } while (at < n);
    gelos_free(blk);
    return GELOS_OK;
}

static void ps_floats(psec *p, int gid, const char *name, size_t nd, const size_t *dims,
                      const float *v, size_t n, const char *desc)
{
    unsigned char *b = gelos_mallocarray(n ? n : 1, 4);
    size_t i;
    if (!b) {
        p->w.nomem = 1;
        return;
    }
    for (i = 0; i < n; i++)
        put_f32le(b + 4 * i, v[i]);
    ps_param(p, gid, name, GELOS_C3D_FLOAT, nd, dims, b, 4 * n, desc);
    gelos_free(b);
}

/* The GELOS text (see the top of this file). */
static void text_add(wbuf *w, const char *s)
{
    wb_put(w, s ? s : "", strlen(s ? s : "") + 1);
}

static void text_addg(wbuf *w, double v)
{
    char b[GELOS_FMT_DOUBLE_MAX];
    gelos_fmt_double_g(b, sizeof b, v, 17);
    text_add(w, b);
}

static void build_text(wbuf *w, const gelos_take *t)
{
    size_t i;
    char b[64];
    text_add(w, "name");
    text_add(w, t->name ? t->name : "");
    text_add(w, "session");
    text_add(w, t->session ? t->session : "");
    if (t->audio_path) {
        text_add(w, "audio");
        text_add(w, t->audio_path);
    }
    text_add(w, "rate");
    text_addg(w, t->rate);
    text_add(w, "start");
    text_addg(w, t->start_time);
    text_add(w, "coords");
    text_add(w, t->coords == GELOS_COORDS_HEAD ? "head" : "lab");
    text_add(w, "neutral");
    snprintf(b, sizeof b, "%ld", t->neutral_frame);
    text_add(w, b);
    for (i = 0; i < t->n_meta; i++) {
        text_add(w, "meta");
        text_add(w, t->meta[i].key);
        text_add(w, t->meta[i].value);
    }
    for (i = 0; i < t->n_events; i++) {
        text_add(w, "event");
        text_add(w, t->events[i].label);
        text_add(w, t->events[i].context);
        text_addg(w, t->events[i].time);
        text_addg(w, t->events[i].duration);
    }
}

/* Whether a sample's flags say more than its mask: 256 samples at a time
 * without an exit, so the compiler vectorises the inner loop (a test and
 * branch per sample was a sixth of the writer's time). */
static int take_needs_flags(const gelos_take *t)
{
    size_t i, k, m, n = t->n_frames * t->n_markers;
    for (i = 0; i < n; i += m) {
        uint8_t acc = 0;
        m = n - i < 256 ? n - i : 256;
        for (k = 0; k < m; k++)
            acc |= (uint8_t)(t->flags[i + k] ^ (t->mask[i + k] ? GELOS_SAMPLE_OBSERVED : 0));
        if (acc)
            return 1;
    }
    return 0;
}

enum { G_POINT = 1, G_ANALOG, G_FORCE, G_TRIAL, G_EVENT, G_MANUF, G_GELOS };

static gelos_status werr(gelos_diag *d, gelos_status st)
{
    if (st == GELOS_ERR_NOMEM)
        return gelos_diag_set(d, st, "", 0, 0, -1, "out of memory writing C3D");
    return gelos_diag_set(d, st, "", 0, 0, -1,
                          "writing C3D: a label is longer than 255 characters");
}

static gelos_status ps_events(psec *ps, const gelos_take *t, size_t n_ev)
{
    const char **lab = gelos_calloc(n_ev + 1, sizeof *lab);
    const char **ctx = gelos_calloc(n_ev + 1, sizeof *ctx);
    const char **emp = gelos_calloc(n_ev + 1, sizeof *emp);
    float *tv = gelos_mallocarray(2 * n_ev + 1, sizeof *tv);
    unsigned iv[255];
    gelos_status st = GELOS_ERR_NOMEM;
    size_t i, dims[2];
    if (!lab || !ctx || !emp || !tv)
        goto done;
    for (i = 0; i < n_ev; i++) {
        lab[i] = t->events[i].label ? t->events[i].label : "";
        ctx[i] = t->events[i].context ? t->events[i].context : "";
        emp[i] = "";
        tv[2 * i] = 0.0f;
        tv[2 * i + 1] = (float)(t->start_time + t->events[i].time);
        iv[i] = 0;
    }
    if ((st = ps_strings(ps, G_EVENT, "CONTEXTS", ctx, n_ev, "")) != GELOS_OK ||
        (st = ps_strings(ps, G_EVENT, "LABELS", lab, n_ev, "")) != GELOS_OK ||
        (st = ps_strings(ps, G_EVENT, "DESCRIPTIONS", emp, n_ev, "")) != GELOS_OK)
        goto done;
    dims[0] = 2;
    dims[1] = n_ev;
    ps_floats(ps, G_EVENT, "TIMES", 2, dims, tv, 2 * n_ev, "Minutes, seconds from the start");
    ps_int16v(ps, G_EVENT, "ICON_IDS", iv, n_ev, "");
    ps_int16v(ps, G_EVENT, "GENERIC_FLAGS", iv, n_ev, "");
done:
    gelos_free(lab);
    gelos_free(ctx);
    gelos_free(emp);
    gelos_free(tv);
    return st;
}

static gelos_status ps_analog(psec *ps, size_t n_flag_ch, size_t n_analog)
{
    static const char *const head_unit[8] = {"", "mm", "mm", "mm", "", "", "", ""};
    const char **alab = gelos_calloc(n_analog + 1, sizeof *alab);
    const char **aunit = gelos_calloc(n_analog + 1, sizeof *aunit);
    const char **adesc = gelos_calloc(n_analog + 1, sizeof *adesc);
    char **flag_lab = gelos_calloc(n_flag_ch + 1, sizeof *flag_lab);
    /* SCALE and OFFSET: 1-D up to 255 channels, else [255, rows], padded. */
    size_t nd = n_analog > 255 ? 2 : 1, dims[2], n_pad;
    float *fv = NULL;
    unsigned char *ob = NULL;
    gelos_status st = GELOS_ERR_NOMEM;
    size_t i;
    dims[0] = nd == 1 ? n_analog : 255;
    dims[1] = (n_analog + 254) / 255;
    n_pad = nd == 1 ? n_analog : 255 * dims[1];
    fv = gelos_mallocarray(n_pad + 1, sizeof *fv);
    ob = gelos_calloc(n_pad + 1, 2);
    if (!alab || !aunit || !adesc || !flag_lab || !fv || !ob)
        goto done;
    for (i = 0; i < n_flag_ch; i++) {
        if (!(flag_lab[i] = gelos_asprintf("GELOS_FLAGS_%zu", i)))
            goto done;
        alab[i] = flag_lab[i];
        aunit[i] = "";
        adesc[i] = "gelos sample flags of 3 markers";
    }
    for (i = n_flag_ch; i < n_analog; i++) {
        alab[i] = head_labels[i - n_flag_ch];
        aunit[i] = head_unit[i - n_flag_ch];
        adesc[i] = "gelos head pose";
    }
    for (i = 0; i < n_pad; i++)
        fv[i] = 1.0f;
    if ((st = ps_strings(ps, G_ANALOG, "LABELS", alab, n_analog, "Channel names")) != GELOS_OK ||
        (st = ps_strings(ps, G_ANALOG, "DESCRIPTIONS", adesc, n_analog, "")) != GELOS_OK ||
        (st = ps_strings(ps, G_ANALOG, "UNITS", aunit, n_analog, "")) != GELOS_OK)
        goto done;
    ps_floats(ps, G_ANALOG, "SCALE", nd, dims, fv, n_pad, "Channel scales");
    ps_param(ps, G_ANALOG, "OFFSET", GELOS_C3D_INT16, nd, dims, ob, 2 * n_pad, "Channel offsets");
    st = GELOS_OK;
done:
    if (flag_lab)
        for (i = 0; i < n_flag_ch; i++)
            gelos_free(flag_lab[i]);
    gelos_free(flag_lab);
    gelos_free(alab);
    gelos_free(aunit);
    gelos_free(adesc);
    gelos_free(fv);
    gelos_free(ob);
    return st;
}

static gelos_status ps_gelos_text(psec *ps, const gelos_take *t)
{
    wbuf text = {NULL, 0, 0, 0};
    size_t at = 0, k = 1, row = 255, chunk = GELOS_TEXT_ROWS * 255, dims[2];
    unsigned char *blk = gelos_malloc(chunk);
    gelos_status st = GELOS_ERR_NOMEM;
    if (!blk)
        return st;
    build_text(&text, t);
    if (text.nomem)
        goto done;
    while (at < text.len) {
        size_t n = text.len - at < chunk ? text.len - at : chunk;
        size_t rows = (n + row - 1) / row;
        char nm[32];
        memset(blk, 0, chunk);
        memcpy(blk, text.b + at, n);
        if (k == 1)
            snprintf(nm, sizeof nm, "TEXT");
        else
            snprintf(nm, sizeof nm, "TEXT%zu", k);
        dims[0] = row;
        dims[1] = rows;
        ps_param(ps, G_GELOS, nm, GELOS_C3D_BYTE, 2, dims, blk, row * rows,
                 k == 1 ? "NUL-separated tag/value strings" : "");
        at += n;
        k++;
    }
    st = GELOS_OK;
done:
    gelos_free(blk);
    gelos_free(text.b);
    return st;
}

/* The whole parameter section, padded to whole blocks; *data_start set. */
/* The POINT group; *ds_at is where DATA_START's value goes. */
static gelos_status ps_point(psec *ps, const gelos_take *t, const char **descs, size_t *ds_at)
{
    gelos_status st;
    ps_group(ps, "POINT", G_POINT, "3-D point parameters");
    ps_int16(ps, G_POINT, "USED", (unsigned)t->n_markers, "Number of points");
    ps_float(ps, G_POINT, "SCALE", -1.0f, "Negative: float data");
    ps_float(ps, G_POINT, "RATE", (float)t->rate, "Frame rate, Hz");
    *ds_at = ps->w.len + 16; /* 2 + "DATA_START" + next + type + ndims */
    ps_int16(ps, G_POINT, "DATA_START", 0, "First block of the data");
    ps_int16(ps, G_POINT, "FRAMES", (unsigned)(t->n_frames > 65535 ? 65535 : t->n_frames),
             "Number of frames");
    if (t->n_frames > 65535)
        ps_float(ps, G_POINT, "LONG_FRAMES", (float)t->n_frames, "Number of frames");
    if ((st = ps_strings(ps, G_POINT, "LABELS", (const char *const *)t->marker_names, t->n_markers,
                         "Marker names")) != GELOS_OK ||
        (st = ps_strings(ps, G_POINT, "DESCRIPTIONS", descs, t->n_markers,
                         "Marker descriptions")) != GELOS_OK)
        return st;
    ps_str(ps, G_POINT, "UNITS", "mm", "Units of the coordinates");
    ps_str(ps, G_POINT, "X_SCREEN", "+X", "");
    ps_str(ps, G_POINT, "Y_SCREEN", "+Y", "");
    return GELOS_OK;
}

/* The TRIAL group: the first and last frame numbers as two words each. */
static void ps_trial(psec *ps, uint32_t first, uint32_t last, double rate)
{
    unsigned a[2], b[2];
    a[0] = first & 0xffffu;
    a[1] = first >> 16;
    b[0] = last & 0xffffu;
    b[1] = last >> 16;
    ps_group(ps, "TRIAL", G_TRIAL, "Trial");
    ps_int16v(ps, G_TRIAL, "ACTUAL_START_FIELD", a, 2, "First frame (low, high word)");
    ps_int16v(ps, G_TRIAL, "ACTUAL_END_FIELD", b, 2, "Last frame (low, high word)");
    ps_float(ps, G_TRIAL, "CAMERA_RATE", (float)rate, "");
}

/* The section padded to whole blocks, their count in its header and
 * DATA_START (at ds_at) set; the diagnostic set on failure. */
static gelos_status ps_close(psec *ps, size_t ds_at, unsigned *data_start, gelos_diag *d)
{
    static const unsigned char zero[C3D_BLOCK];
    size_t nblocks;
    /* The last record's 'next' stays 0. */
    if (ps->w.nomem)
        return werr(d, GELOS_ERR_NOMEM);
    if (ps->too_big)
        return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1,
                              "writing C3D: a parameter would exceed %u bytes", C3D_MAX_RECORD);
    nblocks = (ps->w.len + C3D_BLOCK - 1) / C3D_BLOCK;
    if (nblocks > 255)
        return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1,
                              "writing C3D: the parameter section would need %zu blocks, at "
                              "most 255 fit (too much metadata or too many markers)",
                              nblocks);
    ps->w.b[2] = (unsigned char)nblocks;
    *data_start = (unsigned)(2 + nblocks);
    put_u16le(ps->w.b + ds_at, *data_start);
    wb_put(&ps->w, zero, nblocks * C3D_BLOCK - ps->w.len);
    return ps->w.nomem ? werr(d, GELOS_ERR_NOMEM) : GELOS_OK;
}

static gelos_status build_params(psec *ps, const gelos_take *t, size_t n_flag_ch, size_t n_analog,
                                 uint32_t first, unsigned *data_start, gelos_diag *d)
{
    unsigned char hdr4[4] = {1, C3D_KEY, 0, GELOS_C3D_INTEL};
    const char **descs = NULL;
    gelos_status st = GELOS_OK;
    size_t i, n_ev = t->n_events < 255 ? t->n_events : 255, ds_at = 0;
    uint32_t last = first + (uint32_t)t->n_frames - 1u; /* first - 1 when empty */

    if (t->n_events > 255)
        gelos_diag_warn(d,
                        "%zu events: the EVENT group holds the first 255 (all are in "
                        "GELOS:TEXT)",
                        t->n_events);
    descs = gelos_calloc(t->n_markers + 1, sizeof *descs);
    if (!descs)
        return werr(d, GELOS_ERR_NOMEM);
    for (i = 0; i < t->n_markers; i++)
        descs[i] = "";
    memset(ps, 0, sizeof *ps);
    wb_put(&ps->w, hdr4, 4);
    if ((st = ps_point(ps, t, descs, &ds_at)) != GELOS_OK)
        goto fail;

    ps_group(ps, "ANALOG", G_ANALOG, "Analog channels");
    ps_int16(ps, G_ANALOG, "USED", (unsigned)n_analog, "Number of channels");
    ps_float(ps, G_ANALOG, "RATE", (float)t->rate, "Sample rate, Hz");
    ps_float(ps, G_ANALOG, "GEN_SCALE", 1.0f, "General scale");
    ps_str(ps, G_ANALOG, "FORMAT", "SIGNED", "");
    ps_int16(ps, G_ANALOG, "BITS", 16, "");
    if (n_analog && (st = ps_analog(ps, n_flag_ch, n_analog)) != GELOS_OK)
        goto fail;

    ps_group(ps, "FORCE_PLATFORM", G_FORCE, "Force platforms");
    ps_int16(ps, G_FORCE, "USED", 0, "Number of force platforms");
    ps_trial(ps, first, last, t->rate);

    ps_group(ps, "EVENT", G_EVENT, "Events");
    ps_int16(ps, G_EVENT, "USED", (unsigned)n_ev, "Number of events");
    if (n_ev && (st = ps_events(ps, t, n_ev)) != GELOS_OK)
        goto fail;

    ps_group(ps, "MANUFACTURER", G_MANUF, "Software that wrote the file");
    ps_str(ps, G_MANUF, "COMPANY", "gelos", "");
    ps_str(ps, G_MANUF, "SOFTWARE", "gelos", "");
    ps_str(ps, G_MANUF, "VERSION_LABEL", GELOS_VERSION_STRING, "");

    ps_group(ps, "GELOS", G_GELOS, "gelos take data (layout in io/c3d.c of gelos)");
    ps_int16(ps, G_GELOS, "VERSION", GELOS_GROUP_VERSION, "");
    if ((st = ps_gelos_text(ps, t)) != GELOS_OK)
        goto fail;
    st = ps_close(ps, ds_at, data_start, d);
    goto done;
fail:
    werr(d, st);
done:
    gelos_free(descs);
    return st;
}

static gelos_status check_take(const gelos_take *t, gelos_diag *d)
{
    size_t i;
    if (!(t->rate > 0) || !isfinite(t->rate))
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "C3D writer: expected a positive frame rate, found %g", t->rate);
    if (t->n_markers > 65535)
        return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1,
                              "C3D writer: %zu markers, at most 65535 fit", t->n_markers);
    if (t->n_frames > 0xfffffff0u)
        return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1,
                              "C3D writer: %zu frames is too many", t->n_frames);
    if (t->n_markers && (!t->marker_names || !t->xyz || !t->mask || !t->flags))
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "C3D writer: the take has no sample arrays");
    if (t->has_head && (!t->head_pos || !t->head_quat || !t->head_mask))
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "C3D writer: has_head set without head arrays");
    for (i = 0; i < t->n_markers; i++) {
        if (!t->marker_names[i])
            return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                  "C3D writer: marker %zu has no name", i);
        if (strlen(t->marker_names[i]) > C3D_MAX_LABEL)
            return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1,
                                  "C3D writer: marker name \"%.40s...\" is longer than 255 "
                                  "characters",
                                  t->marker_names[i]);
    }
    for (i = 0; i < t->n_events; i++)
        if ((t->events[i].label && strlen(t->events[i].label) > C3D_MAX_LABEL) ||
            (t->events[i].context && strlen(t->events[i].context) > C3D_MAX_LABEL))
            return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1,
                                  "C3D writer: event %zu has a label or context longer than "
                                  "255 characters",
                                  i);
    return GELOS_OK;
}

static gelos_status wr(FILE *f, const void *p, size_t n, gelos_diag *d)
{
    if (n && fwrite(p, 1, n, f) != n) {
        int e = errno ? errno : EIO;
        return gelos_diag_set(d, GELOS_ERR_IO, "", 0, 0, -1, "writing C3D: %s", strerror(e));
    }
    return GELOS_OK;
}

/* The header block (Intel, float data, one analog sample per frame). */
static void header_block(unsigned char hdr[C3D_BLOCK], const gelos_take *t, size_t n_analog,
                         uint32_t first, unsigned data_start)
{
    uint64_t last = (uint64_t)first + t->n_frames - 1u; /* first - 1 when empty */
    memset(hdr, 0, C3D_BLOCK);
    hdr[0] = 2;
    hdr[1] = C3D_KEY;
    put_u16le(hdr + 2, (unsigned)t->n_markers);
    put_u16le(hdr + 4, (unsigned)n_analog);
    put_u16le(hdr + 6, first > 65535 ? 65535u : first);
    put_u16le(hdr + 8, last > 65535 ? 65535u : (unsigned)last);
    put_u16le(hdr + 10, 0);
    put_f32le(hdr + 12, -1.0f);
    put_u16le(hdr + 16, data_start);
    put_u16le(hdr + 18, n_analog ? 1u : 0u);
    put_f32le(hdr + 20, (float)t->rate);
    put_u16le(hdr + 298, C3D_MAGIC_WORD);
}

/* The points of n markers of one frame as stored (x, y, z, residual word,
 * 16 bytes each): a sample is written when its mask is set and its three
 * coordinates are finite, else as (0, 0, 0, -1). The doubles are rounded
 * to float as a cast rounds them (round to nearest), so the vector loops
 * and the portable one write the same bytes. */
#if C3D_SSE2
/* a point's lanes kept and the lanes or-ed in, by whether it is written:
 * [x, y, z, 0] or [0, 0, 0, -1.0f] */
static _Alignas(16) const uint32_t point_keep[2][4] = {{0, 0, 0, 0}, {~0u, ~0u, ~0u, 0}};
static _Alignas(16) const uint32_t point_none[2][4] = {{0, 0, 0, 0xbf800000u}, {0, 0, 0, 0}};

static void encode_points_sse2(const double *p, const uint8_t *mk, size_t n, unsigned char *q)
{
    const __m128d zero = _mm_setzero_pd();
    size_t i;
    for (i = 0; i < n; i++, p += 3, q += 16) {
        __m128d xy = _mm_loadu_pd(p), z = _mm_load_sd(p + 2);
        __m128 v = _mm_movelh_ps(_mm_cvtpd_ps(xy), _mm_cvtpd_ps(z));
        /* (v - v) is 0 for a finite v and NaN otherwise: one compare for
         * the three, no branch */
        __m128d fin = _mm_add_pd(_mm_sub_pd(xy, xy), _mm_sub_pd(z, z));
        int ok = (_mm_movemask_pd(_mm_cmpeq_pd(fin, zero)) == 3) & (mk[i] != 0);
        v = _mm_and_ps(v, _mm_load_ps((const float *)(const void *)point_keep[ok]));
        v = _mm_or_ps(v, _mm_load_ps((const float *)(const void *)point_none[ok]));
        _mm_storeu_ps((float *)(void *)q, v);
    }
}

#if C3D_AVX512
/* Eight points a step: their 24 doubles in three loads, rounded to float,
 * put into place by two permutes; a point's lanes zeroed or set to -1 by
 * masks (a coordinate not finite by fpclass, then each point's three bits
 * or-ed and gathered by pext). A frame's last step loads and stores under
 * masks, so nothing past its points is read or written (masked moves are
 * slow on cold memory, so only there). */
#ifndef C3D_PREFETCH
#define C3D_PREFETCH 1024 /* doubles: 8 KiB, about ten frames of 37 points */
#endif
__attribute__((target(C3D_AVX512_TARGET))) static void
encode_points_avx512(const double *p, const uint8_t *mk, size_t n, unsigned char *q)
{
    const __m512i lo = _mm512_setr_epi32(0, 1, 2, 0, 3, 4, 5, 0, 6, 7, 8, 0, 9, 10, 11, 0);
    const __m512i hi =
        _mm512_setr_epi32(12, 13, 14, 0, 15, 16, 17, 0, 18, 19, 20, 0, 21, 22, 23, 0);
    const __m512 none = _mm512_set1_ps(-1.0f);
    size_t i;
    for (i = 0; i < n; i += 8, p += 24, q += 128) {
        unsigned m = n - i < 8 ? (unsigned)(n - i) : 8u;
        uint32_t bad, good, zero, kvl, kvh, krl, krh;
        __m512d A, B, C;
        __m512 ab, c, ol, oh;
        __m128i M;
        /* the doubles of frames ahead asked for now: the loop is bound by
         * reading them from memory (xyz is 1.5 times the bytes written) */
        _mm_prefetch((const char *)(p + C3D_PREFETCH), _MM_HINT_T0);
        _mm_prefetch((const char *)(p + C3D_PREFETCH + 8), _MM_HINT_T0);
        _mm_prefetch((const char *)(p + C3D_PREFETCH + 16), _MM_HINT_T0);
        if (m == 8) {
            A = _mm512_loadu_pd(p);
            B = _mm512_loadu_pd(p + 8);
            C = _mm512_loadu_pd(p + 16);
            M = _mm_loadl_epi64((const __m128i *)(const void *)(mk + i));
        } else {
            uint32_t ld = (1u << (3 * m)) - 1;
            A = _mm512_maskz_loadu_pd((__mmask8)ld, p);
            B = _mm512_maskz_loadu_pd((__mmask8)(ld >> 8), p + 8);
            C = _mm512_maskz_loadu_pd((__mmask8)(ld >> 16), p + 16);
            M = _mm_maskz_loadu_epi8((__mmask16)((1u << m) - 1), mk + i);
        }
        /* 0x99: quiet or signalling NaN, +inf, -inf */
        bad = (uint32_t)_mm512_fpclass_pd_mask(A, 0x99) |
              (uint32_t)_mm512_fpclass_pd_mask(B, 0x99) << 8 |
              (uint32_t)_mm512_fpclass_pd_mask(C, 0x99) << 16;
        zero = (uint32_t)_mm_testn_epi8_mask(M, M);
        ab = _mm512_insertf32x8(_mm512_castps256_ps512(_mm512_cvtpd_ps(A)), _mm512_cvtpd_ps(B), 1);
        c = _mm512_castps256_ps512(_mm512_cvtpd_ps(C));
        if (m == 8 && !(bad | (zero & 0xffu))) {
            /* eight points written (most steps): their lanes 0-2 kept,
             * without working out which are missing */
            ol = _mm512_maskz_permutexvar_ps(0x7777, lo, ab);
            oh = _mm512_maskz_permutex2var_ps(0x7777, ab, hi, c);
        } else {
            good = ~(_pext_u32(bad | bad >> 1 | bad >> 2, 0x249249u) | zero);
            /* lanes 0-2 of a written point kept, lane 3 of a missing one -1 */
            kvl = _pdep_u32(good, 0x1111u) * 7u;
            kvh = _pdep_u32(good >> 4, 0x1111u) * 7u;
            krl = _pdep_u32(~good, 0x8888u);
            krh = _pdep_u32(~good >> 4, 0x8888u);
            ol = _mm512_mask_mov_ps(_mm512_maskz_permutexvar_ps((__mmask16)kvl, lo, ab),
                                    (__mmask16)krl, none);
            oh = _mm512_mask_mov_ps(_mm512_maskz_permutex2var_ps((__mmask16)kvh, ab, hi, c),
                                    (__mmask16)krh, none);
        }
        if (m == 8) {
            _mm512_storeu_ps(q, ol);
            _mm512_storeu_ps(q + 64, oh);
        } else {
            uint32_t st = (uint32_t)((1ull << (4 * m)) - 1);
            _mm512_mask_storeu_ps(q, (__mmask16)st, ol);
            _mm512_mask_storeu_ps(q + 64, (__mmask16)(st >> 16), oh);
        }
    }
}
#endif

static void encode_points(const double *p, const uint8_t *mk, size_t n, int avx512,
                          unsigned char *q)
{
#if C3D_AVX512
    if (avx512) {
        encode_points_avx512(p, mk, n, q);
        return;
    }
#endif
    (void)avx512;
    encode_points_sse2(p, mk, n, q);
}
#else
static void encode_points(const double *p, const uint8_t *mk, size_t n, int avx512,
                          unsigned char *q)
{
    size_t i;
    (void)avx512;
    for (i = 0; i < n; i++, p += 3, q += 16) {
        /* (v - v) is 0 for a finite v and NaN otherwise: one test, no
         * branch per coordinate */
        int ok = mk[i] && (p[0] - p[0]) + (p[1] - p[1]) + (p[2] - p[2]) == 0.0;
        float v[4] = {(float)p[0], (float)p[1], (float)p[2], 0.0f};
        if (!ok) {
            v[0] = v[1] = v[2] = 0.0f;
            v[3] = -1.0f;
        }
        put_f32le(q, v[0]);
        put_f32le(q + 4, v[1]);
        put_f32le(q + 8, v[2]);
        put_f32le(q + 12, v[3]);
    }
}
#endif

/* Frame fr of the take as stored: the points, the flag channels, the head
 * channels, into q (its frame's bytes). */
static void encode_frame(const gelos_take *t, size_t fr, size_t n_flag_ch, int avx512,
                         unsigned char *q)
{
    size_t i;
    encode_points(t->xyz + fr * t->n_markers * 3, t->mask + fr * t->n_markers, t->n_markers, avx512,
                  q);
    q += 16 * t->n_markers;
    for (i = 0; i < n_flag_ch; i++) {
        size_t s = fr * t->n_markers + 3 * i, k;
        uint32_t bits = 0;
        for (k = 0; k < 3 && 3 * i + k < t->n_markers; k++)
            bits |= (uint32_t)t->flags[s + k] << (8 * k);
        put_f32le(q, (float)bits);
        q += 4;
    }
    if (t->has_head) {
        int ok = t->head_mask[fr] != 0;
        float v[8];
        v[0] = ok ? 1.0f : 0.0f;
        for (i = 0; i < 3; i++)
            v[1 + i] = ok ? (float)t->head_pos[fr * 3 + i] : 0.0f;
        for (i = 0; i < 4; i++)
            v[4 + i] = ok ? (float)t->head_quat[fr * 4 + i] : (i == 0 ? 1.0f : 0.0f);
        for (i = 0; i < 8; i++) {
            put_f32le(q, v[i]);
            q += 4;
        }
    }
}

/* The file's bytes from one buffer: the header block, the parameter
 * section (`params`, len bytes) and the frames about 1 MiB at a time, the
 * padding to a whole block after the last; so a take no bigger than that
 * is one fwrite, as a copy of its bytes would be. */
static gelos_status write_frames(FILE *f, const gelos_take *t, const unsigned char *hdr,
                                 const unsigned char *params, size_t len, size_t n_flag_ch,
                                 size_t frame_bytes, gelos_diag *d)
{
    int avx512 = C3D_HAS_AVX512();
    size_t per_write, fr, cap, used = C3D_BLOCK + len, pad;
    unsigned char *buf;
    gelos_status st = GELOS_OK;

    per_write = frame_bytes && frame_bytes < C3D_WRITE_CHUNK ? C3D_WRITE_CHUNK / frame_bytes : 1;
    if (per_write > t->n_frames)
        per_write = t->n_frames ? t->n_frames : 1;
    if (gelos_mul_overflow(per_write, frame_bytes, &cap) ||
        gelos_add_overflow(cap, len + 2 * C3D_BLOCK, &cap) || !(buf = gelos_malloc(cap)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory writing C3D");
    memcpy(buf, hdr, C3D_BLOCK);
    memcpy(buf + C3D_BLOCK, params, len);
    for (fr = 0; fr < t->n_frames; fr++) {
        if (used + frame_bytes > cap - C3D_BLOCK) {
            if ((st = wr(f, buf, used, d)) != GELOS_OK)
                goto done;
            used = 0;
        }
        encode_frame(t, fr, n_flag_ch, avx512, buf + used);
        used += frame_bytes;
    }
    /* Many readers expect whole blocks. */
    pad = (size_t)((C3D_BLOCK - ((uint64_t)frame_bytes * t->n_frames) % C3D_BLOCK) % C3D_BLOCK);
    memset(buf + used, 0, pad);
    st = wr(f, buf, used + pad, d);
done:
    gelos_free(buf);
    return st;
}

gelos_status gelos_c3d_write_take_file(FILE *f, const gelos_take *t, gelos_diag *d)
{
    psec ps;
    unsigned char hdr[C3D_BLOCK];
    size_t n_flag_ch, n_analog, frame_bytes;
    unsigned data_start = 3;
    uint32_t first = 1;
    double fs;
    gelos_status st;

    memset(&ps, 0, sizeof ps);
    if (!f || !t)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "gelos_c3d_write_take_file: NULL argument");
    if ((st = check_take(t, d)) != GELOS_OK)
        return st;
    n_flag_ch = take_needs_flags(t) ? (t->n_markers + 2) / 3 : 0;
    n_analog = n_flag_ch + (t->has_head ? 8 : 0);
    if (n_analog > 65535 || 4 * t->n_markers + n_analog > 65535 * 4)
        return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1,
                              "C3D writer: too many channels (%zu)", n_analog);
    fs = floor(t->start_time * t->rate + 0.5) + 1.0;
    if (isfinite(fs) && fs >= 1.0 && fs + (double)t->n_frames < 4294967295.0)
        first = (uint32_t)fs;

    if ((st = build_params(&ps, t, n_flag_ch, n_analog, first, &data_start, d)) != GELOS_OK)
        goto done;
    header_block(hdr, t, n_analog, first, data_start);
    frame_bytes = (4 * t->n_markers + n_analog) * 4;
    if ((st = write_frames(f, t, hdr, ps.w.b, ps.w.len, n_flag_ch, frame_bytes, d)) != GELOS_OK)
        goto done;
    if (fflush(f) != 0) {
        int e = errno ? errno : EIO;
        st = gelos_diag_set(d, GELOS_ERR_IO, "", 0, 0, -1, "writing C3D: %s", strerror(e));
    }
done:
    gelos_free(ps.w.b);
    return st;
}

static gelos_status write_take_cb(FILE *f, const void *ctx, gelos_diag *d)
{
    return gelos_c3d_write_take_file(f, ctx, d);
}

gelos_status gelos_c3d_write_take_path(const char *path, const gelos_take *t, gelos_diag *d)
{
    return gelos_write_atomic(path, write_take_cb, t, d);
}
