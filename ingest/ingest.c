/* Ingest: find capture files, read them, write canonical takes and a
 * manifest. Sessions are taken from the utterance name: the part before the
 * first '_' ("s1_u003" -> session "s1"), whatever session the file itself
 * records; a name without '_' keeps the file's session, or "" when it has
 * none. */
#define _DEFAULT_SOURCE /* realpath */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "gelos_c3d.h"
#include "gelos_ingest.h"
#include "gelos_json.h"
#include "gelos_motive.h"
#include "gelos_qtm.h"
#include "gelos_trc.h"
#include "gelos_columns.h"
#include "gelos_guard.h"

const char *gelos_capture_format_name(gelos_capture_format f)
{
    switch (f) {
    case GELOS_FORMAT_UNKNOWN:
        return "unknown";
    case GELOS_FORMAT_MOTIVE_CSV:
        return "Motive CSV";
    case GELOS_FORMAT_C3D:
        return "C3D";
    case GELOS_FORMAT_TRC:
        return "TRC";
    case GELOS_FORMAT_QTM_TSV:
        return "QTM TSV";
    case GELOS_FORMAT_COLUMNS:
        return "columns";
    }
    return "unknown";
}

static int has_ext(const char *path, const char *ext)
{
    size_t n = strlen(path), e = strlen(ext);
    return n > e && strcasecmp(path + n - e, ext) == 0;
}

gelos_capture_format gelos_ingest_detect(const char *path)
{
    unsigned char b[16];
    size_t got = 0;
    FILE *f = fopen(path, "rb");
    memset(b, 0, sizeof b);
    if (f) {
        got = fread(b, 1, sizeof b, f);
        fclose(f);
        /* C3D: word 1 holds the parameter block (usually 2) and 0x50. */
        if (got >= 2 && b[1] == 0x50)
            return GELOS_FORMAT_C3D;
        if (got >= 12 && memcmp(b, "PathFileType", 12) == 0)
            return GELOS_FORMAT_TRC;
    }
    if (has_ext(path, ".c3d"))
        return GELOS_FORMAT_C3D;
    if (has_ext(path, ".csv"))
        return GELOS_FORMAT_MOTIVE_CSV;
    if (has_ext(path, ".trc"))
        return GELOS_FORMAT_TRC;
    /* QTM's exports open with NO_OF_FRAMES (NO_OF_CAMERAS in some
     * versions); any other .tsv is taken as plain columns. */
    if (has_ext(path, ".tsv"))
        return got >= 6 && memcmp(b, "NO_OF_", 6) == 0 ? GELOS_FORMAT_QTM_TSV
                                                       : GELOS_FORMAT_COLUMNS;
    if (has_ext(path, ".txt"))
        return GELOS_FORMAT_COLUMNS;
    return GELOS_FORMAT_UNKNOWN;
}

static char *stem_of(const char *path)
{
    const char *base = strrchr(path, '/');
    const char *dot;
    base = base ? base + 1 : path;
    dot = strrchr(base, '.');
    return gelos_strndup(base, dot && dot != base ? (size_t)(dot - base) : strlen(base));
}

gelos_status gelos_ingest_load(const char *path, gelos_take *t, gelos_diag *d)
{
    return gelos_ingest_load_opts(path, NULL, t, d);
}

gelos_status gelos_ingest_load_opts(const char *path, const gelos_ingest_opts *o, gelos_take *t,
                                    gelos_diag *d)
{
    gelos_status st;
    gelos_capture_format fmt = gelos_ingest_detect(path);
    gelos_c3d_read_opts co;
    gelos_columns_opts cols;
    char *stem;
    memset(t, 0, sizeof *t);
    memset(&co, 0, sizeof co);
    co.point_scale = o ? o->point_scale : 0;
    /* --columns: a .csv is a plain table, not a Motive export */
    if (o && o->columns && fmt == GELOS_FORMAT_MOTIVE_CSV)
        fmt = GELOS_FORMAT_COLUMNS;
    switch (fmt) {
    case GELOS_FORMAT_C3D:
        st = gelos_c3d_load_take_opts(path, &co, t, d);
        break;
    case GELOS_FORMAT_MOTIVE_CSV:
        st = gelos_motive_load_take(path, t, d);
        break;
    case GELOS_FORMAT_TRC:
        st = gelos_trc_read_path(path, t, d);
        break;
    case GELOS_FORMAT_QTM_TSV:
        st = gelos_qtm_read_path(path, t, d);
        break;
    case GELOS_FORMAT_COLUMNS:
        st = gelos_columns_opts_parse(o ? o->columns : NULL, &cols, d);
        if (!st)
            st = gelos_columns_read_path(path, &cols, t, d);
        break;
    case GELOS_FORMAT_UNKNOWN:
    default:
        return gelos_diag_set(
            d, GELOS_ERR_UNSUPPORTED, path, 0, 0, -1,
            "not a capture file gelos reads (expected a Motive CSV export, a C3D, TRC or "
            "QTM TSV file, or columns)");
    }
    if (st)
        return st;
    /* The file name is the utterance id: Motive's "Take Name" is often the
     * session's name, shared by many exports. */
    stem = stem_of(path);
    if (!stem) {
        gelos_take_free(t);
        return gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
    }
    gelos_free(t->name);
    t->name = stem;
    /* The session is the name's part before its first '_', whatever the
     * file records (a take copied or linked under another session's name
     * moves to that session); a name without '_' keeps the file's, if any. */
    if (strchr(stem, '_') || !t->session || !t->session[0]) {
        const char *us = strchr(stem, '_');
        char *sess = gelos_strndup(stem, us ? (size_t)(us - stem) : 0);
        if (!sess) {
            gelos_take_free(t);
            return gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
        }
        gelos_free(t->session);
        t->session = sess;
    }
    return GELOS_OK;
}

static int cmp_name_ptr(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* ---- scanning ----------------------------------------------------------
 * A folder is walked so that its captures are what it holds and nothing
 * else: entries in name order (the same files win whatever order the file
 * system lists them in); each real folder read once, by device and inode (a
 * link back up, "loop -> .", no longer reads a folder again and again); a
 * symbolic link followed only when it leads to a place inside the folder
 * given ("up -> .." took takes from a sibling folder); the corpus being
 * written, and any other gelos corpus (manifest.json beside takes/), left
 * out (with C3D input, a second run read the corpus's clean takes as raw
 * captures); a
 * file reached under two names taken once. */

typedef struct found {
    char *path;
    char *stem;
    int kind; /* KIND_*: captures in order of preference, audio last */
    dev_t dev;
    ino_t ino;
    int via_link; /* reached through a symbolic link */
} found;

typedef struct found_list {
    found *v;
    size_t n, cap;
} found_list;

static gelos_status found_add(found_list *l, const char *path, int kind, const struct stat *sb,
                              int via_link)
{
    if (l->n == l->cap) {
        found *nv = gelos_grow(l->v, &l->cap, l->cap + 1, sizeof *nv, 64);
        if (!nv)
            return GELOS_ERR_NOMEM;
        l->v = nv;
    }
    l->v[l->n].path = gelos_strdup(path);
    l->v[l->n].stem = stem_of(path);
    l->v[l->n].kind = kind;
    l->v[l->n].dev = sb ? sb->st_dev : 0;
    l->v[l->n].ino = sb ? sb->st_ino : 0;
    l->v[l->n].via_link = via_link;
    if (!l->v[l->n].path || !l->v[l->n].stem) {
        gelos_free(l->v[l->n].path);
        gelos_free(l->v[l->n].stem);
        return GELOS_ERR_NOMEM;
    }
    l->n++;
    return GELOS_OK;
}

enum { KIND_CSV = 0, KIND_C3D, KIND_TRC, KIND_TSV, KIND_TXT, KIND_WAV };

/* .txt is a capture only when named as an input: a folder's .txt files are
 * more often notes than columns (scan_dir skips them). */
static int kind_of(const char *path)
{
    if (has_ext(path, ".csv"))
        return KIND_CSV;
    if (has_ext(path, ".c3d"))
        return KIND_C3D;
    if (has_ext(path, ".trc"))
        return KIND_TRC;
    if (has_ext(path, ".tsv"))
        return KIND_TSV;
    if (has_ext(path, ".txt"))
        return KIND_TXT;
    if (has_ext(path, ".wav"))
        return KIND_WAV;
    return -1;
}

typedef struct dev_ino {
    dev_t dev;
    ino_t ino;
} dev_ino;

typedef struct scan_ctx {
    found_list *l;
    const char *root; /* real path of the folder given, no trailing '/' */
    dev_ino *seen;    /* folders read so far */
    size_t n_seen, cap_seen;
    dev_ino out; /* the corpus being written */
    int has_out;
    gelos_diag *d;
} scan_ctx;

static int seen_has(const scan_ctx *c, const struct stat *sb)
{
    size_t i;
    for (i = 0; i < c->n_seen; i++)
        if (c->seen[i].dev == sb->st_dev && c->seen[i].ino == sb->st_ino)
            return 1;
    return 0;
}

static gelos_status seen_add(scan_ctx *c, const struct stat *sb)
{
    if (c->n_seen == c->cap_seen) {
        dev_ino *nv = gelos_grow(c->seen, &c->cap_seen, c->cap_seen + 1, sizeof *nv, 32);
        if (!nv)
            return GELOS_ERR_NOMEM;
        c->seen = nv;
    }
    c->seen[c->n_seen].dev = sb->st_dev;
    c->seen[c->n_seen].ino = sb->st_ino;
    c->n_seen++;
    return GELOS_OK;
}

/* 1 when real path `rp` is `root` or inside it. */
static int inside(const char *root, const char *rp)
{
    size_t n = strlen(root);
    if (n == 1 && root[0] == '/')
        return 1;
    return strncmp(rp, root, n) == 0 && (rp[n] == '\0' || rp[n] == '/');
}

/* 1 when folder `p` holds a gelos corpus. */
static int is_corpus(const char *p)
{
    char *m = gelos_asprintf("%s/manifest.json", p), *t = gelos_asprintf("%s/takes", p);
    struct stat a, b;
    int r =
        m && t && stat(m, &a) == 0 && S_ISREG(a.st_mode) && stat(t, &b) == 0 && S_ISDIR(b.st_mode);
    gelos_free(m);
    gelos_free(t);
    return r;
}

static gelos_status scan_dir(scan_ctx *c, const char *dir, int depth)
{
    DIR *dp;
    struct dirent *e;
    char **names = NULL;
    size_t n = 0, cap = 0, i;
    gelos_status st = GELOS_OK;
    if (depth > 16)
        return GELOS_OK;
    dp = opendir(dir);
    if (!dp)
        return gelos_diag_set(c->d, GELOS_ERR_IO, dir, 0, 0, -1, "cannot read folder");
    while ((e = readdir(dp)) != NULL) {
        if (e->d_name[0] == '.' || strcmp(e->d_name, "truth") == 0)
            continue;
        if (n == cap) {
            char **nv = gelos_grow(names, &cap, cap + 1, sizeof *nv, 64);
            if (!nv) {
                st = GELOS_ERR_NOMEM;
                break;
            }
            names = nv;
        }
        if (!(names[n] = gelos_strdup(e->d_name))) {
            st = GELOS_ERR_NOMEM;
            break;
        }
        n++;
    }
    closedir(dp);
    gelos_sort(names, n, sizeof *names, cmp_name_ptr);
    for (i = 0; i < n && st == GELOS_OK; i++) {
        char *p = gelos_asprintf("%s/%s", dir, names[i]);
        struct stat lb, sb;
        int link = 0;
        if (!p) {
            st = GELOS_ERR_NOMEM;
            break;
        }
        if (lstat(p, &lb) == 0 && S_ISLNK(lb.st_mode)) {
            char *rp = realpath(p, NULL);
            link = 1;
            if (!rp) {
                gelos_diag_warn(c->d, "%s: a symbolic link to nothing: skipped", p);
                gelos_free(p);
                continue;
            }
            if (!inside(c->root, rp)) {
                gelos_diag_warn(c->d, "%s: a symbolic link leading out of %s (to %s): skipped", p,
                                c->root, rp);
                free(rp);
                gelos_free(p);
                continue;
            }
            free(rp);
        }
        if (stat(p, &sb) == 0) {
            if (S_ISDIR(sb.st_mode)) {
                if (c->has_out && sb.st_dev == c->out.dev && sb.st_ino == c->out.ino) {
                    /* the corpus being written: never its own input */
                } else if (seen_has(c, &sb)) {
                    if (link)
                        gelos_diag_warn(c->d,
                                        "%s: a symbolic link to a folder already read: "
                                        "skipped",
                                        p);
                } else if (is_corpus(p)) {
                    gelos_diag_warn(c->d,
                                    "%s: a gelos corpus (manifest.json and takes/), not "
                                    "captures: skipped",
                                    p);
                    st = seen_add(c, &sb);
                } else if ((st = seen_add(c, &sb)) == GELOS_OK) {
                    st = scan_dir(c, p, depth + 1);
                }
            } else if (S_ISREG(sb.st_mode) && kind_of(p) >= 0 && kind_of(p) != KIND_TXT) {
                st = found_add(c->l, p, kind_of(p), &sb, link);
            }
        }
        gelos_free(p);
    }
    for (i = 0; i < n; i++)
        gelos_free(names[i]);
    gelos_free(names);
    if (st == GELOS_ERR_NOMEM)
        gelos_diag_set(c->d, st, dir, 0, 0, -1, "out of memory listing the folder");
    return st;
}

/* Order of a file's names: by file, the one not reached through a link
 * first, then by path. */
static int cmp_file(const void *a, const void *b)
{
    const found *x = a, *y = b;
    if (x->dev != y->dev)
        return x->dev < y->dev ? -1 : 1;
    if (x->ino != y->ino)
        return x->ino < y->ino ? -1 : 1;
    if (x->via_link != y->via_link)
        return x->via_link - y->via_link;
    return strcmp(x->path, y->path);
}

/* Keep one name of each file (files of explicit inputs have no inode and
 * are all kept). */
static void drop_same_files(found_list *l, gelos_diag *d)
{
    size_t i, k = 0;
    gelos_sort(l->v, l->n, sizeof *l->v, cmp_file);
    for (i = 0; i < l->n; i++) {
        if (k > 0 && l->v[i].ino && l->v[k - 1].dev == l->v[i].dev &&
            l->v[k - 1].ino == l->v[i].ino) {
            gelos_diag_warn(d, "%s: the same file as %s: read once", l->v[i].path,
                            l->v[k - 1].path);
            gelos_free(l->v[i].path);
            gelos_free(l->v[i].stem);
            continue;
        }
        l->v[k++] = l->v[i];
    }
    l->n = k;
}

static int cmp_found(const void *a, const void *b)
{
    const found *x = a, *y = b;
    int c = strcmp(x->stem, y->stem);
    if (c)
        return c;
    if (x->kind != y->kind)
        return x->kind - y->kind;
    return strcmp(x->path, y->path);
}

void gelos_ingest_list_free(gelos_ingest_list *l)
{
    size_t i;
    if (!l)
        return;
    for (i = 0; i < l->n; i++) {
        gelos_free(l->items[i].path);
        gelos_free(l->items[i].stem);
        gelos_free(l->items[i].audio);
        gelos_free(l->items[i].duplicate);
    }
    gelos_free(l->items);
    l->items = NULL;
    l->n = 0;
}

gelos_status gelos_ingest_scan(const char *const *inputs, size_t n_inputs, gelos_ingest_list *out,
                               gelos_diag *d)
{
    return gelos_ingest_scan_excluding(inputs, n_inputs, NULL, out, d);
}

gelos_status gelos_ingest_scan_excluding(const char *const *inputs, size_t n_inputs,
                                         const char *exclude, gelos_ingest_list *out, gelos_diag *d)
{
    found_list fl = {0};
    gelos_status st = GELOS_OK;
    scan_ctx sc;
    struct stat xb;
    size_t i, j;
    out->n = 0;
    out->items = NULL;
    memset(&sc, 0, sizeof sc);
    sc.l = &fl;
    sc.d = d;
    if (exclude && stat(exclude, &xb) == 0) {
        sc.out.dev = xb.st_dev;
        sc.out.ino = xb.st_ino;
        sc.has_out = 1;
    }
    for (i = 0; i < n_inputs && st == GELOS_OK; i++) {
        struct stat sb;
        if (stat(inputs[i], &sb) != 0) {
            st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, inputs[i], 0, 0, -1,
                                "no such file or folder");
        } else if (S_ISDIR(sb.st_mode)) {
            char *root = realpath(inputs[i], NULL);
            if (!root) {
                st = gelos_diag_set(d, GELOS_ERR_IO, inputs[i], 0, 0, -1, "cannot resolve: %s",
                                    strerror(errno));
                break;
            }
            sc.root = root;
            if (seen_has(&sc, &sb) ||
                (sc.has_out && sb.st_dev == sc.out.dev && sb.st_ino == sc.out.ino))
                st = GELOS_OK; /* given twice, or the corpus itself */
            else if ((st = seen_add(&sc, &sb)) == GELOS_OK)
                st = scan_dir(&sc, inputs[i], 0);
            else
                gelos_diag_set(d, st, inputs[i], 0, 0, -1, "out of memory");
            sc.root = NULL;
            free(root);
        } else if (kind_of(inputs[i]) >= 0 ||
                   gelos_ingest_detect(inputs[i]) != GELOS_FORMAT_UNKNOWN) {
            int k = kind_of(inputs[i]);
            st = found_add(&fl, inputs[i], k >= 0 ? k : KIND_C3D, &sb, 0);
            if (st)
                gelos_diag_set(d, st, inputs[i], 0, 0, -1, "out of memory");
        } else {
            st = gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, inputs[i], 0, 0, -1,
                                "not a capture file gelos reads (expected .csv, .c3d, .trc, .tsv, "
                                ".txt or .wav)");
        }
    }
    gelos_free(sc.seen);
    if (st)
        goto done;
    drop_same_files(&fl, d);
    gelos_sort(fl.v, fl.n, sizeof *fl.v, cmp_found);
    out->items = gelos_calloc(fl.n ? fl.n : 1, sizeof *out->items);
    if (!out->items) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto done;
    }
    for (i = 0; i < fl.n; i = j) {
        gelos_ingest_item *it = NULL;
        size_t end = i + 1, k;
        while (end < fl.n && strcmp(fl.v[end].stem, fl.v[i].stem) == 0)
            end++;
        for (k = i; k < end; k++) {
            found *f = &fl.v[k];
            if (f->kind == KIND_WAV) {
                if (!it) /* audio before its capture: sorted by kind, so none yet */
                    continue;
                if (!it->audio && !(it->audio = gelos_strdup(f->path)))
                    st = GELOS_ERR_NOMEM;
            } else if (!it) {
                it = &out->items[out->n++];
                it->path = f->path;
                f->path = NULL;
                it->stem = f->stem;
                f->stem = NULL;
                it->format = f->kind == KIND_C3D ? GELOS_FORMAT_C3D : gelos_ingest_detect(it->path);
            } else if (!it->duplicate && !(it->duplicate = gelos_strdup(f->path))) {
                st = GELOS_ERR_NOMEM;
            }
        }
        j = end;
        if (st) {
            gelos_diag_set(d, st, "", 0, 0, -1, "out of memory");
            break;
        }
    }
done:
    for (i = 0; i < fl.n; i++) {
        gelos_free(fl.v[i].path);
        gelos_free(fl.v[i].stem);
    }
    gelos_free(fl.v);
    if (st)
        gelos_ingest_list_free(out);
    return st;
}

/* ---- running ------------------------------------------------------------ */

typedef struct take_info {
    char *name, *session, *source, *audio, *duplicate;
    const char *format;
    double rate, duration;
    size_t frames, markers, missing, head_lost;
    int has_head;
    uint64_t hash; /* FNV-1a of the take file in takes/ */
    const char *coords;
    char **marker_names; /* owned */
    size_t *missing_per_marker;
    int head_from_markers;     /* the pose was solved from head markers: `head` says how */
    gelos_headpose_stats head; /* owned */
} take_info;

static void info_free(take_info *ti)
{
    size_t m;
    gelos_free(ti->name);
    gelos_free(ti->session);
    gelos_free(ti->source);
    gelos_free(ti->audio);
    gelos_free(ti->duplicate);
    if (ti->marker_names)
        for (m = 0; m < ti->markers; m++)
            gelos_free(ti->marker_names[m]);
    gelos_free(ti->marker_names);
    gelos_free(ti->missing_per_marker);
    gelos_headpose_stats_free(&ti->head);
}

static gelos_status info_fill(take_info *ti, const gelos_take *t, const gelos_ingest_item *it)
{
    size_t f, m;
    memset(ti, 0, sizeof *ti);
    ti->name = gelos_strdup(t->name);
    ti->session = gelos_strdup(t->session ? t->session : "");
    ti->source = gelos_strdup(it->path);
    ti->audio = it->audio ? gelos_strdup(it->audio) : NULL;
    ti->duplicate = it->duplicate ? gelos_strdup(it->duplicate) : NULL;
    ti->format = gelos_capture_format_name(it->format);
    ti->rate = t->rate;
    ti->frames = t->n_frames;
    ti->markers = t->n_markers;
    ti->duration = t->rate > 0 ? (double)t->n_frames / t->rate : 0;
    ti->has_head = t->has_head;
    ti->coords = t->coords == GELOS_COORDS_HEAD ? "head" : "lab";
    if (t->has_head)
        for (f = 0; f < t->n_frames; f++)
            ti->head_lost += !t->head_mask[f];
    ti->marker_names = gelos_calloc(t->n_markers ? t->n_markers : 1, sizeof(char *));
    ti->missing_per_marker = gelos_calloc(t->n_markers ? t->n_markers : 1, sizeof(size_t));
    if (!ti->name || !ti->session || !ti->source || !ti->marker_names || !ti->missing_per_marker ||
        (it->audio && !ti->audio) || (it->duplicate && !ti->duplicate))
        return GELOS_ERR_NOMEM;
    for (m = 0; m < t->n_markers; m++)
        if (!(ti->marker_names[m] = gelos_strdup(t->marker_names[m])))
            return GELOS_ERR_NOMEM;
    for (f = 0; f < t->n_frames; f++)
        for (m = 0; m < t->n_markers; m++)
            if (!t->mask[f * t->n_markers + m]) {
                ti->missing_per_marker[m]++;
                ti->missing++;
            }
    return GELOS_OK;
}

/* The corpus is what this run's inputs say: a take in takes/ that none of
 * them made (its capture removed from RAW, or no longer read) is removed,
 * after the manifest that no longer lists it is in place. */
static gelos_status prune_takes(const char *dir, const take_info *tis, size_t n, gelos_diag *d)
{
    char **names = NULL;
    size_t n_names = 0, i, k;
    gelos_status st = GELOS_OK;
    if (gelos_list_names(dir, ".c3d", &names, &n_names))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, dir, 0, 0, -1, "out of memory");
    for (i = 0; i < n_names && !st; i++) {
        char *p;
        for (k = 0; k < n && strcmp(tis[k].name, names[i]) != 0; k++)
            ;
        if (k < n)
            continue;
        if (!(p = gelos_asprintf("%s/%s.c3d", dir, names[i])))
            st = gelos_diag_set(d, GELOS_ERR_NOMEM, dir, 0, 0, -1, "out of memory");
        else if (remove(p) != 0 && errno != ENOENT)
            st = gelos_diag_set(d, GELOS_ERR_IO, p, 0, 0, -1,
                                "cannot remove the take no input makes any more: %s",
                                strerror(errno));
        else
            gelos_diag_warn(d, "%s: removed (no capture in the input makes take %s any more)", p,
                            names[i]);
        gelos_free(p);
    }
    gelos_list_free(names, n_names);
    return st;
}

/* How the head markers were fitted: the set's own non-rigidity, and which
 * markers were left out of which frames. */
static void write_head_fit(gelos_json *j, const gelos_headpose_stats *hs, const gelos_markerset *ms)
{
    size_t m, r;
    gelos_json_begin_object(j, "head_marker_fit");
    gelos_json_numf(j, "residual_median_mm", hs->residual_median_mm, 6);
    gelos_json_numf(j, "threshold_mm", hs->threshold_mm, 6);
    gelos_json_numf(j, "rms_mean_mm", hs->n_solved ? hs->rms_sum / (double)hs->n_solved : 0.0, 6);
    gelos_json_numf(j, "rms_max_mm", hs->rms_max, 6);
    gelos_json_int(j, "frames_with_markers_left_out", (long long)hs->n_dropped_marker);
    gelos_json_begin_array(j, "left_out");
    for (m = 0; m < ms->n_head && m < GELOS_HEADPOSE_MAX_MARKERS; m++) {
        if (!hs->n_left_out[m])
            continue;
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "name", ms->head[m].name);
        gelos_json_int(j, "frames", (long long)hs->n_left_out[m]);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
    gelos_json_begin_array(j, "runs");
    for (r = 0; r < hs->n_runs; r++) {
        gelos_json_begin_object(j, NULL);
        gelos_json_int(j, "first", (long long)hs->runs[r].first);
        gelos_json_int(j, "length", (long long)hs->runs[r].length);
        gelos_json_begin_array(j, "markers");
        for (m = 0; m < ms->n_head && m < GELOS_HEADPOSE_MAX_MARKERS; m++)
            if ((hs->runs[r].markers >> m) & 1u)
                gelos_json_str(j, NULL, ms->head[m].name);
        gelos_json_end_array(j);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
    gelos_json_end_object(j);
}

static gelos_status write_manifest(const char *path, const take_info *tis, size_t n,
                                   const gelos_markerset *ms, gelos_diag *d)
{
    gelos_afile *af;
    gelos_json j;
    size_t i, m, k;
    gelos_status st = gelos_afile_check_writable(path, d);
    if (st || (st = gelos_afile_open(&af, path, d)))
        return st;
    gelos_json_init(&j, gelos_afile_stream(af), 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "generator", "gelos " GELOS_VERSION_STRING);
    gelos_json_str(&j, "stage", "ingest");
    gelos_json_str(&j, "markerset", ms ? ms->name : NULL);
    gelos_json_begin_array(&j, "sessions");
    for (i = 0; i < n; i++) {
        int seen = 0;
        size_t nt = 0;
        double secs = 0;
        for (k = 0; k < i; k++)
            seen |= strcmp(tis[k].session, tis[i].session) == 0;
        if (seen)
            continue;
        for (k = i; k < n; k++)
            if (strcmp(tis[k].session, tis[i].session) == 0) {
                nt++;
                secs += tis[k].duration;
            }
        gelos_json_begin_object(&j, NULL);
        gelos_json_str(&j, "id", tis[i].session);
        gelos_json_int(&j, "takes", (long long)nt);
        gelos_json_numf(&j, "seconds", secs, 6);
        gelos_json_end_object(&j);
    }
    gelos_json_end_array(&j);
    gelos_json_begin_array(&j, "takes");
    for (i = 0; i < n; i++) {
        const take_info *ti = &tis[i];
        gelos_json_begin_object(&j, NULL);
        gelos_json_str(&j, "name", ti->name);
        gelos_json_str(&j, "session", ti->session);
        gelos_json_str(&j, "source", ti->source);
        gelos_json_str(&j, "format", ti->format);
        if (ti->duplicate)
            gelos_json_str(&j, "also_found", ti->duplicate);
        gelos_json_str(&j, "audio", ti->audio);
        gelos_json_numf(&j, "rate", ti->rate, 10);
        gelos_json_int(&j, "frames", (long long)ti->frames);
        {
            /* what later stages check takes/<utt>.c3d against */
            char hex[17];
            snprintf(hex, sizeof hex, "%016llx", (unsigned long long)ti->hash);
            gelos_json_str(&j, "fnv1a64", hex);
        }
        gelos_json_numf(&j, "seconds", ti->duration, 6);
        gelos_json_bool(&j, "head_pose", ti->has_head);
        gelos_json_int(&j, "frames_without_head_pose", (long long)ti->head_lost);
        if (ti->head_from_markers && ms)
            write_head_fit(&j, &ti->head, ms);
        gelos_json_str(&j, "coordinates", ti->coords);
        gelos_json_int(&j, "missing_samples", (long long)ti->missing);
        gelos_json_begin_array(&j, "markers");
        for (m = 0; m < ti->markers; m++) {
            gelos_json_begin_object(&j, NULL);
            gelos_json_str(&j, "name", ti->marker_names[m]);
            gelos_json_int(&j, "missing", (long long)ti->missing_per_marker[m]);
            gelos_json_end_object(&j);
        }
        gelos_json_end_array(&j);
        gelos_json_end_object(&j);
    }
    gelos_json_end_array(&j);
    gelos_json_end_object(&j);
    return gelos_json_commit(&j, af, path, "the manifest", d);
}

static gelos_status write_report(const char *path, const take_info *tis, size_t n,
                                 const gelos_markerset *ms, gelos_diag *d)
{
    gelos_afile *af;
    FILE *f;
    size_t i, m, r, n_left = 0;
    gelos_status st = gelos_afile_open(&af, path, d);
    if (st)
        return st;
    f = gelos_afile_stream(af);
    gelos_fprintf_c(f, "gelos ingest report\n\n%-16s %-8s %-10s %7s %8s %8s %8s %s\n", "take",
                    "session", "format", "rate", "frames", "markers", "missing", "worst marker");
    for (i = 0; i < n; i++) {
        const take_info *ti = &tis[i];
        size_t worst = 0;
        for (m = 1; m < ti->markers; m++)
            if (ti->missing_per_marker[m] > ti->missing_per_marker[worst])
                worst = m;
        gelos_fprintf_c(f, "%-16s %-8s %-10s %7.2f %8zu %8zu %7.2f%% ", ti->name, ti->session,
                        ti->format, ti->rate, ti->frames, ti->markers,
                        ti->frames && ti->markers
                            ? 100.0 * (double)ti->missing / (double)(ti->frames * ti->markers)
                            : 0.0);
        if (ti->markers && ti->missing_per_marker[worst])
            gelos_fprintf_c(f, "%s (%zu frames)\n", ti->marker_names[worst],
                            ti->missing_per_marker[worst]);
        else
            gelos_fprintf_c(f, "-\n");
    }
    for (i = 0; i < n; i++)
        n_left += tis[i].head_from_markers && tis[i].head.n_dropped_marker;
    if (ms && n_left) {
        /* the head markers are never quite rigid: what the fit made of them */
        gelos_headpose_opts ho;
        gelos_headpose_opts_default(&ho);
        fprintf(f,
                "\nhead markers left out of the pose (off by more than %g x the set's bound, the "
                "larger of %g mm and %g x its median residual over the take)\n",
                ho.decisive, ho.floor_mm, ho.scale_k);
        fprintf(f, "%-16s %9s %9s %8s  %s\n", "take", "median mm", "bound mm", "frames",
                "markers (frames), runs");
        for (i = 0; i < n; i++) {
            const gelos_headpose_stats *hs = &tis[i].head;
            if (!tis[i].head_from_markers || !hs->n_dropped_marker)
                continue;
            fprintf(f, "%-16s %9.2f %9.2f %8zu ", tis[i].name, hs->residual_median_mm,
                    hs->threshold_mm, hs->n_dropped_marker);
            for (m = 0; m < ms->n_head && m < GELOS_HEADPOSE_MAX_MARKERS; m++)
                if (hs->n_left_out[m])
                    fprintf(f, " %s (%zu)", ms->head[m].name, hs->n_left_out[m]);
            fprintf(f, ",");
            for (r = 0; r < hs->n_runs && r < 8; r++)
                fprintf(f, " %zu-%zu", hs->runs[r].first,
                        hs->runs[r].first + hs->runs[r].length - 1);
            if (hs->n_runs > 8)
                fprintf(f, " and %zu more", hs->n_runs - 8);
            fprintf(f, "\n");
        }
    }
    if (ferror(f)) {
        gelos_afile_abort(af);
        return gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "writing the report failed");
    }
    return gelos_afile_commit(af, d);
}

/* One warning per take whose head pose left markers out: how many frames,
 * which markers, the first runs. */
static void warn_left_out(gelos_diag *d, const char *path, const gelos_headpose_stats *hs,
                          const gelos_markerset *ms)
{
    char buf[512];
    size_t m, r, len = 0;
    buf[0] = 0;
    for (m = 0; m < ms->n_head && m < GELOS_HEADPOSE_MAX_MARKERS && len < sizeof buf; m++)
        if (hs->n_left_out[m]) {
            int k = snprintf(buf + len, sizeof buf - len, "%s%s %zu", len ? ", " : "",
                             ms->head[m].name, hs->n_left_out[m]);
            len += k > 0 ? (size_t)k : 0;
        }
    for (r = 0; r < hs->n_runs && r < 4 && len < sizeof buf; r++) {
        int k = snprintf(buf + len, sizeof buf - len, "%s%zu-%zu", r ? " " : "; frames ",
                         hs->runs[r].first, hs->runs[r].first + hs->runs[r].length - 1);
        len += k > 0 ? (size_t)k : 0;
    }
    gelos_diag_warn(
        d,
        "%s: head markers left out of the pose in %zu frames, %zu runs (%s%s); the set's "
        "median residual is %.2f mm, its bound %.2f mm",
        path, hs->n_dropped_marker, hs->n_runs, buf, hs->n_runs > 4 ? " ..." : "",
        hs->residual_median_mm, hs->threshold_mm);
}

/* Raw takes keep what the file holds: coordinates beyond 10 m (court-scale
 * captures, model outputs stored as points) are told, not refused. */
static void warn_far(gelos_diag *d, const char *path, const gelos_take *t)
{
    size_t k, n = t->n_frames * t->n_markers, far = 0, first = 0;
    double worst = 0;
    for (k = 0; k < n; k++) {
        const double *p = t->xyz + 3 * k;
        double a;
        if (!t->mask[k])
            continue;
        a = fmax(fabs(p[0]), fmax(fabs(p[1]), fabs(p[2])));
        if (a > 1e4) {
            if (!far)
                first = k;
            far++;
            worst = fmax(worst, a);
        }
    }
    if (far)
        gelos_diag_warn(d,
                        "%s: %zu samples lie beyond 10 m (the first in frame %zu, marker '%s'; "
                        "the farthest at %.0f mm); kept as read",
                        path, far, first / t->n_markers, t->marker_names[first % t->n_markers],
                        worst);
}

/* Longest take name: it becomes HTK/HTS file names and MLF entries (an MLF
 * entry is the name after "*" and a slash, and paths are built on it),
 * which HTK keeps in 256-byte strings. */
#define TAKE_NAME_MAX 200

/* A take name the HTS corpus can carry: HTK splits label and script lines
 * at blanks, quotes names with '"' and takes '*' as a pattern in MLFs, and
 * a '/' would make a folder; nor one that looks like gelos's own hidden or
 * temporary files. GELOS_ERR_FORMAT naming the character. */
static gelos_status check_take_name(const char *name, const char *path, gelos_diag *d)
{
    size_t i, n = strlen(name);
    if (n == 0)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, path, 0, 0, -1, "the take has an empty name");
    if (n > TAKE_NAME_MAX)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, path, 0, 0, -1,
                              "take name of %zu bytes: HTS files carry at most %d", n,
                              TAKE_NAME_MAX);
    for (i = 0; i < n; i++) {
        unsigned char ch = (unsigned char)name[i];
        const char *what = ch == ' '                 ? "a space"
                           : ch == '\t'              ? "a tab"
                           : ch == '\n'              ? "a newline"
                           : ch == '\r'              ? "a carriage return"
                           : ch == '"'               ? "a '\"'"
                           : ch == '*'               ? "a '*'"
                           : ch == '/'               ? "a '/'"
                           : ch < 0x20 || ch == 0x7f ? "a control character"
                                                     : NULL;
        if (what) {
            char shown[TAKE_NAME_MAX + 1];
            size_t k;
            /* the name on one line, whatever it holds */
            for (k = 0; k < n; k++)
                shown[k] = (unsigned char)name[k] < 0x20 || name[k] == 0x7f ? '?' : name[k];
            shown[n] = '\0';
            return gelos_diag_set(d, GELOS_ERR_FORMAT, path, 0, 0, -1,
                                  "take name \"%s\" holds %s (byte %zu), which HTS label and "
                                  "script files cannot carry; rename the file",
                                  shown, what, i + 1);
        }
    }
    /* hidden files are not listed, and ".tmp-" marks the temporaries a
     * later run removes (gelos_sweep_leftovers) */
    if (name[0] == '.' || strstr(name, ".tmp-"))
        return gelos_diag_set(d, GELOS_ERR_FORMAT, path, 0, 0, -1,
                              "take name \"%.*s\" %s, which gelos keeps for its own files; "
                              "rename the file",
                              (int)(n < 64 ? n : 64), name,
                              name[0] == '.' ? "starts with '.'" : "holds \".tmp-\"");
    return GELOS_OK;
}

/* Read, map, check and stage one input as <stage>/<name>.c3d. On success
 * *ti holds the take's summary (owned by the caller). */
static gelos_status ingest_one(const gelos_ingest_item *it, const char *stage,
                               const gelos_ingest_opts *o, take_info *ti, gelos_diag *d)
{
    const gelos_markerset *ms = o->ms;
    gelos_take t;
    gelos_headpose_stats hs;
    int head_from_markers = 0;
    char *path = NULL;
    gelos_status st;
    memset(&t, 0, sizeof t);
    memset(&hs, 0, sizeof hs);
    st = gelos_ingest_load_opts(it->path, o, &t, d);
    if (st)
        goto done;
    if ((st = check_take_name(t.name ? t.name : "", it->path, d)) != GELOS_OK)
        goto done;
    if (ms) {
        gelos_take c;
        head_from_markers = !t.has_head;
        st = gelos_ingest_canonical(ms, &t, &c, &hs, d);
        if (st) {
            gelos_diag_prefix(d, "%s: ", it->path);
            goto done;
        }
        gelos_take_free(&t);
        t = c;
        if (hs.n_lost)
            gelos_diag_warn(d,
                            "%s: %zu frames without a head pose (their face samples are missing)",
                            it->path, hs.n_lost);
        if (hs.n_dropped_marker)
            warn_left_out(d, it->path, &hs, ms);
    } else {
        warn_far(d, it->path, &t);
    }
    if (it->audio && (st = gelos_take_set_str(&t.audio_path, it->audio)) != GELOS_OK) {
        gelos_diag_set(d, st, it->path, 0, 0, -1, "out of memory");
        goto done;
    }
    st = gelos_take_validate_range(&t, ms ? 1e4 : INFINITY, d);
    if (st) {
        gelos_diag_prefix(d, "%s: ", it->path);
        goto done;
    }
    path = gelos_asprintf("%s/%s.c3d", stage, t.name);
    if (!path) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, it->path, 0, 0, -1, "out of memory");
        goto done;
    }
    st = gelos_c3d_write_take_path(path, &t, d);
    if (st) {
        /* the staging folder is ours; the user asked for takes/ */
        const char *slash = strrchr(stage, '/');
        if (d)
            snprintf(d->path, sizeof d->path, "%.*s/takes/%s.c3d", slash ? (int)(slash - stage) : 1,
                     slash ? stage : ".", t.name);
        goto done;
    }
    st = info_fill(ti, &t, it);
    if (st) {
        remove(path);
        info_free(ti);
        memset(ti, 0, sizeof *ti);
        gelos_diag_set(d, st, it->path, 0, 0, -1, "out of memory");
        goto done;
    }
    ti->head_from_markers = head_from_markers;
    ti->head = hs; /* the take's info owns the runs now */
    memset(&hs, 0, sizeof hs);
done:
    gelos_free(path);
    gelos_take_free(&t);
    gelos_headpose_stats_free(&hs);
    return st;
}

gelos_status gelos_ingest_run(const gelos_ingest_list *l, const char *corpus_dir,
                              const gelos_markerset *ms, gelos_progress_fn progress, void *ud,
                              gelos_ingest_summary *summary, gelos_diag *d)
{
    gelos_ingest_opts o;
    memset(&o, 0, sizeof o);
    o.ms = ms;
    return gelos_ingest_run_opts(l, corpus_dir, &o, progress, ud, summary, d);
}

/* Copy where and why of `from` into `to`, keeping to's warnings. */
static void diag_copy_error(gelos_diag *to, const gelos_diag *from)
{
    if (!to)
        return;
    to->status = from->status;
    memcpy(to->path, from->path, sizeof to->path);
    to->line = from->line;
    to->column = from->column;
    to->offset = from->offset;
    memcpy(to->message, from->message, sizeof to->message);
}

/* One run of gelos_ingest_run_opts, stage by stage: the takes read so far
 * (tis, n_done), the staging folder they are written to and how many were
 * moved from it into takes/ (dir), the summary, and the first bad file's
 * status and diagnostic. */
typedef struct ingest_run {
    const gelos_ingest_list *l;
    const char *corpus_dir;
    const gelos_ingest_opts *o;
    take_info *tis; /* [l->n] */
    size_t n_done, n_moved;
    char *dir;   /* CORPUS/takes */
    char *stage; /* CORPUS/.ingest-PID-XXXXXX, NULL until made */
    int stage_slot, wrote;
    gelos_ingest_summary sum;
    gelos_status first_st;
    gelos_diag *fd, *first; /* the current file's diagnostic, the first bad file's */
} ingest_run;

/* The corpus folder (made when it is not there), a check that its
 * manifest may be replaced, and the staging folder, registered for
 * removal on a signal: a bad file leaves the corpus as it was. */
static gelos_status open_stage(ingest_run *r, gelos_diag *d)
{
    char *path;
    gelos_status st = gelos_mkdirs(r->corpus_dir, d);
    if (st)
        return st;
    /* a manifest that may not be replaced stops the run before any take moves */
    if (!(path = gelos_asprintf("%s/manifest.json", r->corpus_dir)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, r->corpus_dir, 0, 0, -1, "out of memory");
    st = gelos_afile_check_writable(path, d);
    gelos_free(path);
    if (st)
        return st;
    /* the pid tells a later run whether this one is gone (gelos_sweep_leftovers) */
    r->stage = gelos_asprintf("%s/.ingest-%ld-XXXXXX", r->corpus_dir, (long)getpid());
    if (!r->stage)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, r->corpus_dir, 0, 0, -1, "out of memory");
    /* created and registered as one step of the cleanup registry */
    if ((st = gelos_cleanup_enter(r->corpus_dir, d)) == GELOS_OK) {
        if (mkdtemp(r->stage))
            r->stage_slot = gelos_cleanup_add(r->stage, 1);
        else
            st = gelos_diag_set(d, GELOS_ERR_IO, r->corpus_dir, 0, 0, -1,
                                "cannot create a folder here: %s", strerror(errno));
        gelos_cleanup_leave();
    }
    if (st) {
        gelos_free(r->stage);
        r->stage = NULL;
    }
    return st;
}

/* Every input read into a take in the staging folder, each one's outcome
 * handed to o->on_file and counted in the summary; a bad file is reported
 * and the next read (the first decides the run's status). Fails only when
 * memory runs out or progress cancels the run. */
static gelos_status read_inputs(ingest_run *r, gelos_progress_fn progress, void *ud, gelos_diag *d)
{
    size_t i;
    for (i = 0; i < r->l->n; i++) {
        const gelos_ingest_item *it = &r->l->items[i];
        take_info *ti = &r->tis[r->n_done];
        gelos_status fst;
        if (progress && progress(ud, "ingest", i, r->l->n))
            return gelos_diag_set(d, GELOS_ERR_CANCELLED, it->path, 0, 0, -1, "cancelled");
        gelos_diag_init(r->fd);
        fst = ingest_one(it, r->stage, r->o, ti, r->fd);
        gelos_diag_take_warnings(d, r->fd);
        if (r->o->on_file)
            r->o->on_file(r->o->on_file_ud, it->path, fst, r->fd);
        if (fst == GELOS_ERR_NOMEM) {
            diag_copy_error(d, r->fd);
            return fst;
        }
        if (fst) {
            /* every bad file is reported; the first decides the status */
            if (!r->sum.n_failed) {
                r->first_st = fst;
                diag_copy_error(r->first, r->fd);
            }
            r->sum.n_failed++;
            continue;
        }
        r->sum.n_takes++;
        r->sum.n_frames += ti->frames;
        r->sum.seconds += ti->duration;
        r->sum.n_missing += ti->missing;
        r->sum.n_samples += ti->frames * ti->markers;
        r->sum.n_with_audio += it->audio != NULL;
        r->n_done++;
    }
    return GELOS_OK;
}

/* The distinct sessions of the takes read. */
static size_t count_sessions(const take_info *tis, size_t n)
{
    size_t i, k, n_sessions = 0;
    for (i = 0; i < n; i++) {
        int seen = 0;
        for (k = 0; k < i; k++)
            seen |= strcmp(tis[k].session, tis[i].session) == 0;
        n_sessions += !seen;
    }
    return n_sessions;
}

/* The staged takes moved into takes/ (made here), in order, each one's
 * hash taken from where it now is; r->n_moved counts those moved. */
static gelos_status move_takes(ingest_run *r, gelos_diag *d)
{
    size_t i;
    gelos_status st = gelos_mkdirs(r->dir, d);
    if (st)
        return st;
    for (i = 0; i < r->n_done; i++) {
        char *from = gelos_asprintf("%s/%s.c3d", r->stage, r->tis[i].name);
        char *to = gelos_asprintf("%s/%s.c3d", r->dir, r->tis[i].name);
        int e = from && to && rename(from, to) != 0 ? errno : 0;
        if (!from || !to || e) {
            st = from && to
                     ? gelos_diag_set(d, GELOS_ERR_IO, to, 0, 0, -1,
                                      "cannot move the take into place: %s", strerror(e))
                     : gelos_diag_set(d, GELOS_ERR_NOMEM, r->corpus_dir, 0, 0, -1, "out of memory");
            gelos_free(from);
            gelos_free(to);
            return st;
        }
        r->wrote = 1;
        r->n_moved = i + 1;
        gelos_commit_note(to);
        st = gelos_file_fnv1a(to, &r->tis[i].hash, d);
        gelos_free(from);
        gelos_free(to);
        if (st)
            return st;
    }
    return GELOS_OK;
}

/* What is left of the staging folder removed (the takes not moved, then
 * the folder), and the corpus folder too when this run made it and wrote
 * nothing into it. */
static void close_stage(ingest_run *r, int created)
{
    size_t i;
    if (r->stage) {
        /* whatever is still staged was not moved: remove it */
        for (i = r->n_moved; i < r->n_done; i++) {
            char *p = r->tis[i].name ? gelos_asprintf("%s/%s.c3d", r->stage, r->tis[i].name) : NULL;
            if (p)
                remove(p);
            gelos_free(p);
        }
        rmdir(r->stage);
        gelos_cleanup_remove(r->stage_slot);
        gelos_free(r->stage);
        r->stage = NULL;
    }
    if (created && !r->wrote && r->dir) {
        /* only ever empty here: nothing was moved into them */
        rmdir(r->dir);
        rmdir(r->corpus_dir);
    }
}

gelos_status gelos_ingest_run_opts(const gelos_ingest_list *l, const char *corpus_dir,
                                   const gelos_ingest_opts *o, gelos_progress_fn progress, void *ud,
                                   gelos_ingest_summary *summary, gelos_diag *d)
{
    ingest_run r;
    size_t i;
    char *path = NULL;
    gelos_status st = GELOS_OK;
    gelos_ingest_opts defaults;
    struct stat sb;
    int created = 0;
    memset(&r, 0, sizeof r);
    r.stage_slot = -1;
    r.first_st = GELOS_OK;
    if (!o) {
        memset(&defaults, 0, sizeof defaults);
        o = &defaults;
    }
    r.l = l;
    r.corpus_dir = corpus_dir;
    r.o = o;
    if (l->n == 0)
        return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, corpus_dir, 0, 0, -1,
                              "no capture files (.csv, .c3d, .trc, .tsv) among the inputs");
    r.dir = gelos_asprintf("%s/takes", corpus_dir);
    r.tis = gelos_calloc(l->n, sizeof *r.tis);
    r.fd = gelos_malloc(sizeof *r.fd);
    r.first = gelos_malloc(sizeof *r.first);
    if (!r.dir || !r.tis || !r.fd || !r.first) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, corpus_dir, 0, 0, -1, "out of memory");
        goto done;
    }
    gelos_diag_init(r.first);
    /* Takes are written to a staging folder and moved into takes/ only when
     * every input has been read: a bad file leaves the corpus as it was (a
     * corpus folder made here is removed again). */
    created = stat(corpus_dir, &sb) != 0;
    if ((st = open_stage(&r, d)) || (st = read_inputs(&r, progress, ud, d)))
        goto done;
    if (r.sum.n_failed && (!o->keep_going || r.n_done == 0)) {
        st = r.first_st;
        diag_copy_error(d, r.first);
        goto done;
    }
    r.sum.n_sessions += count_sessions(r.tis, r.n_done);
    if ((st = move_takes(&r, d)))
        goto done;
    path = gelos_asprintf("%s/manifest.json", corpus_dir);
    if (!path) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, corpus_dir, 0, 0, -1, "out of memory");
        goto done;
    }
    st = write_manifest(path, r.tis, r.n_done, o->ms, d);
    if (st)
        goto done;
    gelos_free(path);
    path = gelos_asprintf("%s/ingest_report.txt", corpus_dir);
    if (!path) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, corpus_dir, 0, 0, -1, "out of memory");
        goto done;
    }
    st = write_report(path, r.tis, r.n_done, o->ms, d);
    if (st == GELOS_OK)
        st = prune_takes(r.dir, r.tis, r.n_done, d);
    if (progress)
        progress(ud, "ingest", l->n, l->n);
    if (st == GELOS_OK && r.sum.n_failed) {
        /* --keep-going: the good takes are in place, the run still failed */
        st = r.first_st;
        diag_copy_error(d, r.first);
    }
done:
    close_stage(&r, created);
    if (r.tis)
        for (i = 0; i < r.n_done; i++)
            info_free(&r.tis[i]);
    gelos_free(r.tis);
    gelos_free(r.dir);
    gelos_free(path);
    gelos_free(r.fd);
    gelos_free(r.first);
    if (summary)
        *summary = r.sum;
    return st;
}
