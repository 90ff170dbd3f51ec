/* The Motive CSV reader's own work, without the kernel's: every *.csv of
 * DIR (or the one FILE) read into memory first, then each read from memory
 * by gelos_motive_read_mem_opts REPS times on one thread; the least time
 * of each file is kept (the rounds a busy machine did not disturb) and
 * their sum reported, in seconds and MB/s. With --no-wide, without the
 * AVX-512 row step.
 *
 *   bench_csv_mem [--no-wide] DIR|FILE [REPS]
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "bench_files.h"
#include "gelos_motive.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

typedef struct file {
    char *data;
    size_t n;
    double best;
} file;

static int load(const char *path, file *f)
{
    FILE *fp = fopen(path, "rb");
    long n;
    if (!fp || fseek(fp, 0, SEEK_END) != 0 || (n = ftell(fp)) < 0 || fseek(fp, 0, SEEK_SET) != 0) {
        if (fp)
            fclose(fp);
        return -1;
    }
    f->n = (size_t)n;
    f->data = malloc(f->n ? f->n : 1);
    f->best = 1e30;
    if (!f->data || fread(f->data, 1, f->n, fp) != f->n) {
        fclose(fp);
        return -1;
    }
    fclose(fp);
    return 0;
}

/* The *.csv of dir, or dir itself when it is a file. */
static char **list(const char *dir, size_t *n)
{
    struct stat sb;
    char **v;
    if (stat(dir, &sb) == 0 && S_ISREG(sb.st_mode)) {
        v = malloc(sizeof *v);
        v[0] = strdup(dir);
        *n = 1;
        return v;
    }
    return bench_list_files(dir, ".csv", n);
}

int main(int argc, char **argv)
{
    gelos_motive_read_opts o = {1, 0};
    size_t n = 0, bytes = 0;
    double sum = 0;
    char **names;
    file *fs;
    int reps;
    if (argc > 1 && strcmp(argv[1], "--no-wide") == 0) {
        o.no_wide = 1;
        argv++;
        argc--;
    }
    if (argc < 2 || argc > 3) {
        fprintf(stderr, "usage: bench_csv_mem [--no-wide] DIR|FILE [REPS]\n");
        return 2;
    }
    reps = argc == 3 ? atoi(argv[2]) : 5;
    if (!(names = list(argv[1], &n)) || !n || !(fs = calloc(n, sizeof *fs))) {
        fprintf(stderr, "bench_csv_mem: no .csv in %s\n", argv[1]);
        return 1;
    }
    for (size_t i = 0; i < n; i++) {
        if (load(names[i], &fs[i])) {
            fprintf(stderr, "bench_csv_mem: cannot read %s\n", names[i]);
            return 1;
        }
        bytes += fs[i].n;
    }
    for (int r = 0; r < reps; r++) {
        for (size_t i = 0; i < n; i++) {
            gelos_motive *m;
            gelos_diag d;
            double t0, t;
            gelos_diag_init(&d);
            t0 = now();
            if (gelos_motive_read_mem_opts(fs[i].data, fs[i].n, names[i], &o, &m, &d)) {
                fprintf(stderr, "bench_csv_mem: %s: %s\n", names[i], d.message);
                return 1;
            }
            t = now() - t0;
            gelos_motive_free(m);
            if (t < fs[i].best)
                fs[i].best = t;
        }
    }
    for (size_t i = 0; i < n; i++)
        sum += fs[i].best;
    printf("csvmem files=%zu bytes=%zu reps=%d wide=%d seconds=%.6f MBps=%.1f\n", n, bytes, reps,
           !o.no_wide, sum, (double)bytes / 1e6 / sum);
    for (size_t i = 0; i < n; i++) {
        free(fs[i].data);
        free(names[i]);
    }
    free(fs);
    free(names);
    return 0;
}
