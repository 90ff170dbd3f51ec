#!/usr/bin/env bash
# MLPG: gelos (bench_mlpg) against SPTK's mlpg on the same stream of
# per-frame Gaussians (static + delta + delta-delta, default windows).
# SPTK solves time-recursively within a range of influenced frames (-s,
# default 30) and handles the ends its own way, so the comparison leaves 30
# frames at each end out. Appends to bench/results/mlpg.txt.
# Usage: bench/bench_mlpg.sh BUILD_DIR [FRAMES [DIM]]
set -euo pipefail
build=${1:?usage: bench_mlpg.sh BUILD_DIR [FRAMES [DIM]]}
frames=${2:-200000}
dim=${3:-4}
here=$(cd "$(dirname "$0")" && pwd)
sptk=$(command -v mlpg || true)
[ -n "$sptk" ] || sptk=/usr/libexec/sptk/bin/mlpg
[ -x "$sptk" ] || { echo "bench_mlpg: SPTK mlpg not found (Debian sptk)"; exit 1; }
py=/usr/bin/python3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
g=$("$build/bench/bench_mlpg" "$frames" "$dim" "$work")
g_s=$(sed -n 's/.*: \([0-9.]*\) s (best of 5)/\1/p' <<< "$g")
best=
for run in 1 2 3; do
  s0=$(date +%s.%N)
  "$sptk" -m $((dim - 1)) -d -0.5 0 0.5 -d 1 -2 1 -i 0 -s 30 "$work/sptk_in.f32" > "$work/sptk_out.f32"
  s1=$(date +%s.%N)
  t=$("$py" -c "print(f'{$s1 - $s0:.4f}')")
  if [ -z "$best" ] || "$py" -c "import sys; sys.exit(0 if $t < $best else 1)"; then best=$t; fi
done
cmp=$("$py" - "$work" "$dim" <<'PY'
import sys
import numpy as np
w, dim = sys.argv[1], int(sys.argv[2])
g = np.fromfile(f"{w}/gelos_out.f32", dtype="<f4").reshape(-1, dim).astype(float)
s = np.fromfile(f"{w}/sptk_out.f32", dtype="<f4").reshape(-1, dim).astype(float)
i = slice(30, len(g) - 30)
print(f"largest difference away from the ends {np.abs(g[i] - s[i]).max() / np.abs(g[i]).max():.2g} relative")
PY
)
ratio=$("$py" -c "print(f'{$best / $g_s:.1f}')")
line="$(date -u +%Y-%m-%d) mlpg, $frames frames x $dim dims ($(nproc) cores): gelos ${g_s} s, SPTK mlpg -s 30 ${best} s (best of 3, with its float I/O); gelos ${ratio}x faster; $cmp"
echo "$line"
mkdir -p "$here/results"
echo "$line" >> "$here/results/mlpg.txt"
