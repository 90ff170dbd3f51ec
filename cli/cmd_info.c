/* gelos info: what a capture file holds. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_c3d.h"
#include "gelos_ingest.h"
#include "gelos_json.h"
#include "gelos_motive.h"

const cli_cmd cli_cmd_info = {
    "info",
    "info [options] FILE...",
    "say what a capture file holds (format, version, rate, frames, markers, rigid bodies, "
    "analog, events, dropouts)",
    "Reads Motive CSV exports (format 1.1 legacy and 1.2x), C3D files (Intel, DEC,\n"
    "SGI/MIPS; integer and float), TRC files (.trc), QTM TSV exports (.tsv) and plain\n"
    "marker columns (.txt, another .tsv, or .csv with --columns). With --json the same facts as "
    "one JSON object per file.",
    cmd_info,
};

static const char *processor_name(gelos_c3d_processor p)
{
    switch (p) {
    case GELOS_C3D_INTEL:
        return "Intel (little-endian, IEEE floats)";
    case GELOS_C3D_DEC:
        return "DEC (little-endian, VAX floats)";
    case GELOS_C3D_MIPS:
        return "SGI/MIPS (big-endian)";
    }
    return "unknown";
}

static const char *rotation_name(gelos_motive_rotation r)
{
    switch (r) {
    case GELOS_MOTIVE_ROT_QUATERNION:
        return "Quaternion";
    case GELOS_MOTIVE_ROT_XYZ:
        return "XYZ";
    case GELOS_MOTIVE_ROT_XZY:
        return "XZY";
    case GELOS_MOTIVE_ROT_YXZ:
        return "YXZ";
    case GELOS_MOTIVE_ROT_YZX:
        return "YZX";
    case GELOS_MOTIVE_ROT_ZXY:
        return "ZXY";
    case GELOS_MOTIVE_ROT_ZYX:
        return "ZYX";
    }
    return "unknown";
}

static size_t count_kind(const gelos_motive *m, gelos_motive_kind k, int unlabeled)
{
    size_t i, n = 0;
    for (i = 0; i < m->n_assets; i++)
        n += m->assets[i].kind == k && (unlabeled < 0 || m->assets[i].unlabeled == unlabeled);
    return n;
}

static size_t marker_missing(const gelos_take *t, size_t m)
{
    size_t f, n = 0;
    for (f = 0; f < t->n_frames; f++)
        n += !t->mask[f * t->n_markers + m];
    return n;
}

/* ---- JSON ---------------------------------------------------------------- */

static void json_motive(gelos_json *j, const gelos_motive *m)
{
    size_t i;
    gelos_json_begin_object(j, "motive");
    gelos_json_bool(j, "legacy_row_format", m->legacy);
    gelos_json_numf(j, "format_version", m->format_version, 6);
    gelos_json_str(j, "take_name", m->take_name);
    gelos_json_numf(j, "capture_rate", m->capture_rate, 10);
    gelos_json_numf(j, "export_rate", m->export_rate, 10);
    gelos_json_str(j, "rotation_type", rotation_name(m->rotation));
    gelos_json_numf(j, "mm_per_unit", m->unit_mm, 10);
    gelos_json_int(j, "empty_cells", (long long)m->n_empty);
    gelos_json_begin_array(j, "rigid_bodies");
    for (i = 0; i < m->n_assets; i++) {
        if (m->assets[i].kind != GELOS_MOTIVE_RIGID_BODY)
            continue;
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "name", m->assets[i].name);
        gelos_json_str(j, "id", m->assets[i].id);
        gelos_json_int(j, "frames_present", (long long)m->assets[i].n_present);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
    gelos_json_int(j, "labelled_markers", (long long)count_kind(m, GELOS_MOTIVE_MARKER, 0));
    gelos_json_int(j, "unlabeled_markers", (long long)count_kind(m, GELOS_MOTIVE_MARKER, 1));
    gelos_json_int(j, "rigid_body_markers",
                   (long long)count_kind(m, GELOS_MOTIVE_RIGID_BODY_MARKER, -1));
    gelos_json_int(j, "bones", (long long)count_kind(m, GELOS_MOTIVE_BONE, -1));
    gelos_json_begin_array(j, "header");
    for (i = 0; i < m->n_header; i++) {
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "key", m->header[i].key);
        gelos_json_str(j, "value", m->header[i].value);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
    gelos_json_end_object(j);
}

static void json_c3d(gelos_json *j, const gelos_c3d *c)
{
    size_t i;
    gelos_json_begin_object(j, "c3d");
    gelos_json_str(j, "processor", processor_name(c->processor));
    gelos_json_str(j, "data", c->float_data ? "float" : "integer");
    gelos_json_numf(j, "point_scale", c->point_scale, 8);
    gelos_json_str(j, "point_units", c->point_units);
    gelos_json_int(j, "first_frame", c->first_frame);
    gelos_json_int(j, "frames_declared", (long long)c->n_frames_declared);
    gelos_json_int(j, "points", (long long)c->n_points);
    gelos_json_begin_object(j, "analog");
    gelos_json_int(j, "channels", (long long)c->n_analog);
    gelos_json_numf(j, "rate", c->analog_rate, 10);
    gelos_json_int(j, "samples_per_frame", (long long)c->analog_per_frame);
    gelos_json_begin_array(j, "labels");
    for (i = 0; i < c->n_analog; i++)
        gelos_json_str(j, NULL, c->analog_labels[i]);
    gelos_json_end_array(j);
    gelos_json_end_object(j);
    gelos_json_begin_array(j, "header_events");
    for (i = 0; i < c->header.n_events && i < GELOS_C3D_HEADER_EVENTS; i++) {
        gelos_json_begin_object(j, NULL);
        gelos_json_str(j, "label", c->header.event_labels[i]);
        gelos_json_numf(j, "time", c->header.event_times[i], 8);
        gelos_json_end_object(j);
    }
    gelos_json_end_array(j);
    gelos_json_begin_array(j, "groups");
    for (i = 0; i < c->n_groups; i++)
        gelos_json_str(j, NULL, c->groups[i].name);
    gelos_json_end_array(j);
    gelos_json_end_object(j);
}

static void print_json(FILE *out, const char *path, gelos_capture_format fmt, const gelos_take *t,
                       const gelos_motive *mo, const gelos_c3d *c, const gelos_diag *d)
{
    gelos_json j;
    size_t m;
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
    if (mo)
        json_motive(&j, mo);
    if (c)
        json_c3d(&j, c);
    gelos_json_begin_array(&j, "markers");
    for (m = 0; m < t->n_markers; m++) {
        gelos_json_begin_object(&j, NULL);
        gelos_json_str(&j, "name", t->marker_names[m]);
        gelos_json_int(&j, "missing", (long long)marker_missing(t, m));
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
    cli_json_warnings(&j, "warnings", d);
    gelos_json_end_object(&j);
    gelos_json_finish(&j);
}

/* ---- text ---------------------------------------------------------------- */

static void text_motive(FILE *out, const gelos_motive *m)
{
    size_t i;
    if (m->legacy)
        fprintf(out, "  version    legacy row format %.2f\n", m->format_version);
    else
        fprintf(out, "  version    %.2f\n", m->format_version);
    if (m->take_name && m->take_name[0])
        fprintf(out, "  take name  %s\n", m->take_name);
    if (m->legacy)
        /* the row format states no rate: what the time stamps give */
        fprintf(out, "  rates      %g Hz, from the time stamps (the format states none)\n",
                gelos_motive_rate(m));
    else
        fprintf(out, "  rates      capture %g Hz, export %g Hz\n", m->capture_rate, m->export_rate);
    fprintf(out, "  units      %g mm per unit; rotation %s\n", m->unit_mm,
            rotation_name(m->rotation));
    fprintf(out,
            "  assets     %zu rigid bodies, %zu labelled markers, %zu unlabeled, %zu rigid-body "
            "markers, %zu bones\n",
            count_kind(m, GELOS_MOTIVE_RIGID_BODY, -1), count_kind(m, GELOS_MOTIVE_MARKER, 0),
            count_kind(m, GELOS_MOTIVE_MARKER, 1),
            count_kind(m, GELOS_MOTIVE_RIGID_BODY_MARKER, -1),
            count_kind(m, GELOS_MOTIVE_BONE, -1));
    for (i = 0; i < m->n_assets; i++)
        if (m->assets[i].kind == GELOS_MOTIVE_RIGID_BODY)
            fprintf(out, "    rigid body %-20s %zu of %zu frames\n", m->assets[i].name,
                    m->assets[i].n_present, m->n_frames);
    fprintf(out, "  empty      %zu cells\n", m->n_empty);
}

static void text_c3d(FILE *out, const gelos_c3d *c)
{
    size_t i;
    fprintf(out, "  processor  %s\n  data       %s (POINT:SCALE %g), units %s\n",
            processor_name(c->processor), c->float_data ? "float" : "integer", c->point_scale,
            c->point_units ? c->point_units : "(not given)");
    fprintf(out, "  frames     first %u, %zu declared\n", c->first_frame, c->n_frames_declared);
    if (c->n_analog)
        fprintf(out, "  analog     %zu channels at %g Hz (%zu per frame)\n", c->n_analog,
                c->analog_rate, c->analog_per_frame);
    else
        fprintf(out, "  analog     none\n");
    if (c->header.n_events) {
        fprintf(out, "  header events %u:", c->header.n_events);
        for (i = 0; i < c->header.n_events && i < GELOS_C3D_HEADER_EVENTS; i++)
            fprintf(out, " %s@%.2fs", c->header.event_labels[i], c->header.event_times[i]);
        fprintf(out, "\n");
    }
    fprintf(out, "  groups    ");
    for (i = 0; i < c->n_groups; i++)
        fprintf(out, " %s", c->groups[i].name);
    fprintf(out, "\n");
}

static void print_text(FILE *out, const char *path, gelos_capture_format fmt, const gelos_take *t,
                       const gelos_motive *mo, const gelos_c3d *c)
{
    size_t m, miss = gelos_take_count_missing(t);
    fprintf(out, "%s\n  format     %s\n", path, gelos_capture_format_name(fmt));
    if (mo)
        text_motive(out, mo);
    if (c)
        text_c3d(out, c);
    /* TRC and QTM headers, as the readers keep them */
    for (m = 0; m < t->n_meta; m++)
        if (!strncmp(t->meta[m].key, "trc.", 4) || !strncmp(t->meta[m].key, "qtm.", 4))
            fprintf(out, "  %-10s %s\n", t->meta[m].key + 4, t->meta[m].value);
    fprintf(out, "  rate       %g Hz\n  frames     %zu (%.2f s, first at %.3f s)\n", t->rate,
            t->n_frames, (double)t->n_frames / t->rate, t->start_time);
    fprintf(out, "  head pose  %s\n  markers    %zu\n  dropouts   %zu samples (%.2f%%)\n",
            t->has_head ? "yes (rigid body)" : "no", t->n_markers, miss,
            t->n_frames && t->n_markers
                ? 100.0 * (double)miss / (double)(t->n_frames * t->n_markers)
                : 0.0);
    for (m = 0; m < t->n_markers; m++)
        fprintf(out, "    %-28s %6zu missing\n", t->marker_names[m], marker_missing(t, m));
    if (t->n_events) {
        fprintf(out, "  events     %zu\n", t->n_events);
        for (m = 0; m < t->n_events; m++)
            fprintf(out, "    %8.3f s  %s %s\n", t->events[m].time, t->events[m].label,
                    t->events[m].context);
    }
}

static gelos_status load(const char *path, gelos_capture_format fmt, double point_scale,
                         const char *columns, gelos_take *t, gelos_motive **mo, gelos_c3d **c,
                         gelos_diag *d)
{
    gelos_status st;
    gelos_c3d_read_opts co;
    memset(t, 0, sizeof *t);
    memset(&co, 0, sizeof co);
    co.point_scale = point_scale;
    *mo = NULL;
    *c = NULL;
    if (fmt == GELOS_FORMAT_C3D) {
        st = gelos_c3d_read_path_opts(path, &co, c, d);
        return st ? st : gelos_c3d_to_take(*c, t, d);
    }
    if (fmt == GELOS_FORMAT_MOTIVE_CSV) {
        st = gelos_motive_read_path(path, mo, d);
        return st ? st : gelos_motive_to_take(*mo, NULL, t, d);
    }
    if (fmt != GELOS_FORMAT_UNKNOWN) {
        gelos_ingest_opts o;
        memset(&o, 0, sizeof o);
        o.columns = columns;
        return gelos_ingest_load_opts(path, &o, t, d);
    }
    return gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, path, 0, 0, -1,
                          "not a capture file gelos reads (expected a Motive CSV export, a C3D, "
                          "TRC or QTM TSV file, or columns)");
}

int cmd_info(int argc, char **argv)
{
    cli_opt opts[] = {
        {"json", 0, NULL, "print JSON instead of text (warnings included)", NULL, NULL, 0},
        {"point-scale", 0, "S",
         "C3D: read coordinates with this scale instead of the file's (< 0: float data)", NULL,
         NULL, 0},
        {"columns", 0, "SPEC", CLI_COLUMNS_HELP, NULL, NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *columns = NULL;
    const char *pos[256];
    int n_pos, r, i, failed = 0;
    double scale = 0;
    r = cli_parse(&cli_cmd_info, opts, argc, argv, pos, 256, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if ((r = cli_get_point_scale(&cli_cmd_info, opts, &scale)) != 0)
        return r;
    if ((r = cli_get_columns(&cli_cmd_info, opts, &columns)) != 0)
        return r;
    if (n_pos == 0)
        return cli_usage_error(&cli_cmd_info, "no file given");
    for (i = 0; i < n_pos; i++) {
        gelos_take t;
        gelos_motive *mo;
        gelos_c3d *c;
        gelos_diag d;
        gelos_status st;
        gelos_capture_format fmt = gelos_ingest_detect(pos[i]);
        gelos_diag_init(&d);
        if (columns && fmt == GELOS_FORMAT_MOTIVE_CSV)
            fmt = GELOS_FORMAT_COLUMNS;
        st = load(pos[i], fmt, scale, columns, &t, &mo, &c, &d);
        if (st) {
            cli_report("info", st, &d);
            failed = 1;
        } else if (cli_flag(opts, "json")) {
            print_json(stdout, pos[i], fmt, &t, mo, c, &d);
        } else {
            print_text(stdout, pos[i], fmt, &t, mo, c);
        }
        if (!st || !cli_flag(opts, "json"))
            cli_print_warnings("info", &d);
        gelos_take_free(&t);
        gelos_motive_free(mo);
        gelos_c3d_free(c);
    }
    return failed ? CLI_FAILED : CLI_OK;
}
