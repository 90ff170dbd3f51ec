/* The Motive reader's data rows read by several threads (parts of a block)
 * and in several blocks give what one thread reads: the same rows, bits,
 * counts, warnings, and the same first error at the same line and column.
 * Each case is a generated export of 40 markers x 1,200 rows (1.4 MB, up to
 * 5 parts) with one change at a row taken near the part boundaries and
 * elsewhere; the export with 8,000 rows (9.6 MB, two blocks from a FILE*)
 * unchanged, with CRLF, and with bad numbers around the second block's
 * start. The line of every error is also
 * checked against where the change was made. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_motive.h"
#include "testutil.h"

#define MARKERS 40
#define ROWS_MAX 8000
static int ROWS = 1200; /* 1.4 MB: up to 5 parts in memory; 8000 rows (9.6 MB) for two blocks */
#define HEADER_LINES 7  /* the data row r is on line HEADER_LINES + 1 + r */

typedef struct text {
    char *p;
    size_t n, cap;
} text;

static void put(text *t, const char *s, size_t n)
{
    if (t->n + n + 1 > t->cap) {
        t->cap = (t->n + n + 1) * 2;
        t->p = realloc(t->p, t->cap);
    }
    memcpy(t->p + t->n, s, n);
    t->n += n;
    t->p[t->n] = '\0';
}

static void puts_(text *t, const char *s)
{
    put(t, s, strlen(s));
}

/* The rows as lines (without line ends), so a case can change one. */
static char **make_rows(void)
{
    char **rows = malloc(ROWS_MAX * sizeof *rows);
    unsigned s = 12345;
    for (int r = 0; r < ROWS_MAX; r++) {
        char line[MARKERS * 3 * 16 + 64];
        size_t k = (size_t)sprintf(line, "%d,%.6f", r, r / 100.0);
        for (int c = 0; c < MARKERS * 3; c++) {
            s = s * 1103515245u + 12345u;
            if ((s >> 16) % 97 == 0)
                k += (size_t)sprintf(line + k, ",");
            else
                k += (size_t)sprintf(line + k, ",%.6f", ((double)((s >> 8) % 2000000) - 1e6) / 1e6);
        }
        rows[r] = strdup(line);
    }
    return rows;
}

static text assemble(char **rows, int crlf)
{
    text t = {0};
    const char *eol = crlf ? "\r\n" : "\n";
    char buf[64];
    puts_(&t, "Format Version,1.23,Take Name,threads,Capture Frame Rate,100.000000,"
              "Export Frame Rate,100.000000,Rotation Type,"
              "Quaternion,Length Units,Meters,Coordinate Space,Global");
    puts_(&t, eol);
    puts_(&t, eol);
    const char *heads[4] = {",Type", ",Name", ",ID", ","};
    for (int h = 0; h < 4; h++) {
        puts_(&t, heads[h]);
        for (int m = 0; m < MARKERS; m++)
            for (int a = 0; a < 3; a++) {
                if (h == 0)
                    puts_(&t, ",Marker");
                else if (h == 1)
                    sprintf(buf, ",Face_%02d", m), puts_(&t, buf);
                else if (h == 2)
                    sprintf(buf, ",%d", m + 1), puts_(&t, buf);
                else
                    puts_(&t, ",Position");
            }
        puts_(&t, eol);
    }
    puts_(&t, "Frame,Time (Seconds)");
    for (int m = 0; m < MARKERS; m++)
        puts_(&t, ",X,Y,Z");
    puts_(&t, eol);
    for (int r = 0; r < ROWS; r++) {
        if (rows[r]) {
            puts_(&t, rows[r]);
            puts_(&t, eol);
        }
    }
    return t;
}

typedef struct result {
    gelos_status st;
    gelos_diag d;
    gelos_motive *m;
} result;

static result read_mem(const text *t, unsigned threads)
{
    result r;
    gelos_motive_read_opts o = {threads, 0};
    gelos_diag_init(&r.d);
    r.st = gelos_motive_read_mem_opts(t->p, t->n, "case.csv", &o, &r.m, &r.d);
    return r;
}

/* The FILE* door streams in blocks of 8 MiB. */
static result read_stream(const text *t, unsigned threads, int no_wide)
{
    result r;
    gelos_motive_read_opts o = {threads, no_wide};
    FILE *f = tmpfile();
    gelos_diag_init(&r.d);
    fwrite(t->p, 1, t->n, f);
    rewind(f);
    r.st = gelos_motive_read_file_opts(f, "case.csv", &o, &r.m, &r.d);
    fclose(f);
    return r;
}

static int same(const result *a, const result *b, const char *what)
{
    int ok = a->st == b->st && a->d.status == b->d.status && a->d.line == b->d.line &&
             a->d.column == b->d.column && strcmp(a->d.message, b->d.message) == 0 &&
             a->d.n_warn == b->d.n_warn && a->d.n_kept == b->d.n_kept;
    for (unsigned i = 0; ok && i < a->d.n_kept && i < GELOS_DIAG_MAX_WARN; i++)
        ok = strcmp(a->d.warn[i], b->d.warn[i]) == 0 && a->d.warn_times[i] == b->d.warn_times[i];
    if (ok && a->m && b->m) {
        ok = a->m->n_frames == b->m->n_frames && a->m->n_columns == b->m->n_columns &&
             a->m->n_empty == b->m->n_empty;
        for (size_t i = 0; ok && i < a->m->n_assets; i++)
            ok = i < b->m->n_assets && a->m->assets[i].n_present == b->m->assets[i].n_present;
        if (ok)
            ok = memcmp(a->m->frame, b->m->frame, a->m->n_frames * sizeof(long)) == 0 &&
                 memcmp(a->m->time, b->m->time, a->m->n_frames * sizeof(double)) == 0 &&
                 memcmp(a->m->data, b->m->data,
                        a->m->n_frames * a->m->n_columns * sizeof(double)) == 0;
    } else if (ok) {
        ok = !a->m == !b->m;
    }
    if (!ok)
        fprintf(stderr,
                "%s: differs: st %d/%d line %lu/%lu col %lu/%lu '%s' / '%s', warnings %u/%u"
                " '%s' / '%s'\n",
                what, a->st, b->st, a->d.line, b->d.line, a->d.column, b->d.column, a->d.message,
                b->d.message, a->d.n_warn, b->d.n_warn, a->d.n_kept ? a->d.warn[0] : "",
                b->d.n_kept ? b->d.warn[0] : "");
    return ok;
}

static void release(result *r)
{
    gelos_motive_free(r->m);
    r->m = NULL;
}

/* Read one case every way; returns the one-thread result (caller frees). */
static result check_case(char **rows, int crlf, const char *what)
{
    text t = assemble(rows, crlf);
    result one = read_mem(&t, 1);
    unsigned ths[] = {8};
    for (size_t i = 0; i < sizeof ths / sizeof ths[0]; i++) {
        result k = read_mem(&t, ths[i]);
        char w[160];
        snprintf(w, sizeof w, "%s, memory, %u threads", what, ths[i]);
        CHECK_MSG(same(&one, &k, w), "%s", w);
        release(&k);
    }
    {
        result s4 = read_stream(&t, 4, 0), nw = read_stream(&t, 1, 1);
        char w[160];
        snprintf(w, sizeof w, "%s, stream, 4 threads", what);
        CHECK_MSG(same(&one, &s4, w), "%s", w);
        snprintf(w, sizeof w, "%s, stream, 1 thread, no AVX-512", what);
        CHECK_MSG(same(&one, &nw, w), "%s", w);
        release(&s4);
        release(&nw);
    }
    free(t.p);
    return one;
}

int main(void)
{
    char **rows = make_rows();
    /* rows near where 2..8 parts of one block, and the second block, start */
    int at[64], n_at = 0;
    ROWS = ROWS_MAX;
    {
        /* the row the second block of a stream starts in, and its neighbours */
        text t = assemble(rows, 0);
        size_t off = 0;
        int r0 = 0;
        for (int r = 0; r < ROWS; r++) {
            const char *p = strstr(t.p + off, rows[r]);
            if (p && (size_t)(p - t.p) >= ((size_t)8 << 20)) {
                r0 = r - 1;
                break;
            }
            if (p)
                off = (size_t)(p - t.p);
        }
        free(t.p);
        CHECK(r0 > 0);
        for (int r = r0 - 1; r <= r0 + 1 && r0 > 0; r++) {
            char line[MARKERS * 3 * 16 + 64], *orig = rows[r], what[96];
            result one;
            snprintf(line, sizeof line, "%sx", orig);
            rows[r] = line;
            snprintf(what, sizeof what, "two blocks, bad number at row %d", r);
            one = check_case(rows, 0, what);
            CHECK_MSG(one.st == GELOS_ERR_FORMAT &&
                          one.d.line == (unsigned long)(HEADER_LINES + 1 + r),
                      "%s: line %lu: %s", what, one.d.line, one.d.message);
            release(&one);
            rows[r] = orig;
        }
    }
    {
        result one = check_case(rows, 0, "two blocks");
        CHECK(one.st == GELOS_OK && one.m && one.m->n_frames == (size_t)ROWS);
        release(&one);
    }
    ROWS = 1200;
    for (int parts = 2; parts <= 5; parts++)
        for (int k = 1; k < parts; k++) {
            int r = (int)((long)ROWS * k / parts);
            at[n_at++] = r;
            at[n_at++] = r + 1;
        }
    at[n_at++] = 0;
    at[n_at++] = ROWS - 1;

    {
        result one = check_case(rows, 0, "unchanged");
        CHECK(one.st == GELOS_OK && one.m && one.m->n_frames == (size_t)ROWS);
        CHECK(one.m && one.m->n_columns == MARKERS * 3);
        /* a value read back: row 0's first cell as written, in mm */
        if (one.m) {
            double want = strtod(strchr(strchr(rows[0], ',') + 1, ',') + 1, NULL) * 1000.0;
            CHECK(isnan(one.m->data[0]) || one.m->data[0] == want);
        }
        release(&one);
        one = check_case(rows, 1, "CRLF");
        CHECK(one.st == GELOS_OK && one.m && one.m->n_frames == (size_t)ROWS);
        release(&one);
    }
    for (int i = 0; i < n_at; i++) {
        int r = at[i];
        char *orig = rows[r], buf[64], what[96];
        char line[MARKERS * 3 * 16 + 64];
        result one;

        /* a bad number in the 5th column */
        {
            char *c = orig;
            for (int k = 0; k < 4; k++)
                c = strchr(c, ',') + 1;
            snprintf(line, sizeof line, "%.*s1.2.3%s", (int)(c - orig), orig, strchr(c, ','));
        }
        rows[r] = line;
        snprintf(what, sizeof what, "bad number at row %d", r);
        one = check_case(rows, 0, what);
        CHECK_MSG(one.st == GELOS_ERR_FORMAT &&
                      one.d.line == (unsigned long)(HEADER_LINES + 1 + r) &&
                      strstr(one.d.message, "1.2.3"),
                  "%s: line %lu: %s", what, one.d.line, one.d.message);
        release(&one);

        /* a frame number that does not increase */
        if (r > 0) {
            snprintf(line, sizeof line, "%d%s", r - 1, strchr(orig, ','));
            snprintf(what, sizeof what, "repeated frame at row %d", r);
            one = check_case(rows, 0, what);
            CHECK_MSG(one.st == GELOS_ERR_FORMAT &&
                          one.d.line == (unsigned long)(HEADER_LINES + 1 + r) &&
                          strstr(one.d.message, "does not follow"),
                      "%s: line %lu: %s", what, one.d.line, one.d.message);
            release(&one);
        }

        /* a jump of the frame numbers from this row on (not an error) */
        {
            char **jr = malloc(ROWS * sizeof *jr);
            for (int k = 0; k < ROWS; k++) {
                if (k < r) {
                    jr[k] = rows[k];
                } else {
                    char tmp[MARKERS * 3 * 16 + 64];
                    snprintf(tmp, sizeof tmp, "%d%s", k + 5, strchr(k == r ? orig : rows[k], ','));
                    jr[k] = strdup(tmp);
                }
            }
            snprintf(what, sizeof what, "jump at row %d", r);
            one = check_case(jr, 0, what);
            CHECK_MSG(one.st == GELOS_OK && (r == 0 || one.d.n_warn >= 1), "%s: %s", what,
                      one.d.message);
            release(&one);
            for (int k = r; k < ROWS; k++)
                free(jr[k]);
            free(jr);
        }

        /* a blank line before the row, a quoted cell, spaces, nan */
        snprintf(line, sizeof line, "\n%s", orig);
        snprintf(what, sizeof what, "blank line before row %d", r);
        one = check_case(rows, 0, what);
        CHECK_MSG(one.st == GELOS_OK && one.m && one.m->n_frames == (size_t)ROWS, "%s", what);
        release(&one);
        {
            const char *c = strchr(strchr(orig, ',') + 1, ',');
            snprintf(line, sizeof line, "%.*s,\"0.5\", 0.25 ,NaN%s", (int)(c - orig), orig,
                     strchr(strchr(strchr(c + 1, ',') + 1, ',') + 1, ','));
        }
        snprintf(what, sizeof what, "quoted, spaced and nan cells at row %d", r);
        one = check_case(rows, 0, what);
        CHECK_MSG(one.st == GELOS_OK && one.m && one.m->n_frames == (size_t)ROWS &&
                      one.m->data[(size_t)r * MARKERS * 3] == 500.0 &&
                      one.m->data[(size_t)r * MARKERS * 3 + 1] == 250.0 &&
                      isnan(one.m->data[(size_t)r * MARKERS * 3 + 2]),
                  "%s", what);
        release(&one);

        /* an extra cell, a missing cell */
        snprintf(line, sizeof line, "%s,7", orig);
        snprintf(what, sizeof what, "extra cell at row %d", r);
        one = check_case(rows, 0, what);
        CHECK_MSG(one.st == GELOS_ERR_FORMAT && one.d.line == (unsigned long)(HEADER_LINES + 1 + r),
                  "%s: line %lu: %s", what, one.d.line, one.d.message);
        release(&one);
        snprintf(line, sizeof line, "%.*s", (int)(strrchr(orig, ',') - orig), orig);
        snprintf(what, sizeof what, "short row %d", r);
        one = check_case(rows, 0, what);
        if (r == ROWS - 1)
            CHECK_MSG(one.st == GELOS_OK && one.m && one.m->n_frames == (size_t)ROWS - 1 &&
                          one.d.n_warn,
                      "%s: the cut last row is dropped with a warning", what);
        else
            CHECK_MSG(one.st == GELOS_ERR_FORMAT &&
                          one.d.line == (unsigned long)(HEADER_LINES + 1 + r),
                      "%s: line %lu: %s", what, one.d.line, one.d.message);
        release(&one);
        rows[r] = orig;
        (void)buf;
    }
    for (int r = 0; r < ROWS_MAX; r++)
        free(rows[r]);
    free(rows);
    printf("test_motive_threads: %d checks, %d failed\n", tu_checks, tu_failures);
    return tu_failures ? 1 : 0;
}
