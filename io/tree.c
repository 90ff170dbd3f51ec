/* Decision trees of a voice: a label's walk to its pdf, copy and release.
 * The data model is in gelos_voice.h. */
#include <string.h>

#include "gelos_voice.h"

int32_t gelos_tree_lookup(const gelos_tree *t, const gelos_hts_qset *qs, const char *label)
{
    size_t steps, x = 0;
    if (!t || !t->nodes || t->n_nodes == 0 || !label)
        return -1;
    /* a well-formed walk visits each node at most once: more steps than
     * nodes is a cycle */
    for (steps = 0; steps < t->n_nodes; steps++) {
        const gelos_tree_node *c = t->nodes + x;
        int32_t next;
        if (c->question == -1)
            return c->pdf >= 0 && (size_t)c->pdf < t->n_pdfs ? c->pdf : -1;
        if (c->question < 0 || !qs || (size_t)c->question >= qs->n)
            return -1;
        next = gelos_hts_question_match(&qs->q[c->question], label) ? c->yes : c->no;
        if (next < 0 || (size_t)next >= t->n_nodes)
            return -1;
        x = (size_t)next;
    }
    return -1;
}

void gelos_tree_free(gelos_tree *t)
{
    if (!t)
        return;
    gelos_free(t->nodes);
    t->nodes = NULL;
    t->n_nodes = 0;
    t->n_pdfs = 0;
}

gelos_status gelos_tree_copy(gelos_tree *out, const gelos_tree *t)
{
    gelos_tree_node *nodes = NULL;
    size_t n = t->n_nodes, n_pdfs = t->n_pdfs;
    if (n > 0) {
        if (!(nodes = gelos_mallocarray(n, sizeof *nodes))) {
            out->nodes = NULL;
            out->n_nodes = 0;
            out->n_pdfs = 0;
            return GELOS_ERR_NOMEM;
        }
        memcpy(nodes, t->nodes, n * sizeof *nodes);
    }
    out->nodes = nodes;
    out->n_nodes = n;
    out->n_pdfs = n_pdfs;
    return GELOS_OK;
}
