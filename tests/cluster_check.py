#!/usr/bin/env python3
"""gelos's decision-tree clustering against a grower written here from the
formulas of hmm/gelos_hsmm.h alone: labels matched by fnmatch (HTK's '*'
and '?' are its own), every question's gain at every node as the
log-likelihood of the two sides minus the parent's, each from its own sums
(numpy), the tree grown depth first (the order does not change it).
Usage: cluster_check.py DATA, DATA as test_cluster --numpy writes it.
Prints ll_root, ll (leaves), nodes (each node's question in depth-first
order, NO before YES, -1 for a leaf) and leaf_of (each item's leaf)."""
import fnmatch
import math
import sys

try:
    import numpy as np
except ImportError:
    print("skipped: numpy is not installed (Debian python3-numpy)", file=sys.stderr)
    sys.exit(77)

with open(sys.argv[1]) as f:
    head = f.readline().split()
    n, dim, nq = int(head[0]), int(head[1]), int(head[2])
    min_occ, mdl = float(head[3]), float(head[4])
    floor = np.array([float(x) for x in f.readline().split()])
    questions = []
    for _ in range(nq):
        w = f.readline().split()
        questions.append(w[2:2 + int(w[1])])
    labels, occ, s1, s2 = [], [], [], []
    for _ in range(n):
        w = f.readline().split()
        labels.append(w[0])
        occ.append(float(w[1]))
        s1.append([float(x) for x in w[2:2 + dim]])
        s2.append([float(x) for x in w[2 + dim:2 + 2 * dim]])
occ, s1, s2 = np.array(occ), np.array(s1), np.array(s2)
match = np.array([[any(fnmatch.fnmatchcase(lab, p) for p in pats) for pats in questions]
                  for lab in labels], dtype=bool)


def log_lik(items):
    o = occ[items].sum()
    mu = s1[items].sum(axis=0) / o
    var = np.maximum(s2[items].sum(axis=0) / o - mu * mu, floor)
    return -0.5 * o * (np.log(2 * math.pi * var).sum() + dim)


root = np.arange(n)
threshold = mdl * 2 * dim * math.log(occ.sum())
nodes, leaf_of = [], np.full(n, -1)
leaves_ll = []


def grow(items):
    pos = items[occ[items] > 0]
    best, best_q = -math.inf, -1
    parent = log_lik(pos)
    for q in range(nq):
        yes, no = pos[match[pos, q]], pos[~match[pos, q]]
        if len(yes) == 0 or len(no) == 0:
            continue
        if occ[yes].sum() < min_occ or occ[no].sum() < min_occ:
            continue
        gain = log_lik(yes) + log_lik(no) - parent
        if gain > best:
            best, best_q = gain, q
    if best_q < 0 or not best > threshold:
        leaf_of[items] = len(leaves_ll)
        leaves_ll.append(parent)
        nodes.append(-1)
        return
    nodes.append(best_q)
    grow(items[~match[items, best_q]])
    grow(items[match[items, best_q]])


grow(root)
print("ll_root %.17g" % log_lik(root[occ > 0]))
print("ll %.17g" % sum(leaves_ll))
print("nodes " + " ".join(str(q) for q in nodes))
print("leaf_of " + " ".join(str(x) for x in leaf_of))
