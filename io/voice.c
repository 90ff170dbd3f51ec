/* Voices: the data model's checks, HTS tree text, and gelos's own model
 * file.
 *
 * gelos model file, version 1. Text, '\n' line ends (a '\r' before one is
 * dropped when reading), one item per line, words separated by spaces;
 * every number is written by gelos_fmt_double (the shortest decimal that
 * reads back as the same double, '.' whatever the locale) or as a decimal
 * integer, so a voice written and read back is the same bits. Layout, in
 * this order (S = states, L = vector length, W = windows of a stream):
 *
 *   gelos-voice 1
 *   version 1.0                   format_version (one word, may be absent)
 *   name <text>                   the rest of the line after one space
 *   comment <text>                the same
 *   sampling_frequency 100
 *   frame_period 1
 *   rate 100                      frames per second
 *   states 5
 *   questions Q                   then Q lines, question i is line i (0-based):
 *   QS "name" { "pat","pat" }     names and patterns quoted, as HHEd writes them
 *   gv_off N "pat" ...            GV_OFF_CONTEXT: N quoted patterns on the line
 *   duration                      the duration model:
 *   tree NODES PDFS               a tree (below) ...
 *   pdf m_1 .. m_S v_1 .. v_S     ... and PDFS lines of 2S numbers (frames)
 *   streams K                     then per stream:
 *   stream NAME                   one word
 *   vector_length L
 *   windows W                     then W lines (the static window first):
 *   win N c_1 .. c_N              N odd, coefficients centred
 *   msd 0|1
 *   state s                       for s = 1..S: the state's tree and its pdfs,
 *   tree NODES PDFS
 *   pdf ...                       2LW numbers (means, then variances), then
 *                                 the MSD weight when msd is 1
 *   gv 0|1                        use_gv, then the GV tree and its pdfs (which
 *   tree NODES PDFS               may be "tree 0 0" when the stream has none)
 *   pdf ...                       2L numbers
 *   end
 *
 * A tree is its header line and NODES node lines, node i on line i
 * (0-based, nodes[0] the root): "q QUESTION NO YES" for a question node
 * (QUESTION an index into the questions, NO and YES node indices), "leaf
 * PDF" for a leaf (a 0-based index into the tree's pdfs). Nothing else:
 * no blank lines, no comments; the reader checks every count, index and
 * variance and says where it is wrong. */
#include <math.h>
#include <stdarg.h>
#include <string.h>

#include "gelos_text.h"
#include "voice_impl.h"

void gelos_voice_init(gelos_voice *v)
{
    memset(v, 0, sizeof *v);
}

static void vstream_free(gelos_vstream *s, size_t n_states)
{
    size_t i;
    if (s->trees)
        for (i = 0; i < n_states; i++)
            gelos_tree_free(&s->trees[i]);
    if (s->pdf)
        for (i = 0; i < n_states; i++)
            gelos_free(s->pdf[i]);
    gelos_free(s->trees);
    gelos_free(s->pdf);
    gelos_tree_free(&s->gv_tree);
    gelos_free(s->gv_pdf);
}

void gelos_voice_free(gelos_voice *v)
{
    size_t i;
    if (!v)
        return;
    gelos_hts_qset_free(&v->questions);
    gelos_tree_free(&v->dur_tree);
    gelos_free(v->dur_pdf);
    if (v->streams)
        for (i = 0; i < v->n_streams; i++)
            vstream_free(&v->streams[i], v->n_states);
    gelos_free(v->streams);
    if (v->gv_off)
        for (i = 0; i < v->n_gv_off; i++)
            gelos_free(v->gv_off[i]);
    gelos_free(v->gv_off);
    memset(v, 0, sizeof *v);
}

/* ---- checks ------------------------------------------------------------------ */

/* Where a check failed: "stream 'face', state 3" and the like. */
typedef struct where {
    char text[96];
} where;

static gelos_status check_tree(const gelos_tree *t, size_t n_questions, const char *at,
                               gelos_diag *d)
{
    unsigned char *seen = NULL, *used = NULL;
    int32_t *stack = NULL;
    size_t top = 0, i;
    gelos_status st = GELOS_OK;

    if (t->n_nodes == 0 || !t->nodes)
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1, "%s: the tree has no node", at);
    if (t->n_pdfs == 0)
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1, "%s: the tree has no pdf", at);
    if (t->n_nodes > INT32_MAX)
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                              "%s: %zu nodes do not fit the int32 node indices", at, t->n_nodes);
    seen = gelos_calloc(t->n_nodes, 1);
    used = gelos_calloc(t->n_pdfs, 1);
    stack = gelos_mallocarray(t->n_nodes, sizeof *stack);
    if (!seen || !used || !stack) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        goto done;
    }
    /* depth first from the root; a node pushed twice is reached twice, so
     * the stack never holds more than n_nodes entries */
    seen[0] = 1;
    stack[top++] = 0;
    while (top) {
        int32_t k = stack[--top];
        const gelos_tree_node *n = &t->nodes[k];
        if (n->question == -1) {
            if (n->pdf < 0 || (size_t)n->pdf >= t->n_pdfs) {
                st = gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                    "%s, node %ld: leaf pdf %ld outside 0..%zu", at, (long)k,
                                    (long)n->pdf, t->n_pdfs - 1);
                goto done;
            }
            if (used[n->pdf]) {
                st = gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                    "%s, node %ld: pdf %ld is the pdf of another leaf too", at,
                                    (long)k, (long)n->pdf);
                goto done;
            }
            used[n->pdf] = 1;
            continue;
        }
        if (n->question < 0 || (size_t)n->question >= n_questions) {
            st = gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                "%s, node %ld: question %ld outside the %zu questions", at, (long)k,
                                (long)n->question, n_questions);
            goto done;
        }
        for (i = 0; i < 2; i++) {
            int32_t c = i ? n->yes : n->no;
            if (c < 0 || (size_t)c >= t->n_nodes) {
                st = gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                    "%s, node %ld: child %ld outside 0..%zu", at, (long)k, (long)c,
                                    t->n_nodes - 1);
                goto done;
            }
            if (seen[c]) {
                st =
                    gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                   "%s, node %ld: node %ld is reached twice", at, (long)k, (long)c);
                goto done;
            }
            seen[c] = 1;
            stack[top++] = c;
        }
    }
    for (i = 0; i < t->n_pdfs; i++)
        if (!used[i]) {
            st = gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                "%s: pdf %zu of %zu is the pdf of no leaf", at, i, t->n_pdfs);
            goto done;
        }
done:
    gelos_free(seen);
    gelos_free(used);
    gelos_free(stack);
    return st;
}

/* n pdfs of `size` doubles: `dims` means, `dims` variances, then `msd`
 * weights (0 or 1). */
static gelos_status check_pdfs(const double *p, size_t n, size_t dims, int msd, const char *at,
                               gelos_diag *d)
{
    size_t i, k, size = 2 * dims + (msd ? 1 : 0);
    if (!p)
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1, "%s: no pdfs", at);
    for (i = 0; i < n; i++) {
        const double *x = p + i * size;
        for (k = 0; k < dims; k++)
            if (!isfinite(x[k]))
                return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                      "%s, pdf %zu: mean %zu is not finite", at, i, k);
        for (k = 0; k < dims; k++)
            if (!(x[dims + k] > 0) || !isfinite(x[dims + k]))
                return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                      "%s, pdf %zu: variance %zu is %g, not positive and finite",
                                      at, i, k, x[dims + k]);
        if (msd && !(x[2 * dims] >= 0 && x[2 * dims] <= 1))
            return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                  "%s, pdf %zu: MSD weight %g outside [0, 1]", at, i, x[2 * dims]);
    }
    return GELOS_OK;
}

/* A NUL within the array, and no control byte before it. */
static int text_ok(const char *s, size_t cap)
{
    size_t i;
    for (i = 0; i < cap && s[i]; i++)
        if ((unsigned char)s[i] < 0x20 || s[i] == 0x7f)
            return 0;
    return i < cap;
}

/* A stream name is a key of STREAM_TYPE and of "VECTOR_LENGTH[name]". */
static int stream_name_ok(const char *s, size_t cap)
{
    size_t i;
    if (!text_ok(s, cap) || !s[0])
        return 0;
    for (i = 0; s[i]; i++)
        if (strchr(" ,[]:\"", s[i]))
            return 0;
    return 1;
}

static int pattern_ok(const char *s)
{
    size_t i;
    if (!s || !s[0])
        return 0;
    for (i = 0; s[i]; i++)
        if ((unsigned char)s[i] <= 0x20 || s[i] == 0x7f || strchr("\",{}", s[i]))
            return 0;
    return 1;
}

/* The voice's texts, rates and number of states. */
static gelos_status check_header(const gelos_voice *v, gelos_diag *d)
{
    if (!text_ok(v->format_version, sizeof v->format_version) ||
        !text_ok(v->name, sizeof v->name) || !text_ok(v->comment, sizeof v->comment) ||
        strchr(v->format_version, ' '))
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                              "the version, name or comment is not a line of text (a control "
                              "byte, no NUL, or a blank in the version)");
    if (!(v->rate > 0) || !isfinite(v->rate) || v->sampling_frequency == 0 || v->frame_period == 0)
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                              "rate %g, sampling frequency %zu, frame period %zu: all must be "
                              "positive",
                              v->rate, v->sampling_frequency, v->frame_period);
    if (v->n_states == 0 || v->n_states > 1000)
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                              "%zu states: expected 1 to 1000", v->n_states);
    return GELOS_OK;
}

/* The questions' names and patterns and the GV-off patterns, each one
 * pattern_ok. */
static gelos_status check_patterns(const gelos_voice *v, gelos_diag *d)
{
    size_t i, j;
    for (i = 0; i < v->questions.n; i++) {
        const gelos_hts_question *q = &v->questions.q[i];
        if (!pattern_ok(q->name) || q->n == 0)
            return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                  "question %zu: a bad name or no pattern", i);
        for (j = 0; j < q->n; j++)
            if (!pattern_ok(q->patterns[j]))
                return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                      "question %zu (%s): pattern %zu is empty or holds a blank, "
                                      "quote, comma or brace",
                                      i, q->name, j);
    }
    for (i = 0; i < v->n_gv_off; i++)
        if (!pattern_ok(v->gv_off[i]))
            return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                  "GV-off pattern %zu is empty or holds a blank, quote, comma "
                                  "or brace",
                                  i);
    return GELOS_OK;
}

/* Stream s's name (distinct from the streams before it), vector length and
 * windows. */
static gelos_status check_stream_shape(const gelos_voice *v, size_t s, gelos_diag *d)
{
    const gelos_vstream *vs = &v->streams[s];
    size_t j, k;
    if (!stream_name_ok(vs->name, sizeof vs->name))
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                              "stream %zu: the name is empty or holds a blank, ',', '[', "
                              "']', ':' or '\"'",
                              s);
    for (j = 0; j < s; j++)
        if (!strcmp(v->streams[j].name, vs->name))
            return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                  "streams %zu and %zu are both named '%s'", j, s, vs->name);
    if (vs->vector_length == 0 || vs->vector_length > 100000 || vs->n_windows == 0 ||
        vs->n_windows > GELOS_VOICE_MAX_WINDOWS)
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                              "stream '%s': vector length %zu, %zu windows (expected 1..%d)",
                              vs->name, vs->vector_length, vs->n_windows, GELOS_VOICE_MAX_WINDOWS);
    for (j = 0; j < vs->n_windows; j++) {
        if (vs->win_len[j] % 2 == 0 || vs->win_len[j] > GELOS_VOICE_MAX_WIN_LEN)
            return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                  "stream '%s', window %zu: %zu coefficients (expected an "
                                  "odd number up to %d)",
                                  vs->name, j, vs->win_len[j], GELOS_VOICE_MAX_WIN_LEN);
        for (k = 0; k < vs->win_len[j]; k++)
            if (!isfinite(vs->win[j][k]))
                return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                      "stream '%s', window %zu: coefficient %zu is not "
                                      "finite",
                                      vs->name, j, k);
    }
    return GELOS_OK;
}

/* Stream vs's trees and pdfs, one per state, and its GV model when it has
 * one. */
static gelos_status check_stream_models(const gelos_voice *v, const gelos_vstream *vs,
                                        gelos_diag *d)
{
    size_t i, j, size;
    gelos_status st;
    where w;
    if (!vs->trees || !vs->pdf)
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1, "stream '%s': no trees or pdfs",
                              vs->name);
    size = gelos_vstream_pdf_size(vs);
    for (i = 0; i < v->n_states; i++) {
        snprintf(w.text, sizeof w.text, "stream '%s', state %zu", vs->name, i + 1);
        if ((st = check_tree(&vs->trees[i], v->questions.n, w.text, d)) != GELOS_OK)
            return st;
        if (gelos_mul_overflow(vs->trees[i].n_pdfs, size, &j))
            return gelos_diag_set(d, GELOS_ERR_OVERFLOW, NULL, 0, 0, -1, "%s: too many pdfs",
                                  w.text);
        if ((st = check_pdfs(vs->pdf[i], vs->trees[i].n_pdfs, vs->vector_length * vs->n_windows,
                             vs->is_msd, w.text, d)) != GELOS_OK)
            return st;
    }
    snprintf(w.text, sizeof w.text, "stream '%s', GV", vs->name);
    if (vs->use_gv || vs->gv_tree.n_nodes || vs->gv_tree.n_pdfs) {
        if ((st = check_tree(&vs->gv_tree, v->questions.n, w.text, d)) != GELOS_OK)
            return st;
        if ((st = check_pdfs(vs->gv_pdf, vs->gv_tree.n_pdfs, vs->vector_length, 0, w.text, d)) !=
            GELOS_OK)
            return st;
    }
    return GELOS_OK;
}

gelos_status gelos_voice_check(const gelos_voice *v, gelos_diag *d)
{
    size_t s;
    gelos_status st;

    if ((st = check_header(v, d)) != GELOS_OK || (st = check_patterns(v, d)) != GELOS_OK)
        return st;
    if ((st = check_tree(&v->dur_tree, v->questions.n, "duration tree", d)) != GELOS_OK)
        return st;
    if ((st = check_pdfs(v->dur_pdf, v->dur_tree.n_pdfs, v->n_states, 0, "duration", d)) !=
        GELOS_OK)
        return st;
    if (v->n_streams == 0 || !v->streams)
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1, "the voice has no stream");
    for (s = 0; s < v->n_streams; s++)
        if ((st = check_stream_shape(v, s, d)) != GELOS_OK ||
            (st = check_stream_models(v, &v->streams[s], d)) != GELOS_OK)
            return st;
    return GELOS_OK;
}

/* ---- byte buffers and HTS tree text ----------------------------------------- */

void gelos_vbuf_free(gelos_vbuf *b)
{
    gelos_free(b->p);
    memset(b, 0, sizeof *b);
}

void gelos_vbuf_put(gelos_vbuf *b, const void *data, size_t n)
{
    if (b->nomem || n == 0)
        return;
    if (n > b->cap - b->n) {
        size_t cap = b->cap ? b->cap : 256, need;
        unsigned char *np;
        if (gelos_add_overflow(b->n, n, &need)) {
            b->nomem = 1;
            return;
        }
        while (cap < need)
            cap = cap > SIZE_MAX / 2 ? need : 2 * cap;
        if (!(np = gelos_reallocarray(b->p, cap, 1))) {
            b->nomem = 1;
            return;
        }
        b->p = np;
        b->cap = cap;
    }
    memcpy(b->p + b->n, data, n);
    b->n += n;
}

void gelos_vbuf_str(gelos_vbuf *b, const char *s)
{
    gelos_vbuf_put(b, s, strlen(s));
}

void gelos_vbuf_printf(gelos_vbuf *b, const char *fmt, ...)
{
    char small[256];
    va_list ap;
    int n;
    va_start(ap, fmt);
    n = vsnprintf(small, sizeof small, fmt, ap);
    va_end(ap);
    if (n < 0) {
        b->nomem = 1;
        return;
    }
    if ((size_t)n < sizeof small) {
        gelos_vbuf_put(b, small, (size_t)n);
        return;
    }
    {
        char *big = gelos_malloc((size_t)n + 1);
        if (!big) {
            b->nomem = 1;
            return;
        }
        va_start(ap, fmt);
        vsnprintf(big, (size_t)n + 1, fmt, ap);
        va_end(ap);
        gelos_vbuf_put(b, big, (size_t)n);
        gelos_free(big);
    }
}

void gelos_vbuf_num(gelos_vbuf *b, double x)
{
    char buf[GELOS_FMT_DOUBLE_MAX];
    gelos_vbuf_put(b, buf, gelos_fmt_double(buf, sizeof buf, x));
}

gelos_status gelos_tree_hts_text(gelos_vbuf *b, const gelos_tree *t, const gelos_hts_qset *qs,
                                 const char *pattern, const char *leaf_prefix, gelos_diag *d)
{
    int32_t *id = NULL, *order = NULL, *stack = NULL;
    size_t n_order = 0, top = 0, i;
    int32_t next_id = 0;
    gelos_status st;

    if ((st = check_tree(t, qs->n, pattern, d)) != GELOS_OK)
        return st;
    gelos_vbuf_printf(b, "%s\n", pattern);
    if (t->nodes[0].question == -1) {
        gelos_vbuf_printf(b, "   \"%s_%ld\"\n", leaf_prefix, (long)t->nodes[0].pdf + 1);
        goto out;
    }
    id = gelos_mallocarray(t->n_nodes, sizeof *id);
    order = gelos_mallocarray(t->n_nodes, sizeof *order);
    stack = gelos_mallocarray(t->n_nodes, sizeof *stack);
    if (!id || !order || !stack) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        goto out;
    }
    /* HHEd numbers the question nodes 0, -1, -2, ...; hts_engine only needs
     * a node's line to follow the line that names it as a child, which a
     * preorder walk gives (the NO branch first, as HHEd lists it). A checked
     * tree reaches each node once, so the stack holds at most n_nodes. */
    stack[top++] = 0;
    while (top) {
        int32_t k = stack[--top];
        const gelos_tree_node *n = &t->nodes[k];
        if (n->question == -1)
            continue;
        id[k] = next_id--;
        order[n_order++] = k;
        stack[top++] = n->yes;
        stack[top++] = n->no;
    }
    gelos_vbuf_str(b, "{\n");
    for (i = 0; i < n_order; i++) {
        const gelos_tree_node *n = &t->nodes[order[i]];
        int32_t c[2];
        size_t k;
        c[0] = n->no;
        c[1] = n->yes;
        gelos_vbuf_printf(b, "%6ld %s", (long)id[order[i]], qs->q[n->question].name);
        for (k = 0; k < 2; k++) {
            const gelos_tree_node *ch = &t->nodes[c[k]];
            if (ch->question == -1)
                gelos_vbuf_printf(b, " \"%s_%ld\"", leaf_prefix, (long)ch->pdf + 1);
            else
                gelos_vbuf_printf(b, " %ld", (long)id[c[k]]);
        }
        gelos_vbuf_str(b, "\n");
    }
    gelos_vbuf_str(b, "}\n");
out:
    if (!st && b->nomem)
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    gelos_free(id);
    gelos_free(order);
    gelos_free(stack);
    return st;
}

gelos_status gelos_tree_write_hts(FILE *f, const gelos_tree *t, const gelos_hts_qset *qs,
                                  const char *pattern, const char *leaf_prefix, gelos_diag *d)
{
    gelos_vbuf b;
    gelos_status st;
    memset(&b, 0, sizeof b);
    st = gelos_tree_hts_text(&b, t, qs, pattern, leaf_prefix, d);
    if (!st && b.n && fwrite(b.p, 1, b.n, f) != b.n)
        st = gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "write error");
    gelos_vbuf_free(&b);
    return st;
}

/* ---- writing the gelos model file ---------------------------------------------- */

static void put_num(FILE *f, double x)
{
    char buf[GELOS_FMT_DOUBLE_MAX];
    gelos_fmt_double(buf, sizeof buf, x);
    fputs(buf, f);
}

static void put_tree(FILE *f, const gelos_tree *t, const double *pdf, size_t size)
{
    size_t i, k;
    fprintf(f, "tree %zu %zu\n", t->n_nodes, t->n_pdfs);
    for (i = 0; i < t->n_nodes; i++) {
        const gelos_tree_node *n = &t->nodes[i];
        if (n->question == -1)
            fprintf(f, "leaf %ld\n", (long)n->pdf);
        else
            fprintf(f, "q %ld %ld %ld\n", (long)n->question, (long)n->no, (long)n->yes);
    }
    for (i = 0; i < t->n_pdfs; i++) {
        fputs("pdf", f);
        for (k = 0; k < size; k++) {
            fputc(' ', f);
            put_num(f, pdf[i * size + k]);
        }
        fputc('\n', f);
    }
}

gelos_status gelos_voice_write_file(FILE *f, const gelos_voice *v, gelos_diag *d)
{
    size_t i, j, s;
    gelos_status st;
    if ((st = gelos_voice_check(v, d)) != GELOS_OK)
        return st;
    fputs("gelos-voice 1\n", f);
    if (v->format_version[0])
        fprintf(f, "version %s\n", v->format_version);
    fprintf(f, "name %s\ncomment %s\n", v->name, v->comment);
    fprintf(f, "sampling_frequency %zu\nframe_period %zu\nrate ", v->sampling_frequency,
            v->frame_period);
    put_num(f, v->rate);
    fprintf(f, "\nstates %zu\nquestions %zu\n", v->n_states, v->questions.n);
    if ((st = gelos_hts_qset_write_file(f, &v->questions, d)) != GELOS_OK)
        return st;
    fprintf(f, "gv_off %zu", v->n_gv_off);
    for (i = 0; i < v->n_gv_off; i++)
        fprintf(f, " \"%s\"", v->gv_off[i]);
    fputs("\nduration\n", f);
    put_tree(f, &v->dur_tree, v->dur_pdf, 2 * v->n_states);
    fprintf(f, "streams %zu\n", v->n_streams);
    for (s = 0; s < v->n_streams; s++) {
        const gelos_vstream *vs = &v->streams[s];
        fprintf(f, "stream %s\nvector_length %zu\nwindows %zu\n", vs->name, vs->vector_length,
                vs->n_windows);
        for (i = 0; i < vs->n_windows; i++) {
            fprintf(f, "win %zu", vs->win_len[i]);
            for (j = 0; j < vs->win_len[i]; j++) {
                fputc(' ', f);
                put_num(f, vs->win[i][j]);
            }
            fputc('\n', f);
        }
        fprintf(f, "msd %d\n", vs->is_msd ? 1 : 0);
        for (i = 0; i < v->n_states; i++) {
            fprintf(f, "state %zu\n", i + 1);
            put_tree(f, &vs->trees[i], vs->pdf[i], gelos_vstream_pdf_size(vs));
        }
        fprintf(f, "gv %d\n", vs->use_gv ? 1 : 0);
        put_tree(f, &vs->gv_tree, vs->gv_pdf, 2 * vs->vector_length);
    }
    fputs("end\n", f);
    if (ferror(f))
        return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "write error");
    return GELOS_OK;
}

static gelos_status voice_fn(FILE *f, const void *ctx, gelos_diag *d)
{
    return gelos_voice_write_file(f, ctx, d);
}

gelos_status gelos_voice_write_path(const char *path, const gelos_voice *v, gelos_diag *d)
{
    return gelos_write_atomic(path, voice_fn, v, d);
}

/* ---- reading the gelos model file ---------------------------------------------- */

typedef struct rd {
    const char *name;
    gelos_cursor all; /* what follows the current line */
    const char *ls;   /* start of the current line */
    gelos_cursor c;   /* in the current line */
    unsigned long line;
    gelos_diag *d;
} rd;

static unsigned long rd_col(const rd *r)
{
    return gelos_cursor_column(&r->c, r->ls);
}

/* The next line, or a "found the end of the file" error naming `what`. */
static gelos_status rd_line(rd *r, const char *what)
{
    gelos_span l;
    if (gelos_cursor_line(&r->all, &l) != GELOS_TEXT_OK)
        return gelos_diag_set(r->d, GELOS_ERR_TRUNCATED, r->name, r->line + 1, 1, -1,
                              "expected %s, found the end of the file", what);
    r->line++;
    r->ls = l.p;
    gelos_cursor_init(&r->c, l.p, l.n);
    return GELOS_OK;
}

static gelos_status rd_err(rd *r, const char *what)
{
    char shown[48];
    gelos_span w;
    gelos_cursor c = r->c;
    gelos_cursor_skip_blanks(&c);
    if (gelos_cursor_eof(&c))
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line,
                              gelos_cursor_column(&c, r->ls), -1,
                              "expected %s, found the end of the line", what);
    w = gelos_cursor_rest(&c);
    if (w.n > 24)
        w.n = 24;
    return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line, gelos_cursor_column(&c, r->ls),
                          -1, "expected %s, found \"%s\"", what,
                          gelos_span_show(w, shown, sizeof shown));
}

/* The next word, after blanks (at least one unless at the line start). */
static int rd_word(rd *r, gelos_span *w, size_t max)
{
    gelos_cursor c = r->c;
    if (c.p != r->ls && gelos_cursor_skip_blanks(&c) == 0)
        return 1;
    if (gelos_cursor_word(&c, w, max) != GELOS_TEXT_OK)
        return 1;
    r->c = c;
    return 0;
}

static gelos_status rd_key(rd *r, const char *key)
{
    gelos_span w;
    gelos_cursor save = r->c;
    char what[48];
    if (rd_word(r, &w, 64) || !gelos_span_eq(w, key)) {
        r->c = save;
        snprintf(what, sizeof what, "'%s'", key);
        return rd_err(r, what);
    }
    return GELOS_OK;
}

static gelos_status rd_size(rd *r, size_t *out, size_t max, const char *what)
{
    gelos_span w;
    gelos_cursor save = r->c;
    char text[96];
    if (rd_word(r, &w, 32) || gelos_span_to_size(w, out, max)) {
        r->c = save;
        snprintf(text, sizeof text, "%s (an integer from 0 to %zu)", what, max);
        return rd_err(r, text);
    }
    return GELOS_OK;
}

static gelos_status rd_double(rd *r, double *out, const char *what)
{
    gelos_span w;
    gelos_cursor save = r->c;
    if (rd_word(r, &w, 400) || gelos_span_to_double(w, out)) {
        r->c = save;
        return rd_err(r, what);
    }
    return GELOS_OK;
}

static gelos_status rd_eol(rd *r)
{
    gelos_cursor_skip_blanks(&r->c);
    if (!gelos_cursor_eof(&r->c))
        return rd_err(r, "the end of the line");
    return GELOS_OK;
}

/* A line "key VALUE" with VALUE an integer up to max. */
static gelos_status rd_key_size(rd *r, const char *key, size_t *out, size_t max)
{
    gelos_status st;
    char what[48];
    snprintf(what, sizeof what, "the line '%s'", key);
    if ((st = rd_line(r, what)) || (st = rd_key(r, key)) || (st = rd_size(r, out, max, key)) ||
        (st = rd_eol(r)))
        return st;
    return GELOS_OK;
}

/* "key <text>": the rest of the line after one space, into buf[cap]. */
static gelos_status rd_text(rd *r, const char *key, char *buf, size_t cap)
{
    gelos_status st;
    gelos_span rest;
    size_t i;
    char what[48];
    snprintf(what, sizeof what, "the line '%s'", key);
    if ((st = rd_line(r, what)) || (st = rd_key(r, key)))
        return st;
    if (!gelos_cursor_eof(&r->c) && gelos_cursor_char(&r->c, ' '))
        return rd_err(r, "a space");
    rest = gelos_cursor_rest(&r->c);
    for (i = 0; i < rest.n; i++)
        if ((unsigned char)rest.p[i] < 0x20 || rest.p[i] == 0x7f) {
            r->c.p = rest.p + i;
            return rd_err(r, "printable text");
        }
    if (rest.n >= cap)
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line, rd_col(r), -1,
                              "expected at most %zu bytes of %s, found %zu", cap - 1, key, rest.n);
    memcpy(buf, rest.p, rest.n);
    buf[rest.n] = 0;
    r->c.p = r->c.end;
    return GELOS_OK;
}

/* A quoted name or pattern: '"', bytes other than '"', '"'. */
static int rd_quoted(rd *r, gelos_span *w)
{
    gelos_cursor c = r->c;
    const char *q;
    if (gelos_cursor_char(&c, '"'))
        return 1;
    q = c.p;
    while (!gelos_cursor_eof(&c) && *c.p != '"')
        c.p++;
    if (gelos_cursor_eof(&c) || c.p == q)
        return 1;
    *w = gelos_span_make(q, (size_t)(c.p - q));
    c.p++;
    r->c = c;
    return 0;
}

static gelos_status rd_nomem(rd *r)
{
    return gelos_diag_set(r->d, GELOS_ERR_NOMEM, r->name, r->line, 0, -1, "out of memory");
}

/* QS "name" { "p1","p2" } */
static gelos_status rd_question(rd *r, gelos_hts_qset *qs)
{
    gelos_span w;
    char *name = NULL, **pats = NULL;
    size_t n = 0, cap = 0, i;
    gelos_status st;
    const char *at;

    if ((st = rd_line(r, "a question (QS line)")) || (st = rd_key(r, "QS")))
        return st;
    gelos_cursor_skip_blanks(&r->c);
    at = r->c.p;
    if (rd_quoted(r, &w))
        return rd_err(r, "a quoted question name");
    if (!(name = gelos_span_dup(w)))
        return rd_nomem(r);
    gelos_cursor_skip_blanks(&r->c);
    if (gelos_cursor_char(&r->c, '{')) {
        st = rd_err(r, "'{'");
        goto done;
    }
    for (;;) {
        gelos_cursor_skip_blanks(&r->c);
        if (rd_quoted(r, &w)) {
            st = rd_err(r, "a quoted pattern");
            goto done;
        }
        if (n == cap) {
            char **np = gelos_grow(pats, &cap, cap + 1, sizeof *np, 8);
            if (!np) {
                st = rd_nomem(r);
                goto done;
            }
            pats = np;
        }
        if (!(pats[n] = gelos_span_dup(w))) {
            st = rd_nomem(r);
            goto done;
        }
        n++;
        gelos_cursor_skip_blanks(&r->c);
        if (!gelos_cursor_char(&r->c, ','))
            continue;
        if (!gelos_cursor_char(&r->c, '}'))
            break;
        st = rd_err(r, "',' or '}'");
        goto done;
    }
    if ((st = rd_eol(r)))
        goto done;
    st = gelos_hts_qset_add(qs, name, (const char *const *)pats, n);
    if (st == GELOS_ERR_INVALID) {
        st = gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line,
                            (unsigned long)(at - r->ls) + 1, -1,
                            "expected a question name and patterns without blanks, quotes, "
                            "commas or braces in question \"%s\"",
                            name);
    } else if (st) {
        st = rd_nomem(r);
    }
done:
    for (i = 0; i < n; i++)
        gelos_free(pats[i]);
    gelos_free(pats);
    gelos_free(name);
    return st;
}

/* Bytes of input left after the current line: bounds every count read, so
 * a few bytes cannot make the reader allocate gigabytes. */
static size_t rd_left(const rd *r)
{
    return gelos_cursor_left(&r->all);
}

/* The line "tree NODES PDFS" into *n_nodes, *n_pdfs and *total (pdfs times
 * size numbers), bounded by what input is left. `allow_empty` admits
 * "tree 0 0"; `at` names the tree. *tree_line is the line's number. */
static gelos_status rd_tree_head(rd *r, size_t size, int allow_empty, const char *at,
                                 size_t *n_nodes, size_t *n_pdfs, size_t *total,
                                 unsigned long *tree_line)
{
    gelos_status st;
    if ((st = rd_line(r, "the line 'tree NODES PDFS'")) || (st = rd_key(r, "tree")))
        return st;
    *tree_line = r->line;
    if ((st = rd_size(r, n_nodes, rd_left(r) / 7 + 1, "the number of nodes")))
        return st;
    if ((st = rd_size(r, n_pdfs, *n_nodes, "the number of pdfs (not above the nodes)")) ||
        (st = rd_eol(r)))
        return st;
    if (*n_nodes == 0 && !allow_empty)
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line, 6, -1,
                              "expected at least one node in the %s tree, found 0", at);
    if (*n_nodes > INT32_MAX || gelos_mul_overflow(*n_pdfs, size, total) ||
        *total > rd_left(r) / 2 + 1)
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line, 6, -1,
                              "%zu nodes and %zu pdfs of %zu numbers do not fit in the %zu "
                              "bytes left",
                              *n_nodes, *n_pdfs, size, rd_left(r));
    return GELOS_OK;
}

/* Node line i of tree t (its n_nodes and n_pdfs set): "leaf PDF" or
 * "q QUESTION NO YES", each index in range. */
static gelos_status rd_node(rd *r, gelos_tree *t, size_t i, size_t n_questions, const char *at)
{
    gelos_tree_node *n = &t->nodes[i];
    gelos_span w;
    size_t q, no, yes, p;
    gelos_status st;
    char what[128];
    snprintf(what, sizeof what, "node %zu of the %s tree", i, at);
    if ((st = rd_line(r, what)))
        return st;
    if (rd_word(r, &w, 8) || !(gelos_span_eq(w, "q") || gelos_span_eq(w, "leaf"))) {
        r->c.p = r->ls;
        return rd_err(r, "'q' or 'leaf'");
    }
    if (gelos_span_eq(w, "leaf")) {
        if (t->n_pdfs == 0)
            return rd_err(r, "no leaf (the tree has no pdf)");
        if ((st = rd_size(r, &p, t->n_pdfs - 1, "a pdf index")) || (st = rd_eol(r)))
            return st;
        n->question = -1;
        n->no = n->yes = -1;
        n->pdf = (int32_t)p;
        return GELOS_OK;
    }
    if (n_questions == 0)
        return rd_err(r, "no question node (the voice has no question)");
    if ((st = rd_size(r, &q, n_questions - 1, "a question index")) ||
        (st = rd_size(r, &no, t->n_nodes - 1, "the NO child's node index")) ||
        (st = rd_size(r, &yes, t->n_nodes - 1, "the YES child's node index")) || (st = rd_eol(r)))
        return st;
    n->question = (int32_t)q;
    n->no = (int32_t)no;
    n->yes = (int32_t)yes;
    n->pdf = -1;
    return GELOS_OK;
}

/* Pdf line i of the `at` tree, "pdf" and `size` numbers, into out[size]:
 * numbers dims..2*dims-1 positive variances, number 2*dims (when size is
 * odd) an MSD weight in [0, 1]. */
static gelos_status rd_pdf(rd *r, size_t i, size_t size, const char *at, double *out)
{
    size_t k, dims = size / 2;
    gelos_status st;
    char what[128];
    snprintf(what, sizeof what, "pdf %zu of the %s tree", i, at);
    if ((st = rd_line(r, what)) || (st = rd_key(r, "pdf")))
        return st;
    for (k = 0; k < size; k++) {
        double x;
        const char *kind = k < dims ? "a mean" : k < 2 * dims ? "a variance" : "an MSD weight";
        gelos_cursor before = r->c;
        if ((st = rd_double(r, &x, kind)))
            return st;
        if ((k >= dims && k < 2 * dims && !(x > 0)) || (k == 2 * dims && !(x >= 0 && x <= 1))) {
            r->c = before;
            return rd_err(r, k < 2 * dims ? "a positive variance" : "an MSD weight in [0, 1]");
        }
        out[k] = x;
    }
    return rd_eol(r);
}

/* "tree NODES PDFS", the node lines, then PDFS "pdf" lines of `size`
 * numbers whose numbers dims..2*dims-1 are variances and number 2*dims
 * (when size is odd) an MSD weight. `allow_empty` admits "tree 0 0" (a
 * stream's absent GV). */
static gelos_status rd_tree(rd *r, gelos_tree *t, double **pdf, size_t size, size_t n_questions,
                            int allow_empty, const char *at)
{
    size_t n_nodes, n_pdfs, i, total;
    unsigned long tree_line;
    gelos_status st;

    memset(t, 0, sizeof *t);
    *pdf = NULL;
    if ((st = rd_tree_head(r, size, allow_empty, at, &n_nodes, &n_pdfs, &total, &tree_line)))
        return st;
    if (n_nodes && !(t->nodes = gelos_calloc(n_nodes, sizeof *t->nodes)))
        return rd_nomem(r);
    t->n_nodes = n_nodes;
    t->n_pdfs = n_pdfs;
    for (i = 0; i < n_nodes; i++)
        if ((st = rd_node(r, t, i, n_questions, at)))
            goto fail;
    if (n_nodes && (st = check_tree(t, n_questions, at, r->d)) != GELOS_OK) {
        if (st != GELOS_ERR_NOMEM) {
            char msg[sizeof r->d->message];
            snprintf(msg, sizeof msg, "%s", r->d ? r->d->message : "");
            st = gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, tree_line, 1, -1,
                                "the tree is not a tree: %s", msg);
        }
        goto fail;
    }
    if (total && !(*pdf = gelos_mallocarray(total, sizeof **pdf))) {
        st = rd_nomem(r);
        goto fail;
    }
    for (i = 0; i < n_pdfs; i++)
        if ((st = rd_pdf(r, i, size, at, *pdf + i * size)))
            goto fail;
    return GELOS_OK;
fail:
    gelos_tree_free(t);
    gelos_free(*pdf);
    *pdf = NULL;
    return st;
}

static gelos_status rd_stream(rd *r, gelos_voice *v, gelos_vstream *vs)
{
    gelos_status st;
    gelos_span w;
    size_t i, k, msd, gv;
    char at[96];

    if ((st = rd_line(r, "the line 'stream NAME'")) || (st = rd_key(r, "stream")))
        return st;
    if (rd_word(r, &w, sizeof vs->name - 1)) {
        return rd_err(r, "a stream name of at most 31 bytes");
    }
    memcpy(vs->name, w.p, w.n);
    vs->name[w.n] = 0;
    if (!stream_name_ok(vs->name, sizeof vs->name)) {
        r->c.p = w.p;
        return rd_err(r, "a stream name without ',', '[', ']', ':' or '\"'");
    }
    for (i = 0; v->streams + i < vs; i++)
        if (!strcmp(v->streams[i].name, vs->name)) {
            r->c.p = w.p;
            return rd_err(r, "a stream name not used before");
        }
    if ((st = rd_eol(r)) || (st = rd_key_size(r, "vector_length", &vs->vector_length, 100000)))
        return st;
    if (vs->vector_length == 0)
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line, 15, -1,
                              "expected a vector length of at least 1, found 0");
    if ((st = rd_key_size(r, "windows", &vs->n_windows, GELOS_VOICE_MAX_WINDOWS)))
        return st;
    if (vs->n_windows == 0)
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line, 9, -1,
                              "expected 1 to %d windows, found 0", GELOS_VOICE_MAX_WINDOWS);
    for (i = 0; i < vs->n_windows; i++) {
        gelos_cursor before;
        if ((st = rd_line(r, "the line 'win N c_1 ... c_N'")) || (st = rd_key(r, "win")))
            return st;
        before = r->c;
        if ((st = rd_size(r, &vs->win_len[i], GELOS_VOICE_MAX_WIN_LEN, "the window length")))
            return st;
        if (vs->win_len[i] % 2 == 0) {
            r->c = before;
            return rd_err(r, "an odd window length");
        }
        for (k = 0; k < vs->win_len[i]; k++)
            if ((st = rd_double(r, &vs->win[i][k], "a window coefficient")))
                return st;
        if ((st = rd_eol(r)))
            return st;
    }
    if ((st = rd_key_size(r, "msd", &msd, 1)))
        return st;
    vs->is_msd = (int)msd;
    if (!(vs->trees = gelos_calloc(v->n_states, sizeof *vs->trees)) ||
        !(vs->pdf = gelos_calloc(v->n_states, sizeof *vs->pdf)))
        return rd_nomem(r);
    for (i = 0; i < v->n_states; i++) {
        size_t s;
        gelos_cursor before;
        if ((st = rd_line(r, "the line 'state N'")) || (st = rd_key(r, "state")))
            return st;
        before = r->c;
        if ((st = rd_size(r, &s, v->n_states, "the state number")))
            return st;
        if (s != i + 1) {
            char what[48];
            r->c = before;
            snprintf(what, sizeof what, "state %zu", i + 1);
            return rd_err(r, what);
        }
        if ((st = rd_eol(r)))
            return st;
        snprintf(at, sizeof at, "stream '%s', state %zu", vs->name, i + 1);
        if ((st = rd_tree(r, &vs->trees[i], &vs->pdf[i], gelos_vstream_pdf_size(vs), v->questions.n,
                          0, at)))
            return st;
    }
    if ((st = rd_key_size(r, "gv", &gv, 1)))
        return st;
    vs->use_gv = (int)gv;
    snprintf(at, sizeof at, "stream '%s', GV", vs->name);
    if ((st =
             rd_tree(r, &vs->gv_tree, &vs->gv_pdf, 2 * vs->vector_length, v->questions.n, !gv, at)))
        return st;
    return GELOS_OK;
}

/* The first line, "gelos-voice 1", and the optional "version V" line after
 * it (into v->format_version). */
static gelos_status rd_magic(rd *r, gelos_voice *v)
{
    gelos_status st;
    gelos_span w;
    gelos_cursor save, peek;

    if ((st = rd_line(r, "the line 'gelos-voice 1'")))
        return st;
    gelos_cursor_skip_bom(&r->c);
    if ((st = rd_key(r, "gelos-voice")))
        return st;
    save = r->c;
    if (rd_word(r, &w, 16) || !gelos_span_eq(w, "1")) {
        r->c = save;
        return rd_err(r, "version 1 of the gelos voice format");
    }
    if ((st = rd_eol(r)))
        return st;
    /* the version line may be absent */
    peek = r->all;
    if (gelos_cursor_lit(&peek, "version ") != GELOS_TEXT_OK)
        return GELOS_OK;
    if ((st = rd_line(r, "the version")) || (st = rd_key(r, "version")))
        return st;
    if (rd_word(r, &w, sizeof v->format_version - 1))
        return rd_err(r, "a version of at most 15 bytes");
    memcpy(v->format_version, w.p, w.n);
    v->format_version[w.n] = 0;
    if (!text_ok(v->format_version, sizeof v->format_version)) {
        r->c.p = w.p;
        return rd_err(r, "a printable version");
    }
    return rd_eol(r);
}

/* name, comment, sampling_frequency, frame_period, rate and states: the
 * rates positive, at least one state. */
static gelos_status rd_globals(rd *r, gelos_voice *v)
{
    gelos_status st;
    if ((st = rd_text(r, "name", v->name, sizeof v->name)) ||
        (st = rd_text(r, "comment", v->comment, sizeof v->comment)) ||
        (st = rd_key_size(r, "sampling_frequency", &v->sampling_frequency, UINT32_MAX)) ||
        (st = rd_key_size(r, "frame_period", &v->frame_period, UINT32_MAX)))
        return st;
    if ((st = rd_line(r, "the line 'rate'")) || (st = rd_key(r, "rate")) ||
        (st = rd_double(r, &v->rate, "the frame rate")) || (st = rd_eol(r)))
        return st;
    if (!(v->rate > 0) || v->sampling_frequency == 0 || v->frame_period == 0)
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line, 6, -1,
                              "expected a positive rate, sampling frequency and frame period, "
                              "found %g, %zu and %zu",
                              v->rate, v->sampling_frequency, v->frame_period);
    if ((st = rd_key_size(r, "states", &v->n_states, 1000)))
        return st;
    if (v->n_states == 0)
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line, 8, -1,
                              "expected at least one state, found 0");
    return GELOS_OK;
}

/* "gv_off N "p1" ... "pN"" into v->gv_off (v->n_gv_off counting those
 * read, for the release on failure). */
static gelos_status rd_gv_off(rd *r, gelos_voice *v)
{
    gelos_status st;
    gelos_span w;
    size_t n, i;
    if ((st = rd_line(r, "the line 'gv_off N ...'")) || (st = rd_key(r, "gv_off")) ||
        (st = rd_size(r, &n, 1u << 16, "the number of GV-off patterns")))
        return st;
    if (n && !(v->gv_off = gelos_calloc(n, sizeof *v->gv_off)))
        return rd_nomem(r);
    for (i = 0; i < n; i++) {
        if (gelos_cursor_skip_blanks(&r->c) == 0 || rd_quoted(r, &w))
            return rd_err(r, "a quoted GV-off pattern");
        if (!(v->gv_off[i] = gelos_span_dup(w)))
            return rd_nomem(r);
        v->n_gv_off++;
        if (!pattern_ok(v->gv_off[i])) {
            r->c.p = w.p;
            return rd_err(r, "a pattern without blanks, commas or braces");
        }
    }
    return rd_eol(r);
}

/* The whole file, in its order: the magic line, the globals, the
 * questions, the GV-off patterns, the duration model, the streams and
 * "end" as the last line. */
static gelos_status rd_voice(rd *r, gelos_voice *v)
{
    gelos_status st;
    size_t n, i;
    gelos_span w;

    if ((st = rd_magic(r, v)) || (st = rd_globals(r, v)))
        return st;
    if ((st = rd_key_size(r, "questions", &n, rd_left(r) / 12)))
        return st;
    for (i = 0; i < n; i++)
        if ((st = rd_question(r, &v->questions)))
            return st;
    if ((st = rd_gv_off(r, v)) || (st = rd_line(r, "the line 'duration'")) ||
        (st = rd_key(r, "duration")) || (st = rd_eol(r)))
        return st;
    if ((st =
             rd_tree(r, &v->dur_tree, &v->dur_pdf, 2 * v->n_states, v->questions.n, 0, "duration")))
        return st;
    if ((st = rd_key_size(r, "streams", &n, 64)))
        return st;
    if (n == 0)
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line, 9, -1,
                              "expected at least one stream, found 0");
    if (!(v->streams = gelos_calloc(n, sizeof *v->streams)))
        return rd_nomem(r);
    v->n_streams = n;
    for (i = 0; i < n; i++)
        if ((st = rd_stream(r, v, &v->streams[i])))
            return st;
    if ((st = rd_line(r, "the line 'end'")) || (st = rd_key(r, "end")) || (st = rd_eol(r)))
        return st;
    if (!gelos_cursor_eof(&r->all)) {
        gelos_cursor_line(&r->all, &w);
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->name, r->line + 1, 1, -1,
                              "expected the end of the file after 'end', found more lines");
    }
    return GELOS_OK;
}

gelos_status gelos_voice_read_src(gelos_src *s, gelos_voice *v, gelos_diag *d)
{
    const char *name = gelos_src_name(s);
    const unsigned char *data = gelos_src_data(s);
    unsigned char *own = NULL;
    uint64_t size = gelos_src_size(s);
    gelos_status st;
    rd r;

    gelos_voice_init(v);
    if (size > ((uint64_t)1 << 31))
        return gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, name, 0, 0, -1,
                              "a voice file of %llu bytes: at most 2 GiB are read",
                              (unsigned long long)size);
    if (!data) {
        if (gelos_src_seek(s, 0) != GELOS_OK)
            return gelos_diag_set(d, GELOS_ERR_IO, name, 0, 0, -1, "cannot seek");
        if (!(own = gelos_malloc((size_t)size + 1)))
            return gelos_diag_set(d, GELOS_ERR_NOMEM, name, 0, 0, -1, "out of memory");
        if (gelos_src_read(s, own, (size_t)size) != (size_t)size) {
            gelos_free(own);
            return gelos_diag_set(d, GELOS_ERR_IO, name, 0, 0, -1, "read error");
        }
        data = own;
    }
    memset(&r, 0, sizeof r);
    r.name = name;
    r.d = d;
    gelos_cursor_init(&r.all, (const char *)data, (size_t)size);
    st = rd_voice(&r, v);
    if (!st && (st = gelos_voice_check(v, d)) != GELOS_OK && st != GELOS_ERR_NOMEM) {
        /* what the line checks above cannot see (a control byte in a
         * pattern, say) */
        char msg[sizeof d->message];
        snprintf(msg, sizeof msg, "%s", d ? d->message : "");
        st = gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, -1, "not a valid voice: %s", msg);
    }
    gelos_free(own);
    if (st)
        gelos_voice_free(v);
    return st;
}

static gelos_status gelos_voice_src_door(gelos_src *s, void *out, gelos_diag *d)
{
    return gelos_voice_read_src(s, out, d);
}

gelos_status gelos_voice_read_path(const char *path, gelos_voice *v, gelos_diag *d)
{
    gelos_voice_init(v);
    return gelos_read_path(path, gelos_voice_src_door, v, d);
}

gelos_status gelos_voice_read_file(FILE *f, const char *name, gelos_voice *v, gelos_diag *d)
{
    gelos_voice_init(v);
    return gelos_read_file(f, name, gelos_voice_src_door, v, d);
}

gelos_status gelos_voice_read_mem(const void *data, size_t n, const char *name, gelos_voice *v,
                                  gelos_diag *d)
{
    gelos_voice_init(v);
    return gelos_read_mem(data, n, name, gelos_voice_src_door, v, d);
}
