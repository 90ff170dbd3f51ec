/* Writing a synthetic corpus: capture files per utterance and the ground
 * truth (samples/README.md documents every file). Every file is written
 * atomically by the io/ writers; nothing depends on the clock or on the
 * output path, so the same seed gives the same bytes.
 */
#include <string.h>

#include "gelos_c3d.h"
#include "gelos_htk.h"
#include "gelos_json.h"
#include "gelos_motive.h"
#include "gelos_wav.h"
#include "synth_internal.h"

#define FRAME_UNITS (GELOS_HTK_UNITS_PER_SECOND / 100) /* 100 ns units per frame */

/* Motive's own timestamp format; fixed so outputs are reproducible. */
#define SYN_CAPTURE_START "2014-02-10 10.00.00.000 AM"

static char *path_of(const char *dir, const char *sub, const char *name, const char *ext)
{
    return gelos_asprintf("%s/%s%s%s", dir, sub, name, ext);
}

/* Face classes, one segment per class run. */
gelos_status synth_face_lab(const synth_utt *u, gelos_htk_lab *lab)
{
    size_t j;
    gelos_status st = GELOS_OK;
    gelos_htk_lab_init(lab);
    for (j = 0; j < u->n_seg && st == GELOS_OK; j++)
        st = gelos_htk_lab_add(lab, (long long)u->seg[j].start * FRAME_UNITS,
                               (long long)u->seg[j].end * FRAME_UNITS,
                               synth_class_name(u->seg[j].cls));
    if (st != GELOS_OK)
        gelos_htk_lab_free(lab);
    return st;
}

/* Head units: "osc" between successive pitch minima inside each laugh,
 * "neutral" everywhere else. */
gelos_status synth_head_lab(const synth_utt *u, gelos_htk_lab *lab)
{
    size_t j, k, at = 0;
    gelos_status st = GELOS_OK;
    gelos_htk_lab_init(lab);
    for (j = 0; j < u->n_laugh && st == GELOS_OK; j++) {
        const synth_laugh *L = &u->laugh[j];
        if (L->osc[0] > at)
            st = gelos_htk_lab_add(lab, (long long)at * FRAME_UNITS,
                                   (long long)L->osc[0] * FRAME_UNITS, "neutral");
        for (k = 0; k < L->n_osc && st == GELOS_OK; k++)
            st = gelos_htk_lab_add(lab, (long long)L->osc[k] * FRAME_UNITS,
                                   (long long)L->osc[k + 1] * FRAME_UNITS, "osc");
        at = L->osc[L->n_osc];
    }
    if (st == GELOS_OK && at < u->n_frames)
        st = gelos_htk_lab_add(lab, (long long)at * FRAME_UNITS,
                               (long long)u->n_frames * FRAME_UNITS, "neutral");
    if (st != GELOS_OK)
        gelos_htk_lab_free(lab);
    return st;
}

gelos_status synth_write_utt(const char *dir, const synth_plan *p, size_t ui,
                             const synth_utt_data *x, gelos_diag *d)
{
    const synth_utt *u = &p->utt[ui];
    char *path = NULL;
    gelos_htk_lab lab;
    gelos_status st = GELOS_OK;

    gelos_htk_lab_init(&lab);
    if (p->opts.write_csv) {
        gelos_motive_write_opts mo;
        memset(&mo, 0, sizeof mo);
        mo.rigid_body_name = "Head";
        mo.meters = 1;
        mo.take_name = u->name;
        mo.capture_start = SYN_CAPTURE_START;
        mo.n_rigid_body_markers = GELOS_SYNTH_N_HEADBAND;
        path = path_of(dir, "", u->name, ".csv");
        if (!path)
            goto nomem;
        st = gelos_motive_write_take_path(path, &x->observed, &mo, d);
        gelos_free(path);
        path = NULL;
        if (st != GELOS_OK)
            goto fail;
    }
    if (p->opts.write_wav) {
        path = path_of(dir, "", u->name, ".wav");
        if (!path)
            goto nomem;
        st = gelos_wav_write_path(path, x->audio, x->n_audio, 1,
                                  p->opts.audio_rate ? p->opts.audio_rate : 16000, d);
        gelos_free(path);
        path = NULL;
        if (st != GELOS_OK)
            goto fail;
    }
    if (p->opts.write_c3d) {
        path = path_of(dir, "c3d/", u->name, ".c3d");
        if (!path)
            goto nomem;
        st = gelos_c3d_write_take_path(path, &x->observed, d);
        gelos_free(path);
        path = NULL;
        if (st != GELOS_OK)
            goto fail;
    }
    /* truth */
    path = path_of(dir, "truth/", u->name, ".clean.c3d");
    if (!path)
        goto nomem;
    st = gelos_c3d_write_take_path(path, &x->clean, d);
    gelos_free(path);
    path = NULL;
    if (st != GELOS_OK)
        goto fail;

    if ((st = synth_face_lab(u, &lab)) != GELOS_OK)
        goto nomem;
    path = path_of(dir, "truth/", u->name, ".face.lab");
    if (!path)
        goto nomem;
    st = gelos_htk_lab_write_path(path, &lab, d);
    gelos_free(path);
    path = NULL;
    gelos_htk_lab_free(&lab);
    if (st != GELOS_OK)
        goto fail;

    if ((st = synth_head_lab(u, &lab)) != GELOS_OK)
        goto nomem;
    path = path_of(dir, "truth/", u->name, ".head.lab");
    if (!path)
        goto nomem;
    st = gelos_htk_lab_write_path(path, &lab, d);
    gelos_free(path);
    path = NULL;
    gelos_htk_lab_free(&lab);
    if (st != GELOS_OK)
        goto fail;
    return GELOS_OK;
nomem:
    st = gelos_diag_set(d, GELOS_ERR_NOMEM, dir, 0, 0, -1, "out of memory writing %s", u->name);
fail:
    gelos_htk_lab_free(&lab);
    gelos_diag_prefix(d, "utterance %s: ", u->name);
    return st;
}

/* ---- corpus-level truth ---------------------------------------------------- */

static void json_vec3(gelos_json *j, const char *key, const double *v, int digits)
{
    int k;
    gelos_json_begin_array(j, key);
    for (k = 0; k < 3; k++)
        gelos_json_numf(j, NULL, v[k], digits);
    gelos_json_end_array(j);
}

static const char *marker_name(int m)
{
    if (m < 0)
        return "*";
    if (m < GELOS_SYNTH_N_FACE)
        return gelos_synth_face_marker_names()[m];
    return gelos_synth_headband_marker_names()[m - GELOS_SYNTH_N_FACE];
}

/* The manifest's "face_markers" and "headband_markers" arrays: each
 * marker's name and its place in the head frame. */
static void json_markers(gelos_json *j)
{
    size_t m;
    gelos_json_begin_array(j, "face_markers");
    for (m = 0; m < GELOS_SYNTH_N_FACE; m++) {
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "name", gelos_synth_face_marker_names()[m]);
        json_vec3(j, "neutral_mm", gelos_synth_face_neutral() + 3 * m, 6);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
    gelos_json_begin_array(j, "headband_markers");
    for (m = 0; m < GELOS_SYNTH_N_HEADBAND; m++) {
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "name", gelos_synth_headband_marker_names()[m]);
        json_vec3(j, "position_mm", gelos_synth_headband_positions() + 3 * m, 6);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
}

/* The manifest's "sessions" array: per session its neutral frame, noise,
 * head rest pose and marker placement offsets. */
static void json_sessions(gelos_json *j, const synth_plan *p)
{
    size_t k, m;
    char buf[32];
    gelos_json_begin_array(j, "sessions");
    for (k = 0; k < p->n_sessions; k++) {
        const synth_session *s = &p->sess[k];
        snprintf(buf, sizeof buf, "s%zu", k + 1);
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "id", buf);
        gelos_json_begin_object(j, "neutral");
        gelos_json_str(j, "utterance", p->utt[s->host].name);
        gelos_json_int(j, "frame", s->neutral_frame);
        gelos_json_end_object(j);
        gelos_json_numf(j, "noise_mm", s->noise_mm, 6);
        json_vec3(j, "head_rest_position_mm", s->base_pos, 8);
        json_vec3(j, "head_rest_euler_deg", s->base_euler, 6);
        gelos_json_begin_array(j, "marker_offsets_mm");
        for (m = 0; m < GELOS_SYNTH_N_FACE; m++)
            json_vec3(j, NULL, s->offset[m], 6);
        gelos_json_end_array(j);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
}

/* One laugh of an utterance as a manifest object: its span, the style
 * parameters drawn for it and its oscillation minima. */
static void json_laugh(gelos_json *j, const synth_utt *u, const synth_laugh *L)
{
    size_t r2;
    gelos_json_begin_object(j, NULL);
    gelos_json_int(j, "start", (long long)u->seg[L->seg].start);
    gelos_json_int(j, "end", (long long)u->seg[L->seg].end);
    gelos_json_numf(j, "intensity", L->intensity, 4);
    gelos_json_numf(j, "smile", L->smile, 4);
    gelos_json_numf(j, "jaw_mm", L->jaw_mm, 4);
    gelos_json_numf(j, "asymmetry", L->asym, 4);
    gelos_json_numf(j, "brow", L->brow, 4);
    gelos_json_numf(j, "tilt_deg", L->tilt_deg, 4);
    gelos_json_numf(j, "pulse_hz", L->pulse_hz, 4);
    gelos_json_int(j, "n_osc", L->n_osc);
    gelos_json_begin_array(j, "osc_minima");
    for (r2 = 0; r2 <= L->n_osc; r2++)
        gelos_json_int(j, NULL, (long long)L->osc[r2]);
    gelos_json_end_array(j);
    gelos_json_end_object(j);
}

/* One utterance as a manifest object: its session, sequence, class
 * segments, laughs and the counts of blinks and artefacts in sum. */
static void json_utterance(gelos_json *j, const synth_utt *u, const synth_utt_summary *sum)
{
    size_t q, n_osc_total = 0;
    char buf[32];
    gelos_json_begin_object(j, NULL);
    gelos_json_str(j, "name", u->name);
    snprintf(buf, sizeof buf, "s%u", u->session);
    gelos_json_str(j, "session", buf);
    gelos_json_int(j, "frames", (long long)u->n_frames);
    gelos_json_str(j, "sequence", u->seq);
    gelos_json_int(j, "neutral_frame", u->neutral_frame);
    gelos_json_begin_array(j, "segments");
    for (q = 0; q < u->n_seg; q++) {
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "class", synth_class_name(u->seg[q].cls));
        gelos_json_int(j, "start", (long long)u->seg[q].start);
        gelos_json_int(j, "end", (long long)u->seg[q].end);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
    gelos_json_begin_array(j, "laughs");
    for (q = 0; q < u->n_laugh; q++) {
        json_laugh(j, u, &u->laugh[q]);
        n_osc_total += u->laugh[q].n_osc;
    }
    gelos_json_end_array(j);
    gelos_json_int(j, "n_osc", (long long)n_osc_total);
    gelos_json_int(j, "blinks", (long long)sum->n_blink);
    gelos_json_int(j, "artefacts", (long long)sum->art.n);
    gelos_json_end_object(j);
}

static gelos_status write_manifest(const char *path, const synth_plan *p,
                                   const synth_utt_summary *sum, gelos_diag *d)
{
    gelos_afile *af = NULL;
    gelos_json j;
    gelos_status st;
    size_t i;
    char buf[32];

    st = gelos_afile_open(&af, path, d);
    if (st != GELOS_OK)
        return st;
    gelos_json_init(&j, gelos_afile_stream(af), 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "generator", "gelos synth");
    gelos_json_str(&j, "gelos_version", GELOS_VERSION_STRING);
    gelos_json_str(&j, "preset", p->opts.preset == GELOS_SYNTH_SMALL ? "small" : "full");
    snprintf(buf, sizeof buf, "%llu", (unsigned long long)p->opts.seed);
    gelos_json_str(&j, "seed", buf);
    gelos_json_int(&j, "rate", (long long)SYN_RATE);
    gelos_json_int(&j, "audio_rate", p->opts.audio_rate ? p->opts.audio_rate : 16000);
    gelos_json_int(&j, "n_utterances", (long long)p->n_utt);
    gelos_json_int(&j, "total_frames", (long long)p->total_frames);
    gelos_json_numf(&j, "duration_s", (double)p->total_frames / SYN_RATE, 10);
    gelos_json_str(&j, "rigid_body", "Head");
    gelos_json_str(&j, "head_frame",
                   "origin at the head centre; X subject's left, Y up, Z forward; mm");
    json_markers(&j);
    json_sessions(&j, p);
    gelos_json_begin_array(&j, "utterances");
    for (i = 0; i < p->n_utt; i++)
        json_utterance(&j, &p->utt[i], &sum[i]);
    gelos_json_end_array(&j);
    gelos_json_end_object(&j);
    return gelos_json_commit(&j, af, path, "the manifest", d);
}

static gelos_status write_artefacts(const char *path, const synth_plan *p,
                                    const synth_utt_summary *sum, gelos_diag *d)
{
    gelos_afile *af = NULL;
    gelos_json j;
    gelos_status st;
    size_t i, k;

    st = gelos_afile_open(&af, path, d);
    if (st != GELOS_OK)
        return st;
    gelos_json_init(&j, gelos_afile_stream(af), 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "units", "frames at 100 fps; magnitude in mm");
    gelos_json_begin_array(&j, "artefacts");
    for (i = 0; i < p->n_utt; i++)
        for (k = 0; k < sum[i].art.n; k++) {
            const synth_artefact *a = &sum[i].art.a[k];
            gelos_json_begin_object(&j, NULL);
            gelos_json_str(&j, "utterance", p->utt[i].name);
            gelos_json_str(&j, "kind", synth_art_kind_name(a->kind));
            gelos_json_begin_array(&j, "markers");
            if (a->m1 < 0) {
                gelos_json_str(&j, NULL, "*");
            } else {
                gelos_json_str(&j, NULL, marker_name(a->m1));
                if (a->m2 >= 0)
                    gelos_json_str(&j, NULL, marker_name(a->m2));
            }
            gelos_json_end_array(&j);
            gelos_json_int(&j, "first", (long long)a->first);
            gelos_json_int(&j, "length", (long long)a->len);
            gelos_json_numf(&j, "magnitude", a->magnitude, 6);
            gelos_json_end_object(&j);
        }
    gelos_json_end_array(&j);
    gelos_json_end_object(&j);
    return gelos_json_commit(&j, af, path, "the artefact list", d);
}

static gelos_status write_blinks(const char *path, const synth_plan *p,
                                 const synth_utt_summary *sum, gelos_diag *d)
{
    gelos_afile *af = NULL;
    gelos_status st;
    FILE *f;
    size_t i, k;
    int bad = 0;

    st = gelos_afile_open(&af, path, d);
    if (st != GELOS_OK)
        return st;
    f = gelos_afile_stream(af);
    bad |= fputs("utterance,onset_frame,frames,onset_s,duration_s\n", f) < 0;
    for (i = 0; i < p->n_utt; i++)
        for (k = 0; k < sum[i].n_blink; k++) {
            const synth_blink *b = &sum[i].blink[k];
            bad |= gelos_fprintf_c(f, "%s,%zu,%zu,%.2f,%.2f\n", p->utt[i].name, b->onset, b->len,
                                   (double)b->onset / SYN_RATE, (double)b->len / SYN_RATE) < 0;
        }
    if (bad) {
        gelos_afile_abort(af);
        return gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "write error");
    }
    return gelos_afile_commit(af, d);
}

static gelos_status write_mlfs(const char *dir, const synth_plan *p, gelos_diag *d)
{
    gelos_htk_lab *labs = gelos_calloc(p->n_utt, sizeof *labs);
    const char **names = gelos_calloc(p->n_utt, sizeof *names);
    gelos_status st = GELOS_OK;
    char *path = NULL;
    size_t i;
    int pass;

    if (!labs || !names) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, dir, 0, 0, -1, "out of memory");
        goto out;
    }
    for (pass = 0; pass < 2 && st == GELOS_OK; pass++) {
        for (i = 0; i < p->n_utt && st == GELOS_OK; i++) {
            names[i] = p->utt[i].name;
            st = pass == 0 ? synth_face_lab(&p->utt[i], &labs[i])
                           : synth_head_lab(&p->utt[i], &labs[i]);
        }
        if (st != GELOS_OK) {
            st = gelos_diag_set(d, st, dir, 0, 0, -1, "out of memory");
            break;
        }
        path = gelos_asprintf("%s/truth/%s", dir, pass == 0 ? "face.mlf" : "head.mlf");
        st = path ? gelos_htk_mlf_write_path(path, names, labs, p->n_utt, d) : GELOS_ERR_NOMEM;
        gelos_free(path);
        for (i = 0; i < p->n_utt; i++)
            gelos_htk_lab_free(&labs[i]);
    }
out:
    if (labs)
        for (i = 0; i < p->n_utt; i++)
            gelos_htk_lab_free(&labs[i]);
    gelos_free(labs);
    gelos_free(names);
    return st;
}

gelos_status synth_write_truth(const char *dir, const synth_plan *p, const synth_utt_summary *sum,
                               gelos_diag *d)
{
    char *path;
    gelos_status st;

    path = gelos_asprintf("%s/truth/manifest.json", dir);
    if (!path)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, dir, 0, 0, -1, "out of memory");
    st = write_manifest(path, p, sum, d);
    gelos_free(path);
    if (st != GELOS_OK)
        return st;
    path = gelos_asprintf("%s/truth/artefacts.json", dir);
    if (!path)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, dir, 0, 0, -1, "out of memory");
    st = write_artefacts(path, p, sum, d);
    gelos_free(path);
    if (st != GELOS_OK)
        return st;
    path = gelos_asprintf("%s/truth/blinks.csv", dir);
    if (!path)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, dir, 0, 0, -1, "out of memory");
    st = write_blinks(path, p, sum, d);
    gelos_free(path);
    if (st != GELOS_OK)
        return st;
    return write_mlfs(dir, p, d);
}
