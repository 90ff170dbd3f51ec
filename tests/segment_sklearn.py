#!/usr/bin/env python3
"""gelos segment against scikit-learn on the same matrices.

  segment_sklearn.py GELOS TMPDIR          make a synthetic corpus, segment it with
                                           --dump, compare (the CTest test)
  segment_sklearn.py --compare DUMPDIR N   compare an existing dump made with N restarts

PCA: sklearn.decomposition.PCA (SVD of the centred matrix) on the face matrix
and on the scaled head matrix; explained_variance_ratio_ must match gelos's
eigenvalues to 1e-6 relative (components holding at least 1e-9 of the
variance), the means to 1e-12 of the data's scale, and every component whose
variance stands apart from its neighbours' (relative gap above 1e-3, at least
1e-6 of the variance) must equal scikit-learn's up to sign within
1e-7 / gap; the face scores of PC1-PC4 gelos dumped for every frame must
equal scikit-learn's transform up to each component's sign within 1e-9 of
the largest score. GMM: sklearn.mixture.GaussianMixture(3, 'full',
'k-means++', same restarts and tol) on the PC1-PC2 matrix gelos fitted;
labels must agree on >= 99.5 % of frames under the best permutation of the
clusters, and under that permutation the weights, means and covariances
must agree within 1e-4 (relative to the largest of each; both stop at the
same tol, so the optima agree to about 1e-5), the mean log-likelihood per
frame (lower bound) within 1e-8 relative.
Exit 0 pass, 1 fail, 77 skipped (python3, numpy or scikit-learn absent).
"""
import itertools
import os
import subprocess
import sys


def need_sklearn():
    try:
        import numpy  # noqa: F401
        import sklearn  # noqa: F401
        return
    except ImportError:
        pass
    # a Python of its own on PATH (pyenv, venv) may lack Debian's packages
    for py in ("/usr/bin/python3",):
        if os.path.exists(py) and os.path.realpath(py) != os.path.realpath(sys.executable) \
                and not os.environ.get("GELOS_SKLEARN_REEXEC"):
            r = subprocess.run([py, "-c", "import numpy, sklearn"], capture_output=True)
            if r.returncode == 0:
                os.environ["GELOS_SKLEARN_REEXEC"] = "1"
                os.execv(py, [py] + sys.argv)
    print("skipped: python3 with numpy and scikit-learn not found "
          "(Debian: apt-get install python3-sklearn)")
    sys.exit(77)


def load(path):
    import numpy as np
    with open(path, "rb") as f:
        b = f.read()
    if b[:8] != b"GELOSMAT":
        raise SystemExit(f"{path}: not a gelos matrix dump")
    rows = int.from_bytes(b[8:16], "little")
    cols = int.from_bytes(b[16:24], "little")
    return np.frombuffer(b[24:], dtype="<f8").reshape(rows, cols)


def compare(dump, restarts, tol=1e-6):
    import time
    import numpy as np
    from sklearn.decomposition import PCA
    from sklearn.mixture import GaussianMixture

    ok = True
    t0 = time.time()
    for name, X, var in (("face", load(f"{dump}/face.f64"), load(f"{dump}/face_variance.f64")[:, 0]),
                         ("head", load(f"{dump}/head.f64") * load(f"{dump}/head_scale.f64")[:, 0],
                          load(f"{dump}/head_variance.f64")[:, 0])):
        p = PCA(svd_solver="full").fit(X)
        ours = var / var.sum()
        theirs = p.explained_variance_ratio_
        keep = theirs >= 1e-9
        rel = np.abs(ours[keep] - theirs[keep]) / theirs[keep]
        rel_ev = np.abs(var[keep] - p.explained_variance_[keep]) / p.explained_variance_[keep]
        print(f"PCA {name}: {X.shape[0]} x {X.shape[1]}; explained variance ratio, largest "
              f"relative difference {rel.max():.3g} (variances {rel_ev.max():.3g}); "
              f"PC1 {100 * theirs[0]:.3f} %")
        if rel.max() > 1e-6:
            print(f"FAIL: PCA {name} differs from scikit-learn by more than 1e-6 relative")
            ok = False
        mean = load(f"{dump}/{name}_mean.f64")[:, 0]
        dmean = np.abs(mean - p.mean_).max() / max(np.abs(X).max(), 1e-300)
        if dmean > 1e-12:
            print(f"FAIL: PCA {name} mean differs from scikit-learn's by {dmean:.3g} of the data")
            ok = False
        comp = load(f"{dump}/{name}_components.f64")
        ev = p.explained_variance_
        worst, checked = 0.0, 0
        for c in range(min(comp.shape[0], len(ev))):
            if ev[c] < 1e-6 * ev.sum():
                break
            gap = min(abs(ev[c] - ev[j]) for j in (c - 1, c + 1) if 0 <= j < len(ev)) / ev[c]
            if gap <= 1e-3:
                continue
            sign = 1.0 if comp[c] @ p.components_[c] >= 0 else -1.0
            err = np.abs(sign * comp[c] - p.components_[c]).max()
            checked += 1
            worst = max(worst, err * gap)
            if err > 1e-7 / gap:
                print(f"FAIL: PCA {name} component {c + 1} differs from scikit-learn's by {err:.3g} "
                      f"(relative eigenvalue gap {gap:.3g})")
                ok = False
        print(f"PCA {name}: mean within {dmean:.3g}; {checked} components equal up to sign, "
              f"largest difference x gap {worst:.3g}")
        if checked == 0:
            print(f"FAIL: PCA {name}: no component was compared")
            ok = False
        if name == "face":
            ours_pc = load(f"{dump}/pc1_4.f64")
            theirs_pc = p.transform(X)[:, :4]
            sgn = np.sign(np.sum(ours_pc * theirs_pc, axis=0))
            derr = np.abs(ours_pc * sgn - theirs_pc).max() / np.abs(theirs_pc).max()
            print(f"PCA face scores PC1-PC4 of {X.shape[0]} frames: largest difference {derr:.3g} "
                  f"of the largest score")
            if derr > 1e-9:
                print("FAIL: face PC scores differ from scikit-learn's transform")
                ok = False
    t_pca = time.time() - t0
    pc12 = load(f"{dump}/pc12.f64")
    ours = load(f"{dump}/gmm_component.f64")[:, 0].astype(int)
    t0 = time.time()
    g = GaussianMixture(n_components=3, covariance_type="full", init_params="k-means++",
                        n_init=restarts, tol=tol, max_iter=500, random_state=0).fit(pc12)
    theirs = g.predict(pc12)
    t_gmm = time.time() - t0
    best, bperm = 0.0, None
    for perm in itertools.permutations(range(3)):
        a = float(np.mean(np.array(perm)[ours] == theirs))
        if a > best:
            best, bperm = a, perm
    print(f"GMM: {pc12.shape[0]} frames, {restarts} restarts; labels identical up to cluster "
          f"order on {100 * best:.3f} % of frames (scikit-learn lower bound {g.lower_bound_:.6f})")
    if best < 0.995:
        print("FAIL: GMM labels agree on less than 99.5 % of frames")
        ok = False
    # our component c is scikit-learn's bperm[c]
    order = np.argsort(np.array(bperm))
    w = load(f"{dump}/gmm_weights.f64")[:, 0][order]
    mu = load(f"{dump}/gmm_means.f64")[order]
    cov = load(f"{dump}/gmm_covs.f64").reshape(3, 2, 2)[order]
    lb = float(load(f"{dump}/gmm_lower_bound.f64")[0, 0])
    dw = np.abs(w - g.weights_).max() / g.weights_.max()
    dmu = np.abs(mu - g.means_).max() / np.abs(g.means_).max()
    dcov = np.abs(cov - g.covariances_).max() / np.abs(g.covariances_).max()
    dlb = abs(lb - g.lower_bound_) / abs(g.lower_bound_)
    print(f"GMM parameters against scikit-learn's: weights {dw:.3g}, means {dmu:.3g}, "
          f"covariances {dcov:.3g} (relative to the largest); lower bound {lb:.9f} against "
          f"{g.lower_bound_:.9f} ({dlb:.3g} relative)")
    for what, v, bound in (("weights", dw, 1e-4), ("means", dmu, 1e-4),
                           ("covariances", dcov, 1e-4), ("lower bound", dlb, 1e-8)):
        if not v <= bound:
            print(f"FAIL: GMM {what} differ from scikit-learn's by {v:.3g} (bound {bound:g})")
            ok = False
    print(f"scikit-learn time: PCA {t_pca:.2f} s, GMM {t_gmm:.2f} s")
    return ok


def main():
    need_sklearn()
    if len(sys.argv) >= 3 and sys.argv[1] == "--compare":
        restarts = int(sys.argv[3]) if len(sys.argv) > 3 else 10
        sys.exit(0 if compare(sys.argv[2], restarts) else 1)
    if len(sys.argv) != 3:
        print(__doc__)
        sys.exit(2)
    gelos, tmp = sys.argv[1], os.path.join(sys.argv[2], "segment_sklearn")
    raw, corpus, dump = f"{tmp}/raw", f"{tmp}/corpus", f"{tmp}/dump"

    def run(*args):
        r = subprocess.run([gelos, *args], capture_output=True, text=True)
        if r.returncode != 0:
            print(r.stdout, r.stderr)
            raise SystemExit(f"FAIL: gelos {' '.join(args)} exited {r.returncode}")
        return r.stdout

    run("synth", "-n", "40", "-s", "11", "--no-audio", "-o", raw)
    run("ingest", raw, "-o", corpus)
    run("segment", corpus, "--source", "takes", "--restarts", "4", "--no-pictures",
        "--dump", dump)
    sys.exit(0 if compare(dump, 4) else 1)


if __name__ == "__main__":
    main()
