#!/usr/bin/env bash
# The corpus stages ingest -> clean -> segment -> annotate -> blinks on the
# full synthetic corpus (250 takes, 48 min): each stage once in order with
# /usr/bin/time (wall, user, sys, peak RSS), then each stage again under
# hyperfine. With a second gelos (BASE, e.g. a build of the previous
# commit) both run in one hyperfine invocation per stage, interleaved, on
# copies of the same corpus, and their outputs are compared file by file
# (diff -r) at the end.
# Usage: bench/bench_pipeline.sh GELOS [RAW_DIR [WORK_DIR [BASE_GELOS [RUNS]]]]
# RAW_DIR defaults to a fresh 'gelos synth --preset full --seed 1'.
# Appends to bench/results/pipeline.txt beside this script.
set -euo pipefail
gelos=${1:?usage: bench_pipeline.sh GELOS [RAW_DIR [WORK_DIR [BASE_GELOS [RUNS]]]]}
raw=${2:-}
work=${3:-$(mktemp -d)}
base=${4:-}
runs=${5:-3}
here=$(cd "$(dirname "$0")" && pwd)
command -v hyperfine > /dev/null || { echo "bench_pipeline: hyperfine missing"; exit 1; }
[ -x /usr/bin/time ] || { echo "bench_pipeline: /usr/bin/time missing"; exit 1; }
mkdir -p "$here/results" "$work"
if [ -z "$raw" ]; then
  raw=$work/raw
  [ -d "$raw" ] || "$gelos" synth --preset full --seed 1 -o "$raw" > /dev/null
fi
stages=(clean segment annotate blinks)
out=$work/table.txt
: > "$out"

# one run of every stage, in order, on a fresh corpus at WORK/corpus (the
# same absolute path for both builds: the EAF exports and reports name it),
# then moved to DEST
one_pass() { # GELOS DEST
  local g=$1 c=$work/corpus s
  rm -rf "$c" "$2"
  /usr/bin/time -f "ingest %e %U %S %M" -o "$work/t" "$g" ingest "$raw" -o "$c" > /dev/null
  cat "$work/t" >> "$out"
  for s in "${stages[@]}"; do
    /usr/bin/time -f "$s %e %U %S %M" -o "$work/t" "$g" "$s" "$c" > /dev/null
    cat "$work/t" >> "$out"
  done
  # the timings are the one part that may differ (as in tests/determinism_cli.sh)
  sed -i '/^Time: /d' "$c/segment/report.txt"
  sed -i '/"seconds": {/,/}/d' "$c/segment/report.json"
  mv "$c" "$2"
}

echo "# $(date -u +%Y-%m-%dT%H:%MZ) $gelos on $raw ($(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg))" >> "$out"
one_pass "$gelos" "$work/after"
if [ -n "$base" ]; then
  echo "# before: $base" >> "$out"
  one_pass "$base" "$work/before"
  # .lock holds the pid of its last writer
  if diff -r -x .lock "$work/before" "$work/after" > "$work/diff.txt"; then
    echo "# outputs identical (diff -r, $(find "$work/after" -type f ! -name .lock | wc -l) files)" >> "$out"
  else
    echo "# OUTPUTS DIFFER: see $work/diff.txt" >> "$out"
  fi
fi
awk '/^#/ {print; next}
     {printf "%-9s wall %6.2f s  user %6.2f s  sys %5.2f s  peak RSS %5.0f MiB\n", $1, $2, $3, $4, $5 / 1024}
     ' "$out" > "$work/summary.txt"
cat "$work/summary.txt"

# every stage under hyperfine (a stage rewrites its own outputs; ingest
# writes a fresh folder each run)
hf=$work/hyperfine.txt
: > "$hf"
if [ -n "$base" ]; then
  hyperfine --warmup 1 --runs "$runs" -N --prepare "rm -rf $work/ing-a $work/ing-b" \
    -n "ingest before" "$base ingest $raw -o $work/ing-b" \
    -n "ingest after" "$gelos ingest $raw -o $work/ing-a" --export-json "$work/hf-ingest.json" >> "$hf"
  for s in "${stages[@]}"; do
    hyperfine --warmup 1 --runs "$runs" -N \
      -n "$s before" "$base $s $work/before" \
      -n "$s after" "$gelos $s $work/after" --export-json "$work/hf-$s.json" >> "$hf"
  done
else
  hyperfine --warmup 1 --runs "$runs" -N --prepare "rm -rf $work/ing-a" \
    -n "ingest" "$gelos ingest $raw -o $work/ing-a" --export-json "$work/hf-ingest.json" >> "$hf"
  for s in "${stages[@]}"; do
    hyperfine --warmup 1 --runs "$runs" -N -n "$s" "$gelos $s $work/after" \
      --export-json "$work/hf-$s.json" >> "$hf"
  done
fi
python3 - "$work" ingest "${stages[@]}" << 'EOF' | tee -a "$out"
import json, sys, statistics
work = sys.argv[1]
for s in sys.argv[2:]:
    r = json.load(open(f"{work}/hf-{s}.json"))["results"]
    t = {x["command"]: x["times"] for x in r}
    line = "  ".join(f"{k}: median {statistics.median(v):.2f} s ({min(v):.2f}-{max(v):.2f})"
                     for k, v in t.items())
    if len(r) == 2:
        b, a = r[0]["times"], r[1]["times"]
        rat = sorted(x / y for x in b for y in a)
        line += f"  before/after {statistics.median(b) / statistics.median(a):.2f}x" \
                f" (pairs {rat[0]:.2f}-{rat[-1]:.2f})"
    print(f"hyperfine {s}: {line}")
EOF
{ echo "== $(date -u +%Y-%m-%d) bench_pipeline"; cat "$work/summary.txt"; grep '^hyperfine' "$out"; } \
  >> "$here/results/pipeline.txt"
