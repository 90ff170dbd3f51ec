/* Laughter generation from a trained corpus (hmm/gelos_laugh.h). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "gelos_fullctx.h"
#include "gelos_json.h"
#include "gelos_laugh.h"
#include "gelos_text.h"

#define CLS_B 1 /* segment's GELOS_CLASS_B */
#define HEAD_NEUTRAL 0
#define HEAD_OSC 1
/* How far a laugh's oscillations may reach outside the face's B. annotate
 * looks for their boundaries within the B widened by 0.3 s on each side
 * (gelos_osc_opts.margin), so the corpus's units reach as far; half of
 * that keeps an outer boundary far enough inside the window that the
 * neutral's rise beside it is seen there too. */
#define HEAD_REACH_S 0.15

/* ---- models --------------------------------------------------------------------- */

void gelos_laugh_models_init(gelos_laugh_models *m)
{
    memset(m, 0, sizeof *m);
    gelos_voice_init(&m->face);
    gelos_voice_init(&m->head);
    m->head_sign = 1;
}

void gelos_laugh_models_free(gelos_laugh_models *m)
{
    if (!m)
        return;
    gelos_voice_free(&m->face);
    gelos_voice_free(&m->head);
    gelos_pca_model_free(&m->pca_face);
    gelos_pca_model_free(&m->pca_head);
    gelos_neutral_file_free(&m->neutral);
    if (m->has_blinks)
        gelos_blink_model_free(&m->blinks);
    gelos_laugh_models_init(m);
}

static int file_exists(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (f)
        fclose(f);
    return f != NULL;
}

/* A voice for a laugh: one stream of statics (+ dynamics), not MSD. */
static gelos_status check_voice(const gelos_voice *v, const gelos_pca_model *pca, const char *path,
                                gelos_diag *d)
{
    if (v->n_streams < 1 || v->streams[0].is_msd)
        return gelos_diag_set(d, GELOS_ERR_INVALID, path, 0, 0, -1,
                              "expected a voice whose first stream is not multi-space");
    if (v->streams[0].vector_length > pca->n_comp)
        return gelos_diag_set(d, GELOS_ERR_INVALID, path, 0, 0, -1,
                              "the voice has %zu statics, its PCA model %zu components",
                              v->streams[0].vector_length, pca->n_comp);
    if (!(v->rate > 0))
        return gelos_diag_set(d, GELOS_ERR_INVALID, path, 0, 0, -1, "no frame rate");
    return GELOS_OK;
}

/* The sign annotate gave head PC1: CORPUS/hts/report.json when present,
 * else that of PC1's pitch loading (see gelos_laugh.h). */
static int head_sign(const char *corpus_dir, const gelos_pca_model *pca)
{
    char *path = gelos_asprintf("%s/hts/report.json", corpus_dir);
    gelos_jvalue root;
    gelos_diag d;
    int sign = 0;
    size_t i;
    gelos_diag_init(&d);
    gelos_jvalue_init(&root, GELOS_JSON_NULL);
    if (path && file_exists(path) && gelos_jvalue_read_path(path, &root, &d) == GELOS_OK) {
        const gelos_jvalue *v = gelos_jvalue_get(&root, "head_sign");
        if (v && v->type == GELOS_JSON_NUMBER && (v->num == 1 || v->num == -1))
            sign = (int)v->num;
    }
    gelos_jvalue_free(&root);
    gelos_free(path);
    if (sign)
        return sign;
    for (i = 0; i < pca->dim; i++)
        if (pca->names[i] && strcmp(pca->names[i], "head.pitch") == 0)
            return pca->components[i] < 0 ? -1 : 1;
    return 1;
}

gelos_status gelos_laugh_models_load(const char *corpus_dir, gelos_laugh_models *m, gelos_diag *d)
{
    static const char *const parts[] = {"models/face/voice.gelos", "models/head/voice.gelos",
                                        "segment/pca_face.txt", "segment/pca_head.txt",
                                        "clean/neutral.json"};
    char *path[5] = {NULL, NULL, NULL, NULL, NULL}, *blinks = NULL;
    const gelos_neutral_session *ns;
    gelos_status st = GELOS_OK;
    size_t i, k;

    gelos_laugh_models_init(m);
    for (i = 0; i < 5; i++)
        if (!(path[i] = gelos_asprintf("%s/%s", corpus_dir, parts[i]))) {
            st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
            goto fail;
        }
    for (i = 0; i < 5; i++)
        if (!file_exists(path[i])) {
            st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, path[i], 0, 0, -1,
                                "the corpus has no %s (%s)", parts[i],
                                i < 2   ? "run 'gelos train'"
                                : i < 4 ? "run 'gelos segment'"
                                        : "run 'gelos clean'");
            goto fail;
        }
    if ((st = gelos_voice_read_path(path[0], &m->face, d)) ||
        (st = gelos_voice_read_path(path[1], &m->head, d)) ||
        (st = gelos_pca_model_read_path(path[2], &m->pca_face, d)) ||
        (st = gelos_pca_model_read_path(path[3], &m->pca_head, d)) ||
        (st = gelos_neutral_file_read_path(path[4], &m->neutral, d)))
        goto fail;
    if ((st = check_voice(&m->face, &m->pca_face, path[0], d)) ||
        (st = check_voice(&m->head, &m->pca_head, path[1], d)))
        goto fail;
    if (m->face.rate != m->head.rate) {
        st = gelos_diag_set(d, GELOS_ERR_INVALID, path[1], 0, 0, -1,
                            "the head voice runs at %g frames/s, the face voice at %g",
                            m->head.rate, m->face.rate);
        goto fail;
    }
    if (m->pca_head.dim != 6) {
        st = gelos_diag_set(d, GELOS_ERR_INVALID, path[3], 0, 0, -1,
                            "expected a head model of 6 dimensions, found %zu", m->pca_head.dim);
        goto fail;
    }
    ns = &m->neutral.sessions[0];
    if (m->pca_face.dim != 3 * ns->n_markers) {
        st = gelos_diag_set(d, GELOS_ERR_INVALID, path[2], 0, 0, -1,
                            "%zu face dimensions, but %s has %zu markers", m->pca_face.dim, path[4],
                            ns->n_markers);
        goto fail;
    }
    for (i = 0; i < ns->n_markers; i++)
        for (k = 0; k < 3; k++) {
            const char *nm = m->pca_face.names[i * 3 + k];
            size_t len = strlen(ns->names[i]);
            if (strncmp(nm, ns->names[i], len) != 0 || nm[len] != '.' || nm[len + 1] != "xyz"[k] ||
                nm[len + 2]) {
                st = gelos_diag_set(d, GELOS_ERR_INVALID, path[2], 0, 0, -1,
                                    "dimension %zu is '%s', but marker %zu of %s is '%s'",
                                    i * 3 + k + 1, nm, i + 1, path[4], ns->names[i]);
                goto fail;
            }
        }
    if (!(blinks = gelos_asprintf("%s/models/blinks.json", corpus_dir))) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto fail;
    }
    if (file_exists(blinks)) {
        if ((st = gelos_blink_model_read_path(blinks, &m->blinks, d)))
            goto fail;
        m->has_blinks = 1;
    }
    m->head_sign = head_sign(corpus_dir, &m->pca_head);
    goto done;
fail:
    gelos_laugh_models_free(m);
done:
    for (i = 0; i < 5; i++)
        gelos_free(path[i]);
    gelos_free(blinks);
    return st;
}

/* ---- face labels ---------------------------------------------------------------- */

gelos_status gelos_laugh_face_parse(const char *seq, int **cls, size_t *n, gelos_diag *d)
{
    size_t cap = 1, i, k = 0;
    const char *p;
    *cls = NULL;
    *n = 0;
    if (!seq)
        seq = "";
    for (p = seq; *p; p++)
        cap += *p == '-';
    if (!(*cls = gelos_mallocarray(cap, sizeof **cls)))
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    for (p = seq, i = 0;; i++) {
        const char *e = strchr(p, '-'), *a = p, *b;
        int c;
        if (!e)
            e = p + strlen(p);
        b = e;
        while (a < b && (*a == ' ' || *a == '\t'))
            a++;
        while (b > a && (b[-1] == ' ' || b[-1] == '\t'))
            b--;
        c = gelos_face_class_parse(a, (size_t)(b - a));
        if (c < 0) {
            char shown[48];
            gelos_span_show(gelos_span_make(a, (size_t)(b - a)), shown, sizeof shown);
            gelos_free(*cls);
            *cls = NULL;
            return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                  "face sequence \"%.200s\": class %zu is \"%s\", expected A, B "
                                  "or C",
                                  seq, i + 1, shown);
        }
        (*cls)[k++] = c;
        if (!*e)
            break;
        p = e + 1;
    }
    *n = k;
    return GELOS_OK;
}

gelos_status gelos_laugh_face_labels(const int *cls, size_t n, const gelos_htk_lab *times,
                                     gelos_htk_lab *lab, gelos_diag *d)
{
    char buf[GELOS_FULLCTX_MAX];
    size_t i;
    gelos_status st;
    gelos_htk_lab_init(lab);
    if (times && times->n != n)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "the label times have %zu labels, the face sequence %zu", times->n,
                              n);
    for (i = 0; i < n; i++) {
        long long a = -1, b = -1;
        gelos_fullctx_face(i ? cls[i - 1] : GELOS_CTX_NONE, cls[i],
                           i + 1 < n ? cls[i + 1] : GELOS_CTX_NONE, buf, sizeof buf);
        if (times) {
            const gelos_htk_seg *s = &times->segs[i];
            int l, c = gelos_face_class_parse(s->label, strlen(s->label)), r;
            if (c < 0 && gelos_fullctx_face_parse(s->label, &l, &c, &r) != GELOS_OK)
                c = -1;
            if (c != cls[i]) {
                gelos_htk_lab_free(lab);
                return gelos_diag_set(d, GELOS_ERR_INVALID, "", (unsigned long)i + 1, 0, -1,
                                      "label %zu of the label times is \"%.160s\", the face "
                                      "sequence has %s there",
                                      i + 1, s->label, gelos_face_class_name(cls[i]));
            }
            a = s->start;
            b = s->end;
        }
        if ((st = gelos_htk_lab_add(lab, a, b, buf))) {
            gelos_htk_lab_free(lab);
            return gelos_diag_set(d, st, "", 0, 0, -1, "out of memory");
        }
    }
    return GELOS_OK;
}

/* ---- head labels ---------------------------------------------------------------- */

typedef struct hunit {
    int cls;
    unsigned pos, count;
    size_t span; /* the face stretch it belongs to */
    size_t start, end;
} hunit;

/* A face stretch: a B label, or a run of non-B labels. */
typedef struct span {
    int laugh;
    size_t start, end;
} span;

static size_t make_spans(const int *cls, const size_t *frames, size_t n, span *sp)
{
    size_t i, ns = 0, at = 0;
    for (i = 0; i < n; i++) {
        int laugh = cls[i] == CLS_B;
        if (!laugh && ns && !sp[ns - 1].laugh) {
            sp[ns - 1].end += frames[i];
        } else {
            sp[ns].laugh = laugh;
            sp[ns].start = at;
            sp[ns].end = at + frames[i];
            ns++;
        }
        at += frames[i];
    }
    return ns;
}

static void number_units(hunit *u, size_t n)
{
    size_t i = 0, j, k;
    while (i < n) {
        if (u[i].cls != HEAD_OSC) {
            u[i].pos = u[i].count = 0;
            i++;
            continue;
        }
        for (j = i; j < n && u[j].cls == HEAD_OSC; j++)
            ;
        for (k = i; k < j; k++) {
            u[k].pos = (unsigned)(k - i + 1);
            u[k].count = (unsigned)(j - i);
        }
        i = j;
    }
}

static gelos_status units_labels(const hunit *u, size_t n, gelos_htk_lab *lab)
{
    char buf[GELOS_FULLCTX_MAX];
    size_t i;
    int k;
    gelos_status st;
    gelos_htk_lab_init(lab);
    for (i = 0; i < n; i++) {
        int ctx[5];
        for (k = 0; k < 5; k++) {
            long j = (long)i + k - 2;
            ctx[k] = j < 0 || (size_t)j >= n ? GELOS_CTX_NONE : u[j].cls;
        }
        gelos_fullctx_head(ctx, u[i].pos, u[i].count, buf, sizeof buf);
        if ((st = gelos_htk_lab_add(lab, -1, -1, buf)))
            return st;
    }
    return GELOS_OK;
}

/* The sum of the state duration means of each label; with `model`, also
 * the label's frames under the model's own durations (each state
 * max(1, floor(mean + 0.5)), gelos_gen_durations' default rule). */
static gelos_status label_means(const gelos_voice *v, const gelos_htk_lab *lab, double *mean,
                                size_t *model, gelos_diag *d)
{
    gelos_gen g;
    gelos_gen_opts o;
    size_t l, s;
    gelos_status st;
    gelos_gen_init(&g);
    gelos_gen_opts_default(&o);
    if ((st = gelos_gen_states(v, lab, &o, &g, d)))
        return st;
    for (l = 0; l < lab->n; l++) {
        if (model)
            model[l] = 0;
        for (mean[l] = 0, s = 0; s < g.n_states; s++) {
            double mu = g.dur_mean[l * g.n_states + s];
            mean[l] += mu;
            if (model)
                model[l] += mu >= 1.5 ? (size_t)floor(mu + 0.5) : 1;
        }
    }
    gelos_gen_free(&g);
    return GELOS_OK;
}

/* The mean length of an oscillation of a laugh of five or more. */
static gelos_status mean_osc(const gelos_voice *v, double *out, gelos_diag *d)
{
    hunit u[7];
    gelos_htk_lab lab;
    double mean[7];
    size_t i;
    gelos_status st;
    for (i = 0; i < 7; i++)
        u[i].cls = i == 0 || i == 6 ? HEAD_NEUTRAL : HEAD_OSC;
    number_units(u, 7);
    if ((st = units_labels(u, 7, &lab))) {
        gelos_htk_lab_free(&lab);
        return gelos_diag_set(d, st, "", 0, 0, -1, "out of memory");
    }
    st = label_means(v, &lab, mean, NULL, d);
    gelos_htk_lab_free(&lab);
    if (st)
        return st;
    for (*out = 0, i = 1; i < 6; i++)
        *out += mean[i] / 5;
    return GELOS_OK;
}

static long long to_htk(size_t frame, double rate)
{
    return (long long)floor((double)frame * (double)GELOS_HTK_UNITS_PER_SECOND / rate + 0.5);
}

/* Units of the given labels: mono names or full-context labels. */
static gelos_status given_units(const gelos_htk_lab *given, hunit *u, gelos_diag *d)
{
    size_t i;
    for (i = 0; i < given->n; i++) {
        const char *l = given->segs[i].label;
        gelos_fullctx_head_label h;
        int c = gelos_head_ctx_parse(l, strlen(l));
        if (c < 0 && gelos_fullctx_head_parse(l, &h) == GELOS_OK)
            c = h.ctx[2];
        if (c < 0)
            return gelos_diag_set(d, GELOS_ERR_FORMAT, "", (unsigned long)i + 1, 0, -1,
                                  "head label %zu \"%.160s\" is neither neutral / osc nor a "
                                  "full-context head label LL^L-C+R=RR@P_N",
                                  i + 1, l);
        u[i].cls = c;
    }
    number_units(u, given->n);
    return GELOS_OK;
}

/* Put units u[n] onto the spans: units[i].span, in order. */
static gelos_status match_spans(hunit *u, size_t n, const span *sp, size_t n_sp, gelos_diag *d)
{
    size_t i = 0, s;
    for (s = 0; s < n_sp; s++) {
        size_t first = i;
        int want = sp[s].laugh ? HEAD_OSC : HEAD_NEUTRAL;
        while (i < n && u[i].cls == want && (want == HEAD_OSC || i == first))
            u[i++].span = s;
        if (i == first)
            return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                                  "head unit %zu should be %s for face frames %zu to %zu (%s)",
                                  i + 1, want == HEAD_OSC ? "osc" : "neutral", sp[s].start,
                                  sp[s].end, sp[s].laugh ? "a laugh, B" : "no laugh");
    }
    if (i != n)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "%zu head units, the face's stretches take %zu", n, i);
    return GELOS_OK;
}

/* Frames of the units of span sp: their means scaled to fill it, rounded
 * at the cumulated boundaries, each at least ns frames. */
static gelos_status fill_span(hunit *u, const double *mean, size_t a, size_t b, const span *sp,
                              size_t ns, gelos_diag *d)
{
    size_t len = sp->end - sp->start, k, m = b - a;
    double total = 0, cum = 0;
    if (len < m * ns)
        return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1,
                              "face frames %zu to %zu (%s) last %zu frames, too few for %zu %s "
                              "of %zu states each",
                              sp->start, sp->end, sp->laugh ? "a laugh, B" : "no laugh", len, m,
                              sp->laugh ? "oscillations" : "units", ns);
    for (k = a; k < b; k++)
        total += mean[k] > 0 ? mean[k] : 0;
    for (k = a; k < b; k++) {
        cum += mean[k] > 0 ? mean[k] : 0;
        u[k].end = k + 1 == b  ? sp->end
                   : total > 0 ? sp->start + (size_t)floor((double)len * cum / total + 0.5)
                               : sp->start + len * (k - a + 1) / m;
    }
    /* at least ns frames each: raise each boundary above the previous,
     * then lower each below the next (len >= m * ns makes both hold) */
    for (k = a; k + 1 < b; k++) {
        size_t lo = (k == a ? sp->start : u[k - 1].end) + ns;
        if (u[k].end < lo)
            u[k].end = lo;
    }
    for (k = b - 1; k-- > a;)
        if (u[k].end > u[k + 1].end - ns)
            u[k].end = u[k + 1].end - ns;
    for (k = a; k < b; k++)
        u[k].start = k == a ? sp->start : u[k - 1].end;
    return GELOS_OK;
}

/* Where each span's units go (pl[n_sp], from the face's spans sp[n_sp]):
 * a laugh's oscillations last their model lengths (model[], the units'
 * frames at their duration means), from the B's onset on; ones longer
 * than the B reach into the neutral around it by up to HEAD_REACH_S on
 * either side, centred on it, and only beyond that are squeezed. The
 * neutral units take what is left between the laughs. */
static void place_runs(const hunit *u, size_t n, const size_t *model, const span *sp, size_t n_sp,
                       size_t ns, double rate, span *pl)
{
    size_t reach = (size_t)floor(HEAD_REACH_S * rate + 0.5), i, s;
    for (s = 0; s < n_sp; s++)
        pl[s] = sp[s];
    for (s = 0; s < n_sp; s++) {
        size_t len = sp[s].end - sp[s].start, run = 0, eb = 0, ea = 0, m = 0;
        int before = s > 0 && !sp[s - 1].laugh, after = s + 1 < n_sp && !sp[s + 1].laugh;
        if (!sp[s].laugh)
            continue;
        for (i = 0; i < n; i++)
            if (u[i].span == s) {
                run += model[i];
                m++;
            }
        if (run < m * ns)
            run = m * ns;
        /* a neutral between two laughs is shared: half of it each */
        if (before) {
            size_t room = sp[s - 1].end - sp[s - 1].start;
            room = room > ns ? (room - ns) / (s > 1 ? 2 : 1) : 0;
            eb = room < reach ? room : reach;
        }
        if (after) {
            size_t room = sp[s + 1].end - sp[s + 1].start;
            room = room > ns ? (room - ns) / (s + 2 < n_sp ? 2 : 1) : 0;
            ea = room < reach ? room : reach;
        }
        if (run <= len) {
            if (after || !before) {
                pl[s].end = pl[s].start + (after ? run : len);
            } else {
                pl[s].start = pl[s].end - run;
            }
        } else if (run <= len + eb + ea) {
            size_t extra = run - len, b = extra / 2, a;
            if (b > eb)
                b = eb;
            a = extra - b;
            if (a > ea) {
                a = ea;
                b = extra - a;
            }
            pl[s].start -= b;
            pl[s].end += a;
        } else {
            pl[s].start -= eb;
            pl[s].end += ea;
        }
    }
    for (s = 0; s < n_sp; s++)
        if (!sp[s].laugh) {
            pl[s].start = s > 0 ? pl[s - 1].end : 0;
            if (s + 1 < n_sp)
                pl[s].end = pl[s + 1].start;
        }
}

static gelos_status out_of_memory(gelos_diag *d)
{
    return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
}

/* The units of the given head labels (*u, *n; the caller frees *u), and
 * *timed when every one has times; untimed ones are matched to the face's
 * spans sp[n_sp]. Some timed and some not is an error. */
static gelos_status given_plan(const gelos_htk_lab *given, const span *sp, size_t n_sp, hunit **u,
                               size_t *n, int *timed, gelos_diag *d)
{
    size_t n_timed = 0, i;
    gelos_status st;
    if (!given->n)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1, "no head labels");
    if (!(*u = gelos_calloc(given->n, sizeof **u)))
        return out_of_memory(d);
    *n = given->n;
    if ((st = given_units(given, *u, d)))
        return st;
    for (i = 0; i < *n; i++)
        n_timed += given->segs[i].end >= 0;
    *timed = n_timed == *n;
    if (n_timed && !*timed)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "%zu of %zu head labels have times: give all or none", n_timed, *n);
    if (!*timed && (st = match_spans(*u, *n, sp, n_sp, d)))
        return st;
    return GELOS_OK;
}

/* The units when no labels are given (*u, *n; the caller frees *u): one
 * neutral per neutral span, n_osc oscillations per laugh or, with n_osc 0,
 * as many as the laugh holds at the model's mean oscillation length (at
 * least 1, at most one per n_states frames). */
static gelos_status planned_units(const gelos_voice *head, unsigned n_osc, const span *sp,
                                  size_t n_sp, hunit **u, size_t *n, gelos_diag *d)
{
    size_t cap = 0, s, ns = head->n_states;
    double osc_len = 0;
    gelos_status st;
    if (!n_osc && (st = mean_osc(head, &osc_len, d)))
        return st;
    for (s = 0; s < n_sp; s++) {
        size_t k, m = 1;
        if (sp[s].laugh) {
            size_t len = sp[s].end - sp[s].start;
            m = n_osc;
            if (!m) {
                m = osc_len > 0 ? (size_t)floor((double)len / osc_len + 0.5) : 1;
                if (m * ns > len)
                    m = len / ns;
                if (m < 1)
                    m = 1;
            }
        }
        if (*n + m > cap) {
            size_t nc = cap ? cap * 2 : 16;
            hunit *nu;
            while (nc < *n + m)
                nc *= 2;
            if (!(nu = gelos_reallocarray(*u, nc, sizeof **u)))
                return out_of_memory(d);
            *u = nu;
            cap = nc;
        }
        for (k = 0; k < m; k++) {
            (*u)[*n].cls = sp[s].laugh ? HEAD_OSC : HEAD_NEUTRAL;
            (*u)[*n].span = s;
            (*n)++;
        }
    }
    number_units(*u, *n);
    return GELOS_OK;
}

/* the labels: from the units, a given full-context label as it is */
static gelos_status unit_labels(const hunit *u, size_t n, const gelos_htk_lab *given,
                                gelos_htk_lab *lab, gelos_diag *d)
{
    size_t i;
    if (units_labels(u, n, lab))
        return out_of_memory(d);
    for (i = 0; given && i < n; i++) {
        const char *l = given->segs[i].label;
        char *copy;
        if (gelos_head_ctx_parse(l, strlen(l)) >= 0)
            continue;
        if (!(copy = gelos_strdup(l)))
            return out_of_memory(d);
        gelos_free(lab->segs[i].label);
        lab->segs[i].label = copy;
    }
    return GELOS_OK;
}

/* The given labels' own times on lab's n labels; the last must end with
 * the face's total frames. */
static gelos_status timed_labels(const gelos_htk_lab *given, size_t n, size_t total, double rate,
                                 gelos_htk_lab *lab, gelos_diag *d)
{
    size_t i;
    for (i = 0; i < n; i++) {
        lab->segs[i].start = given->segs[i].start;
        lab->segs[i].end = given->segs[i].end;
    }
    if ((size_t)floor((double)given->segs[n - 1].end * rate / 1e7 + 0.5) != total)
        return gelos_diag_set(d, GELOS_ERR_RANGE, "", (unsigned long)n, 0, -1,
                              "the last head label ends at frame %.0f, the face at frame %zu",
                              floor((double)given->segs[n - 1].end * rate / 1e7 + 0.5), total);
    return GELOS_OK;
}

/* Times for lab's n labels from the model: each span's units placed
 * (place_runs) and shared out by their duration means (fill_span). */
static gelos_status placed_labels(const gelos_voice *head, hunit *u, size_t n, const span *sp,
                                  size_t n_sp, gelos_htk_lab *lab, gelos_diag *d)
{
    double *mean = NULL;
    size_t *model = NULL, i, ns = head->n_states;
    span *pl = NULL;
    gelos_status st;
    if (!(mean = gelos_mallocarray(n, sizeof *mean)) ||
        !(model = gelos_mallocarray(n, sizeof *model)) ||
        !(pl = gelos_mallocarray(n_sp, sizeof *pl))) {
        st = out_of_memory(d);
        goto done;
    }
    if ((st = label_means(head, lab, mean, model, d)))
        goto done;
    place_runs(u, n, model, sp, n_sp, ns, head->rate, pl);
    for (i = 0; i < n;) {
        size_t j = i;
        while (j < n && u[j].span == u[i].span)
            j++;
        if ((st = fill_span(u, mean, i, j, &pl[u[i].span], ns, d)))
            goto done;
        i = j;
    }
    for (i = 0; i < n; i++) {
        lab->segs[i].start = to_htk(u[i].start, head->rate);
        lab->segs[i].end = to_htk(u[i].end, head->rate);
    }
done:
    gelos_free(mean);
    gelos_free(model);
    gelos_free(pl);
    return st;
}

/* The stages: the face's spans, the units (given_plan or planned_units),
 * their labels, then their times (timed_labels or placed_labels). */
gelos_status gelos_laugh_head_labels(const gelos_voice *head, const int *face_cls,
                                     const size_t *face_frames, size_t n_face, unsigned n_osc,
                                     const gelos_htk_lab *given, gelos_htk_lab *lab, gelos_diag *d)
{
    span *sp = NULL;
    hunit *u = NULL;
    size_t n_sp, n = 0, i, total = 0;
    int timed = 0;
    gelos_status st;

    gelos_htk_lab_init(lab);
    for (i = 0; i < n_face; i++)
        total += face_frames[i];
    if (!(sp = gelos_mallocarray(n_face + 1, sizeof *sp))) {
        st = out_of_memory(d);
        goto done;
    }
    n_sp = make_spans(face_cls, face_frames, n_face, sp);
    if ((st = given ? given_plan(given, sp, n_sp, &u, &n, &timed, d)
                    : planned_units(head, n_osc, sp, n_sp, &u, &n, d)) ||
        (st = unit_labels(u, n, given, lab, d)))
        goto done;
    if (timed)
        st = timed_labels(given, n, total, head->rate, lab, d);
    else
        st = placed_labels(head, u, n, sp, n_sp, lab, d);
done:
    if (st)
        gelos_htk_lab_free(lab);
    gelos_free(sp);
    gelos_free(u);
    return st;
}

gelos_status gelos_laugh_head_warp(const gelos_htk_lab *lab, gelos_gen *g, gelos_diag *d)
{
    size_t l, s, x, st_, w, q;
    if (!lab || lab->n != g->n_labels || !g->dur || !g->dur_mean)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "the warp needs the labels of the state and duration stages");
    for (l = 0; l < g->n_labels; l++) {
        gelos_fullctx_head_label h;
        double mean = 0, k, f[GELOS_MAX_WINDOWS];
        size_t frames = gelos_gen_label_frames(g, l);
        if (gelos_fullctx_head_parse(lab->segs[l].label, &h) != GELOS_OK || h.ctx[2] != HEAD_OSC)
            continue;
        for (s = 0; s < g->n_states; s++)
            mean += g->dur_mean[l * g->n_states + s];
        if (!(mean > 0) || !frames)
            continue;
        k = (double)frames / mean;
        for (w = 0; w < GELOS_MAX_WINDOWS; w++)
            f[w] = w == 0 ? 1.0 : w == 1 ? 1.0 / k : 1.0 / (k * k);
        for (st_ = 0; st_ < g->n_streams; st_++) {
            gelos_gen_stream *gs = &g->streams[st_];
            size_t L = gs->vector_length;
            for (s = 0; s < g->n_states; s++) {
                x = l * g->n_states + s;
                for (w = 1; w < gs->n_windows && w < GELOS_MAX_WINDOWS; w++)
                    for (q = 0; q < L; q++) {
                        gs->mean[x * gs->width + w * L + q] *= f[w];
                        gs->var[x * gs->width + w * L + q] *= f[w] * f[w];
                    }
            }
        }
    }
    return GELOS_OK;
}

/* The states of neutral label l that carry the head into or out of the
 * laugh next to it, on PC1: from the edge facing the laugh (edge 1: its
 * last state, towards a following oscillation; 0: its first, from a
 * preceding one) inwards, the states whose Δ mean is more than one
 * standard deviation away from 0 and of the same sign. *from and *to: the
 * statics the ramp joins (the state past it, the oscillation's edge
 * state), *covered: Σ |Δ| x frames. Returns the number of states (0: no
 * ramp, or every state is one). */
static size_t ramp(const gelos_gen *g, size_t l, int edge, double *need, double *covered)
{
    const gelos_gen_stream *gs = &g->streams[0];
    size_t ns = g->n_states, L = gs->vector_length, k, x;
    double sign = 0, from, to;
    *covered = 0;
    for (k = 0; k < ns; k++) {
        size_t s = edge ? ns - 1 - k : k;
        double dm, dsd;
        x = l * ns + s;
        dm = gs->mean[x * gs->width + L];
        dsd = sqrt(gs->var[x * gs->width + L]);
        if (!(fabs(dm) > dsd) || (sign && dm * sign < 0))
            break;
        sign = dm > 0 ? 1 : -1;
        *covered += fabs(dm) * (double)g->dur[x];
    }
    if (!k || k == ns)
        return 0;
    from = gs->mean[(l * ns + (edge ? ns - 1 - k : k)) * gs->width];
    to = gs->mean[(edge ? (l + 1) * ns : l * ns - 1) * gs->width];
    /* a ramp that heads the other way is not one */
    if ((edge ? to - from : from - to) * sign <= 0)
        return 0;
    *need = fabs(to - from);
    return k;
}

gelos_status gelos_laugh_head_ramps(const gelos_htk_lab *lab, gelos_gen *g, gelos_diag *d)
{
    size_t l, s, ns = g->n_states, *dur = NULL, *rest = NULL;
    double *mean = NULL, *var = NULL;
    gelos_status st = GELOS_OK;
    if (!lab || lab->n != g->n_labels || !g->dur || !g->n_streams || !g->streams[0].mean)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "the ramps need the labels of the state and duration stages");
    dur = gelos_mallocarray(ns, sizeof *dur);
    rest = gelos_mallocarray(ns, sizeof *rest);
    mean = gelos_mallocarray(ns, sizeof *mean);
    var = gelos_mallocarray(ns, sizeof *var);
    if (!dur || !rest || !mean || !var) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto done;
    }
    for (l = 0; l < g->n_labels; l++) {
        gelos_fullctx_head_label h;
        size_t total = gelos_gen_label_frames(g, l), fixed = 0, n_rest = 0, k, e;
        unsigned char on[64] = {0};
        int any = 0;
        if (ns > sizeof on || gelos_fullctx_head_parse(lab->segs[l].label, &h) != GELOS_OK ||
            h.ctx[2] != HEAD_NEUTRAL)
            continue;
        for (s = 0; s < ns; s++)
            dur[s] = g->dur[l * ns + s];
        for (e = 0; e < 2; e++) {
            double need = 0, covered = 0, f;
            size_t n_r;
            if (e ? !(h.ctx[3] == HEAD_OSC && l + 1 < g->n_labels) : !(h.ctx[1] == HEAD_OSC && l))
                continue;
            n_r = ramp(g, l, (int)e, &need, &covered);
            if (!n_r || !(covered > 0) || covered >= need)
                continue;
            f = need / covered;
            for (k = 0; k < n_r; k++) {
                s = e ? ns - 1 - k : k;
                if (!on[s])
                    dur[s] = (size_t)floor((double)dur[s] * f + 0.5);
                on[s] = 1;
            }
            any = 1;
        }
        if (!any)
            continue;
        /* the other states share what is left, as gelos_gen_durations
         * shares a label's frames; a ramp that would leave them less than
         * a frame each is cut to fit, in proportion */
        for (s = 0; s < ns; s++) {
            if (on[s]) {
                fixed += dur[s];
            } else {
                mean[n_rest] = g->dur_mean[l * ns + s];
                var[n_rest] = g->dur_var[l * ns + s];
                n_rest++;
            }
        }
        if (fixed + n_rest > total) {
            size_t room = total - n_rest, acc = 0, last = 0;
            for (s = 0; s < ns; s++)
                if (on[s]) {
                    size_t v = (size_t)floor((double)dur[s] * (double)room / (double)fixed);
                    dur[s] = v ? v : 1;
                    acc += dur[s];
                    last = s;
                }
            dur[last] += room - acc; /* room >= the ramp's states: acc never passes it */
            fixed = room;
        }
        if (n_rest && gelos_gen_dur_total(mean, var, n_rest, (double)(total - fixed), rest))
            continue; /* cannot happen: total - fixed >= n_rest */
        for (s = 0, k = 0; s < ns; s++)
            g->dur[l * ns + s] = on[s] ? dur[s] : rest[k++];
    }
done:
    gelos_free(dur);
    gelos_free(rest);
    gelos_free(mean);
    gelos_free(var);
    return st;
}

/* ---- synthesis ------------------------------------------------------------------ */

static long find_name(const gelos_neutral_session *s, const char *name)
{
    size_t i;
    for (i = 0; i < s->n_markers; i++)
        if (strcmp(s->names[i], name) == 0)
            return (long)i;
    return -1;
}

static gelos_status take_init(gelos_take *t, const gelos_neutral_session *ns, size_t T, double rate,
                              gelos_coords coords)
{
    size_t i;
    gelos_status st;
    if ((st = gelos_take_alloc(t, T, ns->n_markers, 1)))
        return st;
    t->rate = rate;
    t->coords = coords;
    if ((st = gelos_take_set_str(&t->name, "generated")) ||
        (st = gelos_take_set_str(&t->session, ns->id)))
        return st;
    for (i = 0; i < ns->n_markers; i++)
        if ((st = gelos_take_set_marker_name(t, i, ns->names[i])))
            return st;
    return GELOS_OK;
}

gelos_status gelos_laugh_synthesize(const gelos_laugh_models *m, const gelos_gen *face,
                                    const gelos_gen *head, const char *session,
                                    const gelos_blink *b, size_t nb, gelos_take *world,
                                    gelos_take *head_frame, gelos_diag *d)
{
    const gelos_neutral_session *ns = gelos_neutral_file_session(&m->neutral, session);
    size_t T, f, i, k, nm, kf, kh;
    double *hf = NULL, x6[6], pc[16];
    gelos_status st = GELOS_OK;

    memset(world, 0, sizeof *world);
    if (head_frame)
        memset(head_frame, 0, sizeof *head_frame);
    if (!ns)
        return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, "", 0, 0, -1,
                              "no session \"%s\" in the neutral file", session ? session : "");
    T = face->n_frames;
    if (head->n_frames != T || !face->n_streams || !head->n_streams ||
        face->streams[0].n_seq != T || head->streams[0].n_seq != T || !face->streams[0].par ||
        !head->streams[0].par)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "the face has %zu frames, the head %zu", face->n_frames,
                              head->n_frames);
    nm = ns->n_markers;
    kf = face->streams[0].vector_length;
    kh = head->streams[0].vector_length;
    if (kf > m->pca_face.n_comp || kh > m->pca_head.n_comp || kf > 16 || kh > 6)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "more generated components than the PCA models have");
    if (nb && !m->has_blinks)
        return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, "", 0, 0, -1,
                              "blinks asked for, but the corpus has no blink model");
    if ((st = take_init(world, ns, T, m->face.rate, GELOS_COORDS_LAB)))
        goto fail;
    if (!(hf = gelos_mallocarray(T, nm * 3 * sizeof *hf))) {
        st = GELOS_ERR_NOMEM;
        goto fail;
    }
    /* the face in the head frame: inverse PCA + the neutral face */
    for (f = 0; f < T; f++) {
        double *x = hf + f * nm * 3;
        gelos_pca_model_reconstruct(&m->pca_face, face->streams[0].par + f * kf, kf, x);
        for (i = 0; i < nm * 3; i++)
            x[i] += ns->face[i];
    }
    if (nb) {
        long ul = find_name(ns, "EyelidUpperL"), ll = find_name(ns, "EyelidLowerL");
        long ur = find_name(ns, "EyelidUpperR"), lr = find_name(ns, "EyelidLowerR");
        if ((ul < 0 || ll < 0) && (ur < 0 || lr < 0)) {
            st = gelos_diag_set(d, GELOS_ERR_NOT_FOUND, "", 0, 0, -1,
                                "blinks asked for, but the face has no eyelid markers "
                                "(EyelidUpperL/EyelidLowerL, EyelidUpperR/EyelidLowerR)");
            goto fail;
        }
        if (ul >= 0 && ll >= 0)
            gelos_blink_apply(&m->blinks, b, nb, hf + ul * 3, hf + ll * 3, T, nm * 3);
        if (ur >= 0 && lr >= 0)
            gelos_blink_apply(&m->blinks, b, nb, hf + ur * 3, hf + lr * 3, T, nm * 3);
    }
    if (head_frame) {
        if ((st = take_init(head_frame, ns, T, m->face.rate, GELOS_COORDS_HEAD)))
            goto fail;
    }
    for (f = 0; f < T; f++) {
        double e[3], q[4], pos[3];
        for (k = 0; k < kh; k++)
            pc[k] = head->streams[0].par[f * kh + k];
        pc[0] *= m->head_sign;
        gelos_pca_model_reconstruct(&m->pca_head, pc, kh, x6);
        for (k = 0; k < 3; k++) {
            pos[k] = x6[k] + ns->head_pos[k];
            e[k] = x6[3 + k] / ns->head_rotation_scale;
        }
        gelos_euler_to_quat(e, q);
        gelos_take_set_head(world, f, q, pos);
        if (head_frame)
            gelos_take_set_head(head_frame, f, q, pos);
        for (i = 0; i < nm; i++) {
            const double *p = hf + (f * nm + i) * 3;
            double r[3];
            gelos_quat_rotate(world->head_quat + f * 4, p, r);
            for (k = 0; k < 3; k++)
                r[k] += world->head_pos[f * 3 + k];
            gelos_take_set_sample(world, f, i, r, 0);
            if (head_frame)
                gelos_take_set_sample(head_frame, f, i, p, 0);
        }
    }
    gelos_free(hf);
    return GELOS_OK;
fail:
    if (st == GELOS_ERR_NOMEM)
        gelos_diag_set(d, st, "", 0, 0, -1, "out of memory");
    gelos_free(hf);
    gelos_take_free(world);
    if (head_frame)
        gelos_take_free(head_frame);
    return st;
}

/* ---- the whole ------------------------------------------------------------------ */

void gelos_laugh_opts_default(gelos_laugh_opts *o)
{
    memset(o, 0, sizeof *o);
    o->speed = 1.0;
    o->blinks = 1;
    o->use_gv = 1;
    o->seed = 1;
}

void gelos_laugh_init(gelos_laugh *g)
{
    memset(g, 0, sizeof *g);
    gelos_htk_lab_init(&g->face_lab);
    gelos_htk_lab_init(&g->head_lab);
    gelos_gen_init(&g->face);
    gelos_gen_init(&g->head);
}

void gelos_laugh_free(gelos_laugh *g)
{
    if (!g)
        return;
    gelos_htk_lab_free(&g->face_lab);
    gelos_htk_lab_free(&g->head_lab);
    gelos_gen_free(&g->face);
    gelos_gen_free(&g->head);
    gelos_free(g->blinks);
    gelos_take_free(&g->take);
    gelos_take_free(&g->head_take);
    gelos_laugh_init(g);
}

gelos_status gelos_laugh_generate(const gelos_laugh_models *m, const char *seq,
                                  const gelos_laugh_opts *o, gelos_laugh *out, gelos_diag *d)
{
    gelos_laugh_opts def;
    gelos_gen_opts fo, ho;
    int *cls = NULL;
    size_t n_cls, *frames = NULL, l;
    gelos_status st;

    gelos_laugh_init(out);
    if (!o) {
        gelos_laugh_opts_default(&def);
        o = &def;
    }
    if (o->blinks && !m->has_blinks)
        return gelos_diag_set(d, GELOS_ERR_NOT_FOUND, "", 0, 0, -1,
                              "blinks asked for, but the corpus has no models/blinks.json (run "
                              "'gelos blinks', or generate with blinks off)");
    if (o->blinks && fabs(m->blinks.rate - m->face.rate) > 1e-9 * m->face.rate)
        return gelos_diag_set(d, GELOS_ERR_INVALID, "", 0, 0, -1,
                              "the blink model runs at %g frames/s, the voices at %g",
                              m->blinks.rate, m->face.rate);
    if ((st = gelos_laugh_face_parse(seq, &cls, &n_cls, d)) ||
        (st = gelos_laugh_face_labels(cls, n_cls, o->face_times, &out->face_lab, d)))
        goto fail;
    gelos_gen_opts_default(&fo);
    fo.use_gv = o->use_gv;
    if (o->face_times) {
        fo.label_times = 1;
    } else if (o->duration_s > 0) {
        double t = floor(o->duration_s * m->face.rate + 0.5);
        if (t < 1) {
            st = gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1,
                                "a total of %g s is less than one frame", o->duration_s);
            goto fail;
        }
        fo.total_frames = (size_t)t;
    } else {
        fo.speed = o->speed;
    }
    if ((st = gelos_generate(&m->face, &out->face_lab, &fo, &out->face, d))) {
        gelos_diag_prefix(d, "face: ");
        goto fail;
    }
    if (!(frames = gelos_mallocarray(n_cls, sizeof *frames))) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto fail;
    }
    for (l = 0; l < n_cls; l++)
        frames[l] = gelos_gen_label_frames(&out->face, l);
    /* the face labels get the times they were generated with */
    {
        size_t at = 0;
        for (l = 0; l < n_cls; l++) {
            out->face_lab.segs[l].start = to_htk(at, m->face.rate);
            at += frames[l];
            out->face_lab.segs[l].end = to_htk(at, m->face.rate);
        }
    }
    if ((st = gelos_laugh_head_labels(&m->head, cls, frames, n_cls, o->n_osc, o->head,
                                      &out->head_lab, d))) {
        gelos_diag_prefix(d, "head: ");
        goto fail;
    }
    gelos_gen_opts_default(&ho);
    ho.use_gv = o->use_gv;
    ho.label_times = 1;
    if ((st = gelos_gen_states(&m->head, &out->head_lab, &ho, &out->head, d)) ||
        (st = gelos_gen_durations(&m->head, &out->head_lab, &ho, &out->head, d)) ||
        (st = gelos_laugh_head_ramps(&out->head_lab, &out->head, d)) ||
        (st = gelos_laugh_head_warp(&out->head_lab, &out->head, d)) ||
        (st = gelos_gen_frames(&ho, &out->head, d)) ||
        (st = gelos_gen_params(&ho, &out->head, d))) {
        gelos_diag_prefix(d, "head: ");
        goto fail;
    }
    if (o->blinks && (st = gelos_blink_plan(&m->blinks, out->face.n_frames, o->seed, &out->blinks,
                                            &out->n_blinks))) {
        gelos_diag_set(d, st, "", 0, 0, -1, "blinks");
        goto fail;
    }
    if ((st = gelos_laugh_synthesize(m, &out->face, &out->head, o->session, out->blinks,
                                     out->n_blinks, &out->take,
                                     o->head_frame ? &out->head_take : NULL, d)))
        goto fail;
    gelos_free(cls);
    gelos_free(frames);
    return GELOS_OK;
fail:
    gelos_free(cls);
    gelos_free(frames);
    gelos_laugh_free(out);
    return st;
}
