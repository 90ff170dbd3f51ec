/* gelos review: the review pictures and their index, alone. */
#include <stdio.h>

#include "cli.h"
#include "cli_render.h"
#include "gelos_annotate.h"

const cli_cmd cli_cmd_review = {
    "review",
    "review [options] CORPUS",
    "draw a review picture per take and an index sorted by need of review",
    "Writes CORPUS/review/<utt>.png (face PC1/PC2 over time on class bands, head\n"
    "PC1/PC2 with oscillation boundaries, filled and flagged frames marked) and\n"
    "CORPUS/review/index.html, the takes needing a look first. Labels are those\n"
    "'gelos annotate' would use (corrections first). With --videos, each take's\n"
    "face is rendered into CORPUS/review/<utt>.mp4 (gelos render; H.264 with the\n"
    "take's audio, a Motion-JPEG .avi when ffmpeg is not on PATH) and the index\n"
    "plays it beside the take's labels.",
    cmd_review,
};

int cmd_review(int argc, char **argv)
{
    cli_opt opts[] = {
        {"face-labels", 0, "DIR", "face labels DIR/<utt>.face.lab (default CORPUS/segment/labels)",
         NULL, NULL, 0},
        {"take", 0, "UTT", "draw this take only (no index)", NULL, NULL, 0},
        {"videos", 0, NULL, "render each take's video into the page", NULL, NULL, 0},
        {"fps", 0, "N", "frames per second of the videos", "25", NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[1];
    int n_pos, r;
    gelos_annotate_opts o;
    r = cli_parse(&cli_cmd_review, opts, argc, argv, pos, 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos != 1)
        return cli_usage_error(&cli_cmd_review, "expected one CORPUS folder");
    gelos_annotate_opts_default(&o);
    o.face_labels_dir = cli_get(opts, "face-labels");
    o.only = cli_get(opts, "take");
    o.write_hts = 0;
    o.exports = 0;
    if (cli_flag(opts, "videos")) {
        double fps = 25;
        if (cli_get_double(&cli_cmd_review, opts, "fps", 1, 240, &fps))
            return CLI_USAGE;
        o.video_ext = cli_render_review_ext();
        if ((r = cli_run_annotate("review", pos[0], &o, 0, 0)) != CLI_OK)
            return r;
        return cli_render_review_videos("review", pos[0], o.only, fps, o.video_ext);
    }
    return cli_run_annotate("review", pos[0], &o, 0, 0);
}
