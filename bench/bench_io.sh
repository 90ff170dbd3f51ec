#!/usr/bin/env bash
# Capture-file reading benchmarks on the full synthetic corpus, side by side
# with the peer in one run:
#   Motive CSV: gelos's reader vs pandas.read_csv (target: gelos >= 5x faster)
#   C3D (float): gelos's reader vs only reading the bytes (target: within 2x)
# Usage: bench/bench_io.sh BUILD_DIR [CORPUS_DIR]
# Appends to bench/results/io.txt.
set -euo pipefail
build=${1:?usage: bench_io.sh BUILD_DIR [CORPUS_DIR]}
here=$(cd "$(dirname "$0")" && pwd)
corpus=${2:-}
if [ -z "$corpus" ]; then
  corpus=$(mktemp -d)/full
  "$build/cli/gelos" synth --preset full --seed 1 --no-audio -o "$corpus" > /dev/null
  made=1
fi
mkdir -p "$here/results"
run() { # run NAME COMMAND... -> "line peakKiB"
  local log; log=$(mktemp)
  /usr/bin/time -v "$@" > "$log.out" 2> "$log"
  echo "$(cat "$log.out") peak_kib=$(awk -F': ' '/Maximum resident/ {print $2}' "$log")"
  rm -f "$log" "$log.out"
}
sync
# warm the page cache so every reader sees the same state
cat "$corpus"/*.csv "$corpus"/c3d/*.c3d > /dev/null
g_csv=$(run "$build/bench/bench_io" csv "$corpus")
p_csv=$(run "${PYTHON:-/usr/bin/python3}" "$here/csv_pandas.py" "$corpus")
g_c3d=$(run "$build/bench/bench_io" c3d "$corpus/c3d")
raw=$(run "$build/bench/bench_io" raw "$corpus/c3d")
sec() { sed -E 's/.*seconds=([0-9.]+).*/\1/' <<< "$1"; }
sum() { sed -E 's/.*sum=([-0-9.e+]+).*/\1/' <<< "$1"; }
{
  echo "== $(date -u +%Y-%m-%d) bench_io.sh ($(nproc) cores), corpus: $(ls "$corpus"/*.csv | wc -l) takes"
  echo "$g_csv"; echo "$p_csv"
  echo "csv: pandas / gelos time = $(awk "BEGIN {printf \"%.1f\", $(sec "$p_csv") / $(sec "$g_csv")}")x; checksums gelos $(sum "$g_csv") pandas $(sum "$p_csv")"
  echo "$g_c3d"; echo "$raw"
  echo "c3d: gelos / raw bytes time = $(awk "BEGIN {printf \"%.2f\", $(sec "$g_c3d") / $(sec "$raw")}")x"
} | tee -a "$here/results/io.txt"
[ -n "${made:-}" ] && rm -rf "$corpus"
exit 0
