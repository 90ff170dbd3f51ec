/* gelos serve: live laughter over Modbus TCP until SIGINT or SIGTERM. */
#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_serve.h"

const cli_cmd cli_cmd_serve = {
    "serve",
    "serve [options] CORPUS",
    "serve laughs over Modbus TCP: control in holding registers, frames in input registers",
    "Publishes a frame every 10 ms (head pose, the markers in the head frame, the PCs)\n"
    "in Modbus input registers and starts a laugh when a client writes the control\n"
    "holding registers; the register map is in the README and serve/gelos_serve.h.\n"
    "The frames come from the generator when CORPUS has trained models\n"
    "(CORPUS/models/face/voice.gelos and models/head/voice.gelos): every laugh is made\n"
    "on the spot as 'gelos generate' makes it, its face sequence from the preset\n"
    "register (1 A-B-A, 2 C-B-C, 0 A-B-A), oscillations, duration or speed, blinks and\n"
    "seed from theirs. Without models, or with --source takes, the take replayer plays\n"
    "laughs from CORPUS/takes/*.c3d, the take chosen by the seed register.\n"
    "--port 0 picks a free port; the line\n"
    "'serve: listening on ADDRESS:PORT' tells which. SIGINT or SIGTERM stop it\n"
    "(exit 0) with a summary of what was served.",
    cmd_serve,
};

static gelos_serve *volatile the_server;
static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
    if (the_server)
        gelos_serve_stop(the_server);
}

/* Both voices of a trained corpus. */
static int has_models(const char *corpus)
{
    static const char *const parts[] = {"models/face/voice.gelos", "models/head/voice.gelos"};
    size_t i;
    for (i = 0; i < 2; i++) {
        char *p = gelos_asprintf("%s/%s", corpus, parts[i]);
        FILE *f = p ? fopen(p, "rb") : NULL;
        gelos_free(p);
        if (!f)
            return 0;
        fclose(f);
    }
    return 1;
}

/* The server options of cmd_serve's opts into o (o->bind points into
 * opts). Returns 0, or CLI_USAGE with the reason said. */
static int serve_opts(const cli_opt *opts, gelos_serve_opts *o)
{
    unsigned long long port = 1502, max_clients = 32;
    if (cli_get_u64(&cli_cmd_serve, opts, "port", &port) ||
        cli_get_u64(&cli_cmd_serve, opts, "max-clients", &max_clients))
        return CLI_USAGE;
    if (port > 65535)
        return cli_usage_error(&cli_cmd_serve, "--port: expected 0 to 65535, found %llu", port);
    if (max_clients < 1 || max_clients > 1000)
        return cli_usage_error(&cli_cmd_serve, "--max-clients: expected 1 to 1000, found %llu",
                               max_clients);
    memset(o, 0, sizeof *o);
    o->bind = cli_get(opts, "bind");
    o->port = (unsigned)port;
    o->max_clients = (size_t)max_clients;
    return cli_get_onoff(&cli_cmd_serve, opts, "realtime", &o->realtime);
}

/* What was served, from the server's counters. */
static void print_stats(const gelos_serve_opts *o, const gelos_serve_stats *stats)
{
    if (o->realtime && !stats->realtime)
        printf("serve: the publisher ran at normal priority (SCHED_FIFO refused)\n");
    printf("serve: %llu frames (%llu late), %llu requests (%llu exceptions), %llu connections "
           "(%llu closed by the server), %llu laughs\n",
           (unsigned long long)stats->frames, (unsigned long long)stats->late,
           (unsigned long long)stats->requests, (unsigned long long)stats->exceptions,
           (unsigned long long)stats->clients, (unsigned long long)stats->dropped,
           (unsigned long long)stats->laughs);
}

int cmd_serve(int argc, char **argv)
{
    cli_opt opts[] = {
        {"bind", 0, "ADDRESS", "IPv4 address to listen on (0.0.0.0: every interface)", "127.0.0.1",
         NULL, 0},
        {"port", 'p', "N", "TCP port, 0 = a free one", "1502", NULL, 0},
        {"max-clients", 0, "N", "connections served at once", "32", NULL, 0},
        {"source", 0, "takes|models",
         "where laughs come from: the corpus's takes or its trained models",
         "models when CORPUS/models/ has both voices", NULL, 0},
        {"realtime", 0, "on|off", "publish from a SCHED_FIFO thread when the system allows", "on",
         NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[1];
    int n_pos, r, rc = CLI_FAILED;
    gelos_serve_source src;
    gelos_serve_opts o;
    gelos_serve *s = NULL;
    gelos_serve_stats stats;
    gelos_diag d;
    gelos_status st;
    struct sigaction sa;
    const char *source;
    int models, source_given;
    r = cli_parse(&cli_cmd_serve, opts, argc, argv, pos, 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos != 1)
        return cli_usage_error(&cli_cmd_serve, "exactly one CORPUS folder is needed");
    if ((r = serve_opts(opts, &o)) != 0)
        return r;
    source = cli_get(opts, "source");
    source_given = cli_given(opts, "source");
    if (source_given && strcmp(source, "takes") != 0 && strcmp(source, "models") != 0)
        return cli_usage_error(&cli_cmd_serve, "--source: expected takes or models, found '%s'",
                               source);
    if (source_given)
        models = strcmp(source, "models") == 0;
    else
        models = has_models(pos[0]);
    /* Handlers first, so a SIGTERM while the corpus loads also ends cleanly. */
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    gelos_diag_init(&d);
    if (models) {
        if ((st = gelos_serve_gen_source_open(&src, pos[0], &d)))
            goto fail;
        printf("serve: laughs generated from the models of %s, %zu markers, %zu PCs\n", pos[0],
               src.n_markers, src.n_pcs);
    } else {
        if ((st = gelos_serve_take_source_open(&src, pos[0], &d)))
            goto fail;
        printf("serve: %zu takes, %zu markers, %zu PCs from %s/takes%s\n",
               gelos_serve_take_source_count(&src), src.n_markers, src.n_pcs, pos[0],
               source_given ? "" : " (no trained models in models/: replaying takes)");
    }
    if ((st = gelos_serve_open(&s, &o, &src, &d)))
        goto fail;
    the_server = s;
    if (stop_requested)
        gelos_serve_stop(s);
    printf("serve: listening on %s:%u\n", o.bind ? o.bind : "127.0.0.1", gelos_serve_port(s));
    fflush(stdout);
    st = gelos_serve_run(s, &d);
    gelos_serve_get_stats(s, &stats);
    print_stats(&o, &stats);
    if (st)
        goto fail;
    rc = CLI_OK;
    goto done;
fail:
    cli_report("serve", st, &d);
done:
    the_server = NULL;
    gelos_serve_close(s);
    return rc;
}
