/* The blink model as a figure (core/gelos_figure.h), the paper's Figs.
 * 13-15: the generic blink shape, and the histograms of the delays between
 * blinks and of their durations under the kernel densities fitted on them. */
#include <math.h>
#include <string.h>

#include "gelos_hmm.h"

#define KDE_POINTS 200

/* Density histogram of v[n] over [lo, hi) in k bins: x[k] left edges,
 * y[k] count / (n * width), so it shares the density's axis. */
static double histogram(const double *v, size_t n, double lo, double hi, size_t k, double *x,
                        double *y)
{
    double w = (hi - lo) / (double)k, top = 0;
    size_t i;
    for (i = 0; i < k; i++) {
        x[i] = lo + w * (double)i;
        y[i] = 0;
    }
    for (i = 0; i < n; i++) {
        double b = floor((v[i] - lo) / w);
        if (b >= 0 && b < (double)k)
            y[(size_t)b] += 1;
        else if (v[i] == hi)
            y[k - 1] += 1;
    }
    for (i = 0; i < k; i++) {
        y[i] /= (double)n * w;
        top = fmax(top, y[i]);
    }
    return top;
}

/* One panel: the histogram of v[n] (values in s, drawn times `unit`, in
 * `uname`) and the model's density `which` (gelos_blink_density: 'd' the
 * delays, weighted against the takes' lengths, log-normal kernels of
 * bandwidth bw in log s when m->delay_log; 'l' the durations) over it, per
 * second whatever the unit of the axis, so both panels read alike. */
static void density_panel(gelos_figure *f, int col, const gelos_blink_model *m, char which,
                          const double *v, size_t n, double bw, double unit, const char *uname,
                          const char *xlabel, const char *title)
{
    const int in_log = which == 'd' && m->delay_log;
    double lo = INFINITY, hi = -INFINITY, top, hx[40], hy[40], kx[KDE_POINTS], ky[KDE_POINTS];
    size_t i, k;
    char t[160];
    for (i = 0; i < n; i++) {
        lo = fmin(lo, v[i]);
        hi = fmax(hi, v[i]);
    }
    if (!(hi > lo)) {
        lo -= 0.05;
        hi += 0.05;
    }
    /* the density's tails, not below 0 (a delay or a duration is positive) */
    if (in_log) {
        lo = fmax(0, lo) * exp(-2 * bw);
        hi *= exp(2 * bw);
    } else {
        lo = fmax(0, lo - 2 * bw);
        hi += 2 * bw;
    }
    k = (size_t)ceil(sqrt((double)n)) + 2;
    if (k > 40)
        k = 40;
    top = histogram(v, n, lo, hi, k, hx, hy);
    for (i = 0; i < KDE_POINTS; i++) {
        kx[i] = lo + (hi - lo) * (double)i / (KDE_POINTS - 1);
        ky[i] = gelos_blink_density(m, which, kx[i]);
        top = fmax(top, ky[i]);
    }
    for (i = 0; i < k; i++)
        hx[i] *= unit;
    for (i = 0; i < KDE_POINTS; i++)
        kx[i] *= unit;
    if (in_log)
        gelos_snprintf_c(t, sizeof t, "%s: %zu values, log-normal kernels of %.3g (log s)", title,
                         n, bw);
    else
        gelos_snprintf_c(t, sizeof t, "%s: %zu values, bandwidth %.3g %s", title, n, bw * unit,
                         uname);
    gelos_fig_panel(f, col, 0, 3, 1);
    gelos_fig_axes(f, lo * unit, hi * unit, 0, 1.1 * top, xlabel, "density (1/s)", t, 0);
    gelos_fig_grid(f);
    gelos_fig_bars(f, hx, hy, k, (hi - lo) / (double)k * unit, gelos_palette(0), 0.35);
    gelos_fig_line(f, kx, ky, KDE_POINTS, gelos_palette(0), 2);
    if (col == 2) {
        const char *names[2] = {"corpus (histogram)", "fitted density (KDE)"};
        gelos_rgb cols[2];
        cols[0] = gelos_rgb_make(180, 205, 225);
        cols[1] = gelos_palette(0);
        gelos_fig_legend(f, names, cols, 2, GELOS_LEGEND_TOP_RIGHT);
    }
}

gelos_status gelos_blink_model_figure(const gelos_blink_model *m, gelos_figure *f)
{
    double x[1024];
    size_t i, n = m->shape_len < 1024 ? m->shape_len : 1024;
    gelos_figure_init(f, 1500, 480);
    if (!(m->rate > 0) || n < 2 || m->n_delay < 2 || m->n_dur < 2)
        return GELOS_ERR_INVALID;
    gelos_fig_suptitle(f, "Eye blinks: the generic blink (Fig. 13), the delays between blinks "
                          "(Fig. 14) and their durations (Fig. 15)");
    for (i = 0; i < n; i++)
        x[i] = 1000.0 * (double)i / m->rate;
    gelos_fig_panel(f, 0, 0, 3, 1);
    gelos_fig_axes(f, 0, x[n - 1], 0, 1.05, "time in the blink (ms)", "factor on the opening",
                   "generic blink shape", 0);
    gelos_fig_grid(f);
    gelos_fig_line(f, x, m->shape, n, gelos_ink(), 2);
    gelos_fig_scatter(f, x, m->shape, n, NULL, gelos_ink(), 3);
    density_panel(f, 1, m, 'd', m->delay, m->n_delay, m->delay_bw, 1, "s",
                  "delay between blinks (s)", "delays");
    density_panel(f, 2, m, 'l', m->dur, m->n_dur, m->dur_bw, 1000, "ms", "blink duration (ms)",
                  "durations");
    return f->status;
}
