/* Classes and their runs, shared by the stages that read face labels
 * (segment writes them, annotate and eval read them): class names, runs
 * of equal classes, "A-B-A" sequences and their Table 2 rows, HTK label
 * files of the runs. */
#include <math.h>
#include <string.h>

#include "gelos_corpus.h"

const char *gelos_class_name(int cls)
{
    switch (cls) {
    case GELOS_CLASS_A:
        return "A";
    case GELOS_CLASS_B:
        return "B";
    case GELOS_CLASS_C:
        return "C";
    }
    return "?";
}

size_t gelos_seg_runs(const uint8_t *cls, size_t n, gelos_seg_run *runs, size_t max)
{
    size_t i, nr = 0, start = 0;
    for (i = 1; i <= n; i++) {
        if (i < n && cls[i] == cls[start])
            continue;
        if (n == 0)
            break;
        if (nr < max) {
            runs[nr].cls = cls[start];
            runs[nr].start = start;
            runs[nr].end = i;
        }
        nr++;
        start = i;
    }
    return nr;
}

void gelos_seg_sequence(const uint8_t *cls, size_t n, char *buf, size_t size)
{
    size_t i, k = 0;
    if (size == 0)
        return;
    buf[0] = '\0';
    for (i = 0; i < n; i++) {
        if (i > 0 && cls[i] == cls[i - 1])
            continue;
        if (k > 0 && k + 1 < size)
            buf[k++] = '-';
        if (k + 1 < size)
            buf[k++] = gelos_class_name(cls[i])[0];
    }
    buf[k < size ? k : size - 1] = '\0';
}

gelos_status gelos_seg_to_lab(const uint8_t *cls, size_t n, double rate, gelos_htk_lab *lab)
{
    size_t i, start = 0;
    gelos_htk_lab_init(lab);
    if (!(rate > 0))
        return GELOS_ERR_INVALID;
    for (i = 1; i <= n; i++) {
        gelos_status st;
        long long a, b;
        if (i < n && cls[i] == cls[start])
            continue;
        a = llround((double)start / rate * (double)GELOS_HTK_UNITS_PER_SECOND);
        b = llround((double)i / rate * (double)GELOS_HTK_UNITS_PER_SECOND);
        st = gelos_htk_lab_add(lab, a, b, gelos_class_name(cls[start]));
        if (st) {
            gelos_htk_lab_free(lab);
            return st;
        }
        start = i;
    }
    return GELOS_OK;
}

static int class_of_label(const char *s)
{
    if (strcmp(s, "A") == 0)
        return GELOS_CLASS_A;
    if (strcmp(s, "B") == 0)
        return GELOS_CLASS_B;
    if (strcmp(s, "C") == 0)
        return GELOS_CLASS_C;
    return -1;
}

gelos_status gelos_seg_from_lab(const gelos_htk_lab *lab, double rate, uint8_t *cls, size_t n,
                                gelos_diag *d)
{
    size_t i, s = 0;
    if (lab->n == 0)
        return gelos_diag_set(d, GELOS_ERR_FORMAT, "", 0, 0, -1, "label file has no segment");
    for (i = 0; i < lab->n; i++)
        if (class_of_label(lab->segs[i].label) < 0 || lab->segs[i].start < 0)
            return gelos_diag_set(d, GELOS_ERR_FORMAT, "", i + 1, 0, -1,
                                  "expected a timed segment labelled A, B or C, found '%s'",
                                  lab->segs[i].label);
    for (i = 0; i < n; i++) {
        long long t = llround(((double)i + 0.5) / rate * (double)GELOS_HTK_UNITS_PER_SECOND);
        while (s + 1 < lab->n && t >= lab->segs[s].end)
            s++;
        cls[i] = (uint8_t)class_of_label(lab->segs[s].label);
    }
    return GELOS_OK;
}

int gelos_seq_category(const char *seq)
{
    if (strcmp(seq, "A") == 0)
        return GELOS_SEQ_A;
    if (strcmp(seq, "A-B-A") == 0)
        return GELOS_SEQ_ABA;
    if (strcmp(seq, "C") == 0)
        return GELOS_SEQ_C;
    if (strcmp(seq, "C-B-C") == 0)
        return GELOS_SEQ_CBC;
    return GELOS_SEQ_OTHER;
}

const char *gelos_seq_category_name(int cat)
{
    switch (cat) {
    case GELOS_SEQ_A:
        return "A";
    case GELOS_SEQ_ABA:
        return "A-B-A";
    case GELOS_SEQ_C:
        return "C";
    case GELOS_SEQ_CBC:
        return "C-B-C";
    case GELOS_SEQ_OTHER:
        return "other";
    }
    return "?";
}
