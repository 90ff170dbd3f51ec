#!/usr/bin/env bash
# The C3D writer against the byte write on the full corpus's takes:
# `bench_io --repeat R c3dwrite DIR /dev/shm/F` (every take loaded first,
# untimed, then written R times over, each to F) against `rawwrite` (the
# files' bytes written the same way), two ways, ROUNDS rounds:
#  - in-process timers: PAIRS alternate runs of the two (R = 3), the ratio of
#    each pair's CPU time and wall time; a pair's runs pinned to one CPU
#    (taskset), the pairs to each CPU in turn;
#  - whole commands: one hyperfine invocation (-N, --warmup 1) of the two
#    with R = 20 and with R = 0 (loading and checksumming only: both modes
#    load the takes and the bytes), the writing's ratio
#    (c3d_20 - c3d_0) / (raw_20 - raw_0).
# Each pair also runs `rawtouch` (rawwrite after reading every coordinate of
# the take: the least any writer of the takes does more than the byte write).
# With a second build (BASE, e.g. the main branch's), its c3dwrite is run
# beside in the pairs, for a before/after. Target: <= 1.5x the byte write.
# Usage: bench/bench_c3d_write.sh BUILD_DIR C3D_DIR [ROUNDS [PAIRS [BASE_BUILD]]]
# Appends to bench/results/io.txt.
set -euo pipefail
build=${1:?usage: bench_c3d_write.sh BUILD_DIR C3D_DIR [ROUNDS [PAIRS [BASE_BUILD]]]}
dir=${2:?usage: bench_c3d_write.sh BUILD_DIR C3D_DIR [ROUNDS [PAIRS [BASE_BUILD]]]}
rounds=${3:-3}
pairs=${4:-8}
base=${5:-}
here=$(cd "$(dirname "$0")" && pwd)
py=/usr/bin/python3
[ -x "$py" ] || py=python3
command -v hyperfine > /dev/null || { echo "bench_c3d_write.sh: hyperfine is not installed" >&2; exit 1; }
bio="$build/bench/bench_io"
work=$(mktemp -d)
out=/dev/shm/bench_c3d_write_$$.c3d
trap 'rm -rf "$work" "$out"' EXIT
gw=$("$bio" c3dwrite "$dir" "$out")
[ -z "$base" ] || gb=$("$base/bench/bench_io" c3dwrite "$dir" "$out")
for i in $(seq "$rounds"); do
  cut -d' ' -f1 /proc/loadavg > "$work/load_$i.txt"
  for k in $(seq "$pairs"); do
    # a pair's runs on one CPU, the pairs on each CPU in turn (this machine's
    # virtual CPUs do not always run at the same speed)
    pin=""
    command -v taskset > /dev/null && pin="taskset -c $((k % $(nproc)))"
    echo "c3d $($pin "$bio" --repeat 3 c3dwrite "$dir" "$out")"
    echo "raw $($pin "$bio" --repeat 3 rawwrite "$dir" "$out")"
    echo "touch $($pin "$bio" --repeat 3 rawtouch "$dir" "$out")"
    [ -z "$base" ] || echo "base $($pin "$base/bench/bench_io" --repeat 3 c3dwrite "$dir" "$out")"
  done > "$work/own_$i.txt"
  hyperfine -N --warmup 1 --runs 5 --export-json "$work/hf_$i.json" \
    "$bio --repeat 20 c3dwrite $dir $out" "$bio --repeat 20 rawwrite $dir $out" \
    "$bio --repeat 0 c3dwrite $dir $out" "$bio --repeat 0 rawwrite $dir $out" > /dev/null
done
{
  echo "== $(date -u +%Y-%m-%d) bench_c3d_write.sh ($(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)), $(ls "$dir"/*.c3d | wc -l) takes, $rounds rounds of $pairs pairs"
  echo "$gw"
  [ -z "$base" ] || echo "base: $gb"
  "$py" - "$work" "$rounds" <<'PY'
import json, re, statistics, sys
work, rounds = sys.argv[1], int(sys.argv[2])
def spread(v, fmt="%.2f"):
    return (fmt + "-" + fmt + " (median " + fmt + ")") % (min(v), max(v), statistics.median(v))
print("load average before each round: " + ", ".join(open(f"{work}/load_{i}.txt").read().strip()
                                                  for i in range(1, rounds + 1)))
cpu, wall, bcpu, tcpu, hf = [], [], [], [], []
t = {"c3d": [], "raw": [], "base": [], "touch": []}
for i in range(1, rounds + 1):
    runs = [(l.split()[0], dict(re.findall(r"(\w+)=(\S+)", l))) for l in open(f"{work}/own_{i}.txt")]
    c = [f for k, f in runs if k == "c3d"]
    r = [f for k, f in runs if k == "raw"]
    b = [f for k, f in runs if k == "base"]
    o = [f for k, f in runs if k == "touch"]
    for x, y in zip(o, r):
        tcpu.append(float(x["cpu"]) / float(y["cpu"]))
        t["touch"].append(float(x["cpu"]) / 3)
    for x, y in zip(c, r):
        cpu.append(float(x["cpu"]) / float(y["cpu"]))
        wall.append(float(x["seconds"]) / float(y["seconds"]))
        t["c3d"].append(float(x["cpu"]) / 3)
        t["raw"].append(float(y["cpu"]) / 3)
    for x, y in zip(b, r):
        bcpu.append(float(x["cpu"]) / float(y["cpu"]))
        t["base"].append(float(x["cpu"]) / 3)
    a, w, a0, w0 = json.load(open(f"{work}/hf_{i}.json"))["results"]
    hf.append((a["mean"] - a0["mean"]) / (w["mean"] - w0["mean"]))
print("in-process timers, %d pairs: c3dwrite / rawwrite CPU %sx, wall %sx"
      % (len(cpu), spread(cpu), spread(wall)))
print("  CPU per pass of the corpus: c3dwrite %s s, rawwrite %s s; the minima's ratio %.2fx"
      % (spread(t["c3d"], "%.4f"), spread(t["raw"], "%.4f"), min(t["c3d"]) / min(t["raw"])))
print("  the least a writer must do more: rawtouch (the coordinates read, then the bytes written) / "
      "rawwrite CPU %sx (%s s per pass; the minima's ratio %.2fx)"
      % (spread(tcpu), spread(t["touch"], "%.4f"), min(t["touch"]) / min(t["raw"])))
if bcpu:
    print("  base build's c3dwrite / rawwrite CPU %sx (%s s per pass; the minima's ratio %.2fx)"
          % (spread(bcpu), spread(t["base"], "%.4f"), min(t["base"]) / min(t["raw"])))
print("whole commands (hyperfine means, --repeat 20 less --repeat 0): c3dwrite / rawwrite %sx"
      % spread(hf))
PY
} | tee -a "$here/results/io.txt"
