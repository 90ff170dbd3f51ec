/* gelos — the Modbus TCP server: publisher thread and select() loop.
 *
 * libmodbus's own server loop (modbus_receive, then modbus_reply) assumes one
 * well-behaved client at a time: modbus_receive blocks until the rest of a
 * half-sent request arrives (or its byte timeout), it sizes a request from
 * the function code rather than the MBAP length field, and modbus_reply
 * sleeps for the response timeout and flushes the socket before some
 * exceptions. So the loop here hands a client's socket to modbus_receive
 * only once the whole frame the MBAP header announces is in the kernel's
 * buffer (MSG_PEEK; SO_RCVLOWAT makes select() wait for the rest), checks
 * that length against the function code, answers the exceptions it can
 * decide itself with modbus_reply_exception, and lets modbus_reply do
 * everything else on the shared modbus_mapping_t. Sockets are
 * non-blocking: a reply that does not fit in a client's send buffer closes
 * that client.
 */
#include "gelos_serve.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <modbus.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdatomic.h>
#include <string.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#define MBAP_LEN 7
#define MAX_ADU 260
#define AHEAD 40     /* frames prepared before they are due (a command replaces them) */
#define QUEUE_LEN 64 /* frames a pull may deliver at once, plus AHEAD */
#define PERIOD_NS (1000000000L / GELOS_SERVE_RATE)
#define LATE_NS 2000000L
#define REQUESTS_PER_TURN 8

typedef struct client {
    int fd;
    int lowat;        /* SO_RCVLOWAT now set, 1 when none */
    double partial_t; /* when the pending partial frame was first seen, 0 = none */
} client;

struct gelos_serve {
    modbus_t *ctx; /* the listening context; answers go to the client set into it */
    modbus_mapping_t *map;
    pthread_mutex_t lock; /* map, the command hand-over, stats */
    gelos_serve_source src;
    int have_src;
    int listen_fd;
    int wake[2];
    atomic_int stopping;
    unsigned port;
    double idle_timeout;
    int want_realtime;
    size_t max_clients, n_clients;
    client *clients;
    struct timespec t0;

    /* command hand-over, under lock */
    uint16_t seq_seen;
    int cmd_pending;
    uint16_t cmd_seq, cmd;
    gelos_serve_laugh cmd_laugh;

    gelos_serve_stats stats;

    /* publisher and preparer; the queue between them under lock */
    pthread_t thread, prep_thread;
    int thread_started, prep_started;
    gelos_status pub_status;
    gelos_diag pub_diag;
    gelos_serve_frame queue[QUEUE_LEN];
    size_t q_head, q_count;
    gelos_serve_frame pulled[QUEUE_LEN]; /* the preparer's, outside the lock */
    uint32_t laugh_len_ms;
};

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static int64_t ts_diff_ns(const struct timespec *a, const struct timespec *b)
{
    return (int64_t)(a->tv_sec - b->tv_sec) * 1000000000LL + (a->tv_nsec - b->tv_nsec);
}

static void ts_add_ns(struct timespec *t, long ns)
{
    t->tv_nsec += ns;
    while (t->tv_nsec >= 1000000000L) {
        t->tv_nsec -= 1000000000L;
        t->tv_sec++;
    }
}

/* ---- encoding ------------------------------------------------------------ */

static uint16_t enc16(double v, double scale, int *clipped)
{
    double x;
    if (!isfinite(v))
        return (uint16_t)GELOS_SERVE_MISSING;
    x = nearbyint(v * scale);
    if (x > 32767.0) {
        *clipped = 1;
        x = 32767.0;
    } else if (x < -32767.0) {
        *clipped = 1;
        x = -32767.0;
    }
    return (uint16_t)(int16_t)x;
}

static void put32(uint16_t *r, uint32_t v)
{
    r[0] = (uint16_t)(v >> 16);
    r[1] = (uint16_t)(v & 0xffffu);
}

static void enc32(uint16_t *r, double v, double scale, int *clipped)
{
    double x;
    int32_t i;
    if (!isfinite(v)) {
        put32(r, 0x80000000u);
        return;
    }
    x = nearbyint(v * scale);
    if (x > 2147483647.0) {
        *clipped = 1;
        x = 2147483647.0;
    } else if (x < -2147483647.0) {
        *clipped = 1;
        x = -2147483647.0;
    }
    i = (int32_t)x;
    put32(r, (uint32_t)i);
}

int gelos_serve_encode_frame(const gelos_serve_frame *f, size_t n_markers, size_t n_pcs,
                             uint32_t counter, uint32_t time_us, uint16_t *regs)
{
    int clipped = 0;
    size_t i, a;
    if (n_markers > GELOS_SERVE_MAX_MARKERS)
        n_markers = GELOS_SERVE_MAX_MARKERS;
    if (n_pcs > GELOS_SERVE_MAX_PCS)
        n_pcs = GELOS_SERVE_MAX_PCS;
    memset(regs, 0, GELOS_SERVE_FRAME_REGS * sizeof *regs);
    put32(regs + GELOS_SERVE_FR_COUNTER, counter);
    put32(regs + GELOS_SERVE_FR_TIME_US, time_us);
    regs[GELOS_SERVE_FR_LAUGH_FRAME] =
        (uint16_t)(f->laughing ? (f->laugh_frame > 65535u ? 65535u : f->laugh_frame) : 0);
    for (a = 0; a < 3; a++) {
        regs[GELOS_SERVE_FR_ROTATION + a] = enc16(f->head_euler[a], 100.0, &clipped);
        enc32(regs + GELOS_SERVE_FR_TRANSLATION + 2 * a, f->head_pos[a], 100.0, &clipped);
    }
    for (i = 0; i < n_markers; i++)
        for (a = 0; a < 3; a++)
            regs[GELOS_SERVE_FR_MARKERS + 3 * i + a] = enc16(f->markers[i][a], 100.0, &clipped);
    for (i = 0; i < n_pcs; i++)
        regs[GELOS_SERVE_FR_PCS + i] = enc16(f->pcs[i], 100.0, &clipped);
    regs[GELOS_SERVE_FR_FLAGS] = (uint16_t)((f->laughing ? GELOS_SERVE_FLAG_LAUGHING : 0) |
                                            (clipped ? GELOS_SERVE_FLAG_CLIPPED : 0));
    return clipped;
}

/* ---- publisher and preparer ----------------------------------------------- */

/* The preparer: pull frames from the source until AHEAD are queued, the
 * pull itself made outside the lock (into s->pulled), so the publisher is
 * never held up by the source. The preparer's thread only. */
static gelos_status refill(gelos_serve *s)
{
    for (;;) {
        size_t want, n = 0, i;
        gelos_status st;
        pthread_mutex_lock(&s->lock);
        want = s->q_count < AHEAD ? QUEUE_LEN - s->q_count : 0;
        pthread_mutex_unlock(&s->lock);
        if (!want || atomic_load(&s->stopping))
            return GELOS_OK;
        st = s->src.pull(s->src.ud, s->pulled, want, &n, &s->pub_diag);
        if (st)
            return st;
        if (n == 0 || n > want)
            return gelos_diag_set(&s->pub_diag, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                  "the frame source gave %zu frames for a block of %zu", n, want);
        pthread_mutex_lock(&s->lock);
        for (i = 0; i < n && s->q_count < QUEUE_LEN; i++, s->q_count++)
            s->queue[(s->q_head + s->q_count) % QUEUE_LEN] = s->pulled[i];
        pthread_mutex_unlock(&s->lock);
    }
}

/* Publish the next queued frame as frame `counter`: taken from the queue
 * and written into the registers in one step under the lock, so a command
 * acknowledged (take_command) is never followed by a frame it replaced.
 * 0 when the queue is empty. */
static int publish_next(gelos_serve *s, uint32_t counter, const struct timespec *at)
{
    uint16_t regs[GELOS_SERVE_FRAME_REGS];
    uint16_t *ir = s->map->tab_input_registers;
    int64_t us = ts_diff_ns(at, &s->t0) / 1000;
    const gelos_serve_frame *f;
    pthread_mutex_lock(&s->lock);
    if (!s->q_count) {
        pthread_mutex_unlock(&s->lock);
        return 0;
    }
    f = &s->queue[s->q_head];
    gelos_serve_encode_frame(f, s->src.n_markers, s->src.n_pcs, counter, (uint32_t)us, regs);
    memcpy(ir + GELOS_SERVE_IR_CURRENT, regs, sizeof regs);
    memcpy(ir + GELOS_SERVE_IR_RING + GELOS_SERVE_RING_STRIDE * (counter % GELOS_SERVE_RING_LENGTH),
           regs, sizeof regs);
    ir[GELOS_SERVE_IR_STATE] = (uint16_t)(f->laughing ? 1 : 0);
    put32(ir + GELOS_SERVE_IR_FRAME, counter);
    put32(ir + GELOS_SERVE_IR_LAUGH_TIME_MS,
          f->laughing ? f->laugh_frame * (1000u / GELOS_SERVE_RATE) : 0);
    put32(ir + GELOS_SERVE_IR_LAUGH_LENGTH_MS, f->laughing ? s->laugh_len_ms : 0);
    s->q_head = (s->q_head + 1) % QUEUE_LEN;
    s->q_count--;
    s->stats.frames++;
    pthread_mutex_unlock(&s->lock);
    return 1;
}

/* Act on a command the server loop handed over: start or stop a laugh,
 * pull its first frames, then, in one step under the lock, replace the
 * frames queued ahead with them and acknowledge the sequence number, so
 * the first frame published after the acknowledgement is the new one's
 * first. The preparer's thread only; an error is the source's. */
static gelos_status take_command(gelos_serve *s)
{
    int pending, swap = 0;
    uint16_t seq, cmd, result = GELOS_SERVE_RESULT_OK;
    gelos_serve_laugh p;
    size_t n = 0, n0 = 0, i;
    gelos_status st = GELOS_OK;
    pthread_mutex_lock(&s->lock);
    pending = s->cmd_pending;
    seq = s->cmd_seq;
    cmd = s->cmd;
    p = s->cmd_laugh;
    s->cmd_pending = 0;
    pthread_mutex_unlock(&s->lock);
    if (!pending)
        return GELOS_OK;
    if (cmd == GELOS_SERVE_CMD_LAUGH) {
        gelos_diag d;
        gelos_diag_init(&d);
        if (s->src.start(s->src.ud, &p, &n, &d) == GELOS_OK)
            swap = 1;
        else
            result = GELOS_SERVE_RESULT_REFUSED;
    } else if (cmd == GELOS_SERVE_CMD_STOP) {
        if (s->src.stop)
            s->src.stop(s->src.ud);
        swap = 1;
    } else if (cmd != GELOS_SERVE_CMD_NONE) {
        result = GELOS_SERVE_RESULT_UNKNOWN;
    }
    if (swap && (st = s->src.pull(s->src.ud, s->pulled, AHEAD, &n0, &s->pub_diag)) == GELOS_OK &&
        (n0 == 0 || n0 > AHEAD))
        st = gelos_diag_set(&s->pub_diag, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                            "the frame source gave %zu frames for a block of %d", n0, AHEAD);
    if (st)
        return st;
    pthread_mutex_lock(&s->lock);
    if (swap) { /* the frames prepared ahead are dropped */
        s->q_head = 0;
        s->q_count = n0;
        for (i = 0; i < n0; i++)
            s->queue[i] = s->pulled[i];
        if (cmd == GELOS_SERVE_CMD_LAUGH)
            s->laugh_len_ms = (uint32_t)(n > UINT32_MAX / 10 ? UINT32_MAX : n * 10);
    }
    s->map->tab_input_registers[GELOS_SERVE_IR_ACK] = seq;
    s->map->tab_input_registers[GELOS_SERVE_IR_RESULT] = result;
    if (cmd == GELOS_SERVE_CMD_LAUGH && result == GELOS_SERVE_RESULT_OK) {
        s->stats.laughs++;
        s->map->tab_input_registers[GELOS_SERVE_IR_LAUGHS] = (uint16_t)s->stats.laughs;
    }
    pthread_mutex_unlock(&s->lock);
    return GELOS_OK;
}

/* The preparer's thread: commands (a laugh's generation may take longer
 * than a frame) and the source's frames, polled every millisecond; it
 * stops the server when the source fails. */
static void *preparer(void *arg)
{
    gelos_serve *s = arg;
    gelos_status st = GELOS_OK;
    while (!st && !atomic_load(&s->stopping)) {
        struct timespec nap = {0, 1000000L};
        if (!(st = take_command(s)))
            st = refill(s);
        if (!st)
            nanosleep(&nap, NULL);
    }
    if (st) {
        s->pub_status = st;
        gelos_serve_stop(s);
    }
    return NULL;
}

/* The publisher's thread: one frame every 10 ms on absolute deadlines,
 * taken from the queue; when the preparer has none ready, the tick passes
 * without a frame (counted late), so a frame counter always names one
 * frame of the source. */
static void *publisher(void *arg)
{
    gelos_serve *s = arg;
    struct timespec next, at;
    uint32_t counter = 0;
    int started = 0;
    if (s->want_realtime) {
        struct sched_param sp;
        memset(&sp, 0, sizeof sp);
        sp.sched_priority = 10;
        if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0) {
            pthread_mutex_lock(&s->lock);
            s->stats.realtime = 1;
            pthread_mutex_unlock(&s->lock);
        }
    }
    clock_gettime(CLOCK_MONOTONIC, &next);
    while (!atomic_load(&s->stopping)) {
        int rc, ready, late;
        ts_add_ns(&next, PERIOD_NS);
        do
            rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);
        while (rc == EINTR && !atomic_load(&s->stopping));
        clock_gettime(CLOCK_MONOTONIC, &at);
        ready = publish_next(s, counter + 1, &at);
        if (!ready && !started)
            continue; /* nothing prepared yet: the first frame is not due */
        started = 1;
        if (ready)
            counter++;
        late = ts_diff_ns(&at, &next) > LATE_NS;
        if (late || !ready) {
            pthread_mutex_lock(&s->lock);
            s->stats.late++;
            pthread_mutex_unlock(&s->lock);
        }
        /* After a long stall (a suspended process) restart the clock
         * rather than publishing a burst of frames. */
        if (late && ts_diff_ns(&at, &next) > 10 * PERIOD_NS)
            next = at;
    }
    return NULL;
}

/* ---- server loop ----------------------------------------------------------- */

static void drop_client(gelos_serve *s, size_t i)
{
    close(s->clients[i].fd);
    s->clients[i] = s->clients[--s->n_clients];
}

static void set_lowat(client *c, int n)
{
    if (c->lowat != n && setsockopt(c->fd, SOL_SOCKET, SO_RCVLOWAT, &n, sizeof n) == 0)
        c->lowat = n;
}

/* The PDU length (function code included) libmodbus reads for a request of
 * the functions served (03, 04, 06, 16), `avail` bytes of it present;
 * 0 for the others. */
static size_t pdu_length(const uint8_t *pdu, size_t avail)
{
    switch (pdu[0]) {
    case MODBUS_FC_READ_HOLDING_REGISTERS:
    case MODBUS_FC_READ_INPUT_REGISTERS:
    case MODBUS_FC_WRITE_SINGLE_REGISTER:
        return 5;
    case MODBUS_FC_WRITE_MULTIPLE_REGISTERS:
        return avail >= 6 ? 6 + (size_t)pdu[5] : 1;
    default:
        return 0;
    }
}

static int hr_value_ok(unsigned addr, unsigned v)
{
    switch (addr) {
    case GELOS_SERVE_HR_COMMAND:
        return v <= GELOS_SERVE_CMD_STOP;
    case GELOS_SERVE_HR_OSCILLATIONS:
        return v <= 50;
    case GELOS_SERVE_HR_DURATION_MS:
        return v == 0 || (v >= 100 && v <= 60000);
    case GELOS_SERVE_HR_SPEED:
        return v == 0 || (v >= 25 && v <= 400);
    case GELOS_SERVE_HR_PRESET:
        return v <= GELOS_SERVE_PRESET_CBC;
    case GELOS_SERVE_HR_BLINKS:
        return v <= 1;
    default:
        return 1;
    }
}

/* Under lock, after a write: a changed sequence number hands the command
 * over to the publisher. */
static void check_command(gelos_serve *s)
{
    const uint16_t *hr = s->map->tab_registers;
    gelos_serve_laugh *p = &s->cmd_laugh;
    if (hr[GELOS_SERVE_HR_SEQ] == s->seq_seen)
        return;
    s->seq_seen = hr[GELOS_SERVE_HR_SEQ];
    s->cmd_seq = s->seq_seen;
    s->cmd = hr[GELOS_SERVE_HR_COMMAND];
    p->oscillations = hr[GELOS_SERVE_HR_OSCILLATIONS];
    p->duration = hr[GELOS_SERVE_HR_DURATION_MS] / 1000.0;
    p->speed = hr[GELOS_SERVE_HR_SPEED] ? hr[GELOS_SERVE_HR_SPEED] / 100.0 : 1.0;
    p->preset = (gelos_serve_preset)hr[GELOS_SERVE_HR_PRESET];
    p->blinks = hr[GELOS_SERVE_HR_BLINKS] != 0;
    p->seed = gelos_serve_u32(hr + GELOS_SERVE_HR_SEED);
    s->cmd_pending = 1;
}

/* Answer one complete request; -1 when the client must be closed. */
static int answer(gelos_serve *s, const uint8_t *req, int len)
{
    const uint8_t *pdu = req + MBAP_LEN;
    unsigned fc = pdu[0], addr = ((unsigned)pdu[1] << 8) | pdu[2];
    unsigned count = ((unsigned)pdu[3] << 8) | pdu[4], i;
    int exc = 0, rc, write = 0;
    switch (fc) {
    case MODBUS_FC_READ_HOLDING_REGISTERS:
    case MODBUS_FC_READ_INPUT_REGISTERS:
        if (count < 1 || count > MODBUS_MAX_READ_REGISTERS)
            exc = MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE;
        break;
    case MODBUS_FC_WRITE_SINGLE_REGISTER:
        write = 1;
        if (addr >= GELOS_SERVE_HR_COUNT)
            exc = MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS;
        else if (!hr_value_ok(addr, count))
            exc = MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE;
        break;
    case MODBUS_FC_WRITE_MULTIPLE_REGISTERS:
        write = 1;
        if (count < 1 || count > MODBUS_MAX_WRITE_REGISTERS || pdu[5] != 2 * count)
            exc = MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE;
        else if (addr + count > GELOS_SERVE_HR_COUNT)
            exc = MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS;
        else
            for (i = 0; i < count && !exc; i++)
                if (!hr_value_ok(addr + i, ((unsigned)pdu[6 + 2 * i] << 8) | pdu[7 + 2 * i]))
                    exc = MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE;
        break;
    default:
        exc = MODBUS_EXCEPTION_ILLEGAL_FUNCTION;
    }
    pthread_mutex_lock(&s->lock);
    if (exc) {
        rc = modbus_reply_exception(s->ctx, req, (unsigned)exc);
        s->stats.exceptions++;
    } else {
        rc = modbus_reply(s->ctx, req, len, s->map);
        /* modbus_reply's own exceptions (an address out of the map) */
        if (rc > 0 && rc <= MBAP_LEN + 2)
            s->stats.exceptions++;
        if (write)
            check_command(s);
    }
    s->stats.requests++;
    pthread_mutex_unlock(&s->lock);
    return rc < 0 ? -1 : 0;
}

/* Read and answer the complete requests waiting on client c: 0, or
 * GONE when the client closed its end, BAD when it must be closed (not
 * Modbus TCP, its replies do not fit in its socket buffer). */
enum { GONE = -1, BAD = -2 };
static int service(gelos_serve *s, client *c)
{
    uint8_t buf[MAX_ADU];
    int turn;
    for (turn = 0; turn < REQUESTS_PER_TURN; turn++) {
        ssize_t n = recv(c->fd, buf, sizeof buf, MSG_PEEK | MSG_DONTWAIT);
        size_t total, want;
        unsigned proto, len;
        int got;
        if (n == 0)
            return GONE;
        if (n < 0)
            return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR ? 0 : GONE;
        if (n < MBAP_LEN) {
            set_lowat(c, MBAP_LEN);
            goto partial;
        }
        proto = ((unsigned)buf[2] << 8) | buf[3];
        len = ((unsigned)buf[4] << 8) | buf[5];
        if (proto != 0 || len < 2 || len > MAX_ADU - 6)
            return BAD;
        total = 6 + (size_t)len;
        if ((size_t)n < total) {
            set_lowat(c, (int)total);
            goto partial;
        }
        set_lowat(c, 1);
        c->partial_t = 0;
        if (modbus_set_socket(s->ctx, c->fd) < 0)
            return BAD;
        want = pdu_length(buf + MBAP_LEN, len - 1);
        if (want == 0) {
            /* A function not served: libmodbus would read its code alone
             * and take the rest for the next request, so the frame is
             * consumed here and answered with exception 01. */
            if (recv(c->fd, buf, total, MSG_DONTWAIT) != (ssize_t)total)
                return BAD;
            got = (int)total;
        } else {
            if (want != len - 1)
                return BAD;
            got = modbus_receive(s->ctx, buf);
            if (got != (int)total)
                return BAD;
        }
        if (answer(s, buf, got) < 0)
            return errno == EPIPE || errno == ECONNRESET ? GONE : BAD;
    }
    return 0;
partial:
    if (c->partial_t == 0)
        c->partial_t = now_s();
    return 0;
}

static void accept_client(gelos_serve *s)
{
    int fd = accept(s->listen_fd, NULL, NULL), one = 1, fl;
    if (fd < 0)
        return;
    pthread_mutex_lock(&s->lock);
    s->stats.clients++;
    if (s->n_clients >= s->max_clients)
        s->stats.dropped++;
    pthread_mutex_unlock(&s->lock);
    if (s->n_clients >= s->max_clients) {
        close(fd);
        return;
    }
    fl = fcntl(fd, F_GETFL, 0);
    if (fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) < 0) {
        close(fd);
        return;
    }
    (void)fcntl(fd, F_SETFD, FD_CLOEXEC);
    (void)setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    s->clients[s->n_clients].fd = fd;
    s->clients[s->n_clients].lowat = 1;
    s->clients[s->n_clients].partial_t = 0;
    s->n_clients++;
}

static void count_drop(gelos_serve *s)
{
    pthread_mutex_lock(&s->lock);
    s->stats.dropped++;
    pthread_mutex_unlock(&s->lock);
}

gelos_status gelos_serve_run(gelos_serve *s, gelos_diag *d)
{
    sigset_t all, old;
    int rc;
    if (!s || s->thread_started)
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                              "gelos_serve_run: no server, or already run");
    /* Signals go to the caller's thread, where its handler runs. */
    sigfillset(&all);
    pthread_sigmask(SIG_BLOCK, &all, &old);
    rc = pthread_create(&s->prep_thread, NULL, preparer, s);
    if (!rc) {
        s->prep_started = 1;
        rc = pthread_create(&s->thread, NULL, publisher, s);
    }
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    if (rc) {
        if (s->prep_started) {
            atomic_store(&s->stopping, 1);
            pthread_join(s->prep_thread, NULL);
            s->prep_started = 0;
        }
        return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1,
                              "cannot start the publisher thread: %s", strerror(rc));
    }
    s->thread_started = 1;
    while (!atomic_load(&s->stopping)) {
        fd_set rs;
        struct timeval tv = {0, 100000};
        int maxfd = s->wake[0] > s->listen_fd ? s->wake[0] : s->listen_fd;
        size_t i;
        double now;
        FD_ZERO(&rs);
        FD_SET(s->wake[0], &rs);
        FD_SET(s->listen_fd, &rs);
        for (i = 0; i < s->n_clients; i++) {
            FD_SET(s->clients[i].fd, &rs);
            if (s->clients[i].fd > maxfd)
                maxfd = s->clients[i].fd;
        }
        rc = select(maxfd + 1, &rs, NULL, NULL, &tv);
        if (rc < 0) {
            if (errno == EINTR)
                continue;
            break;
        }
        if (FD_ISSET(s->wake[0], &rs))
            break;
        /* clients first, then new ones (whose slots are not in rs) */
        now = now_s();
        for (i = s->n_clients; i-- > 0;) {
            client *c = &s->clients[i];
            int r = 0;
            if (FD_ISSET(c->fd, &rs))
                r = service(s, c);
            if (r == 0 && c->partial_t > 0 && now - c->partial_t > s->idle_timeout)
                r = BAD;
            if (r < 0)
                drop_client(s, i);
            if (r == BAD)
                count_drop(s);
        }
        if (FD_ISSET(s->listen_fd, &rs))
            accept_client(s);
    }
    atomic_store(&s->stopping, 1);
    pthread_join(s->thread, NULL);
    pthread_join(s->prep_thread, NULL);
    if (s->pub_status) {
        if (d) {
            *d = s->pub_diag;
            gelos_diag_prefix(d, "frame source: ");
        }
        return s->pub_status;
    }
    return GELOS_OK;
}

void gelos_serve_stop(gelos_serve *s)
{
    char b = 1;
    ssize_t r;
    if (!s)
        return;
    atomic_store(&s->stopping, 1);
    r = write(s->wake[1], &b, 1);
    (void)r;
}

void gelos_serve_get_stats(gelos_serve *s, gelos_serve_stats *st)
{
    pthread_mutex_lock(&s->lock);
    *st = s->stats;
    pthread_mutex_unlock(&s->lock);
}

unsigned gelos_serve_port(const gelos_serve *s)
{
    return s ? s->port : 0;
}

void gelos_serve_close(gelos_serve *s)
{
    size_t i;
    if (!s)
        return;
    for (i = 0; i < s->n_clients; i++)
        close(s->clients[i].fd);
    if (s->listen_fd >= 0)
        close(s->listen_fd);
    if (s->ctx) {
        modbus_set_socket(s->ctx, -1);
        modbus_free(s->ctx);
    }
    if (s->map)
        modbus_mapping_free(s->map);
    if (s->wake[0] >= 0)
        close(s->wake[0]);
    if (s->wake[1] >= 0)
        close(s->wake[1]);
    if (s->have_src && s->src.close)
        s->src.close(s->src.ud);
    pthread_mutex_destroy(&s->lock);
    gelos_free(s->clients);
    gelos_free(s);
}

/* s->wake, the self-pipe that wakes the server loop, both ends
 * non-blocking and closed on exec. */
static gelos_status open_wake(gelos_serve *s, gelos_diag *d)
{
    int i;
    if (pipe(s->wake) < 0) {
        s->wake[0] = s->wake[1] = -1;
        return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "pipe: %s", strerror(errno));
    }
    for (i = 0; i < 2; i++) {
        (void)fcntl(s->wake[i], F_SETFL, fcntl(s->wake[i], F_GETFL, 0) | O_NONBLOCK);
        (void)fcntl(s->wake[i], F_SETFD, FD_CLOEXEC);
    }
    return GELOS_OK;
}

/* The libmodbus context and register map, and s->listen_fd listening
 * (non-blocking, closed on exec) on bind:port; s->port the port it got
 * (port 0: one the system chose). */
static gelos_status open_listener(gelos_serve *s, const char *bind, unsigned port, gelos_diag *d)
{
    struct sockaddr_in sa;
    socklen_t sl = sizeof sa;
    s->ctx = modbus_new_tcp(bind, (int)port);
    s->map = modbus_mapping_new(0, 0, GELOS_SERVE_HR_COUNT, GELOS_SERVE_IR_COUNT);
    if (!s->ctx || !s->map)
        return gelos_diag_set(d, GELOS_ERR_DEPENDENCY, NULL, 0, 0, -1, "libmodbus: %s",
                              modbus_strerror(errno));
    /* modbus_reply sleeps for the response timeout before the exceptions it
     * flushes after; those are answered here, but keep any sleep short. */
    modbus_set_response_timeout(s->ctx, 0, 1000);
    s->listen_fd = modbus_tcp_listen(s->ctx, 16);
    if (s->listen_fd < 0)
        return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "cannot listen on %s:%u: %s", bind,
                              port, modbus_strerror(errno));
    (void)fcntl(s->listen_fd, F_SETFD, FD_CLOEXEC);
    (void)fcntl(s->listen_fd, F_SETFL, fcntl(s->listen_fd, F_GETFL, 0) | O_NONBLOCK);
    if (getsockname(s->listen_fd, (struct sockaddr *)&sa, &sl) < 0)
        return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "getsockname: %s", strerror(errno));
    s->port = ntohs(sa.sin_port);
    return GELOS_OK;
}

/* The registers a client reads first: blinks on, and the source's shape
 * and the ring's layout. */
static void init_registers(gelos_serve *s, const gelos_serve_source *src)
{
    uint16_t *ir = s->map->tab_input_registers;
    s->map->tab_registers[GELOS_SERVE_HR_BLINKS] = 1;
    ir[GELOS_SERVE_IR_N_MARKERS] = (uint16_t)src->n_markers;
    ir[GELOS_SERVE_IR_N_PCS] = (uint16_t)src->n_pcs;
    ir[GELOS_SERVE_IR_RING_LENGTH] = GELOS_SERVE_RING_LENGTH;
    ir[GELOS_SERVE_IR_RING_STRIDE] = GELOS_SERVE_RING_STRIDE;
    ir[GELOS_SERVE_IR_RATE] = GELOS_SERVE_RATE;
    ir[GELOS_SERVE_IR_VERSION] = 1;
}

gelos_status gelos_serve_open(gelos_serve **out, const gelos_serve_opts *o,
                              const gelos_serve_source *src, gelos_diag *d)
{
    gelos_serve *s = NULL;
    const char *bind = o && o->bind ? o->bind : "127.0.0.1";
    unsigned port = o ? o->port : 0;
    struct in_addr ia;
    gelos_status st;
    *out = NULL;
    if (!src || !src->start || !src->pull || src->n_markers < 1 ||
        src->n_markers > GELOS_SERVE_MAX_MARKERS || src->n_pcs > GELOS_SERVE_MAX_PCS) {
        st = gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                            "a frame source needs start and pull, 1 to %d markers and at most "
                            "%d PCs",
                            GELOS_SERVE_MAX_MARKERS, GELOS_SERVE_MAX_PCS);
        if (src && src->close)
            src->close(src->ud);
        return st;
    }
    s = gelos_calloc(1, sizeof *s);
    if (!s) {
        if (src->close)
            src->close(src->ud);
        return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    }
    s->src = *src;
    s->have_src = 1;
    s->listen_fd = s->wake[0] = s->wake[1] = -1;
    {
        /* Priority inheritance: the server loop (normal priority) holding
         * the lock while the machine is busy must not hold up a real-time
         * publisher waiting for it. */
        pthread_mutexattr_t ma;
        pthread_mutexattr_init(&ma);
        (void)pthread_mutexattr_setprotocol(&ma, PTHREAD_PRIO_INHERIT);
        pthread_mutex_init(&s->lock, &ma);
        pthread_mutexattr_destroy(&ma);
    }
    atomic_init(&s->stopping, 0);
    s->max_clients = o && o->max_clients ? o->max_clients : 32;
    if (s->max_clients > FD_SETSIZE - 16)
        s->max_clients = FD_SETSIZE - 16;
    s->idle_timeout = o && o->idle_timeout > 0 ? o->idle_timeout : 5.0;
    s->want_realtime = o ? o->realtime : 0;
    s->clients = gelos_calloc(s->max_clients, sizeof *s->clients);
    if (!s->clients) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        goto fail;
    }
    if (port > 65535 || inet_pton(AF_INET, bind, &ia) != 1) {
        st = gelos_diag_set(d, GELOS_ERR_RANGE, NULL, 0, 0, -1,
                            "cannot listen on '%s' port %u: expected an IPv4 address and a port "
                            "up to 65535",
                            bind, port);
        goto fail;
    }
    if ((st = open_wake(s, d)) != GELOS_OK || (st = open_listener(s, bind, port, d)) != GELOS_OK)
        goto fail;
    init_registers(s, src);
    clock_gettime(CLOCK_MONOTONIC, &s->t0);
    *out = s;
    return GELOS_OK;
fail:
    gelos_serve_close(s);
    return st;
}
