/* gelos_csv_cells_wide against strtod: random rows of plain cells (every
 * length of integer and fraction part, signs, dropouts, 15- and 16-digit
 * values, LF, CRLF and no line end) and rows with one cell of another shape
 * ("nan", '+', blanks, exponents, a lone point, 17 bytes, 2^53 + 1, ...),
 * each placed against an unreadable page so a read past `lim` would
 * fault, with junk between `end` and `lim` that must not be read as cells.
 * A plain row must give strtod's value (C locale) times the scale, bit for
 * bit, NaN for a dropout, the dropouts counted and `after` just past the
 * line; any other row -1. Exit 77 when the CPU lacks AVX-512.
 *
 *   test_csv_wide [ROWS [SEED]]
 */
#define _DEFAULT_SOURCE /* MAP_ANONYMOUS */
#include <locale.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "csv_wide.h"
#include "testutil.h"

static uint64_t rng = 88172645463325252u;

static uint64_t next(void)
{
    return tu_xorshift64(&rng);
}

static unsigned below(unsigned n)
{
    return (unsigned)(next() % n);
}

/* A plain cell: [-]I[.F] with 1+ integer digits, 0+ fraction digits
 * (a point only with a fraction), at most 16 bytes; or empty. Its digits
 * as one integer may pass 2^53 (16 digits): such a row is not plain. */
static size_t plain_cell(char *c)
{
    size_t n = 0;
    unsigned ni, nf, neg = below(3) == 0, k = below(100);
    if (k < 8)
        return 0; /* a dropout */
    if (k < 70) { /* the exports' shape: %.6f */
        ni = 1 + below(4);
        nf = 6;
    } else if (k < 96) {
        ni = 1 + below(15);
        nf = below(16 - ni);
    } else {
        ni = 16;
        nf = 0;
        neg = 0;
    }
    while (neg + ni + (nf ? nf + 1 : 0) > 16) {
        if (nf)
            nf--;
        else
            ni--;
    }
    if (neg)
        c[n++] = '-';
    for (unsigned i = 0; i < ni; i++)
        c[n++] = (char)('0' + (i == 0 && ni > 1 && below(4) ? 1 + below(9) : below(10)));
    if (nf) {
        c[n++] = '.';
        for (unsigned i = 0; i < nf; i++)
            c[n++] = (char)('0' + below(10));
    }
    return n;
}

/* A cell of another shape. */
static size_t odd_cell(char *c)
{
    static const char *odd[] = {"nan",
                                "NaN",
                                "+1.5",
                                " 1.0",
                                "1.0 ",
                                "1e5",
                                "1.5E-3",
                                ".5",
                                "5.",
                                "-",
                                ".",
                                "--1",
                                "1.2.3",
                                "-.5",
                                "1-2",
                                "0x10",
                                "inf",
                                "\"1.0\"",
                                "12345678901234567",
                                "9007199254740993",
                                "99999999999999999",
                                "1.00000000000000001",
                                "-123456789.12345678",
                                "1,2",
                                "\t1"};
    const char *s = odd[below(sizeof odd / sizeof *odd)];
    size_t n = strlen(s);
    memcpy(c, s, n);
    return n;
}

/* Digits of a plain cell read as one integer: at most 2^53? */
static int digits_fit(const char *c, size_t n)
{
    uint64_t v = 0;
    int nd = 0;
    for (size_t i = 0; i < n; i++) {
        if (c[i] < '0' || c[i] > '9')
            continue;
        if (++nd > 17)
            return 0;
        v = v * 10 + (uint64_t)(c[i] - '0');
    }
    return v <= ((uint64_t)1 << 53);
}

typedef struct row {
    char text[8192];
    size_t len; /* bytes of the row, its line end included */
    size_t cell_at[600], cell_len[600];
    size_t n;
    int plain;
} row;

static void make_row(row *r, int odd)
{
    size_t n = 1 + (below(4) ? below(12) : below(600)), at = 0,
           odd_at = odd ? below((unsigned)n) : n;
    int ending = (int)below(10); /* 0-5 LF, 6-8 CRLF, 9 none */
    r->n = n;
    r->plain = 1;
    for (size_t i = 0; i < n; i++) {
        char c[64];
        size_t cl = i == odd_at ? odd_cell(c) : plain_cell(c);
        if (i == odd_at || (cl && !digits_fit(c, cl)))
            r->plain = 0;
        r->cell_at[i] = at;
        r->cell_len[i] = cl;
        memcpy(r->text + at, c, cl);
        at += cl;
        if (i + 1 < n)
            r->text[at++] = ',';
    }
    if (ending <= 5)
        r->text[at++] = '\n';
    else if (ending <= 8) {
        r->text[at++] = '\r';
        r->text[at++] = '\n';
    }
    r->len = at;
}

int main(int argc, char **argv)
{
    long rows = argc > 1 ? atol(argv[1]) : 200000;
    long pg = sysconf(_SC_PAGESIZE);
    size_t map = (size_t)pg * 4;
    char *mem;
    long fails = 0, plain_rows = 0, odd_rows = 0;
    static row r;
    static double vals[600], scale[600];

    if (argc > 2)
        rng = strtoull(argv[2], NULL, 10) * 2654435761u + 1u;
    setlocale(LC_NUMERIC, "C");
    if (!gelos_csv_wide_available()) {
        printf("test_csv_wide: this CPU lacks AVX-512 (F, BW, VL, DQ, VBMI, VBMI2, BITALG): "
               "skipped\n");
        return 77;
    }
    mem = mmap(NULL, map + (size_t)pg, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (mem == MAP_FAILED || mprotect(mem + map, (size_t)pg, PROT_NONE) != 0) {
        perror("test_csv_wide: mmap");
        return 1;
    }
    for (size_t i = 0; i < 600; i++)
        scale[i] = i % 7 == 3 ? 1.0 : i % 7 == 5 ? 0.001 : 1000.0;
    for (long t = 0; t < rows; t++) {
        int odd = below(4) == 0, junk = (int)below(3);
        size_t n_empty = 0, empty = 0, pad = junk ? below(80) : 0;
        char *p, *end, *lim;
        const char *after = NULL;
        int rc;
        make_row(&r, odd);
        /* the row ends pad bytes before the unreadable page */
        if (r.len + pad > map)
            continue;
        p = mem + map - pad - r.len;
        memcpy(p, r.text, r.len);
        end = p + r.len;
        lim = end + pad;
        for (size_t i = 0; i < pad; i++)
            end[i] = "0123456789,.-\n"[below(14)];
        for (size_t i = 0; i < r.n; i++)
            vals[i] = 12345.0;
        rc = gelos_csv_cells_wide(p, end, lim, r.n, scale, vals, &n_empty, &after);
        if (!r.plain) {
            odd_rows++;
            if (rc != -1) {
                fprintf(stderr, "row %ld: a row with an odd cell was taken: %.*s\n", t, (int)r.len,
                        r.text);
                fails++;
            }
            continue;
        }
        plain_rows++;
        if (rc != 0) {
            fprintf(stderr, "row %ld: a plain row was refused: %.*s\n", t, (int)r.len, r.text);
            fails++;
            continue;
        }
        for (size_t i = 0; i < r.n; i++) {
            double want;
            if (!r.cell_len[i]) {
                empty++;
                if (!isnan(vals[i])) {
                    fprintf(stderr, "row %ld cell %zu: a dropout read as %.17g\n", t, i, vals[i]);
                    fails++;
                }
                continue;
            }
            {
                char c[32];
                memcpy(c, r.text + r.cell_at[i], r.cell_len[i]);
                c[r.cell_len[i]] = 0;
                want = strtod(c, NULL) * scale[i];
                if (memcmp(&want, &vals[i], sizeof want) != 0) {
                    fprintf(stderr, "row %ld cell %zu \"%s\": %.17g, strtod gives %.17g\n", t, i, c,
                            vals[i], want);
                    fails++;
                }
            }
        }
        if (n_empty != empty || after != end) {
            fprintf(stderr, "row %ld: %zu dropouts counted (%zu), ends %td bytes in (%zu)\n", t,
                    n_empty, empty, after ? after - p : -1, r.len);
            fails++;
        }
        if (fails > 20)
            break;
    }
    printf("test_csv_wide: %ld plain rows, %ld rows with another shape, %ld failures\n", plain_rows,
           odd_rows, fails);
    return fails ? 1 : 0;
}
