/* gelos export: TextGrid (Praat) and EAF (ELAN) files for annotators. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_annotate.h"

const cli_cmd cli_cmd_export = {
    "export",
    "export [options] CORPUS",
    "write Praat TextGrid and ELAN EAF files of the labels for review",
    "Writes CORPUS/annotations/<utt>.TextGrid and <utt>.eaf with the tiers 'face'\n"
    "(A/B/C), 'head' (neutral/osc) and 'flags' (filled / review stretches), and\n"
    "the take's WAV beside them (linked by the EAF). A file edited since gelos\n"
    "wrote it and not imported yet is left alone. Correct the face and head tiers\n"
    "and bring them back with 'gelos import CORPUS FILE'.",
    cmd_export,
};

int cmd_export(int argc, char **argv)
{
    cli_opt opts[] = {
        {"face-labels", 0, "DIR", "face labels DIR/<utt>.face.lab (default CORPUS/segment/labels)",
         NULL, NULL, 0},
        {"format", 'f', "WHICH", "'textgrid', 'eaf' or 'both'", "both", NULL, 0},
        {"take", 0, "UTT", "export this take only", NULL, NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[1], *fmt;
    int n_pos, r;
    gelos_annotate_opts o;
    r = cli_parse(&cli_cmd_export, opts, argc, argv, pos, 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos != 1)
        return cli_usage_error(&cli_cmd_export, "expected one CORPUS folder");
    gelos_annotate_opts_default(&o);
    o.face_labels_dir = cli_get(opts, "face-labels");
    o.only = cli_get(opts, "take");
    o.write_hts = 0;
    o.review = 0;
    fmt = cli_get(opts, "format");
    if (strcmp(fmt, "textgrid") == 0)
        o.eaf = 0;
    else if (strcmp(fmt, "eaf") == 0)
        o.textgrid = 0;
    else if (strcmp(fmt, "both") != 0)
        return cli_usage_error(&cli_cmd_export, "--format: 'textgrid', 'eaf' or 'both', got '%s'",
                               fmt);
    return cli_run_annotate("export", pos[0], &o, 0, 0);
}
