/* The corpus plan (sequence types, laughs, oscillations, sessions,
 * durations) and the per-utterance latent trajectories (face actions, head
 * pose, blinks, laugh pulses).
 *
 * Distributions (samples/README.md explains each):
 *  - sequence types: a shuffled deck of the paper's Table 2 counts (A 36,
 *    A-B-A 124, C 21, C-B-C 23, other 46 per 250), scaled to the corpus size
 *    by largest remainders, so the full preset reproduces them exactly;
 *  - head oscillations per laugh: a deck of Table 3 (1: 13, 2: 24, 3: 23,
 *    4: 39, >= 5: 164 per 263 laughs); ">= 5" draws 5 + a geometric count;
 *  - oscillation periods 0.3-1 s, laugh durations 0.5-20 s, neutral
 *    stretches lognormal, all neutral stretches then scaled together so the
 *    corpus lasts 11.556 s per utterance on average (48.15 min for 250);
 *  - jaw pulses at 4-5 Hz in bouts, blinks every ~3 s (lognormal), rarer
 *    during strong laughter.
 */
#include <math.h>
#include <string.h>

#include "synth_internal.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- random numbers ------------------------------------------------------ */

static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

void synth_rng_seed(synth_rng *r, uint64_t seed, uint64_t stream)
{
    uint64_t x = seed ^ (stream * 0xD1B54A32D192ED03ull);
    int i;
    (void)splitmix64(&x);
    for (i = 0; i < 4; i++)
        r->s[i] = splitmix64(&x);
}

static uint64_t rotl(uint64_t x, int k)
{
    return (x << k) | (x >> (64 - k));
}

uint64_t synth_rng_next(synth_rng *r)
{
    uint64_t *s = r->s;
    uint64_t result = rotl(s[1] * 5, 7) * 9;
    uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
}

double synth_rng_uniform(synth_rng *r)
{
    return (double)(synth_rng_next(r) >> 11) * 0x1.0p-53;
}

double synth_rng_range(synth_rng *r, double lo, double hi)
{
    return lo + (hi - lo) * synth_rng_uniform(r);
}

double synth_rng_normal(synth_rng *r)
{
    /* Box-Muller, one value per call (reproducible, no hidden state) */
    double u1 = synth_rng_uniform(r), u2 = synth_rng_uniform(r);
    if (u1 < 1e-300)
        u1 = 1e-300;
    return sqrt(-2.0 * log(u1)) * cos(2.0 * M_PI * u2);
}

double synth_rng_lognormal(synth_rng *r, double mean, double sigma)
{
    double mu = log(mean) - 0.5 * sigma * sigma;
    return exp(mu + sigma * synth_rng_normal(r));
}

size_t synth_rng_below(synth_rng *r, size_t n)
{
    return n ? (size_t)(synth_rng_uniform(r) * (double)n) % n : 0;
}

double synth_clamp(double x, double lo, double hi)
{
    return x < lo ? lo : x > hi ? hi : x;
}

static double smoothstep(double u)
{
    u = synth_clamp(u, 0.0, 1.0);
    return u * u * (3.0 - 2.0 * u);
}

const char *synth_class_name(synth_class c)
{
    switch (c) {
    case SYN_A:
        return "A";
    case SYN_B:
        return "B";
    case SYN_C:
        return "C";
    }
    return "?";
}

/* ---- decks ----------------------------------------------------------------- */

typedef struct deck_entry {
    const char *seq;
    unsigned count; /* per 250 utterances */
} deck_entry;

static const deck_entry main_deck[] = {{"A", 36}, {"A-B-A", 124}, {"C", 21}, {"C-B-C", 23}};

/* "Other" sequences: 46 per 250 with 116 laughs between them, so the corpus
 * holds the paper's 263 laughs (147 in A-B-A and C-B-C files). */
static const deck_entry other_deck[] = {{"B", 3},
                                        {"A-B", 3},
                                        {"B-A", 3},
                                        {"C-B-A", 3},
                                        {"A-B-C", 3},
                                        {"A-B-A-B-A", 6},
                                        {"C-B-C-B-C", 3},
                                        {"A-B-C-B-A", 3},
                                        {"C-B-A-B-A", 2},
                                        {"A-B-A-B-A-B-A", 5},
                                        {"A-B-A-B-A-B-A-B-A", 5},
                                        {"A-B-A-B-A-B-A-B-A-B-A", 4},
                                        {"A-B-A-B-A-B-A-B-A-B-A-B-A", 3}};

static const char *const small_deck[12] = {"A",     "A", "A-B-A", "A-B-A",     "A-B-A", "A-B-A",
                                           "A-B-A", "C", "C-B-C", "A-B-A-B-A", "B-A",   "A-B-C"};

/* Largest-remainder apportionment of `total` items over counts scaled from
 * `sum` to `total`; ties go to the earlier entry. */
static void apportion(const unsigned *counts, size_t k, unsigned sum, size_t total, size_t *out)
{
    size_t i, given = 0;
    double rem[32];
    for (i = 0; i < k; i++) {
        double exact = (double)counts[i] * (double)total / (double)sum;
        out[i] = (size_t)floor(exact);
        rem[i] = exact - (double)out[i];
        given += out[i];
    }
    while (given < total) {
        size_t best = 0;
        for (i = 1; i < k; i++)
            if (rem[i] > rem[best])
                best = i;
        out[best]++;
        rem[best] = -1.0;
        given++;
    }
}

static void shuffle_ptr(synth_rng *r, const char **v, size_t n)
{
    size_t i;
    for (i = n; i > 1; i--) {
        size_t j = synth_rng_below(r, i);
        const char *t = v[i - 1];
        v[i - 1] = v[j];
        v[j] = t;
    }
}

static void shuffle_uint(synth_rng *r, unsigned *v, size_t n)
{
    size_t i;
    for (i = n; i > 1; i--) {
        size_t j = synth_rng_below(r, i);
        unsigned t = v[i - 1];
        v[i - 1] = v[j];
        v[j] = t;
    }
}

static int seq_has_a(const char *s)
{
    return strchr(s, 'A') != NULL;
}

/* ---- the plan ---------------------------------------------------------------- */

void synth_plan_free(synth_plan *p)
{
    if (!p)
        return;
    gelos_free(p->utt);
    memset(p, 0, sizeof *p);
}

/* Parse "A-B-A" into segment classes. */
static gelos_status parse_seq(const char *s, synth_utt *u)
{
    size_t n = 0;
    for (; *s; s++) {
        if (*s == '-')
            continue;
        if (n == SYN_MAX_SEG)
            return GELOS_ERR_RANGE;
        u->seg[n++].cls = *s == 'A' ? SYN_A : *s == 'B' ? SYN_B : SYN_C;
    }
    u->n_seg = n;
    return GELOS_OK;
}

/* Draw the structure of one laugh and return its duration in seconds. */
static double plan_laugh(synth_rng *r, synth_laugh *L, double *osc_t)
{
    double period0 = synth_rng_range(r, 0.42, 0.78), lead, tail, sum = 0, dur;
    unsigned k;
    L->intensity = synth_rng_range(r, 0.35, 1.0);
    L->smile = synth_rng_range(r, 0.7, 1.2);
    L->jaw_mm = 15.0 + 30.0 * synth_clamp(L->intensity * synth_rng_range(r, 0.85, 1.15), 0.0, 1.0);
    L->asym = synth_rng_range(r, -0.45, 0.45);
    L->brow =
        synth_rng_uniform(r) < 0.7 ? synth_rng_range(r, 0.1, 0.9) : -synth_rng_range(r, 0.2, 0.8);
    L->tilt_deg = 5.0 + 15.0 * synth_clamp(0.3 * synth_rng_uniform(r) + 0.7 * L->intensity, 0, 1);
    L->pulse_hz = synth_rng_range(r, 4.0, 5.0);
    L->on_s = synth_rng_range(r, 0.15, 0.5);
    L->off_s = synth_rng_range(r, 0.25, 0.9);
    for (k = 0; k < L->n_osc; k++) {
        osc_t[k] = synth_clamp(period0 * (1.0 + 0.15 * synth_rng_normal(r)), 0.3, 1.0);
        sum += osc_t[k];
    }
    lead = L->on_s * synth_rng_range(r, 0.5, 1.0);
    tail = L->off_s * synth_rng_range(r, 0.6, 1.0) + synth_rng_range(r, 0.05, 0.3);
    dur = lead + sum + tail;
    if (dur > 19.8) {
        /* shorten the periods, keeping them at 0.3 s or more */
        double scale = (19.8 - lead - tail) / sum;
        sum = 0;
        for (k = 0; k < L->n_osc; k++) {
            osc_t[k] = synth_clamp(osc_t[k] * scale, 0.3, 1.0);
            sum += osc_t[k];
        }
        dur = lead + sum + tail;
    }
    if (dur < 0.5) {
        tail += 0.5 - dur;
        dur = 0.5;
    }
    osc_t[L->n_osc] = lead; /* handed back after the periods */
    return dur;
}

/* What the planning stages hand on, besides the plan itself. */
typedef struct plan_work {
    synth_rng master;   /* the corpus's own draws, in stage order */
    const char **seqs;  /* [n_utt] sequence of each utterance */
    unsigned *osc_deck; /* [n_laugh] oscillations of each laugh */
    double *dur;        /* [n_utt][SYN_MAX_SEG] seconds */
    double *periods;    /* [n_utt][SYN_MAX_LAUGH][SYN_MAX_OSC + 1] */
    size_t n_laugh;
} plan_work;

/* The sequence deck: the small preset's twelve, or the paper's Table 2
 * counts apportioned to n utterances; shuffled. */
static void plan_sequences(synth_plan *p, const gelos_synth_opts *o, plan_work *w)
{
    size_t i, j, n = p->n_utt;
    if (o->preset == GELOS_SYNTH_SMALL && n == 12) {
        for (i = 0; i < n; i++)
            w->seqs[i] = small_deck[i];
    } else {
        unsigned cm[5], co[sizeof other_deck / sizeof other_deck[0]];
        size_t am[5], ao[sizeof other_deck / sizeof other_deck[0]];
        size_t no = sizeof other_deck / sizeof other_deck[0], pos = 0;
        for (i = 0; i < 4; i++)
            cm[i] = main_deck[i].count;
        cm[4] = 46;
        apportion(cm, 5, 250, n, am);
        for (i = 0; i < no; i++)
            co[i] = other_deck[i].count;
        apportion(co, no, 46, am[4], ao);
        for (i = 0; i < 4; i++)
            for (j = 0; j < am[i]; j++)
                w->seqs[pos++] = main_deck[i].seq;
        for (i = 0; i < no; i++)
            for (j = 0; j < ao[i]; j++)
                w->seqs[pos++] = other_deck[i].seq;
    }
    shuffle_ptr(&w->master, w->seqs, n);
}

/* Sessions: contiguous blocks; each needs an utterance with an A segment
 * to hold its neutral frame, borrowed from a session with two. */
static void plan_sessions(synth_plan *p, plan_work *w)
{
    size_t i, j, k, n = p->n_utt, per = n / p->n_sessions;
    for (i = 0; i < n; i++) {
        size_t s = i / (per ? per : 1);
        p->utt[i].session = (unsigned)(s >= p->n_sessions ? p->n_sessions : s + 1);
    }
    for (k = 1; k <= p->n_sessions; k++) {
        size_t here = n, cnt[SYN_MAX_SESSIONS + 1] = {0};
        for (i = 0; i < n; i++)
            if (p->utt[i].session == k && seq_has_a(w->seqs[i]))
                here = i;
        if (here != n)
            continue;
        for (i = 0; i < n; i++)
            if (seq_has_a(w->seqs[i]))
                cnt[p->utt[i].session]++;
        for (i = 0; i < n && here == n; i++)
            if (seq_has_a(w->seqs[i]) && cnt[p->utt[i].session] >= 2)
                here = i;
        for (j = 0; j < n && here != n; j++)
            if (p->utt[j].session == k) {
                const char *t = w->seqs[j];
                w->seqs[j] = w->seqs[here];
                w->seqs[here] = t;
                break;
            }
    }
}

/* Each utterance's name, segments and laughs; w->n_laugh counts them. */
static gelos_status plan_utterances(synth_plan *p, plan_work *w, gelos_diag *d)
{
    size_t i, j;
    for (i = 0; i < p->n_utt; i++) {
        synth_utt *u = &p->utt[i];
        /* sessions <= SYN_MAX_SESSIONS, utterances <= 100000 (the modulos
         * only tell the compiler so) */
        snprintf(u->name, sizeof u->name, "s%u_u%03lu", u->session % 1000u,
                 (unsigned long)((i + 1) % 1000000u));
        snprintf(u->seq, sizeof u->seq, "%s", w->seqs[i]);
        if (parse_seq(w->seqs[i], u) != GELOS_OK)
            return gelos_diag_set(d, GELOS_ERR_RANGE, NULL, 0, 0, -1, "sequence %s too long",
                                  w->seqs[i]);
        u->stream = 1000000u + i;
        u->neutral_frame = -1;
        for (j = 0; j < u->n_seg; j++)
            if (u->seg[j].cls == SYN_B) {
                if (u->n_laugh == SYN_MAX_LAUGH)
                    return gelos_diag_set(d, GELOS_ERR_RANGE, NULL, 0, 0, -1,
                                          "sequence %s has too many laughs", w->seqs[i]);
                u->laugh[u->n_laugh++].seg = j;
                w->n_laugh++;
            }
    }
    return GELOS_OK;
}

/* The oscillation deck over all laughs: the paper's counts of 1, 2, 3, 4
 * and >= 5 oscillations, the last 5 + a geometric number. */
static gelos_status plan_osc_deck(plan_work *w, gelos_diag *d)
{
    static const unsigned osc_counts[5] = {13, 24, 23, 39, 164};
    size_t ao[5], pos = 0, i, j;
    if (!w->n_laugh)
        return GELOS_OK;
    w->osc_deck = gelos_calloc(w->n_laugh, sizeof *w->osc_deck);
    if (!w->osc_deck)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    apportion(osc_counts, 5, 263, w->n_laugh, ao);
    for (i = 0; i < 5; i++)
        for (j = 0; j < ao[i]; j++)
            w->osc_deck[pos++] = (unsigned)(i + 1);
    shuffle_uint(&w->master, w->osc_deck, w->n_laugh);
    for (i = 0; i < w->n_laugh; i++)
        if (w->osc_deck[i] == 5) {
            /* 5 + geometric with mean 4, at most SYN_MAX_OSC - 8 */
            unsigned extra = 0;
            while (extra < SYN_MAX_OSC - 13 && synth_rng_uniform(&w->master) < 0.8)
                extra++;
            w->osc_deck[i] = 5 + extra;
        }
    return GELOS_OK;
}

/* The sessions' own parameters: marker offsets, noise, head pose. */
static void plan_session_params(synth_plan *p, plan_work *w)
{
    size_t k, m, j;
    for (k = 0; k < p->n_sessions; k++) {
        synth_session *s = &p->sess[k];
        for (m = 0; m < GELOS_SYNTH_N_FACE; m++) {
            double v[3], nrm, len = synth_rng_range(&w->master, 1.0, 2.0);
            do {
                v[0] = synth_rng_normal(&w->master);
                v[1] = synth_rng_normal(&w->master);
                v[2] = synth_rng_normal(&w->master);
                nrm = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            } while (nrm < 1e-6);
            for (j = 0; j < 3; j++)
                s->offset[m][j] = v[j] / nrm * len;
        }
        s->noise_mm = synth_rng_range(&w->master, 0.1, 0.3);
        s->base_pos[0] = 15.0 * synth_rng_normal(&w->master);
        s->base_pos[1] = 1200.0 + 10.0 * synth_rng_normal(&w->master);
        s->base_pos[2] = 15.0 * synth_rng_normal(&w->master);
        s->base_euler[0] = 3.0 * synth_rng_normal(&w->master);
        s->base_euler[1] = 2.0 * synth_rng_normal(&w->master);
        s->base_euler[2] = 1.5 * synth_rng_normal(&w->master);
        s->host = p->n_utt;
        s->neutral_frame = -1;
    }
}

/* Per-utterance draws of the laughs and neutral stretches (each utterance
 * its own stream), then the neutral stretches scaled so the corpus lasts
 * 11.556 s per utterance (250 utterances: 288,900 frames, the paper's N). */
static void plan_durations(synth_plan *p, const gelos_synth_opts *o, plan_work *w)
{
    size_t i, j, li = 0, n = p->n_utt;
    double laugh_total = 0, neutral_total = 0, target, scale;
    for (i = 0; i < n; i++) {
        synth_utt *u = &p->utt[i];
        synth_rng r;
        size_t lk = 0;
        synth_rng_seed(&r, o->seed, 500000u + i);
        for (j = 0; j < u->n_seg; j++) {
            double *dj = &w->dur[i * SYN_MAX_SEG + j];
            if (u->seg[j].cls == SYN_B) {
                synth_laugh *L = &u->laugh[lk];
                L->n_osc = w->osc_deck[li++];
                *dj = plan_laugh(&r, L, &w->periods[(i * SYN_MAX_LAUGH + lk) * (SYN_MAX_OSC + 1)]);
                laugh_total += *dj;
                lk++;
            } else {
                if (u->n_seg == 1)
                    *dj = synth_rng_lognormal(&r, 4.5, 0.45);
                else if (j == 0 || j + 1 == u->n_seg)
                    *dj = synth_rng_lognormal(&r, 2.2, 0.5);
                else
                    *dj = synth_rng_lognormal(&r, 1.6, 0.5);
                neutral_total += *dj;
            }
        }
    }
    target = 11.556 * (double)n;
    scale = neutral_total > 0 ? (target - laugh_total) / neutral_total : 1.0;
    scale = synth_clamp(scale, 0.4, 2.5);
    for (i = 0; i < n; i++) {
        synth_utt *u = &p->utt[i];
        for (j = 0; j < u->n_seg; j++)
            if (u->seg[j].cls != SYN_B) {
                double *dj = &w->dur[i * SYN_MAX_SEG + j];
                *dj = *dj * scale;
                if (*dj < 0.3)
                    *dj = 0.3;
            }
    }
}

/* Neutral frames: the first long-enough A stretch of each session (its
 * segment index for now). */
static void plan_neutral_stretches(synth_plan *p, plan_work *w)
{
    size_t i, j, k, n = p->n_utt;
    for (k = 0; k < p->n_sessions; k++) {
        synth_session *s = &p->sess[k];
        for (i = 0; i < n && s->host == n; i++) {
            synth_utt *u = &p->utt[i];
            if (u->session != k + 1)
                continue;
            for (j = 0; j < u->n_seg; j++)
                if (u->seg[j].cls == SYN_A) {
                    double *dj = &w->dur[i * SYN_MAX_SEG + j];
                    if (*dj < 1.2)
                        *dj = 1.5;
                    s->host = i;
                    u->neutral_frame = (long)j;
                    break;
                }
        }
    }
}

/* Seconds to frames: segment bounds, laugh minima, neutral frames. */
static void plan_frames(synth_plan *p, const plan_work *w)
{
    size_t i, j, k;
    p->total_frames = 0;
    for (i = 0; i < p->n_utt; i++) {
        synth_utt *u = &p->utt[i];
        double t = 0;
        size_t lk = 0;
        for (j = 0; j < u->n_seg; j++) {
            double dj = w->dur[i * SYN_MAX_SEG + j];
            u->seg[j].start = (size_t)lround(t * SYN_RATE);
            t += dj;
            u->seg[j].end = (size_t)lround(t * SYN_RATE);
            if (u->seg[j].cls == SYN_B) {
                synth_laugh *L = &u->laugh[lk];
                const double *per_t = &w->periods[(i * SYN_MAX_LAUGH + lk) * (SYN_MAX_OSC + 1)];
                double tb = (double)u->seg[j].start / SYN_RATE + per_t[L->n_osc];
                L->osc[0] = (size_t)lround(tb * SYN_RATE);
                for (k = 0; k < L->n_osc; k++) {
                    tb += per_t[k];
                    L->osc[k + 1] = (size_t)lround(tb * SYN_RATE);
                }
                if (L->osc[L->n_osc] >= u->seg[j].end)
                    L->osc[L->n_osc] = u->seg[j].end - 1;
                lk++;
            }
        }
        u->n_frames = u->seg[u->n_seg - 1].end;
        if (u->neutral_frame >= 0) {
            const synth_segment *g = &u->seg[u->neutral_frame];
            u->neutral_frame = (long)((g->start + g->end) / 2);
            p->sess[u->session - 1].neutral_frame = u->neutral_frame;
        }
        p->total_frames += u->n_frames;
    }
}

gelos_status synth_plan_make(synth_plan *p, const gelos_synth_opts *o, gelos_diag *d)
{
    plan_work w;
    size_t n, k;
    gelos_status st = GELOS_OK;

    memset(p, 0, sizeof *p);
    memset(&w, 0, sizeof w);
    p->opts = *o;
    synth_face_model_init(&p->model);
    n = o->n_utterances ? o->n_utterances : (o->preset == GELOS_SYNTH_SMALL ? 12 : 250);
    if (n > 100000)
        return gelos_diag_set(d, GELOS_ERR_RANGE, NULL, 0, 0, -1, "%zu utterances: at most 100000",
                              n);
    p->n_utt = n;
    p->n_sessions = o->preset == GELOS_SYNTH_SMALL ? 2 : 5;
    if (p->n_sessions > n)
        p->n_sessions = (unsigned)n;
    p->utt = gelos_calloc(n, sizeof *p->utt);
    w.seqs = gelos_calloc(n, sizeof *w.seqs);
    w.dur = gelos_calloc(n * SYN_MAX_SEG, sizeof *w.dur);
    w.periods = gelos_calloc(n * SYN_MAX_LAUGH * (SYN_MAX_OSC + 1), sizeof *w.periods);
    if (!p->utt || !w.seqs || !w.dur || !w.periods) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1,
                            "out of memory planning %zu utterances", n);
        goto done;
    }
    synth_rng_seed(&w.master, o->seed, 0);
    plan_sequences(p, o, &w);
    plan_sessions(p, &w);
    if ((st = plan_utterances(p, &w, d)) || (st = plan_osc_deck(&w, d)))
        goto done;
    plan_session_params(p, &w);
    plan_durations(p, o, &w);
    plan_neutral_stretches(p, &w);
    plan_frames(p, &w);
    for (k = 0; k < p->n_sessions; k++)
        if (p->sess[k].host == n) {
            st = gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                "session %zu has no neutral stretch", k + 1);
            break;
        }
done:
    gelos_free(w.seqs);
    gelos_free(w.osc_deck);
    gelos_free(w.dur);
    gelos_free(w.periods);
    if (st)
        synth_plan_free(p);
    return st;
}

/* ---- per-utterance latent trajectories ---------------------------------------- */

void synth_latents_free(synth_latents *L)
{
    if (!L)
        return;
    gelos_free(L->lat);
    gelos_free(L->jitter);
    gelos_free(L->euler);
    gelos_free(L->pos);
    gelos_free(L->pulse);
    gelos_free(L->blink);
    memset(L, 0, sizeof *L);
}

/* Smooth random signal with unit-ish standard deviation: white noise
 * through two first-order low-pass stages with time constant tau. */
typedef struct smooth_noise {
    double a, g, x1, x2;
} smooth_noise;

static void sn_init(smooth_noise *s, synth_rng *r, double tau)
{
    s->a = 1.0 / (tau * SYN_RATE);
    s->g = sqrt(2.0 * s->a); /* stationary variance of the first stage: 1 */
    s->x1 = synth_rng_normal(r);
    s->x2 = s->x1;
}

static double sn_next(smooth_noise *s, synth_rng *r)
{
    s->x1 += -s->a * s->x1 + s->g * synth_rng_normal(r);
    s->x2 += s->a * (s->x1 - s->x2);
    return s->x2 * 1.41421356; /* the second stage halves the variance */
}

/* Sum of sinusoids: smooth drift (C-infinity, so it adds no spurious local
 * minima to the head pitch). */
typedef struct drift {
    double amp[4], f[4], ph[4];
} drift;

static void drift_init(drift *dr, synth_rng *r, double sd, double fmin, double fmax)
{
    int i;
    for (i = 0; i < 4; i++) {
        dr->amp[i] = sd * synth_rng_range(r, 0.5, 1.0) * 0.7;
        dr->f[i] = synth_rng_range(r, fmin, fmax);
        dr->ph[i] = synth_rng_range(r, 0, 2 * M_PI);
    }
}

static double drift_at(const drift *dr, double t)
{
    double v = 0;
    int i;
    for (i = 0; i < 4; i++)
        v += dr->amp[i] * sin(2 * M_PI * dr->f[i] * t + dr->ph[i]);
    return v;
}

static gelos_status push_pulse(synth_latents *L, double t, double w, double amp)
{
    if (L->n_pulse == L->cap_pulse) {
        synth_pulse *np = gelos_grow(L->pulse, &L->cap_pulse, L->cap_pulse + 1, sizeof *np, 64);
        if (!np)
            return GELOS_ERR_NOMEM;
        L->pulse = np;
    }
    L->pulse[L->n_pulse].t = t;
    L->pulse[L->n_pulse].width = w;
    L->pulse[L->n_pulse].amp = amp;
    L->n_pulse++;
    return GELOS_OK;
}

static gelos_status push_blink(synth_latents *L, size_t onset, size_t len)
{
    if (L->n_blink == L->cap_blink) {
        synth_blink *nb = gelos_grow(L->blink, &L->cap_blink, L->cap_blink + 1, sizeof *nb, 16);
        if (!nb)
            return GELOS_ERR_NOMEM;
        L->blink = nb;
    }
    L->blink[L->n_blink].onset = onset;
    L->blink[L->n_blink].len = len;
    L->n_blink++;
    return GELOS_OK;
}

/* Closure 0..1 of a blink at phase u in [0, 1]: the lid closes in the first
 * 38 % and opens, more slowly, in the rest. */
static double blink_shape(double u)
{
    const double cf = 0.38;
    double s;
    if (u <= 0 || u >= 1)
        return 0;
    if (u < cf) {
        s = sin(0.5 * M_PI * u / cf);
        return s * s;
    }
    s = cos(0.5 * M_PI * (u - cf) / (1 - cf));
    return s * s;
}

#ifndef JAW_MEAN
#define JAW_MEAN 0.15
#endif
#ifndef SMILE_VAR
#define SMILE_VAR 0.25
#endif
#ifndef EXTRA_MAX
#define EXTRA_MAX 0.7
#endif
#ifndef JIT_B
#define JIT_B 0.7
#endif
#ifndef ASYM_VAR
#define ASYM_VAR 0.2
#endif

/* A laugh's jaw pulses, appended to L->pulse: from mid-onset to the start
 * of the offset, in bouts separated by short inhalations. */
static gelos_status laugh_pulses(const synth_laugh *Lg, synth_rng *r, synth_latents *L, double ts,
                                 double te)
{
    double period = 1.0 / Lg->pulse_hz, t, bout_end;
    gelos_status st;
    t = ts + 0.5 * Lg->on_s;
    bout_end = t + synth_rng_range(r, 1.5, 4.0);
    while (t < te - 0.6 * Lg->off_s) {
        double amp = synth_rng_range(r, 0.55, 1.0);
        st = push_pulse(L, t, 0.85 * period, amp);
        if (st != GELOS_OK)
            return st;
        t += period * (1.0 + 0.08 * synth_rng_normal(r));
        if (t > bout_end) {
            t += synth_rng_range(r, 0.2, 0.45);
            bout_end = t + synth_rng_range(r, 1.5, 4.0);
        }
    }
    return GELOS_OK;
}

/* A laugh's head motion added to L->euler: pitch down to the first
 * minimum, one bump per oscillation with minima exactly at osc[k] (with
 * yaw and roll beside it), back up after the last, by next_start (the next
 * laugh's start) at the latest. */
static void laugh_head(const synth_utt *u, const synth_laugh *Lg, synth_rng *r, synth_latents *L,
                       size_t next_start)
{
    size_t s = u->seg[Lg->seg].start, e = u->seg[Lg->seg].end, f, k;
    unsigned n = Lg->n_osc;
    double m[SYN_MAX_OSC + 1], T = Lg->tilt_deg;
    size_t b0 = Lg->osc[0], bn = Lg->osc[n], back_end;
    double side = synth_rng_uniform(r) < 0.5 ? -1.0 : 1.0;
    for (k = 0; k <= n; k++)
        m[k] = -T * (0.75 + 0.25 * sin(M_PI * (double)k / (double)(n ? n : 1)));
    for (f = s; f < b0; f++) {
        double uu = (double)(f - s) / (double)(b0 - s);
        L->euler[f * 3 + 1] += m[0] * smoothstep(uu);
    }
    for (k = 0; k < n; k++) {
        size_t a0 = Lg->osc[k], a1 = Lg->osc[k + 1];
        double dm = m[k + 1] - m[k];
        double A = synth_rng_range(r, 1.5, 4.0) * (0.6 + 0.4 * Lg->intensity);
        if (A < 1.5 * fabs(dm))
            A = 1.5 * fabs(dm);
        for (f = a0; f < a1; f++) {
            double uu = (double)(f - a0) / (double)(a1 - a0), sb = sin(M_PI * uu);
            L->euler[f * 3 + 1] += m[k] + dm * smoothstep(uu) + A * sb * sb;
            L->euler[f * 3 + 2] += side * 0.25 * A * sin(2 * M_PI * uu);
            L->euler[f * 3 + 0] += 0.2 * A * sb * sb * side;
        }
    }
    back_end = e + 40;
    if (back_end > next_start)
        back_end = next_start;
    if (back_end > u->n_frames)
        back_end = u->n_frames;
    if (back_end <= bn + 1)
        back_end = bn + 2 <= u->n_frames ? bn + 2 : u->n_frames;
    for (f = bn; f < back_end; f++) {
        double uu = (double)(f - bn) / (double)(back_end - bn);
        L->euler[f * 3 + 1] += m[n] * (1.0 - smoothstep(uu));
    }
}

/* One laugh: face latents, jaw pulses (laugh_pulses), head pitch/yaw/roll
 * (laugh_head); env and pulse_sig get the laugh's envelope and jaw pulse
 * signal over its frames. */
static gelos_status laugh_latents(const synth_utt *u, const synth_laugh *Lg, synth_rng *r,
                                  synth_latents *L, double *env, double *pulse_sig,
                                  size_t next_start)
{
    const synth_segment *g = &u->seg[Lg->seg];
    size_t s = g->start, e = g->end, f, k;
    double ts = (double)s / SYN_RATE, te = (double)e / SYN_RATE;
    smooth_noise n_env, n_asym, n_brow, n_smile, n_ulip;
    double stretch = synth_rng_range(r, 0.0, 0.35), ulip = synth_rng_range(r, 0.0, 0.5);
    double funnel = synth_rng_range(r, 0.0, 0.4);
    double extra_w[5];
    smooth_noise n_extra[5];
    size_t p0 = L->n_pulse;
    gelos_status st;

    sn_init(&n_env, r, 0.6);
    sn_init(&n_asym, r, 0.8);
    sn_init(&n_brow, r, 1.0);
    sn_init(&n_smile, r, 0.7);
    sn_init(&n_ulip, r, 0.5);
    for (k = 0; k < 5; k++) {
        extra_w[k] = synth_rng_range(r, 0.0, EXTRA_MAX);
        sn_init(&n_extra[k], r, 0.5);
    }
    if ((st = laugh_pulses(Lg, r, L, ts, te)) != GELOS_OK)
        return st;
    for (f = s; f < e; f++) {
        double tf = (double)f / SYN_RATE;
        double w = smoothstep((tf - ts) / Lg->on_s) * smoothstep((te - tf) / Lg->off_s);
        double en = w * (1.0 + 0.1 * sn_next(&n_env, r));
        /* the jaw opens after the smile has begun and closes before it fades */
        double ej = smoothstep((tf - ts - 0.3 * Lg->on_s) / Lg->on_s) *
                    smoothstep((te - 0.2 * Lg->off_s - tf) / (0.8 * Lg->off_s));
        double sm = synth_clamp(1.0 + SMILE_VAR * sn_next(&n_smile, r), 0.6, 1.4);
        double a = synth_clamp(Lg->asym + ASYM_VAR * sn_next(&n_asym, r), -0.7, 0.7);
        double *lat = &L->lat[f * LAT_COUNT];
        double pv = 0;
        for (k = p0; k < L->n_pulse; k++) {
            double x = (tf - L->pulse[k].t) / L->pulse[k].width;
            if (x > -0.5 && x < 0.5)
                pv += L->pulse[k].amp * 0.5 * (1 + cos(2 * M_PI * x));
        }
        env[f] = en * Lg->intensity;
        pulse_sig[f] = ej * pv;
        lat[LAT_SMILE_L] += en * synth_clamp(Lg->smile * (1 + a) * sm, 0.0, 1.35);
        lat[LAT_SMILE_R] += en * synth_clamp(Lg->smile * (1 - a) * sm, 0.0, 1.35);
        lat[LAT_JAW] += ej * (Lg->jaw_mm / 30.0) * (JAW_MEAN + (1 - JAW_MEAN) * pv);
        if (Lg->brow > 0)
            lat[LAT_BROW_UP] += en * Lg->brow * (1 + 0.3 * sn_next(&n_brow, r));
        else
            lat[LAT_BROW_DOWN] += -en * Lg->brow * (1 + 0.3 * sn_next(&n_brow, r));
        lat[LAT_STRETCH_L] += en * stretch * (1 + a);
        lat[LAT_STRETCH_R] += en * stretch * (1 - a);
        lat[LAT_UPPERLIP] += en * ulip * (1 + 0.3 * sn_next(&n_ulip, r));
        for (k = 0; k < 5; k++)
            lat[LAT_NOSE + k] += en * extra_w[k] * fabs(1 + 0.6 * sn_next(&n_extra[k], r));
        lat[LAT_FUNNEL] += en * funnel * pv;
    }
    laugh_head(u, Lg, r, L, next_start);
    return GELOS_OK;
}

/* C: shaky neutral — a faint smile, jaw and brow drift and a tremor added
 * to L->lat over each neutral (C) segment; cw gets each frame's weight of
 * it (0 outside those segments). */
static void shaky_neutral(const synth_utt *u, synth_rng *r, synth_latents *L, double *cw)
{
    size_t j, f, k;
    for (j = 0; j < u->n_seg; j++) {
        const synth_segment *g = &u->seg[j];
        smooth_noise sn[LAT_BLINK];
        double mean_smile = synth_rng_range(r, 0.04, 0.12);
        double tremor_hz = synth_rng_range(r, 5.0, 8.0), ph = synth_rng_range(r, 0, 2 * M_PI);
        static const double sd[LAT_BLINK] = {0.06, 0.06, 0.03, 0.12, 0.08, 0.08, 0.08,
                                             0.1,  0.1,  0.08, 0.08, 0.08, 0.08, 0.08};
        if (g->cls != SYN_C)
            continue;
        for (k = 0; k < LAT_BLINK; k++)
            sn_init(&sn[k], r, 0.7);
        for (f = g->start; f < g->end; f++) {
            double tf = (double)f / SYN_RATE;
            double w =
                smoothstep((double)(f - g->start) / 20.0) * smoothstep((double)(g->end - f) / 20.0);
            double *lat = &L->lat[f * LAT_COUNT];
            double common = sn_next(&sn[0], r);
            lat[LAT_SMILE_L] += w * fabs(mean_smile + sd[0] * common);
            lat[LAT_SMILE_R] +=
                w * fabs(mean_smile + sd[1] * (0.7 * common + 0.3 * sn_next(&sn[1], r)));
            lat[LAT_JAW] += w * (0.02 + sd[2] * fabs(sn_next(&sn[2], r)) +
                                 0.008 * sin(2 * M_PI * tremor_hz * tf + ph));
            cw[f] = w;
            for (k = LAT_BROW_UP; k < LAT_BLINK; k++) {
                double v = sd[k] * sn_next(&sn[k], r);
                lat[k] += w * (k == LAT_BROW_DOWN || k >= LAT_NOSE ? fabs(v) : v);
            }
        }
    }
}

/* soft tissue: every marker coordinate wobbles on its own, most while
 * laughing (sub-millimetre; what no action of the model explains); fills
 * L->jitter from the neutral weight cw and the laugh envelope env. */
static void soft_tissue(synth_rng *r, synth_latents *L, const double *env, const double *cw)
{
    smooth_noise jn[GELOS_SYNTH_N_FACE * 3];
    size_t f, k;
    for (k = 0; k < GELOS_SYNTH_N_FACE * 3; k++)
        sn_init(&jn[k], r, 0.25);
    for (f = 0; f < L->n; f++) {
        double w = 0.04 + 0.25 * cw[f] + JIT_B * synth_clamp(env[f], 0.0, 1.0);
        for (k = 0; k < GELOS_SYNTH_N_FACE * 3; k++)
            L->jitter[f * GELOS_SYNTH_N_FACE * 3 + k] = w * sn_next(&jn[k], r);
    }
}

/* the session's neutral frame: no deformation at all there (the face
 * latents and the jitter fade to 0 within ~15 frames of it) */
static void still_neutral(const synth_utt *u, synth_latents *L)
{
    size_t f, k;
    if (u->neutral_frame < 0)
        return;
    for (f = 0; f < L->n; f++) {
        double x = ((double)f - (double)u->neutral_frame) / 15.0;
        double g = 1.0 - exp(-x * x);
        for (k = 0; k < LAT_BLINK; k++)
            L->lat[f * LAT_COUNT + k] *= g;
        for (k = 0; k < GELOS_SYNTH_N_FACE * 3; k++)
            L->jitter[f * GELOS_SYNTH_N_FACE * 3 + k] *= g;
    }
}

/* blinks: a clock that runs slower during strong laughter (env); each
 * blink recorded in L->blink and its closure written to LAT_BLINK, none
 * within 40 frames of the neutral frame. */
static gelos_status blinks(const synth_utt *u, synth_rng *r, synth_latents *L, const double *env)
{
    size_t n = L->n, f;
    double clock = 0, next = synth_rng_lognormal(r, 3.0, 0.55) * synth_rng_range(r, 0.1, 1.0);
    gelos_status st;
    for (f = 0; f < n; f++) {
        clock += (1.0 - 0.65 * synth_clamp(env[f], 0, 1)) / SYN_RATE;
        if (clock >= next) {
            double dsec = synth_clamp(synth_rng_lognormal(r, 0.2, 0.3), 0.1, 0.4);
            size_t len = (size_t)lround(dsec * SYN_RATE), q;
            long nf = u->neutral_frame;
            if (nf >= 0 && (long)(f + len) >= nf - 40 && (long)f <= nf + 40)
                continue; /* keep the neutral frame's eyes open: wait */
            if (f + len > n)
                break;
            st = push_blink(L, f, len);
            if (st != GELOS_OK)
                return st;
            for (q = 0; q < len; q++)
                L->lat[(f + q) * LAT_COUNT + LAT_BLINK] =
                    blink_shape(((double)q + 0.5) / (double)len);
            f += len;
            clock = 0;
            next = synth_clamp(synth_rng_lognormal(r, 3.0, 0.55), 0.3, 20.0);
        }
    }
    return GELOS_OK;
}

/* head pose: rest pose + drift + laugh motion, translation from a
 * rotation about the neck and the body's bounce with each pulse; L->euler
 * (the laugh motion on entry) becomes the whole pose's angles. */
static void head_pose(const synth_session *ss, synth_latents *L, const drift *dr_e,
                      const drift *dr_p, const double *pulse_sig)
{
    size_t f, k;
    for (f = 0; f < L->n; f++) {
        double tf = (double)f / SYN_RATE, e[3], e0[3], q[4], q0[4], v[3] = {0, -110, -25};
        double a[3], b[3];
        for (k = 0; k < 3; k++) {
            e[k] = ss->base_euler[k] + drift_at(&dr_e[k], tf) + L->euler[f * 3 + k];
            e0[k] = ss->base_euler[k];
        }
        gelos_euler_to_quat(e, q);
        gelos_euler_to_quat(e0, q0);
        /* the head turns about a neck point 110 mm below and 25 mm behind
         * its centre: centre = neck + R (-v) */
        gelos_quat_rotate(q, v, a);
        gelos_quat_rotate(q0, v, b);
        for (k = 0; k < 3; k++) {
            L->euler[f * 3 + k] = e[k];
            L->pos[f * 3 + k] = ss->base_pos[k] + drift_at(&dr_p[k], tf) + (b[k] - a[k]);
        }
        L->pos[f * 3 + 1] -= 1.5 * pulse_sig[f];
        L->pos[f * 3 + 2] += 1.0 * pulse_sig[f];
    }
}

/* The stages in order (each drawing from the utterance's one random
 * stream): micro-motion, shaky neutral, head drift, laughs, soft tissue,
 * the still neutral frame, blinks, head pose. */
gelos_status synth_latents_make(const synth_plan *p, size_t ui, synth_latents *L)
{
    const synth_utt *u = &p->utt[ui];
    const synth_session *ss = &p->sess[u->session - 1];
    size_t n = u->n_frames, f, j, k;
    synth_rng r;
    double *env = NULL, *pulse_sig = NULL, *cw = NULL;
    gelos_status st = GELOS_ERR_NOMEM;
    smooth_noise micro[LAT_COUNT];
    drift dr_e[3], dr_p[3];

    memset(L, 0, sizeof *L);
    synth_rng_seed(&r, p->opts.seed, u->stream);
    L->n = n;
    L->lat = gelos_calloc(n * LAT_COUNT, sizeof *L->lat);
    L->euler = gelos_calloc(n * 3, sizeof *L->euler);
    L->pos = gelos_calloc(n * 3, sizeof *L->pos);
    env = gelos_calloc(n, sizeof *env);
    pulse_sig = gelos_calloc(n, sizeof *pulse_sig);
    cw = gelos_calloc(n, sizeof *cw);
    L->jitter = gelos_calloc(n * GELOS_SYNTH_N_FACE * 3, sizeof *L->jitter);
    if (!L->lat || !L->euler || !L->pos || !env || !pulse_sig || !cw || !L->jitter)
        goto fail;

    /* A: micro-motion of every action, ~0.1 mm */
    for (k = 0; k < LAT_COUNT; k++)
        sn_init(&micro[k], &r, 0.5);
    for (f = 0; f < n; f++)
        for (k = 0; k < LAT_BLINK; k++)
            L->lat[f * LAT_COUNT + k] = 0.012 * sn_next(&micro[k], &r);
    shaky_neutral(u, &r, L, cw);

    /* head: smooth drift everywhere */
    drift_init(&dr_e[0], &r, 1.5, 0.02, 0.2);
    drift_init(&dr_e[1], &r, 1.0, 0.02, 0.2);
    drift_init(&dr_e[2], &r, 0.7, 0.02, 0.2);
    for (k = 0; k < 3; k++)
        drift_init(&dr_p[k], &r, 2.0, 0.02, 0.15);

    /* B: laughs */
    for (j = 0; j < u->n_laugh; j++) {
        size_t next = j + 1 < u->n_laugh ? u->seg[u->laugh[j + 1].seg].start : n;
        st = laugh_latents(u, &u->laugh[j], &r, L, env, pulse_sig, next);
        if (st != GELOS_OK)
            goto fail;
    }
    soft_tissue(&r, L, env, cw);
    still_neutral(u, L);
    if ((st = blinks(u, &r, L, env)) != GELOS_OK)
        goto fail;
    head_pose(ss, L, dr_e, dr_p, pulse_sig);
    gelos_free(env);
    gelos_free(pulse_sig);
    gelos_free(cw);
    return GELOS_OK;
fail:
    gelos_free(env);
    gelos_free(pulse_sig);
    gelos_free(cw);
    synth_latents_free(L);
    return st;
}
