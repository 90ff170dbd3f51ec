/* Plots on a canvas: panels, axes with "nice" ticks, series, bands,
 * legends and face drawings (gelos_render.h). Pure C over the canvas API. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "gelos_render.h"

#define TICK_SIZE 13.0
#define LABEL_SIZE 15.0
#define TITLE_SIZE 16.0
#define SUPTITLE_SIZE 15.0
#define MAX_TICKS 32

struct gelos_plot {
    gelos_canvas *c;
    int width, height;
    int top_band;              /* pixels kept free for the suptitle */
    double ox0, oy0, ox1, oy1; /* current panel, pixels */
    double ax0, ay0, ax1, ay1; /* its plotting area, pixels */
    double xmin, xmax, ymin, ymax;
    int has_axes;
    int integer_x; /* x ticks at whole numbers only (counts) */
};

static const gelos_rgb INK = {40, 40, 40};
static const gelos_rgb GRID = {225, 225, 225};

gelos_status gelos_plot_new(gelos_plot **out, int width, int height, gelos_diag *d)
{
    gelos_plot *p;
    gelos_status st;
    *out = NULL;
    p = gelos_calloc(1, sizeof *p);
    if (!p)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    st = gelos_canvas_new(&p->c, width, height, gelos_rgb_make(255, 255, 255), d);
    if (st) {
        gelos_free(p);
        return st;
    }
    p->width = width;
    p->height = height;
    gelos_plot_panel(p, 0, 0, 1, 1);
    *out = p;
    return GELOS_OK;
}

void gelos_plot_free(gelos_plot *p)
{
    if (!p)
        return;
    gelos_canvas_free(p->c);
    gelos_free(p);
}

/* Text centred at x, in `size` or smaller so that it fits `width` pixels. */
static void fitted_text(gelos_plot *p, double x, double y, const char *text, double size,
                        double width)
{
    int w = 0, h = 0;
    gelos_canvas_text_extent(text, size, &w, &h);
    if (w > width && w > 0)
        size *= width / (double)w;
    gelos_canvas_text(p->c, x, y, text, size, INK, GELOS_TEXT_CENTER | GELOS_TEXT_TOP);
}

gelos_canvas *gelos_plot_canvas(gelos_plot *p)
{
    return p->c;
}

void gelos_plot_suptitle(gelos_plot *p, const char *title)
{
    p->top_band = 34;
    fitted_text(p, p->width / 2.0, 8, title, SUPTITLE_SIZE, p->width - 16);
}

void gelos_plot_panel(gelos_plot *p, int col, int row, int cols, int rows)
{
    double w, h;
    if (cols < 1)
        cols = 1;
    if (rows < 1)
        rows = 1;
    w = (double)p->width / cols;
    h = (double)(p->height - p->top_band) / rows;
    p->ox0 = col * w;
    p->ox1 = (col + 1) * w;
    p->oy0 = p->top_band + row * h;
    p->oy1 = p->top_band + (row + 1) * h;
    p->ax0 = p->ox0 + 80;
    p->ax1 = p->ox1 - 18;
    p->ay0 = p->oy0 + 30;
    p->ay1 = p->oy1 - 48;
    if (p->ax1 < p->ax0 + 10)
        p->ax1 = p->ax0 + 10;
    if (p->ay1 < p->ay0 + 10)
        p->ay1 = p->ay0 + 10;
    p->has_axes = 0;
    p->integer_x = 0;
    p->xmin = p->ymin = 0;
    p->xmax = p->ymax = 1;
}

void gelos_plot_to_px(const gelos_plot *p, double x, double y, double *px, double *py)
{
    *px = p->ax0 + (x - p->xmin) / (p->xmax - p->xmin) * (p->ax1 - p->ax0);
    *py = p->ay1 - (y - p->ymin) / (p->ymax - p->ymin) * (p->ay1 - p->ay0);
}

/* Step of about (hi - lo) / target among 1, 2, 2.5, 5 x 10^k. */
static double nice_step(double lo, double hi, int target)
{
    double raw = (hi - lo) / target, mag, f;
    if (!(raw > 0) || !isfinite(raw))
        return 1;
    mag = pow(10, floor(log10(raw)));
    f = raw / mag;
    return (f < 1.5 ? 1 : f < 2.25 ? 2 : f < 3.5 ? 2.5 : f < 7.5 ? 5 : 10) * mag;
}

/* The x step: nice_step, or with integer_x the whole number at or below
 * it, at least 1 (2.5 components is no tick). */
static double x_step(const gelos_plot *p, double lo, double hi, int target)
{
    double step = nice_step(lo, hi, target);
    if (p->integer_x)
        step = step < 1 ? 1 : floor(step);
    return step;
}

static size_t ticks_step(double lo, double hi, double step, double *t)
{
    double v;
    size_t n = 0;
    for (v = ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9 && n < MAX_TICKS; v += step)
        t[n++] = fabs(v) < step * 1e-9 ? 0.0 : v;
    return n;
}

static size_t ticks(double lo, double hi, int target, double *t)
{
    return ticks_step(lo, hi, nice_step(lo, hi, target), t);
}

static void tick_label(double v, double step, char *buf, size_t n)
{
    int dec = 0;
    double s = step;
    while (dec < 6 && fabs(s - floor(s + 0.5)) > 1e-9 * fmax(1, fabs(s))) {
        s *= 10;
        dec++;
    }
    if (fabs(v) >= 1e5 || (v != 0 && fabs(v) < 1e-4))
        gelos_snprintf_c(buf, n, "%.3g", v);
    else
        gelos_snprintf_c(buf, n, "%.*f", dec, v);
}

static void fix_range(double *lo, double *hi)
{
    if (!isfinite(*lo) || !isfinite(*hi)) {
        *lo = 0;
        *hi = 1;
    }
    if (*hi < *lo) {
        double t = *lo;
        *lo = *hi;
        *hi = t;
    }
    if (*hi - *lo < 1e-12 * fmax(1, fabs(*lo))) {
        *lo -= 0.5;
        *hi += 0.5;
    }
}

static void set_range(gelos_plot *p, double xmin, double xmax, double ymin, double ymax, int equal)
{
    fix_range(&xmin, &xmax);
    fix_range(&ymin, &ymax);
    if (equal) {
        double pw = p->ax1 - p->ax0, ph = p->ay1 - p->ay0;
        double ux = (xmax - xmin) / pw, uy = (ymax - ymin) / ph; /* data units per pixel */
        if (ux > uy) {
            double mid = (ymin + ymax) / 2, half = ux * ph / 2;
            ymin = mid - half;
            ymax = mid + half;
        } else {
            double mid = (xmin + xmax) / 2, half = uy * pw / 2;
            xmin = mid - half;
            xmax = mid + half;
        }
    }
    p->xmin = xmin;
    p->xmax = xmax;
    p->ymin = ymin;
    p->ymax = ymax;
    p->has_axes = 1;
}

static void draw_title(gelos_plot *p, const char *title)
{
    double cx = (p->ax0 + p->ax1) / 2, half = cx - p->ox0 < p->ox1 - cx ? cx - p->ox0 : p->ox1 - cx;
    if (title && *title)
        fitted_text(p, cx, p->oy0 + 8, title, TITLE_SIZE, 2 * half - 12);
}

void gelos_plot_axes_blank(gelos_plot *p, double xmin, double xmax, double ymin, double ymax,
                           const char *title, int equal)
{
    /* no numbers: use the panel almost to its edges */
    p->ax0 = p->ox0 + 10;
    p->ax1 = p->ox1 - 10;
    p->ay1 = p->oy1 - 10;
    set_range(p, xmin, xmax, ymin, ymax, equal);
    draw_title(p, title);
}

void gelos_plot_axes(gelos_plot *p, double xmin, double xmax, double ymin, double ymax,
                     const char *xlabel, const char *ylabel, const char *title, int equal)
{
    double t[MAX_TICKS], step, px, py;
    size_t n, i;
    char buf[64];
    set_range(p, xmin, xmax, ymin, ymax, equal);
    gelos_canvas_rect(p->c, p->ax0, p->ay0, p->ax1, p->ay1, INK, 1, 0);
    step = x_step(p, p->xmin, p->xmax, 6);
    n = ticks_step(p->xmin, p->xmax, step, t);
    for (i = 0; i < n; i++) {
        gelos_plot_to_px(p, t[i], p->ymin, &px, &py);
        gelos_canvas_line(p->c, px, p->ay1, px, p->ay1 + 5, INK, 1);
        tick_label(t[i], step, buf, sizeof buf);
        gelos_canvas_text(p->c, px, p->ay1 + 8, buf, TICK_SIZE, INK,
                          GELOS_TEXT_CENTER | GELOS_TEXT_TOP);
    }
    step = nice_step(p->ymin, p->ymax, 5);
    n = ticks(p->ymin, p->ymax, 5, t);
    for (i = 0; i < n; i++) {
        gelos_plot_to_px(p, p->xmin, t[i], &px, &py);
        gelos_canvas_line(p->c, p->ax0 - 5, py, p->ax0, py, INK, 1);
        tick_label(t[i], step, buf, sizeof buf);
        gelos_canvas_text(p->c, p->ax0 - 8, py, buf, TICK_SIZE, INK,
                          GELOS_TEXT_RIGHT | GELOS_TEXT_MIDDLE);
    }
    if (xlabel)
        gelos_canvas_text(p->c, (p->ax0 + p->ax1) / 2, p->ay1 + 28, xlabel, LABEL_SIZE, INK,
                          GELOS_TEXT_CENTER | GELOS_TEXT_TOP);
    if (ylabel) {
        /* smaller when longer than the axis, so it never leaves the panel */
        int w = 0, h = 0;
        double size = LABEL_SIZE, room = p->ay1 - p->ay0 + 20;
        gelos_canvas_text_extent(ylabel, size, &w, &h);
        if (w > room && w > 0)
            size *= room / (double)w;
        gelos_canvas_text(p->c, p->ox0 + 4, (p->ay0 + p->ay1) / 2, ylabel, size, INK,
                          GELOS_TEXT_LEFT | GELOS_TEXT_MIDDLE | GELOS_TEXT_VERTICAL);
    }
    draw_title(p, title);
}

void gelos_plot_integer_x(gelos_plot *p)
{
    p->integer_x = 1;
}

void gelos_plot_grid(gelos_plot *p)
{
    double t[MAX_TICKS], px, py;
    size_t n, i;
    n = ticks_step(p->xmin, p->xmax, x_step(p, p->xmin, p->xmax, 6), t);
    for (i = 0; i < n; i++) {
        gelos_plot_to_px(p, t[i], p->ymin, &px, &py);
        if (px > p->ax0 + 1 && px < p->ax1 - 1)
            gelos_canvas_line(p->c, px, p->ay0 + 1, px, p->ay1 - 1, GRID, 1);
    }
    n = ticks(p->ymin, p->ymax, 5, t);
    for (i = 0; i < n; i++) {
        gelos_plot_to_px(p, p->xmin, t[i], &px, &py);
        if (py > p->ay0 + 1 && py < p->ay1 - 1)
            gelos_canvas_line(p->c, p->ax0 + 1, py, p->ax1 - 1, py, GRID, 1);
    }
}

/* Clip a pixel point to a margin around the plotting area, so a value far
 * off the range still draws a line that leaves the frame. */
static void clip_px(const gelos_plot *p, double *px, double *py)
{
    double m = 2000;
    if (*px < p->ax0 - m)
        *px = p->ax0 - m;
    if (*px > p->ax1 + m)
        *px = p->ax1 + m;
    if (*py < p->ay0 - m)
        *py = p->ay0 - m;
    if (*py > p->ay1 + m)
        *py = p->ay1 + m;
}

void gelos_plot_line(gelos_plot *p, const double *x, const double *y, size_t n, gelos_rgb col,
                     int thickness)
{
    size_t i;
    double prev_x = 0, prev_y = 0;
    int have = 0;
    /* Long series are drawn through at most ~4 points per pixel column:
     * per column the first, min, max and last values, which keeps the
     * envelope of the curve exact. Short series are drawn as given. */
    if (n <= (size_t)(4 * (p->ax1 - p->ax0))) {
        for (i = 0; i < n; i++) {
            double px, py, xv = x ? x[i] : (double)i;
            if (!isfinite(xv) || !isfinite(y[i])) {
                have = 0;
                continue;
            }
            gelos_plot_to_px(p, xv, y[i], &px, &py);
            clip_px(p, &px, &py);
            if (have)
                gelos_canvas_line(p->c, prev_x, prev_y, px, py, col, thickness);
            prev_x = px;
            prev_y = py;
            have = 1;
        }
        return;
    }
    {
        long col_cur = -1;
        double ymin = 0, ymax = 0, ylast = 0, xcol = 0;
        for (i = 0; i <= n; i++) {
            double px = 0, py = 0, xv = 0;
            long cidx = -2;
            if (i < n) {
                xv = x ? x[i] : (double)i;
                if (!isfinite(xv) || !isfinite(y[i]))
                    continue;
                gelos_plot_to_px(p, xv, y[i], &px, &py);
                clip_px(p, &px, &py);
                cidx = (long)floor(px);
            }
            if (cidx != col_cur) {
                if (col_cur != -1) {
                    /* finish the column: vertical stroke over its range */
                    if (ymax - ymin >= 1)
                        gelos_canvas_line(p->c, xcol, ymin, xcol, ymax, col, thickness);
                    prev_x = xcol;
                    prev_y = ylast;
                    have = 1;
                }
                if (i == n)
                    break;
                if (have)
                    gelos_canvas_line(p->c, prev_x, prev_y, px, py, col, thickness);
                col_cur = cidx;
                xcol = px;
                ymin = ymax = ylast = py;
            } else {
                if (py < ymin)
                    ymin = py;
                if (py > ymax)
                    ymax = py;
                ylast = py;
            }
        }
    }
}

void gelos_plot_scatter(gelos_plot *p, const double *x, const double *y, size_t n,
                        const gelos_rgb *colours, gelos_rgb col, double radius)
{
    size_t i;
    for (i = 0; i < n; i++) {
        double px, py;
        if (!isfinite(x[i]) || !isfinite(y[i]))
            continue;
        gelos_plot_to_px(p, x[i], y[i], &px, &py);
        if (px < p->ax0 || px > p->ax1 || py < p->ay0 || py > p->ay1)
            continue;
        if (radius <= 0.75)
            gelos_canvas_rect(p->c, px, py, px + 1, py + 1, colours ? colours[i] : col, 1, 1);
        else
            gelos_canvas_circle(p->c, px, py, radius, colours ? colours[i] : col, 1);
    }
}

static double clampd(double v, double lo, double hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

void gelos_plot_band(gelos_plot *p, double x0, double x1, gelos_rgb col, double alpha)
{
    double a, b, py;
    gelos_plot_to_px(p, x0, p->ymin, &a, &py);
    gelos_plot_to_px(p, x1, p->ymin, &b, &py);
    a = clampd(a, p->ax0 + 1, p->ax1 - 1);
    b = clampd(b, p->ax0 + 1, p->ax1 - 1);
    if (b > a)
        gelos_canvas_rect(p->c, a, p->ay0 + 1, b, p->ay1 - 1, col, alpha, 1);
}

void gelos_plot_rect(gelos_plot *p, double x0, double y0, double x1, double y1, gelos_rgb col,
                     double alpha)
{
    double a, b, c, e;
    gelos_plot_to_px(p, x0, y0, &a, &c);
    gelos_plot_to_px(p, x1, y1, &b, &e);
    a = clampd(a, p->ax0, p->ax1);
    b = clampd(b, p->ax0, p->ax1);
    c = clampd(c, p->ay0, p->ay1);
    e = clampd(e, p->ay0, p->ay1);
    gelos_canvas_rect(p->c, a, c, b, e, col, alpha, 1);
}

void gelos_plot_vline(gelos_plot *p, double x, gelos_rgb col, int thickness)
{
    double px, py;
    gelos_plot_to_px(p, x, p->ymin, &px, &py);
    if (px >= p->ax0 && px <= p->ax1)
        gelos_canvas_line(p->c, px, p->ay0, px, p->ay1, col, thickness);
}

void gelos_plot_hline(gelos_plot *p, double y, gelos_rgb col, int thickness)
{
    double px, py;
    gelos_plot_to_px(p, p->xmin, y, &px, &py);
    if (py >= p->ay0 && py <= p->ay1)
        gelos_canvas_line(p->c, p->ax0, py, p->ax1, py, col, thickness);
}

void gelos_plot_text(gelos_plot *p, double x, double y, const char *text, gelos_rgb col, int anchor)
{
    double px, py;
    gelos_plot_to_px(p, x, y, &px, &py);
    gelos_canvas_text(p->c, px, py, text, TICK_SIZE, col, anchor);
}

void gelos_plot_legend(gelos_plot *p, const char *const *names, const gelos_rgb *colours, size_t n,
                       int corner)
{
    int wmax = 0, w, h, row = 20;
    size_t i;
    double x0, y0, bw, bh;
    if (n == 0)
        return;
    for (i = 0; i < n; i++) {
        gelos_canvas_text_extent(names[i], TICK_SIZE, &w, &h);
        if (w > wmax)
            wmax = w;
    }
    bw = wmax + 40;
    bh = (double)row * (double)n + 8;
    x0 = (corner == 1 || corner == 2) ? p->ax0 + 8 : p->ax1 - 8 - bw;
    y0 = (corner == 2 || corner == 3) ? p->ay1 - 8 - bh : p->ay0 + 8;
    gelos_canvas_rect(p->c, x0, y0, x0 + bw, y0 + bh, gelos_rgb_make(255, 255, 255), 0.85, 1);
    gelos_canvas_rect(p->c, x0, y0, x0 + bw, y0 + bh, gelos_rgb_make(160, 160, 160), 1, 0);
    for (i = 0; i < n; i++) {
        double yy = y0 + 4 + row * (double)i + row / 2.0;
        gelos_canvas_rect(p->c, x0 + 8, yy - 5, x0 + 26, yy + 5, colours[i], 1, 1);
        gelos_canvas_text(p->c, x0 + 32, yy, names[i], TICK_SIZE, INK,
                          GELOS_TEXT_LEFT | GELOS_TEXT_MIDDLE);
    }
}

gelos_status gelos_plot_write_png(const gelos_plot *p, const char *path, gelos_diag *d)
{
    return gelos_canvas_write_png(p->c, path, d);
}
