/* .htsvoice files, hts_engine API 1.10 (HTS_model.c, HTS_ModelSet_load).
 *
 * A text header of KEY:value lines, '\n' ended, in four sections:
 *
 *   [GLOBAL]
 *   HTS_VOICE_VERSION:1.0
 *   SAMPLING_FREQUENCY:100          FRAME_PERIOD:1 makes 100 frames a second
 *   FRAME_PERIOD:1
 *   NUM_STATES:5                    emitting states, shared by every stream
 *   NUM_STREAMS:2
 *   STREAM_TYPE:face,pad            the stream names, in stream order
 *   FULLCONTEXT_FORMAT:face         gelos keeps the voice's name here
 *   FULLCONTEXT_VERSION:1.0
 *   GV_OFF_CONTEXT:"*-sil+*","*-pau+*"   (optional) labels without GV
 *   COMMENT:text
 *   [STREAM]                        per stream, the name in brackets:
 *   VECTOR_LENGTH[face]:4           statics per frame
 *   IS_MSD[face]:0
 *   NUM_WINDOWS[face]:3
 *   USE_GV[face]:0
 *   OPTION[face]:                   must be there: hts_engine's program
 *                                   crashes without OPTION of its first stream
 *   [POSITION]                      inclusive byte ranges, counted from the
 *   DURATION_PDF:0-123              first byte after the [DATA] line
 *   DURATION_TREE:124-456
 *   STREAM_WIN[face]:457-461,462-476,477-489   one range per window
 *   STREAM_PDF[face]:...
 *   STREAM_TREE[face]:...           (optional: one pdf for every state)
 *   GV_PDF[face]:...                (optional; needed when USE_GV is 1)
 *   GV_TREE[face]:...               (optional)
 *   [DATA]
 *
 * In [DATA], little-endian:
 *   pdfs: one uint32 leaf count per tree, in the tree text's order, then
 *     every tree's pdfs as float32: VECTOR_LENGTH x NUM_WINDOWS means, as
 *     many variances, then the MSD weight when IS_MSD. Durations: NUM_STATES
 *     means then variances (frames), one tree. GV: VECTOR_LENGTH means then
 *     variances, one tree.
 *   trees: text. QS "name" { "pat","pat" } lines (the questions the trees
 *     ask), then per tree "{*}[s]" (s = 2 .. NUM_STATES+1, HTK's state
 *     numbers; durations and GV use [2]) and either a leaf name or
 *     "{" lines "id question no yes" "}". Node ids 0 (the root), -1, -2, ...;
 *     a child is a node id or a leaf name whose trailing integer is its
 *     1-based pdf; NO then YES. hts_engine's tokenizer splits on space and
 *     newline only and takes a double-quoted token whole.
 *   windows: text "N c_1 ... c_N".
 *
 * gelos writes every question of the voice into every tree text, so a
 * voice read back has the same question set in the same order; when
 * reading, the question sets of the tree texts are merged by name (a name
 * given two different pattern lists is refused). OPTION values and
 * FULLCONTEXT_VERSION are not kept. */
#include <math.h>
#include <stdarg.h>
#include <string.h>

#include "gelos_text.h"
#include "voice_impl.h"

/* ---- writing ------------------------------------------------------------------ */

static void put_u32(gelos_vbuf *b, uint32_t v)
{
    unsigned char x[4];
    x[0] = (unsigned char)v;
    x[1] = (unsigned char)(v >> 8);
    x[2] = (unsigned char)(v >> 16);
    x[3] = (unsigned char)(v >> 24);
    gelos_vbuf_put(b, x, 4);
}

/* x as a little-endian float32; 0 when x does not fit one (or a variance
 * would become 0). */
static int put_f32(gelos_vbuf *b, double x, int positive)
{
    float f = (float)x;
    uint32_t u;
    if (!isfinite(f) || (positive && !(f > 0)))
        return 0;
    memcpy(&u, &f, 4);
    put_u32(b, u);
    return 1;
}

/* Trees' pdfs: leaf counts, then the pdfs of `size` doubles (variances at
 * [dims, 2 dims)). */
static gelos_status put_pdfs(gelos_vbuf *b, size_t n_trees, const gelos_tree *const *trees,
                             const double *const *pdf, size_t size, size_t dims, const char *what,
                             gelos_diag *d)
{
    size_t t, i, k;
    for (t = 0; t < n_trees; t++) {
        if (trees[t]->n_pdfs > UINT32_MAX)
            return gelos_diag_set(d, GELOS_ERR_RANGE, NULL, 0, 0, -1,
                                  "%s: %zu pdfs do not fit the uint32 count", what,
                                  trees[t]->n_pdfs);
        put_u32(b, (uint32_t)trees[t]->n_pdfs);
    }
    for (t = 0; t < n_trees; t++)
        for (i = 0; i < trees[t]->n_pdfs; i++)
            for (k = 0; k < size; k++)
                if (!put_f32(b, pdf[t][i * size + k], k >= dims && k < 2 * dims))
                    return gelos_diag_set(d, GELOS_ERR_RANGE, NULL, 0, 0, -1,
                                          "%s, tree %zu, pdf %zu: value %zu (%g) does not fit "
                                          "a float32%s",
                                          what, t + 1, i, k, pdf[t][i * size + k],
                                          k >= dims && k < 2 * dims ? " as a positive variance"
                                                                    : "");
    return GELOS_OK;
}

static void put_window(gelos_vbuf *b, const double *c, size_t n)
{
    size_t i;
    gelos_vbuf_printf(b, "%zu", n);
    for (i = 0; i < n; i++) {
        gelos_vbuf_str(b, " ");
        gelos_vbuf_num(b, c[i]);
    }
    gelos_vbuf_str(b, "\n");
}

typedef struct range {
    size_t a, b; /* [a, b] in [DATA] */
} range;

/* Marks where a blob ends in the data buffer. */
static range blob_end(const gelos_vbuf *data, size_t start)
{
    range r;
    r.a = start;
    r.b = data->n - 1;
    return r;
}

static gelos_status put_qs(gelos_vbuf *b, const gelos_hts_qset *qs)
{
    size_t i, k;
    for (i = 0; i < qs->n; i++) {
        gelos_vbuf_printf(b, "QS \"%s\" { ", qs->q[i].name);
        for (k = 0; k < qs->q[i].n; k++)
            gelos_vbuf_printf(b, "%s\"%s\"", k ? "," : "", qs->q[i].patterns[k]);
        gelos_vbuf_str(b, " }\n");
    }
    gelos_vbuf_str(b, "\n");
    return GELOS_OK;
}

#define PAD_NAME "pad"

typedef struct wstream {
    range win[GELOS_VOICE_MAX_WINDOWS], pdf, tree, gv_pdf, gv_tree;
    int has_tree, has_gv;
} wstream;

/* A voice being laid out: its streams (with the padding stream, index
 * v->n_streams, when ns is one more), where each blob of [DATA] landed,
 * and scratch arrays of n_states trees and pdfs. */
typedef struct vlayout {
    const gelos_voice *v;
    size_t ns;
    wstream *ws; /* [ns] */
    range dur_pdf, dur_tree;
    const gelos_tree **trees;
    const double **pdfs;
} vlayout;

#define SNAME(L, s) ((s) < (L)->v->n_streams ? (L)->v->streams[s].name : PAD_NAME)

static size_t n_windows(const vlayout *L, size_t s)
{
    return s < L->v->n_streams ? L->v->streams[s].n_windows : 1;
}

/* [DATA], in the order of hts_engine's own voices: the duration pdfs and
 * tree, */
static gelos_status data_duration(vlayout *L, gelos_vbuf *data, gelos_diag *d)
{
    const gelos_voice *v = L->v;
    size_t start = data->n;
    gelos_status st;
    L->trees[0] = &v->dur_tree;
    L->pdfs[0] = v->dur_pdf;
    if ((st = put_pdfs(data, 1, L->trees, L->pdfs, 2 * v->n_states, v->n_states, "duration", d)))
        return st;
    L->dur_pdf = blob_end(data, start);
    start = data->n;
    put_qs(data, &v->questions);
    if ((st = gelos_tree_hts_text(data, &v->dur_tree, &v->questions, "{*}[2]", "dur_s2", d)))
        return st;
    L->dur_tree = blob_end(data, start);
    return GELOS_OK;
}

/* every stream's windows (the padding stream's: the one coefficient 1), */
static void data_windows(vlayout *L, gelos_vbuf *data)
{
    static const double one = 1;
    size_t s, i;
    for (s = 0; s < L->ns; s++)
        for (i = 0; i < n_windows(L, s); i++) {
            size_t start = data->n;
            if (s < L->v->n_streams)
                put_window(data, L->v->streams[s].win[i], L->v->streams[s].win_len[i]);
            else
                put_window(data, &one, 1);
            L->ws[s].win[i] = blob_end(data, start);
        }
}

/* every stream's pdfs (the padding stream's: one pdf, mean 0, variance 1,
 * for every state, no tree), */
static gelos_status data_stream_pdfs(vlayout *L, gelos_vbuf *data, gelos_diag *d)
{
    const gelos_voice *v = L->v;
    size_t s, i;
    gelos_status st;
    for (s = 0; s < L->ns; s++) {
        size_t start = data->n;
        if (s < v->n_streams) {
            const gelos_vstream *vs = &v->streams[s];
            for (i = 0; i < v->n_states; i++) {
                L->trees[i] = &vs->trees[i];
                L->pdfs[i] = vs->pdf[i];
            }
            if ((st = put_pdfs(data, v->n_states, L->trees, L->pdfs, gelos_vstream_pdf_size(vs),
                               vs->vector_length * vs->n_windows, vs->name, d)))
                return st;
        } else {
            put_u32(data, 1);
            put_f32(data, 0, 0);
            put_f32(data, 1, 1);
        }
        L->ws[s].pdf = blob_end(data, start);
    }
    return GELOS_OK;
}

/* every stream's trees, one per state, */
static gelos_status data_stream_trees(vlayout *L, gelos_vbuf *data, gelos_diag *d)
{
    const gelos_voice *v = L->v;
    size_t s, i;
    char pattern[32], prefix[64];
    gelos_status st;
    for (s = 0; s < v->n_streams; s++) {
        const gelos_vstream *vs = &v->streams[s];
        size_t start = data->n;
        put_qs(data, &v->questions);
        for (i = 0; i < v->n_states; i++) {
            snprintf(pattern, sizeof pattern, "{*}[%zu]", i + 2);
            snprintf(prefix, sizeof prefix, "%s_s%zu", vs->name, i + 2);
            if ((st = gelos_tree_hts_text(data, &vs->trees[i], &v->questions, pattern, prefix, d)))
                return st;
            gelos_vbuf_str(data, "\n");
        }
        L->ws[s].tree = blob_end(data, start);
        L->ws[s].has_tree = 1;
    }
    return GELOS_OK;
}

/* then the global variance pdfs and trees of the streams that have them. */
static gelos_status data_gv(vlayout *L, gelos_vbuf *data, gelos_diag *d)
{
    const gelos_voice *v = L->v;
    size_t s;
    char prefix[64];
    gelos_status st;
    for (s = 0; s < v->n_streams; s++) {
        const gelos_vstream *vs = &v->streams[s];
        size_t start = data->n;
        if (!vs->gv_tree.n_pdfs)
            continue;
        L->trees[0] = &vs->gv_tree;
        L->pdfs[0] = vs->gv_pdf;
        if ((st = put_pdfs(data, 1, L->trees, L->pdfs, 2 * vs->vector_length, vs->vector_length,
                           "GV", d)))
            return st;
        L->ws[s].gv_pdf = blob_end(data, start);
        L->ws[s].has_gv = 1;
    }
    for (s = 0; s < v->n_streams; s++) {
        const gelos_vstream *vs = &v->streams[s];
        size_t start = data->n;
        if (!L->ws[s].has_gv)
            continue;
        put_qs(data, &v->questions);
        snprintf(prefix, sizeof prefix, "gv_%s", vs->name);
        if ((st = gelos_tree_hts_text(data, &vs->gv_tree, &v->questions, "{*}[2]", prefix, d)))
            return st;
        L->ws[s].gv_tree = blob_end(data, start);
    }
    return GELOS_OK;
}

/* The header's [GLOBAL] and [STREAM] sections, */
static void header_global_stream(const vlayout *L, gelos_vbuf *hdr)
{
    const gelos_voice *v = L->v;
    size_t s, i, ns = L->ns;
    gelos_vbuf_printf(hdr,
                      "[GLOBAL]\nHTS_VOICE_VERSION:%s\nSAMPLING_FREQUENCY:%zu\nFRAME_PERIOD:%zu\n"
                      "NUM_STATES:%zu\nNUM_STREAMS:%zu\nSTREAM_TYPE:",
                      v->format_version[0] ? v->format_version : "1.0", v->sampling_frequency,
                      v->frame_period, v->n_states, ns);
    for (s = 0; s < ns; s++)
        gelos_vbuf_printf(hdr, "%s%s", s ? "," : "", SNAME(L, s));
    gelos_vbuf_printf(hdr, "\nFULLCONTEXT_FORMAT:%s\nFULLCONTEXT_VERSION:1.0\n",
                      v->name[0] ? v->name : "gelos");
    if (v->n_gv_off) {
        gelos_vbuf_str(hdr, "GV_OFF_CONTEXT:");
        for (i = 0; i < v->n_gv_off; i++)
            gelos_vbuf_printf(hdr, "%s\"%s\"", i ? "," : "", v->gv_off[i]);
        gelos_vbuf_str(hdr, "\n");
    }
    gelos_vbuf_printf(hdr, "COMMENT:%s\n[STREAM]\n", v->comment);
    for (s = 0; s < ns; s++)
        gelos_vbuf_printf(hdr, "VECTOR_LENGTH[%s]:%zu\n", SNAME(L, s),
                          s < v->n_streams ? v->streams[s].vector_length : (size_t)1);
    for (s = 0; s < ns; s++)
        gelos_vbuf_printf(hdr, "IS_MSD[%s]:%d\n", SNAME(L, s),
                          s < v->n_streams && v->streams[s].is_msd ? 1 : 0);
    for (s = 0; s < ns; s++)
        gelos_vbuf_printf(hdr, "NUM_WINDOWS[%s]:%zu\n", SNAME(L, s), n_windows(L, s));
    for (s = 0; s < ns; s++)
        gelos_vbuf_printf(hdr, "USE_GV[%s]:%d\n", SNAME(L, s),
                          s < v->n_streams && v->streams[s].use_gv ? 1 : 0);
    for (s = 0; s < ns; s++)
        gelos_vbuf_printf(hdr, "OPTION[%s]:\n", SNAME(L, s));
}

/* and its [POSITION] section: where each blob of [DATA] is. */
static void header_position(const vlayout *L, gelos_vbuf *hdr)
{
    const wstream *ws = L->ws;
    size_t s, i, ns = L->ns;
    gelos_vbuf_printf(hdr, "[POSITION]\nDURATION_PDF:%zu-%zu\nDURATION_TREE:%zu-%zu\n",
                      L->dur_pdf.a, L->dur_pdf.b, L->dur_tree.a, L->dur_tree.b);
    for (s = 0; s < ns; s++) {
        gelos_vbuf_printf(hdr, "STREAM_WIN[%s]:", SNAME(L, s));
        for (i = 0; i < n_windows(L, s); i++)
            gelos_vbuf_printf(hdr, "%s%zu-%zu", i ? "," : "", ws[s].win[i].a, ws[s].win[i].b);
        gelos_vbuf_str(hdr, "\n");
    }
    for (s = 0; s < ns; s++)
        gelos_vbuf_printf(hdr, "STREAM_PDF[%s]:%zu-%zu\n", SNAME(L, s), ws[s].pdf.a, ws[s].pdf.b);
    for (s = 0; s < ns; s++)
        if (ws[s].has_tree)
            gelos_vbuf_printf(hdr, "STREAM_TREE[%s]:%zu-%zu\n", SNAME(L, s), ws[s].tree.a,
                              ws[s].tree.b);
    for (s = 0; s < ns; s++)
        if (ws[s].has_gv)
            gelos_vbuf_printf(hdr, "GV_PDF[%s]:%zu-%zu\n", SNAME(L, s), ws[s].gv_pdf.a,
                              ws[s].gv_pdf.b);
    for (s = 0; s < ns; s++)
        if (ws[s].has_gv)
            gelos_vbuf_printf(hdr, "GV_TREE[%s]:%zu-%zu\n", SNAME(L, s), ws[s].gv_tree.a,
                              ws[s].gv_tree.b);
    gelos_vbuf_str(hdr, "[DATA]\n");
}

#undef SNAME

/* The voice laid out ([DATA] first, so the header knows where each blob
 * lands), then the header and the data written. */
static gelos_status write_voice(FILE *f, const gelos_voice *v, int pad, gelos_diag *d)
{
    gelos_vbuf data, hdr;
    vlayout L;
    gelos_status st;

    memset(&data, 0, sizeof data);
    memset(&hdr, 0, sizeof hdr);
    memset(&L, 0, sizeof L);
    if ((st = gelos_voice_check(v, d)) != GELOS_OK)
        return st;
    pad = pad && v->n_streams == 1;
    if (pad && !strcmp(v->streams[0].name, PAD_NAME))
        return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                              "the stream is named '" PAD_NAME "', the name of the padding "
                              "stream");
    L.v = v;
    L.ns = v->n_streams + (pad ? 1 : 0);
    L.ws = gelos_calloc(L.ns, sizeof *L.ws);
    L.trees = gelos_calloc(v->n_states, sizeof *L.trees);
    L.pdfs = gelos_calloc(v->n_states, sizeof *L.pdfs);
    if (!L.ws || !L.trees || !L.pdfs) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        goto done;
    }
    if ((st = data_duration(&L, &data, d)))
        goto done;
    data_windows(&L, &data);
    if ((st = data_stream_pdfs(&L, &data, d)) || (st = data_stream_trees(&L, &data, d)) ||
        (st = data_gv(&L, &data, d)))
        goto done;
    header_global_stream(&L, &hdr);
    header_position(&L, &hdr);
    if (hdr.nomem || data.nomem) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        goto done;
    }
    if (fwrite(hdr.p, 1, hdr.n, f) != hdr.n || fwrite(data.p, 1, data.n, f) != data.n)
        st = gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "write error");
done:
    gelos_vbuf_free(&data);
    gelos_vbuf_free(&hdr);
    gelos_free(L.ws);
    gelos_free(L.trees);
    gelos_free(L.pdfs);
    return st;
}

gelos_status gelos_htsvoice_write_file(FILE *f, const gelos_voice *v, int pad_for_program,
                                       gelos_diag *d)
{
    return write_voice(f, v, pad_for_program, d);
}

typedef struct write_ctx {
    const gelos_voice *v;
    int pad;
} write_ctx;

static gelos_status write_fn(FILE *f, const void *ctx, gelos_diag *d)
{
    const write_ctx *c = ctx;
    return write_voice(f, c->v, c->pad, d);
}

gelos_status gelos_htsvoice_write_path(const char *path, const gelos_voice *v, int pad_for_program,
                                       gelos_diag *d)
{
    write_ctx c;
    c.v = v;
    c.pad = pad_for_program;
    return gelos_write_atomic(path, write_fn, &c, d);
}

/* ---- reading: the header ------------------------------------------------------ */

typedef struct hrange {
    int set;
    size_t a, b;
    unsigned long line;
} hrange;

typedef struct hstream {
    char name[32];
    size_t vector_length, n_windows;
    int is_msd, use_gv;
    hrange win[GELOS_VOICE_MAX_WINDOWS], pdf, tree, gv_pdf, gv_tree;
} hstream;

typedef struct hv {
    const char *name;
    const unsigned char *p; /* the whole file */
    size_t size;
    size_t data0; /* offset of [DATA]'s first byte */
    gelos_diag *d;
    gelos_voice *v;
    size_t ns;
    hstream *hs;
    hrange dur_pdf, dur_tree;
    /* the questions: name -> index into v->questions (open addressing,
     * slot holds index + 1), and which tree text defined each */
    size_t map_cap;
    size_t *map;
    unsigned *stamp;
    size_t stamp_cap;
    unsigned blob;
} hv;

static gelos_status h_err(hv *h, unsigned long line, const char *ls, const char *at,
                          gelos_status st, const char *fmt, ...) GELOS_PRINTF(6, 7);

static gelos_status h_err(hv *h, unsigned long line, const char *ls, const char *at,
                          gelos_status st, const char *fmt, ...)
{
    va_list ap;
    gelos_status r;
    va_start(ap, fmt);
    r = gelos_diag_vset(h->d, st, h->name, line, at ? (unsigned long)(at - ls) + 1 : 0, -1, fmt,
                        ap);
    va_end(ap);
    return r;
}

static gelos_status h_nomem(hv *h)
{
    return gelos_diag_set(h->d, GELOS_ERR_NOMEM, h->name, 0, 0, -1, "out of memory");
}

/* The stream named in "KEY[name]:value"; NULL (with a warning) when
 * STREAM_TYPE does not name it. */
static hstream *h_stream(hv *h, gelos_span name)
{
    size_t s;
    char shown[48];
    for (s = 0; s < h->ns; s++)
        if (gelos_span_eq(name, h->hs[s].name))
            return &h->hs[s];
    gelos_diag_warn(h->d, "%s: stream '%s' is not in STREAM_TYPE: its line is ignored", h->name,
                    gelos_span_show(name, shown, sizeof shown));
    return NULL;
}

static gelos_status h_size(hv *h, unsigned long line, const char *ls, gelos_span val, size_t *out,
                           size_t min, size_t max, const char *key)
{
    char shown[48];
    if (gelos_span_to_size(val, out, max) || *out < min)
        return h_err(h, line, ls, val.p, GELOS_ERR_FORMAT,
                     "expected %s as an integer from %zu to %zu, found \"%s\"", key, min, max,
                     gelos_span_show(val, shown, sizeof shown));
    return GELOS_OK;
}

static gelos_status h_flag(hv *h, unsigned long line, const char *ls, gelos_span val, int *out,
                           const char *key)
{
    size_t x;
    gelos_status st = h_size(h, line, ls, val, &x, 0, 1, key);
    if (!st)
        *out = (int)x;
    return st;
}

/* "a-b", inclusive offsets into [DATA] (checked against its size later). */
static gelos_status h_range(hv *h, unsigned long line, const char *ls, gelos_span val, hrange *r,
                            const char *key)
{
    const char *dash = memchr(val.p, '-', val.n);
    char shown[48];
    if (!dash ||
        gelos_span_to_size(gelos_span_make(val.p, (size_t)(dash - val.p)), &r->a, SIZE_MAX / 2) ||
        gelos_span_to_size(gelos_span_make(dash + 1, val.n - (size_t)(dash + 1 - val.p)), &r->b,
                           SIZE_MAX / 2) ||
        r->a > r->b)
        return h_err(h, line, ls, val.p, GELOS_ERR_FORMAT,
                     "expected a byte range FIRST-LAST for %s, found \"%s\"", key,
                     gelos_span_show(val, shown, sizeof shown));
    r->set = 1;
    r->line = line;
    return GELOS_OK;
}

/* The patterns of GV_OFF_CONTEXT: "p1","p2" (quotes optional). A key given
 * again replaces what it gave before, as every header key does. */
static gelos_status h_gv_off(hv *h, unsigned long line, const char *ls, gelos_span val)
{
    gelos_voice *v = h->v;
    gelos_cursor c;
    size_t cap = 0;
    while (v->n_gv_off)
        gelos_free(v->gv_off[--v->n_gv_off]);
    gelos_free(v->gv_off);
    v->gv_off = NULL;
    gelos_cursor_init(&c, val.p, val.n);
    for (;;) {
        gelos_span w;
        char *p;
        gelos_cursor_skip_blanks(&c);
        if (gelos_cursor_eof(&c))
            break;
        if (*c.p == '"') {
            c.p++;
            gelos_cursor_until(&c, &w, '"');
            if (gelos_cursor_char(&c, '"'))
                return h_err(h, line, ls, c.p, GELOS_ERR_FORMAT,
                             "expected the closing quote of a GV_OFF_CONTEXT pattern");
        } else {
            gelos_cursor_until(&c, &w, ',');
            w = gelos_span_trim(w);
        }
        if (v->n_gv_off == cap) {
            char **np = gelos_grow(v->gv_off, &cap, cap + 1, sizeof *np, 8);
            if (!np)
                return h_nomem(h);
            v->gv_off = np;
        }
        if (!(p = gelos_span_dup(w)))
            return h_nomem(h);
        v->gv_off[v->n_gv_off++] = p;
        if (!w.n || strpbrk(p, " \t\",{}"))
            return h_err(h, line, ls, w.p, GELOS_ERR_FORMAT,
                         "expected a GV_OFF_CONTEXT pattern without blanks, quotes or braces, "
                         "found \"%s\"",
                         p);
        gelos_cursor_skip_blanks(&c);
        if (gelos_cursor_eof(&c))
            break;
        if (gelos_cursor_char(&c, ','))
            return h_err(h, line, ls, c.p, GELOS_ERR_FORMAT,
                         "expected ',' between GV_OFF_CONTEXT patterns");
    }
    return GELOS_OK;
}

static gelos_status h_copy(hv *h, unsigned long line, const char *ls, gelos_span val, char *dst,
                           size_t cap, const char *key)
{
    if (val.n >= cap)
        return h_err(h, line, ls, val.p, GELOS_ERR_FORMAT,
                     "expected at most %zu bytes of %s, found %zu", cap - 1, key, val.n);
    memcpy(dst, val.p, val.n);
    dst[val.n] = 0;
    return GELOS_OK;
}

/* STREAM_TYPE:a,b,c against NUM_STREAMS. */
static gelos_status h_streams(hv *h, unsigned long line, const char *ls, gelos_span val)
{
    gelos_cursor c;
    size_t s, k;
    if (h->ns == 0)
        return h_err(h, line, ls, val.p, GELOS_ERR_FORMAT,
                     "expected NUM_STREAMS (1 to 64) before STREAM_TYPE");
    if (!(h->hs = gelos_calloc(h->ns, sizeof *h->hs)))
        return h_nomem(h);
    gelos_cursor_init(&c, val.p, val.n);
    for (s = 0; s < h->ns; s++) {
        gelos_span w;
        gelos_cursor_until(&c, &w, ',');
        if (!w.n || w.n >= sizeof h->hs[s].name || memchr(w.p, ' ', w.n) || memchr(w.p, '[', w.n) ||
            memchr(w.p, ']', w.n) || memchr(w.p, ':', w.n) || memchr(w.p, '"', w.n))
            return h_err(h, line, ls, w.p, GELOS_ERR_FORMAT,
                         "expected stream name %zu of %zu (1 to 31 bytes, no blank, '[', ']', "
                         "':' or '\"')",
                         s + 1, h->ns);
        memcpy(h->hs[s].name, w.p, w.n);
        for (k = 0; k < s; k++)
            if (!strcmp(h->hs[k].name, h->hs[s].name))
                return h_err(h, line, ls, w.p, GELOS_ERR_FORMAT,
                             "expected distinct stream names, found '%s' twice", h->hs[s].name);
        if (s + 1 < h->ns && gelos_cursor_char(&c, ','))
            return h_err(h, line, ls, c.p, GELOS_ERR_FORMAT,
                         "expected %zu stream names (NUM_STREAMS), found %zu", h->ns, s + 1);
    }
    if (!gelos_cursor_eof(&c))
        return h_err(h, line, ls, c.p, GELOS_ERR_FORMAT,
                     "expected %zu stream names (NUM_STREAMS), found more", h->ns);
    return GELOS_OK;
}

/* COMMENT:text, cut (with a warning) to what the voice holds. */
static void h_comment(hv *h, unsigned long line, gelos_span val)
{
    gelos_voice *v = h->v;
    if (val.n >= sizeof v->comment) {
        gelos_diag_warn(h->d, "%s:%lu: COMMENT cut to %zu bytes", h->name, line,
                        sizeof v->comment - 1);
        val.n = sizeof v->comment - 1;
    }
    memcpy(v->comment, val.p, val.n);
    v->comment[val.n] = 0;
}

/* One KEY:value line of [GLOBAL] (ls its start, for columns) into the
 * voice and h->ns / h->hs. *have_type is set once STREAM_TYPE was read:
 * NUM_STREAMS must come before it, and it comes once. Unknown keys are
 * warned of and ignored. */
static gelos_status h_global_key(hv *h, unsigned long line, const char *ls, gelos_span key,
                                 gelos_span val, int *have_type)
{
    gelos_voice *v = h->v;
    char shown[64];
    if (gelos_span_eq(key, "HTS_VOICE_VERSION"))
        return h_copy(h, line, ls, val, v->format_version, sizeof v->format_version,
                      "HTS_VOICE_VERSION");
    if (gelos_span_eq(key, "SAMPLING_FREQUENCY"))
        return h_size(h, line, ls, val, &v->sampling_frequency, 1, UINT32_MAX,
                      "SAMPLING_FREQUENCY");
    if (gelos_span_eq(key, "FRAME_PERIOD"))
        return h_size(h, line, ls, val, &v->frame_period, 1, UINT32_MAX, "FRAME_PERIOD");
    if (gelos_span_eq(key, "NUM_STATES"))
        return h_size(h, line, ls, val, &v->n_states, 1, 1000, "NUM_STATES");
    if (gelos_span_eq(key, "NUM_STREAMS")) {
        if (*have_type)
            return h_err(h, line, ls, ls, GELOS_ERR_FORMAT,
                         "expected NUM_STREAMS before STREAM_TYPE");
        return h_size(h, line, ls, val, &h->ns, 1, 64, "NUM_STREAMS");
    }
    if (gelos_span_eq(key, "STREAM_TYPE")) {
        if (*have_type)
            return h_err(h, line, ls, ls, GELOS_ERR_FORMAT,
                         "expected one STREAM_TYPE line, found a second");
        *have_type = 1;
        return h_streams(h, line, ls, val);
    }
    if (gelos_span_eq(key, "FULLCONTEXT_FORMAT"))
        return h_copy(h, line, ls, val, v->name, sizeof v->name, "FULLCONTEXT_FORMAT");
    if (gelos_span_eq(key, "GV_OFF_CONTEXT"))
        return h_gv_off(h, line, ls, val);
    if (gelos_span_eq(key, "COMMENT"))
        h_comment(h, line, val);
    else if (!gelos_span_eq(key, "FULLCONTEXT_VERSION"))
        gelos_diag_warn(h->d, "%s:%lu: unknown key '%s' in [GLOBAL], ignored", h->name, line,
                        gelos_span_show(key, shown, sizeof shown));
    return GELOS_OK;
}

/* The stream a key of [STREAM] or [POSITION] is for: "KEY[name]" cut to
 * KEY in *key and the stream in *hs, or in [POSITION] DURATION_PDF and
 * DURATION_TREE with *hs NULL. 0 (with a warning) for a line to ignore: an
 * unknown stream or key. */
static int h_key_stream(hv *h, unsigned long line, int section, gelos_span *key, hstream **hs)
{
    const char *br = memchr(key->p, '[', key->n);
    char shown[64];
    *hs = NULL;
    if (br && key->p[key->n - 1] == ']') {
        gelos_span sub = gelos_span_make(br + 1, key->n - (size_t)(br - key->p) - 2);
        key->n = (size_t)(br - key->p);
        *hs = h_stream(h, sub);
        return *hs != NULL;
    }
    if (section == 2 ||
        !(gelos_span_eq(*key, "DURATION_PDF") || gelos_span_eq(*key, "DURATION_TREE"))) {
        gelos_diag_warn(h->d, "%s:%lu: unknown key '%s', ignored", h->name, line,
                        gelos_span_show(*key, shown, sizeof shown));
        return 0;
    }
    return 1;
}

/* KEY[stream]:value of [STREAM] into hs; unknown keys (and a non-empty
 * OPTION, which is not kept) are warned of. */
static gelos_status h_stream_key(hv *h, unsigned long line, const char *ls, hstream *hs,
                                 gelos_span key, gelos_span val)
{
    char shown[64];
    if (gelos_span_eq(key, "VECTOR_LENGTH"))
        return h_size(h, line, ls, val, &hs->vector_length, 1, 100000, "VECTOR_LENGTH");
    if (gelos_span_eq(key, "IS_MSD"))
        return h_flag(h, line, ls, val, &hs->is_msd, "IS_MSD");
    if (gelos_span_eq(key, "NUM_WINDOWS"))
        return h_size(h, line, ls, val, &hs->n_windows, 1, GELOS_VOICE_MAX_WINDOWS, "NUM_WINDOWS");
    if (gelos_span_eq(key, "USE_GV"))
        return h_flag(h, line, ls, val, &hs->use_gv, "USE_GV");
    if (gelos_span_eq(key, "OPTION")) {
        if (val.n)
            gelos_diag_warn(h->d, "%s:%lu: OPTION[%s]:%s is not kept", h->name, line, hs->name,
                            gelos_span_show(val, shown, sizeof shown));
    } else
        gelos_diag_warn(h->d, "%s:%lu: unknown key '%s' in [STREAM], ignored", h->name, line,
                        gelos_span_show(key, shown, sizeof shown));
    return GELOS_OK;
}

/* STREAM_WIN[stream]:a-b,c-d,...: NUM_WINDOWS[stream] byte ranges. */
static gelos_status h_stream_win(hv *h, unsigned long line, const char *ls, hstream *hs,
                                 gelos_span val)
{
    gelos_cursor c;
    size_t k;
    gelos_status st = GELOS_OK;
    if (!hs->n_windows)
        return h_err(h, line, ls, ls, GELOS_ERR_FORMAT,
                     "expected NUM_WINDOWS[%s] in [STREAM] before STREAM_WIN[%s]", hs->name,
                     hs->name);
    gelos_cursor_init(&c, val.p, val.n);
    for (k = 0; k < hs->n_windows && !st; k++) {
        gelos_span w;
        gelos_cursor_until(&c, &w, ',');
        if (k + 1 < hs->n_windows && gelos_cursor_char(&c, ','))
            return h_err(h, line, ls, c.p, GELOS_ERR_FORMAT,
                         "expected %zu window ranges (NUM_WINDOWS[%s]), found %zu", hs->n_windows,
                         hs->name, k + 1);
        st = h_range(h, line, ls, w, &hs->win[k], "STREAM_WIN");
    }
    if (!st && !gelos_cursor_eof(&c))
        return h_err(h, line, ls, c.p, GELOS_ERR_FORMAT,
                     "expected %zu window ranges (NUM_WINDOWS[%s]), found more", hs->n_windows,
                     hs->name);
    return st;
}

/* A byte range of [POSITION]: KEY[stream]:a-b into hs, or with hs NULL
 * DURATION_PDF / DURATION_TREE; unknown keys are warned of. */
static gelos_status h_position_key(hv *h, unsigned long line, const char *ls, hstream *hs,
                                   gelos_span key, gelos_span val)
{
    char shown[64];
    if (!hs)
        return h_range(h, line, ls, val,
                       gelos_span_eq(key, "DURATION_PDF") ? &h->dur_pdf : &h->dur_tree,
                       gelos_span_eq(key, "DURATION_PDF") ? "DURATION_PDF" : "DURATION_TREE");
    if (gelos_span_eq(key, "STREAM_WIN"))
        return h_stream_win(h, line, ls, hs, val);
    if (gelos_span_eq(key, "STREAM_PDF"))
        return h_range(h, line, ls, val, &hs->pdf, "STREAM_PDF");
    if (gelos_span_eq(key, "STREAM_TREE"))
        return h_range(h, line, ls, val, &hs->tree, "STREAM_TREE");
    if (gelos_span_eq(key, "GV_PDF"))
        return h_range(h, line, ls, val, &hs->gv_pdf, "GV_PDF");
    if (gelos_span_eq(key, "GV_TREE"))
        return h_range(h, line, ls, val, &hs->gv_tree, "GV_TREE");
    gelos_diag_warn(h->d, "%s:%lu: unknown key '%s' in [POSITION], ignored", h->name, line,
                    gelos_span_show(key, shown, sizeof shown));
    return GELOS_OK;
}

/* The header: [GLOBAL], [STREAM] and [POSITION] line by line, each
 * KEY:value handed to its section's stage, up to [DATA] (h->data0 set to
 * the byte after its line). */
static gelos_status h_header(hv *h)
{
    gelos_cursor all;
    unsigned long line = 0;
    int section = 0; /* 1 GLOBAL, 2 STREAM, 3 POSITION */
    int have_type = 0;
    gelos_status st = GELOS_OK;
    char shown[64];

    gelos_cursor_init(&all, (const char *)h->p, h->size);
    for (;;) {
        gelos_span l, key, val;
        const char *colon;
        hstream *hs = NULL;
        if (gelos_cursor_line(&all, &l) != GELOS_TEXT_OK)
            return gelos_diag_set(h->d, GELOS_ERR_TRUNCATED, h->name, line + 1, 1, -1,
                                  "expected %s, found the end of the file",
                                  section == 0   ? "[GLOBAL]"
                                  : section == 1 ? "[STREAM]"
                                  : section == 2 ? "[POSITION]"
                                                 : "[DATA]");
        line++;
        if (l.n == 0)
            continue;
        if (section == 0) {
            if (!gelos_span_eq(l, "[GLOBAL]"))
                return h_err(h, line, l.p, l.p, GELOS_ERR_FORMAT,
                             "expected [GLOBAL] (an .htsvoice file), found \"%s\"",
                             gelos_span_show(l, shown, sizeof shown));
            section = 1;
            continue;
        }
        if (gelos_span_eq(l, "[STREAM]") && section == 1) {
            if (!have_type)
                return h_err(h, line, l.p, l.p, GELOS_ERR_FORMAT,
                             "expected STREAM_TYPE in [GLOBAL] before [STREAM]");
            section = 2;
            continue;
        }
        if (gelos_span_eq(l, "[POSITION]") && section == 2) {
            section = 3;
            continue;
        }
        if (gelos_span_eq(l, "[DATA]") && section == 3) {
            h->data0 = (size_t)(all.p - (const char *)h->p);
            return GELOS_OK;
        }
        if (!(colon = memchr(l.p, ':', l.n)))
            return h_err(h, line, l.p, l.p, GELOS_ERR_FORMAT,
                         "expected KEY:value or the next section, found \"%s\"",
                         gelos_span_show(l, shown, sizeof shown));
        key = gelos_span_make(l.p, (size_t)(colon - l.p));
        val = gelos_span_make(colon + 1, l.n - key.n - 1);
        if (section == 1)
            st = h_global_key(h, line, l.p, key, val, &have_type);
        else if (!h_key_stream(h, line, section, &key, &hs))
            continue;
        else if (section == 2)
            st = h_stream_key(h, line, l.p, hs, key, val);
        else
            st = h_position_key(h, line, l.p, hs, key, val);
        if (st)
            return st;
    }
}

/* ---- reading: [DATA] ------------------------------------------------------------ */

/* A blob of [DATA]: bytes [a, b] and what it is, for errors. */
typedef struct blob {
    const unsigned char *p;
    size_t n;
    size_t at; /* file offset of p[0] */
    char what[48];
} blob;

static gelos_status h_blob(hv *h, const hrange *r, const char *what, const char *stream, blob *b)
{
    size_t n_data = h->size - h->data0;
    if (stream)
        snprintf(b->what, sizeof b->what, "%s[%s]", what, stream);
    else
        snprintf(b->what, sizeof b->what, "%s", what);
    if (r->b >= n_data)
        return gelos_diag_set(h->d, GELOS_ERR_TRUNCATED, h->name, r->line, 0, (long long)h->size,
                              "%s: bytes %zu-%zu of [DATA], which has %zu bytes", b->what, r->a,
                              r->b, n_data);
    b->p = h->p + h->data0 + r->a;
    b->n = r->b - r->a + 1;
    b->at = h->data0 + r->a;
    return GELOS_OK;
}

static gelos_status b_err(hv *h, const blob *b, size_t k, gelos_status st, const char *fmt, ...)
    GELOS_PRINTF(5, 6);

/* An error at byte k of blob b: the diagnostic's offset is the file's,
 * the message names the blob and the byte of [DATA]. */
static gelos_status b_err(hv *h, const blob *b, size_t k, gelos_status st, const char *fmt, ...)
{
    char msg[768];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return gelos_diag_set(h->d, st, h->name, 0, 0, (long long)(b->at + k),
                          "%s, byte %zu of [DATA]: %s", b->what, b->at + k - h->data0, msg);
}

/* hts_engine's tokens: blanks (space, newline; gelos also takes tab and
 * CR) separate; a token starting with a quote runs to the next quote; a
 * ',' that starts a token is a token of its own. */
typedef struct tok {
    const blob *b;
    size_t i;
} tok;

static int t_next(tok *t, gelos_span *w, size_t *at)
{
    const unsigned char *p = t->b->p;
    size_t n = t->b->n, s;
    while (t->i < n && (p[t->i] == ' ' || p[t->i] == '\n' || p[t->i] == '\t' || p[t->i] == '\r'))
        t->i++;
    if (t->i >= n)
        return 0;
    *at = t->i;
    if (p[t->i] == '"' || p[t->i] == '\'') {
        unsigned char q = p[t->i++];
        s = t->i;
        while (t->i < n && p[t->i] != q)
            t->i++;
        *w = gelos_span_make((const char *)p + s, t->i - s);
        if (t->i < n)
            t->i++;
        return 1;
    }
    if (p[t->i] == ',') {
        *w = gelos_span_make((const char *)p + t->i++, 1);
        return 1;
    }
    s = t->i;
    while (t->i < n && p[t->i] != ' ' && p[t->i] != '\n' && p[t->i] != '\t' && p[t->i] != '\r')
        t->i++;
    *w = gelos_span_make((const char *)p + s, t->i - s);
    return 1;
}

static size_t name_hash(const char *p, size_t n)
{
    size_t h = 14695981039346656037u & SIZE_MAX, i;
    for (i = 0; i < n; i++)
        h = (h ^ (unsigned char)p[i]) * (size_t)1099511628211u;
    return h;
}

/* Index of the question named w, or (size_t)-1. */
static size_t q_find(const hv *h, gelos_span w)
{
    size_t i;
    if (!h->map_cap)
        return (size_t)-1;
    for (i = name_hash(w.p, w.n) & (h->map_cap - 1); h->map[i]; i = (i + 1) & (h->map_cap - 1)) {
        size_t q = h->map[i] - 1;
        if (gelos_span_eq(w, h->v->questions.q[q].name))
            return q;
    }
    return (size_t)-1;
}

static gelos_status q_index(hv *h, size_t q)
{
    const gelos_hts_qset *qs = &h->v->questions;
    size_t i;
    if (2 * qs->n > h->map_cap) {
        size_t cap = h->map_cap ? 2 * h->map_cap : 256, k;
        size_t *m = gelos_calloc(cap, sizeof *m);
        if (!m)
            return GELOS_ERR_NOMEM;
        gelos_free(h->map);
        h->map = m;
        h->map_cap = cap;
        for (k = 0; k < qs->n; k++) {
            for (i = name_hash(qs->q[k].name, strlen(qs->q[k].name)) & (cap - 1); m[i];
                 i = (i + 1) & (cap - 1))
                ;
            m[i] = k + 1;
        }
        return GELOS_OK;
    }
    for (i = name_hash(qs->q[q].name, strlen(qs->q[q].name)) & (h->map_cap - 1); h->map[i];
         i = (i + 1) & (h->map_cap - 1))
        ;
    h->map[i] = q + 1;
    return GELOS_OK;
}

/* 1 when q has the patterns p[n] in some order: HTS's own voices list a
 * question's patterns in different orders in different tree texts
 * (cmu_us_slt_arctic_hts's C-Syl_Low_Vowel), which matches the same labels. */
static int same_patterns(const gelos_hts_question *q, char **p, size_t n)
{
    size_t i, k;
    if (q->n != n)
        return 0;
    for (i = 0; i < n; i++) {
        for (k = 0; k < n && strcmp(q->patterns[k], p[i]); k++)
            ;
        if (k == n)
            return 0;
    }
    for (i = 0; i < n; i++) {
        for (k = 0; k < n && strcmp(p[k], q->patterns[i]); k++)
            ;
        if (k == n)
            return 0;
    }
    return 1;
}

/* QS name { pat , pat } at the tokenizer (after "QS"). */
static gelos_status t_question(hv *h, tok *t, size_t qs_at)
{
    gelos_hts_qset *qs = &h->v->questions;
    gelos_span w, name;
    size_t at, n = 0, cap = 0, i, q;
    char **pats = NULL, *nm = NULL, shown[64];
    gelos_status st = GELOS_OK;

    if (!t_next(t, &name, &at) || !name.n)
        return b_err(h, t->b, t->i, GELOS_ERR_TRUNCATED, "expected a question name after QS");
    if (!t_next(t, &w, &at) || !gelos_span_eq(w, "{"))
        return b_err(h, t->b, t->i, GELOS_ERR_FORMAT, "expected '{' after question %s",
                     gelos_span_show(name, shown, sizeof shown));
    for (;;) {
        if (!t_next(t, &w, &at)) {
            st = b_err(h, t->b, t->i, GELOS_ERR_TRUNCATED, "expected a pattern of question %s",
                       gelos_span_show(name, shown, sizeof shown));
            goto done;
        }
        if (n == cap) {
            char **np = gelos_grow(pats, &cap, cap + 1, sizeof *np, 16);
            if (!np) {
                st = h_nomem(h);
                goto done;
            }
            pats = np;
        }
        if (!(pats[n] = gelos_span_dup(w))) {
            st = h_nomem(h);
            goto done;
        }
        n++;
        if (!t_next(t, &w, &at)) {
            st = b_err(h, t->b, t->i, GELOS_ERR_TRUNCATED, "expected ',' or '}' in question %s",
                       gelos_span_show(name, shown, sizeof shown));
            goto done;
        }
        if (gelos_span_eq(w, "}"))
            break;
        if (!gelos_span_eq(w, ",")) {
            st = b_err(
                h, t->b, at, GELOS_ERR_FORMAT, "expected ',' or '}' in question %s, found \"%s\"",
                gelos_span_show(name, shown, sizeof shown), gelos_span_show(w, shown + 32, 32));
            goto done;
        }
    }
    q = q_find(h, name);
    if (q != (size_t)-1) {
        /* the same question in another tree text: it must say the same */
        const gelos_hts_question *o = &qs->q[q];
        if (!same_patterns(o, pats, n)) {
            st = b_err(h, t->b, qs_at, GELOS_ERR_UNSUPPORTED,
                       "question %s was given other patterns before", o->name);
            goto done;
        }
    } else {
        if (!(nm = gelos_span_dup(name))) {
            st = h_nomem(h);
            goto done;
        }
        st = gelos_hts_qset_add(qs, nm, (const char *const *)pats, n);
        if (st == GELOS_ERR_INVALID) {
            st = b_err(h, t->b, qs_at, GELOS_ERR_FORMAT,
                       "question %s: a name or pattern holding a quote, comma, brace or blank", nm);
            goto done;
        }
        if (st || (st = q_index(h, qs->n - 1))) {
            st = h_nomem(h);
            goto done;
        }
        q = qs->n - 1;
    }
    if (q >= h->stamp_cap) {
        size_t cap2 = h->stamp_cap ? 2 * h->stamp_cap : 256;
        unsigned *ns;
        while (cap2 <= q)
            cap2 *= 2;
        if (!(ns = gelos_reallocarray(h->stamp, cap2, sizeof *ns))) {
            st = h_nomem(h);
            goto done;
        }
        memset(ns + h->stamp_cap, 0, (cap2 - h->stamp_cap) * sizeof *ns);
        h->stamp = ns;
        h->stamp_cap = cap2;
    }
    h->stamp[q] = h->blob;
done:
    for (i = 0; i < n; i++)
        gelos_free(pats[i]);
    gelos_free(pats);
    gelos_free(nm);
    return st;
}

/* One tree read from a tree text. */
typedef struct rtree {
    size_t state; /* HTS state number, 2.. */
    gelos_tree t;
    size_t max_pdf; /* largest 1-based leaf pdf */
} rtree;

static int is_num(gelos_span w)
{
    size_t i;
    for (i = 0; i < w.n; i++)
        if (!((w.p[i] >= '0' && w.p[i] <= '9') || w.p[i] == '-'))
            return 0;
    return w.n > 0;
}

static gelos_status add_node(gelos_tree *t, size_t *cap, gelos_tree_node n, int32_t *idx)
{
    if (t->n_nodes == *cap) {
        size_t nc = *cap ? 2 * *cap : 16;
        gelos_tree_node *nn;
        if (nc > INT32_MAX || !(nn = gelos_reallocarray(t->nodes, nc, sizeof *nn)))
            return GELOS_ERR_NOMEM;
        t->nodes = nn;
        *cap = nc;
    }
    *idx = (int32_t)t->n_nodes;
    t->nodes[t->n_nodes++] = n;
    return GELOS_OK;
}

/* A child token: a node id (a new pending node) or a leaf name. */
static gelos_status t_child(hv *h, tok *t, rtree *rt, size_t *cap, int32_t **ids, size_t *ids_cap,
                            int32_t *out)
{
    gelos_span w;
    size_t at, k;
    gelos_tree_node n;
    char shown[48];
    if (!t_next(t, &w, &at) || gelos_span_eq(w, "}"))
        return b_err(h, t->b, t->i, GELOS_ERR_TRUNCATED,
                     "expected a child (a node id or a leaf name)");
    n.question = -1;
    n.no = n.yes = n.pdf = -1;
    if (is_num(w)) {
        long id;
        if (gelos_span_to_long(w, &id, -(1l << 24), 0))
            return b_err(h, t->b, at, GELOS_ERR_UNSUPPORTED,
                         "expected a node id 0, -1, -2, ... (as HHEd numbers them), found \"%s\"",
                         gelos_span_show(w, shown, sizeof shown));
        k = (size_t)-id;
        if (k >= *ids_cap) {
            size_t nc = *ids_cap ? 2 * *ids_cap : 64, j;
            int32_t *ni;
            while (nc <= k)
                nc *= 2;
            if (!(ni = gelos_reallocarray(*ids, nc, sizeof *ni)))
                return h_nomem(h);
            for (j = *ids_cap; j < nc; j++)
                ni[j] = -1;
            *ids = ni;
            *ids_cap = nc;
        }
        if ((*ids)[k] != -1)
            return b_err(h, t->b, at, GELOS_ERR_FORMAT, "node %ld is a child twice", id);
        n.question = -2; /* pending: its line comes later */
        if (add_node(&rt->t, cap, n, out))
            return h_nomem(h);
        (*ids)[k] = *out;
        return GELOS_OK;
    }
    for (k = w.n; k > 0 && w.p[k - 1] >= '0' && w.p[k - 1] <= '9'; k--)
        ;
    {
        size_t pdf;
        if (gelos_span_to_size(gelos_span_make(w.p + k, w.n - k), &pdf, INT32_MAX) || pdf == 0)
            return b_err(h, t->b, at, GELOS_ERR_FORMAT,
                         "expected a leaf name ending in its 1-based pdf number, found \"%s\"",
                         gelos_span_show(w, shown, sizeof shown));
        n.pdf = (int32_t)(pdf - 1);
        if (pdf > rt->max_pdf)
            rt->max_pdf = pdf;
    }
    if (add_node(&rt->t, cap, n, out))
        return h_nomem(h);
    return GELOS_OK;
}

/* The tree after its "{*}[s]" token. */
static gelos_status t_tree(hv *h, tok *t, rtree *rt)
{
    gelos_span w;
    size_t at, cap = 0, ids_cap = 0, i;
    int32_t *ids = NULL, root;
    gelos_status st = GELOS_OK;
    gelos_tree_node n;
    char shown[64];

    if (!t_next(t, &w, &at))
        return b_err(h, t->b, t->i, GELOS_ERR_TRUNCATED, "expected a tree after its header");
    if (!gelos_span_eq(w, "{")) {
        /* a single leaf */
        if (is_num(w))
            return b_err(h, t->b, at, GELOS_ERR_FORMAT,
                         "expected '{' or a leaf name after a tree header, found \"%s\"",
                         gelos_span_show(w, shown, sizeof shown));
        t->i = at;
        return t_child(h, t, rt, &cap, &ids, &ids_cap, &root);
    }
    n.question = -2;
    n.no = n.yes = n.pdf = -1;
    if (add_node(&rt->t, &cap, n, &root) || !(ids = gelos_malloc(64 * sizeof *ids))) {
        st = h_nomem(h);
        goto done;
    }
    ids_cap = 64;
    for (i = 0; i < ids_cap; i++)
        ids[i] = -1;
    ids[0] = 0;
    for (;;) {
        long id;
        size_t q;
        int32_t self, no, yes;
        if (!t_next(t, &w, &at)) {
            st = b_err(h, t->b, t->i, GELOS_ERR_TRUNCATED, "expected a node line or '}'");
            goto done;
        }
        if (gelos_span_eq(w, "}"))
            break;
        if (!is_num(w) || gelos_span_to_long(w, &id, -(1l << 24), 0) || (size_t)-id >= ids_cap ||
            ids[-id] < 0 || rt->t.nodes[ids[-id]].question != -2) {
            st = b_err(h, t->b, at, GELOS_ERR_FORMAT,
                       "expected the id of a node named as a child and not yet defined, found "
                       "\"%s\"",
                       gelos_span_show(w, shown, sizeof shown));
            goto done;
        }
        self = ids[-id];
        if (!t_next(t, &w, &at)) {
            st = b_err(h, t->b, t->i, GELOS_ERR_TRUNCATED, "expected a question name");
            goto done;
        }
        q = q_find(h, w);
        if (q == (size_t)-1 || h->stamp[q] != h->blob) {
            st = b_err(h, t->b, at, GELOS_ERR_FORMAT,
                       "expected a question defined before in this tree text, found \"%s\"",
                       gelos_span_show(w, shown, sizeof shown));
            goto done;
        }
        if ((st = t_child(h, t, rt, &cap, &ids, &ids_cap, &no)) ||
            (st = t_child(h, t, rt, &cap, &ids, &ids_cap, &yes)))
            goto done;
        rt->t.nodes[self].question = (int32_t)q;
        rt->t.nodes[self].no = no;
        rt->t.nodes[self].yes = yes;
    }
    for (i = 0; i < rt->t.n_nodes; i++)
        if (rt->t.nodes[i].question == -2) {
            st = b_err(h, t->b, at, GELOS_ERR_FORMAT,
                       "a node named as a child is never defined before this '}'");
            goto done;
        }
done:
    gelos_free(ids);
    return st;
}

/* A tree text: questions and trees. *trees gets *n trees in file order. */
static gelos_status t_trees(hv *h, const blob *b, size_t n_states, rtree **trees, size_t *n)
{
    tok t;
    gelos_span w;
    size_t at, cap = 0;
    gelos_status st = GELOS_OK;
    char shown[64];

    *trees = NULL;
    *n = 0;
    h->blob++;
    t.b = b;
    t.i = 0;
    while (t_next(&t, &w, &at)) {
        const char *lb, *rb;
        size_t state, k;
        rtree *rt;
        if (gelos_span_eq(w, "QS")) {
            if ((st = t_question(h, &t, at)))
                return st;
            continue;
        }
        lb = memchr(w.p, '[', w.n);
        rb = lb ? memchr(lb, ']', w.n - (size_t)(lb - w.p)) : NULL;
        if (!rb ||
            gelos_span_to_size(gelos_span_make(lb + 1, (size_t)(rb - lb - 1)), &state, 1001) ||
            state < 2 || state > n_states + 1)
            return b_err(h, b, at, GELOS_ERR_FORMAT,
                         "expected QS or a tree header {*}[s] with s from 2 to %zu, found \"%s\"",
                         n_states + 1, gelos_span_show(w, shown, sizeof shown));
        if (!(lb == w.p || (lb - w.p == 3 && !memcmp(w.p, "{*}", 3)) ||
              (lb - w.p == 5 && !memcmp(w.p, "{(*)}", 5))))
            return b_err(h, b, at, GELOS_ERR_UNSUPPORTED,
                         "tree %s: only trees for every context ({*}) are supported",
                         gelos_span_show(w, shown, sizeof shown));
        for (k = 0; k < *n; k++)
            if ((*trees)[k].state == state)
                return b_err(h, b, at, GELOS_ERR_FORMAT, "a second tree for state %zu", state);
        if (*n == cap) {
            rtree *nt = gelos_grow(*trees, &cap, cap + 1, sizeof *nt, 8);
            if (!nt)
                return h_nomem(h);
            *trees = nt;
        }
        rt = &(*trees)[(*n)++];
        memset(rt, 0, sizeof *rt);
        rt->state = state;
        if ((st = t_tree(h, &t, rt)))
            return st;
    }
    return GELOS_OK;
}

static void rtrees_free(rtree *t, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        gelos_tree_free(&t[i].t);
    gelos_free(t);
}

static uint32_t get_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static double get_f32(const unsigned char *p)
{
    uint32_t u = get_u32(p);
    float f;
    memcpy(&f, &u, 4);
    return f;
}

/* The tree text of a model, when its range is set: *rt gets *n_rt trees,
 * none (a text without trees) or one per state; the caller frees them
 * (rtrees_free) on success and failure alike. */
static gelos_status h_model_trees(hv *h, const hrange *tree_r, const char *what_tree,
                                  const char *stream, size_t n_states, rtree **rt, size_t *n_rt)
{
    blob tb;
    size_t i, k;
    gelos_status st;
    if (!tree_r->set)
        return GELOS_OK;
    if ((st = h_blob(h, tree_r, what_tree, stream, &tb)) ||
        (st = t_trees(h, &tb, n_states, rt, n_rt)))
        return st;
    if (*n_rt && *n_rt != n_states) {
        for (k = 2; k < n_states + 2; k++) {
            for (i = 0; i < *n_rt && (*rt)[i].state != k; i++)
                ;
            if (i == *n_rt)
                break;
        }
        return b_err(h, &tb, tb.n - 1, GELOS_ERR_FORMAT, "no tree for state %zu", k);
    }
    return GELOS_OK;
}

/* The pdf blob's leading uint32 leaf counts, one per tree (ntree), into
 * counts[ntree]: each at least 1 and at least the largest leaf of its tree
 * (rt, n_rt; none when n_rt is 0), all their pdfs of `size` float32 within
 * the blob. Bytes after the last pdf are warned of. */
static gelos_status h_leaf_counts(hv *h, const blob *pb, const rtree *rt, size_t n_rt, size_t ntree,
                                  size_t size, uint32_t *counts)
{
    size_t i, need;
    if (pb->n < 4 * ntree)
        return b_err(h, pb, pb->n - 1, GELOS_ERR_TRUNCATED,
                     "expected %zu leaf counts (uint32), the range has %zu bytes", ntree, pb->n);
    need = 4 * ntree;
    for (i = 0; i < ntree; i++) {
        counts[i] = get_u32(pb->p + 4 * i);
        if (counts[i] == 0 || (n_rt && counts[i] < rt[i].max_pdf))
            return b_err(h, pb, 4 * i, GELOS_ERR_FORMAT,
                         "tree %zu: %lu pdfs, its leaves need at least %zu (and at least 1)", i + 1,
                         (unsigned long)counts[i], n_rt ? rt[i].max_pdf : (size_t)1);
        if (counts[i] > (pb->n - need) / (4 * size))
            return b_err(h, pb, 4 * i, GELOS_ERR_TRUNCATED,
                         "tree %zu: %lu pdfs of %zu float32 do not fit the range's %zu bytes",
                         i + 1, (unsigned long)counts[i], size, pb->n);
        need += (size_t)counts[i] * 4 * size;
    }
    if (need != pb->n)
        gelos_diag_warn(h->d, "%s: %s: %zu bytes after the last pdf, ignored", h->name, pb->what,
                        pb->n - need);
    return GELOS_OK;
}

/* npdf pdfs of `size` float32 at byte `off` of the pdf blob (tree number
 * `tree`, 0-based, for the messages) into a fresh array in *out (the
 * caller's, set before the values are checked): means finite, then
 * variances positive, then an MSD weight in [0, 1] at 2 * dims. */
static gelos_status h_pdfs(hv *h, const blob *pb, size_t off, size_t npdf, size_t size, size_t dims,
                           size_t tree, double **out)
{
    double *p;
    size_t j;
    if (!(p = gelos_mallocarray(npdf * size, sizeof *p)))
        return h_nomem(h);
    *out = p;
    for (j = 0; j < npdf * size; j++) {
        size_t m = j % size;
        p[j] = get_f32(pb->p + off + 4 * j);
        if (!isfinite(p[j]) || (m >= dims && m < 2 * dims && !(p[j] > 0)) ||
            (m == 2 * dims && !(p[j] >= 0 && p[j] <= 1)))
            return b_err(h, pb, off + 4 * j, GELOS_ERR_FORMAT,
                         "pdf %zu of tree %zu: value %zu is %g, expected %s", j / size + 1,
                         tree + 1, m, p[j],
                         m < dims       ? "a finite mean"
                         : m < 2 * dims ? "a positive variance"
                                        : "an MSD weight in [0, 1]");
    }
    return GELOS_OK;
}

/* The tree of a model without a tree text: one leaf, pdf 0. */
static gelos_status h_leaf_tree(hv *h, gelos_tree *out)
{
    gelos_tree_node *nd = gelos_malloc(sizeof *nd);
    if (!nd)
        return h_nomem(h);
    nd->question = -1;
    nd->no = nd->yes = -1;
    nd->pdf = 0;
    out->nodes = nd;
    out->n_nodes = 1;
    out->n_pdfs = 1;
    return GELOS_OK;
}

/* A model: its tree text (optional) and pdfs, into `out_trees[state-2]`
 * and `out_pdf[state-2]` for each of `n_states` states (1 for durations
 * and GV). Without a tree text, one pdf serves every state. */
static gelos_status h_model(hv *h, const hrange *pdf_r, const hrange *tree_r, const char *what,
                            const char *stream, size_t n_states, size_t size, size_t dims,
                            gelos_tree *out_trees, double **out_pdf)
{
    blob pb;
    rtree *rt = NULL;
    size_t n_rt = 0, ntree, i, k, off;
    gelos_status st;
    char what_tree[48];
    uint32_t *counts = NULL;

    snprintf(what_tree, sizeof what_tree, "%s_TREE", what);
    if ((st = h_blob(h, pdf_r,
                     strcmp(what, "STREAM") ? (strcmp(what, "GV") ? "DURATION_PDF" : "GV_PDF")
                                            : "STREAM_PDF",
                     stream, &pb)))
        return st;
    if ((st = h_model_trees(h, tree_r, what_tree, stream, n_states, &rt, &n_rt)))
        goto done;
    ntree = n_rt ? n_rt : 1;
    if (!(counts = gelos_calloc(ntree, sizeof *counts))) {
        st = h_nomem(h);
        goto done;
    }
    if ((st = h_leaf_counts(h, &pb, rt, n_rt, ntree, size, counts)))
        goto done;
    off = 4 * ntree;
    for (i = 0; i < ntree; i++) {
        size_t idx = n_rt ? rt[i].state - 2 : 0, npdf = counts[i];
        if (!n_rt && npdf > 1) {
            gelos_diag_warn(h->d, "%s: %s has no tree: only the first of its %zu pdfs is used",
                            h->name, pb.what, npdf);
            npdf = 1;
        }
        for (k = 0; k < (n_rt ? 1 : n_states); k++) {
            size_t at = n_rt ? idx : k;
            if ((st = h_pdfs(h, &pb, off, npdf, size, dims, i, &out_pdf[at])))
                goto done;
            if (n_rt) {
                out_trees[at] = rt[i].t;
                memset(&rt[i].t, 0, sizeof rt[i].t);
                out_trees[at].n_pdfs = npdf;
            } else if ((st = h_leaf_tree(h, &out_trees[at])))
                goto done;
        }
        off += (size_t)counts[i] * 4 * size;
    }
done:
    gelos_free(counts);
    rtrees_free(rt, n_rt);
    return st;
}

static gelos_status h_window(hv *h, const hrange *r, const char *stream, size_t w,
                             gelos_vstream *vs)
{
    blob b;
    tok t;
    gelos_span s;
    size_t at, n, k;
    gelos_status st;
    char shown[48];
    if ((st = h_blob(h, r, "STREAM_WIN", stream, &b)))
        return st;
    t.b = &b;
    t.i = 0;
    if (!t_next(&t, &s, &at) || gelos_span_to_size(s, &n, 1000) || n == 0)
        return b_err(h, &b, t.i < b.n ? t.i : b.n - 1, GELOS_ERR_FORMAT,
                     "window %zu: expected the number of coefficients", w + 1);
    if (n % 2 == 0 || n > GELOS_VOICE_MAX_WIN_LEN)
        return b_err(h, &b, at, GELOS_ERR_UNSUPPORTED,
                     "window %zu: %zu coefficients; gelos takes an odd number up to %d", w + 1, n,
                     GELOS_VOICE_MAX_WIN_LEN);
    vs->win_len[w] = n;
    for (k = 0; k < n; k++) {
        if (!t_next(&t, &s, &at))
            return b_err(h, &b, b.n - 1, GELOS_ERR_TRUNCATED,
                         "window %zu: expected coefficient %zu of %zu, found the end", w + 1, k + 1,
                         n);
        if (gelos_span_to_double(s, &vs->win[w][k]))
            return b_err(h, &b, at, GELOS_ERR_FORMAT,
                         "window %zu: expected coefficient %zu of %zu, found \"%s\"", w + 1, k + 1,
                         n, gelos_span_show(s, shown, sizeof shown));
    }
    if (t_next(&t, &s, &at))
        return b_err(h, &b, at, GELOS_ERR_FORMAT,
                     "window %zu: expected the end after %zu coefficients, found \"%s\"", w + 1, n,
                     gelos_span_show(s, shown, sizeof shown));
    return GELOS_OK;
}

static gelos_status h_data(hv *h)
{
    gelos_voice *v = h->v;
    size_t s, w;
    gelos_status st;
    hrange none;

    memset(&none, 0, sizeof none);
    if (!v->n_states)
        return gelos_diag_set(h->d, GELOS_ERR_FORMAT, h->name, 0, 0, -1,
                              "expected NUM_STATES in [GLOBAL]");
    if (!v->sampling_frequency || !v->frame_period)
        return gelos_diag_set(h->d, GELOS_ERR_FORMAT, h->name, 0, 0, -1,
                              "expected SAMPLING_FREQUENCY and FRAME_PERIOD in [GLOBAL]");
    v->rate = (double)v->sampling_frequency / (double)v->frame_period;
    if (!h->dur_pdf.set)
        return gelos_diag_set(h->d, GELOS_ERR_FORMAT, h->name, 0, 0, -1,
                              "expected DURATION_PDF in [POSITION]");
    for (s = 0; s < h->ns; s++) {
        hstream *hs = &h->hs[s];
        if (!hs->vector_length || !hs->n_windows)
            return gelos_diag_set(h->d, GELOS_ERR_FORMAT, h->name, 0, 0, -1,
                                  "expected VECTOR_LENGTH[%s] and NUM_WINDOWS[%s] in [STREAM]",
                                  hs->name, hs->name);
        for (w = 0; w < hs->n_windows; w++)
            if (!hs->win[w].set)
                return gelos_diag_set(h->d, GELOS_ERR_FORMAT, h->name, 0, 0, -1,
                                      "expected STREAM_WIN[%s] in [POSITION]", hs->name);
        if (!hs->pdf.set)
            return gelos_diag_set(h->d, GELOS_ERR_FORMAT, h->name, 0, 0, -1,
                                  "expected STREAM_PDF[%s] in [POSITION]", hs->name);
        if (hs->use_gv && !hs->gv_pdf.set)
            return gelos_diag_set(h->d, GELOS_ERR_FORMAT, h->name, 0, 0, -1,
                                  "USE_GV[%s] is 1 but GV_PDF[%s] is not in [POSITION]", hs->name,
                                  hs->name);
    }
    if ((st = h_model(h, &h->dur_pdf, h->dur_tree.set ? &h->dur_tree : &none, "DURATION", NULL, 1,
                      2 * v->n_states, v->n_states, &v->dur_tree, &v->dur_pdf)))
        return st;
    if (!(v->streams = gelos_calloc(h->ns, sizeof *v->streams)))
        return h_nomem(h);
    v->n_streams = h->ns;
    for (s = 0; s < h->ns; s++) {
        hstream *hs = &h->hs[s];
        gelos_vstream *vs = &v->streams[s];
        memcpy(vs->name, hs->name, sizeof vs->name);
        vs->vector_length = hs->vector_length;
        vs->n_windows = hs->n_windows;
        vs->is_msd = hs->is_msd;
        if (!(vs->trees = gelos_calloc(v->n_states, sizeof *vs->trees)) ||
            !(vs->pdf = gelos_calloc(v->n_states, sizeof *vs->pdf)))
            return h_nomem(h);
        for (w = 0; w < hs->n_windows; w++)
            if ((st = h_window(h, &hs->win[w], hs->name, w, vs)))
                return st;
        if ((st = h_model(h, &hs->pdf, &hs->tree, "STREAM", hs->name, v->n_states,
                          gelos_vstream_pdf_size(vs), vs->vector_length * vs->n_windows, vs->trees,
                          vs->pdf)))
            return st;
        if (hs->gv_pdf.set) {
            if ((st = h_model(h, &hs->gv_pdf, &hs->gv_tree, "GV", hs->name, 1,
                              2 * vs->vector_length, vs->vector_length, &vs->gv_tree, &vs->gv_pdf)))
                return st;
            vs->use_gv = hs->use_gv;
        } else if (hs->gv_tree.set) {
            gelos_diag_warn(h->d, "%s: GV_TREE[%s] without GV_PDF[%s], ignored", h->name, hs->name,
                            hs->name);
        }
    }
    return GELOS_OK;
}

gelos_status gelos_htsvoice_read_src(gelos_src *s, gelos_voice *v, gelos_diag *d)
{
    const char *name = gelos_src_name(s);
    const unsigned char *data = gelos_src_data(s);
    unsigned char *own = NULL;
    uint64_t size = gelos_src_size(s);
    gelos_status st;
    hv h;

    gelos_voice_init(v);
    if (size > ((uint64_t)1 << 31))
        return gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, name, 0, 0, -1,
                              "a voice of %llu bytes: at most 2 GiB are read",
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
    memset(&h, 0, sizeof h);
    h.name = name;
    h.p = data;
    h.size = (size_t)size;
    h.d = d;
    h.v = v;
    if (!(st = h_header(&h)) && !(st = h_data(&h)) && (st = gelos_voice_check(v, d)) != GELOS_OK &&
        st != GELOS_ERR_NOMEM) {
        char msg[sizeof d->message];
        snprintf(msg, sizeof msg, "%s", d ? d->message : "");
        st =
            gelos_diag_set(d, GELOS_ERR_FORMAT, name, 0, 0, -1, "not a voice gelos takes: %s", msg);
    }
    gelos_free(h.hs);
    gelos_free(h.map);
    gelos_free(h.stamp);
    gelos_free(own);
    if (st)
        gelos_voice_free(v);
    return st;
}

static gelos_status gelos_htsvoice_src_door(gelos_src *s, void *out, gelos_diag *d)
{
    return gelos_htsvoice_read_src(s, out, d);
}

gelos_status gelos_htsvoice_read_path(const char *path, gelos_voice *v, gelos_diag *d)
{
    gelos_voice_init(v);
    return gelos_read_path(path, gelos_htsvoice_src_door, v, d);
}

gelos_status gelos_htsvoice_read_file(FILE *f, const char *name, gelos_voice *v, gelos_diag *d)
{
    gelos_voice_init(v);
    return gelos_read_file(f, name, gelos_htsvoice_src_door, v, d);
}

gelos_status gelos_htsvoice_read_mem(const void *data, size_t n, const char *name, gelos_voice *v,
                                     gelos_diag *d)
{
    gelos_voice_init(v);
    return gelos_read_mem(data, n, name, gelos_htsvoice_src_door, v, d);
}
