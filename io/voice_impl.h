/* Shared by io/voice.c and io/htsvoice.c, not installed: a growing byte
 * buffer, and the HTS text of a tree into one. */
#ifndef GELOS_VOICE_IMPL_H
#define GELOS_VOICE_IMPL_H

#include "gelos_voice.h"

/* Bytes appended at the end; `nomem` set (and nothing more appended) once
 * an allocation failed, so a writer checks once at the end. */
typedef struct gelos_vbuf {
    unsigned char *p;
    size_t n, cap;
    int nomem;
} gelos_vbuf;

void gelos_vbuf_free(gelos_vbuf *b);
void gelos_vbuf_put(gelos_vbuf *b, const void *data, size_t n);
void gelos_vbuf_str(gelos_vbuf *b, const char *s);
/* printf for integers and strings; numbers go through gelos_vbuf_num */
void gelos_vbuf_printf(gelos_vbuf *b, const char *fmt, ...) GELOS_PRINTF(2, 3);
/* x as gelos_fmt_double writes it */
void gelos_vbuf_num(gelos_vbuf *b, double x);

/* gelos_tree_write_hts into b. */
gelos_status gelos_tree_hts_text(gelos_vbuf *b, const gelos_tree *t, const gelos_hts_qset *qs,
                                 const char *pattern, const char *leaf_prefix, gelos_diag *d);

#endif
