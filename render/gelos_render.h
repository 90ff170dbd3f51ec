/* gelos — render: pictures for reports and reviews.
 *
 * Two layers:
 *  - a canvas (gelos_canvas): an RGB raster with lines, circles, rectangles
 *    and text in pixel coordinates, and PNG output. It is the only part
 *    that touches OpenCV (render/cv_adapter.cc).
 *  - a plot (gelos_plot): one canvas holding one or more panels, each with
 *    data ranges, axes with ticks and labels, line series, scatters, class
 *    bands, vertical markers, text and a legend, in data coordinates; and a
 *    face drawing (markers seen from the front).
 *
 * Drawing calls never fail (they are clipped to the canvas); only creation
 * and output return a status. Colours are 8-bit sRGB.
 */
#ifndef GELOS_RENDER_H
#define GELOS_RENDER_H

#include "gelos_core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gelos_rgb {
    unsigned char r, g, b;
} gelos_rgb;

static inline gelos_rgb gelos_rgb_make(unsigned char r, unsigned char g, unsigned char b)
{
    gelos_rgb c;
    c.r = r;
    c.g = g;
    c.b = b;
    return c;
}

/* A qualitative palette of 10 colours (Tableau 10), i modulo 10. */
GELOS_API gelos_rgb gelos_palette(size_t i);

/* ---- canvas (pixel coordinates, origin top-left, y down) ---------------- */

typedef struct gelos_canvas gelos_canvas;

/* Text anchors: horizontal and vertical placement relative to (x, y). */
enum {
    GELOS_TEXT_LEFT = 0, GELOS_TEXT_CENTER = 1, GELOS_TEXT_RIGHT = 2,
    GELOS_TEXT_TOP = 0, GELOS_TEXT_MIDDLE = 4, GELOS_TEXT_BOTTOM = 8,
    GELOS_TEXT_VERTICAL = 16 /* read bottom to top (a y-axis label) */
};

/* A width x height canvas (1..16384 each) filled with `bg`. */
GELOS_API gelos_status gelos_canvas_new(gelos_canvas **out, int width, int height, gelos_rgb bg,
                                        gelos_diag *d);
GELOS_API void gelos_canvas_free(gelos_canvas *c);
GELOS_API int gelos_canvas_width(const gelos_canvas *c);
GELOS_API int gelos_canvas_height(const gelos_canvas *c);
/* Colour of a pixel (tests); black outside the canvas. */
GELOS_API gelos_rgb gelos_canvas_pixel(const gelos_canvas *c, int x, int y);

/* Anti-aliased line of `thickness` pixels (>= 1). Non-finite points are
 * skipped. */
GELOS_API void gelos_canvas_line(gelos_canvas *c, double x0, double y0, double x1, double y1,
                                 gelos_rgb col, int thickness);
/* Connected line through n points xy[n][2]; a non-finite point breaks it. */
GELOS_API void gelos_canvas_polyline(gelos_canvas *c, const double *xy, size_t n, gelos_rgb col,
                                     int thickness);
GELOS_API void gelos_canvas_circle(gelos_canvas *c, double x, double y, double radius,
                                   gelos_rgb col, int filled);
/* Rectangle between two corners, blended with weight alpha (0..1) when
 * filled, an outline of 1 pixel otherwise. */
GELOS_API void gelos_canvas_rect(gelos_canvas *c, double x0, double y0, double x1, double y1,
                                 gelos_rgb col, double alpha, int filled);
/* Text (ASCII) at (x, y) with anchor flags; size is the font height in
 * pixels (about). */
GELOS_API void gelos_canvas_text(gelos_canvas *c, double x, double y, const char *text,
                                 double size, gelos_rgb col, int anchor);
/* Width and height in pixels that gelos_canvas_text would use. */
GELOS_API void gelos_canvas_text_extent(const char *text, double size, int *w, int *h);

/* PNG bytes in a fresh buffer (gelos_malloc; free with gelos_free). */
GELOS_API gelos_status gelos_canvas_encode_png(const gelos_canvas *c, unsigned char **buf,
                                               size_t *n, gelos_diag *d);
/* Write a PNG atomically. */
GELOS_API gelos_status gelos_canvas_write_png(const gelos_canvas *c, const char *path,
                                              gelos_diag *d);

/* ---- video --------------------------------------------------------------
 * Motion-JPEG AVI files through OpenCV's writer: they play in common
 * players and browsers' tools, and every OpenCV build writes them. */

typedef struct gelos_video gelos_video;

/* Open a video of width x height pixels at fps frames per second for
 * `path` (which should end in .avi). Frames go to a temporary file beside
 * it; the video appears at path only when gelos_video_close succeeds. */
GELOS_API gelos_status gelos_video_open(gelos_video **out, const char *path, int width, int height,
                                        double fps, gelos_diag *d);
/* Append a frame: a canvas of the video's size (GELOS_ERR_INVALID
 * otherwise). */
GELOS_API gelos_status gelos_video_add(gelos_video *v, const gelos_canvas *c, gelos_diag *d);
/* Finish the file and move it to its path; v is released in every case. */
GELOS_API gelos_status gelos_video_close(gelos_video *v, gelos_diag *d);
/* Release v and remove its temporary file (NULL accepted). */
GELOS_API void gelos_video_abort(gelos_video *v);
/* What a video file holds, as OpenCV's reader sees it: frames decoded,
 * their size and the rate in the file. */
GELOS_API gelos_status gelos_video_probe(const char *path, size_t *frames, int *width,
                                         int *height, double *fps, gelos_diag *d);

/* ---- plot (data coordinates) -------------------------------------------- */

typedef struct gelos_plot gelos_plot;

/* A plot of width x height pixels (white), with one panel filling it. */
GELOS_API gelos_status gelos_plot_new(gelos_plot **out, int width, int height, gelos_diag *d);
GELOS_API void gelos_plot_free(gelos_plot *p);
GELOS_API gelos_canvas *gelos_plot_canvas(gelos_plot *p);

/* Make panel (col, row) of a cols x rows grid the current one; the next
 * calls draw into it. The whole canvas is the default grid 1 x 1. A title
 * given to gelos_plot_suptitle keeps a band at the top free. */
GELOS_API void gelos_plot_panel(gelos_plot *p, int col, int row, int cols, int rows);
GELOS_API void gelos_plot_suptitle(gelos_plot *p, const char *title);

/* Data range of the current panel and its axes: frame, ticks at "nice"
 * values with their numbers, axis labels (NULL for none) and a title.
 * With equal set, one data unit has the same length on both axes (the
 * range is widened to fill the panel). */
GELOS_API void gelos_plot_axes(gelos_plot *p, double xmin, double xmax, double ymin, double ymax,
                               const char *xlabel, const char *ylabel, const char *title,
                               int equal);
/* Axes without ticks and numbers (face drawings). */
GELOS_API void gelos_plot_axes_blank(gelos_plot *p, double xmin, double xmax, double ymin,
                                     double ymax, const char *title, int equal);
/* Light horizontal and vertical lines at the ticks. Call after axes. */
GELOS_API void gelos_plot_grid(gelos_plot *p);

/* Pixel position of a data point in the current panel. */
GELOS_API void gelos_plot_to_px(const gelos_plot *p, double x, double y, double *px, double *py);

/* Line through (x[i], y[i]); x may be NULL (then 0, 1, 2, ...). */
GELOS_API void gelos_plot_line(gelos_plot *p, const double *x, const double *y, size_t n,
                               gelos_rgb col, int thickness);
/* Dots of `radius` pixels; colours[i] per point when not NULL, else col. */
GELOS_API void gelos_plot_scatter(gelos_plot *p, const double *x, const double *y, size_t n,
                                  const gelos_rgb *colours, gelos_rgb col, double radius);
/* Vertical band [x0, x1] over the whole panel height (class bands). */
GELOS_API void gelos_plot_band(gelos_plot *p, double x0, double x1, gelos_rgb col, double alpha);
/* Filled rectangle in data coordinates. */
GELOS_API void gelos_plot_rect(gelos_plot *p, double x0, double y0, double x1, double y1,
                               gelos_rgb col, double alpha);
GELOS_API void gelos_plot_vline(gelos_plot *p, double x, gelos_rgb col, int thickness);
GELOS_API void gelos_plot_hline(gelos_plot *p, double y, gelos_rgb col, int thickness);
/* Text at a data point (anchor flags as for the canvas). */
GELOS_API void gelos_plot_text(gelos_plot *p, double x, double y, const char *text,
                               gelos_rgb col, int anchor);
/* Legend box in the panel's top-right (corner 0), top-left (1),
 * bottom-left (2) or bottom-right (3). */
GELOS_API void gelos_plot_legend(gelos_plot *p, const char *const *names,
                                 const gelos_rgb *colours, size_t n, int corner);

GELOS_API gelos_status gelos_plot_write_png(const gelos_plot *p, const char *path,
                                            gelos_diag *d);

/* ---- faces --------------------------------------------------------------- */

/* Draw n markers xyz[n][3] (mm, head frame) seen from the front: picture
 * x = head X (the subject's left appears on the right, as a viewer facing
 * the subject sees it), picture y = head Y (up); in the current panel,
 * whose axes must be set (gelos_plot_axes_blank with equal = 1). Edges
 * edges[k][0..1] (marker indices) are drawn first when n_edges > 0;
 * colours[i] per marker when not NULL, else col; labels[i] drawn beside a
 * marker when not NULL. */
GELOS_API void gelos_plot_face(gelos_plot *p, const double *xyz, size_t n,
                               const size_t (*edges)[2], size_t n_edges,
                               const gelos_rgb *colours, gelos_rgb col, double radius,
                               const char *const *labels);

/* Edges that join each marker to its nearest neighbours in the X-Y
 * projection (a readable wireframe for any marker set): up to k per marker,
 * no duplicates. *edges is a fresh array (gelos_free) of *n_edges pairs. */
GELOS_API gelos_status gelos_face_edges_nearest(const double *xyz, size_t n, size_t k,
                                                size_t (**edges)[2], size_t *n_edges);

#ifdef __cplusplus
}
#endif
#endif
