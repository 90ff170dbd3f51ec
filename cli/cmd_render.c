/* gelos render: a video of a take's face, seen from the front. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_c3d.h"
#include "gelos_htk.h"
#include "gelos_render.h"

const cli_cmd cli_cmd_render = {
    "render", "render [options] TAKE.c3d -o OUT.avi|OUT.png",
    "draw a take's face markers frame by frame into a video (Motion-JPEG AVI), or one frame",
    "Each frame shows the face markers seen from the front (in the head frame for\n"
    "the takes of a corpus, so head motion is taken out; as captured otherwise),\n"
    "joined to their nearest neighbours, with the time, the head's yaw, pitch and\n"
    "roll, and with --labels FILE (an HTK label file such as\n"
    "CORPUS/segment/labels/<utt>.face.lab) the class of the frame. Missing\n"
    "markers are left out. The video has the take's frame rate unless --fps says\n"
    "otherwise (frames are then dropped or repeated). OUT ending in .png is one\n"
    "picture: the frame at --at seconds.",
    cmd_render,
};

/* The label of the segment holding time t, or NULL. */
static const char *label_at(const gelos_htk_lab *lab, double t)
{
    size_t i;
    long long u = (long long)llround(t * (double)GELOS_HTK_UNITS_PER_SECOND);
    for (i = 0; i < lab->n; i++)
        if (lab->segs[i].start <= u && u < lab->segs[i].end)
            return lab->segs[i].label;
    return NULL;
}

/* Extent of the markers over every frame, x and y. */
static int extent(const gelos_take *t, double lo[2], double hi[2])
{
    size_t f, m;
    int any = 0;
    lo[0] = lo[1] = INFINITY;
    hi[0] = hi[1] = -INFINITY;
    for (f = 0; f < t->n_frames; f++)
        for (m = 0; m < t->n_markers; m++) {
            const double *p = t->xyz + 3 * (f * t->n_markers + m);
            int k;
            if (!t->mask[f * t->n_markers + m])
                continue;
            for (k = 0; k < 2; k++) {
                if (p[k] < lo[k])
                    lo[k] = p[k];
                if (p[k] > hi[k])
                    hi[k] = p[k];
            }
            any = 1;
        }
    return any;
}

/* The frame with the most markers seen (for the wireframe). */
static size_t fullest_frame(const gelos_take *t)
{
    size_t f, m, best = 0, best_n = 0;
    for (f = 0; f < t->n_frames; f++) {
        size_t n = 0;
        for (m = 0; m < t->n_markers; m++)
            n += t->mask[f * t->n_markers + m];
        if (n > best_n) {
            best_n = n;
            best = f;
        }
    }
    return best;
}

static int ends_with_png(const char *s)
{
    size_t n = strlen(s);
    return n >= 4 && (strcmp(s + n - 4, ".png") == 0 || strcmp(s + n - 4, ".PNG") == 0);
}

static int render(const char *in, const char *out, int width, int height, double fps,
                  const char *labels, double at)
{
    gelos_take t;
    gelos_htk_lab lab;
    gelos_video *v = NULL;
    gelos_plot *p = NULL;
    gelos_diag d;
    gelos_status st;
    size_t (*edges)[2] = NULL, n_edges = 0, k, n_out;
    double lo[2], hi[2], pad;
    int r = CLI_FAILED, still = ends_with_png(out);
    gelos_diag_init(&d);
    gelos_htk_lab_init(&lab);
    if ((st = gelos_c3d_load_take(in, &t, &d))) {
        cli_report("render", st, &d);
        return CLI_FAILED;
    }
    if (labels && (st = gelos_htk_lab_read_path(labels, &lab, &d))) {
        cli_report("render", st, &d);
        goto done;
    }
    if (!extent(&t, lo, hi)) {
        fprintf(stderr, "gelos render: %s: no marker is seen in any frame\n", in);
        goto done;
    }
    pad = 0.08 * fmax(hi[0] - lo[0], hi[1] - lo[1]) + 1.0;
    if (gelos_face_edges_nearest(t.xyz + 3 * fullest_frame(&t) * t.n_markers, t.n_markers, 3,
                                 &edges, &n_edges)) {
        fprintf(stderr, "gelos render: out of memory\n");
        goto done;
    }
    if (!(fps > 0))
        fps = t.rate;
    n_out = (size_t)floor((double)t.n_frames / t.rate * fps);
    if (n_out == 0)
        n_out = 1;
    if (still) {
        n_out = 1;
    } else if ((st = gelos_video_open(&v, out, width, height, fps, &d))) {
        cli_report("render", st, &d);
        goto done;
    }
    for (k = 0; k < n_out; k++) {
        double time = still ? at : (double)k / fps;
        size_t f = (size_t)floor(time * t.rate + 1e-9);
        char title[160];
        const char *cls = labels ? label_at(&lab, time) : NULL;
        if (f >= t.n_frames)
            f = t.n_frames - 1;
        if ((st = gelos_plot_new(&p, width, height, &d)))
            break;
        snprintf(title, sizeof title, "%s  %6.2f s%s%s", t.name ? t.name : "", time,
                 cls ? "  class " : "", cls ? cls : "");
        gelos_plot_axes_blank(p, lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad, title, 1);
        gelos_plot_face(p, t.xyz + 3 * f * t.n_markers, t.n_markers, (const size_t(*)[2])edges,
                        n_edges, NULL, gelos_rgb_make(40, 40, 40), 3.0, NULL);
        if (t.has_head && t.head_mask[f]) {
            char pose[96];
            snprintf(pose, sizeof pose, "yaw %5.1f  pitch %5.1f  roll %5.1f deg",
                     t.head_euler[3 * f], t.head_euler[3 * f + 1], t.head_euler[3 * f + 2]);
            gelos_canvas_text(gelos_plot_canvas(p), 10, height - 10, pose, 14,
                              gelos_rgb_make(90, 90, 90), GELOS_TEXT_LEFT | GELOS_TEXT_BOTTOM);
        }
        st = still ? gelos_plot_write_png(p, out, &d) : gelos_video_add(v, gelos_plot_canvas(p), &d);
        gelos_plot_free(p);
        p = NULL;
        if (st)
            break;
    }
    if (st) {
        gelos_video_abort(v);
        v = NULL;
        cli_report("render", st, &d);
        goto done;
    }
    if (still) {
        printf("render: %s: the frame at %.2f s, %d x %d\n", out, at, width, height);
        r = CLI_OK;
        goto done;
    }
    st = gelos_video_close(v, &d);
    v = NULL;
    if (st) {
        cli_report("render", st, &d);
        goto done;
    }
    printf("render: %s: %zu frames of %d x %d at %g fps\n", out, n_out, width, height, fps);
    r = CLI_OK;
done:
    gelos_video_abort(v);
    gelos_free(edges);
    gelos_htk_lab_free(&lab);
    gelos_take_free(&t);
    return r;
}

int cmd_render(int argc, char **argv)
{
    cli_opt opts[] = {
        {"output", 'o', "OUT", "the video (.avi) or picture (.png) to write", NULL, NULL, 0},
        {"labels", 'l', "FILE", "HTK labels of the take: the class is shown", NULL, NULL, 0},
        {"fps", 0, "N", "frames per second of the video (default: the take's)", NULL, NULL, 0},
        {"at", 0, "SECONDS", "the frame drawn into OUT.png", "0", NULL, 0},
        {"width", 0, "PIXELS", "width of the video", "480", NULL, 0},
        {"height", 0, "PIXELS", "height of the video", "600", NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[1];
    int n_pos, r;
    double fps = 0, w = 480, h = 600, at = 0;
    r = cli_parse(&cli_cmd_render, opts, argc, argv, pos, 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos != 1)
        return cli_usage_error(&cli_cmd_render, "exactly one TAKE.c3d is needed");
    if (!cli_get(opts, "output"))
        return cli_usage_error(&cli_cmd_render, "-o OUT.avi is needed");
    if (cli_get_double(&cli_cmd_render, opts, "fps", 1, 1000, &fps) ||
        cli_get_double(&cli_cmd_render, opts, "width", 64, 4096, &w) ||
        cli_get_double(&cli_cmd_render, opts, "height", 64, 4096, &h) ||
        cli_get_double(&cli_cmd_render, opts, "at", 0, 1e6, &at))
        return CLI_USAGE;
    return render(pos[0], cli_get(opts, "output"), (int)w & ~1, (int)h & ~1, fps,
                  cli_get(opts, "labels"), at);
}
