#!/usr/bin/env python3
"""gelos's MLPG against two independent solutions of the same problem:
numpy's dense solve of (W' U^-1 W) c = W' U^-1 mu, with W built here from
the windows and the boundary rule of hmm/gelos_hmm.h (a dynamic window that
reaches outside the sequence is not used), on every frame; and SPTK's mlpg
(its own recursive solver and its own boundary handling, in float) on the
frames away from both ends.
Usage: mlpg_check.py MLPG_TOOL WORKDIR"""
import os
import shutil
import subprocess
import sys

try:
    import numpy as np
except ImportError:
    print("skipped: numpy is not installed (Debian python3-numpy)")
    sys.exit(77)

tool, work = sys.argv[1], sys.argv[2]
os.makedirs(work, exist_ok=True)
WINS = [np.array([1.0]), np.array([-0.5, 0.0, 0.5]), np.array([1.0, -2.0, 1.0])]
rng = np.random.default_rng(7)
failures = 0


def dense(mean, ivar, T, dim):
    out = np.zeros((T, dim))
    for d in range(dim):
        rows, mu, iv = [], [], []
        for t in range(T):
            for k, w in enumerate(WINS):
                h = len(w) // 2
                if t - h < 0 or t + h >= T:
                    continue
                r = np.zeros(T)
                r[t - h:t + h + 1] = w
                rows.append(r)
                mu.append(mean[t, k * dim + d])
                iv.append(ivar[t, k * dim + d])
        W = np.array(rows)
        iv = np.array(iv)
        A = W.T @ (iv[:, None] * W)
        b = W.T @ (iv * np.array(mu))
        out[:, d] = np.linalg.solve(A, b)
    return out


def gelos(mean, ivar, T, dim):
    mean.astype("<f8").tofile(f"{work}/mean.f64")
    ivar.astype("<f8").tofile(f"{work}/ivar.f64")
    subprocess.run([tool, str(T), str(dim), f"{work}/mean.f64", f"{work}/ivar.f64",
                    f"{work}/out.f64"], check=True)
    return np.fromfile(f"{work}/out.f64", dtype="<f8").reshape(T, dim)


for case, (T, dim) in enumerate([(1, 1), (2, 1), (3, 2), (50, 4), (400, 4)]):
    mean = rng.normal(size=(T, 3 * dim)) * 5
    var = np.exp(rng.normal(size=(T, 3 * dim)))
    ivar = 1.0 / var
    if case == 4:
        ivar[100:140, dim:] = 0.0  # dynamic constraints switched off for a stretch
    g = gelos(mean, ivar, T, dim)
    n = dense(mean, ivar, T, dim)
    err = np.abs(g - n).max() / max(1.0, np.abs(n).max())
    ok = err < 1e-9
    failures += not ok
    print(f"T={T} dim={dim}: largest difference to numpy {err:.3g} {'ok' if ok else 'FAILED'}")

sptk = shutil.which("mlpg") or ("/usr/libexec/sptk/bin/mlpg"
                                if os.path.exists("/usr/libexec/sptk/bin/mlpg") else None)
if not sptk:
    print("SPTK mlpg: skipped (Debian sptk is not installed)")
else:
    T, dim = 600, 4
    mean = np.cumsum(rng.normal(size=(T, 3 * dim)), axis=0) * 0.2
    var = np.exp(rng.normal(size=(T, 3 * dim)) * 0.5)
    np.hstack([mean, var]).astype("<f4").tofile(f"{work}/sptk_in.f32")
    out = subprocess.run([sptk, "-m", str(dim - 1), "-d", "-0.5", "0", "0.5", "-d", "1", "-2",
                          "1", "-i", "0", "-s", "30", f"{work}/sptk_in.f32"],
                         capture_output=True, check=True).stdout
    s = np.frombuffer(out, dtype="<f4").reshape(-1, dim).astype(float)
    g = gelos(mean.astype("<f4").astype(float), 1.0 / var.astype("<f4").astype(float), T, dim)
    inner = slice(30, T - 30)
    err = np.abs(s[inner] - g[inner]).max() / np.abs(g[inner]).max()
    ok = s.shape == g.shape and err < 1e-4
    failures += not ok
    print(f"SPTK mlpg (-s 30), frames 30..{T - 31}: largest difference {err:.3g} relative "
          f"{'ok' if ok else 'FAILED'}")

sys.exit(1 if failures else 0)
