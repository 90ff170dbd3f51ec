/* gelos — ingest: turn capture files (Motive CSV, C3D, TRC, QTM TSV, plain
 * marker columns) and their WAVs into
 * one canonical take per utterance in a corpus folder.
 *
 *   CORPUS/takes/<name>.c3d   the take (gelos C3D: markers, head pose, flags)
 *   CORPUS/manifest.json      takes, sessions, rates, markers, dropouts
 *   CORPUS/ingest_report.txt  the same for a person
 */
#ifndef GELOS_INGEST_H
#define GELOS_INGEST_H

#include "gelos_headpose.h"
#include "gelos_take.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum gelos_capture_format {
    GELOS_FORMAT_UNKNOWN = 0,
    GELOS_FORMAT_MOTIVE_CSV,
    GELOS_FORMAT_C3D,
    GELOS_FORMAT_TRC,     /* .trc, or a file starting "PathFileType" */
    GELOS_FORMAT_QTM_TSV, /* .tsv starting "NO_OF_" */
    GELOS_FORMAT_COLUMNS  /* another .tsv, a .txt, or a .csv with opts->columns */
} gelos_capture_format;

/* Format of a file from its first bytes (C3D: byte 1 is 0x50; TRC:
 * "PathFileType"), falling back on its extension. */
GELOS_API gelos_capture_format gelos_ingest_detect(const char *path);
GELOS_API const char *gelos_capture_format_name(gelos_capture_format f);

/* Load one capture file as a take (lab frame). The take's name is the file
 * name without extension unless the file names itself. */
GELOS_API gelos_status gelos_ingest_load(const char *path, gelos_take *t, gelos_diag *d);

/* What one input file came to: called by gelos_ingest_run_opts once per
 * file, in order, with its own diagnostic (its error with the file's
 * location when st != GELOS_OK, and its warnings either way). */
typedef void (*gelos_ingest_file_fn)(void *ud, const char *path, gelos_status st,
                                     const gelos_diag *d);

typedef struct gelos_ingest_opts {
    const gelos_markerset *ms; /* map onto this set; NULL: raw takes, every marker
                                * in the lab frame (coordinates beyond 10 m are
                                * then a warning, not an error) */
    int keep_going;            /* write the takes that read even when others fail */
    double point_scale;        /* C3D: read the data with this scale, 0 = the file's
                                * (gelos_c3d_read_opts) */
    gelos_ingest_file_fn on_file;
    void *on_file_ud;
    const char *columns; /* plain columns: the options text of
                          * gelos_columns_opts_parse ("rate=120,units=m");
                          * given, .csv files are read as columns, not as
                          * Motive exports. NULL: not given */
} gelos_ingest_opts;

/* gelos_ingest_load with options (NULL = defaults; point_scale and columns
 * are used). */
GELOS_API gelos_status gelos_ingest_load_opts(const char *path, const gelos_ingest_opts *o,
                                              gelos_take *t, gelos_diag *d);

/* A capture file found among the inputs. */
typedef struct gelos_ingest_item {
    char *path;      /* capture file */
    char *stem;      /* utterance name */
    char *audio;     /* WAV with the same stem, or NULL */
    char *duplicate; /* same stem in another format (not used), or NULL */
    gelos_capture_format format;
} gelos_ingest_item;

typedef struct gelos_ingest_list {
    size_t n;
    gelos_ingest_item *items; /* sorted by stem */
} gelos_ingest_list;

/* Gather capture files from files and folders (folders are searched
 * recursively, skipping folders named "truth" and hidden ones, see
 * gelos_ingest_scan_excluding). When one
 * utterance exists as both Motive CSV and C3D, the CSV is used (it carries
 * the rigid body) and the other recorded as a duplicate. */
GELOS_API gelos_status gelos_ingest_scan(const char *const *inputs, size_t n_inputs,
                                         gelos_ingest_list *out, gelos_diag *d);
/* The same, leaving out folder `exclude` (the corpus being written; NULL:
 * none) wherever it is among the inputs. In every folder given, entries are
 * taken in name order, each real folder is read once (device and inode), a
 * symbolic link is followed only when it leads inside that folder, another
 * gelos corpus (manifest.json beside takes/) is skipped, and a file reached
 * under two names is read once; each skip is a warning in d. */
GELOS_API gelos_status gelos_ingest_scan_excluding(const char *const *inputs, size_t n_inputs,
                                                   const char *exclude, gelos_ingest_list *out,
                                                   gelos_diag *d);
GELOS_API void gelos_ingest_list_free(gelos_ingest_list *l);

typedef struct gelos_ingest_summary {
    size_t n_takes;
    size_t n_sessions;
    size_t n_frames;  /* over all takes */
    double seconds;   /* over all takes */
    size_t n_missing; /* missing marker samples over all takes */
    size_t n_samples; /* marker samples over all takes */
    size_t n_with_audio;
    size_t n_failed; /* input files that could not be read or mapped */
} gelos_ingest_summary;

/* Ingest every item into `corpus_dir`: each capture is mapped onto the
 * marker set `ms` and written as a canonical take (face markers in the head
 * frame, head pose per frame); with ms NULL, takes keep every marker in the
 * lab frame. When a file cannot be read or mapped (every input is still
 * tried, see gelos_ingest_run_opts), the corpus folder is left as it was:
 * takes are staged in a hidden folder and moved into takes/ only once every
 * input has been read.
 * `summary` may be NULL. */
GELOS_API gelos_status gelos_ingest_run(const gelos_ingest_list *l, const char *corpus_dir,
                                        const gelos_markerset *ms, gelos_progress_fn progress,
                                        void *ud, gelos_ingest_summary *summary, gelos_diag *d);

/* The same with options. Every input is read, whatever fails: each file's
 * outcome goes to o->on_file, and d gets every file's warnings and, when
 * some failed, "K of N capture files failed" with the first failure.
 * Without keep_going a failure leaves the corpus folder as it was (a folder
 * this call created is removed again); with it the takes that read are
 * written, with their manifest and report, and the call still returns the
 * first failure's status. `summary` (may be NULL) is filled either way. */
GELOS_API gelos_status gelos_ingest_run_opts(const gelos_ingest_list *l, const char *corpus_dir,
                                             const gelos_ingest_opts *o, gelos_progress_fn progress,
                                             void *ud, gelos_ingest_summary *summary,
                                             gelos_diag *d);

#ifdef __cplusplus
}
#endif
#endif
