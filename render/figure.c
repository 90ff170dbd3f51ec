/* Figures (core/gelos_figure.h) drawn onto a plot: each item is one
 * gelos_plot call, so every stage's pictures share the plot's fonts,
 * margins, ticks, title line and the class colours. */
#include <math.h>

#include "gelos_render.h"

/* A line with dashes of 9 pixels and gaps of 5, measured along the curve
 * in pixels, so a dashed series reads the same at any scale. */
static void dashed_line(gelos_plot *p, const double *x, const double *y, size_t n, gelos_rgb col,
                        int thickness)
{
    gelos_canvas *c = gelos_plot_canvas(p);
    const double on = 9, period = 14;
    double phase = 0, px0 = 0, py0 = 0;
    int have = 0;
    size_t i;
    for (i = 0; i < n; i++) {
        double xv = x ? x[i] : (double)i, px, py, len, t;
        if (!isfinite(xv) || !isfinite(y[i])) {
            have = 0;
            continue;
        }
        gelos_plot_to_px(p, xv, y[i], &px, &py);
        if (!have) {
            px0 = px;
            py0 = py;
            have = 1;
            continue;
        }
        len = hypot(px - px0, py - py0);
        /* the parts of [phase, phase + len) that fall in a dash */
        for (t = 0; t < len;) {
            double pos = fmod(phase + t, period), end;
            if (pos < on) {
                end = fmin(len, t + (on - pos));
                gelos_canvas_line(c, px0 + (px - px0) * t / len, py0 + (py - py0) * t / len,
                                  px0 + (px - px0) * end / len, py0 + (py - py0) * end / len, col,
                                  thickness);
            } else {
                end = fmin(len, t + (period - pos));
            }
            t = end;
        }
        phase = fmod(phase + len, period);
        px0 = px;
        py0 = py;
    }
}

static void draw_item(gelos_plot *p, const gelos_fig_item *it)
{
    switch (it->kind) {
    case GELOS_FIG_PANEL:
        gelos_plot_panel(p, it->i[0], it->i[1], it->i[2], it->i[3]);
        break;
    case GELOS_FIG_AXES:
        gelos_plot_axes(p, it->r[0], it->r[1], it->r[2], it->r[3], it->text[0], it->text[1],
                        it->text[2], it->i[0]);
        break;
    case GELOS_FIG_AXES_BLANK:
        gelos_plot_axes_blank(p, it->r[0], it->r[1], it->r[2], it->r[3], it->text[2], it->i[0]);
        break;
    case GELOS_FIG_GRID:
        gelos_plot_grid(p);
        break;
    case GELOS_FIG_INTEGER_X:
        gelos_plot_integer_x(p);
        break;
    case GELOS_FIG_LINE:
        if (!it->y)
            break;
        if (it->i[0])
            dashed_line(p, it->x, it->y, it->n, it->col, (int)it->size);
        else
            gelos_plot_line(p, it->x, it->y, it->n, it->col, (int)it->size);
        break;
    case GELOS_FIG_SCATTER:
        if (it->x && it->y)
            gelos_plot_scatter(p, it->x, it->y, it->n, it->colours, it->col, it->size);
        break;
    case GELOS_FIG_BARS: {
        size_t k;
        for (k = 0; it->x && it->y && k < it->n; k++)
            if (it->y[k] != 0)
                gelos_plot_rect(p, it->x[k], 0, it->x[k] + it->r[0], it->y[k], it->col, it->size);
        break;
    }
    case GELOS_FIG_BAND:
        gelos_plot_band(p, it->r[0], it->r[1], it->col, it->size);
        break;
    case GELOS_FIG_RECT:
        gelos_plot_rect(p, it->r[0], it->r[1], it->r[2], it->r[3], it->col, it->size);
        break;
    case GELOS_FIG_VLINE:
        gelos_plot_vline(p, it->r[0], it->col, (int)it->size);
        break;
    case GELOS_FIG_HLINE:
        gelos_plot_hline(p, it->r[0], it->col, (int)it->size);
        break;
    case GELOS_FIG_TEXT:
        gelos_plot_text(p, it->r[0], it->r[1], it->text[0] ? it->text[0] : "", it->col, it->i[0]);
        break;
    case GELOS_FIG_LEGEND:
        if (it->names && it->colours)
            gelos_plot_legend(p, (const char *const *)it->names, it->colours, it->n, it->i[0]);
        break;
    case GELOS_FIG_FACE: {
        size_t(*edges)[2] = NULL, n_edges = 0;
        if (!it->x)
            break;
        /* without memory for the wireframe the markers are still drawn */
        if (it->i[0] > 0 && gelos_face_edges_nearest(it->y ? it->y : it->x, it->n, (size_t)it->i[0],
                                                     &edges, &n_edges))
            n_edges = 0;
        gelos_plot_face(p, it->x, it->n, (const size_t(*)[2])edges, n_edges, it->colours, it->col,
                        it->size, (const char *const *)it->names);
        gelos_free(edges);
        break;
    }
    case GELOS_FIG_CROSS: {
        double px, py, h = it->size;
        gelos_canvas *c = gelos_plot_canvas(p);
        gelos_plot_to_px(p, it->r[0], it->r[1], &px, &py);
        gelos_canvas_line(c, px - h, py, px + h, py, it->col, 2);
        gelos_canvas_line(c, px, py - h, px, py + h, it->col, 2);
        break;
    }
    }
}

gelos_status gelos_figure_draw(const gelos_figure *f, gelos_plot **out, gelos_diag *d)
{
    gelos_plot *p;
    gelos_status st;
    size_t i;
    *out = NULL;
    if (f->status)
        return gelos_diag_set(d, f->status, "", 0, 0, -1, "the figure is incomplete: %s",
                              gelos_status_str(f->status));
    if ((st = gelos_plot_new(&p, f->width, f->height, d)))
        return st;
    if (f->suptitle) {
        gelos_plot_suptitle(p, f->suptitle);
        gelos_plot_panel(p, 0, 0, 1, 1); /* below the title line */
    }
    for (i = 0; i < f->n; i++)
        draw_item(p, &f->items[i]);
    *out = p;
    return GELOS_OK;
}

gelos_status gelos_figure_write_png(const gelos_figure *f, const char *path, gelos_diag *d)
{
    gelos_plot *p;
    gelos_status st = gelos_figure_draw(f, &p, d);
    if (st)
        return st;
    st = gelos_plot_write_png(p, path, d);
    gelos_plot_free(p);
    return st;
}

gelos_status gelos_figure_sink_png(void *ud, const char *path, const gelos_figure *f, gelos_diag *d)
{
    (void)ud;
    return gelos_figure_write_png(f, path, d);
}
