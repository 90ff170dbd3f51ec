/* Importing an annotator's corrections (TextGrid or EAF) into
 * CORPUS/corrections/:
 *   <utt>.face.lab, <utt>.head.lab   the corrected units, frame-aligned,
 *                                    HTK label files (100 ns)
 *   <utt>.meta                       "data_hash H" (FNV-1a of the take's
 *                                    clean/ or takes/ C3D when imported),
 *                                    "data_file", "source", "source_hash"
 * The annotate stage reads these before anything automatic and never
 * writes them; it warns when the take's data hash no longer matches. */
#include <ctype.h>
#include <math.h>
#include <string.h>

#include "annotate_internal.h"
#include "gelos_c3d.h"
#include "gelos_eaf.h"
#include "gelos_text.h"
#include "gelos_textgrid.h"

typedef struct seg {
    double t0, t1;
    const char *text;
} seg;

static int ends_with_ci(const char *s, const char *suf)
{
    size_t n = strlen(s), m = strlen(suf), i;
    if (n < m)
        return 0;
    for (i = 0; i < m; i++)
        if (tolower((unsigned char)s[n - m + i]) != tolower((unsigned char)suf[i]))
            return 0;
    return 1;
}

/* Canonical label of an annotator's text, or NULL. */
static const char *canon(const char *text, int head, char *buf, size_t n)
{
    gelos_span s = gelos_span_trim(gelos_span_cstr(text));
    if (s.n == 0 || s.n >= n)
        return NULL;
    if (head) {
        if (gelos_span_ieq(s, "neutral"))
            return "neutral";
        if (gelos_span_ieq(s, "osc"))
            return "osc";
        return NULL;
    }
    if (s.n == 1 &&
        (toupper((unsigned char)s.p[0]) == 'A' || toupper((unsigned char)s.p[0]) == 'B' ||
         toupper((unsigned char)s.p[0]) == 'C')) {
        buf[0] = (char)toupper((unsigned char)s.p[0]);
        buf[1] = 0;
        return buf;
    }
    return NULL;
}

/* One tier's segments -> frame-aligned units -> corrections/<utt>.<kind>.lab */
static gelos_status write_tier(const char *corpus, const char *utt, const char *src,
                               const char *tier, const seg *sg, size_t n, int head, double rate,
                               size_t n_frames, gelos_diag *d)
{
    gelos_htk_lab lab, out;
    gelos_units u;
    char buf[16], *p = NULL;
    size_t i;
    gelos_status st = GELOS_OK;

    gelos_htk_lab_init(&lab);
    gelos_htk_lab_init(&out);
    gelos_units_init(&u);
    for (i = 0; i < n; i++) {
        const char *l = canon(sg[i].text, head, buf, sizeof buf);
        if (!l) {
            st = gelos_diag_set(d, GELOS_ERR_FORMAT, src, 0, 0, -1,
                                "tier \"%s\", interval %zu [%.3f, %.3f] s: label \"%s\" is not "
                                "one of %s",
                                tier, i + 1, sg[i].t0, sg[i].t1, sg[i].text,
                                head ? "neutral, osc" : "A, B, C");
            goto done;
        }
        if ((st = gelos_htk_lab_add(&lab, (long long)floor(sg[i].t0 * 1e7 + 0.5),
                                    (long long)floor(sg[i].t1 * 1e7 + 0.5), l)) != GELOS_OK) {
            st = gelos_diag_set(d, st, src, 0, 0, -1, "tier \"%s\", interval %zu: bad times", tier,
                                i + 1);
            goto done;
        }
    }
    if ((st = gelos_units_from_lab(&lab, head, rate, n_frames, &u, d)) != GELOS_OK) {
        gelos_diag_prefix(d, "%s: tier \"%s\": ", src, tier);
        goto done;
    }
    if ((st = gelos_units_to_lab(&u, head, 0, rate, &out)) != GELOS_OK) {
        st = gelos_diag_set(d, st, src, 0, 0, -1, "out of memory");
        goto done;
    }
    if (!(p = gelos_asprintf("%s/corrections/%s.%s.lab", corpus, utt, head ? "head" : "face"))) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        goto done;
    }
    st = gelos_htk_lab_write_path(p, &out, d);
done:
    gelos_free(p);
    gelos_htk_lab_free(&lab);
    gelos_htk_lab_free(&out);
    gelos_units_free(&u);
    return st;
}

/* The utterance a file of corrections is for when none is given: its
 * name without folder and extension, into stem (n bytes). */
static void utt_of_path(const char *path, char *stem, size_t n)
{
    const char *b = strrchr(path, '/'), *dot;
    b = b ? b + 1 : path;
    dot = strrchr(b, '.');
    snprintf(stem, n, "%.*s", (int)(dot ? (size_t)(dot - b) : strlen(b)), b);
}

/* Whether path is an EAF rather than a TextGrid: by its extension, else by
 * its first byte after a byte-order mark and blank lines ('<'). */
static int is_eaf_path(const char *path)
{
    FILE *f;
    int ch;
    if (ends_with_ci(path, ".eaf"))
        return 1;
    if (ends_with_ci(path, ".TextGrid"))
        return 0;
    f = fopen(path, "rb");
    ch = f ? fgetc(f) : EOF;
    while (ch == 0xEF || ch == 0xBB || ch == 0xBF || ch == ' ' || ch == '\n' || ch == '\r')
        ch = fgetc(f);
    if (f)
        fclose(f);
    return ch == '<';
}

/* The take the corrections are for, clean/<utt>.c3d or else
 * takes/<utt>.c3d: *rel relative to the corpus, *data the whole path
 * (fresh, the caller frees both; NULL when memory ran out). */
static void take_of(const char *corpus_dir, const char *utt, char **rel, char **data)
{
    *rel = gelos_asprintf("clean/%s.c3d", utt);
    *data = *rel ? gelos_asprintf("%s/%s", corpus_dir, *rel) : NULL;
    if (*data && !ann_exists(*data)) {
        gelos_free(*rel);
        gelos_free(*data);
        *rel = gelos_asprintf("takes/%s.c3d", utt);
        *data = *rel ? gelos_asprintf("%s/%s", corpus_dir, *rel) : NULL;
    }
}

/* The intervals of the tier `name` (of the EAF e or the TextGrid tg) into
 * *sg (fresh, the caller frees it) and *n; *n is 0 when there is no such
 * tier (or, in a TextGrid, it is a point tier). GELOS_ERR_NOMEM, unsaid. */
static gelos_status tier_segments(int is_eaf, const gelos_eaf *e, const gelos_textgrid *tg,
                                  const char *name, seg **sg, size_t *n)
{
    size_t i;
    long ti;
    *sg = NULL;
    *n = 0;
    if (is_eaf) {
        if ((ti = gelos_eaf_find_tier(e, name)) < 0)
            return GELOS_OK;
        if (!(*sg = gelos_calloc(e->tiers[ti].n + 1, sizeof **sg)))
            return GELOS_ERR_NOMEM;
        *n = e->tiers[ti].n;
        for (i = 0; i < *n; i++) {
            (*sg)[i].t0 = e->tiers[ti].a[i].start;
            (*sg)[i].t1 = e->tiers[ti].a[i].end;
            (*sg)[i].text = e->tiers[ti].a[i].value;
        }
        return GELOS_OK;
    }
    ti = gelos_textgrid_find_tier(tg, name);
    if (ti < 0 || tg->tiers[ti].is_point)
        return GELOS_OK;
    if (!(*sg = gelos_calloc(tg->tiers[ti].n + 1, sizeof **sg)))
        return GELOS_ERR_NOMEM;
    *n = tg->tiers[ti].n;
    for (i = 0; i < *n; i++) {
        (*sg)[i].t0 = tg->tiers[ti].items[i].xmin;
        (*sg)[i].t1 = tg->tiers[ti].items[i].xmax;
        (*sg)[i].text = tg->tiers[ti].items[i].text;
    }
    return GELOS_OK;
}

/* The text of corrections/<utt>.meta: the hashes of the take and of the
 * source, the take's file, the source and the tiers found. Fresh (the
 * caller frees it); NULL when memory ran out. */
static char *meta_text(const char *hash, const char *src_hash, char *rel, const char *path,
                       int found)
{
    gelos_annotate_meta m;
    memset(&m, 0, sizeof m);
    memcpy(m.data_hash, hash, 17);
    memcpy(m.source_hash, src_hash, 17);
    m.data_file = rel;
    m.source = (char *)path;
    m.tiers = found;
    return gelos_annotate_meta_format(&m);
}

gelos_status gelos_annotate_import(const char *corpus_dir, const char *path, const char *utt,
                                   int *tiers, gelos_diag *d)
{
    char stem[512], hash[17], src_hash[17];
    char *data = NULL, *meta = NULL, *dir = NULL, *rel = NULL, *text;
    gelos_take tk;
    gelos_textgrid tg;
    gelos_eaf e;
    seg *sg = NULL;
    int is_eaf, found = 0, pass;
    gelos_status st;

    memset(&tk, 0, sizeof tk);
    memset(&tg, 0, sizeof tg);
    gelos_eaf_init(&e);
    if (tiers)
        *tiers = 0;
    if (!utt) {
        utt_of_path(path, stem, sizeof stem);
        utt = stem;
    }
    is_eaf = is_eaf_path(path);
    take_of(corpus_dir, utt, &rel, &data);
    dir = gelos_asprintf("%s/corrections", corpus_dir);
    meta = gelos_asprintf("%s/corrections/%s.meta", corpus_dir, utt);
    if (!data || !dir || !meta) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        goto done;
    }
    if (!ann_exists(data)) {
        st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, data, 0, 0, -1,
                            "no take %s in the corpus (neither clean/ nor takes/)", utt);
        goto done;
    }
    if ((st = gelos_c3d_load_take(data, &tk, d)) != GELOS_OK ||
        (st = gelos_annotate_file_hash(data, hash, d)) != GELOS_OK ||
        (st = gelos_annotate_file_hash(path, src_hash, d)) != GELOS_OK)
        goto done;
    if (is_eaf)
        st = gelos_eaf_read_path(path, &e, d);
    else
        st = gelos_textgrid_read_path(path, &tg, d);
    if (st != GELOS_OK)
        goto done;
    if ((st = gelos_mkdirs(dir, d)) != GELOS_OK)
        goto done;
    for (pass = 0; pass < 2; pass++) {
        const char *name = pass ? "head" : "face";
        size_t n;
        gelos_free(sg);
        if ((st = tier_segments(is_eaf, &e, &tg, name, &sg, &n)) != GELOS_OK) {
            st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
            goto done;
        }
        if (n == 0)
            continue;
        if ((st = write_tier(corpus_dir, utt, path, name, sg, n, pass, tk.rate, tk.n_frames, d)) !=
            GELOS_OK)
            goto done;
        found |= 1 << pass;
    }
    if (!found) {
        st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, path, 0, 0, -1,
                            "neither a \"face\" nor a \"head\" interval tier");
        goto done;
    }
    if (!(text = meta_text(hash, src_hash, rel, path, found))) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        goto done;
    }
    st = gelos_write_file_atomic(meta, text, strlen(text), d);
    gelos_free(text);
    if (tiers)
        *tiers = found;
done:
    gelos_free(sg);
    gelos_free(data);
    gelos_free(rel);
    gelos_free(dir);
    gelos_free(meta);
    gelos_take_free(&tk);
    gelos_textgrid_free(&tg);
    gelos_eaf_free(&e);
    return st;
}
