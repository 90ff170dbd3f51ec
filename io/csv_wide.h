/* gelos — the number cells of a CSV row, up to eight at a time (AVX-512).
 * Internal to io/: the Motive CSV reader's data rows.
 *
 * A row's value cells are most of a capture export, and almost all of them
 * have one shape: [-]digits[.digits], at most 16 bytes, or nothing (a
 * dropout). gelos_csv_cells_wide reads such cells up to eight per step of
 * 64 bytes: the separators found at once, their positions packed by one
 * compress, each cell's 16 bytes (the bytes that END at its separator)
 * gathered into one lane of a vector by one byte permutation, and four
 * cells at a time checked, their points closed up, their digits weighted
 * and divided by their powers of ten together.
 *
 * The value of each cell is the value gelos_decimal_back16 gives (its
 * digits as one integer at most 2^53, divided by an exact power of ten:
 * correctly rounded, as strtod), times its scale; an empty cell is NaN. A
 * cell of any other shape -- "nan", '+', blanks, an exponent, quotes, more
 * than 16 bytes, more digits than 2^53 -- makes the call return -1, and
 * the caller reads the row its own way.
 */
#ifndef GELOS_CSV_WIDE_H
#define GELOS_CSV_WIDE_H

#include <stddef.h>
#include <stdint.h>

/* 1 when this build and this CPU can run gelos_csv_cells_wide (x86-64
 * with AVX-512 F, BW, VL, DQ, VBMI, VBMI2 and BITALG), else 0. */
int gelos_csv_wide_available(void);

/* Read the `n` (>= 1) cells that start at p: n - 1 of them end at a ',',
 * the last at a '\n' (a '\r' before it is not part of the cell) or at
 * `end`. Bytes [p, lim) may be read (end <= lim); nothing after
 * the row's end is taken for a cell. On success, vals[i] = cell i's value
 * times scale[i] (NaN when it is empty), *n_empty grows by the empty ones,
 * *after is just past the row's '\n' (or `end`), and 0 is returned; else
 * -1, with vals[0..n) possibly written and nothing else. */
int gelos_csv_cells_wide(const char *p, const char *end, const char *lim, size_t n,
                         const double *scale, double *vals, size_t *n_empty, const char **after);

/* bits[i / 64] bit i % 64: v[i] is NaN, for i < n (bits has (n + 63) / 64
 * words). */
void gelos_csv_nan_bits(const double *v, size_t n, uint64_t *bits);

#endif
