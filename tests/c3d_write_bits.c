/* The C3D writer's points are the same bytes whichever loop writes them:
 * this program writes takes whose samples are chosen to catch a loop that
 * differs (NaN, infinities and finite doubles beyond a float in each of
 * x, y and z, masked finite samples, signed zeros, subnormals, halfway
 * roundings, every count of points from 1 to 40 so each loop's tail is
 * met, flags that say more than the mask, poses missing), prints one line
 * per take with an FNV-1a hash of its bytes, and with a folder writes
 * NAME.c3d and NAME.f64 (the doubles of xyz then the mask bytes) there for
 * c3d_write_numpy.py. c3d_write_bits_check.sh runs it built three ways:
 * with the library (AVX-512 where the CPU has it), with io/c3d.c compiled
 * with GELOS_NO_CLONES (SSE2) and with GELOS_C3D_PORTABLE (plain C).
 * usage: c3d_write_bits [DIR] */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_c3d.h"
#include "testutil.h"

static uint64_t z = 0x9e3779b97f4a7c15ull;

static uint64_t next(void)
{
    return tu_xorshift64(&z);
}

/* a coordinate: mostly a capture's millimetres, sometimes a value a loop
 * could get wrong */
static double coord(void)
{
    static const double odd[] = {0.0,   -0.0,    1e300,    -1e300, DBL_MIN, 4.9e-324,
                                 1e-40, FLT_MAX, -FLT_MAX, 3.5e38, 1e39,    16777217.0,
                                 0.1,   1.0 / 3, -2.5e-8,  1e-45,  7e-46,   65535.5};
    uint64_t r = next();
    if (r % 23 == 0)
        return NAN;
    if (r % 29 == 0)
        return (r >> 8) & 1 ? INFINITY : -INFINITY;
    if (r % 7 == 0)
        return odd[(r >> 16) % (sizeof odd / sizeof *odd)];
    /* halfway between two floats now and then: rounded to even */
    if (r % 11 == 0)
        return (double)(float)((double)(r >> 40) * 1e-3) + 0x1p-30;
    return ((double)(r >> 11) * 0x1.0p-53 - 0.5) * 4000.0;
}

static int make_take(gelos_take *t, size_t n_frames, size_t n_markers, int with_head, int flags)
{
    size_t fr, m, k;
    char name[32];
    if (gelos_take_alloc(t, n_frames, n_markers, with_head) != GELOS_OK)
        return -1;
    t->rate = 100.0;
    for (m = 0; m < n_markers; m++) {
        snprintf(name, sizeof name, "M%02zu", m);
        if (gelos_take_set_marker_name(t, m, name) != GELOS_OK)
            return -1;
    }
    for (fr = 0; fr < n_frames; fr++) {
        for (m = 0; m < n_markers; m++) {
            size_t s = fr * n_markers + m;
            for (k = 0; k < 3; k++)
                t->xyz[3 * s + k] = coord();
            t->mask[s] = next() % 9 != 0;
            t->flags[s] = t->mask[s] ? GELOS_SAMPLE_OBSERVED : 0;
            if (flags && next() % 5 == 0)
                t->flags[s] |= GELOS_SAMPLE_FILLED;
        }
        if (with_head) {
            t->head_mask[fr] = next() % 6 != 0;
            for (k = 0; k < 3; k++)
                t->head_pos[3 * fr + k] = coord();
            for (k = 0; k < 4; k++)
                t->head_quat[4 * fr + k] = ((double)(next() >> 11) * 0x1.0p-53 - 0.5) * 2;
        }
    }
    return 0;
}

static uint64_t fnv(const unsigned char *p, size_t n)
{
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ull;
    }
    return h;
}

static int write_one(const gelos_take *t, const char *label, const char *dir)
{
    char *mb = NULL, path[4096];
    size_t ml = 0, n = t->n_frames * t->n_markers;
    FILE *ms = open_memstream(&mb, &ml);
    gelos_diag d;
    gelos_diag_init(&d);
    if (!ms || gelos_c3d_write_take_file(ms, t, &d) != GELOS_OK) {
        fprintf(stderr, "c3d_write_bits: %s: %s\n", label, d.message);
        return 1;
    }
    fclose(ms);
    printf("%s bytes=%zu fnv=%016llx\n", label, ml, (unsigned long long)fnv((void *)mb, ml));
    if (dir) {
        FILE *f;
        snprintf(path, sizeof path, "%s/%s.c3d", dir, label);
        if (!(f = fopen(path, "wb")) || fwrite(mb, 1, ml, f) != ml || fclose(f) != 0)
            return 1;
        snprintf(path, sizeof path, "%s/%s.f64", dir, label);
        if (!(f = fopen(path, "wb")) || fwrite(t->xyz, sizeof(double), 3 * n, f) != 3 * n ||
            fwrite(t->mask, 1, n, f) != n || fclose(f) != 0)
            return 1;
    }
    free(mb);
    return 0;
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : NULL;
    size_t m;
    int fail = 0;
    char label[64];
    for (m = 1; m <= 40 && !fail; m++) {
        gelos_take t;
        snprintf(label, sizeof label, "points%02zu", m);
        fail = make_take(&t, 13 + m % 5, m, m % 3 == 0, m % 4 == 0) != 0 ||
               write_one(&t, label, dir) != 0;
        gelos_take_free(&t);
    }
    /* a take's shape: 37 points and a head, 2000 frames (two writes) */
    if (!fail) {
        gelos_take t;
        fail = make_take(&t, 2000, 37, 1, 0) != 0 || write_one(&t, "take37", dir) != 0;
        gelos_take_free(&t);
    }
    if (fail)
        fprintf(stderr, "c3d_write_bits: failed\n");
    return fail;
}
