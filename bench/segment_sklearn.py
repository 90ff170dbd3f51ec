#!/usr/bin/env python3
"""scikit-learn's side of bench/bench_segment.sh: PCA (full SVD) of the face
matrix gelos dumped, then GaussianMixture(3, 'full', 'k-means++') with the
same restarts and tolerance on PC1-PC2. Prints timings and the agreement of
its labels with gelos's (up to cluster order).
Usage: segment_sklearn.py DUMPDIR RESTARTS TOL"""
import itertools
import sys
import time

import numpy as np
from sklearn.decomposition import PCA
from sklearn.mixture import GaussianMixture


def load(path):
    b = open(path, "rb").read()
    rows = int.from_bytes(b[8:16], "little")
    cols = int.from_bytes(b[16:24], "little")
    return np.frombuffer(b[24:], dtype="<f8").reshape(rows, cols)


dump, restarts, tol = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
X = load(f"{dump}/face.f64")
t0 = time.time()
pca = PCA(svd_solver="full").fit(X)
pc12 = pca.transform(X)[:, :2]
t1 = time.time()
g = GaussianMixture(n_components=3, covariance_type="full", init_params="k-means++",
                    n_init=restarts, tol=tol, max_iter=500, random_state=0).fit(pc12)
labels = g.predict(pc12)
t2 = time.time()
ours = load(f"{dump}/gmm_component.f64")[:, 0].astype(int)
agree = max(float(np.mean(np.array(p)[ours] == labels)) for p in itertools.permutations(range(3)))
var = load(f"{dump}/face_variance.f64")[:, 0]
rel = np.max(np.abs(var / var.sum() - pca.explained_variance_ratio_) /
             np.maximum(pca.explained_variance_ratio_, 1e-300)
             * (pca.explained_variance_ratio_ > 1e-9))
print(f"sklearn_pca_s={t1 - t0:.3f} sklearn_gmm_s={t2 - t1:.3f} frames={X.shape[0]} "
      f"dims={X.shape[1]} label_agreement={100 * agree:.3f}% evr_max_rel_diff={rel:.3g}")
