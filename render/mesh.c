/* A surface over the face markers: the Delaunay triangulation of a face's
 * frontal projection (X-Y of the head frame), computed once per marker set
 * on the neutral face and then carried by the markers as they move, drawn
 * flat-shaded back to front under one light.
 *
 * Bowyer-Watson: insert the points one by one into a triangulation that
 * starts as one large triangle around them all; every triangle whose
 * circumcircle holds the new point goes, and the hole's boundary is joined
 * to it. Quadratic in the markers, which number tens. The convex hull of
 * a face has thin triangles along its rim (forehead to temple, jaw to
 * cheekbone) that no face has: rim triangles with a very long edge or a
 * very small angle are peeled off, layer by layer. */
#include <math.h>
#include <string.h>

#include "render_internal.h"

/* Twice the signed area of (a, b, c): > 0 counter-clockwise. */
static double orient(const double *a, const double *b, const double *c)
{
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/* p strictly inside the circumcircle of the counter-clockwise (a, b, c). */
static int in_circle(const double *a, const double *b, const double *c, const double *p)
{
    double ax = a[0] - p[0], ay = a[1] - p[1], bx = b[0] - p[0], by = b[1] - p[1];
    double cx = c[0] - p[0], cy = c[1] - p[1];
    double det = (ax * ax + ay * ay) * (bx * cy - cx * by) -
                 (bx * bx + by * by) * (ax * cy - cx * ay) +
                 (cx * cx + cy * cy) * (ax * by - bx * ay);
    return det > 0;
}

static double dist2(const double *a, const double *b)
{
    double dx = a[0] - b[0], dy = a[1] - b[1];
    return dx * dx + dy * dy;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The smallest angle of a triangle, in degrees. */
static double min_angle(const double *a, const double *b, const double *c)
{
    double la = sqrt(dist2(b, c)), lb = sqrt(dist2(a, c)), lc = sqrt(dist2(a, b));
    double best = 180, ang;
    if (!(la > 0 && lb > 0 && lc > 0))
        return 0;
    ang = acos(fmax(-1, fmin(1, (lb * lb + lc * lc - la * la) / (2 * lb * lc))));
    best = fmin(best, ang);
    ang = acos(fmax(-1, fmin(1, (la * la + lc * lc - lb * lb) / (2 * la * lc))));
    best = fmin(best, ang);
    ang = acos(fmax(-1, fmin(1, (la * la + lb * lb - lc * lc) / (2 * la * lb))));
    best = fmin(best, ang);
    return best * 57.29577951308232;
}

/* Bowyer-Watson over pts[n][2] (points n..n+2 are the enclosing
 * triangle); tri receives the triangles without a corner of it. */
static gelos_status delaunay(const double *pts, size_t n, size_t (*tri)[3], size_t cap,
                             size_t *n_tri, size_t (*edges)[2], uint8_t *bad)
{
    size_t nt = 1, i, k, j;
    tri[0][0] = n;
    tri[0][1] = n + 1;
    tri[0][2] = n + 2;
    for (i = 0; i < n; i++) {
        const double *p = pts + 2 * i;
        size_t ne = 0;
        if (!isfinite(p[0]) || !isfinite(p[1]))
            continue;
        for (k = 0; k < nt; k++) {
            bad[k] = (uint8_t)in_circle(pts + 2 * tri[k][0], pts + 2 * tri[k][1],
                                        pts + 2 * tri[k][2], p);
            if (bad[k])
                for (j = 0; j < 3; j++) {
                    size_t a = tri[k][j], b = tri[k][(j + 1) % 3], q;
                    int shared = 0;
                    /* an edge two bad triangles share is inside the hole */
                    for (q = 0; q < ne; q++)
                        if (edges[q][0] == b && edges[q][1] == a) {
                            edges[q][0] = edges[ne - 1][0];
                            edges[q][1] = edges[ne - 1][1];
                            ne--;
                            shared = 1;
                            break;
                        }
                    if (!shared) {
                        edges[ne][0] = a;
                        edges[ne][1] = b;
                        ne++;
                    }
                }
        }
        for (k = 0, j = 0; k < nt; k++)
            if (!bad[k]) {
                memmove(tri[j], tri[k], sizeof tri[k]);
                j++;
            }
        nt = j;
        if (nt + ne > cap)
            return GELOS_ERR_NUMERIC;
        for (k = 0; k < ne; k++) {
            tri[nt][0] = edges[k][0];
            tri[nt][1] = edges[k][1];
            tri[nt][2] = i;
            nt++;
        }
    }
    for (k = 0, j = 0; k < nt; k++)
        if (tri[k][0] < n && tri[k][1] < n && tri[k][2] < n) {
            memmove(tri[j], tri[k], sizeof tri[k]);
            j++;
        }
    *n_tri = j;
    return GELOS_OK;
}

/* Does triangle k have an edge no other triangle shares? */
static int on_rim(size_t (*tri)[3], size_t nt, size_t k)
{
    size_t j, q, e;
    for (e = 0; e < 3; e++) {
        size_t a = tri[k][e], b = tri[k][(e + 1) % 3];
        int shared = 0;
        for (j = 0; j < nt && !shared; j++) {
            if (j == k)
                continue;
            for (q = 0; q < 3; q++)
                if (tri[j][q] == b && tri[j][(q + 1) % 3] == a)
                    shared = 1;
        }
        if (!shared)
            return 1;
    }
    return 0;
}

static int name_has(const char *name, const char *part)
{
    return name && strstr(name, part) != NULL;
}

/* pts[n + 3][2]: the frontal projection (X-Y) of the n markers xyz[n][3],
 * then, when at least 3 of them are finite, the enclosing triangle, far
 * enough that it never sits on a circumcircle of the points. Returns the
 * number of finite markers. */
static size_t frontal_points(const double *xyz, size_t n, double *pts)
{
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    size_t i, k, n_ok = 0;
    for (i = 0; i < n; i++) {
        pts[2 * i] = xyz[3 * i];
        pts[2 * i + 1] = xyz[3 * i + 1];
        if (!isfinite(xyz[3 * i]) || !isfinite(xyz[3 * i + 1]))
            continue;
        n_ok++;
        for (k = 0; k < 2; k++) {
            lo[k] = fmin(lo[k], pts[2 * i + k]);
            hi[k] = fmax(hi[k], pts[2 * i + k]);
        }
    }
    if (n_ok >= 3) {
        double cx = 0.5 * (lo[0] + hi[0]), cy = 0.5 * (lo[1] + hi[1]);
        double r = 20.0 * fmax(fmax(hi[0] - lo[0], hi[1] - lo[1]), 1.0);
        pts[2 * n] = cx - r;
        pts[2 * n + 1] = cy - r;
        pts[2 * n + 2] = cx + r;
        pts[2 * n + 3] = cy - r;
        pts[2 * n + 4] = cx;
        pts[2 * n + 5] = cy + r;
    }
    return n_ok;
}

/* peel the rim: long-edged (beyond 2.2 x the median edge) or sliver
 * (smallest angle under 12 degrees) triangles on the boundary, until none
 * is left. len[3 nt] is work space; returns the triangles kept. */
static size_t peel_rim(const double *pts, size_t (*tri)[3], size_t nt, double *len)
{
    double med;
    size_t m = 0, i, k;
    int changed = 1;
    for (k = 0; k < nt; k++)
        for (i = 0; i < 3; i++)
            len[m++] = sqrt(dist2(pts + 2 * tri[k][i], pts + 2 * tri[k][(i + 1) % 3]));
    gelos_sort(len, m, sizeof *len, cmp_double);
    med = m ? len[m / 2] : 0;
    while (changed) {
        changed = 0;
        for (k = 0; k < nt; k++) {
            const double *a = pts + 2 * tri[k][0], *b = pts + 2 * tri[k][1],
                         *c = pts + 2 * tri[k][2];
            double longest = sqrt(fmax(dist2(a, b), fmax(dist2(b, c), dist2(a, c))));
            if ((longest > 2.2 * med || min_angle(a, b, c) < 12.0) && on_rim(tri, nt, k)) {
                memmove(tri[k], tri[nt - 1], sizeof tri[k]);
                nt--;
                changed = 1;
                break;
            }
        }
    }
    return nt;
}

/* out->tri and out->part from the nt triangles: each turned counter-
 * clockwise, and the mouth's opening told from skin by the markers'
 * names (NULL: all skin). */
static gelos_status mesh_triangles(const double *pts, size_t (*tri)[3], size_t nt,
                                   const char *const *names, gelos_face_mesh *out)
{
    size_t i, k;
    out->tri = gelos_mallocarray(nt ? nt : 1, sizeof *out->tri);
    out->part = gelos_mallocarray(nt ? nt : 1, 1);
    if (!out->tri || !out->part) {
        gelos_face_mesh_free(out);
        return GELOS_ERR_NOMEM;
    }
    for (k = 0; k < nt; k++) {
        int lips = 1, upper = 0, lower = 0;
        memcpy(out->tri[k], tri[k], sizeof tri[k]);
        if (orient(pts + 2 * tri[k][0], pts + 2 * tri[k][1], pts + 2 * tri[k][2]) < 0) {
            out->tri[k][1] = tri[k][2];
            out->tri[k][2] = tri[k][1];
        }
        /* the mouth's opening: a triangle of lip markers only, joining the
         * upper lip to the lower (names as in gelos's default marker set;
         * other sets get skin there) */
        for (i = 0; i < 3 && names; i++) {
            const char *nm = names[tri[k][i]];
            lips &= name_has(nm, "Lip") || name_has(nm, "MouthCorner");
            upper |= name_has(nm, "Upper") || name_has(nm, "MouthCorner");
            lower |= name_has(nm, "Lower");
        }
        out->part[k] = names && lips && upper && lower ? GELOS_FACE_MOUTH : GELOS_FACE_SKIN;
    }
    out->n_tri = nt;
    return GELOS_OK;
}

/* eyes: EyelidUpper<X> with EyelidLower<X>, at most 4, into out->eyes;
 * out->eye_width from the distance between two eyes (24 mm otherwise). */
static void mesh_eyes(const double *xyz, size_t n, const char *const *names, gelos_face_mesh *out)
{
    size_t i, k;
    for (i = 0; names && i < n && out->n_eyes < 4; i++) {
        const char *u = names[i];
        if (u && strncmp(u, "EyelidUpper", 11) == 0 && isfinite(xyz[3 * i]))
            for (k = 0; k < n; k++) {
                const char *l = names[k];
                if (l && strncmp(l, "EyelidLower", 11) == 0 && strcmp(u + 11, l + 11) == 0 &&
                    isfinite(xyz[3 * k])) {
                    out->eyes[out->n_eyes][0] = i;
                    out->eyes[out->n_eyes][1] = k;
                    out->n_eyes++;
                    break;
                }
            }
    }
    out->eye_width = 24.0;
    if (out->n_eyes == 2) {
        /* an eye is about half as long as the eyes are apart */
        const size_t *a = out->eyes[0], *b = out->eyes[1];
        double dx = 0.5 * (xyz[3 * a[0]] + xyz[3 * a[1]] - xyz[3 * b[0]] - xyz[3 * b[1]]);
        double dy =
            0.5 * (xyz[3 * a[0] + 1] + xyz[3 * a[1] + 1] - xyz[3 * b[0] + 1] - xyz[3 * b[1] + 1]);
        out->eye_width = 0.42 * sqrt(dx * dx + dy * dy);
    }
}

/* The stages: the frontal projection, the triangulation, the rim peeled,
 * the triangles' parts, the eyes. */
gelos_status gelos_face_mesh_build(const double *xyz, size_t n, const char *const *names,
                                   gelos_face_mesh *out)
{
    double *pts = NULL, *len = NULL;
    size_t(*tri)[3] = NULL, (*edges)[2] = NULL, cap, nt = 0;
    uint8_t *bad = NULL;
    gelos_status st = GELOS_ERR_NOMEM;
    memset(out, 0, sizeof *out);
    out->n_markers = n;
    if (n < 3)
        return GELOS_ERR_INVALID;
    cap = 2 * n + 8;
    pts = gelos_mallocarray(n + 3, 2 * sizeof *pts);
    tri = gelos_mallocarray(4 * cap, sizeof *tri);
    edges = gelos_mallocarray(4 * cap, sizeof *edges);
    bad = gelos_mallocarray(4 * cap, 1);
    len = gelos_mallocarray(4 * cap * 3, sizeof *len);
    if (!pts || !tri || !edges || !bad || !len)
        goto done;
    if (frontal_points(xyz, n, pts) < 3) {
        st = GELOS_ERR_INVALID;
        goto done;
    }
    if ((st = delaunay(pts, n, tri, 4 * cap, &nt, edges, bad)) != GELOS_OK)
        goto done;
    nt = peel_rim(pts, tri, nt, len);
    if ((st = mesh_triangles(pts, tri, nt, names, out)) != GELOS_OK)
        goto done;
    mesh_eyes(xyz, n, names, out);
done:
    gelos_free(pts);
    gelos_free(tri);
    gelos_free(edges);
    gelos_free(bad);
    gelos_free(len);
    return st;
}

void gelos_face_mesh_free(gelos_face_mesh *m)
{
    if (!m)
        return;
    gelos_free(m->tri);
    gelos_free(m->part);
    memset(m, 0, sizeof *m);
}

/* ---- drawing -------------------------------------------------------------- */

typedef struct tri_depth {
    double z;
    size_t k;
} tri_depth;

static int cmp_depth(const void *a, const void *b)
{
    double x = ((const tri_depth *)a)->z, y = ((const tri_depth *)b)->z;
    return x < y ? -1 : x > y;
}

/* Camera axes of a view: right, up, towards the viewer. */
static void view_axes(int view, double r[3], double u[3], double v[3])
{
    memset(r, 0, 3 * sizeof *r);
    memset(u, 0, 3 * sizeof *u);
    memset(v, 0, 3 * sizeof *v);
    u[1] = 1;
    if (view == GELOS_VIEW_PROFILE) {
        /* from the subject's left: the face looks to the picture's left */
        r[2] = -1;
        v[0] = 1;
    } else {
        r[0] = 1;
        v[2] = 1;
    }
}

static double dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

void gelos_face_project(int view, const double p[3], const double centre[3], double scale,
                        double ox, double oy, double *px, double *py)
{
    double r[3], u[3], v[3], q[3];
    view_axes(view, r, u, v);
    q[0] = p[0] - centre[0];
    q[1] = p[1] - centre[1];
    q[2] = p[2] - centre[2];
    *px = ox + scale * dot3(q, r);
    *py = oy - scale * dot3(q, u);
}

static gelos_rgb shade(gelos_rgb c, double k)
{
    double r = c.r * k, g = c.g * k, b = c.b * k;
    return gelos_rgb_make((unsigned char)fmin(255, r), (unsigned char)fmin(255, g),
                          (unsigned char)fmin(255, b));
}

/* Eyes: an almond between the eyelid markers, its height their distance,
 * so a blink closes it; the far eye of a profile is hidden by the face. */
static void draw_eyes(gelos_canvas *c, const gelos_face_mesh *m, const double *xyz,
                      const uint8_t *mask, int view, const double centre[3], double scale,
                      double ox, double oy, const double v[3])
{
    double mid[4][3], across[3] = {1, 0, 0}, best = -INFINITY;
    size_t e, k, near = 0;
    for (e = 0; e < m->n_eyes; e++) {
        const size_t *p = m->eyes[e];
        for (k = 0; k < 3; k++)
            mid[e][k] = 0.5 * (xyz[3 * p[0] + k] + xyz[3 * p[1] + k]);
        if (dot3(mid[e], v) > best) {
            best = dot3(mid[e], v);
            near = e;
        }
    }
    if (m->n_eyes == 2) {
        double len;
        for (k = 0; k < 3; k++)
            across[k] = mid[0][k] - mid[1][k];
        len = sqrt(dot3(across, across));
        for (k = 0; k < 3; k++)
            across[k] = len > 0 ? across[k] / len : (double)(k == 0);
    }
    for (e = 0; e < m->n_eyes; e++) {
        const size_t *p = m->eyes[e];
        double cx, cy, ax, ay, ux, uy, lx, ly, tip[3], rx, ry, ang, open;
        if ((mask && (!mask[p[0]] || !mask[p[1]])) || !isfinite(mid[e][0]))
            continue;
        if (view == GELOS_VIEW_PROFILE && e != near)
            continue;
        for (k = 0; k < 3; k++)
            tip[k] = mid[e][k] + 0.5 * m->eye_width * across[k];
        gelos_face_project(view, mid[e], centre, scale, ox, oy, &cx, &cy);
        gelos_face_project(view, tip, centre, scale, ox, oy, &ax, &ay);
        gelos_face_project(view, xyz + 3 * p[0], centre, scale, ox, oy, &ux, &uy);
        gelos_face_project(view, xyz + 3 * p[1], centre, scale, ox, oy, &lx, &ly);
        rx = fmax(hypot(ax - cx, ay - cy), 0.3 * 0.5 * m->eye_width * scale);
        open = hypot(ux - lx, uy - ly);
        ry = fmax(0.5 * open, 0.6);
        ang = atan2(ay - cy, ax - cx) * 57.29577951308232;
        gelos_canvas_ellipse(c, cx, cy, rx, ry, ang, gelos_rgb_make(246, 244, 238), 1);
        if (ry > 1.5)
            gelos_canvas_circle(c, cx, cy, fmin(ry, 0.45 * rx), gelos_rgb_make(70, 50, 40), 1);
        gelos_canvas_ellipse(c, cx, cy, rx, ry, ang, gelos_rgb_make(90, 60, 50), 0);
    }
}

gelos_status gelos_face_draw(gelos_canvas *c, const gelos_face_mesh *m, const double *xyz,
                             const uint8_t *mask, int view, const double centre[3], double scale,
                             double ox, double oy, const gelos_face_style *style)
{
    double r[3], u[3], v[3], light[3];
    tri_depth *order = NULL;
    double *px = NULL;
    size_t k, n = m->n_markers, no = 0, i;
    gelos_face_style def;
    if (!style) {
        gelos_face_style_default(&def);
        style = &def;
    }
    view_axes(view, r, u, v);
    /* the light in camera space: above, a little to the left, in front */
    for (i = 0; i < 3; i++)
        light[i] = -0.35 * r[i] + 0.55 * u[i] + 0.76 * v[i];
    px = gelos_mallocarray(n ? n : 1, 2 * sizeof *px);
    order = gelos_mallocarray(m->n_tri ? m->n_tri : 1, sizeof *order);
    if (!px || !order) {
        gelos_free(px);
        gelos_free(order);
        return GELOS_ERR_NOMEM;
    }
    for (i = 0; i < n; i++) {
        if (mask && !mask[i]) {
            px[2 * i] = px[2 * i + 1] = NAN;
            continue;
        }
        gelos_face_project(view, xyz + 3 * i, centre, scale, ox, oy, px + 2 * i, px + 2 * i + 1);
    }
    for (k = 0; k < m->n_tri; k++) {
        const size_t *t = m->tri[k];
        if (!isfinite(px[2 * t[0]]) || !isfinite(px[2 * t[1]]) || !isfinite(px[2 * t[2]]))
            continue;
        order[no].z =
            (dot3(xyz + 3 * t[0], v) + dot3(xyz + 3 * t[1], v) + dot3(xyz + 3 * t[2], v)) / 3.0;
        order[no].k = k;
        no++;
    }
    gelos_sort(order, no, sizeof *order, cmp_depth);
    if (style->surface)
        for (i = 0; i < no; i++) {
            const size_t *t = m->tri[order[i].k];
            const double *a = xyz + 3 * t[0], *b = xyz + 3 * t[1], *cc = xyz + 3 * t[2];
            double e1[3], e2[3], nrm[3], len, lam, xy[6];
            int q;
            for (q = 0; q < 3; q++) {
                e1[q] = b[q] - a[q];
                e2[q] = cc[q] - a[q];
            }
            nrm[0] = e1[1] * e2[2] - e1[2] * e2[1];
            nrm[1] = e1[2] * e2[0] - e1[0] * e2[2];
            nrm[2] = e1[0] * e2[1] - e1[1] * e2[0];
            len = sqrt(dot3(nrm, nrm));
            lam = len > 0 ? dot3(nrm, light) / len : 0;
            /* seen from either side (a profile shows the far cheek from
             * behind): light the side facing the camera */
            if (len > 0 && dot3(nrm, v) < 0)
                lam = -lam;
            for (q = 0; q < 3; q++) {
                xy[2 * q] = px[2 * t[q]];
                xy[2 * q + 1] = px[2 * t[q] + 1];
            }
            gelos_canvas_triangle(
                c, xy,
                shade(m->part[order[i].k] == GELOS_FACE_MOUTH ? style->mouth : style->skin,
                      0.38 + 0.62 * fmax(0.0, lam)));
        }
    if (style->surface)
        draw_eyes(c, m, xyz, mask, view, centre, scale, ox, oy, v);
    if (style->wireframe)
        for (i = 0; i < no; i++) {
            const size_t *t = m->tri[order[i].k];
            int q;
            for (q = 0; q < 3; q++)
                gelos_canvas_line(c, px[2 * t[q]], px[2 * t[q] + 1], px[2 * t[(q + 1) % 3]],
                                  px[2 * t[(q + 1) % 3] + 1], style->wire, 1);
        }
    if (style->points)
        for (i = 0; i < n; i++)
            gelos_canvas_circle(c, px[2 * i], px[2 * i + 1], style->point_radius, style->point, 1);
    gelos_free(px);
    gelos_free(order);
    return GELOS_OK;
}

void gelos_face_style_default(gelos_face_style *s)
{
    s->surface = 1;
    s->wireframe = 0;
    s->points = 0;
    s->skin = gelos_rgb_make(236, 196, 168);
    s->mouth = gelos_rgb_make(120, 40, 45);
    s->wire = gelos_rgb_make(90, 70, 60);
    s->point = gelos_rgb_make(30, 30, 30);
    s->point_radius = 2.5;
}
