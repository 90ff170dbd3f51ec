/* The short-gap spline against scipy.interpolate.CubicSpline (default
 * not-a-knot ends), an implementation gelos did not write. Skipped (77)
 * when python3 or scipy is absent. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "clean_internal.h" /* cl_spline_eval */
#include "testutil.h"

int main(void)
{
    /* samples around a gap, uneven spacing, as the filler sees them */
    static const double xs[][12] = {{0, 1, 2, 3, 4, 9, 10, 11, 12, 13, 14, 15},
                                    {0, 1, 2, 7, 8, 9, 0},
                                    {0, 2, 3, 5, 0},
                                    {0, 1, 5, 0}};
    static const size_t ns[] = {12, 6, 4, 3};
    char cmd[8192], line[256];
    size_t c, i, q;
    int skipped = 0;
    for (c = 0; c < sizeof ns / sizeof ns[0] && !skipped; c++) {
        double ys[12], xq[16], yq[16];
        size_t n = ns[c], nq = 0, len;
        FILE *p;
        for (i = 0; i < n; i++)
            ys[i] = sin(0.7 * xs[c][i]) * 10.0 + 0.3 * xs[c][i] + cos(2.1 * xs[c][i]);
        for (q = 0; q + 1 < n && nq < 16; q++) {
            double a = xs[c][q], b = xs[c][q + 1];
            if (b - a > 1) {
                double x;
                for (x = a + 1; x < b && nq < 16; x += 1)
                    xq[nq++] = x;
            }
        }
        if (nq == 0) {
            xq[nq++] = 0.5 * (xs[c][0] + xs[c][1]);
        }
        CHECK(cl_spline_eval(xs[c], ys, n, xq, nq, yq, NULL) == 0);
        len =
            (size_t)snprintf(cmd, sizeof cmd,
                             GELOS_PYTHON " -c \"import sys\ntry:\n from scipy.interpolate import "
                                          "CubicSpline\nexcept Exception:\n sys.exit(77)\nx=[");
        for (i = 0; i < n; i++)
            len += (size_t)snprintf(cmd + len, sizeof cmd - len, "%.17g,", xs[c][i]);
        len += (size_t)snprintf(cmd + len, sizeof cmd - len, "]\ny=[");
        for (i = 0; i < n; i++)
            len += (size_t)snprintf(cmd + len, sizeof cmd - len, "%.17g,", ys[i]);
        len += (size_t)snprintf(cmd + len, sizeof cmd - len, "]\ns=CubicSpline(x,y)\nfor q in [");
        for (i = 0; i < nq; i++)
            len += (size_t)snprintf(cmd + len, sizeof cmd - len, "%.17g,", xq[i]);
        snprintf(cmd + len, sizeof cmd - len, "]: print('%%.17g' %% s(q))\" 2>/dev/null");
        p = popen(cmd, "r");
        if (!p) {
            skipped = 1;
            break;
        }
        for (i = 0; i < nq && fgets(line, sizeof line, p); i++) {
            double ref = 0;
            if (sscanf(line, "%lf", &ref) == 1)
                CHECK_NEAR(yq[i], ref, 1e-9 * (1 + fabs(ref)));
        }
        {
            int rc = pclose(p);
            if (rc != 0 && i == 0) {
                skipped = 1;
                break;
            }
            CHECK(i == nq);
        }
    }
    if (skipped) {
        fprintf(stderr, "skipped: python3 with scipy is not available\n");
        return TU_SKIP;
    }
    return tu_finish("test_clean_spline");
}
