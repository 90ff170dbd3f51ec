/* serve/: frame encoding (rounding, saturation, missing values, word
 * order), argument errors, and — given a corpus — the registers a running
 * server publishes against the frames a second take replayer over the same
 * corpus produces for the same commands: every value within half a unit of
 * the last place (0.005 mm, 0.005 deg), laughs at natural speed and at
 * half speed, and the neutral frame after a stop. Given a trained corpus
 * and a laugh `gelos generate` wrote from it (head frame), a server over
 * the generator triggered with the same parameters publishes that laugh.
 * Usage: test_serve [CORPUS [MODELS GENERATED.c3d]] */
#include <math.h>
#include <modbus.h>
#include <pthread.h>
#include <stdint.h>
#include <time.h>

#include "gelos_c3d.h"
#include "gelos_serve.h"
#include "testutil.h"

static void sleep_ms(long ms)
{
    struct timespec t = {ms / 1000, (ms % 1000) * 1000000L};
    nanosleep(&t, NULL);
}

static int16_t s16(uint16_t r)
{
    return (int16_t)r;
}

static void test_encode(void)
{
    gelos_serve_frame f;
    uint16_t r[GELOS_SERVE_FRAME_REGS];
    size_t i;
    int clipped;
    memset(&f, 0, sizeof f);
    f.head_pos[0] = -1234.567; /* int32 -123457: high word 0xFFFE */
    f.head_pos[1] = 0.004;
    f.head_pos[2] = NAN;
    f.head_euler[0] = 179.996;
    f.head_euler[1] = -45.25;
    f.head_euler[2] = NAN;
    f.markers[0][0] = 12.345;
    f.markers[0][1] = -327.67;
    f.markers[0][2] = 400; /* saturates */
    f.markers[1][0] = NAN;
    f.markers[2][0] = 99; /* past n = 2: not encoded */
    f.pcs[0] = -1.5;
    f.pcs[1] = 3; /* past k = 1 */
    f.laughing = 1;
    f.laugh_frame = 70000;
    clipped = gelos_serve_encode_frame(&f, 2, 1, 0x12345678u, 0xCAFEBABEu, r);
    CHECK(clipped == 1);
    CHECK(r[0] == 0x1234 && r[1] == 0x5678 && gelos_serve_u32(r) == 0x12345678u);
    CHECK(gelos_serve_u32(r + GELOS_SERVE_FR_TIME_US) == 0xCAFEBABEu);
    CHECK(r[GELOS_SERVE_FR_FLAGS] == (GELOS_SERVE_FLAG_LAUGHING | GELOS_SERVE_FLAG_CLIPPED));
    CHECK(r[GELOS_SERVE_FR_LAUGH_FRAME] == 65535);
    CHECK(s16(r[GELOS_SERVE_FR_ROTATION]) == 18000);
    CHECK(s16(r[GELOS_SERVE_FR_ROTATION + 1]) == -4525);
    CHECK(s16(r[GELOS_SERVE_FR_ROTATION + 2]) == GELOS_SERVE_MISSING);
    CHECK(r[GELOS_SERVE_FR_TRANSLATION] == 0xFFFE);
    CHECK((int32_t)gelos_serve_u32(r + GELOS_SERVE_FR_TRANSLATION) == -123457);
    CHECK((int32_t)gelos_serve_u32(r + GELOS_SERVE_FR_TRANSLATION + 2) == 0);
    CHECK(gelos_serve_u32(r + GELOS_SERVE_FR_TRANSLATION + 4) == 0x80000000u);
    CHECK(s16(r[GELOS_SERVE_FR_MARKERS]) == 1234 || s16(r[GELOS_SERVE_FR_MARKERS]) == 1235);
    CHECK(s16(r[GELOS_SERVE_FR_MARKERS + 1]) == -32767);
    CHECK(s16(r[GELOS_SERVE_FR_MARKERS + 2]) == 32767);
    CHECK(s16(r[GELOS_SERVE_FR_MARKERS + 3]) == GELOS_SERVE_MISSING);
    for (i = 6; i < 3 * GELOS_SERVE_MAX_MARKERS; i++)
        CHECK(r[GELOS_SERVE_FR_MARKERS + i] == 0);
    CHECK(s16(r[GELOS_SERVE_FR_PCS]) == -150);
    for (i = 1; i < GELOS_SERVE_MAX_PCS; i++)
        CHECK(r[GELOS_SERVE_FR_PCS + i] == 0);
    f.markers[0][2] = 1;
    f.laughing = 0;
    CHECK(gelos_serve_encode_frame(&f, 2, 1, 1, 0, r) == 0);
    CHECK(r[GELOS_SERVE_FR_FLAGS] == 0 && r[GELOS_SERVE_FR_LAUGH_FRAME] == 0);
    CHECK((int)GELOS_SERVE_FRAME_REGS <= MODBUS_MAX_READ_REGISTERS);
    CHECK((int)GELOS_SERVE_FRAME_REGS <= (int)GELOS_SERVE_RING_STRIDE);
    CHECK((int)GELOS_SERVE_IR_CURRENT + (int)GELOS_SERVE_FRAME_REGS <= (int)GELOS_SERVE_IR_RING);
}

static gelos_status bad_pull(void *ud, gelos_serve_frame *out, size_t max, size_t *n, gelos_diag *d)
{
    (void)ud, (void)out, (void)max, (void)d;
    *n = 0;
    return GELOS_OK;
}

static gelos_status any_start(void *ud, const gelos_serve_laugh *p, size_t *n, gelos_diag *d)
{
    (void)ud, (void)p, (void)d;
    *n = 1;
    return GELOS_OK;
}

static void test_errors(void)
{
    gelos_serve_source src;
    gelos_serve_opts o;
    gelos_serve *s = NULL;
    gelos_diag d;
    gelos_diag_init(&d);
    CHECK(gelos_serve_take_source_open(&src, GELOS_TEST_TMP "/no-such-corpus", &d) ==
          GELOS_ERR_NOT_FOUND);
    CHECK(strstr(d.path, "no-such-corpus/takes") != NULL);
    memset(&src, 0, sizeof src);
    src.start = any_start;
    src.pull = bad_pull;
    CHECK(gelos_serve_open(&s, NULL, &src, &d) == GELOS_ERR_INVALID && s == NULL);
    src.n_markers = 34;
    CHECK(gelos_serve_open(&s, NULL, &src, &d) == GELOS_ERR_INVALID);
    src.n_markers = 1;
    memset(&o, 0, sizeof o);
    o.bind = "300.1.2.3";
    CHECK(gelos_serve_open(&s, &o, &src, &d) == GELOS_ERR_RANGE && s == NULL);
    CHECK(strstr(d.message, "300.1.2.3") != NULL);
    /* a source that gives no frames ends run with an error, not a hang */
    o.bind = NULL;
    CHECK_OK(gelos_serve_open(&s, &o, &src, &d), &d);
    if (s) {
        CHECK(gelos_serve_port(s) > 0);
        CHECK(gelos_serve_run(s, &d) == GELOS_ERR_INVALID);
        CHECK(strstr(d.message, "frame source") != NULL);
    }
    gelos_serve_close(s);
    gelos_serve_close(NULL);
}

/* ---- a running server against a reference replayer ----------------------- */

typedef struct runner {
    gelos_serve *s;
    gelos_status st;
} runner;

static void *run_thread(void *arg)
{
    runner *r = arg;
    r->st = gelos_serve_run(r->s, NULL);
    return NULL;
}

static double worst_err;
static size_t n_values;
/* Beyond half a unit: nothing against frames in doubles; against a C3D
 * file, the rounding of the float it stores (half an ulp, 2^-24 |v|: 6e-5
 * mm for a head 1 m from the lab's origin). */
static double tol_rel = 0;
/* 1: the laugh starts with the frame after the acknowledgement (a source
 * whose start is quick); 0: the generator's start runs MLPG for the laugh
 * and the publisher catches up the frames it delayed, so the first frame
 * may be out before the acknowledgement is read: it is found in the ring. */
static int strict_start = 1;

/* Registers of a published frame against the reference frame. */
static void compare(const uint16_t *r, const gelos_serve_frame *f, size_t n_markers, int line)
{
    size_t i, a;
    int bad = 0;
#define CMP16(reg, v)                                                                              \
    do {                                                                                           \
        double v_ = (v);                                                                           \
        int16_t x_ = s16(reg);                                                                     \
        n_values++;                                                                                \
        if (isnan(v_)) {                                                                           \
            bad |= x_ != GELOS_SERVE_MISSING;                                                      \
        } else {                                                                                   \
            double e_ = fabs(x_ / 100.0 - v_);                                                     \
            if (e_ > worst_err)                                                                    \
                worst_err = e_;                                                                    \
            bad |= e_ > 0.005 + 1e-9 + tol_rel * fabs(v_);                                         \
        }                                                                                          \
    } while (0)
    for (a = 0; a < 3; a++) {
        double t = (int32_t)gelos_serve_u32(r + GELOS_SERVE_FR_TRANSLATION + 2 * a) / 100.0;
        double e = fabs(t - f->head_pos[a]);
        CMP16(r[GELOS_SERVE_FR_ROTATION + a], f->head_euler[a]);
        n_values++;
        if (e > worst_err)
            worst_err = e;
        bad |= e > 0.005 + 1e-9 + tol_rel * fabs(f->head_pos[a]);
    }
    for (i = 0; i < n_markers; i++)
        for (a = 0; a < 3; a++)
            CMP16(r[GELOS_SERVE_FR_MARKERS + 3 * i + a], f->markers[i][a]);
    bad |= !!(r[GELOS_SERVE_FR_FLAGS] & GELOS_SERVE_FLAG_LAUGHING) != f->laughing;
    bad |= r[GELOS_SERVE_FR_LAUGH_FRAME] != (f->laughing ? f->laugh_frame : 0);
    CHECK_MSG(!bad, "line %d: laugh frame %u differs from the reference", line,
              (unsigned)f->laugh_frame);
#undef CMP16
}

/* Write a command (parameters and sequence number in one request). */
static uint16_t cmd_osc, cmd_preset; /* the other parameters, the same for a run */

static void command(modbus_t *mb, uint16_t seq, uint16_t cmd, uint16_t speed, uint32_t seed)
{
    uint16_t hr[GELOS_SERVE_HR_COUNT] = {
        seq, cmd, cmd_osc, 0, speed, cmd_preset, 1, (uint16_t)(seed >> 16), (uint16_t)seed};
    CHECK(modbus_write_registers(mb, 0, GELOS_SERVE_HR_COUNT, hr) == GELOS_SERVE_HR_COUNT);
}

static uint32_t status_counter(modbus_t *mb, uint16_t *st)
{
    if (modbus_read_input_registers(mb, 0, GELOS_SERVE_IR_STATUS_COUNT, st) !=
        GELOS_SERVE_IR_STATUS_COUNT)
        return 0;
    return gelos_serve_u32(st + GELOS_SERVE_IR_FRAME);
}

/* Trigger a laugh and compare its first `want` frames, read from the ring
 * at 20 Hz, with the reference replayer's. */
static void check_laugh(modbus_t *mb, gelos_serve_source *ref, uint16_t seq, uint16_t speed,
                        uint32_t seed, size_t want)
{
    gelos_serve_laugh p;
    gelos_serve_frame *fr = gelos_calloc(want, sizeof *fr);
    uint16_t st[GELOS_SERVE_IR_STATUS_COUNT], r[GELOS_SERVE_FRAME_REGS];
    size_t n_ref = 0, got = 0, n = 0, i, top = 0;
    uint32_t last = 0, first;
    gelos_diag d;
    gelos_diag_init(&d);
    memset(&p, 0, sizeof p);
    p.speed = speed ? speed / 100.0 : 1.0;
    p.blinks = 1;
    p.seed = seed;
    CHECK_OK(ref->start(ref->ud, &p, &n_ref, &d), &d);
    for (i = 0; i < want; i += n)
        CHECK_OK(ref->pull(ref->ud, fr + i, want - i, &n, &d), &d);
    command(mb, seq, GELOS_SERVE_CMD_LAUGH, speed, seed);
    /* frames published up to the acknowledgement belong to what came before */
    for (i = 0; i < 100; i++) {
        last = status_counter(mb, st);
        if (st[GELOS_SERVE_IR_ACK] == seq)
            break;
        sleep_ms(2);
    }
    CHECK(st[GELOS_SERVE_IR_ACK] == seq);
    /* the laugh's frame 0 is the first frame published after the
     * acknowledgement, which the status read that showed it may already
     * count: last or last + 1 */
    first = last + 1;
    /* Each laugh frame is compared with the reference frame of the same
     * index; a frame the test thread was too slow to read from the ring (a
     * loaded machine) is counted, not compared (serve_pymodbus checks that
     * none is lost). */
    for (i = 0; i < 400 && top + 1 < want; i++) {
        uint32_t c = status_counter(mb, st), k;
        for (k = last + 1; k <= c; k++) {
            int slot = GELOS_SERVE_IR_RING + GELOS_SERVE_RING_STRIDE * (int)(k % 32);
            size_t lf;
            if (modbus_read_input_registers(mb, slot, GELOS_SERVE_FRAME_REGS, r) !=
                    GELOS_SERVE_FRAME_REGS ||
                gelos_serve_u32(r) != k)
                continue;
            CHECK(r[GELOS_SERVE_FR_FLAGS] & GELOS_SERVE_FLAG_LAUGHING);
            lf = r[GELOS_SERVE_FR_LAUGH_FRAME];
            if (!got) {
                if (strict_start)
                    CHECK_MSG(lf <= k && (k - lf == first || k - lf + 1 == first),
                              "laugh frame %zu at frame %u, acknowledged at frame %u", lf, k, last);
                else
                    CHECK(lf <= k && k - lf <= first);
                first = k - (uint32_t)lf;
            }
            CHECK(lf == k - first);
            if (lf >= want)
                continue;
            compare(r, &fr[lf], ref->n_markers, __LINE__);
            got++;
            if (lf > top)
                top = lf;
        }
        if (c)
            last = c;
        sleep_ms(20);
    }
    CHECK_MSG(top + 1 == want && got >= want / 2, "%zu of %zu laugh frames read", got, want);
    CHECK(st[GELOS_SERVE_IR_ACK] == seq);
    CHECK(gelos_serve_u32(st + GELOS_SERVE_IR_LAUGH_LENGTH_MS) == n_ref * 10);
    printf("laugh seed %u speed %.2f: %zu of its first %zu frames (of %zu) compared\n",
           (unsigned)seed, p.speed, got, want, n_ref);
    gelos_free(fr);
}

static void test_corpus(const char *corpus)
{
    gelos_serve_source src, ref;
    gelos_serve_opts o;
    runner run;
    pthread_t th;
    modbus_t *mb = NULL;
    gelos_serve_frame neutral;
    uint16_t r[GELOS_SERVE_FRAME_REGS], st[GELOS_SERVE_IR_STATUS_COUNT];
    gelos_diag d;
    size_t n = 0;
    gelos_diag_init(&d);
    memset(&run, 0, sizeof run);
    CHECK_OK(gelos_serve_take_source_open(&src, corpus, &d), &d);
    CHECK_OK(gelos_serve_take_source_open(&ref, corpus, &d), &d);
    if (tu_failures)
        return;
    memset(&o, 0, sizeof o);
    CHECK_OK(gelos_serve_open(&run.s, &o, &src, &d), &d);
    if (!run.s)
        goto done;
    CHECK(pthread_create(&th, NULL, run_thread, &run) == 0);
    mb = modbus_new_tcp("127.0.0.1", (int)gelos_serve_port(run.s));
    CHECK(mb && modbus_connect(mb) == 0);
    sleep_ms(100);
    /* before any laugh: the first take's first frame */
    CHECK(modbus_read_input_registers(mb, GELOS_SERVE_IR_CURRENT, GELOS_SERVE_FRAME_REGS, r) ==
          GELOS_SERVE_FRAME_REGS);
    CHECK_OK(ref.pull(ref.ud, &neutral, 1, &n, &d), &d);
    compare(r, &neutral, ref.n_markers, __LINE__);
    check_laugh(mb, &ref, 1, 0, 0, 150);
    check_laugh(mb, &ref, 2, 50, 7, 150);
    check_laugh(mb, &ref, 3, 0, 12345, 60);
    /* a stop: the neutral frame of the take just played, held */
    command(mb, 4, GELOS_SERVE_CMD_STOP, 0, 0);
    ref.stop(ref.ud);
    sleep_ms(100);
    CHECK_OK(ref.pull(ref.ud, &neutral, 1, &n, &d), &d);
    CHECK(modbus_read_input_registers(mb, GELOS_SERVE_IR_CURRENT, GELOS_SERVE_FRAME_REGS, r) ==
          GELOS_SERVE_FRAME_REGS);
    compare(r, &neutral, ref.n_markers, __LINE__);
    status_counter(mb, st);
    CHECK(st[GELOS_SERVE_IR_ACK] == 4 && st[GELOS_SERVE_IR_STATE] == 0);
    CHECK(st[GELOS_SERVE_IR_LAUGHS] == 3);
    printf("%zu values compared, largest error %.6f (half a unit: 0.005)\n", n_values, worst_err);
    gelos_serve_stop(run.s);
    pthread_join(th, NULL);
    CHECK(run.st == GELOS_OK);
done:
    if (mb) {
        modbus_close(mb);
        modbus_free(mb);
    }
    gelos_serve_close(run.s);
    ref.close(ref.ud);
}

/* ---- the generator against gelos generate's file ------------------------ */

/* A source over one take: the reference laugh, whatever is asked. */
typedef struct take_ref {
    gelos_take t;
    size_t done;
    int laughing;
} take_ref;

static void take_ref_frame(const take_ref *r, size_t f, gelos_serve_frame *out)
{
    size_t m, j, n = r->t.n_markers;
    memset(out, 0, sizeof *out);
    for (j = 0; j < 3; j++) {
        out->head_pos[j] = r->t.head_pos[3 * f + j];
        out->head_euler[j] = r->t.head_euler[3 * f + j];
    }
    for (m = 0; m < n; m++)
        for (j = 0; j < 3; j++)
            out->markers[m][j] = r->t.mask[f * n + m] ? r->t.xyz[(f * n + m) * 3 + j] : NAN;
}

static gelos_status take_ref_start(void *ud, const gelos_serve_laugh *p, size_t *n, gelos_diag *d)
{
    take_ref *r = ud;
    (void)p, (void)d;
    r->done = 0;
    r->laughing = 1;
    *n = r->t.n_frames;
    return GELOS_OK;
}

static gelos_status take_ref_pull(void *ud, gelos_serve_frame *out, size_t max, size_t *n,
                                  gelos_diag *d)
{
    take_ref *r = ud;
    size_t i;
    (void)d;
    for (i = 0; i < max; i++) {
        if (r->laughing && r->done < r->t.n_frames) {
            take_ref_frame(r, r->done, &out[i]);
            out[i].laughing = 1;
            out[i].laugh_frame = (uint32_t)r->done++;
        } else {
            r->laughing = 0;
            take_ref_frame(r, 0, &out[i]);
        }
    }
    *n = max;
    return GELOS_OK;
}

/* tests/CMakeLists.txt generates the file with --face C-B-C --oscillations
 * 2 --speed 0.8 --seed 42: the registers 2, 2, 80 and 42 ask the same. */
static void test_generator(const char *serve_corpus, const char *models, const char *c3d)
{
    gelos_serve_source src, ref;
    gelos_serve_opts o;
    take_ref tr;
    runner run;
    pthread_t th;
    modbus_t *mb = NULL;
    gelos_diag d;
    gelos_diag_init(&d);
    memset(&run, 0, sizeof run);
    memset(&tr, 0, sizeof tr);
    /* a corpus without models says which file is missing */
    CHECK(gelos_serve_gen_source_open(&src, serve_corpus, &d) == GELOS_ERR_NOT_FOUND);
    CHECK(strstr(d.path, "models") != NULL || strstr(d.message, "models") != NULL);
    CHECK_OK(gelos_c3d_load_take(c3d, &tr.t, &d), &d);
    CHECK(tr.t.has_head && tr.t.coords == GELOS_COORDS_HEAD);
    CHECK_OK(gelos_serve_gen_source_open(&src, models, &d), &d);
    if (tu_failures)
        goto done;
    CHECK(src.n_markers == tr.t.n_markers && src.n_pcs >= 1);
    memset(&ref, 0, sizeof ref);
    ref.ud = &tr;
    ref.n_markers = tr.t.n_markers;
    ref.start = take_ref_start;
    ref.pull = take_ref_pull;
    memset(&o, 0, sizeof o);
    CHECK_OK(gelos_serve_open(&run.s, &o, &src, &d), &d);
    if (!run.s)
        goto done;
    CHECK(pthread_create(&th, NULL, run_thread, &run) == 0);
    mb = modbus_new_tcp("127.0.0.1", (int)gelos_serve_port(run.s));
    CHECK(mb && modbus_connect(mb) == 0);
    sleep_ms(100);
    cmd_osc = 2;
    cmd_preset = GELOS_SERVE_PRESET_CBC;
    tol_rel = 1.0 / (1 << 24);
    strict_start = 0;
    worst_err = 0;
    n_values = 0;
    check_laugh(mb, &ref, 1, 80, 42, tr.t.n_frames < 300 ? tr.t.n_frames : 300);
    printf("generator: %zu values compared with %s, largest error %.6f (half a unit: 0.005)\n",
           n_values, c3d, worst_err);
    {
        gelos_serve_stats ss;
        gelos_serve_get_stats(run.s, &ss);
        printf("generator: %llu of %llu frames published late (the laugh's generation runs "
               "beside the publisher)\n",
               (unsigned long long)ss.late, (unsigned long long)ss.frames);
    }
    gelos_serve_stop(run.s);
    pthread_join(th, NULL);
    CHECK(run.st == GELOS_OK);
done:
    if (mb) {
        modbus_close(mb);
        modbus_free(mb);
    }
    gelos_serve_close(run.s);
    gelos_take_free(&tr.t);
}

int main(int argc, char **argv)
{
    test_encode();
    test_errors();
    if (argc > 1)
        test_corpus(argv[1]);
    if (argc > 3)
        test_generator(argv[1], argv[2], argv[3]);
    return tu_finish("test_serve");
}
