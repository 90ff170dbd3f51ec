/* gelos info: what a capture file holds. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_ingest.h"
#include "gelos_json.h"

const cli_cmd cli_cmd_info = {
    "info", "info [options] FILE...",
    "say what a capture file holds (format, rate, frames, markers, dropouts)",
    NULL, cmd_info,
};

static void print_json(FILE *out, const char *path, gelos_capture_format fmt, const gelos_take *t)
{
    gelos_json j;
    size_t m, f;
    gelos_json_init(&j, out, 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "file", path);
    gelos_json_str(&j, "format", gelos_capture_format_name(fmt));
    gelos_json_numf(&j, "rate", t->rate, 10);
    gelos_json_int(&j, "frames", (long long)t->n_frames);
    gelos_json_numf(&j, "seconds", (double)t->n_frames / t->rate, 6);
    gelos_json_numf(&j, "start_time", t->start_time, 10);
    gelos_json_bool(&j, "head_pose", t->has_head);
    gelos_json_int(&j, "missing_samples", (long long)gelos_take_count_missing(t));
    gelos_json_begin_array(&j, "markers");
    for (m = 0; m < t->n_markers; m++) {
        size_t miss = 0;
        for (f = 0; f < t->n_frames; f++)
            miss += !t->mask[f * t->n_markers + m];
        gelos_json_begin_object(&j, NULL);
        gelos_json_str(&j, "name", t->marker_names[m]);
        gelos_json_int(&j, "missing", (long long)miss);
        gelos_json_end_object(&j);
    }
    gelos_json_end_array(&j);
    gelos_json_begin_array(&j, "events");
    for (m = 0; m < t->n_events; m++) {
        gelos_json_begin_object(&j, NULL);
        gelos_json_str(&j, "label", t->events[m].label);
        gelos_json_str(&j, "context", t->events[m].context);
        gelos_json_numf(&j, "time", t->events[m].time, 10);
        gelos_json_end_object(&j);
    }
    gelos_json_end_array(&j);
    gelos_json_begin_array(&j, "metadata");
    for (m = 0; m < t->n_meta; m++) {
        gelos_json_begin_object(&j, NULL);
        gelos_json_str(&j, "key", t->meta[m].key);
        gelos_json_str(&j, "value", t->meta[m].value);
        gelos_json_end_object(&j);
    }
    gelos_json_end_array(&j);
    gelos_json_end_object(&j);
    gelos_json_finish(&j);
}

static void print_text(FILE *out, const char *path, gelos_capture_format fmt, const gelos_take *t)
{
    size_t m, f, miss = gelos_take_count_missing(t);
    fprintf(out, "%s\n  format     %s\n  rate       %g Hz\n  frames     %zu (%.2f s, first at %.3f s)\n",
            path, gelos_capture_format_name(fmt), t->rate, t->n_frames,
            (double)t->n_frames / t->rate, t->start_time);
    fprintf(out, "  head pose  %s\n  markers    %zu\n  dropouts   %zu samples (%.2f%%)\n",
            t->has_head ? "yes" : "no", t->n_markers, miss,
            t->n_frames && t->n_markers ? 100.0 * (double)miss / (double)(t->n_frames * t->n_markers) : 0.0);
    for (m = 0; m < t->n_markers; m++) {
        size_t mm = 0;
        for (f = 0; f < t->n_frames; f++)
            mm += !t->mask[f * t->n_markers + m];
        fprintf(out, "    %-24s %6zu missing\n", t->marker_names[m], mm);
    }
    if (t->n_events) {
        fprintf(out, "  events     %zu\n", t->n_events);
        for (m = 0; m < t->n_events; m++)
            fprintf(out, "    %8.3f s  %s %s\n", t->events[m].time, t->events[m].label,
                    t->events[m].context);
    }
    for (m = 0; m < t->n_meta; m++)
        fprintf(out, "  %-10s %s\n", t->meta[m].key, t->meta[m].value);
}

int cmd_info(int argc, char **argv)
{
    cli_opt opts[] = {
        {"json", 0, NULL, "print JSON instead of text", NULL, NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[256];
    int n_pos, r, i, failed = 0;
    r = cli_parse(&cli_cmd_info, opts, argc, argv, pos, 256, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos == 0)
        return cli_usage_error(&cli_cmd_info, "no file given");
    for (i = 0; i < n_pos; i++) {
        gelos_take t;
        gelos_diag d;
        gelos_status st;
        gelos_diag_init(&d);
        st = gelos_ingest_load(pos[i], &t, &d);
        if (st) {
            cli_report("info", st, &d);
            failed = 1;
            continue;
        }
        if (cli_flag(opts, "json"))
            print_json(stdout, pos[i], gelos_ingest_detect(pos[i]), &t);
        else
            print_text(stdout, pos[i], gelos_ingest_detect(pos[i]), &t);
        cli_print_warnings("info", &d);
        gelos_take_free(&t);
    }
    return failed ? CLI_FAILED : CLI_OK;
}
