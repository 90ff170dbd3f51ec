/* Gap-filling benchmark: samples removed from complete stretches of data,
 * filled by each method, compared with what was removed.
 *
 * Data: the clean trajectories of a synthetic corpus (truth/<utt>.clean.c3d,
 * face markers taken to the head frame with the avlasyn33 set) and the
 * complete stretches (every face marker present, at least 300 frames) of
 * the NaturalPoint facial capture s29_Facial-Sing.c3d (arena-facial set,
 * head frame). Buckets: gap length 10/25/50/100/200 frames x 1/3/5/10
 * markers missing together x random markers / one facial region (a marker
 * and its nearest neighbours) x interior / edge (the stretch cropped so the
 * gap starts or ends it); `--sets` seeded gap sets per bucket.
 *
 * Methods: linear, cubic spline (gelos's not-a-knot spline through 10
 * samples each side; edges hold the nearest sample, as both do), the PCA
 * method of Gløersen & Federolf (2016, strategy R1, implemented here), the
 * FLANN donor fill alone, and gelos's fill (GELOS_FILL_AUTO).
 *
 * Gløersen & Federolf weight each marker by exp(-d^2 / (2 sigma^2)), d its
 * distance to the nearest marker with a gap, sigma = 200 mm for full-body
 * marker sets (median inter-marker distance about 570 mm); here sigma is
 * the same share, 0.35, of the face set's median inter-marker distance.
 *
 * usage: bench_fill [--synth DIR] [--real FILE] [--sets N] [--seed N]
 *                   [--takes N] [--out FILE] [--quick]
 */
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gelos_c3d.h"
#include "gelos_clean.h"
#include "gelos_headpose.h"
#include "gelos_markerset.h"
#include "gelos_synth.h"

#define N_LEN 5
#define N_NM 4
#define N_METHOD 5
static const size_t lens[N_LEN] = {10, 25, 50, 100, 200};
static const size_t nms[N_NM] = {1, 3, 5, 10};
static const char *const method_names[N_METHOD] = {"linear", "cubic", "PCA-GF", "donor", "gelos"};

/* ---- random numbers ------------------------------------------------------------ */

static gelos_clean_opts gopts;
static int diag_model = 0;

static uint64_t rs;
static uint64_t rnext(void)
{
    uint64_t z = (rs += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
static size_t rbelow(size_t n)
{
    return n ? (size_t)(rnext() % n) : 0;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- data ---------------------------------------------------------------------- */

typedef struct stretch {
    gelos_take t; /* complete: every face marker present */
} stretch;

typedef struct dataset {
    const char *name;
    size_t n;
    stretch *s;
    size_t n_markers;
    double *mean_face; /* [n_markers][3] */
} dataset;

static int sub_take(const gelos_take *src, size_t f0, size_t f1, gelos_take *dst)
{
    size_t f, m;
    if (gelos_take_alloc(dst, f1 - f0, src->n_markers, 0) != GELOS_OK)
        return -1;
    dst->rate = src->rate;
    dst->coords = src->coords;
    gelos_take_set_str(&dst->name, src->name);
    for (m = 0; m < src->n_markers; m++)
        gelos_take_set_marker_name(dst, m, src->marker_names[m]);
    for (f = f0; f < f1; f++)
        for (m = 0; m < src->n_markers; m++)
            if (src->mask[f * src->n_markers + m])
                gelos_take_set_sample(dst, f - f0, m, gelos_take_xyz(src, f, m),
                                      GELOS_SAMPLE_OBSERVED);
    return 0;
}

/* Complete runs of at least min_len frames of a canonical take. */
static int add_stretches(dataset *ds, const gelos_take *c, size_t min_len)
{
    size_t f = 0, m;
    while (f < c->n_frames) {
        size_t f0;
        int ok = 1;
        for (m = 0; m < c->n_markers && ok; m++)
            ok = c->mask[f * c->n_markers + m];
        if (!ok) {
            f++;
            continue;
        }
        f0 = f;
        while (f < c->n_frames) {
            ok = 1;
            for (m = 0; m < c->n_markers && ok; m++)
                ok = c->mask[f * c->n_markers + m];
            if (!ok)
                break;
            f++;
        }
        if (f - f0 >= min_len) {
            stretch *ns = realloc(ds->s, (ds->n + 1) * sizeof *ns);
            if (!ns)
                return -1;
            ds->s = ns;
            memset(&ds->s[ds->n], 0, sizeof ds->s[0]);
            if (sub_take(c, f0, f, &ds->s[ds->n].t))
                return -1;
            ds->n++;
        }
    }
    return 0;
}

static int load_canonical(const char *path, const char *set, gelos_take *out)
{
    gelos_take raw;
    gelos_markerset ms;
    gelos_diag d;
    char buf[2048];
    int r = 0;
    gelos_diag_init(&d);
    memset(&raw, 0, sizeof raw);
    memset(&ms, 0, sizeof ms);
    if (gelos_c3d_load_take(path, &raw, &d) != GELOS_OK ||
        gelos_markerset_load(set, &ms, &d) != GELOS_OK ||
        gelos_ingest_canonical(&ms, &raw, out, NULL, &d) != GELOS_OK) {
        gelos_diag_format(&d, buf, sizeof buf);
        fprintf(stderr, "bench_fill: %s: %s\n", path, buf);
        r = -1;
    }
    gelos_take_free(&raw);
    gelos_markerset_free(&ms);
    return r;
}

static void finish_dataset(dataset *ds)
{
    size_t i, f, m, k, n = 0;
    ds->n_markers = ds->n ? ds->s[0].t.n_markers : 0;
    ds->mean_face = calloc(ds->n_markers * 3 + 1, sizeof *ds->mean_face);
    for (i = 0; i < ds->n; i++)
        for (f = 0; f < ds->s[i].t.n_frames; f++, n++)
            for (m = 0; m < ds->n_markers; m++)
                for (k = 0; k < 3; k++)
                    ds->mean_face[m * 3 + k] += gelos_take_xyz(&ds->s[i].t, f, m)[k];
    for (m = 0; n && m < ds->n_markers * 3; m++)
        ds->mean_face[m] /= (double)n;
}

/* ---- Gløersen & Federolf (2016), strategy R1 ------------------------------------ */

/* Eigenvectors (columns, descending) and sqrt eigenvalues of Y'Y, Y = X/sqrt(n-1). */
static int pca_cols(const double *x, size_t n, size_t p, double *vec, double *sqrt_ev)
{
    double *c = calloc(p * p, sizeof *c), *ev = malloc(p * sizeof *ev),
           *v = malloc(p * p * sizeof *v);
    lapack_int *sup = malloc(2 * p * sizeof *sup), nf = 0;
    size_t i, a, b;
    int r = 0;
    if (!c || !ev || !v || !sup)
        r = -1;
    for (i = 0; !r && i < n; i++)
        for (a = 0; a < p; a++)
            for (b = 0; b <= a; b++)
                c[a * p + b] += x[i * p + a] * x[i * p + b];
    for (a = 0; !r && a < p; a++)
        for (b = 0; b <= a; b++)
            c[b * p + a] = c[a * p + b] = c[a * p + b] / (double)(n - 1);
    if (!r && LAPACKE_dsyevr(LAPACK_ROW_MAJOR, 'V', 'A', 'L', (lapack_int)p, c, (lapack_int)p, 0, 0,
                             0, 0, 0.0, &nf, ev, v, (lapack_int)p, sup) != 0)
        r = -1;
    for (a = 0; !r && a < p; a++) {
        sqrt_ev[a] = ev[p - 1 - a] > 0 ? sqrt(ev[p - 1 - a]) : 0;
        for (b = 0; b < p; b++)
            vec[b * p + a] = v[b * p + (p - 1 - a)];
    }
    free(c);
    free(ev);
    free(v);
    free(sup);
    return r;
}

static size_t n_keep(const double *sev, size_t p, double frac)
{
    double tot = 0, cum = 0;
    size_t i;
    for (i = 0; i < p; i++)
        tot += sev[i];
    for (i = 0; i < p; i++) {
        cum += sev[i];
        if (cum >= frac * tot)
            return i + 1;
    }
    return p;
}

static int fill_gf(gelos_take *t, double sigma)
{
    size_t F = t->n_frames, M = t->n_markers, P = 3 * M, f, m, k, a, b, n_ng = 0, kk;
    double *B = malloc(F * P * sizeof *B), *mt = calloc(F * 3, sizeof *mt),
           *w = malloc(M * sizeof *w);
    uint8_t *gapm = calloc(M, 1), *rowok = malloc(F);
    double *Nn, *Nz, *mN, *mZ, *sd, *Vn, *Vz, *sn, *sz, *T, *tmp1, *tmp2;
    int r = 0;
    for (m = 0; m < M; m++)
        for (f = 0; f < F; f++)
            if (!t->mask[f * M + m])
                gapm[m] = 1;
    /* mean trajectory of the markers without gaps */
    for (f = 0; f < F; f++) {
        size_t n = 0;
        for (m = 0; m < M; m++)
            if (!gapm[m]) {
                for (k = 0; k < 3; k++)
                    mt[f * 3 + k] += gelos_take_xyz(t, f, m)[k];
                n++;
            }
        for (k = 0; k < 3 && n; k++)
            mt[f * 3 + k] /= (double)n;
    }
    for (f = 0; f < F; f++) {
        rowok[f] = 1;
        for (m = 0; m < M; m++)
            for (k = 0; k < 3; k++) {
                double v = gelos_take_xyz(t, f, m)[k];
                B[f * P + m * 3 + k] = t->mask[f * M + m] ? v - mt[f * 3 + k] : NAN;
                if (!t->mask[f * M + m])
                    rowok[f] = 0;
            }
        n_ng += rowok[f];
    }
    /* weights: distance to the nearest marker with a gap, mean over frames */
    for (m = 0; m < M; m++) {
        double best = HUGE_VAL;
        if (gapm[m]) {
            w[m] = 0.02;
            continue;
        }
        for (a = 0; a < M; a++) {
            double s = 0;
            size_t n = 0;
            if (!gapm[a])
                continue;
            for (f = 0; f < F; f++)
                if (t->mask[f * M + a]) {
                    double e = 0;
                    for (k = 0; k < 3; k++) {
                        double v = B[f * P + m * 3 + k] - B[f * P + a * 3 + k];
                        e += v * v;
                    }
                    s += sqrt(e);
                    n++;
                }
            if (n && s / (double)n < best)
                best = s / (double)n;
        }
        w[m] = exp(-best * best / (2 * sigma * sigma));
    }
    Nn = malloc(n_ng * P * sizeof *Nn);
    Nz = malloc(n_ng * P * sizeof *Nz);
    mN = calloc(P, sizeof *mN);
    mZ = calloc(P, sizeof *mZ);
    sd = calloc(P, sizeof *sd);
    Vn = malloc(P * P * sizeof *Vn);
    Vz = malloc(P * P * sizeof *Vz);
    sn = malloc(P * sizeof *sn);
    sz = malloc(P * sizeof *sz);
    T = malloc(P * P * sizeof *T);
    tmp1 = malloc(P * sizeof *tmp1);
    tmp2 = malloc(P * sizeof *tmp2);
    for (f = 0, a = 0; f < F; f++)
        if (rowok[f]) {
            for (b = 0; b < P; b++) {
                Nn[a * P + b] = B[f * P + b];
                Nz[a * P + b] = gapm[b / 3] ? 0 : B[f * P + b];
                mN[b] += Nn[a * P + b];
                mZ[b] += Nz[a * P + b];
            }
            a++;
        }
    if (n_ng < 3) {
        r = -1;
        goto done;
    }
    for (b = 0; b < P; b++) {
        mN[b] /= (double)n_ng;
        mZ[b] /= (double)n_ng;
    }
    for (a = 0; a < n_ng; a++)
        for (b = 0; b < P; b++)
            sd[b] += (Nn[a * P + b] - mN[b]) * (Nn[a * P + b] - mN[b]);
    for (b = 0; b < P; b++) {
        sd[b] = sqrt(sd[b] / (double)n_ng);
        if (sd[b] == 0)
            sd[b] = 1;
    }
    for (a = 0; a < n_ng; a++)
        for (b = 0; b < P; b++) {
            Nn[a * P + b] = (Nn[a * P + b] - mN[b]) / sd[b] * w[b / 3];
            Nz[a * P + b] = (Nz[a * P + b] - mZ[b]) / sd[b] * w[b / 3];
        }
    if (pca_cols(Nn, n_ng, P, Vn, sn) || pca_cols(Nz, n_ng, P, Vz, sz)) {
        r = -1;
        goto done;
    }
    kk = n_keep(sn, P, 0.99);
    if (n_keep(sz, P, 0.99) > kk)
        kk = n_keep(sz, P, 0.99);
    /* T = Vn' Vz (kk x kk) */
    for (a = 0; a < kk; a++)
        for (b = 0; b < kk; b++) {
            double s = 0;
            for (k = 0; k < P; k++)
                s += Vn[k * P + a] * Vz[k * P + b];
            T[a * kk + b] = s;
        }
    /* R = Mz Vz T Vn', row by row */
    for (f = 0; f < F; f++) {
        double row[3 * 256];
        if (rowok[f] || P > 3 * 256)
            continue;
        for (b = 0; b < P; b++)
            row[b] = ((gapm[b / 3] ? 0 : B[f * P + b]) - mZ[b]) / sd[b] * w[b / 3];
        for (a = 0; a < kk; a++) {
            double s = 0;
            for (b = 0; b < P; b++)
                s += row[b] * Vz[b * P + a];
            tmp1[a] = s;
        }
        for (a = 0; a < kk; a++) {
            double s = 0;
            for (b = 0; b < kk; b++)
                s += tmp1[b] * T[a * kk + b];
            tmp2[a] = s;
        }
        for (m = 0; m < M; m++) {
            double p[3];
            if (t->mask[f * M + m])
                continue;
            for (k = 0; k < 3; k++) {
                size_t col = m * 3 + k;
                double s = 0;
                for (a = 0; a < kk; a++)
                    s += tmp2[a] * Vn[col * P + a];
                p[k] = s * sd[col] / w[m] + mN[col] + mt[f * 3 + k];
            }
            gelos_take_set_sample(t, f, m, p, GELOS_SAMPLE_FILLED);
        }
    }
done:
    free(B);
    free(mt);
    free(w);
    free(gapm);
    free(rowok);
    free(Nn);
    free(Nz);
    free(mN);
    free(mZ);
    free(sd);
    free(Vn);
    free(Vz);
    free(sn);
    free(sz);
    free(T);
    free(tmp1);
    free(tmp2);
    return r;
}

/* ---- the benchmark -------------------------------------------------------------- */

typedef struct acc {
    double se;    /* sum of squared errors (mm^2, 3D) */
    size_t n;     /* samples */
    double *errs; /* all sample errors, for P95 */
    size_t cap;
    double emax;
    double vj; /* sum of velocity jumps at borders, mm/s */
    size_t nvj;
    double seconds;
    size_t fails;
    size_t diverged; /* sets left out: an error beyond DIVERGED_MM */
} acc;

/* A face marker never moves 100 mm from where it truly is within a gap;
 * a fill that puts one there has diverged (PCA-GF did on some 200-frame
 * sets, up to 2.2 m off): the set counts as a failure of the method, and
 * its errors are left out of the method's RMSE and median. */
#define DIVERGED_MM 100.0

static void acc_add(acc *a, double e)
{
    if (a->n == a->cap) {
        a->cap = a->cap ? 2 * a->cap : 1024;
        a->errs = realloc(a->errs, a->cap * sizeof *a->errs);
    }
    a->errs[a->n++] = e;
    a->se += e * e;
    if (e > a->emax)
        a->emax = e;
}

static int cmp_d(const void *x, const void *y)
{
    double a = *(const double *)x, b = *(const double *)y;
    return a < b ? -1 : (a > b ? 1 : 0);
}

static double p95(acc *a)
{
    if (!a->n)
        return NAN;
    qsort(a->errs, a->n, sizeof *a->errs, cmp_d);
    return a->errs[(size_t)(0.95 * (double)(a->n - 1))];
}

static double dist3(const double *a, const double *b)
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                (a[2] - b[2]) * (a[2] - b[2]));
}

static double median_pair_distance(const dataset *ds)
{
    size_t M = ds->n_markers, a, b, n = 0;
    double *v = malloc(M * M * sizeof *v), med;
    for (a = 0; a < M; a++)
        for (b = a + 1; b < M; b++)
            v[n++] = dist3(ds->mean_face + a * 3, ds->mean_face + b * 3);
    qsort(v, n, sizeof *v, cmp_d);
    med = n ? v[n / 2] : 1.0;
    free(v);
    return med;
}

static void pick_markers(const dataset *ds, size_t nm, int region, size_t *out)
{
    size_t M = ds->n_markers, i, j;
    if (!region) {
        for (i = 0; i < nm; i++) {
            size_t c;
            int dup;
            do {
                c = rbelow(M);
                dup = 0;
                for (j = 0; j < i; j++)
                    dup |= out[j] == c;
            } while (dup);
            out[i] = c;
        }
        return;
    }
    {
        size_t seed = rbelow(M);
        double *dd = malloc(M * sizeof *dd);
        for (j = 0; j < M; j++)
            dd[j] = dist3(ds->mean_face + seed * 3, ds->mean_face + j * 3);
        for (i = 0; i < nm; i++) {
            size_t best = 0;
            for (j = 1; j < M; j++)
                if (dd[j] < dd[best])
                    best = j;
            out[i] = best;
            dd[best] = HUGE_VAL;
        }
        free(dd);
    }
}

static void run_dataset(dataset *ds, size_t sets, FILE *out,
                        acc results[N_LEN][N_NM][2][2][N_METHOD])
{
    size_t li, ni, sel, pos, set, me;
    double sigma = 0.35 * median_pair_distance(ds);
    for (li = 0; li < N_LEN; li++)
        for (ni = 0; ni < N_NM; ni++)
            for (sel = 0; sel < 2; sel++)
                for (pos = 0; pos < 2; pos++)
                    for (set = 0; set < sets; set++) {
                        size_t len = lens[li], nm = nms[ni], mk[16], si = 0, tries = 0, g0, f0, f1,
                               i, f;
                        const gelos_take *full;
                        gelos_take base;
                        /* a stretch long enough: the gap plus 100 frames of context */
                        do {
                            si = rbelow(ds->n);
                            tries++;
                        } while (ds->s[si].t.n_frames < len + 100 && tries < 1000);
                        full = &ds->s[si].t;
                        if (full->n_frames < len + 100)
                            continue;
                        pick_markers(ds, nm, (int)sel, mk);
                        if (pos == 0) {
                            g0 = 10 + rbelow(full->n_frames - len - 20);
                            f0 = 0;
                            f1 = full->n_frames;
                        } else if (set % 2 == 0) {
                            g0 = rbelow(full->n_frames - len - 100);
                            f0 = g0;
                            f1 = full->n_frames;
                        } else {
                            g0 = 100 + rbelow(full->n_frames - len - 100 + 1);
                            f0 = 0;
                            f1 = g0 + len;
                        }
                        memset(&base, 0, sizeof base);
                        sub_take(full, f0, f1, &base);
                        g0 -= f0;
                        for (i = 0; i < nm; i++)
                            for (f = g0; f < g0 + len; f++)
                                gelos_take_clear_sample(&base, f, mk[i]);
                        for (me = 0; me < N_METHOD; me++) {
                            gelos_take t;
                            gelos_diag d;
                            gelos_status st = GELOS_OK;
                            gelos_fill_stats fsx;
                            acc *a = &results[li][ni][sel][pos][me];
                            double t0;
                            gelos_take_copy(&t, &base);
                            gelos_diag_init(&d);
                            t0 = now_s();
                            switch (me) {
                            case 0:
                                st = gelos_fill_take(&t, NULL, GELOS_FILL_LINEAR, NULL, NULL, &d);
                                break;
                            case 1:
                                st = gelos_fill_take(&t, NULL, GELOS_FILL_CUBIC, NULL, NULL, &d);
                                break;
                            case 2:
                                st = fill_gf(&t, sigma) ? GELOS_ERR_NUMERIC : GELOS_OK;
                                break;
                            case 3:
                                st = gelos_fill_take(
                                    &t, &gopts, diag_model ? GELOS_FILL_MODEL : GELOS_FILL_DONOR,
                                    NULL, NULL, &d);
                                break;
                            default:
                                st = gelos_fill_take(&t, &gopts, GELOS_FILL_AUTO, NULL, &fsx, &d);
                                break;
                            }
                            a->seconds += now_s() - t0;
                            if (st != GELOS_OK || gelos_take_count_missing(&t) != 0) {
                                if (a->fails++ < 2) {
                                    char buf[1024];
                                    gelos_diag_format(&d, buf, sizeof buf);
                                    fprintf(stderr,
                                            "bench_fill: %s, %s, %zu frames x %zu markers: %s (%zu "
                                            "left)\n",
                                            ds->name, method_names[me], len, nm,
                                            st ? buf : "not filled", gelos_take_count_missing(&t));
                                    if (me == 4)
                                        fprintf(
                                            stderr,
                                            "  long %zu other %zu lost %zu rate %g F %zu g0 %zu\n",
                                            fsx.n_left_long, fsx.n_left_other, fsx.n_left_face_lost,
                                            t.rate, t.n_frames, g0);
                                }
                                gelos_take_free(&t);
                                continue;
                            }
                            {
                                double emax = 0;
                                for (i = 0; i < nm; i++)
                                    for (f = g0; f < g0 + len; f++) {
                                        double e = dist3(gelos_take_xyz(&t, f, mk[i]),
                                                         gelos_take_xyz(full, f + f0, mk[i]));
                                        if (!(e <= emax))
                                            emax = e;
                                    }
                                if (!(emax <= DIVERGED_MM)) {
                                    a->fails++;
                                    if (a->diverged++ < 2)
                                        fprintf(stderr,
                                                "bench_fill: %s, %s, %zu frames x %zu markers: "
                                                "diverged, %.0f mm off\n",
                                                ds->name, method_names[me], len, nm, emax);
                                    gelos_take_free(&t);
                                    continue;
                                }
                            }
                            for (i = 0; i < nm; i++) {
                                for (f = g0; f < g0 + len; f++)
                                    acc_add(a, dist3(gelos_take_xyz(&t, f, mk[i]),
                                                     gelos_take_xyz(full, f + f0, mk[i])));
                                /* velocity jump at each border with an observed side */
                                if (g0 > 0) {
                                    double v[3], vt[3], e = 0;
                                    size_t k;
                                    for (k = 0; k < 3; k++) {
                                        v[k] = gelos_take_xyz(&t, g0, mk[i])[k] -
                                               gelos_take_xyz(&t, g0 - 1, mk[i])[k];
                                        vt[k] = gelos_take_xyz(full, f0 + g0, mk[i])[k] -
                                                gelos_take_xyz(full, f0 + g0 - 1, mk[i])[k];
                                        e += (v[k] - vt[k]) * (v[k] - vt[k]);
                                    }
                                    a->vj += sqrt(e) * full->rate;
                                    a->nvj++;
                                }
                                if (g0 + len < t.n_frames) {
                                    double v[3], vt[3], e = 0;
                                    size_t k, g1 = g0 + len;
                                    for (k = 0; k < 3; k++) {
                                        v[k] = gelos_take_xyz(&t, g1, mk[i])[k] -
                                               gelos_take_xyz(&t, g1 - 1, mk[i])[k];
                                        vt[k] = gelos_take_xyz(full, f0 + g1, mk[i])[k] -
                                                gelos_take_xyz(full, f0 + g1 - 1, mk[i])[k];
                                        e += (v[k] - vt[k]) * (v[k] - vt[k]);
                                    }
                                    a->vj += sqrt(e) * full->rate;
                                    a->nvj++;
                                }
                            }
                            gelos_take_free(&t);
                        }
                        gelos_take_free(&base);
                    }
    (void)out;
}

static void report(FILE *fo, const dataset *ds, size_t sets, acc r[N_LEN][N_NM][2][2][N_METHOD])
{
    size_t li, ni, sel, pos, me;
    static const char *const sel_n[2] = {"random", "region"}, *const pos_n[2] = {"interior",
                                                                                 "edge"};
    fprintf(fo, "\n## %s (%zu stretches, %zu face markers, %zu gap sets per bucket)\n\n", ds->name,
            ds->n, ds->n_markers, sets);
    fprintf(fo, "RMSE / P95 / max error (mm) per bucket:\n\n");
    fprintf(fo, "%4s %3s %-7s %-8s |", "len", "nm", "markers", "where");
    for (me = 0; me < N_METHOD; me++)
        fprintf(fo, " %-20s|", method_names[me]);
    fprintf(fo, " best\n");
    for (li = 0; li < N_LEN; li++)
        for (ni = 0; ni < N_NM; ni++)
            for (sel = 0; sel < 2; sel++)
                for (pos = 0; pos < 2; pos++) {
                    size_t best = 0;
                    fprintf(fo, "%4zu %3zu %-7s %-8s |", lens[li], nms[ni], sel_n[sel], pos_n[pos]);
                    for (me = 0; me < N_METHOD; me++) {
                        acc *a = &r[li][ni][sel][pos][me];
                        double rm = a->n ? sqrt(a->se / (double)a->n) : NAN;
                        fprintf(fo, " %6.3f %6.3f %6.2f|", rm, p95(a), a->emax);
                        if (a->n && r[li][ni][sel][pos][best].n &&
                            a->se / (double)a->n <
                                r[li][ni][sel][pos][best].se / (double)r[li][ni][sel][pos][best].n)
                            best = me;
                    }
                    fprintf(fo, " %s\n", method_names[best]);
                }
    /* summaries */
    fprintf(fo,
            "\nRMSE (mm) by gap length, over markers x selection x position; the best\n"
            "baseline is the one of linear, cubic, PCA-GF and donor with the lowest RMSE:\n\n%6s",
            "len");
    for (me = 0; me < N_METHOD; me++)
        fprintf(fo, " %9s", method_names[me]);
    fprintf(fo, "  gelos/cubic  best baseline  gelos/best  gelos wins\n");
    for (li = 0; li < N_LEN; li++) {
        double se[N_METHOD] = {0};
        size_t n[N_METHOD] = {0}, wins = 0, buckets = 0;
        for (ni = 0; ni < N_NM; ni++)
            for (sel = 0; sel < 2; sel++)
                for (pos = 0; pos < 2; pos++) {
                    int win = 1;
                    double g = r[li][ni][sel][pos][4].n
                                   ? r[li][ni][sel][pos][4].se / (double)r[li][ni][sel][pos][4].n
                                   : HUGE_VAL;
                    for (me = 0; me < N_METHOD; me++) {
                        se[me] += r[li][ni][sel][pos][me].se;
                        n[me] += r[li][ni][sel][pos][me].n;
                        if (me < 4 && r[li][ni][sel][pos][me].n &&
                            r[li][ni][sel][pos][me].se / (double)r[li][ni][sel][pos][me].n <= g)
                            win = 0;
                    }
                    wins += (size_t)win;
                    buckets++;
                }
        {
            size_t bb = 0;
            for (me = 1; me < 4; me++)
                if (n[me] && (!n[bb] || se[me] / (double)n[me] < se[bb] / (double)n[bb]))
                    bb = me;
            fprintf(fo, "%6zu", lens[li]);
            for (me = 0; me < N_METHOD; me++)
                fprintf(fo, " %9.3f", n[me] ? sqrt(se[me] / (double)n[me]) : NAN);
            fprintf(fo, "  %10.3f  %13s  %10.3f  %4zu/%zu\n",
                    n[4] && n[1] ? sqrt(se[4] / (double)n[4]) / sqrt(se[1] / (double)n[1]) : NAN,
                    method_names[bb],
                    n[4] && n[bb] ? sqrt(se[4] / (double)n[4]) / sqrt(se[bb] / (double)n[bb]) : NAN,
                    wins, buckets);
        }
    }
    fprintf(fo,
            "\nmedian error (mm) by gap length (every sample of the length's buckets),\n"
            "and the sets that diverged (an error beyond %.0f mm, left out above):\n\n%6s",
            DIVERGED_MM, "len");
    for (me = 0; me < N_METHOD; me++)
        fprintf(fo, " %9s", method_names[me]);
    fprintf(fo, "  diverged sets (per method)\n");
    for (li = 0; li < N_LEN; li++) {
        size_t dv[N_METHOD] = {0};
        fprintf(fo, "%6zu", lens[li]);
        for (me = 0; me < N_METHOD; me++) {
            size_t tot = 0, k = 0;
            double *all, med = NAN;
            for (ni = 0; ni < N_NM; ni++)
                for (sel = 0; sel < 2; sel++)
                    for (pos = 0; pos < 2; pos++) {
                        tot += r[li][ni][sel][pos][me].n;
                        dv[me] += r[li][ni][sel][pos][me].diverged;
                    }
            all = malloc((tot ? tot : 1) * sizeof *all);
            for (ni = 0; ni < N_NM && all; ni++)
                for (sel = 0; sel < 2; sel++)
                    for (pos = 0; pos < 2; pos++) {
                        acc *a = &r[li][ni][sel][pos][me];
                        if (a->n)
                            memcpy(all + k, a->errs, a->n * sizeof *all);
                        k += a->n;
                    }
            if (all && tot) {
                qsort(all, tot, sizeof *all, cmp_d);
                med = tot % 2 ? all[tot / 2] : 0.5 * (all[tot / 2 - 1] + all[tot / 2]);
            }
            free(all);
            fprintf(fo, " %9.3f", med);
        }
        fprintf(fo, " ");
        for (me = 0; me < N_METHOD; me++)
            fprintf(fo, " %zu", dv[me]);
        fprintf(fo, "\n");
    }
    fprintf(fo,
            "\nvelocity jump at gap borders (mean |v_fill - v_true|, mm/s) and time:\n\n%-8s %12s "
            "%14s %8s\n",
            "method", "jump mm/s", "us/sample", "fails");
    for (me = 0; me < N_METHOD; me++) {
        double vj = 0, secs = 0;
        size_t nvj = 0, ns = 0, fails = 0;
        for (li = 0; li < N_LEN; li++)
            for (ni = 0; ni < N_NM; ni++)
                for (sel = 0; sel < 2; sel++)
                    for (pos = 0; pos < 2; pos++) {
                        acc *a = &r[li][ni][sel][pos][me];
                        vj += a->vj;
                        nvj += a->nvj;
                        secs += a->seconds;
                        ns += a->n;
                        fails += a->fails;
                    }
        fprintf(fo, "%-8s %12.2f %14.2f %8zu\n", method_names[me], nvj ? vj / (double)nvj : NAN,
                ns ? 1e6 * secs / (double)ns : NAN, fails);
    }
}

int main(int argc, char **argv)
{
    const char *synth_dir = NULL, *real = NULL, *outp = NULL;
    size_t sets = 50, max_takes = 12, i;
    uint64_t seed = 1;
    char tmpdir[512];
    static acc r_syn[N_LEN][N_NM][2][2][N_METHOD], r_real[N_LEN][N_NM][2][2][N_METHOD];
    dataset syn = {"synthetic corpus, clean trajectories", 0, NULL, 0, NULL};
    dataset rl = {"s29_Facial-Sing.c3d (NaturalPoint ARENA, real)", 0, NULL, 0, NULL};
    FILE *fo = stdout;
    double t0 = now_s();

    int real_only = 0;
    gelos_clean_opts_default(&gopts);
    for (i = 1; i < (size_t)argc; i++) {
        if (!strcmp(argv[i], "--model-variance") && i + 1 < (size_t)argc)
            gopts.model_variance = atof(argv[++i]);
        else if (!strcmp(argv[i], "--w-smooth") && i + 1 < (size_t)argc)
            gopts.w_smooth = atof(argv[++i]);
        else if (!strcmp(argv[i], "--w-model") && i + 1 < (size_t)argc)
            gopts.w_model = atof(argv[++i]);
        else if (!strcmp(argv[i], "--rank") && i + 1 < (size_t)argc)
            gopts.model_max_rank = (size_t)atoi(argv[++i]);
        else if (!strcmp(argv[i], "--diag-model"))
            diag_model = 1;
        else if (!strcmp(argv[i], "--real-only"))
            real_only = 1;
        else if (!strcmp(argv[i], "--synth") && i + 1 < (size_t)argc)
            synth_dir = argv[++i];
        else if (!strcmp(argv[i], "--real") && i + 1 < (size_t)argc)
            real = argv[++i];
        else if (!strcmp(argv[i], "--sets") && i + 1 < (size_t)argc)
            sets = (size_t)strtoul(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "--takes") && i + 1 < (size_t)argc)
            max_takes = (size_t)strtoul(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "--seed") && i + 1 < (size_t)argc)
            seed = strtoull(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "--out") && i + 1 < (size_t)argc)
            outp = argv[++i];
        else if (!strcmp(argv[i], "--quick"))
            sets = 5;
        else {
            fprintf(stderr, "usage: bench_fill [--synth DIR] [--real FILE] [--sets N] [--seed N] "
                            "[--takes N] [--out FILE] [--quick]\n");
            return 2;
        }
    }
    if (!synth_dir) {
        gelos_synth_opts so;
        gelos_diag d;
        gelos_synth_opts_default(&so);
        so.seed = seed;
        so.write_csv = 0;
        so.write_wav = 0;
        snprintf(tmpdir, sizeof tmpdir, "bench_fill_synth");
        gelos_diag_init(&d);
        if (gelos_synth_corpus(tmpdir, &so, NULL, NULL, &d) != GELOS_OK) {
            char buf[1024];
            gelos_diag_format(&d, buf, sizeof buf);
            fprintf(stderr, "bench_fill: synth: %s\n", buf);
            return 1;
        }
        synth_dir = tmpdir;
    }
    for (i = 1; i <= 400 && syn.n < max_takes; i++) {
        char path[1024];
        gelos_take c;
        FILE *probe;
        unsigned s;
        for (s = 1; s <= 8 && syn.n < max_takes; s++) {
            snprintf(path, sizeof path, "%s/truth/s%u_u%03zu.clean.c3d", synth_dir, s, i);
            probe = fopen(path, "rb");
            if (!probe)
                continue;
            fclose(probe);
            memset(&c, 0, sizeof c);
            if (load_canonical(path, "avlasyn33", &c) == 0)
                add_stretches(&syn, &c, 300);
            gelos_take_free(&c);
        }
    }
    if (!real)
        real = GELOS_SHARED_DATA "/c3d/s29_Facial-Sing.c3d";
    {
        gelos_take c;
        FILE *probe = fopen(real, "rb");
        memset(&c, 0, sizeof c);
        if (probe) {
            fclose(probe);
            if (load_canonical(real, "arena-facial", &c) == 0)
                add_stretches(&rl, &c, 300);
            gelos_take_free(&c);
        } else {
            fprintf(stderr, "bench_fill: %s not found; the real-data part is skipped\n", real);
        }
    }
    finish_dataset(&syn);
    finish_dataset(&rl);
    if (outp && !(fo = fopen(outp, "w"))) {
        perror(outp);
        return 1;
    }
    fprintf(fo, "# gelos gap-filling benchmark (bench/bench_fill.c), seed %llu\n",
            (unsigned long long)seed);
    fprintf(fo, "# methods: linear, cubic (not-a-knot spline), PCA-GF (Gloersen & Federolf 2016, "
                "R1, sigma = 0.35 x median marker distance), donor (FLANN k nearest complete "
                "frames, offset to the gap ends), gelos (GELOS_FILL_AUTO)\n");
    if (syn.n && !real_only) {
        rs = seed * 7919 + 1;
        run_dataset(&syn, sets, fo, r_syn);
        report(fo, &syn, sets, r_syn);
    }
    if (rl.n) {
        rs = seed * 7919 + 2;
        run_dataset(&rl, sets, fo, r_real);
        report(fo, &rl, sets, r_real);
    }
    fprintf(fo, "\n# total time %.1f s\n", now_s() - t0);
    if (fo != stdout)
        fclose(fo);
    return 0;
}
