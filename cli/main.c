/* gelos: the command. Dispatches to subcommands; `gelos help CMD` and
 * `gelos CMD --help` show each one's options with their defaults. */
#include <stdio.h>
#include <string.h>

#include "cli.h"

static const cli_cmd *const commands[] = {
    &cli_cmd_demo,     &cli_cmd_synth,  &cli_cmd_info,   &cli_cmd_ingest,   &cli_cmd_pipeline,
    &cli_cmd_segment,  &cli_cmd_clean,  &cli_cmd_fill,   &cli_cmd_annotate, &cli_cmd_review,
    &cli_cmd_export,   &cli_cmd_import, &cli_cmd_blinks, &cli_cmd_train,    &cli_cmd_voice,
    &cli_cmd_generate, &cli_cmd_render, &cli_cmd_eval,   &cli_cmd_serve,    NULL,
};

static void print_overview(FILE *f)
{
    size_t i;
    fprintf(f,
            "gelos %s: laughter motion-capture corpora and HMM-based laughter synthesis\n\n"
            "usage: gelos <command> [options] [arguments]\n\ncommands:\n",
            gelos_version());
    for (i = 0; commands[i]; i++)
        fprintf(f, "  %-10s %s\n", commands[i]->name, commands[i]->summary);
    fprintf(f, "  %-10s %s\n", "help", "show this overview, or 'gelos help <command>'");
    fprintf(f, "  %-10s %s\n", "version", "print the version");
    fprintf(f, "\n'gelos <command> --help' shows a command's options and defaults.\n"
               "Exit codes: 0 success, 1 failure, 2 usage error.\n");
}

static const cli_cmd *find(const char *name)
{
    size_t i;
    for (i = 0; commands[i]; i++)
        if (strcmp(commands[i]->name, name) == 0)
            return commands[i];
    return NULL;
}

int main(int argc, char **argv)
{
    const cli_cmd *c;
    if (argc < 2) {
        print_overview(stderr);
        return CLI_USAGE;
    }
    if (strcmp(argv[1], "help") == 0 || strcmp(argv[1], "--help") == 0 ||
        strcmp(argv[1], "-h") == 0) {
        if (argc > 2) {
            char help[] = "--help";
            char *sub[] = {argv[2], help, NULL};
            c = find(argv[2]);
            if (!c) {
                fprintf(stderr, "gelos: unknown command '%s' (see 'gelos help')\n", argv[2]);
                return CLI_USAGE;
            }
            return c->run(2, sub);
        }
        print_overview(stdout);
        return CLI_OK;
    }
    if (strcmp(argv[1], "version") == 0 || strcmp(argv[1], "--version") == 0) {
        printf("gelos %s\n", gelos_version());
        return CLI_OK;
    }
    c = find(argv[1]);
    if (!c) {
        fprintf(stderr, "gelos: unknown command '%s' (see 'gelos help')\n", argv[1]);
        return CLI_USAGE;
    }
    cli_guard_install(c->name);
    return c->run(argc - 1, argv + 1);
}
