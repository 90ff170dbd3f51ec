/* render: canvas drawing and pixels, PNG encoding (signature, size, read
 * back by the PNG chunk layout), atomic writes, plots and faces, figures
 * (core/gelos_figure.h) drawn as the plot calls they describe. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <dirent.h>
#include <sys/stat.h>

#include "gelos_hmm.h"
#include "gelos_render.h"
#include "testutil.h"

static unsigned be32(const unsigned char *p)
{
    return (unsigned)p[0] << 24 | (unsigned)p[1] << 16 | (unsigned)p[2] << 8 | p[3];
}

static void test_canvas(void)
{
    gelos_canvas *c;
    gelos_diag d;
    gelos_rgb red = {255, 0, 0}, k;
    unsigned char *png;
    size_t n;
    int w, h;
    gelos_diag_init(&d);
    CHECK(gelos_canvas_new(&c, 0, 10, red, &d) == GELOS_ERR_RANGE && c == NULL);
    CHECK_OK(gelos_canvas_new(&c, 64, 48, gelos_rgb_make(255, 255, 255), &d), &d);
    CHECK(gelos_canvas_width(c) == 64 && gelos_canvas_height(c) == 48);
    k = gelos_canvas_pixel(c, 3, 3);
    CHECK(k.r == 255 && k.g == 255 && k.b == 255);
    gelos_canvas_rect(c, 10, 10, 20, 20, red, 1, 1);
    k = gelos_canvas_pixel(c, 15, 15);
    CHECK(k.r == 255 && k.g == 0 && k.b == 0); /* RGB, not OpenCV's BGR */
    gelos_canvas_rect(c, 30, 10, 40, 20, gelos_rgb_make(0, 0, 0), 0.5, 1);
    k = gelos_canvas_pixel(c, 35, 15);
    CHECK(k.r > 120 && k.r < 135);
    gelos_canvas_line(c, 0, 40, 63, 40, gelos_rgb_make(0, 0, 255), 1);
    k = gelos_canvas_pixel(c, 30, 40);
    CHECK(k.b > 200 && k.r < 100);
    gelos_canvas_circle(c, 50, 30, 4, gelos_rgb_make(0, 200, 0), 1);
    k = gelos_canvas_pixel(c, 50, 30);
    CHECK(k.g > 150 && k.r < 60);
    gelos_canvas_line(c, 0, 0, 1.0 / 0.0, 5, red, 1); /* ignored */
    gelos_canvas_line(c, -1e12, 0, 1e12, 5, red, 1);  /* clipped */
    gelos_canvas_text(c, 2, 2, "Ab", 14, gelos_rgb_make(0, 0, 0), 0);
    gelos_canvas_text(c, 60, 47, "vertical", 10, gelos_rgb_make(0, 0, 0),
                      GELOS_TEXT_VERTICAL | GELOS_TEXT_BOTTOM | GELOS_TEXT_RIGHT);
    gelos_canvas_text_extent("Ab", 14, &w, &h);
    CHECK(w > 5 && h > 5);
    CHECK_OK(gelos_canvas_encode_png(c, &png, &n, &d), &d);
    CHECK(n > 33 && memcmp(png, "\x89PNG\r\n\x1a\n", 8) == 0);
    CHECK(memcmp(png + 12, "IHDR", 4) == 0 && be32(png + 16) == 64 && be32(png + 20) == 48);
    CHECK(png[24] == 8 && png[25] == 2); /* 8-bit RGB */
    gelos_free(png);
    {
        char path[512];
        struct stat sb;
        snprintf(path, sizeof path, "%s/render_canvas.png", GELOS_TEST_TMP);
        CHECK_OK(gelos_canvas_write_png(c, path, &d), &d);
        CHECK(stat(path, &sb) == 0 && sb.st_size > 33);
        snprintf(path, sizeof path, "%s/no/such/dir/x.png", GELOS_TEST_TMP);
        CHECK(gelos_canvas_write_png(c, path, &d) != GELOS_OK);
    }
    gelos_canvas_free(c);
    gelos_canvas_free(NULL);
}

static void test_plot(void)
{
    gelos_plot *p;
    gelos_diag d;
    double x[200], y[200], px, py, face[4 * 3] = {0, 0, 0, 10, 0, 0, 0, 10, 0, 10, 10, 0};
    size_t i, (*edges)[2], ne;
    const char *names[2] = {"one", "two"};
    gelos_rgb cols[2] = {{255, 0, 0}, {0, 0, 255}};
    char path[512];
    gelos_diag_init(&d);
    CHECK_OK(gelos_plot_new(&p, 800, 600, &d), &d);
    gelos_plot_suptitle(p, "test");
    gelos_plot_panel(p, 0, 0, 2, 1);
    for (i = 0; i < 200; i++) {
        x[i] = (double)i / 10;
        y[i] = (double)(i % 17);
    }
    gelos_plot_axes(p, 0, 20, 0, 17, "x", "y", "series", 0);
    gelos_plot_grid(p);
    gelos_plot_band(p, 5, 8, gelos_rgb_make(0, 255, 0), 0.3);
    gelos_plot_line(p, x, y, 200, gelos_palette(0), 2);
    gelos_plot_scatter(p, x, y, 200, NULL, gelos_palette(1), 2);
    gelos_plot_vline(p, 10, gelos_rgb_make(0, 0, 0), 1);
    gelos_plot_legend(p, names, cols, 2, 0);
    gelos_plot_to_px(p, 0, 0, &px, &py);
    {
        double qx, qy;
        gelos_plot_to_px(p, 20, 17, &qx, &qy);
        CHECK(qx > px && qy < py && px >= 0 && qx <= 400);
    }
    gelos_plot_panel(p, 1, 0, 2, 1);
    gelos_plot_axes_blank(p, -5, 15, -5, 15, "face", 1);
    CHECK_OK(gelos_face_edges_nearest(face, 4, 2, &edges, &ne), &d);
    CHECK(ne >= 4 && ne <= 6);
    for (i = 0; i < ne; i++)
        CHECK(edges[i][0] < edges[i][1] && edges[i][1] < 4);
    {
        const char *labels[4] = {"a", "b", "c", NULL};
        gelos_plot_face(p, face, 4, (const size_t(*)[2])edges, ne, NULL, gelos_palette(2), 4,
                        labels);
    }
    {
        double ax, ay, bx, by;
        gelos_plot_to_px(p, 0, 0, &ax, &ay);
        gelos_plot_to_px(p, 10, 10, &bx, &by);
        CHECK_NEAR(bx - ax, ay - by, 1.0); /* equal axes */
    }
    gelos_free(edges);
    snprintf(path, sizeof path, "%s/render_plot.png", GELOS_TEST_TMP);
    CHECK_OK(gelos_plot_write_png(p, path, &d), &d);
    gelos_plot_free(p);
}

/* A figure is drawn exactly as the plot calls it records, from its own
 * copies of the data; dashed lines have dashes and gaps; a builder that
 * runs out of memory leaves the figure marked incomplete, and nothing
 * leaks (ASan). */
static int fail_after = -1;
static void *failing_malloc(size_t n, void *ud)
{
    (void)ud;
    if (fail_after == 0)
        return NULL;
    if (fail_after > 0)
        fail_after--;
    return malloc(n);
}
static void *failing_realloc(void *p, size_t n, void *ud)
{
    (void)ud;
    if (fail_after == 0)
        return NULL;
    if (fail_after > 0)
        fail_after--;
    return realloc(p, n);
}
static void plain_free(void *p, void *ud)
{
    (void)ud;
    free(p);
}

static void build(gelos_figure *f, double *x, double *y, size_t n)
{
    const char *names[2] = {"one", "two"};
    gelos_rgb cols[2] = {{255, 0, 0}, {0, 0, 255}};
    double face[4 * 3] = {0, 0, 0, 10, 0, 0, 0, 10, 0, 10, 10, 0};
    const char *labels[4] = {"a", "b", "c", NULL};
    gelos_figure_init(f, 800, 600);
    gelos_fig_suptitle(f, "test");
    gelos_fig_panel(f, 0, 0, 2, 1);
    gelos_fig_axes(f, 0, 20, 0, 17, "x", "y", "series", 0);
    gelos_fig_grid(f);
    gelos_fig_band(f, 5, 8, gelos_class_colour('B'), 0.35);
    gelos_fig_line(f, x, y, n, gelos_palette(0), 2);
    gelos_fig_scatter(f, x, y, n, NULL, gelos_palette(1), 2);
    gelos_fig_vline(f, 10, gelos_rgb_make(0, 0, 0), 1);
    gelos_fig_legend(f, names, cols, 2, GELOS_LEGEND_TOP_RIGHT);
    gelos_fig_panel(f, 1, 0, 2, 1);
    gelos_fig_axes_blank(f, -5, 15, -5, 15, "face", 1);
    gelos_fig_face(f, face, 4, 2, NULL, gelos_palette(2), 4, labels);
    gelos_fig_cross(f, 5, 5, gelos_rgb_make(0, 0, 0), 7);
}

static void test_figure(void)
{
    gelos_figure f;
    gelos_plot *p, *q;
    gelos_diag d;
    double x[200], y[200], face[4 * 3] = {0, 0, 0, 10, 0, 0, 0, 10, 0, 10, 10, 0};
    size_t i, (*edges)[2], ne;
    const char *names[2] = {"one", "two"};
    gelos_rgb cols[2] = {{255, 0, 0}, {0, 0, 255}};
    int w, h, same = 1;
    gelos_diag_init(&d);
    for (i = 0; i < 200; i++) {
        x[i] = (double)i / 10;
        y[i] = (double)(i % 17);
    }
    build(&f, x, y, 200);
    CHECK(f.status == GELOS_OK);
    /* the reference, by hand */
    CHECK_OK(gelos_plot_new(&p, 800, 600, &d), &d);
    gelos_plot_suptitle(p, "test");
    gelos_plot_panel(p, 0, 0, 2, 1);
    gelos_plot_axes(p, 0, 20, 0, 17, "x", "y", "series", 0);
    gelos_plot_grid(p);
    gelos_plot_band(p, 5, 8, gelos_rgb_make(255, 160, 60), 0.35);
    gelos_plot_line(p, x, y, 200, gelos_palette(0), 2);
    gelos_plot_scatter(p, x, y, 200, NULL, gelos_palette(1), 2);
    gelos_plot_vline(p, 10, gelos_rgb_make(0, 0, 0), 1);
    gelos_plot_legend(p, names, cols, 2, 0);
    gelos_plot_panel(p, 1, 0, 2, 1);
    gelos_plot_axes_blank(p, -5, 15, -5, 15, "face", 1);
    CHECK_OK(gelos_face_edges_nearest(face, 4, 2, &edges, &ne), &d);
    {
        const char *labels[4] = {"a", "b", "c", NULL};
        double px, py;
        gelos_plot_face(p, face, 4, (const size_t(*)[2])edges, ne, NULL, gelos_palette(2), 4,
                        labels);
        gelos_plot_to_px(p, 5, 5, &px, &py);
        gelos_canvas_line(gelos_plot_canvas(p), px - 7, py, px + 7, py, gelos_rgb_make(0, 0, 0), 2);
        gelos_canvas_line(gelos_plot_canvas(p), px, py - 7, px, py + 7, gelos_rgb_make(0, 0, 0), 2);
    }
    gelos_free(edges);
    /* the figure holds its own copies */
    for (i = 0; i < 200; i++)
        y[i] = -1;
    CHECK_OK(gelos_figure_draw(&f, &q, &d), &d);
    w = gelos_canvas_width(gelos_plot_canvas(q));
    h = gelos_canvas_height(gelos_plot_canvas(q));
    CHECK(w == 800 && h == 600);
    for (i = 0; i < (size_t)w * (size_t)h && same; i++) {
        gelos_rgb a =
            gelos_canvas_pixel(gelos_plot_canvas(p), (int)(i % (size_t)w), (int)(i / (size_t)w));
        gelos_rgb b =
            gelos_canvas_pixel(gelos_plot_canvas(q), (int)(i % (size_t)w), (int)(i / (size_t)w));
        same = a.r == b.r && a.g == b.g && a.b == b.b;
    }
    CHECK_MSG(same, "figure and plot differ at pixel (%zu, %zu)", (i - 1) % (size_t)w,
              (i - 1) / (size_t)w);
    gelos_plot_free(p);
    gelos_plot_free(q);
    gelos_figure_free(&f);

    /* one class palette: the videos' and the figures' */
    CHECK(gelos_class_colour('A').r == 160 && gelos_class_colour('B').g == 160 &&
          gelos_class_colour('C').b == 230);
    CHECK(gelos_class_colour_index(1).r == gelos_class_colour('B').r &&
          gelos_class_colour_index(2).g == gelos_class_colour('C').g);

    /* dashes: along a horizontal dashed line some pixels are ink, some white */
    {
        double lx[2] = {0, 10}, ly[2] = {5, 5}, px, py;
        int on = 0, off = 0, k;
        gelos_figure_init(&f, 400, 300);
        gelos_fig_axes(&f, 0, 10, 0, 10, NULL, NULL, NULL, 0);
        gelos_fig_line_dashed(&f, lx, ly, 2, gelos_rgb_make(0, 0, 0), 1);
        CHECK_OK(gelos_figure_draw(&f, &q, &d), &d);
        gelos_plot_to_px(q, 5, 5, &px, &py);
        for (k = 100; k < 300; k++) {
            gelos_rgb c = gelos_canvas_pixel(gelos_plot_canvas(q), k, (int)py);
            if (c.r < 128)
                on++;
            else if (c.r == 255)
                off++;
        }
        CHECK_MSG(on > 60 && off > 30, "dashes: %d dark, %d white pixels", on, off);
        gelos_plot_free(q);
        gelos_figure_free(&f);
    }

    /* out of memory at every allocation of the builders in turn */
    {
        gelos_allocator a = {failing_malloc, failing_realloc, plain_free, NULL};
        int k, failed = 0, completed = 0;
        for (k = 0; k < 200 && !completed; k++) {
            gelos_set_allocator(&a);
            fail_after = k;
            build(&f, x, y, 200);
            fail_after = -1;
            gelos_set_allocator(NULL);
            if (f.status == GELOS_OK) {
                completed = 1;
            } else {
                CHECK(f.status == GELOS_ERR_NOMEM);
                CHECK(gelos_figure_draw(&f, &q, &d) == GELOS_ERR_NOMEM && q == NULL);
                failed++;
            }
            gelos_figure_free(&f);
        }
        CHECK_MSG(completed && failed > 10, "%d failures before a complete figure", failed);
    }
}

/* The blink model's picture (hmm's figure, drawn here): each histogram
 * holds every value once as a density (its bars' area is 1, the counts
 * those of a brute-force binning), the density curves hold nearly all
 * their mass over the axis, and the figure draws. */
static void test_blink_figure(void)
{
    double shape[5] = {1, 0.5, 0, 0.5, 1}, delay[7] = {1, 1.5, 2, 2.1, 2.5, 3.5, 4},
           dur[5] = {0.1, 0.12, 0.15, 0.2, 0.3};
    gelos_blink_model m;
    gelos_figure f;
    gelos_plot *p;
    gelos_diag d;
    size_t i, bars = 0, lines = 0;
    gelos_diag_init(&d);
    memset(&m, 0, sizeof m);
    m.rate = 100;
    m.shape_len = 5;
    m.shape = shape;
    m.n_delay = 7;
    m.delay = delay;
    m.delay_bw = gelos_kde_bandwidth(delay, NULL, 7);
    m.n_dur = 5;
    m.dur = dur;
    m.dur_bw = gelos_kde_bandwidth(dur, NULL, 5);
    CHECK_OK(gelos_blink_model_figure(&m, &f), &d);
    for (i = 0; i < f.n; i++) {
        const gelos_fig_item *it = &f.items[i];
        if (it->kind == GELOS_FIG_BARS) {
            /* the durations' axis is in ms: values times 1000 */
            const double *v = bars == 0 ? delay : dur, unit = bars == 0 ? 1 : 1000;
            size_t nv = bars == 0 ? 7 : 5, k, q, all = 0;
            double area = 0, w = it->r[0];
            for (k = 0; k < it->n; k++) {
                size_t count = 0;
                for (q = 0; q < nv; q++)
                    count += v[q] * unit >= it->x[k] - 1e-9 && v[q] * unit < it->x[k] + w - 1e-9;
                all += count;
                /* density per second: count / (n * width in s) */
                CHECK_NEAR(it->y[k], (double)count / ((double)nv * w / unit), 1e-9);
                area += it->y[k] * w / unit;
            }
            CHECK(all == nv);
            CHECK_NEAR(area, 1.0, 1e-9);
            bars++;
        } else if (it->kind == GELOS_FIG_LINE && it->n == 200) {
            double area = 0, unit = lines == 0 ? 1 : 1000;
            size_t k;
            for (k = 1; k < it->n; k++)
                area += 0.5 * (it->y[k] + it->y[k - 1]) * (it->x[k] - it->x[k - 1]) / unit;
            CHECK_MSG(area > 0.9 && area <= 1.0 + 1e-6, "density %zu holds %.4f", lines, area);
            lines++;
        }
    }
    CHECK(bars == 2 && lines == 2);
    CHECK_OK(gelos_figure_draw(&f, &p, &d), &d);
    gelos_plot_free(p);
    gelos_figure_free(&f);
    /* the delays as gelos blinks fits them: weighted, log-normal kernels */
    {
        double w[7] = {1, 1, 1, 1, 2, 3, 4}, ld[7];
        for (i = 0; i < 7; i++)
            ld[i] = log(delay[i]);
        m.delay_w = w;
        m.delay_log = 1;
        m.delay_bw = gelos_kde_bandwidth(ld, w, 7);
        CHECK_OK(gelos_blink_model_figure(&m, &f), &d);
        for (i = 0, lines = 0; i < f.n; i++) {
            const gelos_fig_item *it = &f.items[i];
            if (it->kind == GELOS_FIG_LINE && it->n == 200 && lines++ == 0) {
                double area = 0;
                size_t k;
                for (k = 1; k < it->n; k++)
                    area += 0.5 * (it->y[k] + it->y[k - 1]) * (it->x[k] - it->x[k - 1]);
                CHECK_MSG(area > 0.9 && area <= 1.0 + 1e-6, "log-kernel density holds %.4f", area);
            }
        }
        gelos_figure_free(&f);
        m.delay_w = NULL;
        m.delay_log = 0;
    }
    m.n_dur = 1;
    CHECK(gelos_blink_model_figure(&m, &f) == GELOS_ERR_INVALID);
    gelos_figure_free(&f);
}

/* Videos: written frames are what OpenCV's reader finds; nothing is left
 * behind by an abort or a failed open. */
static void test_video(void)
{
    char path[512], dir[512];
    gelos_video *v = NULL;
    gelos_canvas *c = NULL, *wrong = NULL;
    gelos_diag d;
    size_t frames, i;
    int w, h;
    double fps;
    gelos_diag_init(&d);
    snprintf(path, sizeof path, "%s/render_video.avi", GELOS_TEST_TMP);
    remove(path);
    CHECK_OK(gelos_canvas_new(&c, 64, 48, gelos_rgb_make(255, 255, 255), &d), &d);
    CHECK_OK(gelos_canvas_new(&wrong, 32, 48, gelos_rgb_make(0, 0, 0), &d), &d);
    CHECK_OK(gelos_video_open(&v, path, 64, 48, 25.0, &d), &d);
    CHECK(access(path, F_OK) != 0); /* only a temporary file so far */
    for (i = 0; i < 12; i++) {
        gelos_canvas_circle(c, 5.0 + 4.0 * (double)i, 24, 4, gelos_rgb_make(200, 0, 0), 1);
        CHECK_OK(gelos_video_add(v, c, &d), &d);
    }
    CHECK(gelos_video_add(v, wrong, &d) == GELOS_ERR_INVALID);
    CHECK_OK(gelos_video_close(v, &d), &d);
    CHECK_OK(gelos_video_probe(path, &frames, &w, &h, &fps, &d), &d);
    CHECK_MSG(frames == 12 && w == 64 && h == 48, "%zu frames of %d x %d", frames, w, h);
    CHECK_NEAR(fps, 25.0, 1e-6);
    /* an aborted video leaves nothing */
    snprintf(path, sizeof path, "%s/render_aborted.avi", GELOS_TEST_TMP);
    remove(path);
    CHECK_OK(gelos_video_open(&v, path, 64, 48, 25.0, &d), &d);
    CHECK_OK(gelos_video_add(v, c, &d), &d);
    gelos_video_abort(v);
    gelos_video_abort(NULL);
    CHECK(access(path, F_OK) != 0);
    {
        /* and no temporary file either */
        DIR *dp = opendir(GELOS_TEST_TMP);
        struct dirent *e;
        int left = 0;
        while (dp && (e = readdir(dp)) != NULL)
            left += strncmp(e->d_name, "render_aborted.avi.tmp-", 23) == 0;
        if (dp)
            closedir(dp);
        CHECK(left == 0);
    }
    snprintf(dir, sizeof dir, "%s/no/such/dir/v.avi", GELOS_TEST_TMP);
    CHECK(gelos_video_open(&v, dir, 64, 48, 25.0, &d) == GELOS_ERR_IO);
    CHECK(strstr(d.path, "v.avi") != NULL);
    CHECK(gelos_video_open(&v, path, 8, 48, 25.0, &d) == GELOS_ERR_RANGE);
    CHECK(gelos_video_probe(dir, &frames, &w, &h, &fps, &d) == GELOS_ERR_FORMAT);
    gelos_canvas_free(c);
    gelos_canvas_free(wrong);
}

int main(void)
{
    test_canvas();
    test_plot();
    test_figure();
    test_blink_figure();
    test_video();
    return tu_finish("test_render");
}
