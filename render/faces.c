/* Laughs people can watch: one or more takes side by side, each as a
 * shaded face seen from the front and in profile with its head motion,
 * the time, the class, the head oscillation and the blinks of the frame,
 * and a timeline of the take's classes; as a picture of one moment or as a
 * video at a chosen rate, the 100 fps capture resampled (markers and head
 * position linearly, head rotations by normalised quaternion
 * interpolation). */
#include <math.h>
#include <string.h>

#include "gelos_take.h"
#include "render_internal.h"

enum { HEADER = 46, FOOTER = 78 };

struct gelos_faces {
    const gelos_face_track *tracks;
    size_t n;
    const gelos_face_mesh *mesh;
    gelos_faces_opts o;
    double duration; /* s, the longest take */
    double scale;    /* pixels per mm, every view of every take */
    double *centre;  /* [n][3] each take's view centre, mm */
    double *ref_pos; /* [n][3] each take's mean head position, mm */
    double *xyz;     /* [n_markers][3] scratch: one posed face */
    uint8_t *mask;   /* [n_markers] */
    size_t max_markers;
};

void gelos_faces_opts_default(gelos_faces_opts *o)
{
    memset(o, 0, sizeof *o);
    o->fps = 25;
    o->head_motion = 1;
    gelos_face_style_default(&o->style);
}

static size_t clampf(double s, size_t n)
{
    if (!(s > 0))
        return 0;
    if (s >= (double)(n - 1))
        return n - 1;
    return (size_t)s;
}

/* The face of track t at time s (seconds) in the view space (mm, the
 * take's mean head position at the origin when the head moves): into
 * f->xyz and f->mask. */
static void pose(gelos_faces *f, size_t ti, double time)
{
    const gelos_face_track *t = &f->tracks[ti];
    double s = time * t->rate, w, q[4], pos[3], r[9];
    size_t f0, f1, i, k;
    int head = 0;
    if (t->n_frames == 0)
        return;
    f0 = clampf(s, t->n_frames);
    f1 = f0 + 1 < t->n_frames ? f0 + 1 : f0;
    w = s - (double)f0;
    if (w < 0 || f1 == f0)
        w = 0;
    if (w > 1)
        w = 1;
    if (f->o.head_motion && t->head_quat && t->head_pos) {
        int m0 = !t->head_mask || t->head_mask[f0], m1 = !t->head_mask || t->head_mask[f1];
        if (m0 || m1) {
            const double *qa = t->head_quat + 4 * (m0 ? f0 : f1),
                         *qb = t->head_quat + 4 * (m1 ? f1 : f0);
            const double *pa = t->head_pos + 3 * (m0 ? f0 : f1),
                         *pb = t->head_pos + 3 * (m1 ? f1 : f0);
            double sg = qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3] < 0 ? -1 : 1;
            for (k = 0; k < 4; k++)
                q[k] = (1 - w) * qa[k] + w * sg * qb[k];
            gelos_quat_normalize(q);
            gelos_quat_to_matrix(q, r);
            for (k = 0; k < 3; k++)
                pos[k] = (1 - w) * pa[k] + w * pb[k] - f->ref_pos[3 * ti + k];
            head = 1;
        }
    }
    for (i = 0; i < t->n_markers; i++) {
        const double *a = t->xyz + 3 * (f0 * t->n_markers + i),
                     *b = t->xyz + 3 * (f1 * t->n_markers + i);
        int ma = t->mask ? t->mask[f0 * t->n_markers + i] : isfinite(a[0]),
            mb = t->mask ? t->mask[f1 * t->n_markers + i] : isfinite(b[0]);
        double p[3];
        f->mask[i] = (uint8_t)(ma || mb);
        if (!f->mask[i]) {
            f->xyz[3 * i] = f->xyz[3 * i + 1] = f->xyz[3 * i + 2] = NAN;
            continue;
        }
        for (k = 0; k < 3; k++)
            p[k] = ma && mb ? (1 - w) * a[k] + w * b[k] : ma ? a[k] : b[k];
        if (head)
            for (k = 0; k < 3; k++)
                f->xyz[3 * i + k] =
                    r[3 * k] * p[0] + r[3 * k + 1] * p[1] + r[3 * k + 2] * p[2] + pos[k];
        else
            memcpy(f->xyz + 3 * i, p, sizeof p);
    }
}

static void layout_sizes(const gelos_faces *f, double *view_w, double *view_h)
{
    double col = (double)f->o.width / (double)f->n;
    *view_w = col / 2.0;
    *view_h = (double)f->o.height - HEADER - FOOTER;
}

gelos_status gelos_faces_new(gelos_faces **out, const gelos_face_track *tracks, size_t n,
                             const gelos_face_mesh *mesh, const gelos_faces_opts *o, gelos_diag *d)
{
    gelos_faces *f = NULL;
    size_t i, k, fr, m;
    double view_w, view_h, best = INFINITY;
    *out = NULL;
    if (n == 0 || n > 16)
        return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1,
                              "%zu takes side by side: expected 1..16", n);
    for (i = 0; i < n; i++)
        if (tracks[i].n_markers != mesh->n_markers || tracks[i].n_frames == 0 ||
            !(tracks[i].rate > 0))
            return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                  "take %zu (%s): %zu markers and %zu frames at %g fps; the face "
                                  "surface has %zu markers",
                                  i + 1, tracks[i].title ? tracks[i].title : "",
                                  tracks[i].n_markers, tracks[i].n_frames, tracks[i].rate,
                                  mesh->n_markers);
    f = gelos_calloc(1, sizeof *f);
    if (!f)
        goto nomem;
    f->tracks = tracks;
    f->n = n;
    f->mesh = mesh;
    f->o = *o;
    if (f->o.width <= 0)
        f->o.width = 800 * (int)n;
    if (f->o.height <= 0)
        f->o.height = 560;
    f->o.width &= ~1;
    f->o.height &= ~1;
    if (!(f->o.fps > 0))
        f->o.fps = 25;
    if (f->o.width < 64 * (int)n || f->o.height < HEADER + FOOTER + 64) {
        gelos_free(f);
        return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1,
                              "a picture of %d x %d pixels is too small for %zu takes", o->width,
                              o->height, n);
    }
    f->max_markers = mesh->n_markers;
    f->centre = gelos_mallocarray(n, 3 * sizeof *f->centre);
    f->ref_pos = gelos_calloc(n, 3 * sizeof *f->ref_pos);
    f->xyz = gelos_mallocarray(f->max_markers + 1, 3 * sizeof *f->xyz);
    f->mask = gelos_mallocarray(f->max_markers + 1, 1);
    if (!f->centre || !f->ref_pos || !f->xyz || !f->mask)
        goto nomem;
    layout_sizes(f, &view_w, &view_h);
    for (i = 0; i < n; i++) {
        const gelos_face_track *t = &tracks[i];
        double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        double dur = (double)t->n_frames / t->rate, sx, sy, sz;
        size_t nh = 0, step;
        if (dur > f->duration)
            f->duration = dur;
        if (t->head_pos) {
            for (fr = 0; fr < t->n_frames; fr++)
                if (!t->head_mask || t->head_mask[fr]) {
                    for (k = 0; k < 3; k++)
                        f->ref_pos[3 * i + k] += t->head_pos[3 * fr + k];
                    nh++;
                }
            for (k = 0; k < 3; k++)
                f->ref_pos[3 * i + k] = nh ? f->ref_pos[3 * i + k] / (double)nh : 0;
        }
        /* the extent over the take (every 4th frame is enough) fixes the
         * camera: it does not follow the head */
        step = t->n_frames > 400 ? 4 : 1;
        for (fr = 0; fr < t->n_frames; fr += step) {
            pose(f, i, (double)fr / t->rate);
            for (m = 0; m < t->n_markers; m++)
                if (f->mask[m])
                    for (k = 0; k < 3; k++) {
                        lo[k] = fmin(lo[k], f->xyz[3 * m + k]);
                        hi[k] = fmax(hi[k], f->xyz[3 * m + k]);
                    }
        }
        if (!(hi[0] >= lo[0])) {
            for (k = 0; k < 3; k++)
                lo[k] = hi[k] = 0;
        }
        for (k = 0; k < 3; k++)
            f->centre[3 * i + k] = 0.5 * (lo[k] + hi[k]);
        sx = fmax(hi[0] - lo[0], 1.0);
        sy = fmax(hi[1] - lo[1], 1.0);
        sz = fmax(hi[2] - lo[2], 1.0);
        best = fmin(best, fmin(0.84 * view_w / fmax(sx, sz), 0.88 * view_h / sy));
    }
    f->scale = isfinite(best) ? best : 1.0;
    *out = f;
    return GELOS_OK;
nomem:
    gelos_faces_free(f);
    return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
}

void gelos_faces_free(gelos_faces *f)
{
    if (!f)
        return;
    gelos_free(f->centre);
    gelos_free(f->ref_pos);
    gelos_free(f->xyz);
    gelos_free(f->mask);
    gelos_free(f);
}

int gelos_faces_width(const gelos_faces *f)
{
    return f->o.width;
}

int gelos_faces_height(const gelos_faces *f)
{
    return f->o.height;
}

double gelos_faces_duration(const gelos_faces *f)
{
    return f->duration;
}

size_t gelos_faces_frame_count(const gelos_faces *f)
{
    size_t i, most = 0;
    double rate = f->tracks[0].rate;
    /* T frames at the capture rate give round(T * fps / rate) frames */
    for (i = 0; i < f->n; i++)
        if ((double)f->tracks[i].n_frames / f->tracks[i].rate > (double)most / rate) {
            most = f->tracks[i].n_frames;
            rate = f->tracks[i].rate;
        }
    most = (size_t)llround((double)most * f->o.fps / rate);
    return most ? most : 1;
}

static const char *class_name(char cls)
{
    switch (cls) {
    case 'A':
        return "A neutral";
    case 'B':
        return "B laugh";
    case 'C':
        return "C shaky";
    default:
        return "class ?";
    }
}

/* The class timeline of a take across [x0, x1] at height y, the present
 * moment marked. */
static void timeline(gelos_canvas *c, const gelos_face_track *t, double dur, double time, double x0,
                     double x1, double y)
{
    size_t fr, start = 0;
    double span = x1 - x0;
    gelos_canvas_rect(c, x0, y, x1, y + 10, gelos_rgb_make(230, 230, 230), 1, 1);
    if (t->cls)
        for (fr = 1; fr <= t->n_frames; fr++)
            if (fr == t->n_frames || t->cls[fr] != t->cls[start]) {
                double a = x0 + span * ((double)start / t->rate) / dur;
                double b = x0 + span * ((double)fr / t->rate) / dur;
                gelos_canvas_rect(c, a, y, b, y + 10, gelos_class_colour(t->cls[start]), 1, 1);
                start = fr;
            }
    if (t->osc)
        for (fr = 1; fr < t->n_frames; fr++)
            if (t->osc[fr] && t->osc[fr] != t->osc[fr - 1]) {
                double a = x0 + span * ((double)fr / t->rate) / dur;
                gelos_canvas_line(c, a, y, a, y + 10, gelos_rgb_make(200, 30, 30), 1);
            }
    {
        double a = x0 + span * fmin(time, dur) / dur;
        gelos_canvas_rect(c, a - 1, y - 3, a + 1, y + 13, gelos_rgb_make(20, 20, 20), 1, 1);
    }
}

gelos_status gelos_faces_draw(gelos_faces *f, gelos_canvas *c, double time, gelos_diag *d)
{
    double view_w, view_h;
    size_t i;
    gelos_rgb ink = gelos_rgb_make(40, 40, 40), soft = gelos_rgb_make(110, 110, 110);
    if (gelos_canvas_width(c) != f->o.width || gelos_canvas_height(c) != f->o.height)
        return gelos_diag_set(
            d, GELOS_ERR_INVALID, "", 0, 0, -1, "a canvas of %d x %d pixels for faces of %d x %d",
            gelos_canvas_width(c), gelos_canvas_height(c), f->o.width, f->o.height);
    layout_sizes(f, &view_w, &view_h);
    gelos_canvas_rect(c, 0, 0, f->o.width, f->o.height, gelos_rgb_make(248, 248, 246), 1, 1);
    for (i = 0; i < f->n; i++) {
        const gelos_face_track *t = &f->tracks[i];
        double x0 = 2.0 * view_w * (double)i, s = time * t->rate, fy = f->o.height - FOOTER;
        size_t fr = (size_t)llround(s), v;
        char line[160];
        int past = s > (double)t->n_frames - 0.5;
        if (fr >= t->n_frames)
            fr = t->n_frames - 1;
        pose(f, i, time);
        if (i > 0)
            gelos_canvas_line(c, x0, 0, x0, f->o.height, gelos_rgb_make(200, 200, 200), 1);
        gelos_canvas_text(c, x0 + 12, 8, t->title ? t->title : "", 18, ink,
                          GELOS_TEXT_LEFT | GELOS_TEXT_TOP);
        gelos_snprintf_c(line, sizeof line, "%6.2f s%s", time, past ? " (ended)" : "");
        gelos_canvas_text(c, x0 + 2 * view_w - 12, 10, line, 15, soft,
                          GELOS_TEXT_RIGHT | GELOS_TEXT_TOP);
        for (v = 0; v < 2; v++) {
            double ox = x0 + view_w * ((double)v + 0.5), oy = HEADER + view_h / 2.0;
            gelos_status st = gelos_face_draw(c, f->mesh, f->xyz, f->mask, (int)v,
                                              f->centre + 3 * i, f->scale, ox, oy, &f->o.style);
            if (st)
                return gelos_diag_set(d, st, "", 0, 0, -1, "out of memory");
            gelos_canvas_text(c, ox, HEADER + view_h - 4, v ? "profile" : "front", 12, soft,
                              GELOS_TEXT_CENTER | GELOS_TEXT_BOTTOM);
        }
        /* the frame's labels: class, head oscillation, blink, head pose */
        {
            double x = x0 + 12;
            int w, h;
            if (t->cls) {
                const char *name = class_name(t->cls[fr]);
                gelos_canvas_text_extent(name, 16, &w, &h);
                gelos_canvas_rect(c, x, fy + 6, x + w + 12, fy + 30, gelos_class_colour(t->cls[fr]),
                                  1, 1);
                gelos_canvas_text(c, x + 6, fy + 18, name, 16, ink,
                                  GELOS_TEXT_LEFT | GELOS_TEXT_MIDDLE);
                x += w + 24;
            }
            if (t->osc) {
                if (t->osc[fr] && t->osc_count)
                    gelos_snprintf_c(line, sizeof line, "oscillation %u of %u", t->osc[fr],
                                     t->osc_count[fr]);
                else if (t->osc[fr])
                    gelos_snprintf_c(line, sizeof line, "oscillation %u", t->osc[fr]);
                else
                    gelos_snprintf_c(line, sizeof line, "head neutral");
                gelos_canvas_text(c, x, fy + 18, line, 16,
                                  t->osc[fr] ? gelos_rgb_make(200, 30, 30) : soft,
                                  GELOS_TEXT_LEFT | GELOS_TEXT_MIDDLE);
                gelos_canvas_text_extent(line, 16, &w, &h);
                x += w + 16;
            }
            if (t->blink) {
                gelos_canvas_text(c, x, fy + 18, t->blink[fr] ? "blink" : "eyes open", 16,
                                  t->blink[fr] ? gelos_rgb_make(20, 90, 200) : soft,
                                  GELOS_TEXT_LEFT | GELOS_TEXT_MIDDLE);
            }
            if (t->head_quat && (!t->head_mask || t->head_mask[fr])) {
                double e[3];
                gelos_quat_to_euler(t->head_quat + 4 * fr, e);
                gelos_snprintf_c(line, sizeof line, "yaw %5.1f  pitch %5.1f  roll %5.1f deg%s",
                                 e[0], e[1], e[2], f->o.head_motion ? "" : " (not applied)");
                gelos_canvas_text(c, x0 + 12, fy + 44, line, 13, soft,
                                  GELOS_TEXT_LEFT | GELOS_TEXT_MIDDLE);
            }
        }
        timeline(c, t, f->duration, time, x0 + 12, x0 + 2 * view_w - 12, fy + 60);
    }
    return GELOS_OK;
}

gelos_status gelos_faces_write_png(gelos_faces *f, const char *path, double time, gelos_diag *d)
{
    gelos_canvas *c = NULL;
    gelos_status st;
    if (!(st = gelos_canvas_new(&c, f->o.width, f->o.height, gelos_rgb_make(255, 255, 255), d)) &&
        !(st = gelos_faces_draw(f, c, time, d)))
        st = gelos_canvas_write_png(c, path, d);
    gelos_canvas_free(c);
    return st;
}

gelos_status gelos_faces_write_video(gelos_faces *f, const char *path, gelos_diag *d)
{
    gelos_canvas *c = NULL;
    gelos_video *v = NULL;
    gelos_video_opts vo;
    gelos_status st;
    size_t k, n_out = gelos_faces_frame_count(f);
    memset(&vo, 0, sizeof vo);
    vo.audio = f->o.audio;
    if ((st = gelos_canvas_new(&c, f->o.width, f->o.height, gelos_rgb_make(255, 255, 255), d)) ||
        (st = gelos_video_open_with(&v, path, f->o.width, f->o.height, f->o.fps, &vo, d)))
        goto done;
    for (k = 0; k < n_out; k++) {
        if ((st = gelos_faces_draw(f, c, (double)k / f->o.fps, d)) ||
            (st = gelos_video_add(v, c, d)))
            goto done;
        if (f->o.progress && f->o.progress(f->o.progress_ud, "frames", k + 1, n_out)) {
            st = gelos_diag_set(d, GELOS_ERR_CANCELLED, path, 0, 0, -1, "cancelled");
            goto done;
        }
    }
    st = gelos_video_close(v, d);
    v = NULL;
done:
    gelos_video_abort(v);
    gelos_canvas_free(c);
    return st;
}
