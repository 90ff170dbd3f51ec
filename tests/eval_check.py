#!/usr/bin/env python3
"""gelos eval: the report's structure, finite numbers, intervals around their
point estimates, and the face RMSE and PC correlations of the first plotted
take recomputed with numpy from the C3D files eval wrote and segment's PCA.
Usage: eval_check.py CORPUS"""
import json
import math
import os
import struct
import sys

import numpy as np

corpus = sys.argv[1]
rep = json.load(open(os.path.join(corpus, "eval", "report.json")))
fail = 0


def check(ok, what):
    global fail
    fail += not ok
    print(("ok      " if ok else "FAILED  ") + what)


ids = [m["id"] for m in rep["methods"]]
check(ids == ["method1", "method2", "method3", "method4", "baseline_mean", "baseline_still"],
      f"methods {ids}")
bad = []
for m in rep["methods"]:
    for key, v in m["metrics"].items():
        for i, x in enumerate(v if isinstance(v, list) else [v]):
            if not all(math.isfinite(x[k]) for k in ("mean", "lo", "hi")) or \
               not x["lo"] - 1e-12 <= x["mean"] <= x["hi"] + 1e-12:
                bad.append(f"{m['id']}.{key}[{i}]")
check(not bad, "finite, lo <= mean <= hi " + " ".join(bad))
check(len(rep["takes"]) == rep["n_test"] > 0, f"{rep['n_test']} test takes")


def read_c3d(path):
    b = open(path, "rb").read()
    npt, nan_, first, last = struct.unpack_from("<HHHH", b, 2)
    start = struct.unpack_from("<H", b, 16)[0]
    n = last - first + 1
    per = 4 * npt + nan_
    a = np.frombuffer(b, "<f4", n * per, (start - 1) * 512).reshape(n, per)
    return a[:, :4 * npt].reshape(n, npt, 4)[:, :, :3].astype(float)


def read_pca(path):
    m = {}
    for line in open(path):
        w = line.split()
        if not w or w[0].startswith("#"):
            continue
        if w[0] == "pc":
            m.setdefault("pc", []).append([float(x) for x in w[2:]])
        elif w[0] in ("scale", "mean"):
            m[w[0]] = np.array([float(x) for x in w[1:]])
    return m


take = next(t for t in rep["takes"] if t["plotted"])
o = read_c3d(os.path.join(corpus, "eval", "c3d", take["name"] + ".original.c3d"))
g = read_c3d(os.path.join(corpus, "eval", "c3d", take["name"] + ".method3.c3d"))
rmse = np.sqrt(((g - o) ** 2).sum(axis=2).mean(axis=0)).mean()
want = take["method3"]["face_rmse_mm"]
check(abs(rmse - want) <= 1e-3 * max(1, want), f"{take['name']} method 3 face RMSE {rmse:.5f} mm "
      f"(numpy) against {want:.5f} (gelos)")
pca = read_pca(os.path.join(corpus, "segment", "pca_face.txt"))
P = np.array(pca["pc"][:rep["pcs"]])
po = (o.reshape(len(o), -1) * pca["scale"] - pca["mean"]) @ P.T
pg = (g.reshape(len(g), -1) * pca["scale"] - pca["mean"]) @ P.T
corr = [np.corrcoef(po[:, q], pg[:, q])[0, 1] for q in range(rep["pcs"])]
want = take["method3"]["face_pc_corr"]
check(max(abs(a - b) for a, b in zip(corr, want)) < 1e-3,
      "face PC correlations " + " ".join(f"{a:.4f}/{b:.4f}" for a, b in zip(corr, want)))
sys.exit(1 if fail else 0)
