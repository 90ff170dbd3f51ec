/* gelos — render: pictures for reports and reviews.
 *
 * Three layers:
 *  - a canvas (gelos_canvas): an RGB raster with lines, circles, rectangles
 *    and text in pixel coordinates, and PNG output. It is the only part
 *    that touches OpenCV (render/cv_adapter.cc).
 *  - a plot (gelos_plot): one canvas holding one or more panels, each with
 *    data ranges, axes with ticks and labels, line series, scatters, class
 *    bands, vertical markers, text and a legend, in data coordinates; and a
 *    face drawing (markers seen from the front);
 *  - figures: the pictures the stages describe as data (core/gelos_figure.h),
 *    drawn onto a plot, so every picture has the same look.
 *
 * Drawing calls never fail (they are clipped to the canvas); only creation
 * and output return a status. Colours are 8-bit sRGB.
 */
#ifndef GELOS_RENDER_H
#define GELOS_RENDER_H

#include "gelos_figure.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- canvas (pixel coordinates, origin top-left, y down) ---------------- */

typedef struct gelos_canvas gelos_canvas;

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
GELOS_API void gelos_canvas_text(gelos_canvas *c, double x, double y, const char *text, double size,
                                 gelos_rgb col, int anchor);
/* Width and height in pixels that gelos_canvas_text would use. */
GELOS_API void gelos_canvas_text_extent(const char *text, double size, int *w, int *h);

/* PNG bytes in a fresh buffer (gelos_malloc; free with gelos_free). */
GELOS_API gelos_status gelos_canvas_encode_png(const gelos_canvas *c, unsigned char **buf,
                                               size_t *n, gelos_diag *d);
/* Write a PNG atomically. */
GELOS_API gelos_status gelos_canvas_write_png(const gelos_canvas *c, const char *path,
                                              gelos_diag *d);

/* The pixels as rows of red, green, blue bytes into rgb, which must hold
 * width * height * 3 bytes. */
GELOS_API void gelos_canvas_copy_rgb(const gelos_canvas *c, unsigned char *rgb);

/* Filled anti-aliased triangle xy[3][2] (the corners in pixels); nothing
 * when a corner is not finite. */
GELOS_API void gelos_canvas_triangle(gelos_canvas *c, const double xy[6], gelos_rgb col);
/* Ellipse centred at (x, y) with half-axes rx, ry, turned by angle_deg
 * (clockwise on the picture), filled or a 1-pixel outline. */
GELOS_API void gelos_canvas_ellipse(gelos_canvas *c, double x, double y, double rx, double ry,
                                    double angle_deg, gelos_rgb col, int filled);
/* Copy src into dst with its top-left corner at (x, y), clipped. */
GELOS_API gelos_status gelos_canvas_paste(gelos_canvas *dst, const gelos_canvas *src, int x, int y);

/* ---- video --------------------------------------------------------------
 * The kind of a video follows its name:
 *  - .mp4: H.264 (yuv420p) in MP4 with the index first, with AAC audio, and
 *  - .webm: VP9 in WebM, with Opus audio: what browsers play; written by
 *    the ffmpeg program (Debian ffmpeg), found on PATH when the video is
 *    opened, frames piped to it raw;
 *  - .avi: Motion-JPEG through OpenCV's own writer, no audio: every OpenCV
 *    build writes it, with or without ffmpeg. */

typedef enum gelos_video_kind {
    GELOS_VIDEO_UNKNOWN = 0,
    GELOS_VIDEO_AVI,
    GELOS_VIDEO_MP4,
    GELOS_VIDEO_WEBM
} gelos_video_kind;

/* The kind named by a file name's ending (case-insensitive). */
GELOS_API gelos_video_kind gelos_video_kind_of(const char *path);

/* The ffmpeg program on PATH: a fresh string (gelos_free), NULL when none
 * is found. */
GELOS_API char *gelos_ffmpeg_find(void);

typedef struct gelos_video_opts {
    const char *audio;  /* a WAV to mux in (MP4, WebM), NULL for none */
    const char *ffmpeg; /* the program to run, NULL: gelos_ffmpeg_find */
} gelos_video_opts;

typedef struct gelos_video gelos_video;

/* Open a video of width x height pixels at fps frames per second for
 * `path` (its kind by name, above; o may be NULL). Frames go to a
 * temporary file beside it; the video appears at path only when
 * gelos_video_close succeeds. GELOS_ERR_RANGE for sizes outside 16..8192
 * (even for MP4 and WebM) or fps outside (0, 1000]; GELOS_ERR_UNSUPPORTED
 * for another name; GELOS_ERR_DEPENDENCY when MP4 or WebM is asked for and
 * no ffmpeg is found or it cannot start; GELOS_ERR_IO when the folder
 * refuses the file. */
GELOS_API gelos_status gelos_video_open_with(gelos_video **out, const char *path, int width,
                                             int height, double fps, const gelos_video_opts *o,
                                             gelos_diag *d);
/* gelos_video_open_with without audio. */
GELOS_API gelos_status gelos_video_open(gelos_video **out, const char *path, int width, int height,
                                        double fps, gelos_diag *d);
GELOS_API gelos_video_kind gelos_video_kind_get(const gelos_video *v);
/* Append a frame: a canvas of the video's size (GELOS_ERR_INVALID
 * otherwise); GELOS_ERR_DEPENDENCY with ffmpeg's message when it stopped. */
GELOS_API gelos_status gelos_video_add(gelos_video *v, const gelos_canvas *c, gelos_diag *d);
/* Finish the file and move it to its path; v is released in every case. */
GELOS_API gelos_status gelos_video_close(gelos_video *v, gelos_diag *d);
/* Release v and remove its temporary file (NULL accepted). */
GELOS_API void gelos_video_abort(gelos_video *v);

/* Reading videos back (tests, checks) with OpenCV's reader: Motion-JPEG
 * AVI always, MP4 and WebM when OpenCV was built with ffmpeg (Debian's
 * is). */
typedef struct gelos_video_reader gelos_video_reader;
/* *fps (may be NULL) receives the rate the file declares.
 * GELOS_ERR_FORMAT when OpenCV cannot open it. */
GELOS_API gelos_status gelos_video_reader_open(gelos_video_reader **out, const char *path,
                                               double *fps, gelos_diag *d);
/* The next frame, owned by the reader and valid until the next call;
 * GELOS_ERR_NOT_FOUND after the last one. */
GELOS_API gelos_status gelos_video_reader_next(gelos_video_reader *r, const gelos_canvas **frame,
                                               gelos_diag *d);
GELOS_API void gelos_video_reader_close(gelos_video_reader *r);
/* What a video file holds, as OpenCV's reader sees it: frames decoded,
 * their size and the rate in the file. */
GELOS_API gelos_status gelos_video_probe(const char *path, size_t *frames, int *width, int *height,
                                         double *fps, gelos_diag *d);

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
/* The next axes of the current panel tick x at whole numbers only (a
 * count of components, of oscillations). */
GELOS_API void gelos_plot_integer_x(gelos_plot *p);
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
GELOS_API void gelos_plot_text(gelos_plot *p, double x, double y, const char *text, gelos_rgb col,
                               int anchor);
/* Legend box in the panel's top-right (corner 0), top-left (1),
 * bottom-left (2) or bottom-right (3). */
GELOS_API void gelos_plot_legend(gelos_plot *p, const char *const *names, const gelos_rgb *colours,
                                 size_t n, int corner);

GELOS_API gelos_status gelos_plot_write_png(const gelos_plot *p, const char *path, gelos_diag *d);

/* ---- faces --------------------------------------------------------------- */

/* Draw n markers xyz[n][3] (mm, head frame) seen from the front: picture
 * x = head X (the subject's left appears on the right, as a viewer facing
 * the subject sees it), picture y = head Y (up); in the current panel,
 * whose axes must be set (gelos_plot_axes_blank with equal = 1). Edges
 * edges[k][0..1] (marker indices) are drawn first when n_edges > 0;
 * colours[i] per marker when not NULL, else col; labels[i] drawn beside a
 * marker when not NULL. */
GELOS_API void gelos_plot_face(gelos_plot *p, const double *xyz, size_t n, const size_t (*edges)[2],
                               size_t n_edges, const gelos_rgb *colours, gelos_rgb col,
                               double radius, const char *const *labels);

/* Edges that join each marker to its nearest neighbours in the X-Y
 * projection (a readable wireframe for any marker set): up to k per marker,
 * no duplicates. *edges is a fresh array (gelos_free) of *n_edges pairs. */
GELOS_API gelos_status gelos_face_edges_nearest(const double *xyz, size_t n, size_t k,
                                                size_t (**edges)[2], size_t *n_edges);

/* ---- face surfaces --------------------------------------------------------
 * A mesh over a marker set: the Delaunay triangulation of a face's frontal
 * projection (head-frame X and Y), computed once per marker set on the
 * neutral face and carried by the markers as they move. */

enum { GELOS_FACE_SKIN = 0, GELOS_FACE_MOUTH = 1 };
enum { GELOS_VIEW_FRONT = 0, GELOS_VIEW_PROFILE = 1 };

typedef struct gelos_face_mesh {
    size_t n_markers;
    size_t n_tri;
    size_t (*tri)[3]; /* marker indices, counter-clockwise seen from the front */
    uint8_t *part;    /* [n_tri] GELOS_FACE_SKIN or GELOS_FACE_MOUTH */
    size_t n_eyes;    /* eyes drawn between an upper and a lower eyelid marker */
    size_t eyes[4][2];
    double eye_width; /* mm, the eyes' length */
} gelos_face_mesh;

/* The mesh of n markers xyz[n][3] (a neutral face, head frame): Delaunay
 * over X-Y, the thin triangles of the hull's rim peeled off. Markers
 * without a finite position take no part. With names (may be NULL),
 * triangles of lip markers joining the upper lip to the lower ("Lip",
 * "MouthCorner", "Upper", "Lower" in the names, as in gelos's default set)
 * are the mouth's opening, and markers EyelidUpper<X> and EyelidLower<X>
 * frame an eye that opens and closes with them. GELOS_ERR_INVALID for fewer than 3 usable
 * markers, GELOS_ERR_NOMEM; out is released with gelos_face_mesh_free. */
GELOS_API gelos_status gelos_face_mesh_build(const double *xyz, size_t n, const char *const *names,
                                             gelos_face_mesh *out);
GELOS_API void gelos_face_mesh_free(gelos_face_mesh *m);

typedef struct gelos_face_style {
    int surface, wireframe, points; /* what to draw, default surface only */
    gelos_rgb skin, mouth, wire, point;
    double point_radius;
} gelos_face_style;

GELOS_API void gelos_face_style_default(gelos_face_style *s);

/* Pixel position of p (mm) in a view: the front (picture x = X, the
 * subject's left on the right; y = Y up) or the profile seen from the
 * subject's left (picture x = -Z, the face looking left), centred on
 * `centre` at pixel (ox, oy), scale pixels per mm. */
GELOS_API void gelos_face_project(int view, const double p[3], const double centre[3], double scale,
                                  double ox, double oy, double *px, double *py);

/* Draw the face xyz[m->n_markers][3] (mm; mask may be NULL) in a view:
 * triangles back to front, each lit by one light from the upper left
 * front (Lambert, with ambient light), then the wireframe and the points
 * as style says (NULL: the default). Triangles with a missing corner are
 * left out. GELOS_ERR_NOMEM. */
GELOS_API gelos_status gelos_face_draw(gelos_canvas *c, const gelos_face_mesh *m, const double *xyz,
                                       const uint8_t *mask, int view, const double centre[3],
                                       double scale, double ox, double oy,
                                       const gelos_face_style *style);

/* ---- faces over time ------------------------------------------------------
 * One or more takes side by side (an original and a generated laugh), each
 * a column with a title and the time, its face seen from the front and in
 * profile with the head motion applied, the class, head oscillation and
 * blink of the frame, the head pose, and a timeline of the take's classes
 * and oscillations. Every view shares one scale; the camera does not follow
 * the head. A take shorter than the longest holds its last frame. */

typedef struct gelos_face_track {
    const char *title; /* drawn above the take, may be NULL */
    double rate;       /* frames per second, > 0 */
    size_t n_frames, n_markers;
    const double *xyz;         /* [n_frames][n_markers][3] mm, head frame (or lab) */
    const uint8_t *mask;       /* [n_frames][n_markers], NULL: finite means present */
    const double *head_quat;   /* [n_frames][4] head frame -> lab; NULL: no head pose */
    const double *head_pos;    /* [n_frames][3] mm */
    const uint8_t *head_mask;  /* [n_frames], NULL: every pose known */
    const char *cls;           /* [n_frames] 'A', 'B', 'C' or 0; NULL: not shown */
    const unsigned *osc;       /* [n_frames] k > 0 in the k-th oscillation of a laugh, else 0 */
    const unsigned *osc_count; /* [n_frames] oscillations of that laugh; may be NULL */
    const uint8_t *blink;      /* [n_frames] 1 while the eyes blink; NULL: not shown */
} gelos_face_track;

typedef struct gelos_faces_opts {
    int width, height;          /* pixels, even; 0: 800 per take x 560 */
    double fps;                 /* video frames per second, default 25 */
    gelos_face_style style;     /* default surface only */
    int head_motion;            /* apply the head pose, default 1 */
    const char *audio;          /* WAV muxed into an MP4 or WebM, NULL for none */
    gelos_progress_fn progress; /* called after each video frame, may be NULL */
    void *progress_ud;
} gelos_faces_opts;

GELOS_API void gelos_faces_opts_default(gelos_faces_opts *o);

typedef struct gelos_faces gelos_faces;

/* A drawing of n takes (1..16, each with mesh's marker count) on mesh.
 * The tracks' arrays are borrowed: they must outlive the handle.
 * GELOS_ERR_RANGE, GELOS_ERR_INVALID naming the take, GELOS_ERR_NOMEM. */
GELOS_API gelos_status gelos_faces_new(gelos_faces **out, const gelos_face_track *tracks, size_t n,
                                       const gelos_face_mesh *mesh, const gelos_faces_opts *o,
                                       gelos_diag *d);
GELOS_API void gelos_faces_free(gelos_faces *f);
GELOS_API int gelos_faces_width(const gelos_faces *f);
GELOS_API int gelos_faces_height(const gelos_faces *f);
/* Seconds of the longest take. */
GELOS_API double gelos_faces_duration(const gelos_faces *f);
/* Frames of the video: round(T * fps / rate) for the longest take of T
 * frames at `rate`, at least 1. */
GELOS_API size_t gelos_faces_frame_count(const gelos_faces *f);
/* The moment `time` (s) onto a canvas of the drawing's size. */
GELOS_API gelos_status gelos_faces_draw(gelos_faces *f, gelos_canvas *c, double time,
                                        gelos_diag *d);
GELOS_API gelos_status gelos_faces_write_png(gelos_faces *f, const char *path, double time,
                                             gelos_diag *d);
/* The video (kind by name: gelos_video_open_with), frame k at k / fps s;
 * GELOS_ERR_CANCELLED when the progress callback asks to stop (nothing is
 * left at path). */
GELOS_API gelos_status gelos_faces_write_video(gelos_faces *f, const char *path, gelos_diag *d);

/* ---- figures ---------------------------------------------------------------
 * A figure (core/gelos_figure.h) drawn with the look every picture of
 * gelos shares: the fonts, margins, ticks and title line of gelos_plot, the
 * class colours of gelos_class_colour. */

/* The figure on a fresh plot (gelos_plot_free). GELOS_ERR_NOMEM when the
 * figure's own status says a builder failed; GELOS_ERR_RANGE for a size
 * outside 1..16384. */
GELOS_API gelos_status gelos_figure_draw(const gelos_figure *f, gelos_plot **out, gelos_diag *d);
/* Drawn and written as a PNG, atomically. */
GELOS_API gelos_status gelos_figure_write_png(const gelos_figure *f, const char *path,
                                              gelos_diag *d);
/* gelos_figure_write_png as a gelos_figure_sink (ud unused), for the
 * stages' options. */
GELOS_API gelos_status gelos_figure_sink_png(void *ud, const char *path, const gelos_figure *f,
                                             gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
