/* The C3D reader's decoded values as bits: for every file named, a line
 * with its point scale and FNV-1a hashes of its points, cameras and analog
 * arrays. c3d_read_bits_check.sh compares the lines of this program built
 * with the library (the AVX-512 integer loop where the CPU has it, SSE2
 * otherwise on x86-64), with io/c3d.c compiled with GELOS_NO_CLONES (the
 * SSE2 loops) and with GELOS_C3D_PORTABLE (plain C loops), on c3d.org's
 * samples in every processor type and storage form. Files that are not
 * there are left out; none there is exit 77.
 * usage: c3d_read_bits FILE... */
#include <stdio.h>
#include <string.h>

#include "gelos_c3d.h"

static uint64_t fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; i++) {
        h ^= b[i];
        h *= 1099511628211ull;
    }
    return h;
}

int main(int argc, char **argv)
{
    int i, read = 0;
    for (i = 1; i < argc; i++) {
        gelos_c3d *c;
        gelos_diag d;
        const char *base = strrchr(argv[i], '/');
        FILE *f = fopen(argv[i], "rb");
        if (!f)
            continue;
        fclose(f);
        gelos_diag_init(&d);
        if (gelos_c3d_read_path(argv[i], &c, &d) != GELOS_OK) {
            printf("%s: %s\n", base ? base + 1 : argv[i], d.message);
            continue;
        }
        printf(
            "%s: scale %a points %016llx cameras %016llx analog %016llx\n",
            base ? base + 1 : argv[i], c->point_scale,
            (unsigned long long)fnv(1469598103934665603ull, c->points,
                                    c->n_frames * c->n_points * 4 * sizeof *c->points),
            (unsigned long long)fnv(1469598103934665603ull, c->cameras, c->n_frames * c->n_points),
            (unsigned long long)fnv(1469598103934665603ull, c->analog,
                                    c->n_frames * c->analog_per_frame * c->n_analog *
                                        sizeof *c->analog));
        gelos_c3d_free(c);
        read++;
    }
    return read ? 0 : 77;
}
