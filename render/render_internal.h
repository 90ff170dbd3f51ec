/* render/: what the C files share with the OpenCV adapter. */
#ifndef GELOS_RENDER_INTERNAL_H
#define GELOS_RENDER_INTERNAL_H

#include "gelos_render.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The canvas's pixels: rows of 3 * width bytes, blue, green, red, one
 * allocation (OpenCV's layout; ffmpeg reads it as bgr24). */
const unsigned char *rnd_canvas_bgr(const gelos_canvas *c);

/* OpenCV's own Motion-JPEG AVI writer, on a file that already exists
 * (the temporary name of gelos_video). */
typedef struct rnd_mjpeg rnd_mjpeg;
gelos_status rnd_mjpeg_open(rnd_mjpeg **out, const char *tmp, const char *path, int width,
                            int height, double fps, gelos_diag *d);
gelos_status rnd_mjpeg_write(rnd_mjpeg *w, const gelos_canvas *c, const char *path, gelos_diag *d);
/* Finish the file; w is released in every case (NULL accepted). */
gelos_status rnd_mjpeg_close(rnd_mjpeg *w, const char *path, gelos_diag *d);

/* ffmpeg reading raw bgr24 frames on its standard input and writing an
 * MP4 (H.264, AAC) or WebM (VP9, Opus) to tmp. */
typedef struct rnd_ffmpeg rnd_ffmpeg;
gelos_status rnd_ffmpeg_open(rnd_ffmpeg **out, const char *program, const char *tmp,
                             const char *path, int webm, int width, int height, double fps,
                             const char *audio, gelos_diag *d);
gelos_status rnd_ffmpeg_write(rnd_ffmpeg *w, const gelos_canvas *c, const char *path,
                              gelos_diag *d);
/* Close its input and wait for it; GELOS_ERR_DEPENDENCY with ffmpeg's
 * last message when it failed. w is released in every case. */
gelos_status rnd_ffmpeg_close(rnd_ffmpeg *w, const char *path, gelos_diag *d);
/* Stop it without waiting for a good file. */
void rnd_ffmpeg_kill(rnd_ffmpeg *w);

#ifdef __cplusplus
}
#endif
#endif
