/* What gelos render and gelos review --videos share: a take made ready to
 * draw (the session's neutral face added back to a clean take), the
 * labels of its frames found in its corpus, and the face surface. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "cli_render.h"
#include "gelos_c3d.h"
#include "gelos_hmm.h"
#include "gelos_htk.h"
#include "gelos_neutral.h"

static int file_exists(const char *p)
{
    struct stat sb;
    return p && stat(p, &sb) == 0 && S_ISREG(sb.st_mode);
}

/* The folder holding `path` ("." for a bare name), fresh. */
static char *dir_of(const char *path)
{
    const char *s = strrchr(path, '/');
    if (!s)
        return gelos_strdup(".");
    if (s == path)
        return gelos_strdup("/");
    return gelos_asprintf("%.*s", (int)(s - path), path);
}

/* The neutral face of `session` from a neutral.json written by gelos clean
 * (io/gelos_neutral.h): face[n][3] in the take's marker order (by name),
 * the head position and the rotation scale. An empty session name takes
 * the file's only session. */
static gelos_status neutral_read(const char *path, const char *session, const gelos_take *t,
                                 double *face, double head_pos[3], double *rot_scale, gelos_diag *d)
{
    gelos_neutral_file nf;
    const gelos_neutral_session *s = NULL;
    gelos_status st;
    memset(&nf, 0, sizeof nf);
    if ((st = gelos_neutral_file_read_path(path, &nf, d)))
        return st;
    s = gelos_neutral_file_session(&nf, session);
    if (!s && nf.n_sessions == 1 && !session[0])
        s = &nf.sessions[0];
    if (!s) {
        st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, path, 0, 0, -1,
                            "no neutral face of session \"%s\"", session);
        goto done;
    }
    *rot_scale = s->head_rotation_scale > 0 ? s->head_rotation_scale : 1.0;
    for (size_t k = 0; k < 3; k++)
        head_pos[k] = s->head_pos[k];
    for (size_t m = 0; m < t->n_markers; m++) {
        size_t i = 0;
        while (i < s->n_markers && strcmp(s->names[i], t->marker_names[m]) != 0)
            i++;
        if (i == s->n_markers) {
            st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, path, 0, 0, -1,
                                "the neutral face of session \"%s\" has no position of marker %s",
                                session, t->marker_names[m]);
            goto done;
        }
        for (size_t k = 0; k < 3; k++)
            face[3 * m + k] = s->face[3 * i + k];
    }
    st = GELOS_OK;
done:
    gelos_neutral_file_free(&nf);
    return st;
}

/* Undo gelos clean's neutral subtraction (clean/take.c): face + neutral,
 * head translation + neutral head position, Euler angles / scale. */
static void add_neutral(gelos_take *t, const double *face, const double head_pos[3],
                        double rot_scale)
{
    size_t f, m, k;
    for (f = 0; f < t->n_frames; f++)
        for (m = 0; m < t->n_markers; m++)
            if (t->mask[f * t->n_markers + m])
                for (k = 0; k < 3; k++)
                    gelos_take_xyz(t, f, m)[k] += face[3 * m + k];
    if (t->has_head)
        for (f = 0; f < t->n_frames; f++) {
            double e[3], q[4], pos[3];
            if (!t->head_mask[f])
                continue;
            for (k = 0; k < 3; k++) {
                e[k] = t->head_euler[3 * f + k] / rot_scale;
                pos[k] = t->head_pos[3 * f + k] + head_pos[k];
            }
            gelos_euler_to_quat(e, q);
            gelos_take_set_head(t, f, q, pos);
        }
}

void cli_render_take_init(cli_render_take *r)
{
    memset(r, 0, sizeof *r);
}

void cli_render_take_free(cli_render_take *r)
{
    gelos_take_free(&r->t);
    gelos_free(r->cls);
    gelos_free(r->osc);
    gelos_free(r->osc_count);
    gelos_free(r->blink);
    gelos_free(r->audio);
    gelos_free(r->neutral);
    memset(r, 0, sizeof *r);
}

/* Per-frame classes from a face label file (A, B, C). */
static int read_classes(const char *cmd, cli_render_take *r, const char *path)
{
    gelos_htk_lab lab;
    gelos_diag d;
    gelos_status st;
    size_t i, f;
    gelos_diag_init(&d);
    gelos_htk_lab_init(&lab);
    if ((st = gelos_htk_lab_read_path(path, &lab, &d))) {
        cli_report(cmd, st, &d);
        return CLI_FAILED;
    }
    r->cls = gelos_calloc(r->t.n_frames + 1, 1);
    if (!r->cls) {
        gelos_htk_lab_free(&lab);
        fprintf(stderr, "gelos %s: out of memory\n", cmd);
        return CLI_FAILED;
    }
    for (i = 0; i < lab.n; i++) {
        double a = (double)lab.segs[i].start / GELOS_HTK_UNITS_PER_SECOND * r->t.rate;
        double b = (double)lab.segs[i].end / GELOS_HTK_UNITS_PER_SECOND * r->t.rate;
        char c = lab.segs[i].label[0];
        if (lab.segs[i].start < 0 || (c != 'A' && c != 'B' && c != 'C'))
            continue;
        for (f = (size_t)fmax(0, llround(a)); f < r->t.n_frames && (double)f < b - 0.5; f++)
            r->cls[f] = c;
    }
    gelos_htk_lab_free(&lab);
    return CLI_OK;
}

/* Per-frame oscillation numbers from a head label file (mono: neutral /
 * osc, or full-context labels whose centre is osc): runs of consecutive osc
 * units are a laugh's oscillations. */
static int read_oscillations(const char *cmd, cli_render_take *r, const char *path)
{
    gelos_htk_lab lab;
    gelos_diag d;
    gelos_status st;
    size_t i, f, run = 0, k;
    gelos_diag_init(&d);
    gelos_htk_lab_init(&lab);
    if ((st = gelos_htk_lab_read_path(path, &lab, &d))) {
        cli_report(cmd, st, &d);
        return CLI_FAILED;
    }
    r->osc = gelos_calloc(r->t.n_frames + 1, sizeof *r->osc);
    r->osc_count = gelos_calloc(r->t.n_frames + 1, sizeof *r->osc_count);
    if (!r->osc || !r->osc_count) {
        gelos_htk_lab_free(&lab);
        fprintf(stderr, "gelos %s: out of memory\n", cmd);
        return CLI_FAILED;
    }
    for (i = 0; i <= lab.n; i++) {
        const char *l = i < lab.n ? lab.segs[i].label : "";
        const char *c = strchr(l, '-');
        int osc = strncmp(c ? c + 1 : l, "osc", 3) == 0;
        if (osc) {
            run++;
            continue;
        }
        /* a run of `run` oscillations ends before segment i */
        for (k = 0; k < run; k++) {
            const gelos_htk_seg *s = &lab.segs[i - run + k];
            double a = (double)s->start / GELOS_HTK_UNITS_PER_SECOND * r->t.rate;
            double b = (double)s->end / GELOS_HTK_UNITS_PER_SECOND * r->t.rate;
            if (s->start < 0)
                continue;
            for (f = (size_t)fmax(0, llround(a)); f < r->t.n_frames && (double)f < b - 0.5; f++) {
                r->osc[f] = (unsigned)(k + 1);
                r->osc_count[f] = (unsigned)run;
            }
        }
        run = 0;
    }
    gelos_htk_lab_free(&lab);
    return CLI_OK;
}

/* Blinks found on the eyelid markers (gelos blinks' detector); none for a
 * marker set without eyelids. */
static void find_blinks(cli_render_take *r)
{
    double *open = gelos_mallocarray(r->t.n_frames + 1, sizeof *open);
    gelos_blink *b = NULL;
    size_t nb = 0, i, f;
    gelos_diag d;
    gelos_diag_init(&d);
    if (open && gelos_blink_opening(&r->t, open, &d) == GELOS_OK &&
        gelos_blink_detect(open, r->t.n_frames, r->t.rate, NULL, &b, &nb) == GELOS_OK &&
        (r->blink = gelos_calloc(r->t.n_frames + 1, 1)) != NULL)
        for (i = 0; i < nb; i++)
            for (f = b[i].start; f < b[i].start + b[i].len && f < r->t.n_frames; f++)
                r->blink[f] = 1;
    gelos_free(open);
    gelos_free(b);
}

int cli_render_take_load(const char *cmd, const char *path, const cli_render_take_opts *o,
                         cli_render_take *r)
{
    gelos_diag d;
    gelos_status st;
    const char *kind;
    char *dir = NULL, *corpus = NULL, *neutral = NULL, *lab = NULL, *head = NULL;
    double *face = NULL;
    int ret = CLI_FAILED;
    gelos_diag_init(&d);
    cli_render_take_free(r);
    if ((st = gelos_c3d_load_take(path, &r->t, &d))) {
        cli_report(cmd, st, &d);
        return CLI_FAILED;
    }
    if (!(dir = dir_of(path)) || !(corpus = dir_of(dir)))
        goto nomem;
    kind = gelos_take_get_meta(&r->t, "clean.face");
    if (kind && strcmp(kind, "delta") == 0) {
        /* gelos clean wrote deltas from the session's neutral face */
        double head_pos[3] = {0, 0, 0}, scale = 1;
        const char *session = gelos_take_get_meta(&r->t, "clean.neutral_session");
        if (!session)
            session = r->t.session ? r->t.session : "";
        neutral =
            o && o->neutral ? gelos_strdup(o->neutral) : gelos_asprintf("%s/neutral.json", dir);
        face = gelos_mallocarray(r->t.n_markers + 1, 3 * sizeof *face);
        if (!neutral || !face)
            goto nomem;
        if (!file_exists(neutral)) {
            if (!o || !o->quiet)
                fprintf(stderr,
                        "gelos %s: %s holds the face's deltas from its neutral face (gelos "
                        "clean) and %s is missing: drawing the deltas\n",
                        cmd, path, neutral);
            r->deltas = 1;
        } else if ((st = neutral_read(neutral, session, &r->t, face, head_pos, &scale, &d))) {
            cli_report(cmd, st, &d);
            goto done;
        } else {
            add_neutral(&r->t, face, head_pos, scale);
            r->neutral_added = 1;
            r->neutral = face;
            face = NULL;
        }
    }
    /* labels: given, or where the corpus keeps them beside clean/ or takes/ */
    if (o && o->labels)
        lab = gelos_strdup(o->labels);
    else if (!o || !o->no_labels)
        lab = gelos_asprintf("%s/segment/labels/%s.face.lab", corpus, r->t.name ? r->t.name : "");
    if (o && o->head_labels)
        head = gelos_strdup(o->head_labels);
    else if (!o || !o->no_labels)
        head = gelos_asprintf("%s/hts/head/labels/mono/%s.lab", corpus, r->t.name ? r->t.name : "");
    if ((lab && (o && o->labels ? 1 : file_exists(lab)) && read_classes(cmd, r, lab)) ||
        (head && (o && o->head_labels ? 1 : file_exists(head)) && read_oscillations(cmd, r, head)))
        goto done;
    find_blinks(r);
    if (r->t.audio_path) {
        /* a relative audio path is relative to the take's folder */
        char *a = r->t.audio_path[0] == '/' ? gelos_strdup(r->t.audio_path)
                                            : gelos_asprintf("%s/%s", dir, r->t.audio_path);
        if (!a)
            goto nomem;
        if (file_exists(a))
            r->audio = a;
        else if (file_exists(r->t.audio_path)) {
            gelos_free(a);
            r->audio = gelos_strdup(r->t.audio_path);
        } else
            gelos_free(a);
    }
    ret = CLI_OK;
    goto done;
nomem:
    fprintf(stderr, "gelos %s: out of memory\n", cmd);
done:
    gelos_free(dir);
    gelos_free(corpus);
    gelos_free(neutral);
    gelos_free(lab);
    gelos_free(head);
    gelos_free(face);
    if (ret)
        cli_render_take_free(r);
    return ret;
}

void cli_render_track(const cli_render_take *r, const char *title, gelos_face_track *tr)
{
    memset(tr, 0, sizeof *tr);
    tr->title = title ? title : r->t.name;
    tr->rate = r->t.rate;
    tr->n_frames = r->t.n_frames;
    tr->n_markers = r->t.n_markers;
    tr->xyz = r->t.xyz;
    tr->mask = r->t.mask;
    /* a take in lab coordinates already moves with the head */
    if (r->t.has_head && r->t.coords == GELOS_COORDS_HEAD) {
        tr->head_quat = r->t.head_quat;
        tr->head_pos = r->t.head_pos;
        tr->head_mask = r->t.head_mask;
    }
    tr->cls = r->cls;
    tr->osc = r->osc;
    tr->osc_count = r->osc_count;
    tr->blink = r->blink;
}

int cli_render_mesh(const char *cmd, const cli_render_take *r, gelos_face_mesh *mesh)
{
    const gelos_take *t = &r->t;
    size_t f, m, best = 0, best_n = 0, n_ok = 0;
    double *ref = NULL;
    gelos_status st;
    /* the neutral face when the take names one, else the median of every
     * marker over the take: close to the face at rest, and it has every
     * marker ever seen */
    ref = gelos_mallocarray(t->n_markers + 1, 3 * sizeof *ref);
    if (!ref) {
        fprintf(stderr, "gelos %s: out of memory\n", cmd);
        return CLI_FAILED;
    }
    if (r->neutral) {
        st = gelos_face_mesh_build(r->neutral, t->n_markers, (const char *const *)t->marker_names,
                                   mesh);
        gelos_free(ref);
        if (st) {
            fprintf(stderr, "gelos %s: %s: no face surface over its neutral face (%s)\n", cmd,
                    t->name ? t->name : "", gelos_status_str(st));
            return CLI_FAILED;
        }
        return CLI_OK;
    }
    if (t->neutral_frame >= 0 && (size_t)t->neutral_frame < t->n_frames && !r->deltas) {
        best = (size_t)t->neutral_frame;
        for (m = 0; m < t->n_markers; m++)
            best_n += t->mask[best * t->n_markers + m];
    }
    if (best_n < t->n_markers) {
        best_n = 0;
        for (f = 0; f < t->n_frames; f++) {
            size_t n = 0;
            for (m = 0; m < t->n_markers; m++)
                n += t->mask[f * t->n_markers + m];
            if (n > best_n) {
                best_n = n;
                best = f;
            }
            if (n == t->n_markers)
                break;
        }
    }
    for (m = 0; m < t->n_markers; m++) {
        memcpy(ref + 3 * m, gelos_take_xyz(t, best, m), 3 * sizeof *ref);
        n_ok += t->mask[best * t->n_markers + m];
    }
    st = gelos_face_mesh_build(ref, t->n_markers, (const char *const *)t->marker_names, mesh);
    gelos_free(ref);
    if (st) {
        fprintf(stderr, "gelos %s: %s: no face surface over %zu of %zu markers (%s)\n", cmd,
                t->name ? t->name : "", n_ok, t->n_markers, gelos_status_str(st));
        return CLI_FAILED;
    }
    return CLI_OK;
}

const char *cli_render_review_ext(void)
{
    char *ff = gelos_ffmpeg_find();
    gelos_free(ff);
    return ff ? "mp4" : "avi";
}

int cli_render_review_videos(const char *cmd, const char *corpus, const char *only, double fps,
                             const char *ext)
{
    char *clean = gelos_asprintf("%s/clean", corpus), **names = NULL;
    size_t n = 0, i, done = 0;
    int r = CLI_OK;
    if (!clean || gelos_list_names(clean, ".c3d", &names, &n)) {
        gelos_free(clean);
        fprintf(stderr, "gelos %s: out of memory\n", cmd);
        return CLI_FAILED;
    }
    for (i = 0; i < n && r == CLI_OK; i++) {
        cli_render_take t;
        cli_render_take_opts to;
        gelos_face_track tr;
        gelos_face_mesh mesh;
        gelos_faces_opts fo;
        gelos_faces *f = NULL;
        gelos_diag d;
        gelos_status st;
        cli_progress prog;
        char *in, *out;
        if (only && strcmp(only, names[i]) != 0)
            continue;
        in = gelos_asprintf("%s/%s.c3d", clean, names[i]);
        out = gelos_asprintf("%s/review/%s.%s", corpus, names[i], ext);
        memset(&to, 0, sizeof to);
        memset(&mesh, 0, sizeof mesh);
        cli_render_take_init(&t);
        gelos_diag_init(&d);
        gelos_faces_opts_default(&fo);
        fo.fps = fps;
        cli_progress_init(&prog);
        fo.progress = cli_progress_cb;
        fo.progress_ud = &prog;
        if (!in || !out) {
            fprintf(stderr, "gelos %s: out of memory\n", cmd);
            r = CLI_FAILED;
        } else if (cli_render_take_load(cmd, in, &to, &t) || cli_render_mesh(cmd, &t, &mesh)) {
            r = CLI_FAILED;
        } else {
            cli_render_track(&t, NULL, &tr);
            fo.audio = t.audio;
            if ((st = gelos_faces_new(&f, &tr, 1, &mesh, &fo, &d)) ||
                (st = gelos_faces_write_video(f, out, &d))) {
                cli_progress_end(&prog);
                cli_report(cmd, st, &d);
                r = CLI_FAILED;
            } else {
                cli_progress_end(&prog);
                done++;
            }
        }
        gelos_faces_free(f);
        gelos_face_mesh_free(&mesh);
        cli_render_take_free(&t);
        gelos_free(in);
        gelos_free(out);
    }
    if (r == CLI_OK)
        printf("  videos:     %zu in %s/review/ (%s, %g fps)\n", done, corpus,
               strcmp(ext, "avi") == 0 ? "Motion-JPEG AVI: ffmpeg is not on PATH" : ext, fps);
    gelos_list_free(names, n);
    gelos_free(clean);
    return r;
}
