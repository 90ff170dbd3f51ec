#!/usr/bin/env bash
# gelos serve under load, on loopback only: CLIENTS (default 8) libmodbus
# clients each reading the current frame (122 registers) back to back for
# SECONDS (default 5; bench_serve caps it at 60 s and 10 million requests),
# while a monitor reads every frame's publish time from the ring.
# Usage: bench/bench_serve.sh BUILD_DIR [CLIENTS [SECONDS]]
# Appends to bench/results/serve.txt beside this script.
set -euo pipefail
build=${1:?usage: bench_serve.sh BUILD_DIR [CLIENTS [SECONDS]]}
clients=${2:-8}
secs=${3:-5}
here=$(cd "$(dirname "$0")" && pwd)
gelos=$build/cli/gelos
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$here/results"
"$gelos" synth --preset small --seed 3 --no-audio -n 3 -o "$work/raw" > /dev/null
"$gelos" ingest "$work/raw" -o "$work/corpus" > /dev/null
"$gelos" serve "$work/corpus" --port 0 > "$work/server.txt" 2>&1 &
pid=$!
port=
for _ in $(seq 1 300); do
  port=$(sed -n 's/^serve: listening on 127.0.0.1:\([0-9]*\)$/\1/p' "$work/server.txt")
  [ -n "$port" ] && break
  sleep 0.1
done
[ -n "$port" ] || { cat "$work/server.txt"; kill $pid; exit 1; }
out=$("$build/bench/bench_serve" "$port" "$clients" "$secs")
kill -TERM $pid
wait $pid
{
  echo "# $(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "# bench/bench_serve.sh $build $clients $secs"
  echo "$out"
  tail -n 2 "$work/server.txt"
} | tee -a "$here/results/serve.txt"
