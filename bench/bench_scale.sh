#!/usr/bin/env bash
# The corpus stages ingest -> clean -> segment -> annotate -> blinks on
# synthetic corpora 1x, 4x and 16x the full one (250 takes each): corpus Fx
# holds the takes of seeds 1..F ('gelos synth --preset full --seed N
# --no-audio --no-csv'), each seed's sessions s1..s5 renamed s(5(N-1)+1)..
# s(5N) through hard links (ingest does not follow links out of its folder),
# so no two takes share a name and each seed's takes are sessions of their
# own (ingest takes the session from the file name, not from what the C3D
# records), 5F sessions of 50 takes. For each
# corpus and stage: wall, user and sys time and peak RSS (/usr/bin/time),
# and the wall and CPU time per take against the 1x corpus; segment's
# --json (its own timers) in WORK/segment-F.json.
# Usage: bench/bench_scale.sh GELOS WORK_DIR [FACTOR...]   (default 1 4 16)
# Appends to bench/results/scale.txt beside this script.
set -euo pipefail
gelos=${1:?usage: bench_scale.sh GELOS WORK_DIR [FACTOR...]}
work=${2:?usage: bench_scale.sh GELOS WORK_DIR [FACTOR...]}
shift 2
factors=("$@")
[ ${#factors[@]} -gt 0 ] || factors=(1 4 16)
here=$(cd "$(dirname "$0")" && pwd)
[ -x /usr/bin/time ] || { echo "bench_scale: /usr/bin/time missing"; exit 1; }
mkdir -p "$here/results" "$work/seeds"
max=0
for f in "${factors[@]}"; do [ "$f" -gt "$max" ] && max=$f; done
for n in $(seq 1 "$max"); do
  [ -d "$work/seeds/s$n/c3d" ] ||
    "$gelos" synth --preset full --seed "$n" --no-audio --no-csv -o "$work/seeds/s$n" > /dev/null
done
stages=(clean segment annotate blinks)
res=$work/scale.txt
echo "# $(date -u +%Y-%m-%dT%H:%MZ) $gelos ($(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg))" > "$res"
for f in "${factors[@]}"; do
  raw=$work/raw-$f
  c=$work/corpus-$f
  if [ ! -d "$raw" ]; then
    mkdir -p "$raw/c3d"
    for n in $(seq 1 "$f"); do
      for p in "$work/seeds/s$n"/c3d/*.c3d; do
        b=$(basename "$p")
        s=${b%%_*}
        s=${s#s}
        ln "$p" "$raw/c3d/s$((5 * (n - 1) + s))_${b#*_}"
      done
    done
  fi
  takes=$(find "$raw/c3d" -name '*.c3d' | wc -l)
  rm -rf "$c"
  /usr/bin/time -f "$f $takes ingest %e %U %S %M" -a -o "$res" "$gelos" ingest "$raw" -o "$c" > /dev/null
  for s in "${stages[@]}"; do
    out=/dev/null
    json=()
    # segment's own timers (load, pca, gmm, labels, refine) beside
    if [ "$s" = segment ]; then out=$work/segment-$f.json; json=(--json); fi
    /usr/bin/time -f "$f $takes $s %e %U %S %M" -a -o "$res" "$gelos" "$s" "$c" "${json[@]}" > "$out"
  done
  [ "$f" = "${factors[-1]}" ] || rm -rf "$c"
done
python3 - "$res" << 'EOF' | tee "$work/scale-table.txt"
import sys
rows = [l.split() for l in open(sys.argv[1]) if not l.startswith("#")]
print(open(sys.argv[1]).readline().strip())
base = {}
tot = {}
for f, n, s, w, u, sy, m in rows:
    f, n, w, cpu, m = int(f), int(n), float(w), float(u) + float(sy), int(m) / 1024
    t = tot.setdefault(f, [n, 0, 0, 0])
    t[1] += w; t[2] += cpu; t[3] = max(t[3], m)
    if f == 1:
        base[s] = (w / n, cpu / n)
    bw, bc = base.get(s, (w / n, cpu / n))
    print(f"{f:>3}x {n:>5} takes {s:<9} wall {w:7.2f} s  cpu {cpu:7.2f} s  peak RSS {m:6.0f} MiB"
          f"  per take: wall {1000 * w / n:6.1f} ms ({w / n / bw:.2f}x 1x), cpu {1000 * cpu / n:6.1f} ms ({cpu / n / bc:.2f}x)")
for f, (n, w, cpu, m) in sorted(tot.items()):
    b = tot[min(tot)]
    print(f"{f:>3}x {n:>5} takes all stages wall {w:7.2f} s  cpu {cpu:7.2f} s  peak RSS {m:6.0f} MiB"
          f"  per take: wall {w / n / (b[1] / b[0]):.2f}x 1x, cpu {cpu / n / (b[2] / b[0]):.2f}x")
EOF
python3 - "$work" "${factors[@]}" << 'EOF' | tee -a "$work/scale-table.txt"
import json, sys
for f in sys.argv[2:]:
    try:
        s = json.load(open(f"{sys.argv[1]}/segment-{f}.json"))["seconds"]
    except (OSError, KeyError, ValueError):
        continue
    print(f"{f:>3}x segment seconds: " + ", ".join(f"{k} {v:.2f}" for k, v in s.items()))
EOF
{ echo "== $(date -u +%Y-%m-%d) bench_scale"; cat "$work/scale-table.txt"; } >> "$here/results/scale.txt"
