#!/bin/sh
# The accuracy figures README.md and bench/README.md give, held on a full
# synthetic corpus (250 takes) of seed 31: a seed no other test, benchmark
# or README figure uses (they use 1, 2, 3, 5, 7, 9, 11, 23 and 42), so the
# bounds are not tuned to the corpus they are checked on. Each stage up to
# what is scored (ingest, clean, segment, annotate, blinks) is run with
# the ground truth, and each figure is held at the bound the README
# states for this corpus (bench/README.md, measured on a Release build:
# the figure itself, rounded down):
#   segmentation ("Segmentation accuracy"): >= 97 % of frames (97.61 %);
#     takes with exactly the right sequence >= 96 % (241 = 96.4 %: the 97 %
#     target, met on seeds 1 and 2, is not met here, and the README says so);
#   spikes and swaps found by clean ("Gap filling", scored by
#     bench/score_artefacts.py against truth/artefacts.json): spikes
#     precision >= 0.89 (0.897) and recall >= 0.95 (0.956), below seed 1's
#     0.975 and 0.983; swaps precision and recall >= 0.97 (1.000, 0.973);
#   blink detection ("Eye blinks"): precision and recall >= 0.98 (0.989,
#     0.996);
#   head oscillations ("Segmentation accuracy"): boundary F1 >= 0.98
#     within 3 frames (0.987).
# usage: headline_full.sh GELOS TMPDIR
set -u
gelos=$1
dir=$2/headline_full
here=$(cd "$(dirname "$0")" && pwd)
py=/usr/bin/python3
[ -x "$py" ] || py=python3
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$dir"
mkdir -p "$dir"
raw=$dir/raw
corpus=$dir/corpus
"$gelos" synth --preset full --seed 31 --no-audio -o "$raw" > /dev/null || fail synth
"$gelos" ingest "$raw" -o "$corpus" > "$dir/ingest.txt" 2>&1 || { tail "$dir/ingest.txt"; fail ingest; }
"$gelos" clean "$corpus" > "$dir/clean.txt" 2>&1 || { tail "$dir/clean.txt"; fail clean; }
"$gelos" segment "$corpus" --truth "$raw/truth" --no-pictures --json > "$dir/segment.json" ||
    fail segment
"$gelos" annotate "$corpus" --truth "$raw/truth" --json > "$dir/annotate.json" || fail annotate
"$gelos" blinks "$corpus" --truth "$raw/truth" --json > "$dir/blinks.json" || fail blinks
"$py" "$here/../bench/score_artefacts.py" "$raw" "$corpus" > "$dir/artefacts.txt" ||
    fail "score_artefacts.py"
"$py" - "$dir" <<'PY' || fail "the figures"
import json, re, sys
d = sys.argv[1]
bad = 0
def check(what, value, bound, fmt="{:.4f}"):
    global bad
    ok = value >= bound
    print(f"{'ok' if ok else 'FAIL'} {what}: {fmt.format(value)} (bound {fmt.format(bound)})")
    bad += not ok
seg = json.load(open(f"{d}/segment.json"))
ref = seg["truth"][seg["labels_variant"]]
check("segmentation, frames", 100 * ref["frame_agreement"], 97.0, "{:.2f} %")
check("segmentation, right sequence", 100 * ref["sequence_accuracy"], 96.0, "{:.2f} %")
bounds = {"spikes": (0.89, 0.95), "swaps": (0.97, 0.97)}
seen = set()
for line in open(f"{d}/artefacts.txt"):
    m = re.match(r"(\w+): .*precision ([\d.]+) .*recall ([\d.]+)", line)
    if not m or m.group(1) not in bounds:
        print(f"FAIL: unreadable line of score_artefacts.py: {line!r}")
        bad += 1
        continue
    seen.add(m.group(1))
    check(f"clean {m.group(1)}, precision", float(m.group(2)), bounds[m.group(1)][0])
    check(f"clean {m.group(1)}, recall", float(m.group(3)), bounds[m.group(1)][1])
if seen != set(bounds):
    print(f"FAIL: score_artefacts.py scored {sorted(seen)}")
    bad += 1
bl = json.load(open(f"{d}/blinks.json"))["truth"]
check("blink detection, precision", bl["precision"], 0.98)
check("blink detection, recall", bl["recall"], 0.98)
an = json.load(open(f"{d}/annotate.json"))["truth"]
check("head oscillation boundaries, F1", an["boundary_f1"], 0.98)
print(f"  (oscillations: precision {an['precision']:.4f}, recall {an['recall']:.4f}, "
      f"exact count in {100 * an['exact_count_rate']:.1f} % of {an['laughs']} laughs)")
sys.exit(1 if bad else 0)
PY
rm -rf "$dir"
