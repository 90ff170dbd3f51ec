#!/usr/bin/env python3
"""numeric/'s dense linear algebra against numpy (LAPACK through
numpy.linalg, on matrices gelos did not build): Gaussian elimination
(numpy.linalg.solve), Cholesky (numpy.linalg.cholesky), the Cholesky
solve, the fixed-order covariance (numpy.cov) and the symmetric
eigen-decomposition (numpy.linalg.eigh), with singular and indefinite
matrices refused.
Usage: linalg_check.py LINALG_TOOL"""
import subprocess
import sys

try:
    import numpy as np
except ImportError:
    print("skipped: numpy is not installed (Debian python3-numpy)")
    sys.exit(77)

tool = sys.argv[1]
rng = np.random.default_rng(11)
failures = 0


def run(op, numbers, expect_rc=0):
    text = "\n".join(repr(float(v)) if not isinstance(v, int) else str(v) for v in numbers)
    p = subprocess.run([tool, op], input=text + "\n", capture_output=True, text=True)
    if p.returncode != expect_rc:
        raise SystemExit(f"{op}: exit {p.returncode}, expected {expect_rc}: {p.stdout[:200]} {p.stderr[:400]}")
    if expect_rc == 3:
        return p.stdout.strip()
    return np.array([float(v) for v in p.stdout.split()])


def check(name, ok, detail):
    global failures
    if not ok:
        failures += 1
        print(f"FAIL {name}: {detail}")


def rel(a, b):
    return float(np.max(np.abs(a - b)) / max(1e-300, float(np.max(np.abs(b)))))


# Gaussian elimination with pivoting: general, ill-scaled and permuted systems
for n in (1, 2, 3, 4, 7, 16, 40, 64):
    for trial in range(3):
        a = rng.normal(size=(n, n))
        if trial == 1:
            a *= 10.0 ** rng.integers(-6, 6, size=(n, 1))  # rows of very different scale
        if trial == 2 and n > 1:
            a[0, 0] = 0.0  # the first pivot must come from another row
        b = rng.normal(size=n)
        x = run("solve", [n] + list(a.ravel()) + list(b))
        ref = np.linalg.solve(a, b)
        check(f"solve n={n} trial={trial}", rel(x, ref) < 1e-9 * np.linalg.cond(a) ** 0.5 + 1e-12,
              f"relative difference {rel(x, ref):.3g}")
# the elimination kept (gelos_la_lu) and applied: numpy's x, and the tool
# itself checks gelos_la_solve's bits (exit 4 "bits" otherwise); the
# spike fit's normal equations (integer offsets, exact zeros off the
# pivot) among them
for n in (1, 2, 3, 4, 7, 16, 40, 64):
    for trial in range(3):
        a = rng.normal(size=(n, n))
        if trial == 1:
            a *= 10.0 ** rng.integers(-6, 6, size=(n, 1))
        if trial == 2 and n > 1:
            a[0, 0] = 0.0
            if n > 2:
                a[n - 1, 0] = 0.0  # a zero multiplier
        b = rng.normal(size=n)
        x = run("lusolve", [n] + list(a.ravel()) + list(b))
        ref = np.linalg.solve(a, b)
        check(f"lusolve n={n} trial={trial}", rel(x, ref) < 1e-9 * np.linalg.cond(a) ** 0.5 + 1e-12,
              f"relative difference {rel(x, ref):.3g}")
for offs in ([-4, -3, -2, -1, 1, 2, 3, 4], [-4, -3, -2, -1, 2, 3, 4, 5], [-2, -1, 1, 2],
             [-3, -2, -1, 3, 4, 5, 6]):
    u = np.array(offs, dtype=float)
    p = 4 if len(u) >= 6 else 3
    v = np.vander(u, p, increasing=True)
    a = v.T @ v
    b = v.T @ rng.normal(size=len(u))
    x = run("lusolve", [p] + list(a.ravel()) + list(b))
    check(f"lusolve fit {offs}", rel(x, np.linalg.solve(a, b)) < 1e-9, "differs from numpy")
for n in (1, 2, 5, 17, 40):
    y = rng.normal(size=(n + 5, n))
    s = np.cov(y, rowvar=False).reshape(n, n) + 0.1 * np.eye(n)
    b = rng.normal(size=3 * n)
    x = run("cholsolve3", [n] + list(s.ravel()) + list(b))
    ref = np.concatenate([np.linalg.solve(s, b[i * n:(i + 1) * n]) for i in range(3)])
    check(f"cholsolve3 n={n}", rel(x, ref) < 1e-9, f"relative difference {rel(x, ref):.3g}")
sing = np.array([[1.0, 2.0], [2.0, 4.0]])
check("lusolve singular", run("lusolve", [2] + list(sing.ravel()) + [1.0, 1.0], expect_rc=3) == "numeric",
      "a singular matrix was solved")
check("solve singular", run("solve", [2] + list(sing.ravel()) + [1.0, 1.0], expect_rc=3) == "numeric",
      "a singular matrix was solved")

# Cholesky and its solve on SPD matrices (covariances of random data)
for n in (1, 2, 3, 5, 12, 40, 64):
    m = rng.normal(size=(n + 3, n))
    s = m.T @ m / (n + 2) + 1e-3 * np.eye(n)
    l = run("chol", [n] + list(s.ravel())).reshape(n, n)
    ref = np.linalg.cholesky(s)
    check(f"chol n={n}", rel(l, ref) < 1e-12, f"relative difference {rel(l, ref):.3g}")
    check(f"chol n={n} upper zero", np.all(np.triu(l, 1) == 0), "upper triangle not zero")
    b = rng.normal(size=n)
    x = run("cholsolve", [n] + list(s.ravel()) + list(b))
    ref = np.linalg.solve(s, b)
    check(f"cholsolve n={n}", rel(x, ref) < 1e-9, f"relative difference {rel(x, ref):.3g}")
indef = np.array([[1.0, 2.0], [2.0, 1.0]])
check("chol indefinite", run("chol", [2] + list(indef.ravel()), expect_rc=3) == "numeric",
      "an indefinite matrix was factored")
check("chol NaN", run("chol", [1, float("nan")], expect_rc=3) == "numeric", "NaN was factored")

# selection: the value a sort puts at k, with ties and sorted or reversed input
for n in (1, 2, 3, 7, 50, 501):
    for kind in ("random", "ties", "sorted", "reversed"):
        v = rng.normal(size=n)
        if kind == "ties":
            v = np.round(v * 2) / 2
        elif kind == "sorted":
            v = np.sort(v)
        elif kind == "reversed":
            v = np.sort(v)[::-1].copy()
        for k in sorted({0, n // 2, n - 1}):
            x = run("kth", [n, k] + list(v))
            check(f"kth n={n} {kind} k={k}", x[0] == np.sort(v)[k], f"{x[0]!r} against {np.sort(v)[k]!r}")

# covariance in a fixed order and the eigen-decomposition
for rows, dim in ((2, 1), (5, 3), (37, 6), (403, 12), (1000, 99)):
    base = rng.normal(size=(rows, dim)) @ rng.normal(size=(dim, dim)) + rng.normal(size=dim) * 5
    outs = []
    for block in (4, 8, rows):
        out = run("pca", [rows, dim] + list(base.ravel()) + [block])
        outs.append(out)
        cov = out[: dim * dim].reshape(dim, dim)
        w = out[dim * dim: dim * dim + dim]
        z = out[dim * dim + dim:].reshape(dim, dim)
        ref = np.cov(base, rowvar=False).reshape(dim, dim)
        check(f"cov {rows}x{dim} block {block}", rel(cov, ref) < 1e-12,
              f"relative difference {rel(cov, ref):.3g}")
        rw, rz = np.linalg.eigh(ref)
        check(f"eig values {rows}x{dim}", rel(w, rw) < 1e-10, f"relative difference {rel(w, rw):.3g}")
        check(f"eig ascending {rows}x{dim}", np.all(np.diff(w) >= 0), "not ascending")
        # vectors up to sign, where the eigenvalue is well separated
        gaps = np.minimum(np.diff(np.r_[-np.inf, rw]), np.diff(np.r_[rw, np.inf]))
        for k in range(dim):
            if gaps[k] > 1e-6 * max(1.0, abs(rw).max()):
                d = abs(float(z[:, k] @ rz[:, k]))
                check(f"eig vector {rows}x{dim} #{k}", abs(d - 1) < 1e-8, f"|<z, numpy z>| = {d:.12f}")
        check(f"eig reconstruct {rows}x{dim}", rel(z @ np.diag(w) @ z.T, ref) < 1e-10,
              "Z diag(w) Z' differs from the covariance")
    # splits into blocks of a multiple of 4 rows give the same bytes
    check(f"cov {rows}x{dim} blocks 4/8 same bytes", np.array_equal(outs[0], outs[1]),
          "the sum depends on the block split")

if failures:
    print(f"linalg_check: {failures} failures")
    sys.exit(1)
print("linalg_check: solve (also kept and applied), Cholesky, Cholesky solve, covariance and eigenpairs agree with numpy")
