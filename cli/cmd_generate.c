/* gelos generate: parameter trajectories from a voice and full-context
 * labels, as /usr/bin/hts_engine generates them (-od, -om, -of, -ol). */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_generate.h"
#include "gelos_text.h"

const cli_cmd cli_cmd_generate = {
    "generate",
    "generate --voice V.htsvoice [options] LABELS.lab",
    "generate state durations and stream parameters from a voice, as hts_engine does",
    "Reads a voice (.htsvoice, hts_engine API 1.10) and a label file (one full-context\n"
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
    const char *pos[1], *gv;
    int n_rest, n_pos, r;
    gelos_gen_opts o;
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
    gv = cli_get(opts, "gv");
    if (strcmp(gv, "on") != 0 && strcmp(gv, "off") != 0)
        return cli_usage_error(&cli_cmd_generate, "--gv: expected on or off, found '%s'", gv);
    o.use_gv = strcmp(gv, "on") == 0;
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
