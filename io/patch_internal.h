/* Shared by the patch writers (motive_patch.c, c3d_patch.c): not installed. */
#ifndef GELOS_PATCH_INTERNAL_H
#define GELOS_PATCH_INTERNAL_H

#include "gelos_core.h"

/* The whole file at `path` into a fresh buffer (*data, gelos_free), its
 * size in *n. GELOS_ERR_NOT_FOUND / GELOS_ERR_IO / GELOS_ERR_NOMEM. */
gelos_status gelos_patch_slurp(const char *path, unsigned char **data, size_t *n, gelos_diag *d);

#endif
