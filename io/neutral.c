/* The neutral-face file (format in io/gelos_neutral.h): written through the
 * JSON writer, read through the JSON tree reader. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "gelos_json.h"
#include "gelos_neutral.h"

#define NOTE                                                                                       \
    "clean face = face - neutral face; clean head translation = translation - neutral head "       \
    "position; clean Euler angles = angles x head_rotation_scale (divide to undo)"

void gelos_neutral_file_free(gelos_neutral_file *f)
{
    size_t i, k;
    if (!f)
        return;
    for (i = 0; f->sessions && i < f->n_sessions; i++) {
        gelos_neutral_session *s = &f->sessions[i];
        gelos_free(s->id);
        gelos_free(s->take);
        for (k = 0; s->names && k < s->n_markers; k++)
            gelos_free(s->names[k]);
        gelos_free(s->names);
        gelos_free(s->face);
    }
    gelos_free(f->sessions);
    memset(f, 0, sizeof *f);
}

const gelos_neutral_session *gelos_neutral_file_session(const gelos_neutral_file *f, const char *id)
{
    size_t i;
    if (!f || !f->n_sessions)
        return NULL;
    if (!id || !id[0])
        return &f->sessions[0];
    for (i = 0; i < f->n_sessions; i++)
        if (f->sessions[i].id && strcmp(f->sessions[i].id, id) == 0)
            return &f->sessions[i];
    return NULL;
}

/* ---- writer ------------------------------------------------------------------- */

static void write_doc(gelos_json *j, const gelos_neutral_file *f)
{
    size_t s, i, k;
    gelos_json_begin_object(j, NULL);
    gelos_json_str(j, "generator", "gelos clean");
    gelos_json_num(j, "head_rotation_scale", f->head_rotation_scale);
    gelos_json_num(j, "translation_range_mm", f->translation_range_mm);
    gelos_json_num(j, "rotation_range_deg", f->rotation_range_deg);
    gelos_json_str(j, "note", NOTE);
    gelos_json_begin_array(j, "sessions");
    for (s = 0; s < f->n_sessions; s++) {
        const gelos_neutral_session *nt = &f->sessions[s];
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "id", nt->id);
        gelos_json_str(j, "take", nt->take);
        gelos_json_int(j, "frame", nt->frame);
        gelos_json_bool(j, "automatic", nt->automatic);
        if (nt->automatic)
            gelos_json_numf(j, "score_mm", nt->score_mm, 6);
        gelos_json_num(j, "head_rotation_scale", nt->head_rotation_scale);
        gelos_json_begin_array(j, "head_position_mm");
        for (k = 0; k < 3; k++)
            gelos_json_numf(j, NULL, nt->head_pos[k], 9);
        gelos_json_end_array(j);
        gelos_json_begin_array(j, "face");
        for (i = 0; i < nt->n_markers; i++) {
            gelos_json_begin_object(j, NULL);
            gelos_json_str(j, "name", nt->names[i]);
            gelos_json_begin_array(j, "position_mm");
            for (k = 0; k < 3; k++)
                gelos_json_numf(j, NULL, nt->face[i * 3 + k], 9);
            gelos_json_end_array(j);
            gelos_json_end_object(j);
        }
        gelos_json_end_array(j);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
    gelos_json_end_object(j);
}

gelos_status gelos_neutral_file_write_file(FILE *fp, const gelos_neutral_file *f, gelos_diag *d)
{
    gelos_json j;
    gelos_json_init(&j, fp, 1);
    write_doc(&j, f);
    if (gelos_json_finish(&j) != GELOS_OK || fflush(fp) != 0)
        return gelos_diag_set(d, GELOS_ERR_IO, "", 0, 0, -1, "cannot write the neutral file");
    return GELOS_OK;
}

gelos_status gelos_neutral_file_write_path(const char *path, const gelos_neutral_file *f,
                                           gelos_diag *d)
{
    gelos_afile *af;
    gelos_json j;
    gelos_status st = gelos_afile_open(&af, path, d);
    if (st)
        return st;
    gelos_json_init(&j, gelos_afile_stream(af), 1);
    write_doc(&j, f);
    return gelos_json_commit(&j, af, path, "the neutral file", d);
}

/* ---- reader ------------------------------------------------------------------- */

static gelos_status bad(gelos_diag *d, const char *name, const gelos_jvalue *at, const char *what)
{
    return gelos_diag_set(d, GELOS_ERR_FORMAT, name, at->line, at->column, -1, "expected %s", what);
}

/* obj[key] of type `type`, or NULL. */
static const gelos_jvalue *member(const gelos_jvalue *obj, const char *key, gelos_jtype type)
{
    const gelos_jvalue *v = gelos_jvalue_get(obj, key);
    return v && v->type == type ? v : NULL;
}

/* An array of exactly 3 finite numbers at obj[key] into out. */
static gelos_status get_xyz(const gelos_jvalue *obj, const char *key, const char *name,
                            double out[3], gelos_diag *d)
{
    const gelos_jvalue *v = member(obj, key, GELOS_JSON_ARRAY);
    size_t k;
    char what[64];
    snprintf(what, sizeof what, "\"%s\": three numbers", key);
    if (!v || v->n != 3)
        return bad(d, name, v ? v : obj, what);
    for (k = 0; k < 3; k++) {
        if (v->items[k].type != GELOS_JSON_NUMBER || !isfinite(v->items[k].num))
            return bad(d, name, &v->items[k], what);
        out[k] = v->items[k].num;
    }
    return GELOS_OK;
}

static gelos_status get_scale(const gelos_jvalue *obj, const char *name, double *out, gelos_diag *d)
{
    const gelos_jvalue *v = member(obj, "head_rotation_scale", GELOS_JSON_NUMBER);
    if (!v || !(v->num > 0) || !isfinite(v->num))
        return bad(d, name, v ? v : obj, "\"head_rotation_scale\": a positive number");
    *out = v->num;
    return GELOS_OK;
}

static gelos_status read_session(const gelos_jvalue *o, const char *name, gelos_neutral_session *s,
                                 gelos_diag *d)
{
    const gelos_jvalue *v, *face;
    size_t i;
    gelos_status st;
    if (o->type != GELOS_JSON_OBJECT)
        return bad(d, name, o, "a session (an object)");
    if (!(v = member(o, "id", GELOS_JSON_STRING)))
        return bad(d, name, o, "\"id\": a string");
    if (!(s->id = gelos_strdup(v->text)))
        return GELOS_ERR_NOMEM;
    v = member(o, "take", GELOS_JSON_STRING);
    if (!(s->take = gelos_strdup(v ? v->text : "")))
        return GELOS_ERR_NOMEM;
    v = member(o, "frame", GELOS_JSON_NUMBER);
    s->frame = v && v->num >= 0 && v->num < 1e15 ? (long)v->num : -1;
    s->automatic = gelos_jvalue_get(o, "automatic") &&
                   gelos_jvalue_get(o, "automatic")->type == GELOS_JSON_TRUE;
    v = member(o, "score_mm", GELOS_JSON_NUMBER);
    s->score_mm = v ? v->num : 0;
    if ((st = get_scale(o, name, &s->head_rotation_scale, d)) ||
        (st = get_xyz(o, "head_position_mm", name, s->head_pos, d)))
        return st;
    face = member(o, "face", GELOS_JSON_ARRAY);
    if (!face || !face->n)
        return bad(d, name, face ? face : o, "\"face\": an array of at least one marker");
    s->names = gelos_calloc(face->n, sizeof *s->names);
    s->face = gelos_mallocarray(face->n, 3 * sizeof *s->face);
    if (!s->names || !s->face)
        return GELOS_ERR_NOMEM;
    s->n_markers = face->n;
    for (i = 0; i < face->n; i++) {
        const gelos_jvalue *m = &face->items[i];
        if (m->type != GELOS_JSON_OBJECT || !(v = member(m, "name", GELOS_JSON_STRING)) ||
            !v->text[0])
            return bad(d, name, m, "a face marker with a \"name\"");
        if (!(s->names[i] = gelos_strdup(v->text)))
            return GELOS_ERR_NOMEM;
        if ((st = get_xyz(m, "position_mm", name, s->face + i * 3, d)))
            return st;
    }
    return GELOS_OK;
}

static gelos_status from_tree(const gelos_jvalue *root, const char *name, gelos_neutral_file *f,
                              gelos_diag *d)
{
    const gelos_jvalue *v, *ss;
    size_t i, k;
    gelos_status st;
    if (root->type != GELOS_JSON_OBJECT)
        return bad(d, name, root, "a neutral file (a JSON object)");
    if ((st = get_scale(root, name, &f->head_rotation_scale, d)))
        return st;
    v = member(root, "translation_range_mm", GELOS_JSON_NUMBER);
    f->translation_range_mm = v ? v->num : 0;
    v = member(root, "rotation_range_deg", GELOS_JSON_NUMBER);
    f->rotation_range_deg = v ? v->num : 0;
    ss = member(root, "sessions", GELOS_JSON_ARRAY);
    if (!ss || !ss->n)
        return bad(d, name, ss ? ss : root, "\"sessions\": an array of at least one session");
    if (!(f->sessions = gelos_calloc(ss->n, sizeof *f->sessions)))
        return GELOS_ERR_NOMEM;
    f->n_sessions = ss->n;
    for (i = 0; i < ss->n; i++) {
        if ((st = read_session(&ss->items[i], name, &f->sessions[i], d)))
            return st;
        if (i && f->sessions[i].n_markers != f->sessions[0].n_markers)
            return bad(d, name, &ss->items[i], "the same face markers in every session");
        for (k = 0; i && k < f->sessions[i].n_markers; k++)
            if (strcmp(f->sessions[i].names[k], f->sessions[0].names[k]) != 0)
                return bad(d, name, &ss->items[i], "the same face markers in every session");
    }
    return GELOS_OK;
}

GELOS_JSON_READER(gelos_neutral_file, gelos_neutral_file, from_tree, gelos_neutral_file_free)
