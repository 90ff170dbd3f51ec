#!/usr/bin/env python3
"""Precision and recall of gelos clean's spike and swap detection against the
synthetic generator's artefact list.

usage: score_artefacts.py RAW_DIR CORPUS_DIR
  RAW_DIR/truth/artefacts.json    what `gelos synth` injected
  CORPUS_DIR/clean/report.json    what `gelos clean` found

A detection matches an injected artefact of the same kind, the same
utterance and the same marker (a swap: the same pair) whose frames overlap
it. Precision = detections matching an artefact / detections; recall =
artefacts matched by a detection / artefacts.
"""
import json
import sys


def overlap(a0, alen, b0, blen):
    return a0 < b0 + blen and b0 < a0 + alen


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    truth = json.load(open(sys.argv[1] + "/truth/artefacts.json"))["artefacts"]
    rep = json.load(open(sys.argv[2] + "/clean/report.json"))["takes"]
    for kind in ("spike", "swap"):
        inj = [a for a in truth if a["kind"] == kind]
        det = []
        for t in rep:
            for h in t[kind + "s"]:
                ms = h["markers"] if kind == "swap" else [h["marker"]]
                det.append((t["name"], frozenset(ms), h["first"], h["length"]))
        inj_k = [(a["utterance"], frozenset(a["markers"]), a["first"], a["length"]) for a in inj]
        tp_det = sum(1 for d in det if any(d[0] == a[0] and d[1] == a[1] and
                                           overlap(d[2], d[3], a[2], a[3]) for a in inj_k))
        tp_inj = sum(1 for a in inj_k if any(d[0] == a[0] and d[1] == a[1] and
                                             overlap(d[2], d[3], a[2], a[3]) for d in det))
        p = tp_det / len(det) if det else float("nan")
        r = tp_inj / len(inj_k) if inj_k else float("nan")
        print(f"{kind}s: injected {len(inj_k)}, detected {len(det)}, "
              f"precision {p:.3f} ({tp_det}/{len(det)}), recall {r:.3f} ({tp_inj}/{len(inj_k)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
