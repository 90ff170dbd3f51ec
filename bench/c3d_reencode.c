/* Copies of C3D files in the other storage forms, for measuring the
 * reader on each at corpus size: gelos writes Intel float only.
 *
 *   c3d_reencode FORM INDIR OUTDIR
 *
 * FORM is intel-int, dec-float, dec-int, mips-float or mips-int. Every *.c3d
 * of INDIR (Intel, float data, as gelos writes them) is written to OUTDIR
 * under the same name with its processor byte, header, parameter section
 * ('next' words, int16 and float data) and data section in FORM: MIPS is
 * big-endian IEEE, DEC little-endian with VAX F floats. The integer forms
 * store points as int16 with POINT:SCALE (and the header's scale) 0.1 mm,
 * or the file's largest coordinate / 32000 when 0.1 mm does not fit, a
 * residual word 0 for a sample, -1 for none; analog channels as int16 with
 * ANALOG:SCALE the channel's largest value / 32000. The float forms hold
 * the same values; the integer forms those values rounded to the scale.
 * Prints one line per form: files and bytes written. */
#include <dirent.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

enum { INTEL = 84, DEC = 85, MIPS = 86 };

static int proc_out, int_out;

static uint16_t u16le(const unsigned char *p)
{
    return (uint16_t)(p[0] | (p[1] << 8));
}

static float f32le(const unsigned char *p)
{
    uint32_t u = (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
    float f;
    memcpy(&f, &u, 4);
    return f;
}

static void put16(unsigned char *p, unsigned v)
{
    if (proc_out == MIPS) {
        p[0] = (unsigned char)(v >> 8);
        p[1] = (unsigned char)v;
    } else {
        p[0] = (unsigned char)v;
        p[1] = (unsigned char)(v >> 8);
    }
}

/* IEEE single to the output's float: big-endian for MIPS; for DEC the VAX
 * F float (exponent 2 higher, the two 16-bit halves swapped; zero and the
 * subnormals, which VAX lacks, as zero) */
static void putf(unsigned char *p, float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    if (proc_out == MIPS) {
        p[0] = (unsigned char)(u >> 24);
        p[1] = (unsigned char)(u >> 16);
        p[2] = (unsigned char)(u >> 8);
        p[3] = (unsigned char)u;
    } else if (proc_out == DEC) {
        uint32_t e = (u >> 23) & 0xffu;
        if (e == 0)
            u = 0;
        else if (e >= 254) {
            fprintf(stderr, "c3d_reencode: %g has no VAX F float\n", (double)f);
            exit(1);
        } else
            u += 2u << 23;
        p[0] = (unsigned char)(u >> 16);
        p[1] = (unsigned char)(u >> 24);
        p[2] = (unsigned char)u;
        p[3] = (unsigned char)(u >> 8);
    } else {
        memcpy(p, &u, 4);
    }
}

static void put_i16(unsigned char *p, double v)
{
    long r = lrint(v);
    r = r > 32767 ? 32767 : r < -32768 ? -32768 : r;
    put16(p, (unsigned)(r & 0xffff));
}

/* header words: floats at words 7-8 (scale), 11-12 (rate), 153-188 (event
 * times); bytes at words 1, 189-197 and the labels 199-234; int16 elsewhere */
static void header(const unsigned char *in, unsigned char *out, float scale)
{
    size_t b;
    memcpy(out, in, 512);
    for (b = 2; b < 512; b += 2) {
        if (b == 12 || b == 20 || (b >= 304 && b < 376)) {
            putf(out + b, b == 12 ? scale : f32le(in + b));
            b += 2;
        } else if (!(b >= 376 && b < 394) && !(b >= 396 && b < 468)) {
            put16(out + b, u16le(in + b));
        }
    }
}

/* the parameter section, record by record; POINT:SCALE and ANALOG:SCALE
 * set to the integer forms' scales */
static int params(const unsigned char *in, unsigned char *out, size_t len, float pscale,
                  const float *ascale, size_t n_analog)
{
    char groups[129][32] = {{0}};
    size_t off = 4, pass;
    out[3] = (unsigned char)proc_out;
    for (pass = 0; pass < 2; pass++) {
        for (off = 4; off + 4 <= len;) {
            int nc = (int8_t)in[off], id = (int8_t)in[off + 1];
            size_t n = (size_t)abs(nc), q = off + 2 + n, k, count = 1, at;
            unsigned nxt;
            char name[128];
            if (nc == 0 || q + 2 > len)
                break;
            memcpy(name, in + off + 2, n);
            name[n] = 0;
            nxt = u16le(in + q);
            if (id < 0 && pass == 0)
                snprintf(groups[-id], sizeof groups[0], "%.31s", name);
            if (pass == 1) {
                put16(out + q, nxt);
                if (id > 0) {
                    int type = (int8_t)in[q + 2], nd = in[q + 3];
                    for (k = 0; k < (size_t)nd; k++)
                        count *= in[q + 4 + k];
                    at = q + 4 + (size_t)nd;
                    for (k = 0; k < count && (type == 2 || type == 4); k++) {
                        unsigned char *p = out + at + k * (size_t)type;
                        if (type == 2) {
                            put16(p, u16le(in + at + 2 * k));
                        } else {
                            float v = f32le(in + at + 4 * k);
                            if (int_out && strcmp(groups[id], "POINT") == 0 &&
                                strcmp(name, "SCALE") == 0)
                                v = pscale;
                            if (int_out && strcmp(groups[id], "ANALOG") == 0 &&
                                strcmp(name, "SCALE") == 0 && k < n_analog)
                                v = ascale[k];
                            putf(p, v);
                        }
                    }
                }
            }
            if (nxt == 0)
                break;
            off = q + nxt;
        }
    }
    return 0;
}

static int convert(const char *src, const char *dst)
{
    FILE *f = fopen(src, "rb");
    unsigned char *in = NULL, *out = NULL;
    size_t len = 0, np, na, ds, pb, nf, fr, i, k, per_in, per_out, data_len;
    float pscale = -1.0f, *ascale = NULL;
    double pmax = 0;
    long sz;
    int ok = 0;
    if (!f || fseek(f, 0, SEEK_END) || (sz = ftell(f)) < 1024 || fseek(f, 0, SEEK_SET))
        goto done;
    len = (size_t)sz;
    if (!(in = malloc(len)) || fread(in, 1, len, f) != len)
        goto done;
    pb = in[0];
    np = u16le(in + 2);
    na = u16le(in + 4);
    ds = u16le(in + 16);
    nf = (size_t)u16le(in + 8) - u16le(in + 6) + 1;
    if (in[1] != 0x50 || pb < 2 || ds <= pb || in[(pb - 1) * 512 + 3] != INTEL ||
        !(f32le(in + 12) < 0) || (ds - 1) * 512 + nf * (4 * np + na) * 4 > len) {
        fprintf(stderr, "c3d_reencode: %s: not an Intel float C3D as gelos writes it\n", src);
        goto done;
    }
    per_in = (4 * np + na) * 4;
    per_out = (4 * np + na) * (int_out ? 2 : 4);
    ascale = calloc(na + 1, sizeof *ascale);
    for (k = 0; k < na; k++)
        ascale[k] = 1.0f;
    if (int_out) {
        const unsigned char *d = in + (ds - 1) * 512;
        double *amax = calloc(na + 1, sizeof *amax);
        for (fr = 0; fr < nf; fr++, d += per_in) {
            for (i = 0; i < np; i++)
                for (k = 0; k < 3 && f32le(d + 16 * i + 12) >= 0; k++)
                    pmax = fmax(pmax, fabs(f32le(d + 16 * i + 4 * k)));
            for (k = 0; k < na; k++)
                amax[k] = fmax(amax[k], fabs(f32le(d + 16 * np + 4 * k)));
        }
        pscale = pmax <= 3200 ? 0.1f : (float)(pmax / 32000);
        for (k = 0; k < na; k++)
            ascale[k] = amax[k] > 0 ? (float)(amax[k] / 32000) : 1.0f;
        free(amax);
    }
    data_len = (nf * per_out + 511) / 512 * 512;
    if (!(out = calloc((ds - 1) * 512 + data_len, 1)))
        goto done;
    header(in, out, pscale);
    memcpy(out + 512, in + 512, (ds - 2) * 512);
    params(in + (pb - 1) * 512, out + (pb - 1) * 512, (ds - pb) * 512, pscale, ascale, na);
    {
        const unsigned char *d = in + (ds - 1) * 512;
        unsigned char *o = out + (ds - 1) * 512;
        for (fr = 0; fr < nf; fr++, d += per_in) {
            for (i = 0; i < np; i++) {
                const unsigned char *pt = d + 16 * i;
                int valid = f32le(pt + 12) >= 0;
                for (k = 0; k < 4; k++, o += int_out ? 2 : 4) {
                    if (!int_out)
                        putf(o, f32le(pt + 4 * k));
                    else if (k < 3)
                        put_i16(o, valid ? f32le(pt + 4 * k) / pscale : 0.0);
                    else
                        put16(o, valid ? 0u : 0xffffu);
                }
            }
            for (k = 0; k < na; k++, o += int_out ? 2 : 4) {
                float v = f32le(d + 16 * np + 4 * k);
                if (int_out)
                    put_i16(o, v / ascale[k]);
                else
                    putf(o, v);
            }
        }
    }
    fclose(f);
    f = fopen(dst, "wb");
    ok = f && fwrite(out, 1, (ds - 1) * 512 + data_len, f) == (ds - 1) * 512 + data_len;
done:
    if (f && fclose(f) != 0)
        ok = 0;
    if (!ok)
        fprintf(stderr, "c3d_reencode: %s -> %s failed\n", src, dst);
    free(in);
    free(out);
    free(ascale);
    return ok ? 0 : 1;
}

int main(int argc, char **argv)
{
    static const struct {
        const char *name;
        int proc, integer;
    } forms[] = {{"intel-int", INTEL, 1},
                 {"dec-float", DEC, 0},
                 {"dec-int", DEC, 1},
                 {"mips-float", MIPS, 0},
                 {"mips-int", MIPS, 1}};
    DIR *dp;
    struct dirent *e;
    size_t i, files = 0;
    char src[4096], dst[4096];
    if (argc != 4) {
        fprintf(stderr, "usage: c3d_reencode intel-int|dec-float|dec-int|mips-float|mips-int "
                        "INDIR OUTDIR\n");
        return 2;
    }
    for (i = 0; i < sizeof forms / sizeof *forms; i++)
        if (strcmp(argv[1], forms[i].name) == 0)
            break;
    if (i == sizeof forms / sizeof *forms) {
        fprintf(stderr, "c3d_reencode: unknown form %s\n", argv[1]);
        return 2;
    }
    proc_out = forms[i].proc;
    int_out = forms[i].integer;
    if (!(dp = opendir(argv[2]))) {
        fprintf(stderr, "c3d_reencode: cannot read %s\n", argv[2]);
        return 1;
    }
    while ((e = readdir(dp)) != NULL) {
        size_t n = strlen(e->d_name);
        if (n < 5 || strcasecmp(e->d_name + n - 4, ".c3d") != 0)
            continue;
        snprintf(src, sizeof src, "%s/%s", argv[2], e->d_name);
        snprintf(dst, sizeof dst, "%s/%s", argv[3], e->d_name);
        if (convert(src, dst) != 0) {
            closedir(dp);
            return 1;
        }
        files++;
    }
    closedir(dp);
    printf("%s: %zu files\n", argv[1], files);
    return 0;
}
