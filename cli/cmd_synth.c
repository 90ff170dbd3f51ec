/* gelos synth: write a synthetic AVLASYN-like corpus with ground truth. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_synth.h"

const cli_cmd cli_cmd_synth = {
    "synth",
    "synth [options] -o DIR",
    "write a synthetic laughter corpus (capture files, audio, ground truth)",
    "The corpus imitates AVLASYN: 33 face markers and a headband rigid body at 100 fps,\n"
    "utterances of neutral (A), laughing (B) and shaky-neutral (C) segments, head\n"
    "oscillations, blinks, and the dropouts, spikes and swaps of an optical system.\n"
    "DIR receives <utt>.csv (Motive), <utt>.wav, c3d/<utt>.c3d and truth/.\n"
    "The same --seed gives the same bytes.",
    cmd_synth,
};

int cmd_synth(int argc, char **argv)
{
    cli_opt opts[] = {
        {"output", 'o', "DIR", "output folder (created)", NULL, NULL, 0},
        {"preset", 'p', "NAME", "'small' (12 utterances) or 'full' (250, about 48 min)", "small",
         NULL, 0},
        {"seed", 's', "N", "random seed", "1", NULL, 0},
        {"utterances", 'n', "N", "number of utterances (0 = the preset's)", "0", NULL, 0},
        {"no-csv", 0, NULL, "do not write Motive CSV files", NULL, NULL, 0},
        {"no-c3d", 0, NULL, "do not write C3D files", NULL, NULL, 0},
        {"no-audio", 0, NULL, "do not write WAV files", NULL, NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[1];
    int n_pos, r;
    unsigned long long seed, n_utt;
    gelos_synth_opts so;
    gelos_diag d;
    gelos_status st;
    cli_progress pr;
    double t0;
    const char *out, *preset;

    r = cli_parse(&cli_cmd_synth, opts, argc, argv, pos, 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    out = cli_get(opts, "output");
    if (!out && n_pos == 1)
        out = pos[0];
    else if (n_pos)
        return cli_usage_error(&cli_cmd_synth, "unexpected argument '%s'", pos[0]);
    if (!out)
        return cli_usage_error(&cli_cmd_synth, "an output folder is needed (-o DIR)");
    if (cli_get_u64(&cli_cmd_synth, opts, "seed", &seed) ||
        cli_get_u64(&cli_cmd_synth, opts, "utterances", &n_utt))
        return CLI_USAGE;
    if (n_utt > 100000)
        return cli_usage_error(&cli_cmd_synth, "--utterances must be at most 100000, found %llu",
                               n_utt);
    gelos_synth_opts_default(&so);
    preset = cli_get(opts, "preset");
    if (strcmp(preset, "small") == 0)
        so.preset = GELOS_SYNTH_SMALL;
    else if (strcmp(preset, "full") == 0)
        so.preset = GELOS_SYNTH_FULL;
    else
        return cli_usage_error(&cli_cmd_synth, "--preset must be 'small' or 'full', found '%s'",
                               preset);
    so.seed = seed;
    so.n_utterances = (unsigned)n_utt;
    so.write_csv = !cli_flag(opts, "no-csv");
    so.write_c3d = !cli_flag(opts, "no-c3d");
    so.write_wav = !cli_flag(opts, "no-audio");

    gelos_diag_init(&d);
    cli_progress_init(&pr);
    t0 = cli_now();
    st = gelos_synth_corpus(out, &so, cli_progress_cb, &pr, &d);
    cli_progress_end(&pr);
    if (st) {
        cli_report("synth", st, &d);
        return CLI_FAILED;
    }
    cli_print_warnings("synth", &d);
    printf("synthetic corpus (%s, seed %llu) written to %s in %.1f s\n", preset, seed, out,
           cli_now() - t0);
    printf("  capture files: %s/*.csv%s   audio: %s\n  ground truth: %s/truth/\n", out,
           so.write_c3d ? ", c3d/*.c3d" : "", so.write_wav ? "*.wav" : "none", out);
    return CLI_OK;
}
