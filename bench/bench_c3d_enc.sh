#!/usr/bin/env bash
# The C3D reader on the six storage forms at corpus size: the corpus's
# C3D files (Intel float, as gelos writes them) copied by c3d_reencode into
# Intel int, DEC float/int and MIPS float/int under a temporary folder, each
# copy checked (bench_io c3d's checksum: the float forms the original's, the
# integer forms one another's; and c3d_enc_check.py reads every file with
# numpy apart from gelos: the same floats, or within half a scale step), then
# for each form `bench_io c3d DIR` against `bench_io raw DIR` (the files'
# bytes into memory) in one hyperfine invocation (-N, --warmup 2, RUNS runs),
# ROUNDS rounds with the forms in turn; target <= 1.5x the byte read.
# Ratios: per round the means' ratio and the user+system CPU ratio, then
# min-max and median over the rounds; the load average before each round.
# Usage: bench/bench_c3d_enc.sh BUILD_DIR C3D_DIR [ROUNDS [RUNS]]
#   e.g. bench/bench_c3d_enc.sh build-rel /tmp/full/raw/c3d 3
# Appends to bench/results/io.txt.
set -euo pipefail
build=${1:?usage: bench_c3d_enc.sh BUILD_DIR C3D_DIR [ROUNDS [RUNS]]}
src=${2:?usage: bench_c3d_enc.sh BUILD_DIR C3D_DIR [ROUNDS [RUNS]]}
rounds=${3:-3}
runs=${4:-10}
here=$(cd "$(dirname "$0")" && pwd)
py=/usr/bin/python3
[ -x "$py" ] || py=python3
command -v hyperfine > /dev/null || { echo "bench_c3d_enc.sh: hyperfine is not installed" >&2; exit 1; }
bio="$build/bench/bench_io"
work=$(mktemp -d /tmp/c3denc.XXXXXX)
trap 'rm -rf "$work"' EXIT
forms="intel-float intel-int dec-float dec-int mips-float mips-int"
ln -s "$(cd "$src" && pwd)" "$work/intel-float"
for f in $forms; do
  [ "$f" = intel-float ] && continue
  mkdir -p "$work/$f"
  "$build/bench/c3d_reencode" "$f" "$src" "$work/$f" > /dev/null
done
field() { sed -E "s/.* $1=([^ ]+).*/\1/" <<< "$2"; }
sum_of() { local l; l=$("$bio" c3d "$work/$1"); echo "$(field sum "$l") $(field empty "$l")"; }
ref_float=$(sum_of intel-float); ref_int=$(sum_of intel-int)
for f in $forms; do
  want=$ref_float; [[ $f == *-int ]] && want=$ref_int
  got=$(sum_of "$f")
  [ "$got" = "$want" ] || { echo "bench_c3d_enc.sh: $f: checksum $got, expected $want" >&2; exit 1; }
  [ "$f" = intel-float ] || "$py" "$here/c3d_enc_check.py" "$src" "$work/$f" "$f" > "$work/check_$f.txt" ||
    { cat "$work/check_$f.txt" >&2; exit 1; }
done
for i in $(seq "$rounds"); do
  cut -d' ' -f1 /proc/loadavg > "$work/load_$i.txt"
  for f in $forms; do
    cat "$work/$f"/*.c3d > /dev/null
    hyperfine -N --warmup 2 --runs "$runs" --export-json "$work/hf_${f}_$i.json" \
      "$bio c3d $work/$f" "$bio raw $work/$f" > /dev/null
  done
done
{
  echo "== $(date -u +%Y-%m-%d) bench_c3d_enc.sh ($(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)), $(ls "$src"/*.c3d | wc -l) takes, $rounds rounds of $runs runs"
  echo "checksums: float forms sum/empty $ref_float, integer forms $ref_int"
  cat "$work"/check_*.txt
  "$py" - "$work" "$rounds" "$forms" <<'PY'
import json, statistics, sys
work, rounds, forms = sys.argv[1], int(sys.argv[2]), sys.argv[3].split()
def spread(v, fmt="%.2f"):
    return (fmt + "-" + fmt + " (median " + fmt + ")") % (min(v), max(v), statistics.median(v))
print("load average before each round: " + ", ".join(open(f"{work}/load_{i}.txt").read().strip()
                                                  for i in range(1, rounds + 1)))
print("bench_io c3d / bench_io raw on each form, hyperfine means and user+system CPU:")
for f in forms:
    wall, cpu, g, r = [], [], [], []
    for i in range(1, rounds + 1):
        a, b = json.load(open(f"{work}/hf_{f}_{i}.json"))["results"]
        wall.append(a["mean"] / b["mean"])
        cpu.append((a["user"] + a["system"]) / (b["user"] + b["system"]))
        g.append(a["mean"])
        r.append(b["mean"])
    print("  %-11s %sx wall, %sx CPU; gelos %s s, raw %s s"
          % (f, spread(wall), spread(cpu), spread(g, "%.3f"), spread(r, "%.3f")))
PY
} | tee -a "$here/results/io.txt"
