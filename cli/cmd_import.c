/* gelos import: an annotator's corrected TextGrid or EAF back into the
 * corpus. */
#include <stdio.h>

#include "cli.h"
#include "gelos_annotate.h"

const cli_cmd cli_cmd_import = {
    "import",
    "import [options] CORPUS FILE...",
    "import corrected TextGrid / EAF files; they become the truth for their takes",
    "Reads the 'face' (A/B/C) and 'head' (neutral/osc) tiers of each FILE\n"
    "(.TextGrid from Praat, long or short text format, UTF-8 or UTF-16; .eaf from\n"
    "ELAN) and stores them in CORPUS/corrections/ with a hash of the take's data.\n"
    "Every later 'gelos annotate' or pipeline run uses them instead of the\n"
    "automatic labels, and warns if the take's data changed since. The take is\n"
    "the file's name without extension unless --take is given.",
    cmd_import,
};

int cmd_import(int argc, char **argv)
{
    cli_opt opts[] = {
        {"take", 0, "UTT", "take the (single) FILE belongs to", NULL, NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[256];
    int n_pos, r, i, failed = 0;
    r = cli_parse(&cli_cmd_import, opts, argc, argv, pos, 256, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos < 2)
        return cli_usage_error(&cli_cmd_import, "expected CORPUS and at least one FILE");
    if (cli_get(opts, "take") && n_pos != 2)
        return cli_usage_error(&cli_cmd_import, "--take needs exactly one FILE");
    if ((r = cli_corpus_begin("import", pos[0], "import", 0)) != CLI_OK)
        return r;
    for (i = 1; i < n_pos; i++) {
        gelos_diag d;
        int tiers = 0;
        gelos_status st;
        gelos_diag_init(&d);
        st = gelos_annotate_import(pos[0], pos[i], cli_get(opts, "take"), &tiers, &d);
        if (st) {
            cli_report("import", st, &d);
            failed = 1;
            continue;
        }
        cli_print_warnings("import", &d);
        printf("import: %s -> %s/corrections/ (%s)\n", pos[i], pos[0],
               tiers == 3   ? "face and head"
               : tiers == 1 ? "face"
                            : "head");
    }
    cli_corpus_end(pos[0], "import", !failed);
    return failed ? CLI_FAILED : CLI_OK;
}
