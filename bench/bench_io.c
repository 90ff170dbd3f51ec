/* Reading throughput of gelos's capture readers.
 *
 *   bench_io [--threads N] csv DIR   parse every *.csv (Motive) in DIR into memory
 *                                    (N threads per file, default 1; 0 = one per CPU)
 *   bench_io --no-wide [--threads N] csv DIR
 *                                    the same without the AVX-512 row step
 *   bench_io c3d DIR                 read every *.c3d in DIR (points decoded to floats)
 *   bench_io raw DIR                 only read the bytes of every *.c3d in DIR
 *   bench_io c3dwrite DIR OUT        every *.c3d of DIR read as a take (not timed),
 *                                    then written by the C3D writer to the file OUT
 *                                    (each take over the last; /dev/shm/... keeps it in
 *                                    memory); the checksum is an FNV-1a hash of the
 *                                    bytes written
 *   bench_io rawwrite DIR OUT        the bytes of every *.c3d (read first, not timed)
 *                                    written to OUT the same way
 *   bench_io rawtouch DIR OUT        rawwrite, each take's coordinates read from memory
 *                                    before its bytes are written: the least any
 *                                    writer of the takes must do more than rawwrite
 *                                    (the doubles are 1.5 times the bytes written)
 *   bench_io --repeat N c3dwrite|rawwrite|rawtouch DIR OUT
 *                                    the files written N times over (N = 0: loaded
 *                                    only); both modes load the takes and the bytes,
 *                                    so their whole commands differ by the writing
 *                                    alone (hyperfine of N = 0, c3dwrite and
 *                                    rawwrite gives the writing's share of each)
 *
 * Prints one line: files, bytes, seconds (wall and CPU of the process), MB/s,
 * and a checksum of the values read (sum of finite data cells, count of
 * empty cells) so a peer reading the same files can show it got the same
 * numbers.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include "bench_files.h"
#include "gelos_c3d.h"
#include "gelos_motive.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static uint64_t fnv(uint64_t h, const unsigned char *p, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ull;
    }
    return h;
}

/* The checksum of a Motive file's cells: the sum of those with a value, the
 * count of the empty ones (NaN). Four running sums (cell k in sum k % 4)
 * and no branch, as c3d_sum. */
static double csv_sum(const double *v, size_t n, size_t *empty)
{
    double s[4] = {0, 0, 0, 0};
    size_t k, j, e = 0;
    for (k = 0; k + 4 <= n; k += 4)
        for (j = 0; j < 4; j++) {
            int none = isnan(v[k + j]);
            s[j] += none ? 0.0 : v[k + j];
            e += (size_t)none;
        }
    for (j = 0; k < n; k++, j++) {
        int none = isnan(v[k]);
        s[j] += none ? 0.0 : v[k];
        e += (size_t)none;
    }
    *empty += e;
    return (s[0] + s[1]) + (s[2] + s[3]);
}

/* The checksum of a file's points: x + y + z of the points with a sample,
 * the count of those without. Four running sums (point k in sum k % 4)
 * and no branch, two points a step in SSE2 where there is SSE2, so that the
 * sum is not a large part of the reading's time (one running sum waits
 * for each addition before the next); the same sums either way. */
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define BENCH_AVX512 1
/* c3d_sum's four sums, four points a step in AVX-512 (lane j of acc is
 * sum j): the same sums. Returns the points it took (a multiple of 4). */
__attribute__((target("avx512f,avx512dq,avx512vl,popcnt"))) static size_t
c3d_sum_avx512(const float *p, size_t np, double s[4], size_t *empty)
{
    const __m512i ixy = _mm512_setr_epi64(0, 4, 8, 12, 1, 5, 9, 13);
    const __m512i izr = _mm512_setr_epi64(2, 6, 10, 14, 3, 7, 11, 15);
    __m256d acc = _mm256_setzero_pd();
    size_t k, e = 0;
    for (k = 0; k + 4 <= np; k += 4, p += 16) {
        __m512 v = _mm512_loadu_ps(p);
        __m512d d0 = _mm512_cvtps_pd(_mm512_castps512_ps256(v));
        __m512d d1 =
            _mm512_cvtps_pd(_mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(v), 1)));
        __m512d xy = _mm512_permutex2var_pd(d0, ixy, d1), zr = _mm512_permutex2var_pd(d0, izr, d1);
        __m256d sum =
            _mm256_add_pd(_mm256_add_pd(_mm512_castpd512_pd256(xy), _mm512_extractf64x4_pd(xy, 1)),
                          _mm512_castpd512_pd256(zr));
        __mmask8 none =
            _mm256_cmp_pd_mask(_mm512_extractf64x4_pd(zr, 1), _mm256_setzero_pd(), _CMP_LT_OQ);
        acc = _mm256_mask_add_pd(acc, (__mmask8)~none, acc, sum);
        e += (size_t)_mm_popcnt_u32((unsigned)none);
    }
    _mm256_storeu_pd(s, acc);
    *empty += e;
    return k;
}
#else
#define BENCH_AVX512 0
#endif

static double c3d_sum(const float *p, size_t np, size_t *empty)
{
    double s[4] = {0, 0, 0, 0};
    size_t k = 0, j, e = 0;
#if BENCH_AVX512
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
        __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("popcnt")) {
        k = c3d_sum_avx512(p, np, s, &e);
        p += 4 * k;
    }
#endif
#if defined(__SSE2__)
    __m128d acc[2] = {_mm_loadu_pd(s), _mm_loadu_pd(s + 2)};
    for (; k + 4 <= np; k += 4, p += 16)
        for (j = 0; j < 2; j++) {
            __m128 a = _mm_loadu_ps(p + 8 * j), b = _mm_loadu_ps(p + 8 * j + 4);
            __m128 xy = _mm_shuffle_ps(a, b, _MM_SHUFFLE(1, 0, 1, 0));   /* x0 y0 x1 y1 */
            __m128 zr = _mm_shuffle_ps(a, b, _MM_SHUFFLE(3, 2, 3, 2));   /* z0 r0 z1 r1 */
            __m128 xx = _mm_shuffle_ps(xy, xy, _MM_SHUFFLE(3, 1, 2, 0)); /* x0 x1 y0 y1 */
            __m128 zz = _mm_shuffle_ps(zr, zr, _MM_SHUFFLE(3, 1, 2, 0)); /* z0 z1 r0 r1 */
            __m128d x = _mm_cvtps_pd(xx), y = _mm_cvtps_pd(_mm_movehl_ps(xx, xx));
            __m128d z = _mm_cvtps_pd(zz), r = _mm_cvtps_pd(_mm_movehl_ps(zz, zz));
            __m128d none = _mm_cmplt_pd(r, _mm_setzero_pd());
            unsigned m = (unsigned)_mm_movemask_pd(none);
            acc[j] = _mm_add_pd(acc[j], _mm_andnot_pd(none, _mm_add_pd(_mm_add_pd(x, y), z)));
            e += (m & 1u) + (m >> 1);
        }
    _mm_storeu_pd(s, acc[0]);
    _mm_storeu_pd(s + 2, acc[1]);
#endif
    for (; k + 4 <= np; k += 4, p += 16)
        for (j = 0; j < 4; j++) {
            int none = p[4 * j + 3] < 0;
            double v = (double)p[4 * j] + p[4 * j + 1] + p[4 * j + 2];
            s[j] += none ? 0.0 : v;
            e += (size_t)none;
        }
    for (j = 0; k < np; k++, j++, p += 4) {
        int none = p[3] < 0;
        s[j] += none ? 0.0 : (double)p[0] + p[1] + p[2];
        e += (size_t)none;
    }
    *empty += e;
    return (s[0] + s[1]) + (s[2] + s[3]);
}

/* Every coordinate of a take read, four running sums (rawtouch). */
static double take_touch(const gelos_take *t)
{
    const double *p = t->xyz;
    size_t k, n = t->n_frames * t->n_markers * 3;
    double s[4] = {0, 0, 0, 0};
    for (k = 0; k + 4 <= n; k += 4)
        for (int j = 0; j < 4; j++)
            s[j] += p[k + j];
    for (; k < n; k++)
        s[0] += p[k];
    return (s[0] + s[1]) + (s[2] + s[3]);
}

/* Writing: takes and bytes prepared untimed, then one of them written to OUT
 * (/dev/null by default) `repeat` times over; raw: 0 the C3D writer, 1 the
 * bytes, 2 the bytes after take_touch. */
static int bench_write(char **files, size_t n, int raw, const char *out, unsigned long repeat)
{
    static volatile double touched;
    gelos_take *takes = calloc(n, sizeof *takes);
    unsigned char **bufs = calloc(n, sizeof *bufs);
    size_t *lens = calloc(n, sizeof *lens), bytes = 0, i;
    unsigned long r;
    uint64_t h = 1469598103934665603ull;
    double t0, t, c0, ct;
    for (i = 0; i < n; i++) {
        gelos_diag d;
        FILE *f = fopen(files[i], "rb");
        struct stat sb;
        gelos_diag_init(&d);
        stat(files[i], &sb);
        bufs[i] = malloc((size_t)sb.st_size + 1);
        lens[i] = f ? fread(bufs[i], 1, (size_t)sb.st_size, f) : 0;
        if (f)
            fclose(f);
        if (gelos_c3d_load_take(files[i], &takes[i], &d)) {
            fprintf(stderr, "bench_io: %s: %s\n", files[i], d.message);
            return 1;
        }
    }
    t0 = now();
    c0 = cpu_now();
    for (r = 0; r < repeat * n; r++) {
        gelos_diag d;
        FILE *dn = fopen(out, "wb");
        i = r % n;
        gelos_diag_init(&d);
        if (!dn) {
            fprintf(stderr, "bench_io: cannot write %s\n", out);
            return 1;
        }
        if (raw) {
            if (raw == 2)
                touched += take_touch(&takes[i]);
            fwrite(bufs[i], 1, lens[i], dn);
        } else if (gelos_c3d_write_take_file(dn, &takes[i], &d)) {
            fprintf(stderr, "bench_io: writing %s: %s\n", files[i], d.message);
            return 1;
        }
        fclose(dn);
    }
    t = now() - t0;
    ct = cpu_now() - c0;
    for (i = 0; i < n; i++) {
        if (raw) {
            h = fnv(h, bufs[i], lens[i]);
            bytes += lens[i];
        } else {
            char *mb = NULL;
            size_t ml = 0;
            FILE *ms = open_memstream(&mb, &ml);
            gelos_diag d;
            gelos_diag_init(&d);
            gelos_c3d_write_take_file(ms, &takes[i], &d);
            fclose(ms);
            h = fnv(h, (const unsigned char *)mb, ml);
            bytes += ml;
            free(mb);
        }
        free(bufs[i]);
        gelos_take_free(&takes[i]);
    }
    bytes *= repeat;
    printf("%s files=%zu bytes=%zu seconds=%.4f cpu=%.4f MBps=%.1f sum=%016llx empty=0\n",
           raw == 2 ? "rawtouch"
           : raw    ? "rawwrite"
                    : "c3dwrite",
           n * repeat, bytes, t, ct, t > 0 ? (double)bytes / 1e6 / t : 0.0, (unsigned long long)h);
    free(takes);
    free(bufs);
    free(lens);
    return 0;
}

int main(int argc, char **argv)
{
    size_t n = 0, i, bytes = 0, empty = 0;
    double sum = 0, t0, t, c0, ct;
    char **files;
    const char *mode;
    unsigned long repeat = 1;
    gelos_motive_read_opts mo = {1, 0};
    if (argc >= 4 && strcmp(argv[1], "--no-wide") == 0) {
        mo.no_wide = 1;
        argv++;
        argc--;
    }
    if (argc == 5 && strcmp(argv[1], "--threads") == 0) {
        mo.threads = (unsigned)strtoul(argv[2], NULL, 10);
        argv += 2;
        argc -= 2;
    } else if (argc == 6 && strcmp(argv[1], "--repeat") == 0) {
        repeat = strtoul(argv[2], NULL, 10);
        argv += 2;
        argc -= 2;
    }
    if (argc != 3 && !(argc == 4 && (strstr(argv[1], "write") || strstr(argv[1], "touch")))) {
        fprintf(stderr, "usage: bench_io [--no-wide] [--threads N] csv|c3d|raw DIR | [--repeat N] "
                        "c3dwrite|rawwrite|rawtouch DIR [OUT]\n");
        return 2;
    }
    mode = argv[1];
    files = bench_list_files(argv[2], strcmp(mode, "csv") == 0 ? ".csv" : ".c3d", &n);
    if (!files || !n) {
        fprintf(stderr, "bench_io: no files in %s\n", argv[2]);
        return 1;
    }
    if (strcmp(mode, "c3dwrite") == 0 || strcmp(mode, "rawwrite") == 0 ||
        strcmp(mode, "rawtouch") == 0)
        return bench_write(files, n,
                           strcmp(mode, "rawtouch") == 0   ? 2
                           : strcmp(mode, "rawwrite") == 0 ? 1
                                                           : 0,
                           argc == 4 ? argv[3] : "/dev/null", repeat);
    t0 = now();
    c0 = cpu_now();
    for (i = 0; i < n; i++) {
        gelos_diag d;
        struct stat sb;
        gelos_diag_init(&d);
        if (stat(files[i], &sb) == 0)
            bytes += (size_t)sb.st_size;
        if (strcmp(mode, "csv") == 0) {
            gelos_motive *m;
            size_t nc;
            if (gelos_motive_read_path_opts(files[i], &mo, &m, &d)) {
                fprintf(stderr, "bench_io: %s: %s\n", files[i], d.message);
                return 1;
            }
            nc = m->n_frames * m->n_columns;
            sum += csv_sum(m->data, nc, &empty);
            gelos_motive_free(m);
        } else if (strcmp(mode, "c3d") == 0) {
            gelos_c3d *c;
            size_t np;
            if (gelos_c3d_read_path(files[i], &c, &d)) {
                fprintf(stderr, "bench_io: %s: %s\n", files[i], d.message);
                return 1;
            }
            np = c->n_frames * c->n_points;
            sum += c3d_sum(c->points, np, &empty);
            gelos_c3d_free(c);
        } else {
            FILE *f = fopen(files[i], "rb");
            char *buf = malloc((size_t)sb.st_size + 1);
            size_t got = f ? fread(buf, 1, (size_t)sb.st_size, f) : 0;
            size_t k;
            for (k = 0; k < got; k += 4096)
                sum += (unsigned char)buf[k];
            if (f)
                fclose(f);
            free(buf);
        }
    }
    t = now() - t0;
    ct = cpu_now() - c0;
    printf("%s files=%zu bytes=%zu seconds=%.4f cpu=%.4f MBps=%.1f sum=%.10e empty=%zu\n", mode, n,
           bytes, t, ct, (double)bytes / 1e6 / t, sum, empty);
    for (i = 0; i < n; i++)
        free(files[i]);
    free(files);
    return 0;
}
