#!/usr/bin/env bash
# PCA + GMM segmentation of the full synthetic corpus (250 takes, 288,905
# frames): gelos segment against scikit-learn's PCA + GaussianMixture on the
# same matrix with the same restarts and tolerance. Peak memory of both.
# Usage: bench/bench_segment.sh PATH/TO/gelos [WORK_DIR]
# Appends to bench/results/segment.txt beside this script.
set -euo pipefail
gelos=${1:?usage: bench_segment.sh GELOS [WORK_DIR]}
work=${2:-$(mktemp -d)}
here=$(cd "$(dirname "$0")" && pwd)
restarts=10
tol=1e-6
py=/usr/bin/python3
[ -x "$py" ] || py=python3
"$py" -c "import numpy, sklearn" 2>/dev/null || { echo "bench_segment: python3-sklearn missing"; exit 1; }
mkdir -p "$here/results" "$work"
if [ ! -d "$work/corpus/takes" ]; then
  "$gelos" synth --preset full --seed 1 --no-audio -o "$work/raw" > /dev/null
  "$gelos" ingest "$work/raw" -o "$work/corpus" > /dev/null
fi
log=$(mktemp)
/usr/bin/time -v "$gelos" segment "$work/corpus" --source takes --restarts $restarts --tol $tol \
  --truth "$work/raw/truth" --dump "$work/dump" --json > "$work/gelos.json" 2> "$log"
g_rss=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$log")
g_wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$log")
read -r g_load g_pca g_gmm <<< "$("$py" -c "import json,sys; s=json.load(open(sys.argv[1]))['seconds']; print(s['load'], s['pca'], s['gmm'])" "$work/gelos.json")"
/usr/bin/time -v "$py" "$here/segment_sklearn.py" "$work/dump" $restarts $tol > "$work/sk.txt" 2> "$log"
s_rss=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$log")
sk=$(cat "$work/sk.txt")
s_pca=$(sed -n 's/.*sklearn_pca_s=\([0-9.]*\).*/\1/p' "$work/sk.txt")
s_gmm=$(sed -n 's/.*sklearn_gmm_s=\([0-9.]*\).*/\1/p' "$work/sk.txt")
ratio=$("$py" -c "print(f'{($s_pca + $s_gmm) / ($g_pca + $g_gmm):.1f}')")
line="$(date -u +%Y-%m-%d) segment, full corpus, $restarts restarts, tol $tol ($(nproc) cores): gelos PCA ${g_pca}s + GMM ${g_gmm}s (load ${g_load}s, whole command $g_wall, peak RSS $((g_rss / 1024)) MiB); scikit-learn PCA ${s_pca}s + GMM ${s_gmm}s (peak RSS $((s_rss / 1024)) MiB); ${ratio}x faster; $sk"
echo "$line"
echo "$line" >> "$here/results/segment.txt"
rm -f "$log"
