#!/usr/bin/env bash
# Two bench_io commands (two builds, or two modes) run alternately N times,
# for a before/after comparison on a shared machine: the minimum and median
# of each one's in-process CPU timer (cpu=) and wall timer (seconds=), and
# B's over A's.
# Usage: bench/bench_io_ab.sh N "CMD_A" "CMD_B"
#   e.g. bench/bench_io_ab.sh 8 "main-rel/bench/bench_io --threads 1 csv DIR" \
#                               "build-rel/bench/bench_io --threads 1 csv DIR"
set -euo pipefail
n=${1:?usage: bench_io_ab.sh N CMD_A CMD_B}
a=${2:?usage: bench_io_ab.sh N CMD_A CMD_B}
b=${3:?usage: bench_io_ab.sh N CMD_A CMD_B}
echo "load $(cut -d' ' -f1-3 /proc/loadavg)"
for i in $(seq "$n"); do
  echo "A $($a)"
  echo "B $($b)"
done | python3 -c '
import re, statistics as S, sys
cpu = {"A": [], "B": []}
wall = {"A": [], "B": []}
for line in sys.stdin:
    f = dict(re.findall(r"(\w+)=(\S+)", line))
    cpu[line[0]].append(float(f["cpu"]))
    wall[line[0]].append(float(f["seconds"]))
for k in "AB":
    print("%s cpu min %.3f median %.3f s | wall min %.3f median %.3f s"
          % (k, min(cpu[k]), S.median(cpu[k]), min(wall[k]), S.median(wall[k])))
print("B / A: cpu min %.3f, median %.3f; wall min %.3f, median %.3f"
      % (min(cpu["B"]) / min(cpu["A"]), S.median(cpu["B"]) / S.median(cpu["A"]),
         min(wall["B"]) / min(wall["A"]), S.median(wall["B"]) / S.median(wall["A"])))'
echo "load $(cut -d' ' -f1-3 /proc/loadavg)"
