/* The canvas and video-reader calls of gelos_render.h, forwarded to the
 * OpenCV module (cv_backend.h), which is loaded the first time a canvas is
 * made or a video read. Looked for, in order: $GELOS_OPENCV_BACKEND (a
 * path); beside the build tree's render library when this code runs from
 * the build tree; the installed LIBDIR/gelos/gelos-opencv.so; gelos/
 * beside the file holding this code (a relocated libgelos.so). */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cv_backend.h"

#ifndef GELOS_CV_BUILD_PATH
#define GELOS_CV_BUILD_PATH ""
#endif
#ifndef GELOS_CV_BUILD_ROOT
#define GELOS_CV_BUILD_ROOT ""
#endif
#ifndef GELOS_CV_INSTALL_PATH
#define GELOS_CV_INSTALL_PATH ""
#endif
#define CV_MODULE_NAME "gelos-opencv.so"

static const rnd_cv_host cv_host = {
    GELOS_CV_BACKEND_VERSION, gelos_diag_vset,    gelos_malloc, gelos_calloc, gelos_free,
    gelos_write_file_atomic,  gelos_video_kind_of};
static const rnd_cv_backend *cv;
static char cv_error[900];
static pthread_once_t cv_once = PTHREAD_ONCE_INIT;

/* Try one path; 1 when the module is loaded, else the reason appended. */
static int cv_try(const char *path)
{
    void *h;
    rnd_cv_backend_fn entry;
    size_t used = strlen(cv_error);
    if (!path[0])
        return 0;
    if (!(h = dlopen(path, RTLD_NOW | RTLD_LOCAL))) {
        const char *e = dlerror();
        snprintf(cv_error + used, sizeof cv_error - used, "%s%s", used ? "; " : "", e ? e : path);
        return 0;
    }
    *(void **)(&entry) = dlsym(h, GELOS_CV_BACKEND_SYMBOL);
    if (entry && (cv = entry(&cv_host)) != NULL && cv->version == GELOS_CV_BACKEND_VERSION &&
        cv->size >= sizeof *cv)
        return 1;
    cv = NULL;
    snprintf(cv_error + used, sizeof cv_error - used, "%s%s: not a gelos %d OpenCV module",
             used ? "; " : "", path, GELOS_CV_BACKEND_VERSION);
    dlclose(h);
    return 0;
}

static void cv_load(void)
{
    const char *env = getenv("GELOS_OPENCV_BACKEND");
    Dl_info info;
    char here[4096] = "";
    if (dladdr(&cv_once, &info) && info.dli_fname)
        snprintf(here, sizeof here, "%s", info.dli_fname);
    if (env && env[0]) {
        cv_try(env);
        return;
    }
    if (GELOS_CV_BUILD_ROOT[0] &&
        strncmp(here, GELOS_CV_BUILD_ROOT "/", strlen(GELOS_CV_BUILD_ROOT) + 1) == 0 &&
        cv_try(GELOS_CV_BUILD_PATH))
        return;
    if (cv_try(GELOS_CV_INSTALL_PATH))
        return;
    {
        char *slash = strrchr(here, '/');
        if (slash && (size_t)(slash - here) + sizeof "/gelos/" CV_MODULE_NAME < sizeof here) {
            strcpy(slash, "/gelos/" CV_MODULE_NAME);
            cv_try(here);
        }
    }
}

/* The module, or NULL with d saying why (d may be NULL). */
static const rnd_cv_backend *backend(gelos_diag *d)
{
    pthread_once(&cv_once, cv_load);
    if (!cv)
        gelos_diag_set(d, GELOS_ERR_DEPENDENCY, "", 0, 0, -1,
                       "pictures and videos need gelos's OpenCV module (" CV_MODULE_NAME
                       "), which could not be loaded: %s",
                       cv_error[0] ? cv_error : "not found");
    return cv;
}

gelos_status gelos_canvas_new(gelos_canvas **out, int width, int height, gelos_rgb bg,
                              gelos_diag *d)
{
    *out = NULL;
    return backend(d) ? cv->canvas_new(out, width, height, bg, d) : GELOS_ERR_DEPENDENCY;
}

/* A canvas exists only once the module is loaded: the calls on one go
 * straight to it. */
void gelos_canvas_free(gelos_canvas *c)
{
    if (c)
        cv->canvas_free(c);
}
int gelos_canvas_width(const gelos_canvas *c)
{
    return cv->canvas_width(c);
}
int gelos_canvas_height(const gelos_canvas *c)
{
    return cv->canvas_height(c);
}
gelos_rgb gelos_canvas_pixel(const gelos_canvas *c, int x, int y)
{
    return cv->canvas_pixel(c, x, y);
}
void gelos_canvas_line(gelos_canvas *c, double x0, double y0, double x1, double y1, gelos_rgb col,
                       int thickness)
{
    cv->canvas_line(c, x0, y0, x1, y1, col, thickness);
}
void gelos_canvas_polyline(gelos_canvas *c, const double *xy, size_t n, gelos_rgb col,
                           int thickness)
{
    cv->canvas_polyline(c, xy, n, col, thickness);
}
void gelos_canvas_circle(gelos_canvas *c, double x, double y, double radius, gelos_rgb col,
                         int filled)
{
    cv->canvas_circle(c, x, y, radius, col, filled);
}
void gelos_canvas_rect(gelos_canvas *c, double x0, double y0, double x1, double y1, gelos_rgb col,
                       double alpha, int filled)
{
    cv->canvas_rect(c, x0, y0, x1, y1, col, alpha, filled);
}
void gelos_canvas_text(gelos_canvas *c, double x, double y, const char *text, double size,
                       gelos_rgb col, int anchor)
{
    cv->canvas_text(c, x, y, text, size, col, anchor);
}
void gelos_canvas_text_extent(const char *text, double size, int *w, int *h)
{
    if (backend(NULL))
        cv->canvas_text_extent(text, size, w, h);
    else
        *w = *h = 0;
}
gelos_status gelos_canvas_encode_png(const gelos_canvas *c, unsigned char **buf, size_t *n,
                                     gelos_diag *d)
{
    return cv->canvas_encode_png(c, buf, n, d);
}
gelos_status gelos_canvas_write_png(const gelos_canvas *c, const char *path, gelos_diag *d)
{
    return cv->canvas_write_png(c, path, d);
}
void gelos_canvas_copy_rgb(const gelos_canvas *c, unsigned char *rgb)
{
    cv->canvas_copy_rgb(c, rgb);
}
void gelos_canvas_triangle(gelos_canvas *c, const double xy[6], gelos_rgb col)
{
    cv->canvas_triangle(c, xy, col);
}
void gelos_canvas_ellipse(gelos_canvas *c, double x, double y, double rx, double ry,
                          double angle_deg, gelos_rgb col, int filled)
{
    cv->canvas_ellipse(c, x, y, rx, ry, angle_deg, col, filled);
}
gelos_status gelos_canvas_paste(gelos_canvas *dst, const gelos_canvas *src, int x, int y)
{
    return cv->canvas_paste(dst, src, x, y);
}
const unsigned char *rnd_canvas_bgr(const gelos_canvas *c)
{
    return cv->canvas_bgr(c);
}

gelos_status rnd_mjpeg_open(rnd_mjpeg **out, const char *tmp, const char *path, int width,
                            int height, double fps, gelos_diag *d)
{
    *out = NULL;
    return backend(d) ? cv->mjpeg_open(out, tmp, path, width, height, fps, d)
                      : GELOS_ERR_DEPENDENCY;
}
gelos_status rnd_mjpeg_write(rnd_mjpeg *w, const gelos_canvas *c, const char *path, gelos_diag *d)
{
    return cv->mjpeg_write(w, c, path, d);
}
gelos_status rnd_mjpeg_close(rnd_mjpeg *w, const char *path, gelos_diag *d)
{
    return w ? cv->mjpeg_close(w, path, d) : GELOS_OK;
}

gelos_status gelos_video_reader_open(gelos_video_reader **out, const char *path, double *fps,
                                     gelos_diag *d)
{
    *out = NULL;
    return backend(d) ? cv->video_reader_open(out, path, fps, d) : GELOS_ERR_DEPENDENCY;
}
gelos_status gelos_video_reader_next(gelos_video_reader *r, const gelos_canvas **frame,
                                     gelos_diag *d)
{
    return cv->video_reader_next(r, frame, d);
}
void gelos_video_reader_close(gelos_video_reader *r)
{
    if (r)
        cv->video_reader_close(r);
}
gelos_status gelos_video_probe(const char *path, size_t *frames, int *width, int *height,
                               double *fps, gelos_diag *d)
{
    *frames = 0;
    *width = *height = 0;
    return backend(d) ? cv->video_probe(path, frames, width, height, fps, d) : GELOS_ERR_DEPENDENCY;
}
