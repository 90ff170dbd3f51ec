/* Figures as data (gelos_figure.h): the builders copy their arguments into
 * the item list; render/ draws it. */
#include <string.h>

#include "gelos_figure.h"

gelos_rgb gelos_palette(size_t i)
{
    static const gelos_rgb tab10[10] = {
        {31, 119, 180}, {255, 127, 14},  {44, 160, 44},   {214, 39, 40},  {148, 103, 189},
        {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
    return tab10[i % 10];
}

gelos_rgb gelos_class_colour(char cls)
{
    switch (cls) {
    case 'A':
        return gelos_rgb_make(160, 160, 160);
    case 'B':
        return gelos_rgb_make(255, 160, 60);
    case 'C':
        return gelos_rgb_make(90, 150, 230);
    default:
        return gelos_rgb_make(220, 220, 220);
    }
}

gelos_rgb gelos_class_colour_index(int cls)
{
    return gelos_class_colour(cls >= 0 && cls < 3 ? (char)('A' + cls) : '?');
}

gelos_rgb gelos_ink(void)
{
    return gelos_rgb_make(40, 40, 40);
}

gelos_rgb gelos_method_colour(int method)
{
    switch (method) {
    case 2:
        return gelos_rgb_make(148, 103, 189);
    case 3:
        return gelos_rgb_make(214, 39, 40);
    case 4:
        return gelos_rgb_make(44, 160, 44);
    default:
        return gelos_ink();
    }
}

gelos_rgb gelos_mark_colour(int mark)
{
    switch (mark) {
    case GELOS_MARK_FILLED:
        return gelos_rgb_make(230, 0, 0);
    case GELOS_MARK_REVIEW:
        return gelos_rgb_make(200, 0, 200);
    default:
        return gelos_rgb_make(210, 30, 30);
    }
}

void gelos_figure_init(gelos_figure *f, int width, int height)
{
    memset(f, 0, sizeof *f);
    f->width = width;
    f->height = height;
}

static void item_free(gelos_fig_item *it)
{
    size_t k;
    for (k = 0; k < 3; k++)
        gelos_free(it->text[k]);
    if (it->names)
        for (k = 0; k < it->n; k++)
            gelos_free(it->names[k]);
    gelos_free(it->names);
    gelos_free(it->x);
    gelos_free(it->y);
    gelos_free(it->colours);
}

void gelos_figure_free(gelos_figure *f)
{
    size_t i;
    if (!f)
        return;
    for (i = 0; i < f->n; i++)
        item_free(&f->items[i]);
    gelos_free(f->items);
    gelos_free(f->suptitle);
    memset(f, 0, sizeof *f);
}

static void fail(gelos_figure *f)
{
    if (!f->status)
        f->status = GELOS_ERR_NOMEM;
}

static char *dup_str(gelos_figure *f, const char *s, int *bad)
{
    char *c;
    if (!s)
        return NULL;
    c = gelos_strdup(s);
    if (!c)
        *bad = 1;
    (void)f;
    return c;
}

static void *dup_mem(const void *p, size_t n, size_t size, int *bad)
{
    void *c;
    size_t bytes;
    if (!p || n == 0)
        return NULL;
    if (gelos_mul_overflow(n, size, &bytes) || !(c = gelos_malloc(bytes))) {
        *bad = 1;
        return NULL;
    }
    memcpy(c, p, bytes);
    return c;
}

/* A fresh item of `kind` at the end of the list, or NULL (status set). */
static gelos_fig_item *add(gelos_figure *f, gelos_fig_kind kind)
{
    gelos_fig_item *it;
    if (f->status)
        return NULL;
    if (f->n == f->cap) {
        gelos_fig_item *ni = gelos_grow(f->items, &f->cap, f->cap + 1, sizeof *ni, 32);
        if (!ni) {
            fail(f);
            return NULL;
        }
        f->items = ni;
    }
    it = &f->items[f->n++];
    memset(it, 0, sizeof *it);
    it->kind = kind;
    return it;
}

/* Drop the last item after a failed copy. */
static void drop(gelos_figure *f)
{
    item_free(&f->items[--f->n]);
    fail(f);
}

void gelos_fig_suptitle(gelos_figure *f, const char *title)
{
    char *t = gelos_strdup(title ? title : "");
    if (!t) {
        fail(f);
        return;
    }
    gelos_free(f->suptitle);
    f->suptitle = t;
}

void gelos_fig_panel(gelos_figure *f, int col, int row, int cols, int rows)
{
    gelos_fig_item *it = add(f, GELOS_FIG_PANEL);
    if (!it)
        return;
    it->i[0] = col;
    it->i[1] = row;
    it->i[2] = cols;
    it->i[3] = rows;
}

static void axes(gelos_figure *f, gelos_fig_kind kind, double xmin, double xmax, double ymin,
                 double ymax, const char *xlabel, const char *ylabel, const char *title, int equal)
{
    gelos_fig_item *it = add(f, kind);
    int bad = 0;
    if (!it)
        return;
    it->r[0] = xmin;
    it->r[1] = xmax;
    it->r[2] = ymin;
    it->r[3] = ymax;
    it->i[0] = equal;
    it->text[0] = dup_str(f, xlabel, &bad);
    it->text[1] = dup_str(f, ylabel, &bad);
    it->text[2] = dup_str(f, title, &bad);
    if (bad)
        drop(f);
}

void gelos_fig_axes(gelos_figure *f, double xmin, double xmax, double ymin, double ymax,
                    const char *xlabel, const char *ylabel, const char *title, int equal)
{
    axes(f, GELOS_FIG_AXES, xmin, xmax, ymin, ymax, xlabel, ylabel, title, equal);
}

void gelos_fig_axes_blank(gelos_figure *f, double xmin, double xmax, double ymin, double ymax,
                          const char *title, int equal)
{
    axes(f, GELOS_FIG_AXES_BLANK, xmin, xmax, ymin, ymax, NULL, NULL, title, equal);
}

void gelos_fig_integer_x(gelos_figure *f)
{
    (void)add(f, GELOS_FIG_INTEGER_X);
}

void gelos_fig_grid(gelos_figure *f)
{
    (void)add(f, GELOS_FIG_GRID);
}

/* An item with series x, y (either may be NULL) and per-point colours. */
static gelos_fig_item *series(gelos_figure *f, gelos_fig_kind kind, const double *x,
                              const double *y, size_t n, const gelos_rgb *colours, gelos_rgb col,
                              double size)
{
    gelos_fig_item *it = add(f, kind);
    int bad = 0;
    if (!it)
        return NULL;
    it->n = n;
    it->col = col;
    it->size = size;
    it->x = dup_mem(x, n, sizeof *x, &bad);
    it->y = dup_mem(y, n, sizeof *y, &bad);
    it->colours = dup_mem(colours, n, sizeof *colours, &bad);
    if (bad) {
        drop(f);
        return NULL;
    }
    return it;
}

void gelos_fig_line(gelos_figure *f, const double *x, const double *y, size_t n, gelos_rgb col,
                    int thickness)
{
    (void)series(f, GELOS_FIG_LINE, x, y, n, NULL, col, thickness);
}

void gelos_fig_line_dashed(gelos_figure *f, const double *x, const double *y, size_t n,
                           gelos_rgb col, int thickness)
{
    gelos_fig_item *it = series(f, GELOS_FIG_LINE, x, y, n, NULL, col, thickness);
    if (it)
        it->i[0] = 1;
}

void gelos_fig_scatter(gelos_figure *f, const double *x, const double *y, size_t n,
                       const gelos_rgb *colours, gelos_rgb col, double radius)
{
    (void)series(f, GELOS_FIG_SCATTER, x, y, n, colours, col, radius);
}

void gelos_fig_bars(gelos_figure *f, const double *x, const double *y, size_t n, double width,
                    gelos_rgb col, double alpha)
{
    gelos_fig_item *it = series(f, GELOS_FIG_BARS, x, y, n, NULL, col, alpha);
    if (it)
        it->r[0] = width;
}

static void shape(gelos_figure *f, gelos_fig_kind kind, double a, double b, double c, double e,
                  gelos_rgb col, double size)
{
    gelos_fig_item *it = add(f, kind);
    if (!it)
        return;
    it->r[0] = a;
    it->r[1] = b;
    it->r[2] = c;
    it->r[3] = e;
    it->col = col;
    it->size = size;
}

void gelos_fig_band(gelos_figure *f, double x0, double x1, gelos_rgb col, double alpha)
{
    shape(f, GELOS_FIG_BAND, x0, x1, 0, 0, col, alpha);
}

void gelos_fig_rect(gelos_figure *f, double x0, double y0, double x1, double y1, gelos_rgb col,
                    double alpha)
{
    shape(f, GELOS_FIG_RECT, x0, y0, x1, y1, col, alpha);
}

void gelos_fig_vline(gelos_figure *f, double x, gelos_rgb col, int thickness)
{
    shape(f, GELOS_FIG_VLINE, x, 0, 0, 0, col, thickness);
}

void gelos_fig_hline(gelos_figure *f, double y, gelos_rgb col, int thickness)
{
    shape(f, GELOS_FIG_HLINE, y, 0, 0, 0, col, thickness);
}

void gelos_fig_cross(gelos_figure *f, double x, double y, gelos_rgb col, double half_px)
{
    shape(f, GELOS_FIG_CROSS, x, y, 0, 0, col, half_px);
}

void gelos_fig_text(gelos_figure *f, double x, double y, const char *text, gelos_rgb col,
                    int anchor)
{
    gelos_fig_item *it = add(f, GELOS_FIG_TEXT);
    int bad = 0;
    if (!it)
        return;
    it->r[0] = x;
    it->r[1] = y;
    it->col = col;
    it->i[0] = anchor;
    it->text[0] = dup_str(f, text ? text : "", &bad);
    if (bad)
        drop(f);
}

/* names[n] copied into it->names (it->n set first, so a failure frees
 * what was copied). */
static int copy_names(gelos_fig_item *it, const char *const *names, size_t n)
{
    size_t k;
    if (!names)
        return 0;
    it->names = gelos_calloc(n ? n : 1, sizeof *it->names);
    if (!it->names)
        return 1;
    for (k = 0; k < n; k++)
        if (names[k] && !(it->names[k] = gelos_strdup(names[k])))
            return 1;
    return 0;
}

void gelos_fig_legend(gelos_figure *f, const char *const *names, const gelos_rgb *colours, size_t n,
                      int corner)
{
    gelos_fig_item *it = add(f, GELOS_FIG_LEGEND);
    int bad = 0;
    if (!it)
        return;
    it->n = n;
    it->i[0] = corner;
    it->colours = dup_mem(colours, n, sizeof *colours, &bad);
    if (bad || copy_names(it, names, n))
        drop(f);
}

void gelos_fig_class_legend(gelos_figure *f, const char *const *extra,
                            const gelos_rgb *extra_colours, size_t n_extra, int corner)
{
    const char *names[8] = {"A neutral", "B laugh", "C shaky neutral"};
    gelos_rgb cols[8];
    size_t k, n = 3;
    for (k = 0; k < 3; k++)
        cols[k] = gelos_class_colour_index((int)k);
    for (k = 0; k < n_extra && n < 8; k++, n++) {
        names[n] = extra[k];
        cols[n] = extra_colours[k];
    }
    gelos_fig_legend(f, names, cols, n, corner);
}

void gelos_fig_face_on(gelos_figure *f, const double *xyz, const double *ref, size_t n,
                       size_t nearest, const gelos_rgb *colours, gelos_rgb col, double radius,
                       const char *const *labels)
{
    gelos_fig_item *it = series(f, GELOS_FIG_FACE, NULL, NULL, n, colours, col, radius);
    int bad = 0;
    if (!it)
        return;
    it->i[0] = (int)(nearest < 16 ? nearest : 16);
    it->x = dup_mem(xyz, n, 3 * sizeof *xyz, &bad);
    it->y = dup_mem(ref, n, 3 * sizeof *ref, &bad);
    if (bad || copy_names(it, labels, n))
        drop(f);
}

void gelos_fig_face(gelos_figure *f, const double *xyz, size_t n, size_t nearest,
                    const gelos_rgb *colours, gelos_rgb col, double radius,
                    const char *const *labels)
{
    gelos_fig_face_on(f, xyz, NULL, n, nearest, colours, col, radius, labels);
}
