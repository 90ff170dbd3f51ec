/* The small records beside corrections and exports:
 *
 *   CORPUS/corrections/<utt>.meta   what gelos_annotate_import recorded, one
 *                                   "key value" line each (LF or CRLF):
 *       data_hash H      FNV-1a of the take's data when imported
 *       data_file REL    that file, relative to the corpus
 *       source PATH      the imported TextGrid or EAF
 *       source_hash H    FNV-1a of that file
 *       tiers [face] [head]
 *     H is 16 lowercase or uppercase hexadecimal digits. Unknown keys are
 *     skipped (a later version may add some); a known key twice, a hash
 *     that is not 16 hex digits, an empty path or a tier other than face
 *     and head is an error at its line.
 *   CORPUS/annotations/.gelos/<file>.fnv   the FNV-1a of the version of
 *     <file> gelos writes, and, on a second line, of the one it replaces
 *     (see export.c); nothing else.
 */
#include <ctype.h>
#include <string.h>

#include "annotate_internal.h"
#include "gelos_text.h"

void gelos_annotate_meta_free(gelos_annotate_meta *m)
{
    if (!m)
        return;
    gelos_free(m->data_file);
    gelos_free(m->source);
    memset(m, 0, sizeof *m);
}

static int is_hash(gelos_span v)
{
    size_t i;
    if (v.n != 16)
        return 0;
    for (i = 0; i < 16; i++)
        if (!isxdigit((unsigned char)v.p[i]))
            return 0;
    return 1;
}

/* v's text, lower-cased, into out[17] */
static void copy_hash(gelos_span v, char out[17])
{
    size_t i;
    for (i = 0; i < 16; i++)
        out[i] = (char)tolower((unsigned char)v.p[i]);
    out[16] = 0;
}

static gelos_status meta_read_src(gelos_src *s, void *out, gelos_diag *d)
{
    gelos_annotate_meta *m = out;
    const char *name = gelos_src_name(s), *line;
    size_t len, lineno = 0;
    int seen = 0, r;
    while ((r = gelos_src_getline(s, &line, &len)) == 1) {
        gelos_span l = gelos_span_trim(gelos_span_make(line, len)), key, v;
        size_t sp = 0;
        int bit;
        lineno++;
        if (l.n == 0)
            continue;
        while (sp < l.n && l.p[sp] != ' ' && l.p[sp] != '\t')
            sp++;
        key = gelos_span_make(l.p, sp);
        v = gelos_span_trim(gelos_span_make(l.p + sp, l.n - sp));
        if (memchr(l.p, 0, l.n))
            return gelos_diag_set(d, GELOS_ERR_FORMAT, name, (unsigned long)lineno, 0, -1,
                                  "a NUL byte in the line");
        bit = gelos_span_ieq(key, "data_hash")     ? 1
              : gelos_span_ieq(key, "data_file")   ? 2
              : gelos_span_ieq(key, "source")      ? 4
              : gelos_span_ieq(key, "source_hash") ? 8
              : gelos_span_ieq(key, "tiers")       ? 16
                                                   : 0;
        if (!bit)
            continue;
        if (seen & bit)
            return gelos_diag_set(d, GELOS_ERR_FORMAT, name, (unsigned long)lineno, 1, -1,
                                  "'%.*s' a second time", (int)key.n, key.p);
        seen |= bit;
        if (bit == 1 || bit == 8) {
            if (!is_hash(v))
                return gelos_diag_set(d, GELOS_ERR_FORMAT, name, (unsigned long)lineno,
                                      (unsigned long)(sp + 2), -1,
                                      "expected 16 hexadecimal digits after '%.*s', found \"%.*s\"",
                                      (int)key.n, key.p, (int)(v.n > 40 ? 40 : v.n), v.p);
            copy_hash(v, bit == 1 ? m->data_hash : m->source_hash);
        } else if (bit == 2 || bit == 4) {
            char **dst = bit == 2 ? &m->data_file : &m->source;
            if (v.n == 0)
                return gelos_diag_set(d, GELOS_ERR_FORMAT, name, (unsigned long)lineno,
                                      (unsigned long)(sp + 1), -1, "expected a path after '%.*s'",
                                      (int)key.n, key.p);
            if (!(*dst = gelos_strndup(v.p, v.n)))
                return gelos_diag_set(d, GELOS_ERR_NOMEM, name, (unsigned long)lineno, 0, -1,
                                      "out of memory");
        } else {
            size_t i = 0;
            while (i < v.n) {
                size_t j = i;
                gelos_span w;
                while (j < v.n && v.p[j] != ' ' && v.p[j] != '\t')
                    j++;
                w = gelos_span_make(v.p + i, j - i);
                if (gelos_span_ieq(w, "face"))
                    m->tiers |= 1;
                else if (gelos_span_ieq(w, "head"))
                    m->tiers |= 2;
                else if (w.n)
                    return gelos_diag_set(d, GELOS_ERR_FORMAT, name, (unsigned long)lineno,
                                          (unsigned long)(sp + 2 + i), -1,
                                          "expected the tier 'face' or 'head', found \"%.*s\"",
                                          (int)(w.n > 40 ? 40 : w.n), w.p);
                i = j + 1;
            }
        }
    }
    if (r < 0)
        return gelos_diag_set(d, gelos_src_error(s) ? GELOS_ERR_IO : GELOS_ERR_NOMEM, name,
                              (unsigned long)lineno + 1, 0, -1, "read failed");
    return GELOS_OK;
}

static gelos_status meta_door(gelos_status st, gelos_annotate_meta *m)
{
    if (st)
        gelos_annotate_meta_free(m);
    return st;
}

gelos_status gelos_annotate_meta_read_src(gelos_src *s, gelos_annotate_meta *m, gelos_diag *d)
{
    memset(m, 0, sizeof *m);
    return meta_door(meta_read_src(s, m, d), m);
}

gelos_status gelos_annotate_meta_read_path(const char *path, gelos_annotate_meta *m, gelos_diag *d)
{
    memset(m, 0, sizeof *m);
    return meta_door(gelos_read_path(path, meta_read_src, m, d), m);
}

gelos_status gelos_annotate_meta_read_mem(const void *data, size_t n, const char *name,
                                          gelos_annotate_meta *m, gelos_diag *d)
{
    memset(m, 0, sizeof *m);
    return meta_door(gelos_read_mem(data, n, name, meta_read_src, m, d), m);
}

char *gelos_annotate_meta_format(const gelos_annotate_meta *m)
{
    /* absent fields are left out, so the text reads back as `m` */
    return gelos_asprintf(
        "%s%s%s%s%s%s%s%s%s%s%s%stiers%s%s\n", m->data_hash[0] ? "data_hash " : "", m->data_hash,
        m->data_hash[0] ? "\n" : "", m->data_file ? "data_file " : "",
        m->data_file ? m->data_file : "", m->data_file ? "\n" : "", m->source ? "source " : "",
        m->source ? m->source : "", m->source ? "\n" : "", m->source_hash[0] ? "source_hash " : "",
        m->source_hash, m->source_hash[0] ? "\n" : "", m->tiers & 1 ? " face" : "",
        m->tiers & 2 ? " head" : "");
}

static gelos_status record_read_src(gelos_src *s, void *out, gelos_diag *d)
{
    gelos_annotate_record *rec = out;
    const char *name = gelos_src_name(s), *line;
    size_t len, lineno = 0;
    int r;
    while ((r = gelos_src_getline(s, &line, &len)) == 1) {
        gelos_span l = gelos_span_trim(gelos_span_make(line, len));
        lineno++;
        if (l.n == 0)
            continue;
        if (rec->n == 2)
            return gelos_diag_set(d, GELOS_ERR_FORMAT, name, (unsigned long)lineno, 1, -1,
                                  "a third hash (a record names at most two)");
        if (!is_hash(l))
            return gelos_diag_set(d, GELOS_ERR_FORMAT, name, (unsigned long)lineno, 1, -1,
                                  "expected 16 hexadecimal digits, found \"%.*s\"",
                                  (int)(l.n > 40 ? 40 : l.n), l.p);
        copy_hash(l, rec->hash[rec->n++]);
    }
    if (r < 0)
        return gelos_diag_set(d, gelos_src_error(s) ? GELOS_ERR_IO : GELOS_ERR_NOMEM, name,
                              (unsigned long)lineno + 1, 0, -1, "read failed");
    return GELOS_OK;
}

gelos_status gelos_annotate_record_read_path(const char *path, gelos_annotate_record *r,
                                             gelos_diag *d)
{
    gelos_status st;
    memset(r, 0, sizeof *r);
    if ((st = gelos_read_path(path, record_read_src, r, d)))
        memset(r, 0, sizeof *r);
    return st;
}

gelos_status gelos_annotate_record_read_mem(const void *data, size_t n, const char *name,
                                            gelos_annotate_record *r, gelos_diag *d)
{
    gelos_status st;
    memset(r, 0, sizeof *r);
    if ((st = gelos_read_mem(data, n, name, record_read_src, r, d)))
        memset(r, 0, sizeof *r);
    return st;
}
