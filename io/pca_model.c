/* PCA model files (.txt), written by `gelos segment` as pca_face.txt and
 * pca_head.txt.
 *
 * UTF-8 text, one record per line, fields separated by blanks, '#' starting
 * a comment line. Records come in this order, each exactly once except pc:
 *
 *   gelos-pca 1                    magic and format version
 *   kind WORD                      "face", "head", ...
 *   dim N                          input dimensions, >= 1
 *   components K                   stored components, 1..N
 *   frames N                       frames the model was fitted on
 *   total_variance V               sum of all N component variances
 *   names W1 .. WN                 dimension names (no blanks)
 *   scale S1 .. SN                 factor applied to raw values first, > 0
 *   mean M1 .. MN                  mean of the scaled values
 *   variance V1 .. VK              component variances, descending
 *   pc I C1 .. CN                  component I (1..K in order), unit norm
 *   end
 *
 * Numbers are written as %.17g with '.' whatever the locale (so they read
 * back exactly) and parsed locale-independently.
 */
#include <math.h>
#include <string.h>

#include "gelos_pca.h"
#include "gelos_text.h"

#define MAX_DIM 100000
#define MAX_WORD 256

void gelos_pca_model_free(gelos_pca_model *m)
{
    size_t i;
    if (!m)
        return;
    if (m->names)
        for (i = 0; i < m->dim; i++)
            gelos_free(m->names[i]);
    gelos_free(m->names);
    gelos_free(m->kind);
    gelos_free(m->scale);
    gelos_free(m->mean);
    gelos_free(m->variance);
    gelos_free(m->components);
    memset(m, 0, sizeof *m);
}

gelos_status gelos_pca_model_alloc(gelos_pca_model *m, const char *kind, size_t dim, size_t n_comp)
{
    size_t i, nc;
    memset(m, 0, sizeof *m);
    if (dim == 0 || n_comp == 0 || n_comp > dim || dim > MAX_DIM)
        return GELOS_ERR_INVALID;
    if (gelos_mul_overflow(dim, n_comp, &nc))
        return GELOS_ERR_OVERFLOW;
    m->dim = dim;
    m->n_comp = n_comp;
    m->kind = gelos_strdup(kind ? kind : "pca");
    m->names = gelos_calloc(dim, sizeof *m->names);
    m->scale = gelos_mallocarray(dim, sizeof *m->scale);
    m->mean = gelos_calloc(dim, sizeof *m->mean);
    m->variance = gelos_calloc(n_comp, sizeof *m->variance);
    m->components = gelos_calloc(nc, sizeof *m->components);
    if (!m->kind || !m->names || !m->scale || !m->mean || !m->variance || !m->components)
        goto fail;
    for (i = 0; i < dim; i++) {
        m->scale[i] = 1.0;
        if (!(m->names[i] = gelos_asprintf("d%zu", i + 1)))
            goto fail;
    }
    return GELOS_OK;
fail:
    gelos_pca_model_free(m);
    return GELOS_ERR_NOMEM;
}

void gelos_pca_model_project(const gelos_pca_model *m, const double *x, size_t k, double *pc)
{
    size_t c, j;
    for (c = 0; c < k && c < m->n_comp; c++) {
        const double *row = m->components + c * m->dim;
        double s = 0;
        for (j = 0; j < m->dim; j++)
            s += row[j] * (x[j] * m->scale[j] - m->mean[j]);
        pc[c] = s;
    }
}

void gelos_pca_model_reconstruct(const gelos_pca_model *m, const double *pc, size_t k, double *x)
{
    size_t c, j;
    for (j = 0; j < m->dim; j++)
        x[j] = m->mean[j];
    for (c = 0; c < k && c < m->n_comp; c++) {
        const double *row = m->components + c * m->dim;
        for (j = 0; j < m->dim; j++)
            x[j] += pc[c] * row[j];
    }
    for (j = 0; j < m->dim; j++)
        x[j] /= m->scale[j];
}

gelos_status gelos_pca_model_validate(const gelos_pca_model *m, gelos_diag *d)
{
    size_t i, j;
    if (!m || m->dim == 0 || m->n_comp == 0 || m->n_comp > m->dim || !m->mean || !m->scale ||
        !m->variance || !m->components || !m->names || !m->kind)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "PCA model: missing arrays or dimensions out of range");
    for (j = 0; j < m->dim; j++) {
        if (!m->names[j] || !*m->names[j])
            return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                  "PCA model: dimension %zu has no name", j + 1);
        if (!isfinite(m->mean[j]) || !(m->scale[j] > 0) || !isfinite(m->scale[j]))
            return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                  "PCA model: dimension %zu: non-finite mean or scale not > 0",
                                  j + 1);
    }
    for (i = 0; i < m->n_comp; i++) {
        double nn = 0;
        if (!isfinite(m->variance[i]) || m->variance[i] < 0 ||
            (i && m->variance[i] > m->variance[i - 1] * (1 + 1e-12)))
            return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                  "PCA model: variance %zu is negative, non-finite or larger "
                                  "than the one before",
                                  i + 1);
        for (j = 0; j < m->dim; j++)
            nn += m->components[i * m->dim + j] * m->components[i * m->dim + j];
        if (!(fabs(nn - 1.0) < 1e-6))
            return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                  "PCA model: component %zu has norm %g, expected 1", i + 1,
                                  sqrt(nn));
    }
    return GELOS_OK;
}

/* ---- writer ------------------------------------------------------------- */

static void put_vec(FILE *f, const char *key, const double *v, size_t n)
{
    char buf[GELOS_FMT_DOUBLE_MAX];
    size_t i;
    fputs(key, f);
    for (i = 0; i < n; i++) {
        gelos_fmt_double_g(buf, sizeof buf, v[i], 17);
        fprintf(f, " %s", buf);
    }
    fputc('\n', f);
}

gelos_status gelos_pca_model_write_file(FILE *f, const gelos_pca_model *m, gelos_diag *d)
{
    char num[GELOS_FMT_DOUBLE_MAX];
    size_t i;
    gelos_status st = gelos_pca_model_validate(m, d);
    if (st)
        return st;
    for (i = 0; i < m->dim; i++) {
        const char *s;
        for (s = m->names[i]; *s; s++)
            if (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r')
                return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                      "PCA model: dimension name '%s' holds a blank", m->names[i]);
    }
    fprintf(f, "gelos-pca 1\n# pc = components * (x * scale - mean); x = (mean + "
               "components^T pc) / scale\n");
    fprintf(f, "kind %s\ndim %zu\ncomponents %zu\nframes %zu\n", m->kind, m->dim, m->n_comp,
            m->n_frames);
    gelos_fmt_double_g(num, sizeof num, m->total_variance, 17);
    fprintf(f, "total_variance %s\n", num);
    fputs("names", f);
    for (i = 0; i < m->dim; i++)
        fprintf(f, " %s", m->names[i]);
    fputc('\n', f);
    put_vec(f, "scale", m->scale, m->dim);
    put_vec(f, "mean", m->mean, m->dim);
    put_vec(f, "variance", m->variance, m->n_comp);
    for (i = 0; i < m->n_comp; i++) {
        fprintf(f, "pc %zu", i + 1);
        put_vec(f, "", m->components + i * m->dim, m->dim);
    }
    fputs("end\n", f);
    if (ferror(f))
        return gelos_diag_set(d, GELOS_ERR_IO, "", 0, 0, -1, "write failed");
    return GELOS_OK;
}

static gelos_status write_cb(FILE *f, const void *ctx, gelos_diag *d)
{
    return gelos_pca_model_write_file(f, ctx, d);
}

gelos_status gelos_pca_model_write_path(const char *path, const gelos_pca_model *m, gelos_diag *d)
{
    return gelos_write_atomic(path, write_cb, m, d);
}

/* ---- reader ------------------------------------------------------------- */

typedef struct reader {
    gelos_src *s;
    const char *name;
    unsigned long lineno;
    const char *line;
    size_t len;
    gelos_cursor c;
    gelos_diag *d;
} reader;

/* Next non-comment, non-blank line; 0 at the end, -1 on failure. */
static int next_line(reader *r)
{
    for (;;) {
        int k = gelos_src_getline(r->s, &r->line, &r->len);
        if (k <= 0)
            return k;
        r->lineno++;
        gelos_cursor_init(&r->c, r->line, r->len);
        gelos_cursor_skip_blanks(&r->c);
        if (!gelos_cursor_eof(&r->c) && *r->c.p != '#')
            return 1;
    }
}

static gelos_status err_here(reader *r, gelos_status st, const char *what)
{
    char shown[64];
    gelos_span rest = gelos_cursor_rest(&r->c);
    gelos_cursor tmp = r->c;
    gelos_span w;
    if (gelos_cursor_word(&tmp, &w, 10000) == 0)
        rest = w;
    return gelos_diag_set(r->d, st, r->name, r->lineno, gelos_cursor_column(&r->c, r->line), -1,
                          "expected %s, found %s", what,
                          gelos_cursor_eof(&r->c) ? "the end of the line"
                                                  : gelos_span_show(rest, shown, sizeof shown));
}

/* Read the next record and check its key. */
static gelos_status expect_key(reader *r, const char *key)
{
    gelos_span w;
    int k = next_line(r);
    char what[80];
    if (k < 0)
        return gelos_diag_set(r->d, GELOS_ERR_IO, r->name, r->lineno, 0, -1, "read failed");
    snprintf(what, sizeof what, "a '%s' record", key);
    if (k == 0)
        return gelos_diag_set(r->d, GELOS_ERR_TRUNCATED, r->name, r->lineno + 1, 0, -1,
                              "expected %s, found the end of the file", what);
    {
        gelos_cursor save = r->c;
        if (gelos_cursor_word(&r->c, &w, MAX_WORD) || !gelos_span_eq(w, key)) {
            r->c = save;
            return err_here(r, GELOS_ERR_FORMAT, what);
        }
    }
    return GELOS_OK;
}

static gelos_status field_word(reader *r, gelos_span *w, const char *what)
{
    gelos_cursor_skip_blanks(&r->c);
    if (gelos_cursor_word(&r->c, w, MAX_WORD))
        return err_here(r, GELOS_ERR_FORMAT, what);
    return GELOS_OK;
}

static gelos_status field_double(reader *r, double *v)
{
    gelos_span w;
    gelos_cursor save;
    gelos_cursor_skip_blanks(&r->c);
    save = r->c;
    if (gelos_cursor_word(&r->c, &w, 512) || gelos_span_to_double(w, v)) {
        r->c = save;
        return err_here(r, GELOS_ERR_FORMAT, "a number");
    }
    return GELOS_OK;
}

static gelos_status field_size(reader *r, size_t *v, size_t max)
{
    gelos_span w;
    gelos_cursor save;
    gelos_cursor_skip_blanks(&r->c);
    save = r->c;
    if (gelos_cursor_word(&r->c, &w, 64) || gelos_span_to_size(w, v, max)) {
        r->c = save;
        return err_here(r, GELOS_ERR_FORMAT, "a count");
    }
    return GELOS_OK;
}

static gelos_status line_end(reader *r)
{
    gelos_cursor_skip_blanks(&r->c);
    if (!gelos_cursor_eof(&r->c))
        return err_here(r, GELOS_ERR_FORMAT, "the end of the line");
    return GELOS_OK;
}

static gelos_status read_vec(reader *r, const char *key, double *v, size_t n)
{
    size_t i;
    gelos_status st = expect_key(r, key);
    for (i = 0; i < n && !st; i++)
        st = field_double(r, &v[i]);
    return st ? st : line_end(r);
}

/* The head records, "gelos-pca 1" to "total_variance", into *kind (fresh;
 * the caller frees it, also on failure), *dim, *nc, *frames and *tv: 1 <=
 * components <= dim. GELOS_ERR_NOMEM without a message. */
static gelos_status read_head(reader *r, char **kind, size_t *dim, size_t *nc, size_t *frames,
                              double *tv)
{
    gelos_span w;
    size_t version;
    gelos_status st;
    if ((st = expect_key(r, "gelos-pca")) || (st = field_size(r, &version, 1000)))
        return st;
    if (version != 1)
        return gelos_diag_set(r->d, GELOS_ERR_UNSUPPORTED, r->name, r->lineno, 0, -1,
                              "PCA model format version %zu, gelos reads version 1", version);
    if ((st = line_end(r)) || (st = expect_key(r, "kind")) || (st = field_word(r, &w, "a word")))
        return st;
    if (!(*kind = gelos_span_dup(w)))
        return GELOS_ERR_NOMEM;
    if ((st = line_end(r)) || (st = expect_key(r, "dim")) || (st = field_size(r, dim, MAX_DIM)) ||
        (st = line_end(r)) || (st = expect_key(r, "components")) ||
        (st = field_size(r, nc, MAX_DIM)) || (st = line_end(r)))
        return st;
    if (*dim == 0 || *nc == 0 || *nc > *dim)
        return gelos_diag_set(r->d, GELOS_ERR_RANGE, r->name, r->lineno, 0, -1,
                              "components %zu with dim %zu: expected 1 <= components <= dim", *nc,
                              *dim);
    if ((st = expect_key(r, "frames")) || (st = field_size(r, frames, SIZE_MAX)) ||
        (st = line_end(r)) || (st = expect_key(r, "total_variance")) ||
        (st = field_double(r, tv)) || (st = line_end(r)))
        return st;
    return GELOS_OK;
}

/* The "names" record: one word per dimension into m->names. */
static gelos_status read_names(reader *r, gelos_pca_model *m)
{
    gelos_span w;
    size_t i;
    gelos_status st;
    if ((st = expect_key(r, "names")))
        return st;
    for (i = 0; i < m->dim; i++) {
        char *nm;
        if ((st = field_word(r, &w, "a dimension name")))
            return st;
        if (!(nm = gelos_span_dup(w)))
            return GELOS_ERR_NOMEM;
        gelos_free(m->names[i]);
        m->names[i] = nm;
    }
    return line_end(r);
}

/* The "pc K" records, K from 1 to the number of components, each a row of
 * m->components. */
static gelos_status read_components(reader *r, gelos_pca_model *m)
{
    size_t i, j, idx;
    gelos_status st;
    for (i = 0; i < m->n_comp; i++) {
        if ((st = expect_key(r, "pc")) || (st = field_size(r, &idx, MAX_DIM)))
            return st;
        if (idx != i + 1)
            return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->lineno, 0, -1,
                                  "expected component %zu, found component %zu", i + 1, idx);
        for (j = 0; j < m->dim; j++)
            if ((st = field_double(r, &m->components[i * m->dim + j])))
                return st;
        if ((st = line_end(r)))
            return st;
    }
    return GELOS_OK;
}

gelos_status gelos_pca_model_read_src(gelos_src *s, gelos_pca_model *m, gelos_diag *d)
{
    reader r;
    size_t dim = 0, nc = 0, frames = 0;
    double tv = 0;
    char *kind = NULL;
    gelos_status st;
    gelos_diag vd;

    memset(m, 0, sizeof *m);
    memset(&r, 0, sizeof r);
    r.s = s;
    r.name = gelos_src_name(s);
    r.d = d;

    if ((st = read_head(&r, &kind, &dim, &nc, &frames, &tv)))
        goto fail;
    st = gelos_pca_model_alloc(m, kind, dim, nc);
    if (st) {
        gelos_diag_set(d, st, r.name, r.lineno, 0, -1, "out of memory");
        goto fail;
    }
    m->n_frames = frames;
    m->total_variance = tv;
    if ((st = read_names(&r, m)) || (st = read_vec(&r, "scale", m->scale, dim)) ||
        (st = read_vec(&r, "mean", m->mean, dim)) ||
        (st = read_vec(&r, "variance", m->variance, nc)) || (st = read_components(&r, m)))
        goto fail;
    if ((st = expect_key(&r, "end")) || (st = line_end(&r)))
        goto fail;
    gelos_diag_init(&vd);
    st = gelos_pca_model_validate(m, &vd);
    if (st) {
        gelos_diag_set(d, st, r.name, 0, 0, -1, "%s", vd.message);
        goto fail;
    }
    gelos_free(kind);
    return GELOS_OK;
fail:
    if (st == GELOS_ERR_NOMEM)
        gelos_diag_set(d, st, r.name, r.lineno, 0, -1, "out of memory");
    gelos_free(kind);
    gelos_pca_model_free(m);
    return st;
}

static gelos_status pca_model_read(gelos_src *s, void *m, gelos_diag *d)
{
    return gelos_pca_model_read_src(s, m, d);
}

GELOS_READER_DOORS(gelos_pca_model, gelos_pca_model, pca_model_read)
