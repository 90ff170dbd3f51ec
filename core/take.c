/* The take: allocation, copies, accessors and the invariants every stage
 * relies on (gelos_take_validate). */
#include <math.h>
#include <string.h>

#include "gelos_take.h"

gelos_status gelos_take_alloc(gelos_take *t, size_t n_frames, size_t n_markers, int with_head)
{
    size_t n_samples, n_coords, i;
    memset(t, 0, sizeof *t);
    t->neutral_frame = -1;
    t->coords = GELOS_COORDS_LAB;
    if (gelos_mul_overflow(n_frames, n_markers, &n_samples) ||
        gelos_mul_overflow(n_samples, 3, &n_coords) || n_coords > SIZE_MAX / sizeof(double))
        return GELOS_ERR_OVERFLOW;
    t->n_frames = n_frames;
    t->n_markers = n_markers;
    t->marker_names = gelos_calloc(n_markers ? n_markers : 1, sizeof *t->marker_names);
    t->xyz = gelos_mallocarray(n_coords ? n_coords : 1, sizeof *t->xyz);
    t->mask = gelos_calloc(n_samples ? n_samples : 1, 1);
    t->flags = gelos_calloc(n_samples ? n_samples : 1, 1);
    t->session = gelos_strdup("");
    if (!t->marker_names || !t->xyz || !t->mask || !t->flags || !t->session)
        goto fail;
    for (i = 0; i < n_coords; i++)
        t->xyz[i] = NAN;
    if (with_head) {
        t->has_head = 1;
        t->head_pos = gelos_calloc(n_frames ? n_frames * 3 : 1, sizeof *t->head_pos);
        t->head_quat = gelos_calloc(n_frames ? n_frames * 4 : 1, sizeof *t->head_quat);
        t->head_euler = gelos_calloc(n_frames ? n_frames * 3 : 1, sizeof *t->head_euler);
        t->head_mask = gelos_calloc(n_frames ? n_frames : 1, 1);
        if (!t->head_pos || !t->head_quat || !t->head_euler || !t->head_mask)
            goto fail;
        for (i = 0; i < n_frames; i++)
            t->head_quat[i * 4] = 1.0;
    }
    return GELOS_OK;
fail:
    gelos_take_free(t);
    return GELOS_ERR_NOMEM;
}

void gelos_take_free(gelos_take *t)
{
    size_t i;
    if (!t)
        return;
    if (t->marker_names)
        for (i = 0; i < t->n_markers; i++)
            gelos_free(t->marker_names[i]);
    for (i = 0; i < t->n_events; i++) {
        gelos_free(t->events[i].label);
        gelos_free(t->events[i].context);
    }
    for (i = 0; i < t->n_meta; i++) {
        gelos_free(t->meta[i].key);
        gelos_free(t->meta[i].value);
    }
    gelos_free(t->events);
    gelos_free(t->meta);
    gelos_free(t->marker_names);
    gelos_free(t->xyz);
    gelos_free(t->mask);
    gelos_free(t->flags);
    gelos_free(t->head_pos);
    gelos_free(t->head_quat);
    gelos_free(t->head_euler);
    gelos_free(t->head_mask);
    gelos_free(t->name);
    gelos_free(t->session);
    gelos_free(t->audio_path);
    memset(t, 0, sizeof *t);
    t->neutral_frame = -1;
}

gelos_status gelos_take_set_str(char **field, const char *value)
{
    char *c = NULL;
    if (value) {
        c = gelos_strdup(value);
        if (!c)
            return GELOS_ERR_NOMEM;
    }
    gelos_free(*field);
    *field = c;
    return GELOS_OK;
}

gelos_status gelos_take_set_marker_name(gelos_take *t, size_t marker, const char *name)
{
    if (marker >= t->n_markers || !name)
        return GELOS_ERR_INVALID;
    return gelos_take_set_str(&t->marker_names[marker], name);
}

long gelos_take_find_marker(const gelos_take *t, const char *name)
{
    size_t i;
    for (i = 0; i < t->n_markers; i++)
        if (t->marker_names[i] && strcmp(t->marker_names[i], name) == 0)
            return (long)i;
    return -1;
}

gelos_status gelos_take_set_meta(gelos_take *t, const char *key, const char *value)
{
    size_t i;
    gelos_meta *nm;
    char *k, *v;
    for (i = 0; i < t->n_meta; i++)
        if (strcmp(t->meta[i].key, key) == 0)
            return gelos_take_set_str(&t->meta[i].value, value ? value : "");
    k = gelos_strdup(key);
    v = gelos_strdup(value ? value : "");
    nm = (k && v) ? gelos_reallocarray(t->meta, t->n_meta + 1, sizeof *t->meta) : NULL;
    if (!nm) {
        gelos_free(k);
        gelos_free(v);
        return GELOS_ERR_NOMEM;
    }
    t->meta = nm;
    t->meta[t->n_meta].key = k;
    t->meta[t->n_meta].value = v;
    t->n_meta++;
    return GELOS_OK;
}

const char *gelos_take_get_meta(const gelos_take *t, const char *key)
{
    size_t i;
    for (i = 0; i < t->n_meta; i++)
        if (strcmp(t->meta[i].key, key) == 0)
            return t->meta[i].value;
    return NULL;
}

gelos_status gelos_take_add_event(gelos_take *t, const char *label, const char *context,
                                  double time, double duration)
{
    gelos_event *ne;
    char *l = gelos_strdup(label ? label : "");
    char *c = gelos_strdup(context ? context : "");
    ne = (l && c) ? gelos_reallocarray(t->events, t->n_events + 1, sizeof *t->events) : NULL;
    if (!ne) {
        gelos_free(l);
        gelos_free(c);
        return GELOS_ERR_NOMEM;
    }
    t->events = ne;
    t->events[t->n_events] = (gelos_event){l, c, time, duration};
    t->n_events++;
    return GELOS_OK;
}

gelos_status gelos_take_copy(gelos_take *dst, const gelos_take *src)
{
    size_t i, ns = src->n_frames * src->n_markers;
    gelos_status st = gelos_take_alloc(dst, src->n_frames, src->n_markers, src->has_head);
    if (st)
        return st;
    dst->rate = src->rate;
    dst->start_time = src->start_time;
    dst->coords = src->coords;
    dst->neutral_frame = src->neutral_frame;
    memcpy(dst->xyz, src->xyz, ns * 3 * sizeof *dst->xyz);
    memcpy(dst->mask, src->mask, ns);
    memcpy(dst->flags, src->flags, ns);
    if (src->has_head) {
        memcpy(dst->head_pos, src->head_pos, src->n_frames * 3 * sizeof(double));
        memcpy(dst->head_quat, src->head_quat, src->n_frames * 4 * sizeof(double));
        memcpy(dst->head_euler, src->head_euler, src->n_frames * 3 * sizeof(double));
        memcpy(dst->head_mask, src->head_mask, src->n_frames);
    }
    if (gelos_take_set_str(&dst->name, src->name) ||
        gelos_take_set_str(&dst->session, src->session) ||
        gelos_take_set_str(&dst->audio_path, src->audio_path))
        goto nomem;
    for (i = 0; i < src->n_markers; i++)
        if (src->marker_names[i] && gelos_take_set_marker_name(dst, i, src->marker_names[i]))
            goto nomem;
    for (i = 0; i < src->n_events; i++)
        if (gelos_take_add_event(dst, src->events[i].label, src->events[i].context,
                                 src->events[i].time, src->events[i].duration))
            goto nomem;
    for (i = 0; i < src->n_meta; i++)
        if (gelos_take_set_meta(dst, src->meta[i].key, src->meta[i].value))
            goto nomem;
    return GELOS_OK;
nomem:
    gelos_take_free(dst);
    return GELOS_ERR_NOMEM;
}

void gelos_take_set_sample(gelos_take *t, size_t frame, size_t marker, const double p[3],
                           unsigned flags)
{
    size_t k = frame * t->n_markers + marker;
    memcpy(t->xyz + k * 3, p, 3 * sizeof(double));
    t->mask[k] = 1;
    t->flags[k] = (uint8_t)flags;
}

void gelos_take_clear_sample(gelos_take *t, size_t frame, size_t marker)
{
    size_t k = frame * t->n_markers + marker;
    t->xyz[k * 3] = t->xyz[k * 3 + 1] = t->xyz[k * 3 + 2] = NAN;
    t->mask[k] = 0;
    t->flags[k] = 0;
}

void gelos_take_set_head(gelos_take *t, size_t frame, const double q[4], const double pos[3])
{
    double *qq = t->head_quat + frame * 4;
    memcpy(qq, q, 4 * sizeof(double));
    gelos_quat_normalize(qq);
    if (qq[0] < 0) {
        qq[0] = -qq[0];
        qq[1] = -qq[1];
        qq[2] = -qq[2];
        qq[3] = -qq[3];
    }
    memcpy(t->head_pos + frame * 3, pos, 3 * sizeof(double));
    gelos_quat_to_euler(qq, t->head_euler + frame * 3);
    t->head_mask[frame] = 1;
}

size_t gelos_take_count_missing(const gelos_take *t)
{
    size_t i, n = 0, ns = t->n_frames * t->n_markers;
    for (i = 0; i < ns; i++)
        n += !t->mask[i];
    return n;
}

static double angle_diff(double a, double b)
{
    double d = fmod(fabs(a - b), 360.0);
    return d > 180.0 ? 360.0 - d : d;
}

gelos_status gelos_take_validate(const gelos_take *t, gelos_diag *d)
{
    return gelos_take_validate_range(t, 1e4, d);
}

gelos_status gelos_take_validate_range(const gelos_take *t, double max_mm, gelos_diag *d)
{
    const char *who = t->name ? t->name : "take";
    size_t f, m, i, j;
    if (!(t->rate > 0) || !isfinite(t->rate))
        return gelos_diag_set(d, GELOS_ERR_INVALID, who, 0, 0, -1,
                              "rate must be a positive number, found %g", t->rate);
    if (t->n_markers && (!t->marker_names || !t->xyz || !t->mask || !t->flags))
        return gelos_diag_set(d, GELOS_ERR_INVALID, who, 0, 0, -1, "marker arrays missing");
    for (m = 0; m < t->n_markers; m++) {
        if (!t->marker_names[m] || !t->marker_names[m][0])
            return gelos_diag_set(d, GELOS_ERR_INVALID, who, 0, 0, -1, "marker %zu has no name", m);
        for (j = 0; j < m; j++)
            if (strcmp(t->marker_names[j], t->marker_names[m]) == 0)
                return gelos_diag_set(d, GELOS_ERR_INVALID, who, 0, 0, -1,
                                      "marker name '%s' used twice (markers %zu and %zu)",
                                      t->marker_names[m], j, m);
    }
    for (f = 0; f < t->n_frames; f++) {
        for (m = 0; m < t->n_markers; m++) {
            size_t k = f * t->n_markers + m;
            const double *p = t->xyz + k * 3;
            int nan = isnan(p[0]) || isnan(p[1]) || isnan(p[2]);
            if (t->mask[k] > 1)
                return gelos_diag_set(d, GELOS_ERR_INVALID, who, 0, 0, -1,
                                      "frame %zu marker '%s': mask must be 0 or 1, found %u", f,
                                      t->marker_names[m], t->mask[k]);
            if (t->mask[k] && nan)
                return gelos_diag_set(d, GELOS_ERR_INVALID, who, 0, 0, -1,
                                      "frame %zu marker '%s': marked present but holds NaN", f,
                                      t->marker_names[m]);
            if (!t->mask[k] && !(isnan(p[0]) && isnan(p[1]) && isnan(p[2])))
                return gelos_diag_set(d, GELOS_ERR_INVALID, who, 0, 0, -1,
                                      "frame %zu marker '%s': marked missing but holds a value", f,
                                      t->marker_names[m]);
            if (t->mask[k]) {
                for (i = 0; i < 3; i++)
                    if (!isfinite(p[i]) || fabs(p[i]) > max_mm)
                        return gelos_diag_set(
                            d, GELOS_ERR_RANGE, who, 0, 0, -1,
                            "frame %zu marker '%s': coordinate %g mm is not finite or beyond %g m",
                            f, t->marker_names[m], p[i], max_mm / 1000.0);
            } else if (t->flags[k] & ~(unsigned)(GELOS_SAMPLE_FILLED | GELOS_SAMPLE_REVIEW)) {
                return gelos_diag_set(d, GELOS_ERR_INVALID, who, 0, 0, -1,
                                      "frame %zu marker '%s': missing sample carries flags 0x%02x",
                                      f, t->marker_names[m], t->flags[k]);
            }
        }
    }
    if (t->has_head) {
        for (f = 0; f < t->n_frames; f++) {
            const double *q = t->head_quat + f * 4;
            double n, e[3];
            if (!t->head_mask[f])
                continue;
            n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
            if (!(fabs(n - 1.0) < 1e-6))
                return gelos_diag_set(d, GELOS_ERR_INVALID, who, 0, 0, -1,
                                      "frame %zu: head quaternion has norm %g, expected 1", f, n);
            for (i = 0; i < 3; i++)
                if (!isfinite(t->head_pos[f * 3 + i]))
                    return gelos_diag_set(d, GELOS_ERR_INVALID, who, 0, 0, -1,
                                          "frame %zu: head position is not finite", f);
            gelos_quat_to_euler(q, e);
            /* Near gimbal lock yaw and roll trade off; compare through the quaternion there. */
            if (fabs(e[1]) < 89.0)
                for (i = 0; i < 3; i++)
                    if (angle_diff(e[i], t->head_euler[f * 3 + i]) > 1e-6)
                        return gelos_diag_set(
                            d, GELOS_ERR_INVALID, who, 0, 0, -1,
                            "frame %zu: head Euler angle %zu is %g, the quaternion gives %g", f, i,
                            t->head_euler[f * 3 + i], e[i]);
        }
    }
    if (t->neutral_frame < -1 || (t->neutral_frame >= 0 && (size_t)t->neutral_frame >= t->n_frames))
        return gelos_diag_set(d, GELOS_ERR_RANGE, who, 0, 0, -1,
                              "neutral frame %ld outside the take's %zu frames", t->neutral_frame,
                              t->n_frames);
    for (i = 0; i < t->n_events; i++) {
        double end = (double)t->n_frames / t->rate;
        const gelos_event *e = &t->events[i];
        if (!isfinite(e->time) || e->time < -1e-9 || e->time > end + 1e-9 || e->duration < 0)
            return gelos_diag_set(
                d, GELOS_ERR_RANGE, who, 0, 0, -1,
                "event %zu '%s' at %g s (duration %g s) lies outside the take (0..%g s)", i,
                e->label, e->time, e->duration, end);
    }
    return GELOS_OK;
}
