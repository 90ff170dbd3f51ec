/* numeric/'s calls on matrices read from standard input, for
 * tests/linalg_check.py, which compares them with numpy.
 *   linalg_tool solve      n  a[n*n] b[n]      -> x[n]
 *   linalg_tool chol       n  S[n*n]           -> L[n*n]
 *   linalg_tool cholsolve  n  S[n*n] b[n]      -> x[n]
 *   linalg_tool pca        r d  X[r*d] block   -> cov[d*d] (upper mirrored), w[d], z[d*d]
 *   linalg_tool lusolve    n  a[n*n] b[n]      -> x[n] (gelos_la_lu, gelos_la_lu_solve)
 *   linalg_tool cholsolve3 n  S[n*n] b[3n]     -> x[3n] (gelos_la_chol_solve3)
 * Numbers in and out as text (%.17g, one per line). Exit 3 with "numeric"
 * on standard output when the call reports GELOS_ERR_NUMERIC. lusolve and
 * cholsolve3 also run the one-at-a-time call they stand for and exit 4
 * with "bits" when its x or its status is not the same to the bit. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_linalg.h"

static int read_n(size_t *n)
{
    unsigned long v;
    if (scanf("%lu", &v) != 1 || v == 0 || v > 4096)
        return -1;
    *n = (size_t)v;
    return 0;
}

static double *read_vec(size_t n)
{
    double *v = malloc(n * sizeof *v);
    size_t i;
    if (!v)
        return NULL;
    for (i = 0; i < n; i++)
        if (scanf("%lf", &v[i]) != 1) {
            free(v);
            return NULL;
        }
    return v;
}

static void print_vec(const double *v, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        printf("%.17g\n", v[i]);
}

static int do_solve(int chol)
{
    size_t n;
    double *a, *b;
    gelos_status st;
    if (read_n(&n) || !(a = read_vec(n * n)) || !(b = read_vec(n)))
        return 2;
    if (chol) {
        st = gelos_la_cholesky(a, n, a);
        if (!st)
            gelos_la_chol_solve(a, n, b);
    } else {
        st = gelos_la_solve(a, b, n, 1e-300);
    }
    if (st == GELOS_ERR_NUMERIC)
        printf("numeric\n");
    else if (!st)
        print_vec(b, n);
    free(a);
    free(b);
    return st == GELOS_ERR_NUMERIC ? 3 : st ? 1 : 0;
}

static int do_chol(void)
{
    size_t n;
    double *s, *l;
    gelos_status st;
    if (read_n(&n) || !(s = read_vec(n * n)) || !(l = malloc(n * n * sizeof *l)))
        return 2;
    /* garbage in the upper triangle must not be read */
    {
        size_t i, j;
        for (i = 0; i < n; i++)
            for (j = i + 1; j < n; j++)
                s[i * n + j] = 1e300;
    }
    st = gelos_la_cholesky(s, n, l);
    if (st == GELOS_ERR_NUMERIC)
        printf("numeric\n");
    else
        print_vec(l, n * n);
    free(s);
    free(l);
    return st == GELOS_ERR_NUMERIC ? 3 : 0;
}

static int do_pca(void)
{
    size_t r, d, block, i, j, r0;
    double *x, *mean, *cov, *w, *z;
    unsigned long bl;
    if (read_n(&r) || read_n(&d) || !(x = read_vec(r * d)) || scanf("%lu", &bl) != 1 || bl == 0)
        return 2;
    block = (size_t)bl;
    mean = calloc(d, sizeof *mean);
    cov = calloc(d * d, sizeof *cov);
    w = malloc(d * sizeof *w);
    z = malloc(d * d * sizeof *z);
    if (!mean || !cov || !w || !z)
        return 2;
    for (i = 0; i < r; i++)
        for (j = 0; j < d; j++)
            mean[j] += x[i * d + j];
    for (j = 0; j < d; j++)
        mean[j] /= (double)r;
    for (i = 0; i < r; i++)
        for (j = 0; j < d; j++)
            x[i * d + j] -= mean[j];
    /* blocks of `block` rows: the sum must not depend on how rows are split
     * into calls when the split is a multiple of 4 */
    for (r0 = 0; r0 < r; r0 += block)
        gelos_la_cov_add(cov, x + r0 * d, r - r0 < block ? r - r0 : block, d);
    gelos_la_cov_finish(cov, d, r);
    for (i = 0; i < d; i++)
        for (j = 0; j < i; j++)
            cov[i * d + j] = cov[j * d + i];
    print_vec(cov, d * d);
    /* the lower triangle must not be read */
    for (i = 0; i < d; i++)
        for (j = 0; j < i; j++)
            cov[i * d + j] = 1e300;
    if (gelos_la_sym_eig(cov, d, w, z, NULL))
        return 1;
    print_vec(w, d);
    print_vec(z, d * d);
    free(x);
    free(mean);
    free(cov);
    free(w);
    free(z);
    return 0;
}

/* lusolve: x by gelos_la_lu and gelos_la_lu_solve against gelos_la_solve's;
 * cholsolve3: the three solves at once against one after the other. */
static int do_bits(int chol3)
{
    size_t n, i, nb, *piv;
    double *a, *a2, *b, *b2;
    gelos_status st, st2;
    if (read_n(&n) || !(a = read_vec(n * n)))
        return 2;
    nb = chol3 ? 3 * n : n;
    if (!(b = read_vec(nb)) || !(a2 = malloc(n * n * sizeof *a2)) ||
        !(b2 = malloc(nb * sizeof *b2)) || !(piv = malloc(n * sizeof *piv)))
        return 2;
    memcpy(a2, a, n * n * sizeof *a);
    memcpy(b2, b, nb * sizeof *b);
    if (chol3) {
        st = st2 = gelos_la_cholesky(a, n, a);
        if (!st) {
            gelos_la_chol_solve3(a, n, b);
            for (i = 0; i < 3; i++)
                gelos_la_chol_solve(a, n, b2 + i * n);
        }
    } else {
        st = gelos_la_lu(a, n, 1e-300, piv);
        if (!st)
            gelos_la_lu_solve(a, piv, n, b);
        st2 = gelos_la_solve(a2, b2, n, 1e-300);
    }
    if (st != st2 || (!st && memcmp(b, b2, nb * sizeof *b) != 0)) {
        printf("bits\n");
        return 4;
    }
    if (st == GELOS_ERR_NUMERIC)
        printf("numeric\n");
    else if (!st)
        print_vec(b, nb);
    free(a);
    free(a2);
    free(b);
    free(b2);
    free(piv);
    return st == GELOS_ERR_NUMERIC ? 3 : st ? 1 : 0;
}

/* kth: n, k, v[n] -> the k-th smallest of v. */
static int do_kth(void)
{
    size_t n;
    unsigned long k;
    double *v;
    if (read_n(&n) || scanf("%lu", &k) != 1 || k >= n || !(v = read_vec(n)))
        return 2;
    print_vec((double[]){gelos_la_kth_smallest(v, n, k)}, 1);
    free(v);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc != 2)
        return 2;
    if (!strcmp(argv[1], "solve"))
        return do_solve(0);
    if (!strcmp(argv[1], "cholsolve"))
        return do_solve(1);
    if (!strcmp(argv[1], "chol"))
        return do_chol();
    if (!strcmp(argv[1], "lusolve"))
        return do_bits(0);
    if (!strcmp(argv[1], "cholsolve3"))
        return do_bits(1);
    if (!strcmp(argv[1], "pca"))
        return do_pca();
    if (!strcmp(argv[1], "kth"))
        return do_kth();
    return 2;
}
