/* The blink model file (format in gelos_hmm.h): written through the JSON
 * writer, read through the JSON tree reader. */
#include <math.h>
#include <string.h>

#include "gelos_hmm.h"
#include "gelos_json.h"

static void put_array(gelos_json *j, const char *key, const double *v, size_t n)
{
    size_t i;
    gelos_json_begin_array(j, key);
    for (i = 0; i < n; i++)
        gelos_json_num(j, NULL, v[i]);
    gelos_json_end_array(j);
}

gelos_status gelos_blink_model_write_path(const char *path, const gelos_blink_model *m,
                                          gelos_diag *d)
{
    gelos_afile *af;
    gelos_json j;
    gelos_status st = gelos_afile_open(&af, path, d);
    if (st)
        return st;
    gelos_json_init(&j, gelos_afile_stream(af), 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "generator", "gelos " GELOS_VERSION_STRING);
    gelos_json_str(&j, "stage", "blinks");
    gelos_json_num(&j, "rate", m->rate);
    put_array(&j, "shape", m->shape, m->shape_len);
    put_array(&j, "delays_s", m->delay, m->n_delay);
    if (m->delay_w)
        put_array(&j, "delay_weights", m->delay_w, m->n_delay);
    gelos_json_num(&j, "delay_bandwidth_s", m->delay_bw);
    if (m->delay_log)
        gelos_json_str(&j, "delay_kernels", "log");
    if (m->n_onset) {
        put_array(&j, "onsets_s", m->onset, m->n_onset);
        if (m->onset_w)
            put_array(&j, "onset_weights", m->onset_w, m->n_onset);
        gelos_json_num(&j, "onset_bandwidth_s", m->onset_bw);
    }
    put_array(&j, "durations_s", m->dur, m->n_dur);
    gelos_json_num(&j, "duration_bandwidth_s", m->dur_bw);
    gelos_json_end_object(&j);
    return gelos_json_commit(&j, af, path, "the blink model", d);
}

/* A positive number member. */
static gelos_status get_num(const gelos_jvalue *root, const char *key, const char *name,
                            double *out, gelos_diag *d)
{
    const gelos_jvalue *v = gelos_jvalue_get(root, key);
    if (!v || v->type != GELOS_JSON_NUMBER || !(v->num > 0) || !isfinite(v->num))
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, v ? v->line : root->line,
                              v ? v->column : root->column, -1,
                              "expected \"%s\" to be a positive number", key);
    *out = v->num;
    return GELOS_OK;
}

/* An array of at least `min` finite numbers, each >= lo. */
static gelos_status get_array(const gelos_jvalue *root, const char *key, const char *name,
                              size_t min, double lo, double **out, size_t *n, gelos_diag *d)
{
    const gelos_jvalue *v = gelos_jvalue_get(root, key);
    size_t i;
    if (!v || v->type != GELOS_JSON_ARRAY || v->n < min)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, v ? v->line : root->line,
                              v ? v->column : root->column, -1,
                              "expected \"%s\" to be an array of at least %zu numbers", key, min);
    if (!(*out = gelos_mallocarray(v->n, sizeof **out)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, name, 0, 0, -1, "out of memory");
    for (i = 0; i < v->n; i++) {
        const gelos_jvalue *x = &v->items[i];
        if (x->type != GELOS_JSON_NUMBER || !isfinite(x->num) || x->num < lo)
            return gelos_diag_set(d, GELOS_ERR_FORMAT, name, x->line, x->column, -1,
                                  "expected a number of at least %g in \"%s\"", lo, key);
        (*out)[i] = x->num;
    }
    *n = v->n;
    return GELOS_OK;
}

/* weights under `key`: one positive number per value (n), scaled to sum 1. */
static gelos_status get_weights(const gelos_jvalue *root, const char *key, const char *name,
                                size_t n, double **out, gelos_diag *d)
{
    const gelos_jvalue *v = gelos_jvalue_get(root, key);
    double sum = 0;
    size_t i, got = 0;
    gelos_status st = get_array(root, key, name, 1, 0.0, out, &got, d);
    if (st)
        return st;
    if (got != n)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, v->line, v->column, -1,
                              "expected %zu numbers in \"%s\" (one per value), found %zu", n, key,
                              got);
    for (i = 0; i < n; i++) {
        if (!((*out)[i] > 0))
            return gelos_diag_set(d, GELOS_ERR_FORMAT, name, v->items[i].line, v->items[i].column,
                                  -1, "expected a positive number in \"%s\"", key);
        sum += (*out)[i];
    }
    if (!isfinite(sum))
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, v->line, v->column, -1,
                              "the \"%s\" do not sum to a finite number", key);
    for (i = 0; i < n; i++)
        (*out)[i] /= sum;
    return GELOS_OK;
}

/* "delay_kernels": absent (seconds) or "log". */
static gelos_status get_kernels(const gelos_jvalue *root, const char *name, gelos_blink_model *m,
                                gelos_diag *d)
{
    const gelos_jvalue *v = gelos_jvalue_get(root, "delay_kernels");
    if (!v)
        return GELOS_OK;
    if (v->type != GELOS_JSON_STRING || strcmp(v->text, "log") != 0)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, v->line, v->column, -1,
                              "expected \"delay_kernels\" to be \"log\"");
    m->delay_log = 1;
    return GELOS_OK;
}

static gelos_status from_tree(const gelos_jvalue *root, const char *name, gelos_blink_model *m,
                              gelos_diag *d)
{
    const gelos_jvalue *stage = gelos_jvalue_get(root, "stage");
    gelos_status st;
    if (root->type != GELOS_JSON_OBJECT)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, root->line, root->column, -1,
                              "expected a blink model (a JSON object)");
    if (!stage || stage->type != GELOS_JSON_STRING || strcmp(stage->text, "blinks") != 0)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, name, stage ? stage->line : 1,
                              stage ? stage->column : 1, -1,
                              "expected \"stage\": \"blinks\" (a file of gelos blinks)");
    if ((st = get_num(root, "rate", name, &m->rate, d)) ||
        (st = get_array(root, "shape", name, 2, 0.0, &m->shape, &m->shape_len, d)) ||
        (st = get_array(root, "delays_s", name, 1, 0.0, &m->delay, &m->n_delay, d)) ||
        (st = get_num(root, "delay_bandwidth_s", name, &m->delay_bw, d)) ||
        (st = get_array(root, "durations_s", name, 1, 0.0, &m->dur, &m->n_dur, d)) ||
        (st = get_num(root, "duration_bandwidth_s", name, &m->dur_bw, d)))
        return st;
    if ((st = get_kernels(root, name, m, d)))
        return st;
    if (gelos_jvalue_get(root, "delay_weights") &&
        (st = get_weights(root, "delay_weights", name, m->n_delay, &m->delay_w, d)))
        return st;
    if (!gelos_jvalue_get(root, "onsets_s"))
        return GELOS_OK;
    if ((st = get_array(root, "onsets_s", name, 1, 0.0, &m->onset, &m->n_onset, d)) ||
        (st = get_num(root, "onset_bandwidth_s", name, &m->onset_bw, d)))
        return st;
    if (gelos_jvalue_get(root, "onset_weights") &&
        (st = get_weights(root, "onset_weights", name, m->n_onset, &m->onset_w, d)))
        return st;
    return GELOS_OK;
}

GELOS_JSON_READER(gelos_blink_model, gelos_blink_model, from_tree, gelos_blink_model_free)
