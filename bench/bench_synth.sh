#!/usr/bin/env bash
# Wall time and peak memory of `gelos synth --preset full` (250 utterances,
# about 48 minutes of capture). Usage: bench/bench_synth.sh PATH/TO/gelos [OUT_DIR]
# Appends a line to bench/results/synth.txt beside this script.
set -euo pipefail
gelos=${1:?usage: bench_synth.sh GELOS [OUT_DIR]}
out=${2:-$(mktemp -d)/full}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$here/results"
rm -rf "$out"
log=$(mktemp)
/usr/bin/time -v "$gelos" synth --preset full --seed 1 -o "$out" > /dev/null 2> "$log"
wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$log")
rss=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$log")
user=$(awk -F': ' '/User time/ {print $2}' "$log")
size=$(du -sh "$out" | cut -f1)
line="$(date -u +%Y-%m-%d) synth --preset full: wall $wall, user ${user}s, peak RSS $((rss / 1024)) MiB, output $size ($(nproc) cores)"
echo "$line"
echo "$line" >> "$here/results/synth.txt"
rm -rf "$out" "$log"
