#!/usr/bin/env python3
"""gelos's HSMM forward-backward of one label against a brute-force
enumeration of every segmentation: for S states sharing L <= 12 frames in
order (each state 1..dmax[s] frames), every composition of L is weighed by
prod_s N(d_s; mu_s, v_s) prod_t exp(e[s][t]) directly, and the
log-likelihood, the state occupancies and the duration posteriors are
summed from them. Agreement to 1e-12.
Usage: hsmm_check.py HSMM_TOOL WORKDIR"""
import itertools
import math
import os
import subprocess
import sys

try:
    import numpy as np
except ImportError:
    print("skipped: numpy is not installed (Debian python3-numpy)")
    sys.exit(77)

tool, work = sys.argv[1], sys.argv[2]
os.makedirs(work, exist_ok=True)
rng = np.random.default_rng(11)
failures = 0
worst = 0.0


def compositions(L, S, dmax):
    for cut in itertools.combinations(range(1, L), S - 1):
        bounds = (0,) + cut + (L,)
        durs = [bounds[i + 1] - bounds[i] for i in range(S)]
        if all(durs[s] <= dmax[s] for s in range(S)):
            yield bounds, durs


def brute(e, mean, var, dmax):
    S, L = e.shape
    logw, segs = [], []
    for bounds, durs in compositions(L, S, dmax):
        w = 0.0
        for s in range(S):
            x = durs[s] - mean[s]
            w += -0.5 * (math.log(2 * math.pi) + math.log(var[s]) + x * x / var[s])
            w += e[s, bounds[s]:bounds[s + 1]].sum()
        logw.append(w)
        segs.append((bounds, durs))
    logw = np.array(logw)
    m = logw.max()
    ll = m + math.log(np.exp(logw - m).sum())
    post = np.exp(logw - ll)
    gamma = np.zeros((S, L))
    dpost = np.zeros((S, L))
    for p, (bounds, durs) in zip(post, segs):
        for s in range(S):
            gamma[s, bounds[s]:bounds[s + 1]] += p
            dpost[s, durs[s] - 1] += p
    return ll, gamma, dpost


cases = [(1, 1), (1, 5), (2, 2), (3, 7), (5, 5), (5, 12), (3, 12), (4, 12), (7, 12), (2, 12)]
for case, (S, L) in enumerate(cases * 3):
    e = rng.normal(size=(S, L)) * 3 - 2
    mean = rng.uniform(1, 5, size=S)
    var = np.exp(rng.normal(size=S))
    dmax = rng.integers(max(1, -(-L // S)), L + 1, size=S) if case % 2 else np.full(S, L)
    if dmax.sum() < L:
        dmax[:] = L
    with open(f"{work}/in.f64", "wb") as f:
        np.concatenate([[S, L], e.ravel(), mean, var, dmax.astype(float)]).astype("<f8").tofile(f)
    subprocess.run([tool, f"{work}/in.f64", f"{work}/out.f64"], check=True)
    out = np.fromfile(f"{work}/out.f64", dtype="<f8")
    g_ll, g_gamma, g_dpost = out[0], out[1:1 + S * L].reshape(S, L), out[1 + S * L:].reshape(S, L)
    ll, gamma, dpost = brute(e, mean, var, dmax)
    err = max(abs(g_ll - ll) / max(1.0, abs(ll)), np.abs(g_gamma - gamma).max(),
              np.abs(g_dpost - dpost).max())
    worst = max(worst, err)
    if not err <= 1e-12:
        failures += 1
        print(f"case S={S} L={L} dmax={list(dmax)}: differs by {err:.3g}")

print(f"hsmm_check: {len(cases) * 3} labels, largest difference {worst:.3g}")
sys.exit(1 if failures else 0)
