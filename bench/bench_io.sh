#!/usr/bin/env bash
# Capture-file reading and writing on the full synthetic corpus, each against
# its peer in the same hyperfine invocation (--warmup 1), the invocations
# repeated in ROUNDS rounds so that every peer meets the same machine:
#   Motive CSV: bench_io csv, one thread and one per CPU, vs pandas.read_csv
#               (bench/csv_pandas.py); targets >= 10x pandas, >= 1 GB/s on one core
#               (one thread is also run pinned to each CPU in turn, with taskset)
#   C3D read:   bench_io c3d vs bench_io raw (the bytes into memory) and
#               cat > /dev/null; target <= 1.5x the byte read
#   C3D write:  bench_io c3dwrite vs rawwrite (the same bytes, to a file in
#               /dev/shm), their own timers (loading the takes is not timed);
#               target <= 1.5x
#   C3D forms:  with ../shared/data/c3d present, bench_io c3d vs raw on the
#               six encodings of c3d.org sample 1 (s01_Eb015{p,s,v}{i,r}: Intel,
#               MIPS, DEC; integer, float), each file 100 times over
# Every command prints its checksum; the script stops when gelos's and the
# peer's differ. Ratios: per round, then min-max and median over the rounds;
# the load average is recorded before each round (the machine is shared).
# Usage: bench/bench_io.sh BUILD_DIR [CORPUS_DIR [ROUNDS]]
# Appends to bench/results/io.txt.
set -euo pipefail
build=${1:?usage: bench_io.sh BUILD_DIR [CORPUS_DIR [ROUNDS]]}
here=$(cd "$(dirname "$0")" && pwd)
corpus=${2:-}
rounds=${3:-3}
py=/usr/bin/python3
[ -x "$py" ] || py=python3
command -v hyperfine > /dev/null || { echo "bench_io.sh: hyperfine is not installed" >&2; exit 1; }
if [ -z "$corpus" ]; then
  corpus=$(mktemp -d)/full
  "$build/cli/gelos" synth --preset full --seed 1 --no-audio -o "$corpus" > /dev/null
  made=1
fi
bio="$build/bench/bench_io"
work=$(mktemp -d)
out=/dev/shm/bench_io_$$.c3d
mkdir -p "$here/results"
field() { sed -E "s/.* $1=([^ ]+).*/\1/" <<< "$2"; }

# checksums, and a warm page cache
cat "$corpus"/*.csv "$corpus"/c3d/*.c3d > /dev/null
g1=$("$bio" --threads 1 csv "$corpus"); gt=$("$bio" --threads 0 csv "$corpus")
pd=$("$py" "$here/csv_pandas.py" "$corpus")
for a in "$gt" "$pd"; do
  if [ "$(field sum "$a") $(field empty "$a")" != "$(field sum "$g1") $(field empty "$g1")" ]; then
    echo "bench_io.sh: checksums differ: $g1 / $a" >&2; exit 1
  fi
done
gc=$("$bio" c3d "$corpus/c3d"); gw=$("$bio" c3dwrite "$corpus/c3d" "$out")

for i in $(seq "$rounds"); do
  cut -d' ' -f1 /proc/loadavg > "$work/load_$i.txt"
  hyperfine --warmup 1 --runs 2 --export-json "$work/csv_$i.json" \
    "$bio --threads 1 csv $corpus" "$bio --threads 0 csv $corpus" \
    "$py $here/csv_pandas.py $corpus" > /dev/null
  hyperfine --warmup 1 --runs 5 --export-json "$work/c3d_$i.json" \
    "$bio c3d $corpus/c3d" "$bio raw $corpus/c3d" "cat $corpus/c3d/*.c3d > /dev/null" > /dev/null
  # in-process timers of one run each, in turn
  for c in "--threads 1 csv $corpus" "--threads 0 csv $corpus" "c3d $corpus/c3d" \
           "raw $corpus/c3d" "c3dwrite $corpus/c3d $out" "rawwrite $corpus/c3d $out"; do
    "$bio" $c >> "$work/own_$i.txt"
  done
  "$py" "$here/csv_pandas.py" "$corpus" >> "$work/own_$i.txt"
  # one thread on each CPU in turn: this machine's virtual CPUs do not always
  # run at the same speed, and "on one core" is each core's own figure
  if command -v taskset > /dev/null; then
    for k in 1 2; do
      for c in $(seq 0 $(($(nproc) - 1))); do
        echo "cpu$c $(taskset -c "$c" "$bio" --threads 1 csv "$corpus")"
      done
    done >> "$work/percpu.txt"
  fi
done
rm -f "$out"

# the six C3D encodings of one capture, each file 100 times over
shared="$here/../../shared/data/c3d"
forms=""
if [ -f "$shared/s01_Eb015pi.c3d" ]; then
  for f in pi pr si sr vi vr; do
    mkdir -p "$work/form_$f"
    for k in $(seq -w 1 100); do ln -s "$shared/s01_Eb015$f.c3d" "$work/form_$f/x$k.c3d"; done
    forms="$forms $f"
  done
  cut -d' ' -f1 /proc/loadavg > "$work/load_forms.txt"
  for f in $forms; do
    hyperfine -N --warmup 1 --runs 5 --export-json "$work/form_$f.json" \
      "$bio c3d $work/form_$f" "$bio raw $work/form_$f" > /dev/null
    "$bio" c3d "$work/form_$f" > "$work/form_$f.txt"
  done
fi

{
  echo "== $(date -u +%Y-%m-%d) bench_io.sh ($(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)), corpus: $(ls "$corpus"/*.csv | wc -l) takes, $rounds rounds"
  echo "$g1"; echo "$gt"; echo "$pd"; echo "$gc"; echo "$gw"
  "$py" - "$work" "$rounds" "$forms" <<'PY'
import json, os, re, statistics, sys
work, rounds, forms = sys.argv[1], int(sys.argv[2]), sys.argv[3].split()
def spread(v, fmt="%.2f"):
    return (fmt + "-" + fmt + " (median " + fmt + ")") % (min(v), max(v), statistics.median(v))
hf = {"csv": [], "c3d": []}
own = []
for i in range(1, rounds + 1):
    for k in hf:
        r = json.load(open(f"{work}/{k}_{i}.json"))["results"]
        hf[k].append([x["mean"] for x in r])
    d = {}
    for line in open(f"{work}/own_{i}.txt"):
        f = dict(re.findall(r"(\w+)=(\S+)", line))
        name = line.split()[0]
        if name == "csv":
            name = "csv1" if "csv1" not in d else "csvT"
        d[name] = f
    own.append(d)
print("load average before each round: " + ", ".join(open(f"{work}/load_{i}.txt").read().strip()
                                                  for i in range(1, rounds + 1)))
c = hf["csv"]
print("hyperfine, whole commands (process start, python and pandas import included):")
print("  csv: pandas / gelos 1 thread  " + spread([r[2] / r[0] for r in c]) + "x;"
      " pandas / gelos threads " + spread([r[2] / r[1] for r in c]) + "x;"
      " gelos 1 thread " + spread([r[0] for r in c], "%.3f") + " s, pandas "
      + spread([r[2] for r in c], "%.2f") + " s")
cpu = {"csv": []}
for i in range(1, rounds + 1):
    r = json.load(open(f"{work}/csv_{i}.json"))["results"]
    cpu["csv"].append(r[0]["user"] + r[0]["system"])
mbytes = float(dict(re.findall(r"(\w+)=(\S+)", open(f"{work}/own_1.txt").readline()))["bytes"]) / 1e6
print("  csv: gelos 1 thread per CPU second of the whole command (user + system) "
      + spread([mbytes / x for x in cpu["csv"]], "%.0f") + " MB/s")
c = hf["c3d"]
print("  c3d: gelos / raw read " + spread([r[0] / r[1] for r in c]) + "x;"
      " gelos / cat " + spread([r[0] / r[2] for r in c]) + "x;"
      " gelos " + spread([r[0] for r in c], "%.3f") + " s, raw " + spread([r[1] for r in c], "%.3f")
      + " s, cat " + spread([r[2] for r in c], "%.3f") + " s")
s = lambda d, k: float(d[k]["seconds"])
mb = lambda d, k: float(d[k]["bytes"]) / 1e6
print("in-process timers (the reading or writing only):")
print("  csv: pandas / gelos 1 thread " + spread([s(d, "pandas") / s(d, "csv1") for d in own]) + "x;"
      " pandas / gelos threads " + spread([s(d, "pandas") / s(d, "csvT") for d in own]) + "x")
print("  csv MB/s: gelos 1 thread " + spread([mb(d, "csv1") / s(d, "csv1") for d in own], "%.0f")
      + " (per CPU second " + spread([mb(d, "csv1") / float(d["csv1"]["cpu"]) for d in own], "%.0f")
      + "), threads " + spread([mb(d, "csvT") / s(d, "csvT") for d in own], "%.0f")
      + ", pandas " + spread([mb(d, "pandas") / s(d, "pandas") for d in own], "%.0f"))
if os.path.exists(f"{work}/percpu.txt"):
    per = {}
    for line in open(f"{work}/percpu.txt"):
        f = dict(re.findall(r"(\w+)=(\S+)", line))
        per.setdefault(line.split()[0], []).append(float(f["bytes"]) / 1e6 / float(f["seconds"]))
    print("  csv MB/s, gelos 1 thread pinned to each CPU in turn (taskset, %d runs each): " %
          len(next(iter(per.values()))) + "; ".join("%s %s" % (k, spread(v, "%.0f"))
                                                   for k, v in sorted(per.items())))
print("  c3d read: gelos / raw " + spread([s(d, "c3d") / s(d, "raw") for d in own]) + "x;"
      " write (one pass each; bench_c3d_write.sh repeats them): gelos / raw " + spread([s(d, "c3dwrite") / s(d, "rawwrite") for d in own]) + "x"
      " (CPU " + spread([float(d["c3dwrite"]["cpu"]) / float(d["rawwrite"]["cpu"]) for d in own]) + "x)")
if forms:
    print("C3D encodings of c3d.org sample 1, 100 files each (load %s), hyperfine means:"
          % open(f"{work}/load_forms.txt").read().strip())
    names = {"pi": "Intel int", "pr": "Intel float", "si": "MIPS int", "sr": "MIPS float",
             "vi": "DEC int", "vr": "DEC float"}
    base = None
    for f in forms:
        r = json.load(open(f"{work}/form_{f}.json"))["results"]
        g, raw = r[0]["mean"], r[1]["mean"]
        base = base or g
        chk = re.search(r"sum=(\S+) empty=(\S+)", open(f"{work}/form_{f}.txt").read())
        print("  %-11s gelos %.3f s, raw read %.3f s: %.1fx the raw read, %.2fx Intel int"
              " (sum %s, %s empty)" % (names[f], g, raw, g / raw, g / base, chk[1], chk[2]))
PY
} | tee -a "$here/results/io.txt"
rm -rf "$work"
[ -n "${made:-}" ] && rm -rf "$corpus"
exit 0
