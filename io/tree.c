/* Decision trees of a voice: lookup, release and copy (gelos_voice.h). */
#include <string.h>

#include "gelos_voice.h"

int32_t gelos_tree_lookup(const gelos_tree *t, const gelos_hts_qset *qs, const char *label)
{
    size_t steps, i = 0;
    if (!t || !t->nodes || t->n_nodes == 0)
        return -1;
    /* a well-formed tree reaches a leaf in fewer steps than it has nodes;
     * the bound keeps a cycle in a malformed one from looping forever */
    for (steps = 0; steps < t->n_nodes; steps++) {
        const gelos_tree_node *n = &t->nodes[i];
        int32_t next;
        if (n->question == -1)
            return n->pdf >= 0 && (size_t)n->pdf < t->n_pdfs ? n->pdf : -1;
        if (n->question < 0 || !qs || (size_t)n->question >= qs->n)
            return -1;
        next = gelos_hts_question_match(&qs->q[n->question], label) ? n->yes : n->no;
        if (next < 0 || (size_t)next >= t->n_nodes)
            return -1;
        i = (size_t)next;
    }
    return -1;
}

void gelos_tree_free(gelos_tree *t)
{
    if (!t)
        return;
    gelos_free(t->nodes);
    memset(t, 0, sizeof *t);
}

gelos_status gelos_tree_copy(gelos_tree *out, const gelos_tree *t)
{
    memset(out, 0, sizeof *out);
    if (t->n_nodes) {
        if (!(out->nodes = gelos_mallocarray(t->n_nodes, sizeof *out->nodes)))
            return GELOS_ERR_NOMEM;
        memcpy(out->nodes, t->nodes, t->n_nodes * sizeof *out->nodes);
    }
    out->n_nodes = t->n_nodes;
    out->n_pdfs = t->n_pdfs;
    return GELOS_OK;
}
