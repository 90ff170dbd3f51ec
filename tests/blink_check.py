#!/usr/bin/env python3
"""Blinks: gelos's detection against the synthetic corpus's truth
(truth/blinks.csv), and its kernel density estimates against scipy's
gaussian_kde on the same values.
Usage: blink_check.py BLINK_TOOL CORPUS_TAKES_DIR TRUTH_DIR"""
import csv
import glob
import os
import subprocess
import sys

tool, takes, truth = sys.argv[1:4]
files = sorted(glob.glob(os.path.join(takes, "*.c3d")))
if not files:
    print(f"skipped: no takes in {takes}")
    sys.exit(77)
failures = 0

found = {}
for line in subprocess.run([tool, "detect", *files], capture_output=True, text=True,
                           check=True).stdout.split():
    name, start, n = line.split(",")
    found.setdefault(name, []).append((int(start), int(n)))
names = {os.path.basename(f)[:-4] for f in files}
want = {}
with open(os.path.join(truth, "blinks.csv")) as f:
    for row in csv.DictReader(f):
        if row["utterance"] in names:
            want.setdefault(row["utterance"], []).append((int(row["onset_frame"]),
                                                          int(row["frames"])))
tp = fp = fn = 0
onset_err, len_err = [], []
for name in names:
    w, g = want.get(name, []), list(found.get(name, []))
    for s, n in w:
        # a found blink overlapping the true one, its onset within 5 frames
        m = [b for b in g if abs(b[0] - s) <= 5]
        if m:
            tp += 1
            onset_err.append(m[0][0] - s)
            len_err.append(m[0][1] - n)
            g.remove(m[0])
        else:
            fn += 1
    fp += len(g)
p = tp / max(1, tp + fp)
r = tp / max(1, tp + fn)
mo = sum(onset_err) / max(1, len(onset_err))
ml = sum(len_err) / max(1, len(len_err))
ok = p >= 0.9 and r >= 0.9 and abs(mo) <= 2.5 and abs(ml) <= 5
failures += not ok
print(f"detection on {len(names)} takes: {tp + fn} true blinks, precision {p:.3f}, recall {r:.3f}, "
      f"onset {mo:+.2f} frames, length {ml:+.2f} frames on average {'ok' if ok else 'FAILED'}")

try:
    import numpy as np
    from scipy.stats import gaussian_kde
except ImportError:
    print("skipped: the KDE checks need numpy/scipy (Debian python3-scipy)")
    sys.exit(1 if failures else 77)
out = dict(l.split(" ", 1) for l in subprocess.run([tool, "model", *files], capture_output=True,
                                                   text=True, check=True).stdout.splitlines())
vals = {k: np.array([float(x) for x in v.split()]) for k, v in out.items() if k != "plan"}
# the delays' weights: the inverse of the odds that a delay fits whole in a take
lengths = vals["lengths"] / 100.0
x = vals["delays"]
room = np.clip(lengths[None, :] - x[:, None], 0, None).sum(axis=1)
w = 1 / np.maximum(room, 0.01)
w /= w.sum()
err = np.abs(w - vals["delay_weights"]).max() / w.max()
ok = err < 1e-12
failures += not ok
print(f"delay weights over {len(lengths)} takes: largest difference {err:.2g} relative "
      f"{'ok' if ok else 'FAILED'}")
for key, weights, grid, pdf, in_log in (
        ("delays", vals["delay_weights"], np.arange(101) * 0.1, "delay_pdf", True),
        ("durations", None, np.arange(101) * 0.005, "dur_pdf", False)):
    if in_log:  # kernels normal in log seconds: the density of x is that of log x over x
        k = gaussian_kde(np.log(vals[key]), bw_method="silverman", weights=weights)
        ref = np.zeros(len(grid))
        ref[1:] = k(np.log(grid[1:])) / grid[1:]
    else:
        ref = gaussian_kde(vals[key], bw_method="silverman", weights=weights)(grid)
    err = np.abs(ref - vals[pdf]).max() / ref.max()
    ok = err < 1e-9
    failures += not ok
    print(f"KDE of {len(vals[key])} {key}{' (weighted, log kernels)' if in_log else ''}: largest "
          f"difference to scipy {err:.2g} relative {'ok' if ok else 'FAILED'}")
shape = vals["shape"]
ok = abs(shape.min()) < 1e-12 and shape.max() <= 1 and 0.5 < shape[0] < 0.999 and 0.5 < shape[-1] < 0.999
failures += not ok
print(f"shape: {len(shape)} frames, from {shape[0]:.2f} down to 0 at frame {int(np.argmin(shape))} "
      f"and back to {shape[-1]:.2f} (1 = the open level) {'ok' if ok else 'FAILED'}")
plan = [tuple(map(int, x.split(":"))) for x in out.get("plan", "").split()]
gaps = np.diff([s for s, _ in plan]) / 100.0
true_mean = float((vals["delay_weights"] * x).sum())
print(f"plan of 600 s: {len(plan)} blinks, mean delay {gaps.mean():.2f} s "
      f"(the corpus's {x.mean():.2f} s as seen in its takes, {true_mean:.2f} s weighted)")
ok = len(plan) > 10 and abs(gaps.mean() - true_mean) < 0.25 * true_mean
failures += not ok
sys.exit(1 if failures else 0)
