/* gelos generate: laughter from a trained corpus (face markers, head
 * motion, blinks as C3D or Motive CSV), or parameter trajectories from a
 * voice and full-context labels, as /usr/bin/hts_engine generates them
 * (-od, -om, -of, -ol). */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_c3d.h"
#include "gelos_generate.h"
#include "gelos_json.h"
#include "gelos_laugh.h"
#include "gelos_motive.h"
#include "gelos_text.h"

const cli_cmd cli_cmd_generate = {
    "generate",
    "generate MODELS --face A-B-A [options] -o OUT.c3d|OUT.csv\n"
    "       gelos generate --voice V.htsvoice [options] LABELS.lab",
    "generate a laugh from a trained corpus, or stream parameters from a voice as hts_engine does",
    "With MODELS (a corpus folder after 'gelos pipeline': models/, segment/pca_*.txt,\n"
    "clean/neutral.json), generates the face sequence given by --face (classes A, B, C):\n"
    "face durations from the face model (or --duration, --speed as hts_engine -r, or\n"
    "--label-times FILE with 'start end class' lines), head oscillation units inside\n"
    "every B (--oscillations N each, or --head LABELS: a label file of neutral/osc or\n"
    "full-context head labels), their lengths the head model's means from the B's onset\n"
    "(reaching at most 0.15 s past either end of B before they are squeezed),\n"
    "MLPG, inverse PCA, the neutral face added back, blinks drawn from\n"
    "models/blinks.json with --seed, the face carried by the head into the lab frame.\n"
    "Writes OUT.c3d or OUT.csv (Motive), OUT.json (labels, state durations, blinks, seed)\n"
    "and, with --head-frame-out, the face in the head frame. 'gelos generate MODELS\n"
    "--help' lists these options. Nothing is written when generation fails.\n\n"
    "With --voice: reads a voice (.htsvoice, hts_engine API 1.10) and a label file (one "
    "full-context\n"
    "label a line, optionally 'start end label' in 100 ns) and generates as hts_engine\n"
    "1.10 does: the decision trees give each label's state pdfs, the durations are the\n"
    "rounded means (or, with --speed or --frames, the maximum-likelihood durations for\n"
    "that total; with --label-times, for each label's own length, as hts_engine -vp),\n"
    "then MLPG per stream over its frames (MSD streams: the voiced ones) with global\n"
    "variance where the voice has it, unless --gv off. --durations-out writes\n"
    "'start end label' per label like hts_engine -od; --stream-out N:FILE writes stream\n"
    "N as native float32 frames like -om/-of/-ol, unvoiced MSD frames as -1e10.\n"
    "--label-times takes precedence over --speed and --frames. Nothing is written when\n"
    "generation fails.",
    cmd_generate,
};

#define MAX_STREAM_OUT 16

typedef struct stream_out {
    size_t stream;
    const char *path;
} stream_out;

/* --stream-out may be given several times, which cli_parse does not keep:
 * take those out of argv first. */
static int take_stream_outs(int argc, char **argv, char **rest, int *n_rest, stream_out *outs,
                            size_t *n_outs)
{
    int i;
    *n_rest = 0;
    *n_outs = 0;
    for (i = 0; i < argc; i++) {
        const char *a = argv[i], *val = NULL, *colon;
        unsigned long idx;
        if (i > 0 && strcmp(a, "--stream-out") == 0) {
            if (i + 1 >= argc)
                return cli_usage_error(&cli_cmd_generate, "option '--stream-out' needs N:FILE");
            val = argv[++i];
        } else if (i > 0 && strncmp(a, "--stream-out=", 13) == 0) {
            val = a + 13;
        } else {
            rest[(*n_rest)++] = argv[i];
            continue;
        }
        colon = strchr(val, ':');
        if (!colon || colon == val || !colon[1] ||
            gelos_span_to_ulong(gelos_span_make(val, (size_t)(colon - val)), &idx, 1000000))
            return cli_usage_error(&cli_cmd_generate,
                                   "--stream-out: expected N:FILE (a stream index, a colon, a "
                                   "path), found '%s'",
                                   val);
        if (*n_outs >= MAX_STREAM_OUT)
            return cli_usage_error(&cli_cmd_generate, "--stream-out given more than %d times",
                                   MAX_STREAM_OUT);
        outs[*n_outs].stream = (size_t)idx;
        outs[*n_outs].path = colon + 1;
        (*n_outs)++;
    }
    rest[*n_rest] = NULL;
    return 0;
}

static int generate_and_write(const char *voice_path, const char *lab_path, const gelos_gen_opts *o,
                              const char *dur_out, const stream_out *outs, size_t n_outs)
{
    gelos_voice v;
    gelos_htk_lab lab;
    gelos_gen g;
    gelos_diag d;
    gelos_status st;
    size_t i, s;
    int rc = CLI_FAILED;
    gelos_voice_init(&v);
    gelos_htk_lab_init(&lab);
    gelos_gen_init(&g);
    gelos_diag_init(&d);
    if ((st = gelos_htsvoice_read_path(voice_path, &v, &d)))
        goto fail;
    for (i = 0; i < n_outs; i++)
        if (outs[i].stream >= v.n_streams) {
            st = gelos_diag_set(&d, GELOS_ERR_RANGE, voice_path, 0, 0, -1,
                                "--stream-out %zu: the voice has streams 0 to %zu", outs[i].stream,
                                v.n_streams - 1);
            goto fail;
        }
    if ((st = gelos_htk_lab_read_path(lab_path, &lab, &d)))
        goto fail;
    if ((st = gelos_generate(&v, &lab, o, &g, &d))) {
        if (!d.path[0])
            gelos_diag_prefix(&d, "%s: ", lab_path);
        goto fail;
    }
    if (dur_out && (st = gelos_gen_write_durations_path(dur_out, &v, &lab, &g, &d)))
        goto fail;
    for (i = 0; i < n_outs; i++)
        if ((st = gelos_gen_write_stream_path(outs[i].path, &g, outs[i].stream, &d)))
            goto fail;
    cli_print_warnings("generate", &d);
    printf("generate: %zu labels, %zu frames (%.2f s at %g frames/s)\n", g.n_labels, g.n_frames,
           v.rate > 0 ? (double)g.n_frames / v.rate : 0.0, v.rate);
    for (s = 0; s < g.n_streams; s++) {
        const gelos_gen_stream *gs = &g.streams[s];
        printf("  stream %zu %-8s %3zu dimensions, %zu frames%s%s\n", s, v.streams[s].name,
               gs->vector_length, gs->n_seq, gs->is_msd ? " voiced" : "", gs->use_gv ? ", GV" : "");
    }
    rc = CLI_OK;
    goto done;
fail:
    cli_report("generate", st, &d);
done:
    gelos_gen_free(&g);
    gelos_htk_lab_free(&lab);
    gelos_voice_free(&v);
    return rc;
}

/* ---- a laugh from a corpus ------------------------------------------------------ */

/* OUT with its extension replaced by .json (fresh; gelos_free). */
static char *summary_path(const char *out)
{
    const char *slash = strrchr(out, '/'), *dot = strrchr(out, '.');
    size_t stem = dot && (!slash || dot > slash) ? (size_t)(dot - out) : strlen(out);
    return gelos_asprintf("%.*s.json", (int)stem, out);
}

static int ends_with(const char *s, const char *ext)
{
    size_t n = strlen(s), m = strlen(ext);
    return n > m && gelos_span_ieq(gelos_span_make(s + n - m, m), ext);
}

static void json_labels(gelos_json *j, const char *key, const gelos_htk_lab *lab,
                        const gelos_gen *g)
{
    size_t l, s, at = 0;
    gelos_json_begin_array(j, key);
    for (l = 0; l < lab->n; l++) {
        size_t n = gelos_gen_label_frames(g, l);
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "label", lab->segs[l].label);
        gelos_json_int(j, "start_frame", (long long)at);
        gelos_json_int(j, "end_frame", (long long)(at + n));
        gelos_json_begin_array(j, "state_frames");
        for (s = 0; s < g->n_states; s++)
            gelos_json_int(j, NULL, (long long)g->dur[l * g->n_states + s]);
        gelos_json_end_array(j);
        gelos_json_end_object(j);
        at += n;
    }
    gelos_json_end_array(j);
}

static gelos_status write_summary(const char *path, const char *models, const char *face,
                                  const gelos_laugh_opts *o, const gelos_laugh_models *m,
                                  const gelos_laugh *g, const char *out, const char *head_out,
                                  gelos_diag *d)
{
    gelos_afile *af;
    gelos_json j;
    size_t i, run = 0;
    gelos_status st = gelos_afile_open(&af, path, d);
    if (st)
        return st;
    gelos_json_init(&j, gelos_afile_stream(af), 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "generator", "gelos " GELOS_VERSION_STRING);
    gelos_json_str(&j, "stage", "generate");
    gelos_json_str(&j, "models", models);
    gelos_json_str(&j, "face", face);
    gelos_json_str(&j, "session", g->take.session);
    gelos_json_int(&j, "seed", (long long)o->seed);
    gelos_json_bool(&j, "gv", o->use_gv);
    gelos_json_bool(&j, "blinks_on", o->blinks);
    gelos_json_num(&j, "rate", m->face.rate);
    gelos_json_int(&j, "frames", (long long)g->face.n_frames);
    gelos_json_num(&j, "duration_s", (double)g->face.n_frames / m->face.rate);
    gelos_json_int(&j, "head_sign", m->head_sign);
    gelos_json_begin_array(&j, "oscillations");
    for (i = 0; i < g->head_lab.n; i++) {
        int osc = strstr(g->head_lab.segs[i].label, "-osc+") != NULL;
        if (osc)
            run++;
        if (run && (!osc || i + 1 == g->head_lab.n)) {
            gelos_json_int(&j, NULL, (long long)run);
            run = 0;
        }
    }
    gelos_json_end_array(&j);
    json_labels(&j, "face_labels", &g->face_lab, &g->face);
    json_labels(&j, "head_labels", &g->head_lab, &g->head);
    gelos_json_begin_array(&j, "blinks");
    for (i = 0; i < g->n_blinks; i++) {
        gelos_json_begin_object(&j, NULL);
        gelos_json_int(&j, "start_frame", (long long)g->blinks[i].start);
        gelos_json_int(&j, "frames", (long long)g->blinks[i].len);
        gelos_json_end_object(&j);
    }
    gelos_json_end_array(&j);
    gelos_json_str(&j, "output", out);
    gelos_json_str(&j, "head_frame_output", head_out);
    gelos_json_end_object(&j);
    return gelos_json_commit(&j, af, path, "the generation summary", d);
}

static gelos_status write_take(const char *path, const gelos_take *t, gelos_diag *d)
{
    if (ends_with(path, ".csv"))
        return gelos_motive_write_take_path(path, t, NULL, d);
    return gelos_c3d_write_take_path(path, t, d);
}

/* The laugh options of generate_laugh's opts (the order it lists them in)
 * into o, with the output files checked: *out and *head_out (NULL when
 * not asked for). Returns 0, or CLI_USAGE with the reason said. */
static int laugh_opts(const cli_opt *opts, gelos_laugh_opts *o, const char **out,
                      const char **head_out)
{
    int n_excl;
    if (!cli_get(opts, "face"))
        return cli_usage_error(&cli_cmd_generate, "--face is needed, e.g. --face A-B-A");
    if (!(*out = cli_get(opts, "output")))
        return cli_usage_error(&cli_cmd_generate, "-o OUT.c3d or -o OUT.csv is needed");
    *head_out = cli_get(opts, "head-frame-out");
    if (!ends_with(*out, ".c3d") && !ends_with(*out, ".csv"))
        return cli_usage_error(&cli_cmd_generate, "-o: expected a .c3d or .csv file, found '%s'",
                               *out);
    if (*head_out && !ends_with(*head_out, ".c3d") && !ends_with(*head_out, ".csv"))
        return cli_usage_error(&cli_cmd_generate,
                               "--head-frame-out: expected a .c3d or .csv file, found '%s'",
                               *head_out);
    gelos_laugh_opts_default(o);
    n_excl = (cli_get(opts, "duration") != NULL) + (cli_get(opts, "label-times") != NULL) +
             cli_given(opts, "speed");
    if (n_excl > 1)
        return cli_usage_error(&cli_cmd_generate,
                               "give one of --duration, --label-times and --speed");
    if (cli_given(opts, "oscillations") && cli_get(opts, "head"))
        return cli_usage_error(&cli_cmd_generate, "give --oscillations or --head, not both");
    if (cli_get_laugh_opts(&cli_cmd_generate, opts, o))
        return CLI_USAGE;
    o->session = cli_given(opts, "session") ? cli_get(opts, "session") : NULL;
    o->head_frame = *head_out != NULL;
    return 0;
}

/* What was generated and the files written. */
static void print_laugh(const char *face, const gelos_laugh *g, const gelos_laugh_models *m,
                        const char *out, const char *json, const char *head_out)
{
    char secs[32];
    size_t i, n_osc = 0;
    for (i = 0; i < g->head_lab.n; i++)
        n_osc += strstr(g->head_lab.segs[i].label, "-osc+") != NULL;
    gelos_fmt_double_g(secs, sizeof secs, (double)g->face.n_frames / m->face.rate, 6);
    printf("generate: %s, %zu frames (%s s), %zu face labels, %zu head units (%zu "
           "oscillations), %zu blinks\n",
           face, g->face.n_frames, secs, g->face_lab.n, g->head_lab.n, n_osc, g->n_blinks);
    printf("  %s\n  %s\n", out, json);
    if (head_out)
        printf("  %s (head frame)\n", head_out);
}

static int generate_laugh(int argc, char **argv)
{
    cli_opt opts[] = {
        {"face", 0, "SEQ", "face sequence of classes A, B, C, e.g. A-B-A", NULL, NULL, 0},
        {"oscillations", 0, "N", "head oscillations in every laugh (B); 0: from the model", "0",
         NULL, 0},
        {"head", 0, "LABELS", "head labels (neutral/osc or full-context) instead", NULL, NULL, 0},
        {"duration", 0, "SECONDS", "total length (maximum-likelihood durations)", NULL, NULL, 0},
        {"label-times", 0, "FILE", "face label times: 'start end class' (100 ns) per label", NULL,
         NULL, 0},
        {"speed", 0, "F", "speed factor, as hts_engine -r", "1.0", NULL, 0},
        {"blinks", 0, "on|off", "eye blinks from models/blinks.json", "on", NULL, 0},
        {"gv", 0, "on|off", "global variance", "on", NULL, 0},
        {"seed", 0, "N", "seed of the blink draw", "1", NULL, 0},
        {"session", 0, "NAME", "the neutral face of this session", "the first", NULL, 0},
        {"head-frame-out", 0, "FILE", "also write the face in the head frame (.c3d or .csv)", NULL,
         NULL, 0},
        {"output", 'o', "OUT", "OUT.c3d or OUT.csv; OUT.json beside it", NULL, NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[1], *out = NULL, *head_out = NULL;
    char *json = NULL;
    int n_pos, r, rc = CLI_FAILED;
    gelos_laugh_opts o;
    gelos_laugh_models m;
    gelos_laugh g;
    gelos_htk_lab times, head;
    gelos_diag d;
    gelos_status st = GELOS_OK;
    int wrote_out = 0, wrote_head = 0;

    r = cli_parse(&cli_cmd_generate, opts, argc, argv, pos, 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos != 1)
        return cli_usage_error(&cli_cmd_generate, "exactly one MODELS folder is needed");
    if ((r = laugh_opts(opts, &o, &out, &head_out)) != 0)
        return r;

    gelos_diag_init(&d);
    gelos_laugh_models_init(&m);
    gelos_laugh_init(&g);
    gelos_htk_lab_init(&times);
    gelos_htk_lab_init(&head);
    if (!(json = summary_path(out))) {
        st = gelos_diag_set(&d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        goto fail;
    }
    if (cli_get(opts, "label-times")) {
        if ((st = gelos_htk_lab_read_path(cli_get(opts, "label-times"), &times, &d)))
            goto fail;
        o.face_times = &times;
    }
    if (cli_get(opts, "head")) {
        if ((st = gelos_htk_lab_read_path(cli_get(opts, "head"), &head, &d)))
            goto fail;
        o.head = &head;
    }
    if ((st = gelos_laugh_models_load(pos[0], &m, &d)))
        goto fail;
    if ((st = gelos_laugh_generate(&m, cli_get(opts, "face"), &o, &g, &d))) {
        if (!d.path[0] && o.face_times && strstr(d.message, "label times"))
            gelos_diag_prefix(&d, "%s: ", cli_get(opts, "label-times"));
        else if (!d.path[0] && o.head && strncmp(d.message, "head: ", 6) == 0)
            gelos_diag_prefix(&d, "%s: ", cli_get(opts, "head"));
        goto fail;
    }
    if ((st = write_take(out, &g.take, &d)))
        goto fail;
    wrote_out = 1;
    if (head_out) {
        if ((st = write_take(head_out, &g.head_take, &d)))
            goto fail;
        wrote_head = 1;
    }
    if ((st = write_summary(json, pos[0], cli_get(opts, "face"), &o, &m, &g, out, head_out, &d)))
        goto fail;
    cli_print_warnings("generate", &d);
    print_laugh(cli_get(opts, "face"), &g, &m, out, json, head_out);
    rc = CLI_OK;
    goto done;
fail:
    if (wrote_out)
        remove(out);
    if (wrote_head)
        remove(head_out);
    cli_report("generate", st, &d);
done:
    gelos_free(json);
    gelos_laugh_free(&g);
    gelos_laugh_models_free(&m);
    gelos_htk_lab_free(&times);
    gelos_htk_lab_free(&head);
    return rc;
}

int cmd_generate(int argc, char **argv)
{
    cli_opt opts[] = {
        {"voice", 0, "V.htsvoice", "the voice (hts_engine API 1.10)", NULL, NULL, 0},
        {"durations-out", 0, "FILE", "write 'start end label' per label (100 ns), as -od", NULL,
         NULL, 0},
        {"stream-out", 0, "N:FILE", "write stream N as float32 frames, as -om/-of (repeatable)",
         NULL, NULL, 0},
        {"gv", 0, "on|off", "global variance where the voice has it", "on", NULL, 0},
        {"label-times", 0, NULL, "place each label's states in its own times, as -vp", NULL, NULL,
         0},
        {"speed", 0, "F", "speaking-rate factor, as -r", "1.0", NULL, 0},
        {"frames", 0, "N", "total length in frames (maximum-likelihood durations)", NULL, NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    char *rest[256];
    stream_out outs[MAX_STREAM_OUT];
    size_t n_outs;
    const char *pos[1];
    int n_rest, n_pos, r;
    gelos_gen_opts o;
    int i, voice = 0, face = 0;
    /* two forms: a voice and labels (as hts_engine), or a corpus and a face sequence */
    for (i = 1; i < argc; i++) {
        voice |= strcmp(argv[i], "--voice") == 0 || strncmp(argv[i], "--voice=", 8) == 0;
        face |= strcmp(argv[i], "--face") == 0 || strncmp(argv[i], "--face=", 7) == 0;
    }
    if (!voice && (face || (argc > 1 && argv[1][0] != '-')))
        return generate_laugh(argc, argv);
    if (argc >= (int)(sizeof rest / sizeof *rest))
        return cli_usage_error(&cli_cmd_generate, "too many arguments");
    if ((r = take_stream_outs(argc, argv, rest, &n_rest, outs, &n_outs)))
        return r;
    r = cli_parse(&cli_cmd_generate, opts, n_rest, rest, pos, 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos != 1)
        return cli_usage_error(&cli_cmd_generate, "exactly one LABELS file is needed");
    if (!cli_get(opts, "voice"))
        return cli_usage_error(&cli_cmd_generate, "--voice is needed");
    gelos_gen_opts_default(&o);
    if (cli_get_onoff(&cli_cmd_generate, opts, "gv", &o.use_gv))
        return CLI_USAGE;
    o.label_times = cli_flag(opts, "label-times");
    if (cli_get_double(&cli_cmd_generate, opts, "speed", 0.01, 100, &o.speed))
        return CLI_USAGE;
    if (cli_get(opts, "frames")) {
        unsigned long long n;
        if (cli_get_u64(&cli_cmd_generate, opts, "frames", &n))
            return CLI_USAGE;
        if (n == 0)
            return cli_usage_error(&cli_cmd_generate, "--frames: expected at least 1");
        o.total_frames = (size_t)n;
    }
    return generate_and_write(cli_get(opts, "voice"), pos[0], &o, cli_get(opts, "durations-out"),
                              outs, n_outs);
}
