#!/bin/sh
# The training figures the README gives, on a full synthetic corpus of a
# seed used nowhere else (250 takes): every stage's log-likelihood per
# frame never decreases within an EM stage, and the clustered models beat
# the monophones on the held-out test takes, face and head. Then, on the
# trained corpus: laughs generated for every take's labels and times
# (laugh_batch) blink as the corpus does (blink_gen_check.py), and
# test_laugh's checks (oscillation counts N = 1..7, lengths, blinks) on
# these models.
# usage: train_full.sh GELOS TMPDIR LAUGH_BATCH TEST_LAUGH
set -u
gelos=$1
dir=$2/train_full
py=/usr/bin/python3
[ -x "$py" ] || py=python3
fail() { echo "FAIL: $*"; exit 1; }
batch=$3
tlaugh=$4
rm -rf "$dir"
"$gelos" synth --preset full --seed 23 --no-audio -o "$dir/raw" > /dev/null || fail synth
"$gelos" pipeline "$dir/raw" -o "$dir/corpus" > "$dir/pipeline.txt" 2>&1 || { tail -20 "$dir/pipeline.txt"; fail pipeline; }
"$py" - "$dir/corpus/models" <<'PY' || fail "the training figures"
import json, sys
bad = 0
for s in ("face", "head"):
    j = json.load(open(f"{sys.argv[1]}/{s}/log.json"))
    it = j["iterations"]
    for a, b in zip(it, it[1:]):
        if a["stage"] == b["stage"] and b["ll_per_frame"] < a["ll_per_frame"] - 1e-9 * abs(a["ll_per_frame"]):
            print(f"{s}: {a['stage']} {a['iter']} -> {b['iter']}: {a['ll_per_frame']} -> {b['ll_per_frame']}")
            bad += 1
    h = j["heldout"]
    print(f"{s}: {len(it)} iterations, held-out log-likelihood per frame {h['ll_per_frame_clustered']:.4f} "
          f"clustered against {h['ll_per_frame_mono']:.4f} monophones ({h['frames']} frames); leaves "
          + "/".join(str(t["leaves"]) for t in j["trees"] if t["pass"] == 2))
    if not h["ll_per_frame_clustered"] > h["ll_per_frame_mono"]:
        print(f"{s}: the clustered models do not beat the monophones on the held-out takes")
        bad += 1
sys.exit(1 if bad else 0)
PY
"$batch" "$dir/corpus" "$dir/gen" || fail "laughs for the corpus's takes"
"$gelos" blinks "$dir/gen" > /dev/null || fail "the generated laughs' blinks"
"$py" "$(dirname "$0")/blink_gen_check.py" "$dir/corpus/models/blinks.json" \
    "$dir/gen/models/blinks.json" || fail "the generated blinks against the corpus's"
"$tlaugh" "$dir/corpus" > "$dir/laugh.txt" 2>&1
rc=$?
grep -v '^  ' "$dir/laugh.txt"
[ $rc -eq 0 ] || fail "test_laugh on the full corpus's models"
rm -rf "$dir"
