/* gelos command line: shared helpers. The CLI is the only code of gelos
 * that prints or chooses an exit code: 0 ok, 1 failed, 2 usage. */
#ifndef GELOS_CLI_H
#define GELOS_CLI_H

#include <stddef.h>

#include "gelos_core.h"

enum { CLI_OK = 0, CLI_FAILED = 1, CLI_USAGE = 2 };

/* One option of a subcommand, for parsing and for --help. */
typedef struct cli_opt {
    const char *name;  /* long name without "--" */
    char short_name;   /* 0 if none */
    const char *arg;   /* argument name shown in help, NULL for a flag */
    const char *help;  /* one line; the default is given separately */
    const char *def;   /* default shown in help, NULL if none */
    const char *value; /* parsed value ("1" for a flag), or def */
    int given;
} cli_opt;

typedef struct cli_cmd {
    const char *name;
    const char *usage;   /* "synth [options]" */
    const char *summary; /* one line */
    const char *details; /* paragraph for --help, may be NULL */
    int (*run)(int argc, char **argv);
} cli_cmd;

/* Parse argv[1..] against opts (terminated by name == NULL). Positional
 * arguments are gathered in pos (up to max_pos) and counted in *n_pos.
 * `--help`/`-h` prints help and returns -1 (the caller exits 0); a usage
 * error prints a message and returns CLI_USAGE; otherwise 0. */
int cli_parse(const cli_cmd *cmd, cli_opt *opts, int argc, char **argv, const char **pos,
              int max_pos, int *n_pos);
void cli_print_help(const cli_cmd *cmd, const cli_opt *opts);
const char *cli_get(const cli_opt *opts, const char *name);
int cli_flag(const cli_opt *opts, const char *name);
/* 1 when --name was on the command line (not its default), else 0. */
int cli_given(const cli_opt *opts, const char *name);
/* Parse an option as an unsigned integer; prints a usage error on failure. */
int cli_get_u64(const cli_cmd *cmd, const cli_opt *opts, const char *name, unsigned long long *out);
/* --name as a number in [lo, hi] into *out (left alone when the option has
 * no value); a usage error (exit code 2) otherwise. */
int cli_get_double(const cli_cmd *cmd, const cli_opt *opts, const char *name, double lo, double hi,
                   double *out);
/* --name as on or off into *out (1 or 0; left alone when the option has no
 * value); a usage error (exit code 2) naming what was found otherwise. */
int cli_get_onoff(const cli_cmd *cmd, const cli_opt *opts, const char *name, int *out);
struct gelos_laugh_opts;
/* The laugh options gelos generate and gelos render --generated share, in
 * this order: --oscillations N (at most 1000), --duration SECONDS (0.01 to
 * 86400), --speed F (0.01 to 100), --blinks on|off, --gv on|off and --seed
 * N, into o. An option opts does not list, or one with no value, leaves
 * its field as it is (gelos_laugh_opts_default's, or what the caller set).
 * Returns 0, or CLI_USAGE with the first bad one said (exit code 2). */
int cli_get_laugh_opts(const cli_cmd *cmd, const cli_opt *opts, struct gelos_laugh_opts *o);

/* Print "gelos <cmd>: <diag>" to stderr. */
void cli_report(const char *cmd, gelos_status st, const gelos_diag *d);
/* Every kept warning of d on stderr, one line each with its repeat count,
 * and how many more were issued than kept. */
void cli_print_warnings(const char *cmd, const gelos_diag *d);
struct gelos_json;
/* The same as a JSON array `key` of {text, times} and "warnings_not_kept". */
void cli_json_warnings(struct gelos_json *j, const char *key, const gelos_diag *d);
int cli_usage_error(const cli_cmd *cmd, const char *fmt, ...) GELOS_PRINTF(2, 3);

/* Progress on stderr when it is a terminal and the work has run for more
 * than a second; silent otherwise. Pass as a gelos_progress_fn with a
 * cli_progress as user data. */
typedef struct cli_progress {
    int enabled;
    double t0;
    int shown;
} cli_progress;
void cli_progress_init(cli_progress *p);
int cli_progress_cb(void *ud, const char *what, size_t done, size_t total);
void cli_progress_end(cli_progress *p);
double cli_now(void);

extern int cli_verbose;

/* cli/cli_guard.c. SIGINT and SIGTERM handlers (the run's temporaries
 * removed, one line saying what was left complete, exit 130 / 143) and the
 * tests' kill point GELOS_TEST_KILL_AFTER=N; main calls it once. */
void cli_guard_install(const char *cmd);
/* Take the writer lock of `corpus` for `stage` (with `create`, the folder is
 * made when missing) and remove what interrupted runs left in it. Held per
 * process: a stage inside the pipeline takes it again for free. Prints why
 * and returns CLI_FAILED when another process holds it; else CLI_OK. */
int cli_corpus_begin(const char *cmd, const char *corpus, const char *stage, int create);
/* Release what cli_corpus_begin took; `ok`: the stage is complete. A folder
 * made by cli_corpus_begin for a run that failed is removed when empty. */
void cli_corpus_end(const char *corpus, const char *stage, int ok);
/* The stage's name as a person reads it: `stage` inside the pipeline and
 * the demo, else the command (export and review run the annotate stage). */
const char *cli_stage_name(const char *cmd, const char *stage);

int cmd_synth(int argc, char **argv);
int cmd_info(int argc, char **argv);
int cmd_ingest(int argc, char **argv);
int cmd_pipeline(int argc, char **argv);
int cmd_demo(int argc, char **argv);
int cli_run_ingest(const char *cmd, const char *const *inputs, size_t n, const char *out,
                   const char *markerset, int quiet);
typedef struct cli_ingest_opts {
    const char *out;
    const char *markerset; /* NULL: raw takes */
    int quiet, keep_going, json;
    double point_scale;  /* 0: the files' own */
    const char *columns; /* --columns SPEC, or NULL */
} cli_ingest_opts;
int cli_run_ingest_opts(const char *cmd, const char *const *inputs, size_t n,
                        const cli_ingest_opts *o);
/* --point-scale as a non-zero number within +-1000 into *out (0 when not
 * given); a usage error (exit code 2) otherwise. */
int cli_get_point_scale(const cli_cmd *cmd, const cli_opt *opts, double *out);
/* --columns SPEC checked with gelos_columns_opts_parse into *out (NULL when
 * not given); a usage error (exit code 2) naming the bad item otherwise. */
int cli_get_columns(const cli_cmd *cmd, const cli_opt *opts, const char **out);
/* The help line of --columns, shared by the commands that read captures. */
#define CLI_COLUMNS_HELP                                                                           \
    "read .csv/.txt/.tsv as plain marker columns (Name_x, Name.X or 'Name X' headers) with "       \
    "these options: rate=HZ,units=mm|cm|m,missing=TOKEN,delim=comma|tab|semicolon,time=COLUMN "    \
    "(defaults: rate from the time column, mm, NA)"
/* ingest -> clean -> segment -> annotate -> blinks from raw_dir into corpus; with
 * truth_dir (a synthetic corpus's truth/) the stages also score themselves.
 * numbered > 0 prints "[n] stage" headings from that number. */
int cli_run_pipeline(const char *cmd, const char *raw_dir, const char *corpus,
                     const char *markerset, const char *truth_dir, int numbered);
/* The same, reading plain marker columns with `columns` (--columns SPEC, or
 * NULL). */
int cli_run_pipeline_columns(const char *cmd, const char *raw_dir, const char *corpus,
                             const char *markerset, const char *truth_dir, int numbered,
                             const char *columns);

struct gelos_train_opts;
struct gelos_train_corpus_run;
/* gelos train on the given streams ("face", "head") of a corpus. */
int cli_run_train(const char *cmd, const char *corpus, const char *const *streams, size_t n,
                  const struct gelos_train_opts *o, const struct gelos_train_corpus_run *run,
                  int json);
int cmd_train(int argc, char **argv);
int cmd_voice(int argc, char **argv);
extern const cli_cmd cli_cmd_train, cli_cmd_voice;
int cmd_generate(int argc, char **argv);
extern const cli_cmd cli_cmd_generate;
int cmd_serve(int argc, char **argv);
extern const cli_cmd cli_cmd_serve;

extern const cli_cmd cli_cmd_synth, cli_cmd_info, cli_cmd_ingest, cli_cmd_pipeline, cli_cmd_demo;
extern const cli_cmd cli_cmd_segment;
int cmd_segment(int argc, char **argv);

extern const cli_cmd cli_cmd_clean, cli_cmd_fill;
int cmd_clean(int argc, char **argv);
int cmd_fill(int argc, char **argv);
struct gelos_clean_opts;
int cli_run_clean(const char *cmd, const char *corpus, const struct gelos_clean_opts *o, int quiet,
                  int json);
struct gelos_segment_opts;
/* Run the segment stage and print its summary (Table 2 analogue); a CLI exit code. */
int cli_run_segment(const char *cmd, const char *corpus, const struct gelos_segment_opts *o,
                    int json, int quiet);

extern const cli_cmd cli_cmd_annotate, cli_cmd_review, cli_cmd_export, cli_cmd_import;
extern const cli_cmd cli_cmd_blinks, cli_cmd_render;
int cmd_render(int argc, char **argv);
int cmd_blinks(int argc, char **argv);
struct gelos_blink_detect_opts;
/* Run the blink stage and print its summary; with `optional`, a corpus without
 * eyelid markers or with too few blinks is skipped with a note. A CLI exit code. */
int cli_run_blinks(const char *cmd, const char *corpus, const struct gelos_blink_detect_opts *o,
                   const char *truth_dir, int json, int optional);
int cmd_annotate(int argc, char **argv);
int cmd_review(int argc, char **argv);
int cmd_export(int argc, char **argv);
int cmd_import(int argc, char **argv);
struct gelos_annotate_opts;
/* Run the annotate stage and print its summary (Table 3 analogue); a CLI exit code. */
int cli_run_annotate(const char *cmd, const char *corpus, const struct gelos_annotate_opts *o,
                     int json, int quiet);

/* gelos eval (cli/cmd_eval.c): the Table 4 methods scored on the held-out takes. */
typedef struct cli_eval_opts {
    size_t resamples;        /* bootstrap resamples, default 2000 */
    unsigned long long seed; /* default 1 */
    size_t n_plots;          /* test takes drawn and written as C3D, default 3 */
    int quiet;               /* 1: print nothing but errors */
    int videos;              /* 1 (default): CORPUS/eval/<take>.mp4, original and Methods 2-4 */
    int optional; /* 1: a corpus without test takes is skipped with a note (the pipeline) */
} cli_eval_opts;
void cli_eval_opts_default(cli_eval_opts *o);
/* Evaluate CORPUS into CORPUS/eval/; a CLI exit code. */
int cli_run_eval(const char *cmd, const char *corpus, const cli_eval_opts *o);
int cmd_eval(int argc, char **argv);
extern const cli_cmd cli_cmd_eval;

#endif
