/* Exports for annotators: CORPUS/annotations/<utt>.TextGrid (Praat) and
 * <utt>.eaf (ELAN) with the tiers "face" (A/B/C), "head" (neutral/osc) and
 * "flags" (filled / review stretches), the take's WAV beside them.
 *
 * An annotator edits these files in place and imports them (gelos import).
 * So that a re-run never destroys edits that were not imported yet, gelos
 * records the hash of each file it writes in annotations/.gelos/<file>.fnv
 * and leaves a file alone when its bytes differ both from what gelos wrote
 * and from the last import of that take.
 *
 * The file and its record are one commit: the record is written first and
 * names both the new bytes and the ones they replace (which gelos was free
 * to overwrite), then the file is committed. A run killed between the two
 * leaves the old file, which the record still names, so the next run takes
 * it for gelos's own and writes it again rather than freezing it as an
 * annotator's correction.
 *
 * The WAV is a copy (a reflink where the file system can), never a hard
 * link: a corpus shares no storage with RAW, and an edit of one is never an
 * edit of the other. Its source's identity (device, inode, size, times) is
 * recorded in annotations/.gelos/<utt>.wav.src, so a changed WAV is copied
 * again. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <linux/fs.h>
#include <stdint.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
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
        if ((st = add(ud, 0, (double)t->face.u[i].start / t->rate,
                      (double)t->face.u[i].end / t->rate, face_text(t->face.u[i].cls))) != GELOS_OK)
            return st;
    for (i = 0; i < t->head.n; i++)
        if ((st = add(ud, 1, (double)t->head.u[i].start / t->rate,
                      (double)t->head.u[i].end / t->rate,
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

/* The hashes a record names (at most 2; none when unreadable). */
static size_t read_record(const char *rec, char was[2][17])
{
    gelos_annotate_record r;
    if (gelos_annotate_record_read_path(rec, &r, NULL) != GELOS_OK)
        return 0;
    memcpy(was, r.hash, sizeof r.hash);
    return r.n;
}

/* 1 when `path` may be (re)written: absent, one of the versions its record
 * names, or identical to what was last imported for the take. *now gets the
 * file's hash ("" when absent). */
static int may_write(const char *corpus, const char *path, const char *rec, const char *utt,
                     char now[17])
{
    char was[2][17], imported[17] = "";
    gelos_annotate_meta m;
    char *meta;
    size_t n, i;
    now[0] = 0;
    if (!ann_exists(path))
        return 1;
    if (gelos_annotate_file_hash(path, now, NULL) != GELOS_OK)
        return 0;
    n = read_record(rec, was);
    for (i = 0; i < n; i++)
        if (strcmp(now, was[i]) == 0)
            return 1;
    meta = gelos_asprintf("%s/corrections/%s.meta", corpus, utt);
    if (meta && gelos_annotate_meta_read_path(meta, &m, NULL) == GELOS_OK) {
        memcpy(imported, m.source_hash, 17);
        gelos_annotate_meta_free(&m);
    }
    gelos_free(meta);
    return strcmp(now, imported) == 0;
}

/* FNV-1a of n bytes, as gelos_annotate_file_hash computes it for a file. */
static void hash_mem(const unsigned char *p, size_t n, char hex[17])
{
    uint64_t h = 1469598103934665603ull;
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ull;
    }
    snprintf(hex, 17, "%016llx", (unsigned long long)h);
}

typedef gelos_status (*doc_write_fn)(FILE *f, const void *doc, gelos_diag *d);

static gelos_status tg_write(FILE *f, const void *doc, gelos_diag *d)
{
    return gelos_textgrid_write_file(f, doc, d);
}

static gelos_status eaf_write(FILE *f, const void *doc, gelos_diag *d)
{
    return gelos_eaf_write_file(f, doc, d);
}

/* Write `doc` to `path` and its record `rec` as one commit (see the top of
 * this file); `now` is the hash of what `path` holds, "" if nothing. */
static gelos_status write_recorded(const char *path, const char *rec, const char *now,
                                   doc_write_fn fn, const void *doc, gelos_diag *d)
{
    char *buf = NULL, line[40];
    size_t n = 0, k;
    gelos_status st;
    FILE *m = open_memstream(&buf, &n);
    if (!m)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
    st = fn(m, doc, d);
    if (fclose(m) != 0 && st == GELOS_OK)
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
    if (st == GELOS_OK) {
        hash_mem((const unsigned char *)buf, n, line);
        line[16] = '\n';
        k = 17;
        if (now[0] && strcmp(now, line) != 0) {
            memcpy(line + 17, now, 16);
            line[33] = '\n';
            k = 34;
        }
        if ((st = gelos_write_file_atomic(rec, line, k, d)) == GELOS_OK)
            st = gelos_write_file_atomic(path, buf, n, d);
    }
    free(buf); /* open_memstream's buffer comes from malloc */
    return st;
}

/* The identity of a WAV as annotations/.gelos/<utt>.wav.src records it. */
static void wav_identity(const struct stat *sb, char *out, size_t n)
{
    snprintf(out, n, "%llu %llu %lld %lld.%09ld %lld.%09ld\n", (unsigned long long)sb->st_dev,
             (unsigned long long)sb->st_ino, (long long)sb->st_size, (long long)sb->st_mtim.tv_sec,
             (long)sb->st_mtim.tv_nsec, (long long)sb->st_ctim.tv_sec, (long)sb->st_ctim.tv_nsec);
}

/* Copy src to dst atomically: a reflink (FICLONE) where the file system
 * shares blocks copy-on-write, else the bytes. */
static gelos_status copy_file(const char *src, const char *dst, gelos_diag *d)
{
    gelos_afile *af = NULL;
    gelos_status st;
    char buf[65536];
    ssize_t got;
    int in = open(src, O_RDONLY | O_CLOEXEC);
    if (in < 0)
        return gelos_diag_set(d, GELOS_ERR_IO, src, 0, 0, -1, "cannot read: %s", strerror(errno));
    if ((st = gelos_afile_open(&af, dst, d)) != GELOS_OK) {
        close(in);
        return st;
    }
#ifdef FICLONE
    if (ioctl(fileno(gelos_afile_stream(af)), FICLONE, in) == 0) {
        close(in);
        return gelos_afile_commit(af, d);
    }
#endif
    while ((got = read(in, buf, sizeof buf)) > 0)
        if (fwrite(buf, 1, (size_t)got, gelos_afile_stream(af)) != (size_t)got) {
            got = -1;
            break;
        }
    if (got < 0) {
        int e = errno;
        close(in);
        gelos_afile_abort(af);
        return gelos_diag_set(d, GELOS_ERR_IO, dst, 0, 0, -1, "copying %s failed: %s", src,
                              strerror(e));
    }
    close(in);
    return gelos_afile_commit(af, d);
}

/* The take's WAV as annotations/<utt>.wav, a copy of its own; copied again
 * when the source changed (its record differs) or when dst is the source
 * itself (a hard link made by an earlier gelos). */
static gelos_status place_wav(const char *src, const char *dst, const char *rec, gelos_diag *d)
{
    struct stat sb, db;
    char id[160], was[160] = "";
    gelos_src *s = NULL;
    const char *line;
    size_t len;
    gelos_status st;
    if (stat(src, &sb) != 0)
        return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, src, 0, 0, -1, "the take's audio is missing");
    wav_identity(&sb, id, sizeof id);
    if (gelos_src_open_path(&s, rec, NULL) == GELOS_OK) {
        if (gelos_src_getline(s, &line, &len) == 1 && len + 2 < sizeof was) {
            memcpy(was, line, len);
            was[len] = '\n';
            was[len + 1] = 0;
        }
        gelos_src_close(s);
    }
    if (stat(dst, &db) == 0 && !(db.st_dev == sb.st_dev && db.st_ino == sb.st_ino) &&
        db.st_size == sb.st_size && strcmp(id, was) == 0)
        return GELOS_OK;
    if ((st = copy_file(src, dst, d)) != GELOS_OK)
        return st;
    return gelos_write_file_atomic(rec, id, strlen(id), d);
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
    char *wavr = gelos_asprintf("%s/annotations/.gelos/%s.wav.src", c->dir, t->name);
    char now[17];
    char *wavrel = gelos_asprintf("./%s.wav", t->name);
    char *abswav = NULL;
    gelos_textgrid tg;
    gelos_eaf e;
    gelos_status st;

    gelos_textgrid_init(&tg, 0, (double)t->n / t->rate);
    gelos_eaf_init(&e);
    if (!dir || !recdir || !tgp || !eafp || !tgr || !eafr || !wav || !wavr || !wavrel) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, NULL, 0, 0, -1, "out of memory");
        goto done;
    }
    if ((st = gelos_mkdirs(recdir, d)) != GELOS_OK)
        goto done;
    if (t->audio && (st = place_wav(t->audio, wav, wavr, d)) != GELOS_OK)
        goto done;
    if (c->o->textgrid) {
        if (!may_write(c->dir, tgp, tgr, t->name, now)) {
            (*n_kept)++;
            gelos_diag_warn(d,
                            "%s was edited since gelos wrote it and is not imported: left "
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
            if ((st = write_recorded(tgp, tgr, now, tg_write, &tg, d)) != GELOS_OK)
                goto done;
        }
    }
    if (c->o->eaf) {
        if (!may_write(c->dir, eafp, eafr, t->name, now)) {
            (*n_kept)++;
            gelos_diag_warn(d,
                            "%s was edited since gelos wrote it and is not imported: left "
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
            if ((st = write_recorded(eafp, eafr, now, eaf_write, &e, d)) != GELOS_OK)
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
    gelos_free(wavr);
    gelos_free(wavrel);
    gelos_free(abswav);
    return st;
}

static int is_take(const ann_corpus *c, const char *name)
{
    size_t i;
    for (i = 0; i < c->n_takes; i++)
        if (strcmp(c->takes[i].name, name) == 0)
            return 1;
    return 0;
}

gelos_status ann_export_prune(const ann_corpus *c, size_t *n_kept, gelos_diag *d)
{
    static const char *const exts[] = {".TextGrid", ".eaf", ".wav"};
    static const char *const recs[] = {".TextGrid.fnv", ".eaf.fnv", ".wav.src"};
    char *dir = gelos_asprintf("%s/annotations", c->dir);
    gelos_status st = dir ? GELOS_OK : GELOS_ERR_NOMEM;
    size_t e, i;
    for (e = 0; e < 3 && !st; e++) {
        char **names = NULL;
        size_t n = 0;
        if (gelos_list_names(dir, exts[e], &names, &n)) {
            st = GELOS_ERR_NOMEM;
            break;
        }
        for (i = 0; i < n && !st; i++) {
            char now[17];
            char *p, *rec;
            if (is_take(c, names[i]))
                continue;
            p = gelos_asprintf("%s/%s%s", dir, names[i], exts[e]);
            rec = gelos_asprintf("%s/.gelos/%s%s", dir, names[i], recs[e]);
            if (!p || !rec)
                st = GELOS_ERR_NOMEM;
            else if (e < 2 && !may_write(c->dir, p, rec, names[i], now)) {
                (*n_kept)++;
                gelos_diag_warn(d,
                                "%s: take %s is no longer in the corpus, but the file was "
                                "edited since gelos wrote it: left as it is",
                                p, names[i]);
            } else {
                remove(p);
                remove(rec);
            }
            gelos_free(p);
            gelos_free(rec);
        }
        gelos_list_free(names, n);
    }
    gelos_free(dir);
    if (st == GELOS_ERR_NOMEM)
        return gelos_diag_set(d, st, c->dir, 0, 0, -1, "out of memory");
    return st;
}
