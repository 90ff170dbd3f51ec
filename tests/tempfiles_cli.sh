#!/usr/bin/env bash
# SIGINT and SIGTERM remove the temporary files of render and eval too: the
# generated take render draws through, eval's C3D files of its side-by-side
# videos and the video being written. Kill points are exact
# (GELOS_TEST_KILL_AFTER=N raises GELOS_TEST_KILL_SIGNAL after the Nth
# commit); the process is stopped there, sent SIGTERM, and let go.
# Usage: tempfiles_cli.sh GELOS TMPDIR
set -u
gelos=$1
tmp=$2/tempfiles
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/cli_check.sh"

"$gelos" synth --preset small -n 8 --no-audio -o "$tmp/raw" > /dev/null || exit 1
c=$tmp/corpus
check "a trained corpus" bash -c "'$gelos' ingest '$tmp/raw' -o '$c' && '$gelos' clean '$c' &&
  '$gelos' segment --no-pictures '$c' && '$gelos' annotate --no-review --no-export '$c' &&
  '$gelos' blinks '$c' && '$gelos' train '$c' && '$gelos' train --stream method2 '$c'" \
  > /dev/null 2>&1

# stopped_at N PATTERN CMD...: run CMD stopped at its Nth commit; 0 when a
# file matching PATTERN exists there (the process is left stopped, its pid
# in $held), 1 when it does not (the process is killed).
stopped_at() {
  local n=$1 pat=$2; shift 2
  GELOS_TEST_KILL_AFTER=$n GELOS_TEST_KILL_SIGNAL=STOP "$@" > /dev/null 2> "$tmp/held.err" &
  held=$!
  for _ in $(seq 600); do
    [ "$(ps -o state= -p $held 2> /dev/null | tr -d ' ')" = T ] && break
    kill -0 $held 2> /dev/null || break
    sleep 0.1
  done
  if [ "$(ps -o state= -p $held 2> /dev/null | tr -d ' ')" = T ] &&
     [ -n "$(find "$tmp" -name "$pat" 2> /dev/null)" ]; then
    return 0
  fi
  kill -KILL $held 2> /dev/null; wait $held 2> /dev/null
  return 1
}
# term_held: SIGTERM to the stopped process, let it go; its exit code in $rc
term_held() { kill -TERM $held; kill -CONT $held; wait $held; rc=$?; }
# first_with PATTERN CMD...: the first kill point at which PATTERN exists
first_with() {
  local pat=$1 n; shift
  for n in $(seq 1 40); do
    stopped_at $n "$pat" "$@" && return 0
  done
  return 1
}

# render --generated: the laugh goes through a C3D beside the video
out=$tmp/laugh.avi
if first_with 'laugh.avi.tmp-*generated.c3d' "$gelos" render --generated "$c" --face A-B-A -o "$out"; then
  check "render stopped with its generated take beside the video" true
  term_held
  check "SIGTERM exits 143" test $rc = 143
  left=$(find "$tmp" -maxdepth 1 -name 'laugh.avi.tmp-*')
  check "and removes it" test -z "$left"
  [ -z "$left" ] || { echo "left behind:" $left; ls -l "$tmp"; } >&2
else
  check "render writes its generated take beside the video" false
fi

# eval: the four C3D files of a test take's side-by-side video
if first_with '*.tmp-*-method2.c3d' "$gelos" eval --plots 1 "$c"; then
  check "eval stopped with the C3D files of a video in eval/" true
  term_held
  check "SIGTERM exits 143" test $rc = 143
  left=$(find "$c/eval" -name '*.tmp-*')
  check "and removes them" test -z "$left"
  [ -z "$left" ] || { echo "left behind (the stopped eval was pid $held):" $left; ls -l "$c/eval"; } >&2
else
  check "eval writes the C3D files of its videos in eval/" false
fi

echo "$((checks - fails)) of $checks checks passed"
[ $fails -eq 0 ]
