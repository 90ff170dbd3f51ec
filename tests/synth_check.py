#!/usr/bin/env python3
"""Independent check of the synthetic corpus against the paper's numbers.

usage: synth_check.py GELOS_BINARY TMP_DIR [--preset full|small] [--seed N] [--keep]

Runs `gelos synth`, then reads what it wrote with nothing but Python's csv
conventions and numpy (no gelos reader is involved):
  - the Motive CSV exports: face markers brought into the head frame with the
    rigid body's quaternion and position, frames touched by spikes, swaps or
    losses (truth/artefacts.json) left out, the neutral face of each session
    (truth/manifest.json) subtracted; PCA over the 99 dimensions of all frames;
  - the truth files: sequence types and oscillation counts against the
    paper's Tables 2 and 3, corpus duration, label coverage, blink ranges,
    oscillation boundaries at local minima of the head pitch, missing cells
    of the CSV against the dropout records.

Tolerances. The generator draws sequence types and oscillation counts from
shuffled decks of the paper's counts scaled to the corpus size, so for the
full preset (250 utterances, 263 laughs) the counts must be exact. The
duration must be 48 +- 3 minutes. The PCA thresholds (PC1 within 65-85 %,
4 PCs >= 88 %, 10 PCs >= 95 %) bracket the paper's 75 / 92 / 97 % with room
for the randomness of one corpus.

Exit status: 0 pass, 1 fail, 77 skipped (numpy missing).
"""
import json
import math
import os
import shutil
import subprocess
import sys

try:
    import numpy as np
except ImportError:
    print("skipped: numpy is not installed (Debian: python3-numpy)")
    sys.exit(77)

PAPER_SEQ = {"A": 36, "A-B-A": 124, "C": 21, "C-B-C": 23, "other": 46}
PAPER_OSC = {1: 13, 2: 24, 3: 23, 4: 39, 5: 164}  # 5 = ">= 5"

failures = []


def check(cond, msg):
    if not cond:
        failures.append(msg)
        print("FAIL:", msg)


def apportion(counts, total):
    """Largest-remainder scaling of counts (dict, insertion order) to total."""
    s = sum(counts.values())
    exact = {k: v * total / s for k, v in counts.items()}
    out = {k: int(math.floor(x)) for k, x in exact.items()}
    rem = {k: exact[k] - out[k] for k in counts}
    while sum(out.values()) < total:
        best = max(rem, key=lambda k: (rem[k], -list(counts).index(k)))
        out[best] += 1
        rem[best] = -1
    return out


def read_motive(path):
    """Header rows and data of a Motive 1.23 export, as floats (nan = empty)."""
    with open(path, newline="") as f:
        lines = f.read().split("\n")
    rows = [l.rstrip("\r").split(",") for l in lines[:7]]
    kinds, names, roles, axes = rows[2], rows[3], rows[5], rows[6]
    body = [l for l in lines[7:] if l]
    data = np.array([[float(x) if x else math.nan for x in l.rstrip("\r").split(",")] for l in body])
    return kinds, names, roles, axes, data


def column(kinds, names, roles, axes, kind, name, role, axis):
    for i in range(len(names)):
        if kinds[i] == kind and names[i] == name and roles[i] == role and axes[i] == axis:
            return i
    raise KeyError((kind, name, role, axis))


def quat_to_matrix(x, y, z, w):
    n = np.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    r = np.empty(x.shape + (3, 3))
    r[..., 0, 0] = 1 - 2 * (y * y + z * z)
    r[..., 0, 1] = 2 * (x * y - z * w)
    r[..., 0, 2] = 2 * (x * z + y * w)
    r[..., 1, 0] = 2 * (x * y + z * w)
    r[..., 1, 1] = 1 - 2 * (x * x + z * z)
    r[..., 1, 2] = 2 * (y * z - x * w)
    r[..., 2, 0] = 2 * (x * z - y * w)
    r[..., 2, 1] = 2 * (y * z + x * w)
    r[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return r


def read_lab(path):
    segs = []
    with open(path) as f:
        for line in f:
            a, b, lab = line.split()
            segs.append((int(a), int(b), lab))
    return segs


def main():
    args = sys.argv[1:]
    if len(args) < 2:
        print(__doc__)
        return 2
    binary, tmp = args[0], args[1]
    preset, seed, keep = "full", "1", False
    i = 2
    while i < len(args):
        if args[i] == "--preset":
            preset = args[i + 1]
            i += 1
        elif args[i] == "--seed":
            seed = args[i + 1]
            i += 1
        elif args[i] == "--keep":
            keep = True
        i += 1
    out = os.path.join(tmp, "synth_check_" + preset)
    shutil.rmtree(out, ignore_errors=True)
    r = subprocess.run([binary, "synth", "--preset", preset, "--seed", seed, "--no-c3d",
                        "--no-audio", "-o", out], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       universal_newlines=True)
    if r.returncode != 0:
        print("gelos synth failed:", r.stdout, r.stderr)
        return 1
    try:
        return run_checks(out, preset)
    finally:
        if not keep:
            shutil.rmtree(out, ignore_errors=True)


def run_checks(out, preset):
    man = json.load(open(os.path.join(out, "truth", "manifest.json")))
    arts = json.load(open(os.path.join(out, "truth", "artefacts.json")))["artefacts"]
    utts = man["utterances"]
    n = len(utts)
    face_names = [m["name"] for m in man["face_markers"]]
    check(len(face_names) == 33, "33 face markers")

    # ---- sequence types and oscillation counts
    seq = {k: 0 for k in PAPER_SEQ}
    for u in utts:
        s = u["sequence"]
        seq[s if s in PAPER_SEQ else "other"] += 1
    osc = {k: 0 for k in PAPER_OSC}
    n_laughs = 0
    for u in utts:
        for l in u["laughs"]:
            osc[min(l["n_osc"], 5)] += 1
            n_laughs += 1
    print("sequences:", seq)
    print("laughs:", n_laughs, "oscillations per laugh (5 = >=5):", osc)
    if preset == "full":
        check(seq == apportion(PAPER_SEQ, n), "sequence counts %s, expected %s" % (seq, apportion(PAPER_SEQ, n)))
        check(n_laughs == 263, "263 laughs, found %d" % n_laughs)
        check(osc == apportion(PAPER_OSC, n_laughs), "oscillation counts %s" % osc)
    else:
        check(all(seq[k] > 0 for k in seq), "every sequence type present: %s" % seq)

    # ---- duration
    frames = sum(u["frames"] for u in utts)
    minutes = frames / 100.0 / 60.0
    print("frames %d, %.2f min" % (frames, minutes))
    check(frames == man["total_frames"], "total_frames agrees")
    if preset == "full":
        check(abs(minutes - 48.0) <= 3.0, "duration %.2f min, expected 48 +- 3" % minutes)

    # ---- labels cover each take exactly; oscillations inside laughs
    for u in utts:
        end = u["frames"] * 100000
        for kind in ("face", "head"):
            segs = read_lab(os.path.join(out, "truth", "%s.%s.lab" % (u["name"], kind)))
            check(segs[0][0] == 0 and segs[-1][1] == end, "%s %s labels span the take" % (u["name"], kind))
            check(all(segs[i][1] == segs[i + 1][0] for i in range(len(segs) - 1)),
                  "%s %s labels contiguous" % (u["name"], kind))
            check(all(a < b for a, b, _ in segs), "%s %s labels non-empty" % (u["name"], kind))
        face = read_lab(os.path.join(out, "truth", "%s.face.lab" % u["name"]))
        check("-".join(s[2] for s in face) == u["sequence"], "%s face labels spell its sequence" % u["name"])
        for l in u["laughs"]:
            b = l["osc_minima"]
            check(len(b) == l["n_osc"] + 1, "boundaries of a laugh")
            d = np.diff(b) / 100.0
            check(np.all(d >= 0.295) and np.all(d <= 1.005), "%s oscillation periods %s" % (u["name"], d))
            check(l["start"] < b[0] and b[-1] < l["end"], "%s oscillations inside the laugh" % u["name"])
            dur = (l["end"] - l["start"]) / 100.0
            check(0.5 <= dur <= 20.0, "%s laugh of %.2f s" % (u["name"], dur))

    # ---- blinks
    blinks = []
    with open(os.path.join(out, "truth", "blinks.csv")) as f:
        next(f)
        for line in f:
            name, onset, length, _, _ = line.strip().split(",")
            blinks.append((name, int(onset), int(length)))
    lens = np.array([b[2] for b in blinks]) / 100.0
    check(len(blinks) > 0 and lens.min() >= 0.1 and lens.max() <= 0.4, "blink durations in 0.1-0.4 s")
    gaps = []
    for u in utts:
        on = [b[1] for b in blinks if b[0] == u["name"]]
        check(len(on) == u["blinks"], "%s blink count" % u["name"])
        gaps += list(np.diff(on) / 100.0)
    if gaps:
        print("blinks: %d, duration mean %.3f s, interval mean %.2f s median %.2f s"
              % (len(blinks), lens.mean(), np.mean(gaps), np.median(gaps)))
        if preset == "full":
            check(2.0 <= np.mean(gaps) <= 5.0, "mean inter-blink interval %.2f s" % np.mean(gaps))
            check(np.mean(gaps) > np.median(gaps), "skewed inter-blink intervals")

    # ---- the capture files: head frame, PCA, missing cells, pitch minima
    by_utt = {}
    for a in arts:
        by_utt.setdefault(a["utterance"], []).append(a)
    neutral = {}
    for s in man["sessions"]:
        neutral[s["id"]] = (s["neutral"]["utterance"], s["neutral"]["frame"])
    order = sorted(utts, key=lambda u: (u["name"] != neutral[u["session"]][0]))
    neutral_face = {}
    sx = np.zeros(99)
    sxx = np.zeros((99, 99))
    count = 0
    osc_checked = osc_bad = 0
    for u in order:
        kinds, names, roles, axes, data = read_motive(os.path.join(out, u["name"] + ".csv"))
        nf = data.shape[0]
        check(nf == u["frames"], "%s: %d CSV rows, manifest %d" % (u["name"], nf, u["frames"]))
        q = [data[:, column(kinds, names, roles, axes, "Rigid Body", "Head", "Rotation", a)] for a in "XYZW"]
        t = np.stack([data[:, column(kinds, names, roles, axes, "Rigid Body", "Head", "Position", a)]
                      for a in "XYZ"], 1) * 1000.0
        R = quat_to_matrix(*q)
        cols = [[column(kinds, names, roles, axes, "Marker", m, "Position", a) for a in "XYZ"] for m in face_names]
        lab = data[:, np.array(cols).reshape(-1)].reshape(nf, 33, 3) * 1000.0
        head = np.einsum("fji,fmj->fmi", R, lab - t[:, None, :])  # R^T (p - t)
        # missing cells against the dropout / face-lost records
        miss = np.zeros((nf, 33), bool)
        bad = np.zeros(nf, bool)
        for a in by_utt.get(u["name"], []):
            sl = slice(a["first"], a["first"] + a["length"])
            if a["kind"] == "dropout":
                miss[sl, face_names.index(a["markers"][0])] = True
            elif a["kind"] == "face_lost":
                miss[sl, :] = True
            if a["kind"] != "noise":
                bad[sl] = True
        isnan = np.isnan(lab).any(2)
        check(np.array_equal(isnan, miss), "%s: missing cells match the dropout records (%d vs %d)"
              % (u["name"], isnan.sum(), miss.sum()))
        sess = u["session"]
        if u["name"] == neutral[sess][0]:
            neutral_face[sess] = head[neutral[sess][1]].reshape(99)
        keep = ~bad & ~isnan.any(1)
        x = head[keep].reshape(-1, 99) - neutral_face[sess]
        sx += x.sum(0)
        sxx += x.T @ x
        count += x.shape[0]
        # head pitch (R = Ry(yaw) Rx(pitch) Rz(roll): R[1][2] = -sin pitch)
        pitch = np.degrees(np.arcsin(-np.clip(R[:, 1, 2], -1, 1)))
        for l in u["laughs"]:
            for b in l["osc_minima"]:
                lo, hi = max(b - 6, 0), min(b + 7, nf)
                osc_checked += 1
                if pitch[b] > pitch[lo:hi].min() + 0.15:
                    osc_bad += 1
    mean = sx / count
    cov = sxx / count - np.outer(mean, mean)
    ev = np.sort(np.linalg.eigvalsh(cov))[::-1]
    cum = np.cumsum(ev) / ev.sum()
    print("PCA over %d frames: PC1 %.1f %%, 2 PCs %.1f %%, 4 PCs %.1f %%, 10 PCs %.1f %%"
          % (count, 100 * cum[0], 100 * cum[1], 100 * cum[3], 100 * cum[9]))
    print("oscillation boundaries at a pitch minimum: %d of %d" % (osc_checked - osc_bad, osc_checked))
    check(osc_bad <= 0.02 * max(osc_checked, 1), "oscillation boundaries at local pitch minima")
    if preset == "full":
        check(0.65 <= cum[0] <= 0.85, "PC1 %.1f %% outside 65-85 %%" % (100 * cum[0]))
        check(cum[3] >= 0.88, "4 PCs %.1f %% below 88 %%" % (100 * cum[3]))
        check(cum[9] >= 0.95, "10 PCs %.1f %% below 95 %%" % (100 * cum[9]))
    if failures:
        print("%d checks failed" % len(failures))
        return 1
    print("synth_check: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
