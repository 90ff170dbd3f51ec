/* Face drawings: markers seen from the front, with a nearest-neighbour
 * wireframe that works for any marker set. */
#include <math.h>
#include <string.h>

#include "gelos_render.h"

void gelos_plot_face(gelos_plot *p, const double *xyz, size_t n, const size_t (*edges)[2],
                     size_t n_edges, const gelos_rgb *colours, gelos_rgb col, double radius,
                     const char *const *labels)
{
    gelos_canvas *c = gelos_plot_canvas(p);
    size_t i;
    for (i = 0; i < n_edges; i++) {
        double ax, ay, bx, by;
        size_t a = edges[i][0], b = edges[i][1];
        if (a >= n || b >= n)
            continue;
        gelos_plot_to_px(p, xyz[3 * a], xyz[3 * a + 1], &ax, &ay);
        gelos_plot_to_px(p, xyz[3 * b], xyz[3 * b + 1], &bx, &by);
        gelos_canvas_line(c, ax, ay, bx, by, gelos_rgb_make(190, 190, 190), 1);
    }
    for (i = 0; i < n; i++) {
        double px, py;
        gelos_plot_to_px(p, xyz[3 * i], xyz[3 * i + 1], &px, &py);
        gelos_canvas_circle(c, px, py, radius, colours ? colours[i] : col, 1);
        if (labels && labels[i])
            gelos_canvas_text(c, px + radius + 2, py, labels[i], 11.0, gelos_rgb_make(60, 60, 60),
                              GELOS_TEXT_LEFT | GELOS_TEXT_MIDDLE);
    }
}

gelos_status gelos_face_edges_nearest(const double *xyz, size_t n, size_t k, size_t (**edges)[2],
                                      size_t *n_edges)
{
    size_t(*e)[2] = NULL;
    size_t ne = 0, i, j, cap;
    size_t *best = NULL;
    double *bd = NULL;
    *edges = NULL;
    *n_edges = 0;
    if (n < 2 || k == 0)
        return GELOS_OK;
    if (k > n - 1)
        k = n - 1;
    if (gelos_mul_overflow(n, k, &cap))
        return GELOS_ERR_OVERFLOW;
    e = gelos_mallocarray(cap, sizeof *e);
    best = gelos_mallocarray(k, sizeof *best);
    bd = gelos_mallocarray(k, sizeof *bd);
    if (!e || !best || !bd)
        goto nomem;
    for (i = 0; i < n; i++) {
        size_t m = 0, q;
        for (j = 0; j < n; j++) {
            double dx, dy, dd;
            size_t pos;
            if (j == i)
                continue;
            dx = xyz[3 * i] - xyz[3 * j];
            dy = xyz[3 * i + 1] - xyz[3 * j + 1];
            dd = dx * dx + dy * dy;
            if (!isfinite(dd))
                continue;
            /* insertion into the k best, ascending */
            pos = m;
            while (pos > 0 && bd[pos - 1] > dd)
                pos--;
            if (pos >= k)
                continue;
            if (m < k)
                m++;
            memmove(bd + pos + 1, bd + pos, (m - 1 - pos) * sizeof *bd);
            memmove(best + pos + 1, best + pos, (m - 1 - pos) * sizeof *best);
            bd[pos] = dd;
            best[pos] = j;
        }
        for (q = 0; q < m; q++) {
            size_t a = i < best[q] ? i : best[q], b = i < best[q] ? best[q] : i, t;
            int dup = 0;
            for (t = 0; t < ne && !dup; t++)
                dup = e[t][0] == a && e[t][1] == b;
            if (!dup) {
                e[ne][0] = a;
                e[ne][1] = b;
                ne++;
            }
        }
    }
    gelos_free(best);
    gelos_free(bd);
    *edges = e;
    *n_edges = ne;
    return GELOS_OK;
nomem:
    gelos_free(e);
    gelos_free(best);
    gelos_free(bd);
    return GELOS_ERR_NOMEM;
}
