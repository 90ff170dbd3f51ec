/* Option parsing, help, error reporting and progress for every subcommand. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "gelos_columns.h"
#include "gelos_json.h"
#include "gelos_laugh.h"
#include "gelos_text.h"

int cli_verbose = 0;

static cli_opt *find_long(cli_opt *opts, const char *name, size_t len)
{
    for (; opts->name; opts++)
        if (strlen(opts->name) == len && strncmp(opts->name, name, len) == 0)
            return opts;
    return NULL;
}

static cli_opt *find_short(cli_opt *opts, char c)
{
    for (; opts->name; opts++)
        if (opts->short_name == c)
            return opts;
    return NULL;
}

void cli_print_help(const cli_cmd *cmd, const cli_opt *opts)
{
    printf("usage: gelos %s\n\n%s\n", cmd->usage, cmd->summary);
    if (cmd->details)
        printf("\n%s\n", cmd->details);
    printf("\noptions:\n");
    for (; opts && opts->name; opts++) {
        char left[64];
        if (opts->short_name)
            snprintf(left, sizeof left, "-%c, --%s%s%s", opts->short_name, opts->name,
                     opts->arg ? " " : "", opts->arg ? opts->arg : "");
        else
            snprintf(left, sizeof left, "    --%s%s%s", opts->name, opts->arg ? " " : "",
                     opts->arg ? opts->arg : "");
        printf("  %-28s %s", left, opts->help);
        if (opts->def)
            printf(" (default: %s)", opts->def);
        printf("\n");
    }
    printf("  %-28s %s\n", "-v, --verbose", "show warnings and details");
    printf("  %-28s %s\n", "-h, --help", "show this help");
}

int cli_usage_error(const cli_cmd *cmd, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "gelos %s: ", cmd->name);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\nusage: gelos %s (see 'gelos %s --help')\n", cmd->usage, cmd->name);
    return CLI_USAGE;
}

/* An option naming a file or folder, which an empty string cannot be. */
static int path_arg(const char *arg)
{
    static const char *const kinds[] = {"FILE", "DIR", "CORPUS", "OUT", "PATH", "STATS"};
    size_t k;
    for (k = 0; k < sizeof kinds / sizeof kinds[0]; k++)
        if (strstr(arg, kinds[k]))
            return 1;
    return 0;
}

int cli_parse(const cli_cmd *cmd, cli_opt *opts, int argc, char **argv, const char **pos,
              int max_pos, int *n_pos)
{
    int i, only_pos = 0;
    cli_opt *o;
    *n_pos = 0;
    for (o = opts; o->name; o++) {
        o->value = o->def;
        o->given = 0;
    }
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *val = NULL;
        if (!only_pos && strcmp(a, "--") == 0) {
            only_pos = 1;
            continue;
        }
        if (!only_pos && (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0)) {
            cli_print_help(cmd, opts);
            return -1;
        }
        if (!only_pos && (strcmp(a, "--verbose") == 0 || strcmp(a, "-v") == 0)) {
            cli_verbose = 1;
            continue;
        }
        if (!only_pos && a[0] == '-' && a[1] == '-') {
            const char *eq = strchr(a + 2, '=');
            size_t len = eq ? (size_t)(eq - a - 2) : strlen(a + 2);
            o = find_long(opts, a + 2, len);
            if (!o)
                return cli_usage_error(cmd, "unknown option '%.*s'", (int)len + 2, a);
            if (o->arg) {
                if (eq)
                    val = eq + 1;
                else if (i + 1 < argc)
                    val = argv[++i];
                else
                    return cli_usage_error(cmd, "option '--%s' needs a value (%s)", o->name,
                                           o->arg);
            } else if (eq) {
                return cli_usage_error(cmd, "option '--%s' takes no value", o->name);
            }
        } else if (!only_pos && a[0] == '-' && a[1] && a[2] == '\0') {
            o = find_short(opts, a[1]);
            if (!o)
                return cli_usage_error(cmd, "unknown option '%s'", a);
            if (o->arg) {
                if (i + 1 >= argc)
                    return cli_usage_error(cmd, "option '-%c' needs a value (%s)", a[1], o->arg);
                val = argv[++i];
            }
        } else {
            if (*n_pos >= max_pos)
                return cli_usage_error(cmd, "too many arguments ('%s')", a);
            pos[(*n_pos)++] = a;
            continue;
        }
        if (o->arg && val && !*val && path_arg(o->arg))
            return cli_usage_error(cmd,
                                   "option '--%s' (%s) is an empty string, which names no file or "
                                   "folder",
                                   o->name, o->arg);
        o->value = o->arg ? val : "1";
        o->given = 1;
    }
    return 0;
}

const char *cli_get(const cli_opt *opts, const char *name)
{
    for (; opts->name; opts++)
        if (strcmp(opts->name, name) == 0)
            return opts->value;
    return NULL;
}

int cli_flag(const cli_opt *opts, const char *name)
{
    const char *v = cli_get(opts, name);
    return v && strcmp(v, "1") == 0;
}

int cli_given(const cli_opt *opts, const char *name)
{
    for (; opts->name; opts++)
        if (strcmp(opts->name, name) == 0)
            return opts->given != 0;
    return 0;
}

int cli_get_u64(const cli_cmd *cmd, const cli_opt *opts, const char *name, unsigned long long *out)
{
    const char *v = cli_get(opts, name);
    char *end;
    unsigned long long x;
    if (!v || !*v || *v == '-')
        return cli_usage_error(cmd, "--%s expects a non-negative integer, found '%s'", name,
                               v ? v : "");
    x = strtoull(v, &end, 10);
    if (*end)
        return cli_usage_error(cmd, "--%s expects a non-negative integer, found '%s'", name, v);
    *out = x;
    return 0;
}

int cli_get_double(const cli_cmd *cmd, const cli_opt *opts, const char *name, double lo, double hi,
                   double *out)
{
    const char *v = cli_get(opts, name);
    double x;
    if (!v)
        return 0;
    if (gelos_span_to_double(gelos_span_cstr(v), &x) || !(x >= lo && x <= hi))
        return cli_usage_error(cmd, "--%s: expected a number in [%g, %g], found '%s'", name, lo, hi,
                               v);
    *out = x;
    return 0;
}

int cli_get_onoff(const cli_cmd *cmd, const cli_opt *opts, const char *name, int *out)
{
    const char *v = cli_get(opts, name);
    if (!v)
        return 0;
    if (strcmp(v, "on") != 0 && strcmp(v, "off") != 0)
        return cli_usage_error(cmd, "--%s: expected on or off, found '%s'", name, v);
    *out = strcmp(v, "on") == 0;
    return 0;
}

int cli_get_laugh_opts(const cli_cmd *cmd, const cli_opt *opts, gelos_laugh_opts *o)
{
    unsigned long long u;
    if (cli_get(opts, "oscillations")) {
        if (cli_get_u64(cmd, opts, "oscillations", &u))
            return CLI_USAGE;
        if (u > 1000)
            return cli_usage_error(cmd, "--oscillations: at most 1000");
        o->n_osc = (unsigned)u;
    }
    if (cli_get_double(cmd, opts, "duration", 0.01, 86400, &o->duration_s) ||
        cli_get_double(cmd, opts, "speed", 0.01, 100, &o->speed) ||
        cli_get_onoff(cmd, opts, "blinks", &o->blinks) ||
        cli_get_onoff(cmd, opts, "gv", &o->use_gv))
        return CLI_USAGE;
    if (cli_get(opts, "seed")) {
        if (cli_get_u64(cmd, opts, "seed", &u))
            return CLI_USAGE;
        o->seed = (uint64_t)u;
    }
    return 0;
}

int cli_get_point_scale(const cli_cmd *cmd, const cli_opt *opts, double *out)
{
    double x = 0;
    int r;
    *out = 0;
    if (!cli_get(opts, "point-scale"))
        return 0;
    if ((r = cli_get_double(cmd, opts, "point-scale", -1000, 1000, &x)) != 0)
        return r;
    if (x == 0)
        return cli_usage_error(cmd, "--point-scale: expected a non-zero scale (> 0 integer data, "
                                    "< 0 float data), found 0");
    *out = x;
    return 0;
}

int cli_get_columns(const cli_cmd *cmd, const cli_opt *opts, const char **out)
{
    gelos_columns_opts o;
    gelos_diag d;
    char buf[1200];
    *out = cli_get(opts, "columns");
    if (!*out)
        return 0;
    gelos_diag_init(&d);
    if (gelos_columns_opts_parse(*out, &o, &d) != GELOS_OK) {
        gelos_diag_format(&d, buf, sizeof buf);
        return cli_usage_error(cmd, "%s", buf);
    }
    return 0;
}

void cli_print_warnings(const char *cmd, const gelos_diag *d)
{
    unsigned i, shown = 0;
    if (!d || !d->n_warn)
        return;
    /* One line per distinct warning, its repeats counted: a person sees what
     * the file did without -v, and a flood of one kind stays one line. */
    for (i = 0; i < d->n_kept && i < GELOS_DIAG_MAX_WARN; i++) {
        unsigned times = d->warn_times[i] ? d->warn_times[i] : 1;
        if (times > 1)
            fprintf(stderr, "gelos %s: warning: %s (%u times)\n", cmd, d->warn[i], times);
        else
            fprintf(stderr, "gelos %s: warning: %s\n", cmd, d->warn[i]);
        shown += times;
    }
    if (d->n_warn > shown)
        fprintf(stderr, "gelos %s: ... and %u more warning%s\n", cmd, d->n_warn - shown,
                d->n_warn - shown == 1 ? "" : "s");
}

void cli_json_warnings(struct gelos_json *j, const char *key, const gelos_diag *d)
{
    unsigned i, shown = 0;
    gelos_json_begin_array(j, key);
    for (i = 0; d && i < d->n_kept && i < GELOS_DIAG_MAX_WARN; i++) {
        unsigned times = d->warn_times[i] ? d->warn_times[i] : 1;
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "text", d->warn[i]);
        gelos_json_int(j, "times", (long long)times);
        gelos_json_end_object(j);
        shown += times;
    }
    gelos_json_end_array(j);
    gelos_json_int(j, "warnings_not_kept",
                   d && d->n_warn > shown ? (long long)(d->n_warn - shown) : 0);
}

void cli_report(const char *cmd, gelos_status st, const gelos_diag *d)
{
    char buf[2048];
    if (d && d->message[0])
        gelos_diag_format(d, buf, sizeof buf);
    else
        snprintf(buf, sizeof buf, "%s", gelos_status_str(st));
    fprintf(stderr, "gelos %s: error: %s\n", cmd, buf);
}

double cli_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

void cli_progress_init(cli_progress *p)
{
    p->enabled = isatty(STDERR_FILENO);
    p->t0 = cli_now();
    p->shown = 0;
}

int cli_progress_cb(void *ud, const char *what, size_t done, size_t total)
{
    cli_progress *p = ud;
    if (!p || !p->enabled)
        return 0;
    if (!p->shown && cli_now() - p->t0 < 1.0)
        return 0;
    p->shown = 1;
    if (total)
        fprintf(stderr, "\r\033[K%s %zu/%zu (%3.0f%%)", what ? what : "", done, total,
                100.0 * (double)done / (double)total);
    else
        fprintf(stderr, "\r\033[K%s %zu", what ? what : "", done);
    fflush(stderr);
    return 0;
}

void cli_progress_end(cli_progress *p)
{
    if (p->enabled && p->shown)
        fprintf(stderr, "\r\033[K");
    p->shown = 0;
}
