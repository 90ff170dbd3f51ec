/* Exports for annotators: CORPUS/annotations/<utt>.TextGrid (Praat) and
 * <utt>.eaf (ELAN) with the tiers "face" (A/B/C), "head" (neutral/osc) and
 * "flags" (filled / review stretches), the take's WAV beside them.
 *
 * An annotator edits these files in place and imports them (gelos import).
 * So that a re-run never destroys edits that were not imported yet, gelos
 * records the hash of each file it writes in annotations/.gelos/<file>.fnv
 * and leaves a file alone when its bytes differ both from what gelos wrote
 * and from the last import of that take. */
#include <errno.h>
#include <string.h>
#include <unistd.h>

#include "annotate_internal.h"
#include "gelos_eaf.h"
#include "gelos_text.h"
#include "gelos_textgrid.h"

static const char *face_text(int cls)
{
    return cls == 0 ? "A" : cls == 1 ? "B" : "C";
}

static const char *flag_text(int f)
{
    switch (f) {
    case 1:
        return "filled";
    case 2:
        return "review";
    case 3:
        return "filled+review";
    }
    return "";
}

/* Call add(tier, t0, t1, text) for every stretch of one tier. */
typedef gelos_status (*add_fn)(void *ud, size_t tier, double t0, double t1, const char *text);

static gelos_status emit_tiers(const ann_take *t, add_fn add, void *ud, int skip_empty)
{
    size_t i;
    gelos_status st;
    for (i = 0; i < t->face.n; i++)
        if ((st = add(ud, 0, (double)t->face.u[i].start / t->rate, (double)t->face.u[i].end / t->rate,
                      face_text(t->face.u[i].cls))) != GELOS_OK)
            return st;
    for (i = 0; i < t->head.n; i++)
        if ((st = add(ud, 1, (double)t->head.u[i].start / t->rate, (double)t->head.u[i].end / t->rate,
                      gelos_head_unit_name(t->head.u[i].cls))) != GELOS_OK)
            return st;
    if (!t->flags) {
        return skip_empty ? GELOS_OK : add(ud, 2, 0, (double)t->n / t->rate, "");
    }
    for (i = 0; i < t->n;) {
        size_t j = i;
        while (j < t->n && t->flags[j] == t->flags[i])
            j++;
        if (!(skip_empty && t->flags[i] == 0) &&
            (st = add(ud, 2, (double)i / t->rate, (double)j / t->rate, flag_text(t->flags[i]))) !=
                GELOS_OK)
            return st;
        i = j;
    }
    return GELOS_OK;
}

static gelos_status tg_add(void *ud, size_t tier, double t0, double t1, const char *text)
{
    return gelos_textgrid_add_interval(ud, tier, t0, t1, text);
}

static gelos_status eaf_add(void *ud, size_t tier, double t0, double t1, const char *text)
{
    return gelos_eaf_add_annotation(ud, tier, t0, t1, text);
}

/* 1 when `path` may be (re)written: absent, unchanged since gelos wrote it,
 * or identical to what was last imported for the take. */
static int may_write(const char *corpus, const char *path, const char *rec, const char *utt)
{
    char now[17], was[17] = "", imported[17] = "";
    gelos_src *s = NULL;
    char *meta;
    const char *line;
    size_t len;
    if (!ann_exists(path))
        return 1;
    if (gelos_annotate_file_hash(path, now, NULL) != GELOS_OK)
        return 0;
    if (gelos_src_open_path(&s, rec, NULL) == GELOS_OK) {
        if (gelos_src_getline(s, &line, &len) == 1 && len >= 16) {
            memcpy(was, line, 16);
            was[16] = 0;
        }
        gelos_src_close(s);
    }
    if (strcmp(now, was) == 0)
        return 1;
    meta = gelos_asprintf("%s/corrections/%s.meta", corpus, utt);
    if (meta && gelos_src_open_path(&s, meta, NULL) == GELOS_OK) {
        while (gelos_src_getline(s, &line, &len) == 1)
            if (gelos_span_istarts(gelos_span_make(line, len), "source_hash ") && len >= 12 + 16) {
                memcpy(imported, line + 12, 16);
                imported[16] = 0;
            }
        gelos_src_close(s);
    }
    gelos_free(meta);
    return strcmp(now, imported) == 0;
}

static gelos_status record(const char *path, const char *rec, gelos_diag *d)
{
    char h[18];
    gelos_status st = gelos_annotate_file_hash(path, h, d);
    if (st != GELOS_OK)
        return st;
    h[16] = '\n';
    return gelos_write_file_atomic(rec, h, 17, d);
}

/* The take's WAV as annotations/<utt>.wav: a hard link, else a copy. */
static gelos_status place_wav(const char *src, const char *dst, gelos_diag *d)
{
    gelos_src *s = NULL;
    unsigned char *buf;
    size_t n;
    gelos_status st;
    if (ann_exists(dst))
        return GELOS_OK;
    if (link(src, dst) == 0)
        return GELOS_OK;
    if ((st = gelos_src_open_path(&s, src, d)) != GELOS_OK)
        return st;
    n = (size_t)gelos_src_size(s);
    if (!(buf = gelos_malloc(n ? n : 1))) {
        gelos_src_close(s);
        return gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
    }
    if (gelos_src_read(s, buf, n) != n)
        st = gelos_diag_set(d, GELOS_ERR_IO, src, 0, 0, -1, "read error");
    else
        st = gelos_write_file_atomic(dst, buf, n, d);
    gelos_free(buf);
    gelos_src_close(s);
    return st;
}

/* Absolute form of a path (cwd prefixed when relative, not normalised). */
static char *absolute(const char *p)
{
    char cwd[4096];
    if (p[0] == '/')
        return gelos_strdup(p);
    if (!getcwd(cwd, sizeof cwd))
        return gelos_strdup(p);
    return gelos_asprintf("%s/%s", cwd, p[0] == '.' && p[1] == '/' ? p + 2 : p);
}

gelos_status ann_export_take(const ann_corpus *c, ann_take *t, size_t *n_kept, gelos_diag *d)
{
    char *dir = gelos_asprintf("%s/annotations", c->dir);
    char *recdir = gelos_asprintf("%s/annotations/.gelos", c->dir);
    char *tgp = gelos_asprintf("%s/annotations/%s.TextGrid", c->dir, t->name);
    char *eafp = gelos_asprintf("%s/annotations/%s.eaf", c->dir, t->name);
    char *tgr = gelos_asprintf("%s/annotations/.gelos/%s.TextGrid.fnv", c->dir, t->name);
    char *eafr = gelos_asprintf("%s/annotations/.gelos/%s.eaf.fnv", c->dir, t->name);
    char *wav = gelos_asprintf("%s/annotations/%s.wav", c->dir, t->name);
    char *wavrel = gelos_asprintf("./%s.wav", t->name);
    char *abswav = NULL;
    gelos_textgrid tg;
    gelos_eaf e;
    gelos_status st;

    gelos_textgrid_init(&tg, 0, (double)t->n / t->rate);
    gelos_eaf_init(&e);
    if (!dir || !recdir || !tgp || !eafp || !tgr || !eafr || !wav || !wavrel) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        goto done;
    }
    if ((st = gelos_mkdirs(recdir, d)) != GELOS_OK)
        goto done;
    if (t->audio && (st = place_wav(t->audio, wav, d)) != GELOS_OK)
        goto done;
    if (c->o->textgrid) {
        if (!may_write(c->dir, tgp, tgr, t->name)) {
            (*n_kept)++;
            gelos_diag_warn(d, "%s was edited since gelos wrote it and is not imported: left "
                               "as it is (run 'gelos import' to use it)",
                            tgp);
        } else {
            if ((st = gelos_textgrid_add_tier(&tg, "face", 0, NULL)) != GELOS_OK ||
                (st = gelos_textgrid_add_tier(&tg, "head", 0, NULL)) != GELOS_OK ||
                (st = gelos_textgrid_add_tier(&tg, "flags", 0, NULL)) != GELOS_OK ||
                (st = emit_tiers(t, tg_add, &tg, 0)) != GELOS_OK) {
                st = gelos_diag_set(d, st, tgp, 0, 0, -1, "building the TextGrid");
                goto done;
            }
            if ((st = gelos_textgrid_write_path(tgp, &tg, d)) != GELOS_OK ||
                (st = record(tgp, tgr, d)) != GELOS_OK)
                goto done;
        }
    }
    if (c->o->eaf) {
        if (!may_write(c->dir, eafp, eafr, t->name)) {
            (*n_kept)++;
            gelos_diag_warn(d, "%s was edited since gelos wrote it and is not imported: left "
                               "as it is (run 'gelos import' to use it)",
                            eafp);
        } else {
            if (!(e.author = gelos_strdup("gelos"))) {
                st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
                goto done;
            }
            if (t->audio) {
                if (!(abswav = absolute(wav)) ||
                    (st = gelos_eaf_add_media(&e, abswav, "audio/x-wav", wavrel)) != GELOS_OK) {
                    st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
                    goto done;
                }
            }
            if ((st = gelos_eaf_add_tier(&e, "face", NULL)) != GELOS_OK ||
                (st = gelos_eaf_add_tier(&e, "head", NULL)) != GELOS_OK ||
                (st = gelos_eaf_add_tier(&e, "flags", NULL)) != GELOS_OK ||
                (st = emit_tiers(t, eaf_add, &e, 1)) != GELOS_OK) {
                st = gelos_diag_set(d, st, eafp, 0, 0, -1, "building the EAF document");
                goto done;
            }
            if ((st = gelos_eaf_write_path(eafp, &e, d)) != GELOS_OK ||
                (st = record(eafp, eafr, d)) != GELOS_OK)
                goto done;
        }
    }
done:
    gelos_textgrid_free(&tg);
    gelos_eaf_free(&e);
    gelos_free(dir);
    gelos_free(recdir);
    gelos_free(tgp);
    gelos_free(eafp);
    gelos_free(tgr);
    gelos_free(eafr);
    gelos_free(wav);
    gelos_free(wavrel);
    gelos_free(abswav);
    return st;
}
