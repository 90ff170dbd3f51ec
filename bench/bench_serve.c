/* Load on gelos serve: N clients (libmodbus) each reading the current frame
 * (122 input registers) as fast as the server answers, and a monitor that
 * reads every frame's publish time from the ring at 20 Hz. Prints requests
 * per second, request latency and the publish-time jitter under that load.
 * Usage: bench_serve PORT [CLIENTS [SECONDS]]   (loopback only; at most 64
 * clients, 60 s and 10 million requests) */
#include <math.h>
#include <modbus.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gelos_serve.h"

#define MAX_LAT 200000
#define MAX_REQUESTS 10000000L

static int port;
static double seconds;

typedef struct worker {
    pthread_t th;
    long requests, errors;
    double *lat;
    size_t n_lat;
} worker;

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static modbus_t *connect_local(void)
{
    modbus_t *mb = modbus_new_tcp("127.0.0.1", port);
    if (mb && modbus_connect(mb) == 0)
        return mb;
    if (mb)
        modbus_free(mb);
    return NULL;
}

static void *client(void *arg)
{
    worker *w = arg;
    uint16_t r[GELOS_SERVE_FRAME_REGS];
    modbus_t *mb = connect_local();
    double end = now() + seconds;
    if (!mb) {
        w->errors++;
        return NULL;
    }
    while (w->requests + w->errors < MAX_REQUESTS) {
        double t0 = now();
        if (t0 >= end)
            break;
        if (modbus_read_input_registers(mb, GELOS_SERVE_IR_CURRENT, GELOS_SERVE_FRAME_REGS, r) !=
            GELOS_SERVE_FRAME_REGS) {
            w->errors++;
            continue;
        }
        w->requests++;
        if (w->n_lat < MAX_LAT)
            w->lat[w->n_lat++] = now() - t0;
    }
    modbus_close(mb);
    modbus_free(mb);
    return NULL;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double pct(const double *v, size_t n, double p)
{
    return n ? v[(size_t)(p * (double)(n - 1))] : NAN;
}

int main(int argc, char **argv)
{
    int n_clients, i;
    worker *w;
    modbus_t *mon;
    uint16_t st[GELOS_SERVE_IR_STATUS_COUNT], r[GELOS_SERVE_FRAME_REGS];
    uint32_t first = 0, last = 0;
    double *off, *lat, t_end, t_start;
    size_t n_off = 0, n_lat = 0, cap_off;
    long requests = 0, errors = 0, lost = 0;
    if (argc < 2) {
        fprintf(stderr, "usage: bench_serve PORT [CLIENTS [SECONDS]]\n");
        return 2;
    }
    port = atoi(argv[1]);
    n_clients = argc > 2 ? atoi(argv[2]) : 8;
    seconds = argc > 3 ? atof(argv[3]) : 5;
    if (port <= 0 || n_clients < 1 || n_clients > 64 || !(seconds > 0 && seconds <= 60)) {
        fprintf(stderr, "bench_serve: 1-64 clients, 0-60 s\n");
        return 2;
    }
    cap_off = (size_t)(seconds * 100) + 200;
    w = calloc((size_t)n_clients, sizeof *w);
    off = calloc(cap_off, sizeof *off);
    mon = connect_local();
    if (!w || !off || !mon) {
        fprintf(stderr, "bench_serve: cannot connect to 127.0.0.1:%d\n", port);
        return 1;
    }
    for (i = 0; i < n_clients; i++) {
        w[i].lat = malloc(MAX_LAT * sizeof *w[i].lat);
        if (!w[i].lat || pthread_create(&w[i].th, NULL, client, &w[i]))
            return 1;
    }
    t_start = now();
    t_end = t_start + seconds;
    while (now() < t_end) {
        uint32_t c, k;
        struct timespec pause = {0, 50000000L};
        if (modbus_read_input_registers(mon, 0, GELOS_SERVE_IR_STATUS_COUNT, st) !=
            GELOS_SERVE_IR_STATUS_COUNT)
            continue;
        c = gelos_serve_u32(st + GELOS_SERVE_IR_FRAME);
        if (!first)
            first = last = c;
        for (k = last + 1; k <= c; k++) {
            int slot = GELOS_SERVE_IR_RING + GELOS_SERVE_RING_STRIDE * (int)(k % 32);
            if (k + 30 < c ||
                modbus_read_input_registers(mon, slot, GELOS_SERVE_FRAME_REGS, r) !=
                    GELOS_SERVE_FRAME_REGS ||
                gelos_serve_u32(r) != k) {
                lost++;
                continue;
            }
            /* distance from the 10 ms grid, anchored at the first frame */
            if (n_off < cap_off)
                off[n_off++] = (double)gelos_serve_u32(r + GELOS_SERVE_FR_TIME_US) -
                               10000.0 * (double)(k - first);
        }
        last = c;
        nanosleep(&pause, NULL);
    }
    for (i = 0; i < n_clients; i++) {
        pthread_join(w[i].th, NULL);
        requests += w[i].requests;
        errors += w[i].errors;
    }
    lat = malloc((size_t)n_clients * MAX_LAT * sizeof *lat);
    if (!lat)
        return 1;
    for (i = 0; i < n_clients; i++) {
        memcpy(lat + n_lat, w[i].lat, w[i].n_lat * sizeof *lat);
        n_lat += w[i].n_lat;
    }
    qsort(lat, n_lat, sizeof *lat, cmp);
    qsort(off, n_off, sizeof *off, cmp);
    {
        double base = n_off ? off[0] : 0;
        size_t j;
        for (j = 0; j < n_off; j++)
            off[j] -= base;
    }
    printf("clients %d, %.1f s: %ld requests of 122 registers, %.0f requests/s, %ld errors\n",
           n_clients, seconds, requests, (double)requests / seconds, errors);
    printf("request latency: median %.3f ms, p99 %.3f ms, max %.3f ms\n",
           1e3 * pct(lat, n_lat, 0.5), 1e3 * pct(lat, n_lat, 0.99), 1e3 * pct(lat, n_lat, 1.0));
    printf("publish jitter (from the 10 ms grid) over %zu frames: median %.0f us, p99 %.0f us, "
           "max %.0f us; %ld frames missed by the 20 Hz monitor; frames %u to %u\n",
           n_off, pct(off, n_off, 0.5), pct(off, n_off, 0.99), pct(off, n_off, 1.0), lost,
           (unsigned)first, (unsigned)last);
    modbus_close(mon);
    modbus_free(mon);
    for (i = 0; i < n_clients; i++)
        free(w[i].lat);
    free(w);
    free(off);
    free(lat);
    return errors ? 1 : 0;
}
