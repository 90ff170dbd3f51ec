/* ELAN annotation files (EAF).
 *
 * Format: EAF 3.0 (schema EAFv3.0.xsd of the Max Planck Institute for
 * Psycholinguistics; ELAN's "Annotation Format" documentation). The parts
 * gelos uses, in schema order:
 *
 *   <ANNOTATION_DOCUMENT AUTHOR DATE(xsd:dateTime) VERSION FORMAT="3.0">
 *     <HEADER MEDIA_FILE="" TIME_UNITS="milliseconds">
 *       <MEDIA_DESCRIPTOR MEDIA_URL MIME_TYPE [RELATIVE_MEDIA_URL]/>*
 *       <PROPERTY NAME="lastUsedAnnotationId">n</PROPERTY>
 *     </HEADER>
 *     <TIME_ORDER>
 *       <TIME_SLOT TIME_SLOT_ID="ts1" [TIME_VALUE="ms"]/>*   in time order
 *     </TIME_ORDER>
 *     <TIER TIER_ID LINGUISTIC_TYPE_REF [PARENT_REF]>*
 *       <ANNOTATION>
 *         <ALIGNABLE_ANNOTATION ANNOTATION_ID TIME_SLOT_REF1 TIME_SLOT_REF2>
 *           <ANNOTATION_VALUE>text</ANNOTATION_VALUE>
 *         </ALIGNABLE_ANNOTATION>
 *       or
 *         <REF_ANNOTATION ANNOTATION_ID ANNOTATION_REF> ... value ... </REF_ANNOTATION>
 *       </ANNOTATION>
 *     </TIER>
 *     <LINGUISTIC_TYPE LINGUISTIC_TYPE_ID TIME_ALIGNABLE .../>*
 *     <CONSTRAINT STEREOTYPE DESCRIPTION/>*
 *     ... (LANGUAGE, LOCALE, CONTROLLED_VOCABULARY, LEXICON_REF, EXTERNAL_REF)
 *   </ANNOTATION_DOCUMENT>
 *
 * ELAN leaves TIME_VALUE out for slots of subdivided (unaligned)
 * annotations; their time lies between the valued slots around them in
 * TIME_ORDER, and is interpolated here by position. IDs are xsd:ID, so
 * they cannot start with a digit. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_eaf.h"
#include "gelos_text.h"

#define EAF_MAX_ATTR 32
#define EAF_MAX_DEPTH 64

void gelos_eaf_init(gelos_eaf *e)
{
    memset(e, 0, sizeof *e);
}

void gelos_eaf_free(gelos_eaf *e)
{
    size_t i, k;
    if (!e)
        return;
    for (i = 0; i < e->n_tiers; i++) {
        gelos_eaf_tier *t = &e->tiers[i];
        for (k = 0; k < t->n; k++) {
            gelos_free(t->a[k].id);
            gelos_free(t->a[k].value);
        }
        gelos_free(t->a);
        gelos_free(t->id);
        gelos_free(t->parent);
    }
    gelos_free(e->tiers);
    for (i = 0; i < e->n_media; i++) {
        gelos_free(e->media[i].url);
        gelos_free(e->media[i].mime);
        gelos_free(e->media[i].relative);
    }
    gelos_free(e->media);
    gelos_free(e->author);
    gelos_free(e->date);
    memset(e, 0, sizeof *e);
}

static int unreserved(unsigned char c)
{
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' ||
           c == '.' || c == '_' || c == '~' || c == '/';
}

/* Media entry from already-made strings (taken over on success). */
static gelos_status push_media(gelos_eaf *e, char *url, char *mime, char *rel)
{
    gelos_eaf_media *nm = gelos_reallocarray(e->media, e->n_media + 1, sizeof *nm);
    if (!nm)
        return GELOS_ERR_NOMEM;
    e->media = nm;
    nm[e->n_media].url = url;
    nm[e->n_media].mime = mime;
    nm[e->n_media].relative = rel;
    e->n_media++;
    return GELOS_OK;
}

gelos_status gelos_eaf_add_media(gelos_eaf *e, const char *path, const char *mime,
                                 const char *relative)
{
    static const char hex[] = "0123456789ABCDEF";
    size_t n = strlen(path), i, k = 0, cap;
    char *url = NULL, *m = NULL, *rel = NULL;
    gelos_status st = GELOS_ERR_NOMEM;
    if (gelos_mul_overflow(n, 3, &cap) || gelos_add_overflow(cap, 16, &cap))
        return GELOS_ERR_OVERFLOW;
    if (!(url = gelos_malloc(cap)))
        goto fail;
    memcpy(url, "file://", 7);
    k = 7;
    for (i = 0; i < n; i++) {
        unsigned char c = (unsigned char)path[i];
        if (unreserved(c)) {
            url[k++] = (char)c;
        } else {
            url[k++] = '%';
            url[k++] = hex[c >> 4];
            url[k++] = hex[c & 15];
        }
    }
    url[k] = 0;
    if (!(m = gelos_strdup(mime ? mime : "audio/x-wav")))
        goto fail;
    if (relative && !(rel = gelos_strdup(relative)))
        goto fail;
    if ((st = push_media(e, url, m, rel)) != GELOS_OK)
        goto fail;
    return GELOS_OK;
fail:
    gelos_free(url);
    gelos_free(m);
    gelos_free(rel);
    return st;
}

gelos_status gelos_eaf_add_tier(gelos_eaf *e, const char *id, size_t *index)
{
    gelos_eaf_tier *t;
    if (e->n_tiers == e->cap) {
        gelos_eaf_tier *nt = gelos_grow(e->tiers, &e->cap, e->cap + 1, sizeof *nt, 4);
        if (!nt)
            return GELOS_ERR_NOMEM;
        e->tiers = nt;
    }
    t = &e->tiers[e->n_tiers];
    memset(t, 0, sizeof *t);
    if (!(t->id = gelos_strdup(id)))
        return GELOS_ERR_NOMEM;
    if (index)
        *index = e->n_tiers;
    e->n_tiers++;
    return GELOS_OK;
}

static gelos_status tier_push(gelos_eaf_tier *t, char *id, double start, double end, char *value)
{
    if (t->n == t->cap) {
        gelos_eaf_annotation *na = gelos_grow(t->a, &t->cap, t->cap + 1, sizeof *na, 16);
        if (!na)
            return GELOS_ERR_NOMEM;
        t->a = na;
    }
    t->a[t->n].id = id;
    t->a[t->n].start = start;
    t->a[t->n].end = end;
    t->a[t->n].value = value;
    t->n++;
    return GELOS_OK;
}

gelos_status gelos_eaf_add_annotation(gelos_eaf *e, size_t tier, double start, double end,
                                      const char *value)
{
    gelos_eaf_tier *t;
    char *id = NULL, *v = NULL;
    gelos_status st;
    if (tier >= e->n_tiers || !(start >= 0) || !(end > start) || !isfinite(end))
        return GELOS_ERR_INVALID;
    t = &e->tiers[tier];
    if (t->n && start < t->a[t->n - 1].end)
        return GELOS_ERR_INVALID;
    id = gelos_strdup("");
    v = gelos_strdup(value ? value : "");
    if (!id || !v) {
        st = GELOS_ERR_NOMEM;
        goto fail;
    }
    if ((st = tier_push(t, id, start, end, v)) != GELOS_OK)
        goto fail;
    return GELOS_OK;
fail:
    gelos_free(id);
    gelos_free(v);
    return st;
}

long gelos_eaf_find_tier(const gelos_eaf *e, const char *id)
{
    size_t i;
    for (i = 0; i < e->n_tiers; i++)
        if (strcmp(e->tiers[i].id, id) == 0)
            return (long)i;
    return -1;
}

/* ---- a small XML pull parser ------------------------------------------------- */

typedef struct xml {
    const char *p, *end, *line_start;
    unsigned long line;
    const char *name;
    gelos_diag *d;
} xml;

typedef struct xattr {
    gelos_span name, value; /* value raw (entities not decoded) */
} xattr;

enum { X_EOF, X_START, X_END, X_TEXT, X_CDATA };

typedef struct xev {
    int kind;
    int empty; /* <x/> */
    gelos_span name;
    gelos_span text;
    size_t n_attr;
    xattr attr[EAF_MAX_ATTR];
    unsigned long line, col;
} xev;

static void x_adv(xml *x, size_t n)
{
    while (n-- && x->p < x->end) {
        if (*x->p == '\n') {
            x->line++;
            x->line_start = x->p + 1;
        }
        x->p++;
    }
}

static int x_starts(const xml *x, const char *lit)
{
    size_t n = strlen(lit);
    return (size_t)(x->end - x->p) >= n && memcmp(x->p, lit, n) == 0;
}

/* Advance past `lit`; 0 if the input ends first. */
static int x_skip_past(xml *x, const char *lit)
{
    while (x->p < x->end) {
        if (x_starts(x, lit)) {
            x_adv(x, strlen(lit));
            return 1;
        }
        x_adv(x, 1);
    }
    return 0;
}

static int x_space(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

static int x_namechar(char c)
{
    return !(x_space(c) || c == '>' || c == '/' || c == '=' || c == '<' || c == '"' || c == '\'');
}

static gelos_status x_err(xml *x, unsigned long line, unsigned long col, const char *msg)
{
    return gelos_diag_set(x->d, GELOS_ERR_FORMAT, x->name, line, col, -1, "%s", msg);
}

static void x_skip_space(xml *x)
{
    while (x->p < x->end && x_space(*x->p))
        x_adv(x, 1);
}

/* The name at x->p (possibly empty), consumed. */
static gelos_span x_name(xml *x)
{
    const char *q = x->p;
    while (x->p < x->end && x_namechar(*x->p))
        x_adv(x, 1);
    return gelos_span_make(q, (size_t)(x->p - q));
}

/* Where x->p stands, 1-based, for a message about the byte there. */
static unsigned long x_col(const xml *x)
{
    return (unsigned long)(x->p - x->line_start) + 1;
}

/* Skip the processing instruction ("<?...?>"), comment ("<!--...-->") or
 * declaration ("<!...>", brackets nested as in a DOCTYPE's internal subset)
 * at x->p; ev says where it started. GELOS_ERR_FORMAT when it is not closed. */
static gelos_status x_skip_markup(xml *x, const xev *ev)
{
    int depth = 0;
    if (x_starts(x, "<?"))
        return x_skip_past(x, "?>")
                   ? GELOS_OK
                   : x_err(x, ev->line, ev->col, "processing instruction not closed");
    if (x_starts(x, "<!--"))
        return x_skip_past(x, "-->") ? GELOS_OK : x_err(x, ev->line, ev->col, "comment not closed");
    while (x->p < x->end && !(*x->p == '>' && depth == 0)) {
        if (*x->p == '[')
            depth++;
        else if (*x->p == ']')
            depth--;
        x_adv(x, 1);
    }
    if (x->p >= x->end)
        return x_err(x, ev->line, ev->col, "declaration not closed");
    x_adv(x, 1);
    return GELOS_OK;
}

/* Character data up to the next '<' or the end: an X_TEXT event. */
static gelos_status x_text(xml *x, xev *ev)
{
    const char *q = x->p;
    while (x->p < x->end && *x->p != '<')
        x_adv(x, 1);
    ev->kind = X_TEXT;
    ev->text = gelos_span_make(q, (size_t)(x->p - q));
    return GELOS_OK;
}

/* "<![CDATA[...]]>" at x->p: an X_CDATA event of what stands inside. */
static gelos_status x_cdata(xml *x, xev *ev)
{
    const char *q;
    x_adv(x, 9);
    q = x->p;
    if (!x_skip_past(x, "]]>"))
        return x_err(x, ev->line, ev->col, "CDATA section not closed");
    ev->kind = X_CDATA;
    ev->text = gelos_span_make(q, (size_t)(x->p - 3 - q));
    return GELOS_OK;
}

/* An end tag, x->p at the '/' after its '<': an X_END event. */
static gelos_status x_end_tag(xml *x, xev *ev)
{
    x_adv(x, 1);
    ev->name = x_name(x);
    x_skip_space(x);
    if (ev->name.n == 0 || x->p >= x->end || *x->p != '>')
        return x_err(x, ev->line, ev->col, "malformed end tag");
    x_adv(x, 1);
    ev->kind = X_END;
    return GELOS_OK;
}

/* One name="value" (or name='value') of a start tag at x->p into *a, the
 * value raw. GELOS_ERR_FORMAT, at the byte, when it is not of that form. */
static gelos_status x_read_attr(xml *x, xattr *a)
{
    const char *q;
    char quote;
    a->name = x_name(x);
    x_skip_space(x);
    if (a->name.n == 0 || x->p >= x->end || *x->p != '=')
        return x_err(x, x->line, x_col(x), "expected name=\"value\" in a start tag");
    x_adv(x, 1);
    x_skip_space(x);
    if (x->p >= x->end || (*x->p != '"' && *x->p != '\''))
        return x_err(x, x->line, x_col(x), "expected a quoted attribute value");
    quote = *x->p;
    x_adv(x, 1);
    q = x->p;
    while (x->p < x->end && *x->p != quote && *x->p != '<')
        x_adv(x, 1);
    if (x->p >= x->end || *x->p != quote)
        return x_err(x, x->line, x_col(x), "attribute value not closed");
    a->value = gelos_span_make(q, (size_t)(x->p - q));
    x_adv(x, 1);
    return GELOS_OK;
}

/* A start tag, x->p just after its '<': its name and attributes, ended by
 * '>' or "/>" (ev->empty): an X_START event. GELOS_ERR_TRUNCATED when the
 * file ends inside it, GELOS_ERR_FORMAT for what is malformed in it or for
 * more than EAF_MAX_ATTR attributes. */
static gelos_status x_start_tag(xml *x, xev *ev)
{
    gelos_status st;
    ev->name = x_name(x);
    if (ev->name.n == 0)
        return x_err(x, ev->line, ev->col, "expected an element name after '<'");
    for (;;) {
        xattr a;
        x_skip_space(x);
        if (x->p >= x->end)
            return gelos_diag_set(x->d, GELOS_ERR_TRUNCATED, x->name, ev->line, ev->col, -1,
                                  "start tag not closed before the end of the file");
        if (*x->p == '>') {
            x_adv(x, 1);
            break;
        }
        if (x_starts(x, "/>")) {
            x_adv(x, 2);
            ev->empty = 1;
            break;
        }
        if ((st = x_read_attr(x, &a)) != GELOS_OK)
            return st;
        if (ev->n_attr == EAF_MAX_ATTR)
            return x_err(x, ev->line, ev->col, "more than 32 attributes in one element");
        ev->attr[ev->n_attr++] = a;
    }
    ev->kind = X_START;
    return GELOS_OK;
}

/* The next event of the document into *ev (X_EOF at its end), processing
 * instructions, comments and declarations skipped; ev's spans point into
 * the input. */
static gelos_status x_next(xml *x, xev *ev)
{
    for (;;) {
        gelos_status st;
        ev->line = x->line;
        ev->col = x_col(x);
        ev->empty = 0;
        ev->n_attr = 0;
        if (x->p >= x->end) {
            ev->kind = X_EOF;
            return GELOS_OK;
        }
        if (*x->p != '<')
            return x_text(x, ev);
        if (x_starts(x, "<![CDATA["))
            return x_cdata(x, ev);
        if (x_starts(x, "<?") || x_starts(x, "<!")) {
            if ((st = x_skip_markup(x, ev)) != GELOS_OK)
                return st;
            continue;
        }
        x_adv(x, 1);
        if (x->p < x->end && *x->p == '/')
            return x_end_tag(x, ev);
        return x_start_tag(x, ev);
    }
}

/* Decode character and entity references of raw text into a fresh string;
 * NULL with *bad set on a malformed reference, NULL alone on no memory. */
static char *x_decode(gelos_span s, int *bad)
{
    char *o = gelos_malloc(s.n + 1);
    size_t i = 0, k = 0;
    *bad = 0;
    if (!o)
        return NULL;
    while (i < s.n) {
        if (s.p[i] != '&') {
            o[k++] = s.p[i++];
            continue;
        }
        {
            size_t j = i + 1;
            unsigned long u = 0;
            gelos_span ent;
            while (j < s.n && s.p[j] != ';' && j - i < 12)
                j++;
            if (j >= s.n || s.p[j] != ';') {
                *bad = 1;
                gelos_free(o);
                return NULL;
            }
            ent = gelos_span_make(s.p + i + 1, j - i - 1);
            if (gelos_span_eq(ent, "lt"))
                o[k++] = '<';
            else if (gelos_span_eq(ent, "gt"))
                o[k++] = '>';
            else if (gelos_span_eq(ent, "amp"))
                o[k++] = '&';
            else if (gelos_span_eq(ent, "quot"))
                o[k++] = '"';
            else if (gelos_span_eq(ent, "apos"))
                o[k++] = '\'';
            else if (ent.n >= 2 && ent.p[0] == '#') {
                size_t m;
                int hexa = ent.p[1] == 'x' || ent.p[1] == 'X';
                for (m = hexa ? 2 : 1; m < ent.n; m++) {
                    char c = ent.p[m];
                    int v = (c >= '0' && c <= '9')           ? c - '0'
                            : (hexa && c >= 'a' && c <= 'f') ? c - 'a' + 10
                            : (hexa && c >= 'A' && c <= 'F') ? c - 'A' + 10
                                                             : -1;
                    if (v < 0 || u > 0x10FFFF) {
                        *bad = 1;
                        gelos_free(o);
                        return NULL;
                    }
                    u = u * (hexa ? 16 : 10) + (unsigned long)v;
                }
                if (u == 0 || u > 0x10FFFF || (u >= 0xD800 && u <= 0xDFFF) ||
                    ent.n == (size_t)(hexa ? 2 : 1)) {
                    *bad = 1;
                    gelos_free(o);
                    return NULL;
                }
                /* a reference's UTF-8 is never longer than the reference */
                if (u < 0x80) {
                    o[k++] = (char)u;
                } else if (u < 0x800) {
                    o[k++] = (char)(0xC0 | (u >> 6));
                    o[k++] = (char)(0x80 | (u & 0x3F));
                } else if (u < 0x10000) {
                    o[k++] = (char)(0xE0 | (u >> 12));
                    o[k++] = (char)(0x80 | ((u >> 6) & 0x3F));
                    o[k++] = (char)(0x80 | (u & 0x3F));
                } else {
                    o[k++] = (char)(0xF0 | (u >> 18));
                    o[k++] = (char)(0x80 | ((u >> 12) & 0x3F));
                    o[k++] = (char)(0x80 | ((u >> 6) & 0x3F));
                    o[k++] = (char)(0x80 | (u & 0x3F));
                }
            } else {
                *bad = 1;
                gelos_free(o);
                return NULL;
            }
            i = j + 1;
        }
    }
    o[k] = 0;
    return o;
}

static const xattr *x_attr(const xev *ev, const char *name)
{
    size_t i;
    for (i = 0; i < ev->n_attr; i++)
        if (gelos_span_eq(ev->attr[i].name, name))
            return &ev->attr[i];
    return NULL;
}

/* ---- reading EAF -------------------------------------------------------------- */

typedef struct slot {
    char *id;
    double ms; /* NaN until known */
} slot;

typedef struct pending {
    size_t tier, index;
    char *ref1, *ref2; /* alignable */
    char *ref;         /* REF_ANNOTATION */
} pending;

typedef struct reader {
    xml x;
    gelos_eaf *e;
    slot *slots;
    size_t n_slots, cap_slots;
    pending *pend;
    size_t n_pend, cap_pend;
    gelos_diag *d;
} reader;

static gelos_status attr_dup(reader *r, const xev *ev, const char *name, int required, char **out)
{
    const xattr *a = x_attr(ev, name);
    int bad;
    char el[64];
    *out = NULL;
    if (!a) {
        if (!required)
            return GELOS_OK;
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->x.name, ev->line, ev->col, -1,
                              "<%s> without its %s attribute",
                              gelos_span_show(ev->name, el, sizeof el), name);
    }
    *out = x_decode(a->value, &bad);
    if (!*out)
        return bad ? gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->x.name, ev->line, ev->col, -1,
                                    "malformed character reference in %s", name)
                   : gelos_diag_set(r->d, GELOS_ERR_NOMEM, r->x.name, 0, 0, -1, "out of memory");
    return GELOS_OK;
}

static int cmp_slot_id(const void *a, const void *b)
{
    return strcmp(((const slot *)a)->id, ((const slot *)b)->id);
}

static const slot *find_slot(const reader *r, const char *id)
{
    slot key;
    key.id = (char *)id;
    return r->n_slots == 0 ? NULL
                           : bsearch(&key, r->slots, r->n_slots, sizeof *r->slots, cmp_slot_id);
}

typedef struct ann_ref {
    const char *id;
    size_t pend; /* index into pend */
} ann_ref;

static int cmp_ann_ref(const void *a, const void *b)
{
    return strcmp(((const ann_ref *)a)->id, ((const ann_ref *)b)->id);
}

/* Times of every annotation from its slots or its parent's. */
static gelos_status resolve(reader *r)
{
    size_t i, prev = (size_t)-1;
    ann_ref *refs = NULL;
    gelos_status st = GELOS_OK;

    /* slots without a value: interpolated by position between valued ones */
    for (i = 0; i < r->n_slots; i++) {
        if (isnan(r->slots[i].ms))
            continue;
        if (prev != (size_t)-1 && i > prev + 1) {
            size_t k;
            for (k = prev + 1; k < i; k++)
                r->slots[k].ms = r->slots[prev].ms + (r->slots[i].ms - r->slots[prev].ms) *
                                                         (double)(k - prev) / (double)(i - prev);
        }
        prev = i;
    }
    for (i = 0; i < r->n_slots; i++)
        if (isnan(r->slots[i].ms)) /* before the first or after the last valued slot */
            r->slots[i].ms = prev == (size_t)-1 ? 0 : r->slots[prev].ms;
    gelos_sort(r->slots, r->n_slots, sizeof *r->slots, cmp_slot_id);
    for (i = 0; i + 1 < r->n_slots; i++)
        if (strcmp(r->slots[i].id, r->slots[i + 1].id) == 0)
            return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->x.name, 0, 0, -1,
                                  "time slot id \"%s\" used twice", r->slots[i].id);
    for (i = 0; i < r->n_pend; i++) {
        pending *p = &r->pend[i];
        gelos_eaf_annotation *a = &r->e->tiers[p->tier].a[p->index];
        const slot *s1, *s2;
        if (p->ref)
            continue;
        s1 = find_slot(r, p->ref1);
        s2 = find_slot(r, p->ref2);
        if (!s1 || !s2)
            return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->x.name, 0, 0, -1,
                                  "annotation \"%s\" names an unknown time slot \"%s\"", a->id,
                                  !s1 ? p->ref1 : p->ref2);
        a->start = s1->ms / 1000.0;
        a->end = s2->ms / 1000.0;
    }
    /* reference annotations: follow parents (at most 32 levels) */
    if (r->n_pend) {
        refs = gelos_mallocarray(r->n_pend, sizeof *refs);
        if (!refs)
            return gelos_diag_set(r->d, GELOS_ERR_NOMEM, r->x.name, 0, 0, -1, "out of memory");
        for (i = 0; i < r->n_pend; i++) {
            refs[i].id = r->e->tiers[r->pend[i].tier].a[r->pend[i].index].id;
            refs[i].pend = i;
        }
        gelos_sort(refs, r->n_pend, sizeof *refs, cmp_ann_ref);
    }
    for (i = 0; i < r->n_pend; i++) {
        size_t cur = i, depth;
        gelos_eaf_annotation *a = &r->e->tiers[r->pend[i].tier].a[r->pend[i].index];
        for (depth = 0; r->pend[cur].ref && depth < 32; depth++) {
            ann_ref key, *hit;
            key.id = r->pend[cur].ref;
            hit = bsearch(&key, refs, r->n_pend, sizeof *refs, cmp_ann_ref);
            if (!hit) {
                st = gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->x.name, 0, 0, -1,
                                    "annotation \"%s\" refers to an unknown annotation \"%s\"",
                                    a->id, r->pend[cur].ref);
                goto done;
            }
            cur = hit->pend;
        }
        if (r->pend[cur].ref) {
            st = gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->x.name, 0, 0, -1,
                                "annotation \"%s\": references nest too deep or loop", a->id);
            goto done;
        }
        if (cur != i) {
            const gelos_eaf_annotation *root =
                &r->e->tiers[r->pend[cur].tier].a[r->pend[cur].index];
            a->start = root->start;
            a->end = root->end;
        }
    }
done:
    gelos_free(refs);
    return st;
}

/* Where parse_doc is in the document: the open elements, the tier and the
 * annotation being read, and its value's text so far. */
typedef struct doc_state {
    gelos_span stack[EAF_MAX_DEPTH];
    size_t depth;
    long cur_tier; /* -1 outside a TIER */
    pending cur;   /* annotation being read */
    int in_ann, in_value, seen_root;
    char *value, *ann_id;
    size_t value_n;
} doc_state;

static gelos_status doc_nomem(reader *r)
{
    return gelos_diag_set(r->d, GELOS_ERR_NOMEM, r->x.name, 0, 0, -1, "out of memory");
}

/* Text or CDATA inside an ANNOTATION_VALUE, appended to the value. */
static gelos_status doc_text(reader *r, doc_state *ds, const xev *ev)
{
    char *piece, *nv;
    int bad = 0;
    size_t pn;
    if (!ds->in_value)
        return GELOS_OK;
    piece = ev->kind == X_CDATA ? gelos_span_dup(ev->text) : x_decode(ev->text, &bad);
    if (!piece)
        return bad ? gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->x.name, ev->line, ev->col, -1,
                                    "malformed character reference")
                   : doc_nomem(r);
    pn = strlen(piece);
    nv = gelos_reallocarray(ds->value, ds->value_n + pn + 1, 1);
    if (!nv) {
        gelos_free(piece);
        return doc_nomem(r);
    }
    ds->value = nv;
    memcpy(ds->value + ds->value_n, piece, pn + 1);
    ds->value_n += pn;
    gelos_free(piece);
    return GELOS_OK;
}

static gelos_status doc_root(reader *r, doc_state *ds, const xev *ev)
{
    char el[64];
    gelos_status st;
    if (ds->seen_root || !gelos_span_eq(ev->name, "ANNOTATION_DOCUMENT"))
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->x.name, ev->line, ev->col, -1,
                              "expected the root element ANNOTATION_DOCUMENT, found <%s>",
                              gelos_span_show(ev->name, el, sizeof el));
    ds->seen_root = 1;
    if ((st = attr_dup(r, ev, "AUTHOR", 0, &r->e->author)) ||
        (st = attr_dup(r, ev, "DATE", 0, &r->e->date)))
        return st;
    return GELOS_OK;
}

static gelos_status doc_media(reader *r, const xev *ev)
{
    char *url, *mime, *rel;
    gelos_status st;
    if ((st = attr_dup(r, ev, "MEDIA_URL", 1, &url)) != GELOS_OK)
        return st;
    if ((st = attr_dup(r, ev, "MIME_TYPE", 0, &mime)) != GELOS_OK) {
        gelos_free(url);
        return st;
    }
    if ((st = attr_dup(r, ev, "RELATIVE_MEDIA_URL", 0, &rel)) != GELOS_OK ||
        (!mime && !(mime = gelos_strdup(""))) ||
        (st = push_media(r->e, url, mime, rel)) != GELOS_OK) {
        gelos_free(url);
        gelos_free(mime);
        gelos_free(rel);
        if (st == GELOS_OK)
            st = GELOS_ERR_NOMEM;
        if (st == GELOS_ERR_NOMEM)
            gelos_diag_set(r->d, st, r->x.name, 0, 0, -1, "out of memory");
        return st;
    }
    return GELOS_OK;
}

static gelos_status doc_slot(reader *r, const xev *ev)
{
    const xattr *v = x_attr(ev, "TIME_VALUE");
    slot s;
    char el[64];
    gelos_status st;
    s.ms = NAN;
    if (v) {
        unsigned long ms;
        if (gelos_span_to_ulong(gelos_span_trim(v->value), &ms, 0xFFFFFFFFul))
            return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->x.name, ev->line, ev->col, -1,
                                  "TIME_VALUE \"%s\" is not a whole number of ms",
                                  gelos_span_show(v->value, el, sizeof el));
        s.ms = (double)ms;
    }
    if ((st = attr_dup(r, ev, "TIME_SLOT_ID", 1, &s.id)) != GELOS_OK)
        return st;
    if (r->n_slots == r->cap_slots) {
        slot *ns = gelos_grow(r->slots, &r->cap_slots, r->cap_slots + 1, sizeof *ns, 64);
        if (!ns) {
            gelos_free(s.id);
            return doc_nomem(r);
        }
        r->slots = ns;
    }
    r->slots[r->n_slots++] = s;
    return GELOS_OK;
}

static gelos_status doc_tier(reader *r, doc_state *ds, const xev *ev)
{
    char *id, *parent;
    size_t idx;
    gelos_status st;
    if ((st = attr_dup(r, ev, "TIER_ID", 1, &id)) != GELOS_OK)
        return st;
    if ((st = attr_dup(r, ev, "PARENT_REF", 0, &parent)) != GELOS_OK) {
        gelos_free(id);
        return st;
    }
    st = gelos_eaf_add_tier(r->e, id, &idx);
    gelos_free(id);
    if (st != GELOS_OK) {
        gelos_free(parent);
        gelos_diag_set(r->d, st, r->x.name, 0, 0, -1, "out of memory");
        return st;
    }
    r->e->tiers[idx].parent = parent;
    ds->cur_tier = (long)idx;
    return GELOS_OK;
}

static int is_annotation(gelos_span name)
{
    return gelos_span_eq(name, "ALIGNABLE_ANNOTATION") || gelos_span_eq(name, "REF_ANNOTATION");
}

/* An annotation opens: its id and its time slots or the annotation it
 * refers to. */
static gelos_status doc_annotation_open(reader *r, doc_state *ds, const xev *ev)
{
    int align = gelos_span_eq(ev->name, "ALIGNABLE_ANNOTATION");
    gelos_status st;
    if (ds->cur_tier < 0 || ds->in_ann)
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->x.name, ev->line, ev->col, -1,
                              "annotation outside a tier");
    memset(&ds->cur, 0, sizeof ds->cur);
    if ((st = attr_dup(r, ev, "ANNOTATION_ID", 1, &ds->ann_id)) ||
        (align && (st = attr_dup(r, ev, "TIME_SLOT_REF1", 1, &ds->cur.ref1))) ||
        (align && (st = attr_dup(r, ev, "TIME_SLOT_REF2", 1, &ds->cur.ref2))) ||
        (!align && (st = attr_dup(r, ev, "ANNOTATION_REF", 1, &ds->cur.ref))))
        return st;
    ds->in_ann = 1;
    gelos_free(ds->value);
    ds->value = NULL;
    ds->value_n = 0;
    return GELOS_OK;
}

/* An annotation closes: pushed on its tier with its value, its times left
 * for resolve. */
static gelos_status doc_annotation_close(reader *r, doc_state *ds)
{
    gelos_eaf_tier *t = &r->e->tiers[ds->cur_tier];
    gelos_status st;
    if (!ds->value && !(ds->value = gelos_strdup("")))
        return doc_nomem(r);
    if (r->n_pend == r->cap_pend) {
        pending *np = gelos_grow(r->pend, &r->cap_pend, r->cap_pend + 1, sizeof *np, 64);
        if (!np)
            return doc_nomem(r);
        r->pend = np;
    }
    if ((st = tier_push(t, ds->ann_id, NAN, NAN, ds->value)) != GELOS_OK) {
        gelos_diag_set(r->d, st, r->x.name, 0, 0, -1, "out of memory");
        return st;
    }
    ds->ann_id = NULL;
    ds->value = NULL;
    ds->value_n = 0;
    ds->cur.tier = (size_t)ds->cur_tier;
    ds->cur.index = t->n - 1;
    r->pend[r->n_pend++] = ds->cur;
    memset(&ds->cur, 0, sizeof ds->cur);
    ds->in_ann = 0;
    return GELOS_OK;
}

/* A start tag: the element's own work, then it is pushed on the stack.
 * *closed is set when it also closes at once (an empty annotation). */
static gelos_status doc_start(reader *r, doc_state *ds, const xev *ev, int *closed)
{
    char el[64];
    gelos_status st = GELOS_OK;
    *closed = 0;
    if (ds->depth == 0) {
        st = doc_root(r, ds, ev);
    } else if (gelos_span_eq(ev->name, "HEADER")) {
        const xattr *u = x_attr(ev, "TIME_UNITS");
        if (u && !gelos_span_eq(u->value, "milliseconds"))
            return gelos_diag_set(r->d, GELOS_ERR_UNSUPPORTED, r->x.name, ev->line, ev->col, -1,
                                  "TIME_UNITS \"%s\": only milliseconds are supported",
                                  gelos_span_show(u->value, el, sizeof el));
    } else if (gelos_span_eq(ev->name, "MEDIA_DESCRIPTOR")) {
        st = doc_media(r, ev);
    } else if (gelos_span_eq(ev->name, "TIME_SLOT")) {
        st = doc_slot(r, ev);
    } else if (gelos_span_eq(ev->name, "TIER")) {
        st = doc_tier(r, ds, ev);
    } else if (is_annotation(ev->name)) {
        st = doc_annotation_open(r, ds, ev);
    } else if (gelos_span_eq(ev->name, "ANNOTATION_VALUE") && ds->in_ann) {
        ds->in_value = 1;
    }
    if (st)
        return st;
    if (ev->empty && !is_annotation(ev->name)) {
        ds->in_value = 0;
        if (ds->depth == 0)
            return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->x.name, ev->line, ev->col, -1,
                                  "empty document element");
        return GELOS_OK;
    }
    if (ds->depth == EAF_MAX_DEPTH)
        return gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->x.name, ev->line, ev->col, -1,
                              "elements nested deeper than %d", EAF_MAX_DEPTH);
    ds->stack[ds->depth++] = ev->name;
    if (ev->empty) {
        ds->depth--; /* an empty annotation element closes at once */
        *closed = 1;
    }
    return GELOS_OK;
}

/* An element named `name` closed. */
static gelos_status doc_closed(reader *r, doc_state *ds, gelos_span name)
{
    if (gelos_span_eq(name, "ANNOTATION_VALUE"))
        ds->in_value = 0;
    else if (is_annotation(name) && ds->in_ann)
        return doc_annotation_close(r, ds);
    else if (gelos_span_eq(name, "TIER"))
        ds->cur_tier = -1;
    return GELOS_OK;
}

static gelos_status parse_doc(reader *r)
{
    xev ev;
    doc_state ds;
    gelos_status st = GELOS_OK;
    char el[64];

    memset(&ds, 0, sizeof ds);
    ds.cur_tier = -1;
    for (;;) {
        int closed = 1;
        if ((st = x_next(&r->x, &ev)) != GELOS_OK)
            goto fail;
        if (ev.kind == X_EOF)
            break;
        if (ev.kind == X_TEXT || ev.kind == X_CDATA) {
            if ((st = doc_text(r, &ds, &ev)) != GELOS_OK)
                goto fail;
            continue;
        }
        if (ev.kind == X_END) {
            if (ds.depth == 0 || ds.stack[ds.depth - 1].n != ev.name.n ||
                memcmp(ds.stack[ds.depth - 1].p, ev.name.p, ev.name.n) != 0) {
                st = gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->x.name, ev.line, ev.col, -1,
                                    "end tag </%s> does not close the open element",
                                    gelos_span_show(ev.name, el, sizeof el));
                goto fail;
            }
            ds.depth--;
        } else if ((st = doc_start(r, &ds, &ev, &closed)) != GELOS_OK) {
            goto fail;
        }
        if (closed && (st = doc_closed(r, &ds, ev.name)) != GELOS_OK)
            goto fail;
    }
    if (!ds.seen_root) {
        st = gelos_diag_set(r->d, GELOS_ERR_FORMAT, r->x.name, ev.line, ev.col, -1,
                            "no ANNOTATION_DOCUMENT element");
        goto fail;
    }
    if (ds.depth) {
        st = gelos_diag_set(r->d, GELOS_ERR_TRUNCATED, r->x.name, ev.line, ev.col, -1,
                            "file ends inside <%s>",
                            gelos_span_show(ds.stack[ds.depth - 1], el, sizeof el));
        goto fail;
    }
    return GELOS_OK;
fail:
    gelos_free(ds.value);
    gelos_free(ds.ann_id);
    gelos_free(ds.cur.ref1);
    gelos_free(ds.cur.ref2);
    gelos_free(ds.cur.ref);
    return st ? st : GELOS_ERR_FORMAT;
}

gelos_status gelos_eaf_read_src(gelos_src *s, gelos_eaf *e, gelos_diag *d)
{
    uint64_t size = gelos_src_size(s);
    char *text = NULL;
    size_t n, i, off = 0;
    reader r;
    gelos_status st;

    gelos_eaf_init(e);
    memset(&r, 0, sizeof r);
    if (size > (uint64_t)1 << 31)
        return gelos_diag_set(d, GELOS_ERR_RANGE, gelos_src_name(s), 0, 0, -1,
                              "file larger than 2 GiB");
    n = (size_t)size;
    if (!(text = gelos_malloc(n ? n : 1)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, gelos_src_name(s), 0, 0, -1, "out of memory");
    if (gelos_src_read(s, text, n) != n) {
        gelos_free(text);
        return gelos_diag_set(d, GELOS_ERR_IO, gelos_src_name(s), 0, 0,
                              (long long)gelos_src_tell(s), "read error");
    }
    if (n >= 3 && (unsigned char)text[0] == 0xEF && (unsigned char)text[1] == 0xBB &&
        (unsigned char)text[2] == 0xBF)
        off = 3;
    r.x.p = r.x.line_start = text + off;
    r.x.end = text + n;
    r.x.line = 1;
    r.x.name = gelos_src_name(s);
    r.x.d = d;
    r.e = e;
    r.d = d;
    if ((st = parse_doc(&r)) == GELOS_OK)
        st = resolve(&r);
    e->n_slots = r.n_slots;
    for (i = 0; i < r.n_slots; i++)
        gelos_free(r.slots[i].id);
    for (i = 0; i < r.n_pend; i++) {
        gelos_free(r.pend[i].ref1);
        gelos_free(r.pend[i].ref2);
        gelos_free(r.pend[i].ref);
    }
    gelos_free(r.slots);
    gelos_free(r.pend);
    gelos_free(text);
    if (st != GELOS_OK)
        gelos_eaf_free(e);
    return st;
}

gelos_status gelos_eaf_read_path(const char *path, gelos_eaf *e, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    gelos_eaf_init(e);
    if ((st = gelos_src_open_path(&s, path, d)) != GELOS_OK)
        return st;
    st = gelos_eaf_read_src(s, e, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_eaf_read_file(FILE *f, const char *name, gelos_eaf *e, gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    gelos_eaf_init(e);
    if ((st = gelos_src_open_file(&s, f, name, d)) != GELOS_OK)
        return st;
    st = gelos_eaf_read_src(s, e, d);
    gelos_src_close(s);
    return st;
}

gelos_status gelos_eaf_read_mem(const void *data, size_t n, const char *name, gelos_eaf *e,
                                gelos_diag *d)
{
    gelos_src *s = NULL;
    gelos_status st;
    gelos_eaf_init(e);
    if ((st = gelos_src_open_mem(&s, data, n, name, d)) != GELOS_OK)
        return st;
    st = gelos_eaf_read_src(s, e, d);
    gelos_src_close(s);
    return st;
}

/* ---- writing ------------------------------------------------------------------- */

static void put_esc(FILE *f, const char *s)
{
    for (; *s; s++) {
        switch (*s) {
        case '&':
            fputs("&amp;", f);
            break;
        case '<':
            fputs("&lt;", f);
            break;
        case '>':
            fputs("&gt;", f);
            break;
        case '"':
            fputs("&quot;", f);
            break;
        case '\'':
            fputs("&apos;", f);
            break;
        default:
            fputc(*s, f);
        }
    }
}

static int cmp_ll(const void *a, const void *b)
{
    long long x = *(const long long *)a, y = *(const long long *)b;
    return x < y ? -1 : x > y;
}

static long long to_ms(double s)
{
    return (long long)floor(s * 1000.0 + 0.5);
}

static size_t slot_of(const long long *times, size_t n, long long ms)
{
    const long long *hit = bsearch(&ms, times, n, sizeof *times, cmp_ll);
    return (size_t)(hit - times) + 1;
}

gelos_status gelos_eaf_write_file(FILE *f, const gelos_eaf *e, gelos_diag *d)
{
    size_t n_ann = 0, i, k, n_times = 0, id = 0;
    long long *times = NULL;

    for (i = 0; i < e->n_tiers; i++)
        n_ann += e->tiers[i].n;
    if (n_ann && !(times = gelos_mallocarray(n_ann, 2 * sizeof *times)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    for (i = 0; i < e->n_tiers; i++)
        for (k = 0; k < e->tiers[i].n; k++) {
            const gelos_eaf_annotation *a = &e->tiers[i].a[k];
            long long s = to_ms(a->start), t = to_ms(a->end);
            if (!(a->start >= 0) || !isfinite(a->end) || t <= s) {
                gelos_free(times);
                return gelos_diag_set(d, GELOS_ERR_INVALID, NULL, 0, 0, -1,
                                      "tier \"%s\", annotation %zu: [%g, %g] s is shorter than "
                                      "1 ms or negative",
                                      e->tiers[i].id, k + 1, a->start, a->end);
            }
            times[n_times++] = s;
            times[n_times++] = t;
        }
    if (n_times) {
        gelos_sort(times, n_times, sizeof *times, cmp_ll);
        for (i = 1, k = 1; i < n_times; i++)
            if (times[i] != times[k - 1])
                times[k++] = times[i];
        n_times = k;
    }
    fputs("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ANNOTATION_DOCUMENT AUTHOR=\"", f);
    put_esc(f, e->author ? e->author : "");
    fputs("\" DATE=\"", f);
    put_esc(f, e->date ? e->date : "1970-01-01T00:00:00+00:00");
    fputs("\" FORMAT=\"3.0\" VERSION=\"3.0\" "
          "xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
          "xsi:noNamespaceSchemaLocation=\"http://www.mpi.nl/tools/elan/EAFv3.0.xsd\">\n"
          "    <HEADER MEDIA_FILE=\"\" TIME_UNITS=\"milliseconds\">\n",
          f);
    for (i = 0; i < e->n_media; i++) {
        fputs("        <MEDIA_DESCRIPTOR MEDIA_URL=\"", f);
        put_esc(f, e->media[i].url);
        fputs("\" MIME_TYPE=\"", f);
        put_esc(f, e->media[i].mime ? e->media[i].mime : "audio/x-wav");
        if (e->media[i].relative) {
            fputs("\" RELATIVE_MEDIA_URL=\"", f);
            put_esc(f, e->media[i].relative);
        }
        fputs("\"/>\n", f);
    }
    fprintf(f, "        <PROPERTY NAME=\"lastUsedAnnotationId\">%zu</PROPERTY>\n    </HEADER>\n",
            n_ann);
    fputs("    <TIME_ORDER>\n", f);
    for (i = 0; i < n_times; i++)
        fprintf(f, "        <TIME_SLOT TIME_SLOT_ID=\"ts%zu\" TIME_VALUE=\"%lld\"/>\n", i + 1,
                times[i]);
    fputs("    </TIME_ORDER>\n", f);
    for (i = 0; i < e->n_tiers; i++) {
        const gelos_eaf_tier *t = &e->tiers[i];
        fputs("    <TIER LINGUISTIC_TYPE_REF=\"default-lt\" TIER_ID=\"", f);
        put_esc(f, t->id);
        fputs(t->n ? "\">\n" : "\"/>\n", f);
        for (k = 0; k < t->n; k++) {
            const gelos_eaf_annotation *a = &t->a[k];
            fprintf(f,
                    "        <ANNOTATION>\n"
                    "            <ALIGNABLE_ANNOTATION ANNOTATION_ID=\"a%zu\" "
                    "TIME_SLOT_REF1=\"ts%zu\" TIME_SLOT_REF2=\"ts%zu\">\n"
                    "                <ANNOTATION_VALUE>",
                    ++id, slot_of(times, n_times, to_ms(a->start)),
                    slot_of(times, n_times, to_ms(a->end)));
            put_esc(f, a->value);
            fputs(
                "</ANNOTATION_VALUE>\n            </ALIGNABLE_ANNOTATION>\n        </ANNOTATION>\n",
                f);
        }
        if (t->n)
            fputs("    </TIER>\n", f);
    }
    fputs("    <LINGUISTIC_TYPE GRAPHIC_REFERENCES=\"false\" LINGUISTIC_TYPE_ID=\"default-lt\" "
          "TIME_ALIGNABLE=\"true\"/>\n"
          "    <CONSTRAINT DESCRIPTION=\"Time subdivision of parent annotation's time interval, "
          "no time gaps allowed within this interval\" STEREOTYPE=\"Time_Subdivision\"/>\n"
          "    <CONSTRAINT DESCRIPTION=\"Symbolic subdivision of a parent annotation. "
          "Annotations refering to the same parent are ordered\" "
          "STEREOTYPE=\"Symbolic_Subdivision\"/>\n"
          "    <CONSTRAINT DESCRIPTION=\"1-1 association with a parent annotation\" "
          "STEREOTYPE=\"Symbolic_Association\"/>\n"
          "    <CONSTRAINT DESCRIPTION=\"Time alignable annotations within the parent "
          "annotation's time interval, gaps are allowed\" STEREOTYPE=\"Included_In\"/>\n"
          "</ANNOTATION_DOCUMENT>\n",
          f);
    gelos_free(times);
    if (ferror(f))
        return gelos_diag_set(d, GELOS_ERR_IO, NULL, 0, 0, -1, "write error");
    return GELOS_OK;
}

static gelos_status write_cb(FILE *f, const void *ctx, gelos_diag *d)
{
    return gelos_eaf_write_file(f, ctx, d);
}

gelos_status gelos_eaf_write_path(const char *path, const gelos_eaf *e, gelos_diag *d)
{
    return gelos_write_atomic(path, write_cb, e, d);
}
