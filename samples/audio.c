/* Synchronised audio: one "ha" per jaw pulse.
 *
 * Each pulse of the jaw (sequence.c) sounds as a burst centred on the jaw's
 * peak opening, 60 % of the pulse period long: breathy noise at its start
 * (the /h/), then a voiced part — a harmonic series on a falling f0 around
 * 180-320 Hz — both through two formant resonators (F1 600-850 Hz, F2
 * 1050-1400 Hz, per laugh) — loudness following the pulse amplitude and
 * the laugh envelope. Elsewhere there is room noise 60 dB below full scale.
 * A formant-filtered noise burst with a voiced component is all the later
 * stages need: audio-visual alignment and a loudness envelope.
 */
#include <math.h>
#include <string.h>

#include "synth_internal.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Two-pole resonator (constant peak gain), direct form I. */
typedef struct reson {
    double b0, a1, a2, y1, y2;
} reson;

static void reson_init(reson *f, double fc, double bw, double rate)
{
    double rr = exp(-M_PI * bw / rate), th = 2 * M_PI * fc / rate;
    f->a1 = 2 * rr * cos(th);
    f->a2 = -rr * rr;
    f->b0 = (1 - rr * rr) * 0.5;
    f->y1 = f->y2 = 0;
}

static double reson_run(reson *f, double x)
{
    double y = f->b0 * x + f->a1 * f->y1 + f->a2 * f->y2;
    f->y2 = f->y1;
    f->y1 = y;
    return y;
}

gelos_status synth_audio(const synth_plan *p, size_t ui, const synth_latents *L, unsigned rate,
                         int16_t **out, size_t *n_out)
{
    const synth_utt *u = &p->utt[ui];
    size_t n, i, k;
    double *x = NULL, *y = NULL;
    synth_rng r;
    reson f1, f2, room;
    double peak = 0, gain;

    *out = NULL;
    *n_out = 0;
    if (rate < 1000 || rate > 192000)
        return GELOS_ERR_RANGE;
    n = (size_t)((double)u->n_frames * (double)rate / SYN_RATE);
    x = gelos_calloc(n ? n : 1, sizeof *x);
    y = gelos_calloc(n ? n : 1, sizeof *y);
    *out = gelos_calloc(n ? n : 1, sizeof **out);
    if (!x || !y || !*out) {
        gelos_free(x);
        gelos_free(y);
        gelos_free(*out);
        *out = NULL;
        return GELOS_ERR_NOMEM;
    }
    synth_rng_seed(&r, p->opts.seed, u->stream + 0xA0D10000ull);

    /* bursts, laugh by laugh (the pulses are stored in laugh order) */
    for (k = 0; k < L->n_pulse; k++) {
        const synth_pulse *pu = &L->pulse[k];
        double period = pu->width / 0.85, half = 0.3 * period;
        double fr = pu->t * SYN_RATE, level;
        size_t fi = (size_t)synth_clamp(floor(fr), 0, (double)(u->n_frames ? u->n_frames - 1 : 0));
        double f0 = synth_rng_range(&r, 180.0, 320.0), ph = 0, jit = synth_rng_range(&r, 0.9, 1.1);
        long s0 = lround((pu->t - half) * rate), s1 = lround((pu->t + half) * rate), s;
        /* loudness follows the jaw latent at the peak (laugh envelope x pulse) */
        level = synth_clamp(L->lat[fi * LAT_COUNT + LAT_JAW], 0.0, 1.6) * pu->amp;
        for (s = s0 < 0 ? 0 : s0; s < s1 && (size_t)s < n; s++) {
            double v = (double)(s - s0) / (double)(s1 - s0), env = 0.5 * (1 - cos(2 * M_PI * v));
            double fcur = f0 * (1.0 - 0.15 * v) * jit, voiced = 0, breath;
            int h;
            double hs1, hs2, c2;
            ph += 2 * M_PI * fcur / rate;
            if (ph > 2 * M_PI)
                ph -= 2 * M_PI;
            /* harmonics by the Chebyshev recurrence sin(h x) = 2 cos x sin((h-1) x) - sin((h-2) x)
             */
            hs1 = sin(ph);
            c2 = 2 * cos(ph);
            hs2 = 0;
            for (h = 1; h <= 8; h++) {
                double sh = h == 1 ? hs1 : c2 * hs1 - hs2;
                if (h > 1) {
                    hs2 = hs1;
                    hs1 = sh;
                }
                voiced += sh / h;
            }
            breath = synth_rng_normal(&r);
            x[s] +=
                level * env * ((v < 0.3 ? 1.0 : 0.35) * breath + (v < 0.2 ? 0.2 : 1.0) * voiced);
        }
    }
    {
        double F1 = synth_rng_range(&r, 600, 850), F2 = synth_rng_range(&r, 1050, 1400);
        reson_init(&f1, F1, 120, rate);
        reson_init(&f2, F2, 160, rate);
        reson_init(&room, 300, 800, rate);
    }
    for (i = 0; i < n; i++) {
        double e = x[i];
        y[i] = 4.0 * reson_run(&f1, e) + 2.5 * reson_run(&f2, e) + 0.15 * e;
        if (fabs(y[i]) > peak)
            peak = fabs(y[i]);
    }
    /* loud laughs reach -3 dBFS; a take without laughter keeps gain 1 */
    gain = peak > 0 ? 0.7 * 32767.0 / (peak > 1.0 ? peak : 1.0) : 0;
    for (i = 0; i < n; i++) {
        double v = gain * y[i] + 33.0 * 4.0 * reson_run(&room, synth_rng_normal(&r));
        (*out)[i] = (int16_t)lrint(synth_clamp(v, -32768.0, 32767.0));
    }
    *n_out = n;
    gelos_free(x);
    gelos_free(y);
    return GELOS_OK;
}
