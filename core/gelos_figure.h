/* gelos — figures: pictures as data.
 *
 * A stage never draws (DESIGN: a stage hands render plot data rather than
 * drawing itself). It describes a picture as a gelos_figure: a size, a
 * title line, and a list of items in data coordinates (panels of a grid,
 * axes, lines, scatters, class bands, rectangles, lines across, text,
 * legends, faces seen from the front, a cross). render/ draws a figure
 * with one look for every stage (fonts, margins, axis style, title line,
 * class colours): gelos_figure_write_png in render/gelos_render.h.
 *
 * The builder calls copy what they are given, so the caller's arrays may
 * go as soon as a call returns. They never fail: the first allocation
 * failure is kept in fig->status (and the item dropped), to be checked
 * once before the figure is handed on.
 *
 * A stage hands its figures to a gelos_figure_sink the caller gives it
 * (cli gives render's gelos_figure_sink_png); without a sink a stage
 * describes no pictures, so a library user of segment or annotate needs
 * neither render nor OpenCV.
 */
#ifndef GELOS_FIGURE_H
#define GELOS_FIGURE_H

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

/* The colours every picture shares. */
/* A qualitative palette of 10 colours (Tableau 10), i modulo 10. */
GELOS_API gelos_rgb gelos_palette(size_t i);
/* The colour of a face class ('A' neutral grey, 'B' laugh orange, 'C'
 * shaky neutral blue; light grey for anything else), on every picture and
 * video. */
GELOS_API gelos_rgb gelos_class_colour(char cls);
/* The same by class number 0, 1, 2 (GELOS_CLASS_A/B/C). */
GELOS_API gelos_rgb gelos_class_colour_index(int cls);
/* The ink of text and frames, and the series an original is drawn in. */
GELOS_API gelos_rgb gelos_ink(void);
/* The paper's methods (section 7): 1 the original (ink), 2 one model of
 * face and head (purple), 3 separate models (red), 4 3 with blinks (green);
 * away from the class colours, so both may share a picture. */
GELOS_API gelos_rgb gelos_method_colour(int method);
/* Marks: frames whose data was filled, frames to review, boundaries. */
enum { GELOS_MARK_FILLED = 0, GELOS_MARK_REVIEW = 1, GELOS_MARK_BOUNDARY = 2 };
GELOS_API gelos_rgb gelos_mark_colour(int mark);

/* Text anchors: horizontal and vertical placement relative to (x, y). */
enum {
    GELOS_TEXT_LEFT = 0,
    GELOS_TEXT_CENTER = 1,
    GELOS_TEXT_RIGHT = 2,
    GELOS_TEXT_TOP = 0,
    GELOS_TEXT_MIDDLE = 4,
    GELOS_TEXT_BOTTOM = 8,
    GELOS_TEXT_VERTICAL = 16 /* read bottom to top (a y-axis label) */
};

/* Legend corners. */
enum {
    GELOS_LEGEND_TOP_RIGHT = 0,
    GELOS_LEGEND_TOP_LEFT = 1,
    GELOS_LEGEND_BOTTOM_LEFT = 2,
    GELOS_LEGEND_BOTTOM_RIGHT = 3
};

typedef enum gelos_fig_kind {
    GELOS_FIG_PANEL = 0, /* i[0..3]: col, row, cols, rows; the next items draw there */
    GELOS_FIG_AXES,      /* r: xmin, xmax, ymin, ymax; text: x label, y label, title; i[0]: equal */
    GELOS_FIG_AXES_BLANK, /* the same without ticks, numbers or labels (faces) */
    GELOS_FIG_GRID,       /* light lines at the ticks */
    GELOS_FIG_LINE,     /* x (may be NULL: 0, 1, ...), y [n]; col; size: thickness; i[0]: dashed */
    GELOS_FIG_SCATTER,  /* x, y [n]; colours [n] or col; size: radius */
    GELOS_FIG_BARS,     /* x [n] left edges, y [n] heights, r[0]: width; col; size: alpha */
    GELOS_FIG_BAND,     /* r[0..1]: x0, x1 over the panel height; col; size: alpha */
    GELOS_FIG_RECT,     /* r: x0, y0, x1, y1; col; size: alpha */
    GELOS_FIG_VLINE,    /* r[0]: x; col; size: thickness */
    GELOS_FIG_HLINE,    /* r[0]: y; col; size: thickness */
    GELOS_FIG_TEXT,     /* r[0..1]: x, y; text[0]; col; i[0]: anchor */
    GELOS_FIG_LEGEND,   /* names [n], colours [n]; i[0]: corner */
    GELOS_FIG_FACE,     /* x: xyz [n][3] (mm, head frame, seen from the front); colours [n]
                         * or col; size: radius; names [n] or NULL: labels beside the
                         * markers; i[0] > 0: a wireframe joining each marker to its
                         * i[0] nearest neighbours (in y [n][3] when set, else in x) */
    GELOS_FIG_CROSS,    /* r[0..1]: x, y; col; size: half-length in pixels */
    GELOS_FIG_INTEGER_X /* the next axes tick x at whole numbers only */
} gelos_fig_kind;

typedef struct gelos_fig_item {
    gelos_fig_kind kind;
    int i[4];
    double r[4];
    char *text[3];
    size_t n;
    double *x, *y;
    gelos_rgb *colours;
    char **names;
    gelos_rgb col;
    double size;
} gelos_fig_item;

/* A picture as data. Plain struct the caller owns: gelos_figure_init,
 * the builders below, gelos_figure_free. */
typedef struct gelos_figure {
    int width, height; /* pixels */
    char *suptitle;    /* the title line across the top, NULL for none */
    size_t n, cap;
    gelos_fig_item *items;
    gelos_status status; /* GELOS_OK, or the first builder call that failed */
} gelos_figure;

GELOS_API void gelos_figure_init(gelos_figure *f, int width, int height);
GELOS_API void gelos_figure_free(gelos_figure *f);

GELOS_API void gelos_fig_suptitle(gelos_figure *f, const char *title);
/* Panel (col, row) of a cols x rows grid; the whole figure by default. */
GELOS_API void gelos_fig_panel(gelos_figure *f, int col, int row, int cols, int rows);
/* Data range of the current panel with ticks at "nice" values, axis labels
 * and a title (each may be NULL). With equal set, one data unit has the
 * same length on both axes (the range is widened to fill the panel). */
GELOS_API void gelos_fig_axes(gelos_figure *f, double xmin, double xmax, double ymin, double ymax,
                              const char *xlabel, const char *ylabel, const char *title, int equal);
/* Before gelos_fig_axes: x ticks at whole numbers only (counts). */
GELOS_API void gelos_fig_integer_x(gelos_figure *f);
GELOS_API void gelos_fig_axes_blank(gelos_figure *f, double xmin, double xmax, double ymin,
                                    double ymax, const char *title, int equal);
GELOS_API void gelos_fig_grid(gelos_figure *f);
GELOS_API void gelos_fig_line(gelos_figure *f, const double *x, const double *y, size_t n,
                              gelos_rgb col, int thickness);
/* A dashed line (a second model beside a first, as the paper's Fig. 12). */
GELOS_API void gelos_fig_line_dashed(gelos_figure *f, const double *x, const double *y, size_t n,
                                     gelos_rgb col, int thickness);
GELOS_API void gelos_fig_scatter(gelos_figure *f, const double *x, const double *y, size_t n,
                                 const gelos_rgb *colours, gelos_rgb col, double radius);
/* Bars of a histogram: [x[i], x[i] + width] from 0 to y[i]. */
GELOS_API void gelos_fig_bars(gelos_figure *f, const double *x, const double *y, size_t n,
                              double width, gelos_rgb col, double alpha);
GELOS_API void gelos_fig_band(gelos_figure *f, double x0, double x1, gelos_rgb col, double alpha);
GELOS_API void gelos_fig_rect(gelos_figure *f, double x0, double y0, double x1, double y1,
                              gelos_rgb col, double alpha);
GELOS_API void gelos_fig_vline(gelos_figure *f, double x, gelos_rgb col, int thickness);
GELOS_API void gelos_fig_hline(gelos_figure *f, double y, gelos_rgb col, int thickness);
GELOS_API void gelos_fig_text(gelos_figure *f, double x, double y, const char *text, gelos_rgb col,
                              int anchor);
GELOS_API void gelos_fig_legend(gelos_figure *f, const char *const *names, const gelos_rgb *colours,
                                size_t n, int corner);
/* The legend of the face classes A, B, C (with `extra` more entries after
 * them, each a name and a colour; n_extra may be 0). */
GELOS_API void gelos_fig_class_legend(gelos_figure *f, const char *const *extra,
                                      const gelos_rgb *extra_colours, size_t n_extra, int corner);
GELOS_API void gelos_fig_face(gelos_figure *f, const double *xyz, size_t n, size_t nearest,
                              const gelos_rgb *colours, gelos_rgb col, double radius,
                              const char *const *labels);
/* The same with the wireframe of another pose of the same markers,
 * ref[n][3] (a face moved by a PC, joined as its neutral face is). */
GELOS_API void gelos_fig_face_on(gelos_figure *f, const double *xyz, const double *ref, size_t n,
                                 size_t nearest, const gelos_rgb *colours, gelos_rgb col,
                                 double radius, const char *const *labels);
GELOS_API void gelos_fig_cross(gelos_figure *f, double x, double y, gelos_rgb col, double half_px);

/* Where figures go: the stage names the file (a path in the corpus) and
 * the sink draws it. The sink's status stops the stage. */
typedef gelos_status (*gelos_figure_sink)(void *ud, const char *path, const gelos_figure *fig,
                                          gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
