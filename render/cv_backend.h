/* render/: the OpenCV backend, a module render loads on first use.
 *
 * OpenCV's closure (its video and image codecs pull in about 240 shared
 * libraries: ffmpeg, GDAL, ...) would otherwise be loaded and relocated by
 * every gelos command and every program that links gelos, pictures or not.
 * So cv_adapter.cc is built as its own module (gelos-opencv.so, installed
 * in LIBDIR/gelos/), and the canvas and video-reader calls of
 * gelos_render.h go through the table it returns (cv_loader.c). The module
 * links no gelos library: what it needs from gelos (diagnostics,
 * allocation, atomic writes) it gets from the host table render hands it
 * (cv_host.c), so allocation hooks and diagnostics stay the program's. */
#ifndef GELOS_CV_BACKEND_H
#define GELOS_CV_BACKEND_H

#include <stdarg.h>

#include "render_internal.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GELOS_CV_BACKEND_VERSION 1

/* What the module calls back into gelos for. */
typedef struct rnd_cv_host {
    int version;
    gelos_status (*diag_vset)(gelos_diag *d, gelos_status st, const char *path, unsigned long line,
                              unsigned long column, long long offset, const char *fmt, va_list ap);
    void *(*malloc_fn)(size_t size);
    void *(*calloc_fn)(size_t count, size_t size);
    void (*free_fn)(void *p);
    gelos_status (*write_file_atomic)(const char *path, const void *data, size_t n, gelos_diag *d);
    gelos_video_kind (*video_kind_of)(const char *path);
} rnd_cv_host;

/* The module's calls, one for each canvas and video-reader call of
 * gelos_render.h and render_internal.h, with the same contracts. */
typedef struct rnd_cv_backend {
    int version;
    size_t size; /* sizeof(rnd_cv_backend) of the module */
    gelos_status (*canvas_new)(gelos_canvas **out, int width, int height, gelos_rgb bg,
                               gelos_diag *d);
    void (*canvas_free)(gelos_canvas *c);
    int (*canvas_width)(const gelos_canvas *c);
    int (*canvas_height)(const gelos_canvas *c);
    gelos_rgb (*canvas_pixel)(const gelos_canvas *c, int x, int y);
    void (*canvas_line)(gelos_canvas *c, double x0, double y0, double x1, double y1, gelos_rgb col,
                        int thickness);
    void (*canvas_polyline)(gelos_canvas *c, const double *xy, size_t n, gelos_rgb col,
                            int thickness);
    void (*canvas_circle)(gelos_canvas *c, double x, double y, double radius, gelos_rgb col,
                          int filled);
    void (*canvas_rect)(gelos_canvas *c, double x0, double y0, double x1, double y1, gelos_rgb col,
                        double alpha, int filled);
    void (*canvas_text)(gelos_canvas *c, double x, double y, const char *text, double size,
                        gelos_rgb col, int anchor);
    void (*canvas_text_extent)(const char *text, double size, int *w, int *h);
    gelos_status (*canvas_encode_png)(const gelos_canvas *c, unsigned char **buf, size_t *n,
                                      gelos_diag *d);
    gelos_status (*canvas_write_png)(const gelos_canvas *c, const char *path, gelos_diag *d);
    void (*canvas_copy_rgb)(const gelos_canvas *c, unsigned char *rgb);
    void (*canvas_triangle)(gelos_canvas *c, const double xy[6], gelos_rgb col);
    void (*canvas_ellipse)(gelos_canvas *c, double x, double y, double rx, double ry,
                           double angle_deg, gelos_rgb col, int filled);
    gelos_status (*canvas_paste)(gelos_canvas *dst, const gelos_canvas *src, int x, int y);
    const unsigned char *(*canvas_bgr)(const gelos_canvas *c);
    gelos_status (*mjpeg_open)(rnd_mjpeg **out, const char *tmp, const char *path, int width,
                               int height, double fps, gelos_diag *d);
    gelos_status (*mjpeg_write)(rnd_mjpeg *w, const gelos_canvas *c, const char *path,
                                gelos_diag *d);
    gelos_status (*mjpeg_close)(rnd_mjpeg *w, const char *path, gelos_diag *d);
    gelos_status (*video_reader_open)(gelos_video_reader **out, const char *path, double *fps,
                                      gelos_diag *d);
    gelos_status (*video_reader_next)(gelos_video_reader *r, const gelos_canvas **frame,
                                      gelos_diag *d);
    void (*video_reader_close)(gelos_video_reader *r);
    gelos_status (*video_probe)(const char *path, size_t *frames, int *width, int *height,
                                double *fps, gelos_diag *d);
} rnd_cv_backend;

/* The module's one exported symbol: its table, after keeping `host` (which
 * must outlive it); NULL when the host's version is not one it knows. */
#define GELOS_CV_BACKEND_SYMBOL "gelos_opencv_backend"
typedef const rnd_cv_backend *(*rnd_cv_backend_fn)(const rnd_cv_host *host);

#ifdef __cplusplus
}
#endif
#endif
