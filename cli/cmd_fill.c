/* gelos fill: the gap filler on any marker file, changing nothing else. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gelos_c3d.h"
#include "gelos_clean.h"
#include "gelos_ingest.h"
#include "gelos_markerset.h"
#include "gelos_motive.h"
#include "gelos_trc.h"
#include "gelos_text.h"

const cli_cmd cli_cmd_fill = {
    "fill",
    "fill [options] IN.c3d|IN.csv|IN.trc|IN.tsv -o OUT.c3d|OUT.csv|OUT.trc",
    "fill the gaps of a marker file and change nothing else",
    "A Motive CSV into a .csv, or a C3D into a .c3d, comes out as the input file with\n"
    "only its missing marker samples filled and every other byte copied: Motive's\n"
    "empty or NaN X, Y, Z cells of Marker columns get numbers in their column's\n"
    "style (header, rigid bodies, rigid-body markers, IDs, units, line ends and\n"
    "frame numbers untouched); a C3D's invalid point records get the values in the\n"
    "file's own encoding, residual 0 (analog data, events and parameters untouched).\n"
    "Other pairs (TRC, QTM TSV, columns, or another output format) are written anew\n"
    "with the same markers and frames (a C3D in gelos's layout, filled samples\n"
    "flagged in its GELOS group). Gaps longer than --max-gap and frames with every\n"
    "marker lost stay missing; markers the model cannot be learned with are filled by\n"
    "a spline, with a warning. With --markerset the face markers are filled in the\n"
    "head frame (the head pose solved from the head markers or the rigid body), and\n"
    "missing head markers are placed rigidly; without it every marker is filled in\n"
    "the file's frame.",
    cmd_fill,
};

static int ends_with(const char *s, const char *suf)
{
    size_t a = strlen(s), b = strlen(suf), i;
    if (a < b)
        return 0;
    for (i = 0; i < b; i++) {
        char c = s[a - b + i];
        if (c >= 'A' && c <= 'Z')
            c = (char)(c - 'A' + 'a');
        if (c != suf[i])
            return 0;
    }
    return 1;
}

/* Fill `raw` (lab frame) through the head frame of marker set `ms`. */
static gelos_status fill_with_markerset(gelos_take *raw, const gelos_markerset *ms,
                                        const gelos_clean_opts *o, gelos_fill_method method,
                                        gelos_fill_stats *fs, size_t *n_head_filled, gelos_diag *d)
{
    gelos_take can;
    long face_idx[512], head_idx[64];
    size_t i, f, k;
    gelos_status st;
    memset(&can, 0, sizeof can);
    *n_head_filled = 0;
    if (ms->n_face > 512 || ms->n_head > 64)
        return gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, "", 0, 0, -1, "marker set too large");
    if ((st = gelos_markerset_map(ms, raw, face_idx, head_idx, d)) != GELOS_OK)
        return st;
    if ((st = gelos_ingest_canonical(ms, raw, &can, NULL, d)) != GELOS_OK)
        return st;
    if ((st = gelos_fill_take(&can, o, method, NULL, fs, d)) != GELOS_OK)
        goto done;
    for (i = 0; i < ms->n_face; i++) {
        size_t rm;
        if (face_idx[i] < 0)
            continue;
        rm = (size_t)face_idx[i];
        for (f = 0; f < raw->n_frames && f < can.n_frames; f++) {
            double p[3];
            size_t ci = f * can.n_markers + i;
            if (raw->mask[f * raw->n_markers + rm] || !can.mask[ci] || !can.head_mask[f])
                continue;
            gelos_quat_rotate(can.head_quat + f * 4, gelos_take_xyz(&can, f, i), p);
            for (k = 0; k < 3; k++)
                p[k] += can.head_pos[f * 3 + k];
            gelos_take_set_sample(raw, f, rm, p, GELOS_SAMPLE_FILLED);
        }
    }
    /* head markers: rigid in the head frame, so placed from the pose */
    for (i = 0; i < ms->n_head; i++) {
        size_t rm, n = 0;
        double ref[3] = {0, 0, 0};
        if (head_idx[i] < 0)
            continue;
        rm = (size_t)head_idx[i];
        for (f = 0; f < raw->n_frames && f < can.n_frames; f++) {
            double v[3], qi[4], loc[3];
            if (!raw->mask[f * raw->n_markers + rm] || !can.head_mask[f])
                continue;
            for (k = 0; k < 3; k++)
                v[k] = gelos_take_xyz(raw, f, rm)[k] - can.head_pos[f * 3 + k];
            qi[0] = can.head_quat[f * 4];
            for (k = 1; k < 4; k++)
                qi[k] = -can.head_quat[f * 4 + k];
            gelos_quat_rotate(qi, v, loc);
            for (k = 0; k < 3; k++)
                ref[k] += loc[k];
            n++;
        }
        if (!n)
            continue;
        for (k = 0; k < 3; k++)
            ref[k] /= (double)n;
        for (f = 0; f < raw->n_frames && f < can.n_frames; f++) {
            double p[3];
            if (raw->mask[f * raw->n_markers + rm] || !can.head_mask[f])
                continue;
            gelos_quat_rotate(can.head_quat + f * 4, ref, p);
            for (k = 0; k < 3; k++)
                p[k] += can.head_pos[f * 3 + k];
            gelos_take_set_sample(raw, f, rm, p, GELOS_SAMPLE_FILLED);
            (*n_head_filled)++;
        }
    }
done:
    gelos_take_free(&can);
    return st;
}

/* The --method name as a fill method; -1 for a name not known. */
static int parse_method(const char *meth, gelos_fill_method *method)
{
    if (strcmp(meth, "auto") == 0)
        *method = GELOS_FILL_AUTO;
    else if (strcmp(meth, "linear") == 0)
        *method = GELOS_FILL_LINEAR;
    else if (strcmp(meth, "cubic") == 0)
        *method = GELOS_FILL_CUBIC;
    else if (strcmp(meth, "donor") == 0)
        *method = GELOS_FILL_DONOR;
    else if (strcmp(meth, "model") == 0)
        *method = GELOS_FILL_MODEL;
    else
        return -1;
    return 0;
}

/* What a patched file says of itself: patched when the input file was
 * copied with only its missing samples filled, n_missing and n_written its
 * missing samples and those filled. */
typedef struct patch_counts {
    int patched;
    size_t n_missing, n_written;
} patch_counts;

/* The filled take t of input file in (format fmt, C3D points read with
 * point_scale) to out: patched into a copy of the input when the formats
 * allow (pc->patched), else written anew in out's format. */
static gelos_status write_filled(const char *in, gelos_capture_format fmt, double point_scale,
                                 const gelos_take *t, const char *out, patch_counts *pc,
                                 gelos_diag *d)
{
    gelos_status st;
    memset(pc, 0, sizeof *pc);
    if (fmt == GELOS_FORMAT_MOTIVE_CSV && ends_with(out, ".csv")) {
        gelos_motive_patch_stats ps;
        if ((st = gelos_motive_patch_path(in, t, out, &ps, d)) != GELOS_OK)
            return st;
        pc->patched = 1;
        pc->n_missing = ps.n_missing;
        pc->n_written = ps.n_written;
        return GELOS_OK;
    }
    if (fmt == GELOS_FORMAT_C3D && !ends_with(out, ".csv") && !ends_with(out, ".trc")) {
        gelos_c3d_patch_stats ps;
        gelos_c3d_read_opts co;
        memset(&co, 0, sizeof co);
        co.point_scale = point_scale;
        if ((st = gelos_c3d_patch_path(in, &co, t, out, &ps, d)) != GELOS_OK)
            return st;
        pc->patched = 1;
        pc->n_missing = ps.n_missing;
        pc->n_written = ps.n_written;
        return GELOS_OK;
    }
    if (ends_with(out, ".csv"))
        return gelos_motive_write_take_path(out, t, NULL, d);
    if (ends_with(out, ".trc"))
        return gelos_trc_write_take_path(out, t, NULL, d);
    return gelos_c3d_write_take_path(out, t, d);
}

/* The summary line: what was filled, by what, and what was left. before
 * and after are the take's missing samples around the fill. */
static void print_summary(const char *in, const char *out, const patch_counts *pc,
                          const gelos_fill_stats *fs, const gelos_clean_opts *o, size_t before,
                          size_t after, size_t head_filled)
{
    if (pc->patched)
        /* the file's own samples: a Motive take also holds rigid-body
         * markers and the frames of absent frame numbers, never written */
        printf("fill: %s -> %s: %zu of %zu missing marker samples filled, %zu left missing "
               "(filler: %zu by spline, %zu in %zu window%s%s; left %zu in gaps over %.3g s, "
               "%zu in frames with every marker lost, %zu other); nothing else changed\n",
               in, out, pc->n_written, pc->n_missing, pc->n_missing - pc->n_written,
               fs->n_filled_spline, fs->n_filled_solve, fs->n_windows,
               fs->n_windows == 1 ? "" : "s", head_filled ? ", head markers placed rigidly" : "",
               fs->n_left_long, o->max_gap_s, fs->n_left_face_lost, fs->n_left_other);
    else
        printf("fill: %s -> %s: %zu of %zu missing samples filled (%zu by spline, %zu in %zu "
               "window%s%s), %zu left missing (%zu in gaps over %.3g s, %zu in frames with "
               "every marker lost, %zu other)\n",
               in, out, before - after, before, fs->n_filled_spline, fs->n_filled_solve,
               fs->n_windows, fs->n_windows == 1 ? "" : "s",
               head_filled ? ", head markers placed rigidly" : "", after, fs->n_left_long,
               o->max_gap_s, fs->n_left_face_lost, fs->n_left_other);
}

int cmd_fill(int argc, char **argv)
{
    cli_opt opts[] = {
        {"output", 'o', "OUT", "file to write (.c3d, .csv or .trc)", NULL, NULL, 0},
        {"columns", 0, "SPEC", CLI_COLUMNS_HELP, NULL, NULL, 0},
        {"markerset", 'm', "NAME|FILE", "fill face markers in the head frame of this marker set",
         NULL, NULL, 0},
        {"max-gap", 0, "SECONDS", "longest gap filled", "2", NULL, 0},
        {"method", 0, "NAME", "auto, linear, cubic, donor or model", "auto", NULL, 0},
        {"point-scale", 0, "S",
         "C3D: read coordinates with this scale instead of the file's (< 0: float data)", NULL,
         NULL, 0},
        {NULL, 0, NULL, NULL, NULL, NULL, 0},
    };
    const char *pos[1], *out, *meth;
    int n_pos, r;
    gelos_take t;
    gelos_markerset ms;
    gelos_clean_opts o;
    gelos_ingest_opts io;
    gelos_fill_stats fs;
    gelos_fill_method method = GELOS_FILL_AUTO;
    gelos_diag d;
    gelos_status st;
    size_t before, after, head_filled = 0;
    gelos_capture_format fmt;
    patch_counts pc;
    double v;

    r = cli_parse(&cli_cmd_fill, opts, argc, argv, pos, 1, &n_pos);
    if (r)
        return r < 0 ? CLI_OK : r;
    if (n_pos != 1)
        return cli_usage_error(&cli_cmd_fill, "exactly one input file is needed");
    out = cli_get(opts, "output");
    if (!out)
        return cli_usage_error(&cli_cmd_fill, "an output file is needed (-o OUT)");
    gelos_clean_opts_default(&o);
    if (gelos_span_to_double(gelos_span_cstr(cli_get(opts, "max-gap")), &v) != 0 || !(v >= 0))
        return cli_usage_error(&cli_cmd_fill, "--max-gap expects seconds >= 0");
    o.max_gap_s = v;
    meth = cli_get(opts, "method");
    if (parse_method(meth, &method) != 0)
        return cli_usage_error(&cli_cmd_fill, "unknown --method \"%s\"", meth);

    memset(&io, 0, sizeof io);
    if ((r = cli_get_point_scale(&cli_cmd_fill, opts, &io.point_scale)) != 0)
        return r;
    if ((r = cli_get_columns(&cli_cmd_fill, opts, &io.columns)) != 0)
        return r;
    gelos_diag_init(&d);
    memset(&t, 0, sizeof t);
    memset(&ms, 0, sizeof ms);
    if ((st = gelos_ingest_load_opts(pos[0], &io, &t, &d)) != GELOS_OK)
        goto fail;
    before = gelos_take_count_missing(&t);
    if (cli_get(opts, "markerset")) {
        if ((st = gelos_markerset_load(cli_get(opts, "markerset"), &ms, &d)) != GELOS_OK)
            goto fail;
        st = fill_with_markerset(&t, &ms, &o, method, &fs, &head_filled, &d);
    } else {
        st = gelos_fill_take(&t, &o, method, NULL, &fs, &d);
    }
    if (st)
        goto fail;
    after = gelos_take_count_missing(&t);
    fmt = io.columns ? GELOS_FORMAT_COLUMNS : gelos_ingest_detect(pos[0]);
    if ((st = write_filled(pos[0], fmt, io.point_scale, &t, out, &pc, &d)))
        goto fail;
    cli_print_warnings("fill", &d);
    print_summary(pos[0], out, &pc, &fs, &o, before, after, head_filled);
    gelos_markerset_free(&ms);
    gelos_take_free(&t);
    return CLI_OK;
fail:
    cli_report("fill", st, &d);
    gelos_markerset_free(&ms);
    gelos_take_free(&t);
    return CLI_FAILED;
}
