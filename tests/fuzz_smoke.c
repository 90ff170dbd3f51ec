/* A short, deterministic smoke run of a libFuzzer target inside the test
 * suite (no clang needed): every seed file is fed whole, cut at 64 points,
 * and through 300 seeded mutations (byte flips, overwrites with extreme
 * values, deletions, duplications). The sanitizer build turns any memory
 * error into a failure. The real fuzzing runs are documented in
 * fuzz/README.md.
 * Usage: fuzz_smoke_X SEED_FILE...  (missing files are skipped) */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static uint64_t rng = 0x9e3779b97f4a7c15ull;
static uint64_t next(void)
{
    uint64_t z = (rng += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

static void run(const uint8_t *p, size_t n)
{
    /* a fresh copy so an over-read is caught at the end of the block */
    uint8_t *c = malloc(n ? n : 1);
    memcpy(c, p, n);
    LLVMFuzzerTestOneInput(c, n);
    free(c);
}

int main(int argc, char **argv)
{
    int i, files = 0;
    long inputs = 0;
    for (i = 1; i < argc; i++) {
        FILE *f = fopen(argv[i], "rb");
        uint8_t *buf, *mut;
        long size, k;
        if (!f) {
            fprintf(stderr, "fuzz_smoke: %s absent, skipped\n", argv[i]);
            continue;
        }
        fseek(f, 0, SEEK_END);
        size = ftell(f);
        fseek(f, 0, SEEK_SET);
        if (size > (256l << 10))
            size = 256l << 10; /* the head of a large file is enough */
        buf = malloc((size_t)size + 1);
        mut = malloc((size_t)size * 2 + 16);
        size = (long)fread(buf, 1, (size_t)size, f);
        fclose(f);
        files++;
        run(buf, (size_t)size);
        inputs++;
        for (k = 0; k < 64; k++) {
            run(buf, (size_t)(size * k / 64));
            inputs++;
        }
        for (k = 0; k < 300 && size > 0; k++) {
            size_t n = (size_t)size, j, at = (size_t)(next() % n);
            int op = (int)(next() % 5), reps = 1 + (int)(next() % 8);
            memcpy(mut, buf, n);
            for (j = 0; j < (size_t)reps; j++) {
                at = (size_t)(next() % n);
                switch (op) {
                case 0:
                    mut[at] ^= (uint8_t)(1u << (next() % 8));
                    break;
                case 1: {
                    static const uint8_t extreme[] = {0x00, 0xff, 0x7f, 0x80, '9', ',', '\n', '-'};
                    mut[at] = extreme[next() % sizeof extreme];
                    break;
                }
                case 2:
                    if (n > 1) {
                        memmove(mut + at, mut + at + 1, n - at - 1);
                        n--;
                    }
                    break;
                case 3:
                    if (n < (size_t)size * 2 + 8) {
                        memmove(mut + at + 1, mut + at, n - at);
                        n++;
                    }
                    break;
                default:
                    mut[at] = (uint8_t)next();
                }
            }
            run(mut, n);
            inputs++;
        }
        free(buf);
        free(mut);
    }
    printf("fuzz_smoke: %d seed files, %ld inputs, no crash\n", files, inputs);
    return files ? 0 : 77;
}
