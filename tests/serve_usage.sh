#!/usr/bin/env bash
# gelos serve's options: the usage errors (exit 2, the message naming the
# option and what was found, the first bad option in the order --port,
# --max-clients, --realtime, --source), and what the server says at start
# and on SIGTERM with --realtime off and with --source given or not.
# Usage: serve_usage.sh GELOS CORPUS TMPDIR
set -u
gelos=$1; corpus=$2; tmp=$3/serve_usage
rm -rf "$tmp"; mkdir -p "$tmp"
fail=0
check() { if [ "$1" = 0 ]; then echo "ok   $2"; else echo "FAIL $2"; fail=$((fail + 1)); fi; }

# usage WANT ARGS...: exit 2 and WANT as the first line of stderr, then the
# usage line
usage() {
  want=$1; shift
  "$gelos" serve "$@" > "$tmp/out.txt" 2> "$tmp/err.txt"
  rc=$?
  first=$(sed -n 1p "$tmp/err.txt")
  second=$(sed -n 2p "$tmp/err.txt")
  [ $rc = 2 ] && [ "$first" = "$want" ] && [ ! -s "$tmp/out.txt" ] &&
    [ "$second" = "usage: gelos serve [options] CORPUS (see 'gelos serve --help')" ]
  check $? "serve $* -> exit $rc: $first"
}
usage "gelos serve: exactly one CORPUS folder is needed"
usage "gelos serve: --realtime: expected on or off, found 'maybe'" "$corpus" --realtime maybe
usage "gelos serve: --realtime: expected on or off, found 'On'" "$corpus" --realtime On
usage "gelos serve: --realtime: expected on or off, found ''" "$corpus" --realtime=
usage "gelos serve: --source: expected takes or models, found 'nope'" "$corpus" --source nope
usage "gelos serve: --port: expected 0 to 65535, found 70000" "$corpus" --port 70000 --realtime maybe
usage "gelos serve: --max-clients: expected 1 to 1000, found 0" "$corpus" --max-clients 0 --realtime maybe
usage "gelos serve: --realtime: expected on or off, found 'maybe'" "$corpus" --realtime maybe --source nope

# serve_run NAME ARGS...: start, wait for the listening line, SIGTERM; the
# output in $tmp/NAME.txt, the exit code in rc
serve_run() {
  name=$1; shift
  "$gelos" serve "$corpus" --port 0 "$@" > "$tmp/$name.txt" 2>&1 &
  pid=$!
  for _ in $(seq 1 600); do
    grep -q '^serve: listening on ' "$tmp/$name.txt" && break
    kill -0 $pid 2> /dev/null || break
    sleep 0.1
  done
  kill -TERM $pid 2> /dev/null
  wait $pid
  rc=$?
}
serve_run off --realtime off
grep -q '^serve: [0-9]* takes, [0-9]* markers, [0-9]* PCs from .*/takes (no trained models in models/: replaying takes)$' "$tmp/off.txt" &&
  grep -q '^serve: [0-9]* frames ([0-9]* late), ' "$tmp/off.txt" && ! grep -q 'SCHED_FIFO' "$tmp/off.txt"
check $(( $? != 0 || rc != 0 )) "serve --realtime off: replays takes (no models), no SCHED_FIFO line, exit $rc on SIGTERM"
serve_run takes --realtime off --source takes
grep -q '^serve: [0-9]* takes, [0-9]* markers, [0-9]* PCs from .*/takes$' "$tmp/takes.txt"
check $(( $? != 0 || rc != 0 )) "serve --source takes: the takes line without the note on models, exit $rc"
serve_run on --realtime on
grep -q '^serve: listening on 127.0.0.1:[0-9]*$' "$tmp/on.txt"
check $(( $? != 0 || rc != 0 )) "serve --realtime on: listens, exit $rc ($(grep -c 'SCHED_FIFO refused' "$tmp/on.txt") SCHED_FIFO line)"

[ $fail = 0 ] || { for f in "$tmp"/*.txt; do echo "--- $f"; cat "$f"; done; exit 1; }
echo "serve_usage: all passed"
