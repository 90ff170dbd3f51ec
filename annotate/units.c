/* Head-oscillation detection, units, full-context labels, questions,
 * dynamic features and scoring. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_annotate.h"
#include "gelos_fullctx.h"

#define MAX_LABEL GELOS_FULLCTX_MAX

void gelos_osc_opts_default(gelos_osc_opts *o)
{
    o->min_period = 0.2;
    o->min_prominence = 0.06;
    o->margin = 0.3;
    o->smooth = 0.05;
    o->refine = 0.08;
}

const char *gelos_head_unit_name(int cls)
{
    return cls == GELOS_HEAD_OSC ? "osc" : "neutral";
}

/* ---- oscillations -------------------------------------------------------------- */

typedef struct cand {
    size_t t;
    double depth; /* prominence */
    double value;
} cand;

static int cmp_cand_value(const void *a, const void *b)
{
    const cand *x = a, *y = b;
    if (x->value != y->value)
        return x->value < y->value ? -1 : 1;
    return x->t < y->t ? -1 : x->t > y->t;
}

static int cmp_size(const void *a, const void *b)
{
    size_t x = *(const size_t *)a, y = *(const size_t *)b;
    return x < y ? -1 : x > y;
}

gelos_status gelos_osc_minima(const double *s, size_t n, double rate, size_t b0, size_t b1,
                              const gelos_osc_opts *o, size_t *minima, size_t max, size_t *n_min)
{
    gelos_osc_opts def;
    size_t w0, w1, len, i, k, half, n_cand = 0, n_keep = 0, min_gap;
    long margin;
    double *y = NULL, *sorted = NULL, range, thr;
    cand *c = NULL;
    size_t *keep = NULL;
    gelos_status st = GELOS_OK;

    *n_min = 0;
    if (!o) {
        gelos_osc_opts_default(&def);
        o = &def;
    }
    if (b0 >= b1 || b1 > n || !(rate > 0))
        return GELOS_ERR_INVALID;
    margin = (long)floor(o->margin * rate + 0.5);
    w0 = b0 > (size_t)margin ? b0 - (size_t)margin : 0;
    w1 = b1 + (size_t)margin < n ? b1 + (size_t)margin : n;
    len = w1 - w0;
    if (len < 3)
        return GELOS_OK;
    y = gelos_mallocarray(len, sizeof *y);
    sorted = gelos_mallocarray(len, sizeof *sorted);
    c = gelos_mallocarray(len, sizeof *c);
    keep = gelos_mallocarray(len, sizeof *keep);
    if (!y || !sorted || !c || !keep) {
        st = GELOS_ERR_NOMEM;
        goto done;
    }
    /* centred moving average over the window (shrinking at its edges) */
    half = (size_t)floor(o->smooth * rate / 2 + 0.5);
    for (i = 0; i < len; i++) {
        size_t a = i > half ? i - half : 0, b = i + half + 1 < len ? i + half + 1 : len;
        double acc = 0;
        for (k = a; k < b; k++)
            acc += s[w0 + k];
        y[i] = acc / (double)(b - a);
    }
    memcpy(sorted, y, len * sizeof *y);
    gelos_sort_doubles(sorted, len);
    range = sorted[(size_t)(0.95 * (double)(len - 1))] - sorted[(size_t)(0.05 * (double)(len - 1))];
    thr = o->min_prominence * range;

    /* candidates: local minima (a plateau counts once, at its middle) and
     * their prominence: the smaller of the rises to the highest points
     * reached on each side before the signal goes lower than the minimum */
    for (i = 1; i + 1 < len; i++) {
        size_t j = i, a;
        double left = y[i], right = y[i];
        if (!(y[i] < y[i - 1]))
            continue;
        while (j + 1 < len && y[j + 1] == y[i])
            j++;
        if (j + 1 >= len || !(y[j + 1] > y[i]))
            continue;
        for (a = i; a-- > 0 && y[a] >= y[i];)
            if (y[a] > left)
                left = y[a];
        for (a = j + 1; a < len && y[a] >= y[i]; a++)
            if (y[a] > right)
                right = y[a];
        c[n_cand].t = (i + j) / 2;
        c[n_cand].value = y[i];
        c[n_cand].depth = (left < right ? left : right) - y[i];
        n_cand++;
        i = j;
    }
    /* deepest first; a minimum within min_period of a kept one is dropped */
    gelos_sort(c, n_cand, sizeof *c, cmp_cand_value);
    min_gap = (size_t)floor(o->min_period * rate + 0.5);
    for (i = 0; i < n_cand; i++) {
        int ok = c[i].depth >= thr && c[i].depth > 0;
        for (k = 0; ok && k < n_keep; k++) {
            size_t dt = keep[k] > c[i].t ? keep[k] - c[i].t : c[i].t - keep[k];
            if (dt < min_gap)
                ok = 0;
        }
        if (ok)
            keep[n_keep++] = c[i].t;
    }
    gelos_sort(keep, n_keep, sizeof *keep, cmp_size);
    for (i = 0; i < n_keep && i < max; i++)
        minima[i] = w0 + keep[i];
    *n_min = n_keep;
done:
    gelos_free(y);
    gelos_free(sorted);
    gelos_free(c);
    gelos_free(keep);
    return st;
}

/* ---- units --------------------------------------------------------------------- */

void gelos_units_init(gelos_units *u)
{
    memset(u, 0, sizeof *u);
}

void gelos_units_free(gelos_units *u)
{
    if (!u)
        return;
    gelos_free(u->u);
    memset(u, 0, sizeof *u);
}

/* Append [start, end) of cls, merging with the previous unit when it is
 * neutral head / the same class and merge is set. */
static gelos_status units_push(gelos_units *u, size_t start, size_t end, int cls, int merge)
{
    if (end <= start)
        return GELOS_OK;
    if (merge && u->n && u->u[u->n - 1].cls == cls && u->u[u->n - 1].end == start) {
        u->u[u->n - 1].end = end;
        return GELOS_OK;
    }
    if (u->n == u->cap) {
        gelos_unit *nu = gelos_grow(u->u, &u->cap, u->cap + 1, sizeof *nu, 16);
        if (!nu)
            return GELOS_ERR_NOMEM;
        u->u = nu;
    }
    u->u[u->n].start = start;
    u->u[u->n].end = end;
    u->u[u->n].cls = cls;
    u->u[u->n].pos = 0;
    u->u[u->n].count = 0;
    u->n++;
    return GELOS_OK;
}

gelos_status gelos_face_units(const uint8_t *cls, size_t n, gelos_units *out)
{
    size_t i, s = 0;
    gelos_status st;
    gelos_units_init(out);
    for (i = 1; i <= n; i++)
        if (i == n || cls[i] != cls[s]) {
            if ((st = units_push(out, s, i, cls[s], 0)) != GELOS_OK) {
                gelos_units_free(out);
                return st;
            }
            s = i;
        }
    return GELOS_OK;
}

void gelos_head_units_number(gelos_units *u)
{
    size_t i = 0;
    while (i < u->n) {
        size_t j = i, k;
        if (u->u[i].cls != GELOS_HEAD_OSC) {
            u->u[i].pos = u->u[i].count = 0;
            i++;
            continue;
        }
        while (j < u->n && u->u[j].cls == GELOS_HEAD_OSC)
            j++;
        for (k = i; k < j; k++) {
            u->u[k].pos = (unsigned)(k - i + 1);
            u->u[k].count = (unsigned)(j - i);
        }
        i = j;
    }
}

void gelos_osc_refine(const double *r, size_t n, size_t window, size_t *minima, size_t n_min)
{
    size_t i, prev = 0;
    for (i = 0; i < n_min; i++) {
        size_t a = minima[i] > window ? minima[i] - window : 0;
        size_t b = minima[i] + window + 1 < n ? minima[i] + window + 1 : n;
        size_t k, best = minima[i];
        if (i && a <= prev)
            a = prev + 1;
        if (i + 1 < n_min && b > minima[i + 1])
            b = minima[i + 1]; /* never past the next boundary */
        for (k = a; k < b; k++)
            if (r[k] < r[best] || (r[k] == r[best] && k < best))
                best = k;
        if (i && best <= prev)
            best = prev + 1;
        minima[i] = best;
        prev = best;
    }
}

gelos_status gelos_head_units(const double *s, const double *refine, size_t n, double rate,
                              const uint8_t *face_cls, const gelos_osc_opts *o, gelos_units *out)
{
    gelos_osc_opts def;
    size_t i = 0, cur = 0, *minima = NULL, cap = 0;
    gelos_status st = GELOS_OK;

    if (!o) {
        gelos_osc_opts_default(&def);
        o = &def;
    }
    gelos_units_init(out);
    while (i < n) {
        size_t j = i, n_min = 0, k;
        if (face_cls[i] != 1) {
            i++;
            continue;
        }
        while (j < n && face_cls[j] == 1)
            j++;
        for (;;) {
            if ((st = gelos_osc_minima(s, n, rate, i, j, o, minima, cap, &n_min)) != GELOS_OK)
                goto fail;
            if (n_min <= cap)
                break;
            gelos_free(minima);
            cap = n_min;
            if (!(minima = gelos_mallocarray(cap, sizeof *minima))) {
                st = GELOS_ERR_NOMEM;
                goto fail;
            }
        }
        if (refine)
            gelos_osc_refine(refine, n, (size_t)floor(o->refine * rate + 0.5), minima, n_min);
        /* boundaries before the end of the previous laugh's units are dropped */
        for (k = 0; k + 1 < n_min; k++) {
            if (minima[k] < cur)
                continue;
            if ((st = units_push(out, cur, minima[k], GELOS_HEAD_NEUTRAL, 1)) != GELOS_OK ||
                (st = units_push(out, minima[k], minima[k + 1], GELOS_HEAD_OSC, 0)) != GELOS_OK)
                goto fail;
            cur = minima[k + 1];
        }
        i = j;
    }
    if ((st = units_push(out, cur, n, GELOS_HEAD_NEUTRAL, 1)) != GELOS_OK)
        goto fail;
    gelos_head_units_number(out);
    gelos_free(minima);
    return GELOS_OK;
fail:
    gelos_free(minima);
    gelos_units_free(out);
    return st;
}

static size_t to_frame(long long t, double rate)
{
    double f = (double)t * rate / (double)GELOS_HTK_UNITS_PER_SECOND;
    return f <= 0 ? 0 : (size_t)floor(f + 0.5);
}

gelos_status gelos_units_from_lab(const gelos_htk_lab *lab, int head, double rate, size_t n_frames,
                                  gelos_units *out, gelos_diag *d)
{
    size_t i, prev_end = 0;
    gelos_status st;
    gelos_units_init(out);
    for (i = 0; i < lab->n; i++) {
        const gelos_htk_seg *sg = &lab->segs[i];
        const char *l = sg->label;
        int cls;
        size_t a, b;
        if (head)
            cls = strcmp(l, "osc") == 0       ? GELOS_HEAD_OSC
                  : strcmp(l, "neutral") == 0 ? GELOS_HEAD_NEUTRAL
                                              : -1;
        else
            cls = strcmp(l, "A") == 0 ? 0 : strcmp(l, "B") == 0 ? 1 : strcmp(l, "C") == 0 ? 2 : -1;
        if (cls < 0) {
            gelos_units_free(out);
            return gelos_diag_set(d, GELOS_ERR_FORMAT, NULL, 0, 0, -1,
                                  "segment %zu: label \"%s\" is not one of %s", i + 1, l,
                                  head ? "neutral, osc" : "A, B, C");
        }
        if (sg->start < 0) {
            gelos_units_free(out);
            return gelos_diag_set(d, GELOS_ERR_FORMAT, NULL, 0, 0, -1,
                                  "segment %zu (\"%s\") has no times", i + 1, l);
        }
        a = to_frame(sg->start, rate);
        b = to_frame(sg->end, rate);
        if (i == 0)
            a = 0;
        if (a < prev_end)
            a = prev_end;
        if (a > prev_end) /* a gap: the previous unit stretches over it */
            a = prev_end;
        if (i + 1 == lab->n || b > n_frames)
            b = n_frames;
        if ((st = units_push(out, a, b, cls, head && cls == GELOS_HEAD_NEUTRAL)) != GELOS_OK) {
            gelos_units_free(out);
            return gelos_diag_set(d, st, NULL, 0, 0, -1, "out of memory");
        }
        if (b > prev_end)
            prev_end = b;
    }
    if (head)
        gelos_head_units_number(out);
    return GELOS_OK;
}

/* ---- labels -------------------------------------------------------------------- */

size_t gelos_face_full_label(const gelos_units *u, size_t i, char *buf, size_t size)
{
    return gelos_fullctx_face(i ? u->u[i - 1].cls : GELOS_CTX_NONE, u->u[i].cls,
                              i + 1 < u->n ? u->u[i + 1].cls : GELOS_CTX_NONE, buf, size);
}

size_t gelos_head_full_label(const gelos_units *u, size_t i, char *buf, size_t size)
{
    int ctx[5];
    long k;
    for (k = 0; k < 5; k++) {
        long j = (long)i + k - 2;
        ctx[k] = j < 0 || (size_t)j >= u->n      ? GELOS_CTX_NONE
                 : u->u[j].cls == GELOS_HEAD_OSC ? GELOS_HEAD_OSC
                                                 : GELOS_HEAD_NEUTRAL;
    }
    return gelos_fullctx_head(ctx, u->u[i].pos, u->u[i].count, buf, size);
}

static long long to_htk(size_t frame, double rate)
{
    return (long long)floor((double)frame * (double)GELOS_HTK_UNITS_PER_SECOND / rate + 0.5);
}

gelos_status gelos_units_to_lab(const gelos_units *u, int head, int full, double rate,
                                gelos_htk_lab *lab)
{
    size_t i;
    char buf[MAX_LABEL];
    gelos_status st;
    gelos_htk_lab_init(lab);
    for (i = 0; i < u->n; i++) {
        const char *l;
        if (full) {
            size_t len = head ? gelos_head_full_label(u, i, buf, sizeof buf)
                              : gelos_face_full_label(u, i, buf, sizeof buf);
            if (len >= sizeof buf) {
                gelos_htk_lab_free(lab);
                return GELOS_ERR_RANGE;
            }
            l = buf;
        } else {
            l = head ? gelos_head_unit_name(u->u[i].cls) : gelos_face_class_name(u->u[i].cls);
        }
        if ((st = gelos_htk_lab_add(lab, to_htk(u->u[i].start, rate), to_htk(u->u[i].end, rate),
                                    l)) != GELOS_OK) {
            gelos_htk_lab_free(lab);
            return st;
        }
    }
    return GELOS_OK;
}

/* ---- questions ----------------------------------------------------------------- */

static gelos_status q1(gelos_hts_qset *qs, const char *name, const char *pat)
{
    return gelos_hts_qset_add(qs, name, &pat, 1);
}

gelos_status gelos_face_questions(gelos_hts_qset *qs)
{
    static const char *const cls[] = {"A", "B", "C", "x"};
    size_t i;
    char name[64], pat[64];
    gelos_status st;
    for (i = 0; i < 4; i++) {
        snprintf(name, sizeof name, "L-%s", cls[i]);
        snprintf(pat, sizeof pat, "%s-*", cls[i]);
        if ((st = q1(qs, name, pat)) != GELOS_OK)
            return st;
        if (i < 3) {
            snprintf(name, sizeof name, "C-%s", cls[i]);
            snprintf(pat, sizeof pat, "*-%s+*", cls[i]);
            if ((st = q1(qs, name, pat)) != GELOS_OK)
                return st;
        }
        snprintf(name, sizeof name, "R-%s", cls[i]);
        snprintf(pat, sizeof pat, "*+%s", cls[i]);
        if ((st = q1(qs, name, pat)) != GELOS_OK)
            return st;
    }
    {
        /* neutral-like neighbours, whatever their flavour */
        const char *l[] = {"A-*", "C-*"}, *r[] = {"*+A", "*+C"};
        if ((st = gelos_hts_qset_add(qs, "L-Neutral", l, 2)) != GELOS_OK ||
            (st = gelos_hts_qset_add(qs, "R-Neutral", r, 2)) != GELOS_OK)
            return st;
    }
    return GELOS_OK;
}

gelos_status gelos_head_questions(unsigned max_pos, gelos_hts_qset *qs)
{
    static const char *const units[] = {"neutral", "osc", "x"};
    /* the pattern of context k is before[k] unit after[k] */
    static const char *const before[5] = {"", "*^", "*-", "*+", "*="};
    static const char *const after[5] = {"^*", "-*", "+*", "=*", "@*"};
    static const char *const pre[5] = {"LL", "L", "C", "R", "RR"};
    char name[64], pat[64];
    char **pats = NULL;
    size_t i, k;
    gelos_status st = GELOS_OK;

    for (k = 0; k < 5; k++)
        for (i = 0; i < 3; i++) {
            if (k == 2 && i == 2)
                continue;
            snprintf(name, sizeof name, "%s-%s", pre[k], units[i]);
            snprintf(pat, sizeof pat, "%s%s%s", before[k], units[i], after[k]);
            if ((st = q1(qs, name, pat)) != GELOS_OK)
                return st;
        }
    if (max_pos < 5)
        max_pos = 5;
    if (!(pats = gelos_calloc(max_pos, sizeof *pats)))
        return GELOS_ERR_NOMEM;
    for (k = 1; k <= max_pos; k++) {
        if (!(pats[k - 1] = gelos_asprintf("*@%zu_*", k))) {
            st = GELOS_ERR_NOMEM;
            goto done;
        }
        snprintf(name, sizeof name, "Pos==%zu", k);
        if ((st = gelos_hts_qset_add(qs, name, (const char *const *)&pats[k - 1], 1)) != GELOS_OK)
            goto done;
        if (k > 1) {
            snprintf(name, sizeof name, "Pos<=%zu", k);
            if ((st = gelos_hts_qset_add(qs, name, (const char *const *)pats, k)) != GELOS_OK)
                goto done;
        }
    }
    if ((st = q1(qs, "Pos==x", "*@x_*")) != GELOS_OK)
        goto done;
    for (k = 1; k <= 5; k++) {
        gelos_free(pats[k - 1]);
        if (!(pats[k - 1] = gelos_asprintf("*_%zu", k))) {
            st = GELOS_ERR_NOMEM;
            goto done;
        }
        snprintf(name, sizeof name, k == 5 ? "Num>=%zu" : "Num==%zu", k);
        if ((st = gelos_hts_qset_add(qs, name, (const char *const *)&pats[k - 1], 1)) != GELOS_OK)
            goto done;
        if (k > 1 && k < 5) {
            snprintf(name, sizeof name, "Num<=%zu", k);
            if ((st = gelos_hts_qset_add(qs, name, (const char *const *)pats, k)) != GELOS_OK)
                goto done;
        }
    }
    st = q1(qs, "Num==x", "*_x");
done:
    for (k = 0; k < max_pos; k++)
        gelos_free(pats[k]);
    gelos_free(pats);
    return st;
}

/* ---- features ------------------------------------------------------------------ */

void gelos_dynamic_features(const double *x, size_t n, size_t dim, float *out)
{
    size_t t, j;
    for (t = 0; t < n; t++) {
        size_t tp = t ? t - 1 : 0, tn = t + 1 < n ? t + 1 : n - 1;
        float *o = out + t * 3 * dim;
        for (j = 0; j < dim; j++) {
            /* from the float32 statics as stored, as a reader of the .cmp would */
            double prev = (float)x[tp * dim + j], cur = (float)x[t * dim + j],
                   next = (float)x[tn * dim + j];
            o[j] = (float)cur;
            o[dim + j] = (float)(-0.5 * prev + 0.5 * next);
            o[2 * dim + j] = (float)(prev - 2.0 * cur + next);
        }
    }
}

/* ---- scoring ------------------------------------------------------------------- */

/* Boundaries of osc units (sorted, unique) into a fresh array. */
static gelos_status osc_bounds(const gelos_units *u, size_t **out, size_t *n)
{
    size_t i, k = 0;
    size_t *b = gelos_mallocarray(2 * u->n + 1, sizeof *b);
    if (!b)
        return GELOS_ERR_NOMEM;
    for (i = 0; i < u->n; i++)
        if (u->u[i].cls == GELOS_HEAD_OSC) {
            if (!k || b[k - 1] != u->u[i].start)
                b[k++] = u->u[i].start;
            b[k++] = u->u[i].end;
        }
    *out = b;
    *n = k;
    return GELOS_OK;
}

typedef struct pair {
    size_t dist, a, b;
} pair;

static int cmp_pair(const void *x, const void *y)
{
    const pair *p = x, *q = y;
    if (p->dist != q->dist)
        return p->dist < q->dist ? -1 : 1;
    if (p->a != q->a)
        return p->a < q->a ? -1 : 1;
    return p->b < q->b ? -1 : p->b > q->b;
}

gelos_status gelos_osc_score_take(const gelos_units *found, const gelos_units *true_head,
                                  const gelos_units *true_face, double rate, size_t tol,
                                  double margin, gelos_osc_score *acc)
{
    size_t *fb = NULL, *tb = NULL, nf = 0, nt = 0, i, k, np = 0, match = 0;
    pair *pairs = NULL;
    unsigned char *uf = NULL, *ut = NULL;
    size_t mg = (size_t)floor(margin * rate + 0.5);
    gelos_status st;

    if ((st = osc_bounds(found, &fb, &nf)) != GELOS_OK ||
        (st = osc_bounds(true_head, &tb, &nt)) != GELOS_OK)
        goto done;
    pairs = gelos_mallocarray(nf * (2 * tol + 1) + 1, sizeof *pairs);
    uf = gelos_calloc(nf + 1, 1);
    ut = gelos_calloc(nt + 1, 1);
    if (!pairs || !uf || !ut) {
        st = GELOS_ERR_NOMEM;
        goto done;
    }
    for (i = 0; i < nf; i++)
        for (k = 0; k < nt; k++) {
            size_t dd = fb[i] > tb[k] ? fb[i] - tb[k] : tb[k] - fb[i];
            if (dd <= tol) {
                pairs[np].dist = dd;
                pairs[np].a = i;
                pairs[np].b = k;
                np++;
            }
        }
    gelos_sort(pairs, np, sizeof *pairs, cmp_pair);
    for (i = 0; i < np; i++)
        if (!uf[pairs[i].a] && !ut[pairs[i].b]) {
            uf[pairs[i].a] = ut[pairs[i].b] = 1;
            match++;
        }
    acc->n_found += nf;
    acc->n_true += nt;
    acc->n_match += match;
    acc->n_takes++;
    for (i = 0; i < true_face->n; i++) {
        const gelos_unit *l = &true_face->u[i];
        size_t a = l->start > mg ? l->start - mg : 0, b = l->end + mg, cf = 0, ct = 0;
        if (l->cls != 1)
            continue;
        for (k = 0; k < found->n; k++) {
            size_t mid = (found->u[k].start + found->u[k].end) / 2;
            if (found->u[k].cls == GELOS_HEAD_OSC && mid >= a && mid < b)
                cf++;
        }
        for (k = 0; k < true_head->n; k++) {
            size_t mid = (true_head->u[k].start + true_head->u[k].end) / 2;
            if (true_head->u[k].cls == GELOS_HEAD_OSC && mid >= a && mid < b)
                ct++;
        }
        acc->n_laughs++;
        acc->n_count_exact += cf == ct;
        acc->table_found[cf < 5 ? cf : 5]++;
        acc->table_true[ct < 5 ? ct : 5]++;
    }
done:
    gelos_free(fb);
    gelos_free(tb);
    gelos_free(pairs);
    gelos_free(uf);
    gelos_free(ut);
    return st;
}

void gelos_osc_score_finish(gelos_osc_score *acc)
{
    acc->precision = acc->n_found ? (double)acc->n_match / (double)acc->n_found : 1.0;
    acc->recall = acc->n_true ? (double)acc->n_match / (double)acc->n_true : 1.0;
    acc->f1 = acc->precision + acc->recall > 0
                  ? 2 * acc->precision * acc->recall / (acc->precision + acc->recall)
                  : 0;
    acc->count_exact_rate =
        acc->n_laughs ? (double)acc->n_count_exact / (double)acc->n_laughs : 1.0;
}
