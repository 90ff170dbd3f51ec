/* gelos render: a take's face (or several side by side) as a video a
 * browser plays, or as one picture. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "cli_render.h"
#include "gelos_c3d.h"
#include "gelos_guard.h"
#include "gelos_laugh.h"

const cli_cmd cli_cmd_render = {
    "render",
    "render [options] TAKE.c3d -o OUT.mp4|OUT.webm|OUT.avi|OUT.png\n"
    "       gelos render --side-by-side [options] A.c3d B.c3d ... -o OUT.mp4\n"
    "       gelos render --generated CORPUS --face A-B-A [options] [TAKE.c3d ...] -o OUT.mp4",
    "draw a take's face as a shaded surface, front and profile, into a video or a picture",
    "Each frame shows a surface over the face markers (a Delaunay triangulation of\n"
    "the neutral face seen from the front, lit from the upper left), seen from the\n"
    "front and from the subject's left, with the head's motion, the time, the\n"
    "head pose and, when known, the class (A/B/C), the head oscillation and the\n"
    "blinks of the frame, over a timeline of the take. A take of CORPUS/clean/\n"
    "holds deltas from its session's neutral face: the neutral face of\n"
    "CORPUS/clean/neutral.json is added back. Classes come from --labels or\n"
    "CORPUS/segment/labels/<utt>.face.lab, oscillations from --head-labels or\n"
    "CORPUS/hts/head/labels/mono/<utt>.lab, blinks from the eyelid markers.\n"
    "\n"
    "OUT.mp4 (H.264, with the take's WAV as AAC) and OUT.webm (VP9, Opus) are\n"
    "written by ffmpeg (Debian ffmpeg), found on PATH; without it an .mp4 is\n"
    "written as a Motion-JPEG .avi through OpenCV instead, and said so. The\n"
    "100 fps capture is resampled to --fps: a take of T frames gives\n"
    "round(T * fps / 100) video frames. OUT.png is the moment --at seconds.\n"
    "With --side-by-side, the takes (same marker set, e.g. an original and a\n"
    "generated laugh) play in columns with their titles; a shorter take holds\n"
    "its last frame; the audio is the first take's. With --generated CORPUS, a laugh\n"
    "is generated from CORPUS's trained models as 'gelos generate' makes it (--face,\n"
    "--oscillations, --duration, --speed, --blinks, --seed) and drawn, after the\n"
    "TAKEs given, if any, side by side.",
    cmd_render,
};

#define MAX_TAKES 16

static int parse_style(const char *s, gelos_face_style *st)
{
    st->surface = st->wireframe = st->points = 0;
    while (*s) {
        size_t n = strcspn(s, ",+");
        if (n == 7 && strncmp(s, "surface", 7) == 0)
            st->surface = 1;
        else if (n == 9 && strncmp(s, "wireframe", 9) == 0)
            st->wireframe = 1;
        else if (n == 6 && strncmp(s, "points", 6) == 0)
            st->points = 1;
        else
            return -1;
        s += n;
        if (*s)
            s++;
    }
    return st->surface || st->wireframe || st->points ? 0 : -1;
}

static int ends_with_png(const char *s)
{
    size_t n = strlen(s);
    return n >= 4 && (strcmp(s + n - 4, ".png") == 0 || strcmp(s + n - 4, ".PNG") == 0);
}

static const char *kind_name(gelos_video_kind k)
{
    switch (k) {
    case GELOS_VIDEO_MP4:
        return "H.264 MP4";
    case GELOS_VIDEO_WEBM:
        return "VP9 WebM";
    case GELOS_VIDEO_AVI:
        return "Motion-JPEG AVI";
    case GELOS_VIDEO_UNKNOWN:
        return "video";
    }
    return "video";
}

typedef struct render_job {
    const char *const *inputs;
    size_t n;
    const char *out;
    const char *titles; /* comma-separated, or NULL */
    cli_render_take_opts take_opts;
    gelos_faces_opts fo;
    int audio;
    double at;
    const char *last_title; /* title of the last take when titles has none for it */
} render_job;

/* Title i of a comma-separated list, into buf. */
static const char *title_of(const char *titles, size_t i, char *buf, size_t size)
{
    const char *s = titles;
    size_t k;
    if (!titles)
        return NULL;
    for (k = 0; k < i && s; k++) {
        s = strchr(s, ',');
        if (s)
            s++;
    }
    if (!s)
        return NULL;
    snprintf(buf, size, "%.*s", (int)strcspn(s, ","), s);
    return buf;
}

/* The j->n takes loaded into takes[] (the caller frees them) and their
 * tracks, titled from j->titles (titles[] holds the text); takes with
 * different marker sets are refused. Returns 0, or -1 with the reason
 * said. */
static int load_takes(render_job *j, cli_render_take *takes, gelos_face_track *tracks,
                      char (*titles)[128])
{
    size_t i;
    for (i = 0; i < j->n; i++) {
        const char *title;
        if (cli_render_take_load("render", j->inputs[i], &j->take_opts, &takes[i]))
            return -1;
        if (i > 0 && takes[i].t.n_markers != takes[0].t.n_markers) {
            fprintf(stderr,
                    "gelos render: %s has %zu markers and %s %zu: side by side needs "
                    "one marker set\n",
                    j->inputs[i], takes[i].t.n_markers, j->inputs[0], takes[0].t.n_markers);
            return -1;
        }
        title = title_of(j->titles, i, titles[i], 128);
        if (!title && i + 1 == j->n)
            title = j->last_title;
        cli_render_track(&takes[i], title, &tracks[i]);
    }
    return 0;
}

/* The file a video goes to: out, or, when out wants ffmpeg and there is
 * none on PATH, out with .avi for its extension (*fallback, which the
 * caller frees). NULL, with the reason said, for a name of no video kind
 * or out of memory. */
static const char *video_path(const char *out, char **fallback)
{
    char *ff;
    if (gelos_video_kind_of(out) == GELOS_VIDEO_UNKNOWN) {
        fprintf(stderr, "gelos render: %s: expected a name ending in .mp4, .webm, .avi or .png\n",
                out);
        return NULL;
    }
    if (gelos_video_kind_of(out) == GELOS_VIDEO_AVI)
        return out;
    ff = gelos_ffmpeg_find();
    if (!ff) {
        size_t n = strlen(out), dot = n;
        while (dot > 0 && out[dot - 1] != '.' && out[dot - 1] != '/')
            dot--;
        *fallback = gelos_asprintf("%.*savi", (int)dot, out);
        if (!*fallback) {
            fprintf(stderr, "gelos render: out of memory\n");
            return NULL;
        }
        fprintf(stderr,
                "gelos render: ffmpeg (Debian ffmpeg) is not on PATH: writing %s "
                "(Motion-JPEG, no audio) instead of %s\n",
                *fallback, out);
        out = *fallback;
    }
    gelos_free(ff);
    return out;
}

/* What the video out holds, from the first of the takes. */
static void print_video(const render_job *j, gelos_faces *f, const char *out,
                        const cli_render_take *first)
{
    printf("render: %s: %zu frames of %d x %d at %g fps (%s%s%s), from %zu frames at %g fps", out,
           gelos_faces_frame_count(f), gelos_faces_width(f), gelos_faces_height(f), j->fo.fps,
           kind_name(gelos_video_kind_of(out)),
           j->fo.audio && gelos_video_kind_of(out) != GELOS_VIDEO_AVI ? ", audio " : "",
           j->fo.audio && gelos_video_kind_of(out) != GELOS_VIDEO_AVI ? j->fo.audio : "",
           first->t.n_frames, first->t.rate);
    if (j->n > 1)
        printf(" and %zu more takes", j->n - 1);
    printf("%s\n", first->neutral_added ? "; the neutral face added back" : "");
}

static int render(render_job *j)
{
    cli_render_take takes[MAX_TAKES];
    gelos_face_track tracks[MAX_TAKES];
    char titles[MAX_TAKES][128];
    gelos_face_mesh mesh;
    gelos_faces *f = NULL;
    gelos_diag d;
    gelos_status st;
    cli_progress prog;
    char *fallback = NULL;
    const char *out = j->out;
    size_t i;
    int r = CLI_FAILED;
    gelos_diag_init(&d);
    memset(&mesh, 0, sizeof mesh);
    for (i = 0; i < j->n; i++)
        cli_render_take_init(&takes[i]);
    if (load_takes(j, takes, tracks, titles) || cli_render_mesh("render", &takes[0], &mesh))
        goto done;
    if (j->audio && takes[0].audio)
        j->fo.audio = takes[0].audio;
    cli_progress_init(&prog);
    j->fo.progress = cli_progress_cb;
    j->fo.progress_ud = &prog;
    if ((st = gelos_faces_new(&f, tracks, j->n, &mesh, &j->fo, &d))) {
        cli_report("render", st, &d);
        goto done;
    }
    if (ends_with_png(out)) {
        if ((st = gelos_faces_write_png(f, out, j->at, &d))) {
            cli_report("render", st, &d);
            goto done;
        }
        printf("render: %s: the moment %.2f s, %d x %d, a surface of %zu triangles\n", out, j->at,
               gelos_faces_width(f), gelos_faces_height(f), mesh.n_tri);
        r = CLI_OK;
        goto done;
    }
    if (!(out = video_path(out, &fallback)))
        goto done;
    st = gelos_faces_write_video(f, out, &d);
    cli_progress_end(&prog);
    if (st) {
        cli_report("render", st, &d);
        goto done;
    }
    print_video(j, f, out, &takes[0]);
    r = CLI_OK;
done:
    gelos_faces_free(f);
    gelos_face_mesh_free(&mesh);
    for (i = 0; i < j->n; i++)
        cli_render_take_free(&takes[i]);
    gelos_free(fallback);
    return r;
}

/* A laugh from CORPUS's models written to `path` (C3D, lab frame). */
static int generate_take(const char *corpus, const char *face, const gelos_laugh_opts *o,
                         const char *path)
{
    gelos_laugh_models m;
    gelos_laugh g;
    gelos_diag d;
    gelos_status st;
    gelos_laugh_models_init(&m);
    gelos_laugh_init(&g);
    gelos_diag_init(&d);
    if (!(st = gelos_laugh_models_load(corpus, &m, &d)) &&
        !(st = gelos_laugh_generate(&m, face, o, &g, &d)))
        st = gelos_c3d_write_take_path(path, &g.take, &d);
    if (st)
        cli_report("render", st, &d);
    gelos_laugh_free(&g);
    gelos_laugh_models_free(&m);
    return st ? CLI_FAILED : CLI_OK;
}

/* j's takes and, after them (in pos[n_pos]), a laugh of face sequence
 * face generated from corpus gen's models, drawn. The laugh goes through
 * a C3D file beside j->out, as any take, removed after (or by a signal). */
static int render_generated(render_job *j, const char **pos, int n_pos, const char *gen,
                            const char *face, const gelos_laugh_opts *lo)
{
    char *gen_path = gelos_asprintf("%s.tmp-%ld-generated.c3d", j->out, (long)getpid());
    char gen_title[160];
    int slot, r;
    if (!gen_path) {
        fprintf(stderr, "gelos render: out of memory\n");
        return CLI_FAILED;
    }
    /* a signal removes it (gelos_guard.h) */
    slot = gelos_cleanup_add(gen_path, 0);
    if ((r = generate_take(gen, face, lo, gen_path)) == CLI_OK) {
        pos[n_pos] = gen_path;
        j->n = (size_t)n_pos + 1;
        j->take_opts.no_labels = 1;
        snprintf(gen_title, sizeof gen_title, "generated %s", face);
        j->last_title = gen_title;
        r = render(j);
    }
    remove(gen_path);
    gelos_cleanup_remove(slot);
    gelos_free(gen_path);
    return r;
}

int cmd_render(int argc, char **argv)
{
    cli_opt opts[] = {
        {"output", 'o', "OUT", "the video (.mp4, .webm, .avi) or picture (.png) to write", NULL,
         NULL, 0},
        {"side-by-side", 0, NULL, "draw every TAKE given, in columns", NULL, NULL, 0},
        {"titles", 0, "A,B,...", "titles of the takes (default: their names)", NULL, NULL, 0},
        {"labels", 'l', "FILE", "face labels of the take (A/B/C): the class is shown", NULL, NULL,
         0},
        {"head-labels", 0, "FILE", "head labels of the take (neutral/osc)", NULL, NULL, 0},
        {"no-labels", 0, NULL, "do not look for the take's labels in its corpus", NULL, NULL, 0},
        {"neutral", 0, "FILE",
         "the neutral faces of a clean take (default: neutral.json beside it)", NULL, NULL, 0},
        {"fps", 0, "N", "frames per second of the video", "25", NULL, 0},
        {"at", 0, "SECONDS", "the moment drawn into OUT.png", "0", NULL, 0},
        {"style", 0, "LIST", "surface, wireframe, points, joined by commas", "surface", NULL, 0},
        {"no-head-motion", 0, NULL, "keep the head still (the face in the head frame)", NULL, NULL,
         0},
        {"no-audio", 0, NULL, "leave the take's WAV out of the video", NULL, NULL, 0},
        {"width", 0, "PIXELS", "width of the picture (default: 800 per take)", NULL, NULL, 0},
        {"height", 0, "PIXELS", "height of the picture", "560", NULL, 0},
        {"generated", 0, "CORPUS", "draw a laugh generated from CORPUS's trained models", NULL,
         NULL, 0},
        {"face", 0, "SEQ", "the generated laugh's face sequence", "A-B-A", NULL, 0},
        {"oscillations", 0, "N", "its head oscillations per laugh; 0: from the model", "0", NULL,
         0},
        {"duration", 0, "SECONDS", "its total length", NULL, NULL, 0},
        {"speed", 0, "F", "its speed factor, as hts_engine -r", "1.0", NULL, 0},
        {"blinks", 0, "on|off", "its eye blinks", "on", NULL, 0},
        {"seed", 0, "N", "seed of its blink draw", "1", NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[MAX_TAKES + 2];
    int n_pos, r;
    double fps = 25, w = 0, h = 0;
    render_job j;
    const char *gen = NULL;
    gelos_laugh_opts lo;
    memset(&j, 0, sizeof j);
    r = cli_parse(&cli_cmd_render, opts, argc, argv, pos, MAX_TAKES + 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    gen = cli_get(opts, "generated");
    if (n_pos < 1 && !gen)
        return cli_usage_error(&cli_cmd_render, "a TAKE.c3d (or --generated CORPUS) is needed");
    if (n_pos > 1 && !gen && !cli_flag(opts, "side-by-side"))
        return cli_usage_error(&cli_cmd_render, "%d takes given: several takes need --side-by-side",
                               n_pos);
    if (n_pos + (gen != NULL) > MAX_TAKES)
        return cli_usage_error(&cli_cmd_render, "at most %d takes side by side", MAX_TAKES);
    gelos_laugh_opts_default(&lo);
    if (gen && cli_get_laugh_opts(&cli_cmd_render, opts, &lo))
        return CLI_USAGE;
    if (!cli_get(opts, "output"))
        return cli_usage_error(&cli_cmd_render, "-o OUT.mp4 is needed");
    gelos_faces_opts_default(&j.fo);
    if (cli_get_double(&cli_cmd_render, opts, "fps", 1, 240, &fps) ||
        cli_get_double(&cli_cmd_render, opts, "width", 64, 8192, &w) ||
        cli_get_double(&cli_cmd_render, opts, "height", 64, 8192, &h) ||
        cli_get_double(&cli_cmd_render, opts, "at", 0, 1e6, &j.at))
        return CLI_USAGE;
    if (cli_get(opts, "style") && parse_style(cli_get(opts, "style"), &j.fo.style))
        return cli_usage_error(&cli_cmd_render,
                               "--style %s: expected surface, wireframe and points, joined by "
                               "commas",
                               cli_get(opts, "style"));
    if (n_pos > 1 && (cli_get(opts, "labels") || cli_get(opts, "head-labels")))
        return cli_usage_error(&cli_cmd_render,
                               "--labels and --head-labels name one take's files; side by side, "
                               "each take's are found in its corpus");
    j.inputs = pos;
    j.n = (size_t)n_pos;
    j.out = cli_get(opts, "output");
    j.titles = cli_get(opts, "titles");
    j.take_opts.labels = cli_get(opts, "labels");
    j.take_opts.head_labels = cli_get(opts, "head-labels");
    j.take_opts.neutral = cli_get(opts, "neutral");
    j.take_opts.no_labels = cli_flag(opts, "no-labels");
    j.fo.fps = fps;
    j.fo.width = (int)w;
    j.fo.height = (int)h;
    j.fo.head_motion = !cli_flag(opts, "no-head-motion");
    j.audio = !cli_flag(opts, "no-audio");
    if (!gen)
        return render(&j);
    return render_generated(&j, pos, n_pos, gen, cli_get(opts, "face"), &lo);
}
