#!/usr/bin/env python3
"""Generated blinks against the corpus's: the blink models fitted by
'gelos blinks' on the corpus's takes and on laughs generated for the same
takes (their face labels and times imposed: laugh_batch), compared with
scipy: two-sample Kolmogorov-Smirnov tests on the delays and durations
(p > 0.05, at least 500 blinks), the generic shapes' correlation (>= 0.99)
and the blink rate (within 10 %).
Usage: blink_gen_check.py CORPUS_BLINKS_JSON GENERATED_BLINKS_JSON"""
import json
import sys

try:
    import numpy as np
    from scipy import stats
except ImportError:
    print("skipped: numpy/scipy are not installed (Debian python3-scipy)")
    sys.exit(77)

a = json.load(open(sys.argv[1]))
b = json.load(open(sys.argv[2]))
failures = 0
for key in ("delays_s", "durations_s"):
    x, y = np.array(a[key]), np.array(b[key])
    r = stats.ks_2samp(x, y)
    ok = r.pvalue > 0.05
    failures += not ok
    print(f"{key}: corpus {len(x)} (mean {x.mean():.4f} s), generated {len(y)} (mean {y.mean():.4f} s); "
          f"KS D = {r.statistic:.4f}, p = {r.pvalue:.3g} {'ok' if ok else 'FAILED'}")
n_a, n_b = len(a["durations_s"]), len(b["durations_s"])
ok = n_b >= 500 and n_a >= 500
failures += not ok
print(f"blinks: corpus {n_a}, generated {n_b} (at least 500 each) {'ok' if ok else 'FAILED'}")
sa, sb = np.array(a["shape"]), np.array(b["shape"])
t = np.linspace(0, 1, 201)
c = np.corrcoef(np.interp(t, np.linspace(0, 1, len(sa)), sa),
                np.interp(t, np.linspace(0, 1, len(sb)), sb))[0, 1]
ok = c >= 0.99
failures += not ok
print(f"generic shape: {len(sa)} and {len(sb)} frames, correlation {c:.5f} {'ok' if ok else 'FAILED'}")
ratio = n_b / n_a  # the same takes, the same lengths: counts are rates
ok = abs(ratio - 1) <= 0.10
failures += not ok
print(f"rate: generated / corpus {ratio:.3f} (within 10 %) {'ok' if ok else 'FAILED'}")
sys.exit(1 if failures else 0)
