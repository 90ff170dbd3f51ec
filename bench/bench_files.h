/* gelos benchmarks — the files of a folder that end in an extension
 * (case-insensitive), as "DIR/NAME" strings in name order (malloc'd; the
 * caller frees them and the array), or NULL when the folder cannot be
 * opened. Shared by the bench programs. */
#ifndef GELOS_BENCH_FILES_H
#define GELOS_BENCH_FILES_H

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static inline int bench_cmp_str(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

static inline char **bench_list_files(const char *dir, const char *ext, size_t *n)
{
    DIR *dp = opendir(dir);
    struct dirent *e;
    char **v = NULL;
    size_t cap = 0;
    *n = 0;
    if (!dp)
        return NULL;
    while ((e = readdir(dp)) != NULL) {
        size_t len = strlen(e->d_name);
        if (len <= strlen(ext) || strcasecmp(e->d_name + len - strlen(ext), ext) != 0)
            continue;
        if (*n == cap) {
            cap = cap ? cap * 2 : 256;
            v = realloc(v, cap * sizeof *v);
        }
        v[*n] = malloc(strlen(dir) + len + 2);
        sprintf(v[*n], "%s/%s", dir, e->d_name);
        (*n)++;
    }
    closedir(dp);
    qsort(v, *n, sizeof *v, bench_cmp_str);
    return v;
}

#endif
