/* C3D writer round trips, the layout other readers expect, corrupt input,
 * the three doors, and allocation failures. Needs no shared data (uses one
 * real file more when it is there). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_c3d.h"
#include "testutil.h"

/* ---- a deterministic generator (xorshift64*, not xorshift64) ------------ */

static uint64_t g_rng = 0x9e3779b97f4a7c15ull;

static uint64_t rnd(void)
{
    return tu_xorshift64star(&g_rng);
}

static double rnd_unit(void)
{
    return tu_xorshift64star_unit(&g_rng);
}

/* ---- a counting, failing allocator -------------------------------------- */

typedef struct alloc_state {
    long fail_at;      /* fail the n-th allocation (1-based), 0 = never */
    long n_alloc;      /* allocations so far */
    long live;         /* blocks not yet freed */
    size_t max_single; /* largest request */
    int failed;        /* an allocation was refused */
} alloc_state;

static alloc_state g_as;

typedef union hdr {
    size_t n;
    max_align_t align;
} hdr;

static void *t_malloc(size_t n, void *ud)
{
    hdr *h;
    (void)ud;
    g_as.n_alloc++;
    if (n > g_as.max_single)
        g_as.max_single = n;
    if (g_as.fail_at && g_as.n_alloc == g_as.fail_at) {
        g_as.failed = 1;
        return NULL;
    }
    if (n > SIZE_MAX - sizeof *h)
        return NULL;
    h = malloc(sizeof *h + n);
    if (!h)
        return NULL;
    h->n = n;
    g_as.live++;
    return h + 1;
}

static void *t_realloc(void *p, size_t n, void *ud)
{
    hdr *h, *nh;
    (void)ud;
    if (!p)
        return t_malloc(n, ud);
    g_as.n_alloc++;
    if (n > g_as.max_single)
        g_as.max_single = n;
    if (g_as.fail_at && g_as.n_alloc == g_as.fail_at) {
        g_as.failed = 1;
        return NULL;
    }
    h = (hdr *)p - 1;
    nh = realloc(h, sizeof *h + n);
    if (!nh)
        return NULL;
    nh->n = n;
    return nh + 1;
}

static void t_free(void *p, void *ud)
{
    (void)ud;
    if (!p)
        return;
    g_as.live--;
    free((hdr *)p - 1);
}

static void alloc_install(long fail_at)
{
    gelos_allocator a = {t_malloc, t_realloc, t_free, NULL};
    memset(&g_as, 0, sizeof g_as);
    g_as.fail_at = fail_at;
    gelos_set_allocator(&a);
}

static void alloc_restore(void)
{
    gelos_set_allocator(NULL);
}

/* ---- helpers ------------------------------------------------------------- */

static unsigned u16(const unsigned char *p)
{
    return (unsigned)p[0] | ((unsigned)p[1] << 8);
}

static float f32(const unsigned char *p)
{
    uint32_t u =
        (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

static void tmp_path(char *buf, size_t n, const char *name)
{
    snprintf(buf, n, "%s/%s", GELOS_TEST_TMP, name);
}

/* A take with everything gelos keeps: random coordinates, NaN holes,
 * flags, head pose with unknown frames, events, metadata. */
static void make_take(gelos_take *t, size_t nf, size_t nm, int with_head, int rich)
{
    size_t f, m;
    CHECK(gelos_take_alloc(t, nf, nm, with_head) == GELOS_OK);
    t->rate = rich ? 119.88 : 100.0;
    t->start_time = rich ? 1.25 : 0.0;
    for (m = 0; m < nm; m++) {
        char nmb[32];
        snprintf(nmb, sizeof nmb, m % 5 == 0 ? "Face_M%zu" : "M%zu", m);
        CHECK(gelos_take_set_marker_name(t, m, nmb) == GELOS_OK);
    }
    for (f = 0; f < nf; f++) {
        for (m = 0; m < nm; m++) {
            double p[3];
            if (rnd_unit() < 0.1) {
                if (rich && rnd_unit() < 0.3)
                    t->flags[f * nm + m] = GELOS_SAMPLE_REVIEW;
                continue;
            }
            p[0] = (rnd_unit() - 0.5) * 2000.0;
            p[1] = (rnd_unit() - 0.5) * 2000.0;
            p[2] = rnd_unit() * 1500.0;
            gelos_take_set_sample(
                t, f, m, p, rich && rnd_unit() < 0.2 ? GELOS_SAMPLE_FILLED : GELOS_SAMPLE_OBSERVED);
        }
        if (with_head && rnd_unit() < 0.9) {
            double q[4], pos[3];
            q[0] = 1.0;
            q[1] = (rnd_unit() - 0.5) * 0.4;
            q[2] = (rnd_unit() - 0.5) * 0.4;
            q[3] = (rnd_unit() - 0.5) * 0.4;
            pos[0] = rnd_unit() * 100;
            pos[1] = 1500 + rnd_unit() * 10;
            pos[2] = -rnd_unit() * 50;
            gelos_take_set_head(t, f, q, pos);
        }
    }
    if (rich) {
        char longv[600];
        memset(longv, 'v', sizeof longv - 1);
        longv[sizeof longv - 1] = '\0';
        longv[10] = ' ';
        CHECK(gelos_take_set_str(&t->name, "s1_u003") == GELOS_OK);
        CHECK(gelos_take_set_str(&t->session, "session 1") == GELOS_OK);
        CHECK(gelos_take_set_str(&t->audio_path, "audio/s1_u003.wav") == GELOS_OK);
        t->coords = GELOS_COORDS_HEAD;
        t->neutral_frame = nf > 5 ? 5 : -1;
        CHECK(gelos_take_set_meta(t, "subject", "A") == GELOS_OK);
        CHECK(gelos_take_set_meta(t, "trailing ", "space ") == GELOS_OK);
        CHECK(gelos_take_set_meta(t, "long", longv) == GELOS_OK);
        double len = nf ? (double)(nf - 1) / t->rate : 0;
        CHECK(gelos_take_add_event(t, "blink", "Left", 0.1 * len, 0.15 * len) == GELOS_OK);
        CHECK(gelos_take_add_event(t, "laugh", "", 0.2 * len, 0.0) == GELOS_OK);
        CHECK(gelos_take_add_event(t, "RHS", "Right", len / 3.0, 0.01 * len) == GELOS_OK);
    } else {
        CHECK(gelos_take_set_str(&t->name, "plain") == GELOS_OK);
    }
}

static int feq(double a, double b)
{
    return (float)a == (float)b;
}

/* a (written) equals b (read back): exact for what is stored exactly,
 * to float rounding for coordinates and head pose. */
static void compare_takes(const gelos_take *a, const gelos_take *b)
{
    size_t i, bad_xyz = 0, bad_mask = 0, bad_flags = 0, bad_head = 0;
    CHECK(b->n_frames == a->n_frames && b->n_markers == a->n_markers);
    if (b->n_frames != a->n_frames || b->n_markers != a->n_markers)
        return;
    CHECK(b->rate == a->rate);
    CHECK(b->start_time == a->start_time);
    CHECK(b->coords == a->coords);
    CHECK(b->neutral_frame == a->neutral_frame);
    CHECK(strcmp(b->name ? b->name : "", a->name ? a->name : "") == 0);
    CHECK(strcmp(b->session ? b->session : "", a->session ? a->session : "") == 0);
    CHECK((a->audio_path == NULL) == (b->audio_path == NULL));
    if (a->audio_path && b->audio_path)
        CHECK(strcmp(a->audio_path, b->audio_path) == 0);
    for (i = 0; i < a->n_markers; i++)
        CHECK(strcmp(a->marker_names[i], b->marker_names[i]) == 0);
    for (i = 0; i < a->n_frames * a->n_markers; i++) {
        const double *p = a->xyz + 3 * i, *q = b->xyz + 3 * i;
        bad_mask += a->mask[i] != b->mask[i];
        bad_flags += a->flags[i] != b->flags[i];
        if (a->mask[i])
            bad_xyz += !feq(p[0], q[0]) || !feq(p[1], q[1]) || !feq(p[2], q[2]) ||
                       (double)(float)p[0] != q[0];
        else
            bad_xyz += !isnan(q[0]) || !isnan(q[1]) || !isnan(q[2]);
    }
    CHECK_MSG(bad_xyz == 0 && bad_mask == 0 && bad_flags == 0,
              "%zu coordinates, %zu masks, %zu flags differ", bad_xyz, bad_mask, bad_flags);
    CHECK(b->has_head == a->has_head);
    if (a->has_head && b->has_head) {
        for (i = 0; i < a->n_frames; i++) {
            size_t k;
            bad_head += a->head_mask[i] != b->head_mask[i];
            if (!a->head_mask[i])
                continue;
            for (k = 0; k < 3; k++)
                bad_head += !feq(a->head_pos[3 * i + k], b->head_pos[3 * i + k]);
            for (k = 0; k < 4; k++)
                bad_head += fabs(a->head_quat[4 * i + k] - b->head_quat[4 * i + k]) > 1e-6;
            for (k = 0; k < 3; k++)
                bad_head += fabs(a->head_euler[3 * i + k] - b->head_euler[3 * i + k]) > 1e-4;
        }
        CHECK_MSG(bad_head == 0, "%zu head values differ", bad_head);
    }
    CHECK(b->n_events == a->n_events);
    for (i = 0; i < a->n_events && i < b->n_events; i++) {
        CHECK(strcmp(a->events[i].label, b->events[i].label) == 0);
        CHECK(strcmp(a->events[i].context, b->events[i].context) == 0);
        CHECK(a->events[i].time == b->events[i].time);
        CHECK(a->events[i].duration == b->events[i].duration);
    }
    CHECK(b->n_meta == a->n_meta);
    for (i = 0; i < a->n_meta; i++) {
        const char *v = gelos_take_get_meta(b, a->meta[i].key);
        CHECK_MSG(v && strcmp(v, a->meta[i].value) == 0, "meta %s", a->meta[i].key);
    }
}

/* ---- layout: what ezc3d, btk and Mokka rely on -------------------------- */

/* Walk the parameter records independently of the reader; returns the
 * number of records, or -1 when the chain is broken. */
static int walk_records(const unsigned char *sec, size_t len, int *last_next_zero,
                        const char *find_name, int find_gid, size_t *found_at)
{
    size_t pos = 4;
    int n = 0;
    *last_next_zero = 0;
    while (pos + 4 <= len) {
        int nc = (int8_t)sec[pos], gid = (int8_t)sec[pos + 1];
        size_t nlen = (size_t)abs(nc);
        unsigned next;
        if (nc == 0)
            break;
        if (pos + 4 + nlen > len)
            return -1;
        if (find_name && gid == find_gid && nlen == strlen(find_name) &&
            memcmp(sec + pos + 2, find_name, nlen) == 0)
            *found_at = pos;
        next = u16(sec + pos + 2 + nlen);
        n++;
        if (next == 0) {
            *last_next_zero = 1;
            break;
        }
        pos = pos + 2 + nlen + next;
    }
    return n;
}

static void check_layout(const unsigned char *b, size_t n, const gelos_take *t)
{
    size_t nb, ds, sec_len, lab = 0, frame_bytes;
    int last0, nrec;
    CHECK(n >= 1024 && n % 512 == 0);
    if (n < 1024)
        return;
    CHECK(b[0] == 2 && b[1] == 0x50);
    CHECK(b[512 + 1] == 0x50 && b[512 + 3] == 84);
    nb = b[512 + 2];
    ds = u16(b + 16);
    CHECK(ds == 2 + nb);
    CHECK(u16(b + 2) == t->n_markers);
    CHECK(u16(b + 6) == 1 + (unsigned)floor(t->start_time * t->rate + 0.5));
    CHECK(f32(b + 12) == -1.0f);
    CHECK(f32(b + 20) == (float)t->rate);
    CHECK(u16(b + 298) == 12345);
    sec_len = nb * 512;
    CHECK(512 + sec_len <= n);
    if (512 + sec_len > n)
        return;
    nrec = walk_records(b + 512, sec_len, &last0, "LABELS", 1, &lab);
    CHECK(nrec > 20);
    CHECK(last0);
    /* POINT:LABELS: CHAR [len, n], padded with blanks, not NULs */
    CHECK(lab > 0);
    if (lab) {
        const unsigned char *r = b + 512 + lab;
        size_t len = r[2 + 6 + 2 + 1 + 1], cnt = r[2 + 6 + 2 + 1 + 2], i, maxlen = 0, nul = 0;
        const unsigned char *d = r + 2 + 6 + 2 + 1 + 1 + 2;
        CHECK((int8_t)r[2 + 6 + 2] == -1 && r[2 + 6 + 2 + 1] == 2);
        for (i = 0; i < t->n_markers; i++)
            if (strlen(t->marker_names[i]) > maxlen)
                maxlen = strlen(t->marker_names[i]);
        CHECK(len == maxlen && cnt == (t->n_markers < 255 ? t->n_markers : 255));
        for (i = 0; i < len * cnt; i++)
            nul += d[i] == 0;
        CHECK(nul == 0);
        CHECK(memcmp(d, t->marker_names[0], strlen(t->marker_names[0])) == 0);
        if (strlen(t->marker_names[0]) < len)
            CHECK(d[strlen(t->marker_names[0])] == ' ');
    }
    /* data: first frame, first marker, straight from the bytes */
    frame_bytes = (4 * t->n_markers + u16(b + 4)) * 4;
    CHECK(n == (ds - 1) * 512 + (frame_bytes * t->n_frames + 511) / 512 * 512);
    if (t->n_frames && t->n_markers) {
        const unsigned char *d = b + (ds - 1) * 512;
        if (t->mask[0]) {
            CHECK(f32(d) == (float)t->xyz[0] && f32(d + 12) == 0.0f);
        } else {
            CHECK(f32(d) == 0.0f && f32(d + 12) == -1.0f);
        }
    }
}

/* ---- round trips --------------------------------------------------------- */

static void round_trip(const char *name, size_t nf, size_t nm, int with_head, int rich)
{
    char path[1024];
    gelos_take t, u;
    gelos_diag d;
    gelos_c3d *c = NULL;
    unsigned char *bytes, *bytes2;
    size_t n, n2;
    FILE *f;

    tmp_path(path, sizeof path, name);
    make_take(&t, nf, nm, with_head, rich);
    gelos_diag_init(&d);
    CHECK_OK(gelos_take_validate(&t, &d), &d);
    gelos_diag_init(&d);
    CHECK_OK(gelos_c3d_write_take_path(path, &t, &d), &d);
    gelos_diag_init(&d);
    CHECK_OK(gelos_c3d_load_take(path, &u, &d), &d);
    if (u.xyz)
        compare_takes(&t, &u);
    gelos_diag_init(&d);
    if (u.xyz)
        CHECK_OK(gelos_take_validate(&u, &d), &d);
    gelos_take_free(&u);

    /* The same file as plain C3D. */
    gelos_diag_init(&d);
    CHECK_OK(gelos_c3d_read_path(path, &c, &d), &d);
    CHECK_MSG(d.n_warn == 0, "%s: %s", name, d.warn[0]);
    if (c) {
        size_t i, bad = 0;
        const gelos_c3d_param *p;
        CHECK(c->processor == GELOS_C3D_INTEL && c->float_data);
        CHECK(c->n_points == nm && c->n_frames == nf);
        CHECK((float)c->point_rate == (float)t.rate);
        CHECK(c->point_units && strcmp(c->point_units, "mm") == 0);
        for (i = 0; i < nm; i++)
            CHECK(strcmp(c->point_labels[i], t.marker_names[i]) == 0);
        for (i = 0; i < nf * nm; i++) {
            const float *q = c->points + 4 * i;
            if (t.mask[i])
                bad +=
                    q[0] != (float)t.xyz[3 * i] || q[2] != (float)t.xyz[3 * i + 2] || q[3] != 0.0f;
            else
                bad += q[3] != -1.0f || q[0] != 0.0f;
        }
        CHECK(bad == 0);
        CHECK(c->first_frame == 1 + (uint32_t)floor(t.start_time * t.rate + 0.5));
        p = gelos_c3d_find_param(c, "POINT", "LONG_FRAMES");
        CHECK((nf > 65535) == (p != NULL));
        if (p)
            CHECK(gelos_c3d_param_num(p, 0) == (double)(float)nf);
        p = gelos_c3d_find_param(c, "TRIAL", "ACTUAL_END_FIELD");
        CHECK(p && p->n_elems == 2);
        if (p) {
            uint32_t end = (uint16_t)gelos_c3d_param_num(p, 0) +
                           ((uint32_t)(uint16_t)gelos_c3d_param_num(p, 1) << 16);
            CHECK(end == c->first_frame + nf - 1);
        }
        p = gelos_c3d_find_param(c, "ANALOG", "USED");
        CHECK(p && (gelos_c3d_param_num(p, 0) == 0) == (!with_head && !rich));
        CHECK(c->n_events == t.n_events);
        if (c->n_events == t.n_events)
            for (i = 0; i < t.n_events; i++) {
                CHECK(strcmp(c->events[i].label, t.events[i].label) == 0);
                CHECK((float)c->events[i].time == (float)(t.events[i].time + t.start_time));
            }
        CHECK(gelos_c3d_find_param(c, "MANUFACTURER", "COMPANY") != NULL);
        CHECK(gelos_c3d_find_param(c, "FORCE_PLATFORM", "USED") != NULL);
        gelos_c3d_free(c);
    }

    bytes = tu_slurp_exact(path, &n);
    CHECK(bytes != NULL);
    if (bytes)
        check_layout(bytes, n, &t);

    /* The FILE* writer gives the same bytes. */
    f = tmpfile();
    CHECK(f != NULL);
    if (f && bytes) {
        gelos_diag_init(&d);
        CHECK_OK(gelos_c3d_write_take_file(f, &t, &d), &d);
        fseek(f, 0, SEEK_END);
        n2 = (size_t)ftell(f);
        fseek(f, 0, SEEK_SET);
        bytes2 = malloc(n2 ? n2 : 1);
        CHECK(bytes2 && fread(bytes2, 1, n2, f) == n2);
        CHECK(n2 == n && bytes2 && memcmp(bytes, bytes2, n) == 0);
        free(bytes2);
    }
    if (f)
        fclose(f);
    free(bytes);
    gelos_take_free(&t);
}

/* Bad takes are refused with a message. */
static void writer_errors(void)
{
    gelos_take t;
    gelos_diag d;
    FILE *f = tmpfile();
    make_take(&t, 3, 2, 0, 0);
    t.rate = 0;
    gelos_diag_init(&d);
    CHECK(gelos_c3d_write_take_file(f, &t, &d) == GELOS_ERR_INVALID && d.message[0]);
    t.rate = 100;
    {
        char *big = malloc(300);
        memset(big, 'x', 299);
        big[299] = '\0';
        CHECK(gelos_take_set_marker_name(&t, 1, big) == GELOS_OK);
        free(big);
    }
    gelos_diag_init(&d);
    CHECK(gelos_c3d_write_take_file(f, &t, &d) == GELOS_ERR_RANGE && d.message[0]);
    gelos_take_free(&t);
    if (f)
        fclose(f);
}

/* ---- corrupt input ------------------------------------------------------- */

typedef struct result {
    gelos_status st;
    char msg[2048];
    long long offset;
    size_t n_frames;
    unsigned n_warn;
} result;

static void read_one(const unsigned char *b, size_t n, const char *name, result *r)
{
    gelos_diag d;
    gelos_c3d *c = NULL;
    gelos_diag_init(&d);
    r->st = gelos_c3d_read_mem(b, n, name, &c, &d);
    gelos_diag_format(&d, r->msg, sizeof r->msg);
    r->offset = d.offset;
    r->n_warn = d.n_warn;
    r->n_frames = c ? c->n_frames : 0;
    if (r->st == GELOS_OK) {
        gelos_take t;
        CHECK(c != NULL);
        if (gelos_c3d_to_take(c, &t, &d) == GELOS_OK)
            gelos_take_free(&t);
    } else {
        CHECK(c == NULL);
    }
    gelos_c3d_free(c);
}

static int msg_ok(const result *r)
{
    return r->msg[0] && strstr(r->msg, "byte") != NULL && r->offset >= 0;
}

/* The reader's view of a good file: where data starts, frame size. */
static void layout_of(const unsigned char *b, size_t n, size_t *data_off, size_t *frame_bytes,
                      size_t *nframes)
{
    gelos_c3d *c = NULL;
    *data_off = *frame_bytes = *nframes = 0;
    if (gelos_c3d_read_mem(b, n, "x", &c, NULL) != GELOS_OK)
        return;
    *data_off = ((size_t)c->header.data_start - 1) * 512;
    *frame_bytes = (4 * c->n_points + c->header.n_analog) * (c->float_data ? 4 : 2);
    *nframes = c->n_frames;
    gelos_c3d_free(c);
}

static void check_cut(const unsigned char *b, size_t full, size_t cut, size_t data_off,
                      size_t frame_bytes, size_t nframes, const char *what)
{
    result r;
    size_t whole = cut > data_off ? (cut - data_off) / frame_bytes : 0;
    read_one(b, cut, what, &r);
    if (whole == 0) {
        CHECK_MSG(r.st != GELOS_OK && msg_ok(&r), "%s cut at %zu: %s: %s", what, cut,
                  gelos_status_str(r.st), r.msg);
    } else if (whole < nframes) {
        /* a short data section: what is complete, with a warning */
        CHECK_MSG(r.st == GELOS_OK && r.n_frames == whole && r.n_warn > 0,
                  "%s cut at %zu: %s, %zu frames (want %zu)", what, cut, gelos_status_str(r.st),
                  r.n_frames, whole);
    } else {
        CHECK(r.st == GELOS_OK && r.n_frames == nframes);
    }
    (void)full;
}

static void corrupt_suite(const unsigned char *b, size_t n, const char *what)
{
    size_t data_off, frame_bytes, nframes, k, i;
    unsigned char *m = malloc(n);
    result r;
    layout_of(b, n, &data_off, &frame_bytes, &nframes);
    CHECK(frame_bytes > 0 && nframes > 0 && m);
    if (!frame_bytes || !nframes || !m) {
        free(m);
        return;
    }
    alloc_install(0);
    /* cuts at every block boundary and at 200 seeded points */
    for (k = 0; k < n; k += 512)
        check_cut(b, n, k, data_off, frame_bytes, nframes, what);
    for (i = 0; i < 200; i++)
        check_cut(b, n, (size_t)(rnd() % n), data_off, frame_bytes, nframes, what);
    /* flipped bytes in the header and the parameters: any verdict, but a
     * failure says where, and nothing crashes or leaks */
    for (i = 0; i < 600; i++) {
        size_t at = (size_t)(rnd() % data_off), nflip = 1 + rnd() % 4, j;
        memcpy(m, b, n);
        for (j = 0; j < nflip; j++) {
            m[at] ^= (unsigned char)(1u << (rnd() % 8));
            at = (at + 1 + rnd() % 7) % data_off;
        }
        read_one(m, n, what, &r);
        CHECK_MSG(r.st == GELOS_OK || msg_ok(&r), "%s flip %zu: %s", what, i, r.msg);
    }
    /* bounded allocations whatever the file claims */
    CHECK_MSG(g_as.max_single <= 8 * n + (1u << 20), "%s: an allocation of %zu bytes", what,
              g_as.max_single);
    alloc_restore();
    CHECK(g_as.live == 0);
    free(m);
}

/* Hand-made absurd values. */
static void absurd(const unsigned char *b, size_t n)
{
    unsigned char *m = malloc(n);
    result r;
    size_t nb = b[514], pos = 4, sec = 512;
    if (!m)
        return;
    alloc_install(0);

    memcpy(m, b, n);
    m[515] = 17;
    read_one(m, n, "x.c3d", &r);
    CHECK(r.st == GELOS_ERR_FORMAT);
    CHECK_MSG(strcmp(r.msg, "x.c3d: byte 512: parameter block header: expected processor "
                            "type 84, 85 or 86, found 17") == 0,
              "%s", r.msg);

    memcpy(m, b, n);
    m[1] = 0x51;
    read_one(m, n, "x.c3d", &r);
    CHECK(r.st == GELOS_ERR_FORMAT && msg_ok(&r));

    memcpy(m, b, n);
    m[0] = 200; /* parameters past the end */
    read_one(m, n, "x.c3d", &r);
    CHECK(r.st == GELOS_ERR_TRUNCATED && msg_ok(&r));

    memcpy(m, b, n);
    m[16] = 0xff; /* DATA_START far away */
    m[17] = 0xff;
    read_one(m, n, "x.c3d", &r);
    CHECK(r.st == GELOS_ERR_TRUNCATED && msg_ok(&r));

    read_one(b, 100, "x.c3d", &r);
    CHECK(r.st == GELOS_ERR_TRUNCATED && msg_ok(&r));

    /* walk the records and corrupt POINT:USED, POINT:FRAMES and dims */
    while (pos + 4 <= nb * 512) {
        int nc = (int8_t)b[sec + pos], gid = (int8_t)b[sec + pos + 1];
        size_t nl = (size_t)abs(nc), body = sec + pos + 4 + nl;
        unsigned next = u16(b + sec + pos + 2 + nl);
        if (nc == 0)
            break;
        if (gid == 1 && nl == 4 && memcmp(b + sec + pos + 2, "USED", 4) == 0) {
            memcpy(m, b, n);
            m[body + 2] = 0xff; /* 65535 points */
            m[body + 3] = 0xff;
            read_one(m, n, "x.c3d", &r);
            CHECK_MSG(r.st == GELOS_ERR_TRUNCATED && msg_ok(&r), "%s", r.msg);
        }
        if (gid == 1 && nl == 6 && memcmp(b + sec + pos + 2, "FRAMES", 6) == 0) {
            memcpy(m, b, n);
            m[body + 2] = 0xfe; /* 65534 frames declared: loads what is there */
            m[body + 3] = 0xff;
            read_one(m, n, "x.c3d", &r);
            CHECK(r.st == GELOS_OK && r.n_warn > 0);
        }
        if (gid > 0 && b[body + 1] == 2) {
            memcpy(m, b, n);
            m[body + 2] = 255; /* dims far beyond the section */
            m[body + 3] = 255;
            read_one(m, n, "x.c3d", &r);
            CHECK_MSG(r.st != GELOS_OK ? msg_ok(&r) : 1, "%s", r.msg);
        }
        if (next == 0)
            break;
        pos += 2 + nl + next;
    }

    /* no parameters at all: the header is used */
    memcpy(m, b, n);
    m[sec + 4] = 0;
    m[sec + 5] = 0;
    {
        gelos_c3d *c = NULL, *ref = NULL;
        gelos_diag d;
        gelos_diag_init(&d);
        CHECK_OK(gelos_c3d_read_mem(m, n, "noparams", &c, &d), &d);
        CHECK(d.n_warn > 0);
        CHECK(gelos_c3d_read_mem(b, n, "ref", &ref, NULL) == GELOS_OK);
        if (c && ref) {
            CHECK(c->n_groups == 0);
            CHECK(c->n_points == ref->n_points && c->n_frames == ref->n_frames);
            CHECK(c->point_rate == (double)(float)ref->point_rate);
            CHECK(memcmp(c->points, ref->points, ref->n_frames * ref->n_points * 16) == 0);
        }
        gelos_c3d_free(c);
        gelos_c3d_free(ref);
    }
    CHECK_MSG(g_as.max_single <= 8 * n + (1u << 20), "an allocation of %zu bytes", g_as.max_single);
    alloc_restore();
    CHECK(g_as.live == 0);
    free(m);
}

/* The memory, FILE* and path doors agree, on good and cut files. */
static void doors(const unsigned char *b, size_t n)
{
    static const size_t cuts[] = {0, 100, 512, 600, 1024, 1500, 2048, 3000};
    size_t k;
    for (k = 0; k < sizeof cuts / sizeof cuts[0] + 1; k++) {
        size_t len = k < sizeof cuts / sizeof cuts[0] ? cuts[k] : n;
        char path[1024];
        FILE *f;
        gelos_diag d1, d2, d3;
        gelos_c3d *a = NULL, *c = NULL, *m = NULL;
        gelos_status s1, s2, s3;
        if (len > n)
            continue;
        tmp_path(path, sizeof path, "doors.c3d");
        f = fopen(path, "wb");
        CHECK(f && fwrite(b, 1, len, f) == len);
        if (f)
            fclose(f);
        gelos_diag_init(&d1);
        gelos_diag_init(&d2);
        gelos_diag_init(&d3);
        s1 = gelos_c3d_read_path(path, &a, &d1);
        f = fopen(path, "rb");
        s2 = gelos_c3d_read_file(f, path, &c, &d2);
        if (f)
            fclose(f);
        s3 = gelos_c3d_read_mem(b, len, path, &m, &d3);
        CHECK(s1 == s2 && s1 == s3);
        CHECK(strcmp(d1.message, d2.message) == 0 && strcmp(d1.message, d3.message) == 0);
        CHECK(d1.offset == d2.offset && d1.offset == d3.offset);
        if (a && c && m) {
            size_t np = a->n_frames * a->n_points * 16;
            CHECK(memcmp(a->points, c->points, np) == 0 && memcmp(a->points, m->points, np) == 0);
        }
        gelos_c3d_free(a);
        gelos_c3d_free(c);
        gelos_c3d_free(m);
    }
}

/* ---- allocation failures -------------------------------------------------- */

static void alloc_failures(const unsigned char *b, size_t n, const char *what, int with_write)
{
    long k;
    int done = 0;
    for (k = 1; !done && k < 200000; k++) {
        gelos_c3d *c = NULL;
        gelos_take t;
        gelos_status st;
        memset(&t, 0, sizeof t);
        alloc_install(k);
        st = gelos_c3d_read_mem(b, n, what, &c, NULL);
        if (st == GELOS_OK) {
            st = gelos_c3d_to_take(c, &t, NULL);
            if (st == GELOS_OK && with_write) {
                FILE *f = tmpfile();
                st = gelos_c3d_write_take_file(f, &t, NULL);
                if (f)
                    fclose(f);
            }
            gelos_take_free(&t);
        }
        gelos_c3d_free(c);
        if (!g_as.failed) {
            CHECK(st == GELOS_OK);
            done = 1;
        } else {
            CHECK_MSG(st == GELOS_ERR_NOMEM, "%s: allocation %ld failed, status %s", what, k,
                      gelos_status_str(st));
        }
        alloc_restore();
        CHECK_MSG(g_as.live == 0, "%s: allocation %ld failed, %ld blocks leaked", what, k,
                  g_as.live);
    }
    CHECK(done);
    printf("%s: %ld allocation failures injected\n", what, k - 2);
}

/* ---- a hand-built big-endian integer file -------------------------------- */

typedef struct be_buf {
    unsigned char b[4096];
    size_t n;
    size_t last_next;
} be_buf;

static void be16(unsigned char *p, unsigned v)
{
    p[0] = (unsigned char)(v >> 8);
    p[1] = (unsigned char)v;
}

static void be_f32(unsigned char *p, float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    p[0] = (unsigned char)(u >> 24);
    p[1] = (unsigned char)(u >> 16);
    p[2] = (unsigned char)(u >> 8);
    p[3] = (unsigned char)u;
}

/* One record; `nc` may be negative (locked). 'next' of the previous record
 * is patched to point here. */
static void be_record(be_buf *w, int nc, int gid, const char *name, int type, int nd,
                      const unsigned *dims, const void *data, size_t bytes)
{
    size_t n = strlen(name), i;
    if (w->last_next)
        be16(w->b + w->last_next, (unsigned)(w->n - w->last_next));
    w->b[w->n++] = (unsigned char)(int8_t)nc;
    w->b[w->n++] = (unsigned char)(int8_t)gid;
    memcpy(w->b + w->n, name, n);
    w->n += n;
    w->last_next = w->n;
    w->b[w->n++] = 0;
    w->b[w->n++] = 0;
    if (gid < 0) {
        w->b[w->n++] = 0;
        return;
    }
    w->b[w->n++] = (unsigned char)(int8_t)type;
    w->b[w->n++] = (unsigned char)nd;
    for (i = 0; i < (size_t)nd; i++)
        w->b[w->n++] = (unsigned char)dims[i];
    memcpy(w->b + w->n, data, bytes);
    w->n += bytes;
    w->b[w->n++] = 0;
}

static void hand_built(void)
{
    static unsigned char file[512 * 4];
    be_buf w;
    unsigned char v[8];
    unsigned d2[2];
    unsigned char *data;
    gelos_c3d *c = NULL;
    gelos_diag d;
    memset(file, 0, sizeof file);
    memset(&w, 0, sizeof w);
    file[0] = 2;
    file[1] = 0x50;
    be16(file + 2, 2); /* points */
    be16(file + 4, 2); /* analog per frame: 1 channel x 2 */
    be16(file + 6, 1);
    be16(file + 8, 2); /* frames 1..2 */
    be_f32(file + 12, 0.5f);
    be16(file + 16, 3); /* data at block 3 */
    be16(file + 18, 2);
    be_f32(file + 20, 10.0f);
    w.b[0] = 1;
    w.b[1] = 0x50;
    w.b[2] = 1;
    w.b[3] = 86;
    w.n = 4;
    /* a parameter before its group, a locked one, LABELS2 */
    be16(v, 2);
    be_record(&w, 4, 1, "USED", 2, 0, NULL, v, 2);
    be_record(&w, -5, -1, "POINT", 0, 0, NULL, NULL, 0);
    be_f32(v, 0.5f);
    be_record(&w, -5, 1, "SCALE", 4, 0, NULL, v, 4);
    be_f32(v, 10.0f);
    be_record(&w, 4, 1, "RATE", 4, 0, NULL, v, 4);
    be16(v, 2);
    be_record(&w, 6, 1, "FRAMES", 2, 0, NULL, v, 2);
    d2[0] = 2;
    d2[1] = 1;
    be_record(&w, 6, 1, "LABELS", -1, 2, d2, "A1", 2);
    d2[0] = 4;
    be_record(&w, 7, 1, "LABELS2", -1, 2, d2, "A1  ", 4);
    d2[0] = 1;
    be_record(&w, 5, 1, "UNITS", -1, 1, d2, "m", 1);
    be_record(&w, 6, -2, "ANALOG", 0, 0, NULL, NULL, 0);
    be16(v, 1);
    be_record(&w, 4, 2, "USED", 2, 0, NULL, v, 2);
    d2[0] = 8;
    be_record(&w, 6, 2, "FORMAT", -1, 1, d2, "UNSIGNED", 8);
    be16(v, 32768);
    d2[0] = 1;
    be_record(&w, 6, 2, "OFFSET", 2, 1, d2, v, 2);
    be_f32(v, 0.01f);
    be_record(&w, 5, 2, "SCALE", 4, 1, d2, v, 4);
    be_f32(v, 2.0f);
    be_record(&w, 9, 2, "GEN_SCALE", 4, 0, NULL, v, 4);
    memcpy(file + 512, w.b, w.n);
    CHECK(w.n <= 512);
    /* frame 1: point A (10, -20, 30) residual byte 3 cameras 0x41; point B
     * invalid; analog 40000, 32768. Frame 2: A (1,2,3) valid, B (4,5,6). */
    data = file + 1024;
    be16(data + 0, 10);
    be16(data + 2, (unsigned)(65536 - 20));
    be16(data + 4, 30);
    be16(data + 6, 0x4103);
    be16(data + 8, 7);
    be16(data + 10, 7);
    be16(data + 12, 7);
    be16(data + 14, 0xffff);
    be16(data + 16, 40000);
    be16(data + 18, 32768);
    be16(data + 20, 1);
    be16(data + 22, 2);
    be16(data + 24, 3);
    be16(data + 28, 4);
    be16(data + 30, 5);
    be16(data + 32, 6);
    be16(data + 36, 0);
    be16(data + 38, 65535);
    gelos_diag_init(&d);
    CHECK_OK(gelos_c3d_read_mem(file, sizeof file, "hand.c3d", &c, &d), &d);
    if (!c)
        return;
    CHECK(c->processor == GELOS_C3D_MIPS && !c->float_data);
    CHECK(c->n_points == 2 && c->n_frames == 2 && c->n_analog == 1 && c->analog_per_frame == 2);
    CHECK(strcmp(c->point_labels[0], "A1") == 0 && strcmp(c->point_labels[1], "A1") == 0);
    CHECK(c->groups[0].locked && gelos_c3d_find_group(c, "POINT") == &c->groups[0]);
    CHECK(gelos_c3d_find_param(c, "POINT", "SCALE")->locked);
    CHECK(!gelos_c3d_find_param(c, "POINT", "RATE")->locked);
    CHECK(gelos_c3d_find_param(c, "point", "used") != NULL);
    CHECK(c->points[0] == 5.0f && c->points[1] == -10.0f && c->points[2] == 15.0f);
    CHECK(c->points[3] == 1.5f && c->cameras[0] == 0x41);
    CHECK(c->points[7] == -1.0f && c->cameras[1] == 0xff);
    CHECK(c->analog_unsigned && c->analog_offset[0] == 32768.0);
    CHECK_NEAR(c->analog[0], (40000 - 32768) * 0.01 * 2.0, 1e-4);
    CHECK_NEAR(c->analog[1], 0.0, 0);
    CHECK_NEAR(c->analog[3], (65535 - 32768) * 0.01 * 2.0, 1e-3);
    {
        gelos_take t;
        gelos_diag_init(&d);
        CHECK_OK(gelos_c3d_to_take(c, &t, &d), &d);
        if (t.xyz) {
            /* metres to millimetres */
            CHECK(t.xyz[0] == 5000.0 && t.xyz[1] == -10000.0 && t.mask[0] == 1);
            CHECK(isnan(t.xyz[3]) && t.mask[1] == 0 && t.flags[1] == 0);
            CHECK(t.xyz[3 * 3] == 2000.0 && t.mask[3] == 1);
            CHECK_NEAR(t.rate, 10, 0);
            /* a label used twice is made unique, with a warning */
            CHECK(strcmp(t.marker_names[0], "A1") == 0 && strcmp(t.marker_names[1], "A1_2") == 0);
            CHECK(d.n_warn >= 1);
        }
        gelos_take_free(&t);
    }
    gelos_c3d_free(c);
}

/* 65535 points in no frames (found by fuzz_c3d: naming them was quadratic):
 * reads, and converts in linear time. */
static void many_points_no_frames(void)
{
    char path[1024];
    unsigned char *b;
    size_t n, pos = 4;
    int patched = 0;
    tmp_path(path, sizeof path, "rt_empty.c3d");
    b = tu_slurp_exact(path, &n);
    CHECK(b != NULL);
    if (!b)
        return;
    while (pos + 4 <= (size_t)b[514] * 512) {
        const unsigned char *r = b + 512 + pos;
        int nc = (int8_t)r[0];
        size_t nl = (size_t)abs(nc);
        unsigned next = u16(r + 2 + nl);
        if (nc == 0)
            break;
        if ((int8_t)r[1] == 1 && nl == 4 && memcmp(r + 2, "USED", 4) == 0) {
            b[512 + pos + 4 + nl + 2] = 0xff;
            b[512 + pos + 4 + nl + 3] = 0xff;
            patched = 1;
        }
        if (next == 0)
            break;
        pos += 2 + nl + next;
    }
    CHECK(patched);
    {
        gelos_c3d *c = NULL;
        gelos_take t;
        gelos_diag d;
        gelos_diag_init(&d);
        CHECK_OK(gelos_c3d_read_mem(b, n, "x.c3d", &c, &d), &d);
        if (c) {
            CHECK(c->n_points == 65535 && c->n_frames == 0);
            CHECK(gelos_c3d_to_take(c, &t, NULL) == GELOS_OK);
            if (t.marker_names) {
                CHECK(t.n_markers == 65535 && strcmp(t.marker_names[65534], "M65535") == 0);
                gelos_take_free(&t);
            }
        }
        gelos_c3d_free(c);
    }
    free(b);
}

int main(void)
{
    char path[1024], buf[1024];
    unsigned char *b;
    size_t n;

    round_trip("rt_rich.c3d", 57, 7, 1, 1);
    round_trip("rt_plain.c3d", 20, 33, 0, 0);
    round_trip("rt_head.c3d", 10, 4, 1, 0);
    round_trip("rt_empty.c3d", 0, 3, 0, 0);
    round_trip("rt_long.c3d", 70000, 1, 0, 0);
    round_trip("rt_many.c3d", 3, 300, 0, 1);
    writer_errors();
    hand_built();
    many_points_no_frames();

    tmp_path(path, sizeof path, "rt_rich.c3d");
    b = tu_slurp_exact(path, &n);
    CHECK(b != NULL);
    if (b) {
        corrupt_suite(b, n, "rt_rich.c3d");
        absurd(b, n);
        doors(b, n);
        alloc_failures(b, n, "rt_rich.c3d", 1);
        free(b);
    }
    /* a real file more, when the shared data is there */
    if (tu_shared_data("c3d/s02_pc_int.c3d", buf, sizeof buf)) {
        b = tu_slurp_exact(buf, &n);
        if (b) {
            corrupt_suite(b, n, "s02_pc_int.c3d");
            doors(b, n);
            alloc_failures(b, n, "s02_pc_int.c3d", 0);
            free(b);
        }
    }
    if (tu_shared_data("c3d/s01_Eb015vr.c3d", buf, sizeof buf)) {
        b = tu_slurp_exact(buf, &n);
        if (b) {
            corrupt_suite(b, n, "s01_Eb015vr.c3d");
            free(b);
        }
    }
    return tu_finish("test_c3d_corrupt");
}
