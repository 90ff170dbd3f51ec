/* laugh_batch CORPUS OUT: one generated laugh per take of CORPUS, the
 * take's face labels and their times imposed (hts/face/labels/mono), blinks
 * on, seed = the take's index from 1, written to OUT/takes/<take>.c3d, so
 * 'gelos blinks OUT' measures the generated blinks as the corpus's were.
 * The models are loaded once (gelos generate would load them per take).
 * Prints the takes and frames written. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "gelos_c3d.h"
#include "gelos_htk.h"
#include "gelos_laugh.h"

static int fail(const char *what, const gelos_diag *d)
{
    fprintf(stderr, "laugh_batch: %s: %s%s%s\n", what, d->path, d->path[0] ? ": " : "", d->message);
    return 1;
}

int main(int argc, char **argv)
{
    gelos_laugh_models m;
    gelos_diag d;
    char *labs, *out, **names = NULL;
    size_t n = 0, i, frames = 0;
    int rc = 0;
    if (argc != 3) {
        fprintf(stderr, "usage: laugh_batch CORPUS OUT\n");
        return 2;
    }
    gelos_diag_init(&d);
    gelos_laugh_models_init(&m);
    labs = gelos_asprintf("%s/hts/face/labels/mono", argv[1]);
    out = gelos_asprintf("%s/takes", argv[2]);
    if (!labs || !out || gelos_list_names(labs, ".lab", &names, &n) || n == 0) {
        fprintf(stderr, "laugh_batch: no face labels in %s\n", labs ? labs : argv[1]);
        return 1;
    }
    mkdir(argv[2], 0777);
    mkdir(out, 0777);
    if (gelos_laugh_models_load(argv[1], &m, &d))
        return fail(argv[1], &d);
    for (i = 0; i < n && !rc; i++) {
        char *lp = gelos_asprintf("%s/%s.lab", labs, names[i]);
        char *cp = gelos_asprintf("%s/%s.c3d", out, names[i]);
        char seq[4096];
        size_t k, at = 0;
        gelos_htk_lab times;
        gelos_laugh_opts o;
        gelos_laugh g;
        gelos_htk_lab_init(&times);
        gelos_laugh_init(&g);
        gelos_laugh_opts_default(&o);
        if (!lp || !cp || gelos_htk_lab_read_path(lp, &times, &d))
            rc = fail(lp ? lp : "out of memory", &d);
        for (k = 0; !rc && k < times.n && at + 3 < sizeof seq; k++)
            at += (size_t)snprintf(seq + at, sizeof seq - at, "%s%s", k ? "-" : "",
                                   times.segs[k].label);
        o.face_times = &times;
        o.blinks = 1;
        o.seed = (uint64_t)i + 1;
        if (!rc && gelos_laugh_generate(&m, seq, &o, &g, &d))
            rc = fail(lp, &d);
        if (!rc && gelos_c3d_write_take_path(cp, &g.take, &d))
            rc = fail(cp, &d);
        frames += g.take.n_frames;
        gelos_laugh_free(&g);
        gelos_htk_lab_free(&times);
        gelos_free(lp);
        gelos_free(cp);
    }
    if (!rc)
        printf("laugh_batch: %zu laughs, %zu frames in %s\n", n, frames, out);
    gelos_list_free(names, n);
    gelos_laugh_models_free(&m);
    gelos_free(labs);
    gelos_free(out);
    return rc;
}
