#!/usr/bin/env bash
# HSMM training of the full synthetic corpus (250 takes, 48 min): the face
# (5 states) and head (7 states) models, wall time over repeated runs
# (Debian hyperfine when installed, else /usr/bin/time), peak memory, and
# the time per stage from the training log. No peer trains HSMMs with
# decision trees on Debian, so this is a time, not a ratio.
# Usage: bench/bench_train.sh PATH/TO/gelos [WORK_DIR] [RUNS]
# Appends to bench/results/train.txt beside this script.
set -euo pipefail
gelos=${1:?usage: bench_train.sh GELOS [WORK_DIR] [RUNS]}
work=${2:-$(mktemp -d)}
runs=${3:-3}
here=$(cd "$(dirname "$0")" && pwd)
py=/usr/bin/python3
[ -x "$py" ] || py=python3
mkdir -p "$here/results" "$work"
if [ ! -d "$work/corpus/hts/head" ]; then
  "$gelos" synth --preset full --seed 1 --no-audio -o "$work/raw" > /dev/null
  "$gelos" ingest "$work/raw" -o "$work/corpus" > /dev/null
  "$gelos" clean "$work/corpus" > /dev/null
  "$gelos" segment "$work/corpus" --no-pictures > /dev/null
  "$gelos" annotate "$work/corpus" > /dev/null
fi
cmd="$gelos train $work/corpus --jobs $(nproc)"
if command -v hyperfine > /dev/null; then
  hyperfine --warmup 1 --runs "$runs" --export-json "$work/hf.json" "$cmd" > "$work/hf.txt"
  wall=$("$py" -c "import json,sys; r=json.load(open(sys.argv[1]))['results'][0]; t=r['times']; print(f\"{r['mean']:.1f} s mean, {min(t):.1f}-{max(t):.1f} s over {len(t)} runs\")" "$work/hf.json")
else
  wall=""
fi
log=$(mktemp)
/usr/bin/time -v $cmd > "$work/train.txt" 2> "$log"
rss=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$log")
one=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$log")
stages=$("$py" - "$work/corpus/models" <<'PY'
import json, sys
out = []
for s in ("face", "head"):
    j = json.load(open(f"{sys.argv[1]}/{s}/log.json"))
    sec = j["seconds"]
    h = j.get("heldout", {})
    out.append(f"{s}: " + ", ".join(f"{k} {v:.2f}" for k, v in sec.items())
               + f" (total {sum(sec.values()):.1f} s); leaves "
               + "/".join(str(t["leaves"]) for t in j["trees"] if t["pass"] == 2)
               + f"; held-out ll/frame {h.get('ll_per_frame_clustered', float('nan')):.3f} clustered vs {h.get('ll_per_frame_mono', float('nan')):.3f} monophones")
print("; ".join(out))
PY
)
line="$(date -u +%Y-%m-%d) train, full corpus ($(nproc) cores): ${wall:+$wall; }one run $one, peak RSS $((rss / 1024)) MiB; $stages"
echo "$line"
echo "$line" >> "$here/results/train.txt"
rm -f "$log"
