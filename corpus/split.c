/* The test split (paper section 4.1): the takes kept out of training,
 * drawn once by segment and read back by every later stage. */
#include <string.h>

#include "gelos_corpus.h"

static uint64_t split_next(uint64_t *x)
{
    uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

gelos_status gelos_corpus_draw_split(const char *const *seqs, size_t n, size_t n_test,
                                     uint64_t seed, uint8_t *test, size_t *n_drawn)
{
    size_t *cand, nc = 0, i;
    uint64_t state = seed;
    cand = gelos_mallocarray(n ? n : 1, sizeof *cand);
    if (!cand)
        return GELOS_ERR_NOMEM;
    memset(test, 0, n);
    for (i = 0; i < n; i++) {
        int cat = gelos_seq_category(seqs[i]);
        if (cat == GELOS_SEQ_ABA || cat == GELOS_SEQ_CBC)
            cand[nc++] = i;
    }
    /* Fisher-Yates from the end; the first n_test candidates are drawn */
    for (i = nc; i > 1; i--) {
        size_t j = (size_t)(split_next(&state) % i), t = cand[i - 1];
        cand[i - 1] = cand[j];
        cand[j] = t;
    }
    /* never more than the paper's share of the candidates (19 of 147), so a
     * small corpus keeps laughs to train on; at least one of two or more */
    {
        size_t cap = nc * 19 / 147;
        if (cap == 0 && nc >= 2)
            cap = 1;
        *n_drawn = cap < n_test ? cap : n_test;
    }
    for (i = 0; i < *n_drawn; i++)
        test[cand[i]] = 1;
    gelos_free(cand);
    return GELOS_OK;
}
