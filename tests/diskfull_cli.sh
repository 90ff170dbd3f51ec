#!/usr/bin/env bash
# Writes that fail say why and where: on a full disk (a 160 KiB tmpfs in a
# private mount namespace) the C3D writer's error gives strerror's reason
# and the path the user asked for, never a staging or temporary path, and
# leaves nothing behind; an empty output path is a usage error naming the
# option.
# Usage: diskfull_cli.sh GELOS TMPDIR
set -u
gelos=$1
tmp=$2/diskfull
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/cli_check.sh"

"$gelos" synth --preset small -n 2 --no-audio -o "$tmp/raw" > /dev/null || exit 1

check "ingest -o '' is a usage error (2)" test "$(status "$gelos" ingest "$tmp/raw" -o '')" = 2
check "naming the option and what it needs" \
  grep -q "option '--output' (CORPUS) is an empty string, which names no file or folder" "$tmp/err"
check "generate -o '' too" test "$(status "$gelos" generate "$tmp" --face A-B-A -o '')" = 2
check "naming it" grep -q "option '--output' (OUT) is an empty string" "$tmp/err"

command -v unshare > /dev/null || { echo "unshare (util-linux) not found: the full disk is skipped"; exit 77; }
full=$tmp/full
mkdir -p "$full"
# the commands run inside a mount namespace of their own, so the tmpfs goes with it
inside() { # inside SCRIPT: run SCRIPT with a full 160 KiB tmpfs on $full
  unshare -m sh -c "mount -t tmpfs -o size=160k tmpfs '$full' || exit 77; $1"
}
if ! inside "true" > /dev/null 2>&1; then
  echo "cannot mount a tmpfs in a private mount namespace (needs root or user namespaces): skipped"
  exit 77
fi

inside "'$gelos' ingest '$tmp/raw' -o '$full/c' > '$tmp/out' 2> '$tmp/err'; echo \$? > '$tmp/rc';
  find '$full' -name '*.tmp-*' -o -name '.ingest-*' > '$tmp/left'"
check "ingest on a full disk exits 1" test "$(cat "$tmp/rc")" = 1
check "its error gives the reason" grep -q "writing C3D: No space left on device" "$tmp/err"
check "and the take's place in takes/, not the staging folder" \
  grep -q "$full/c/takes/s1_u001.c3d: writing C3D: No space left on device" "$tmp/err"
check "no staging path named" bash -c "! grep -q '\.ingest-' '$tmp/err'"
check "nothing left behind" test ! -s "$tmp/left"

inside "'$gelos' fill '$tmp/raw/s1_u001.csv' -o '$full/filled.c3d' > '$tmp/out' 2> '$tmp/err';
  echo \$? > '$tmp/rc'; ls -A '$full' > '$tmp/left'"
check "fill into a C3D on a full disk exits 1" test "$(cat "$tmp/rc")" = 1
check "naming the file asked for and the reason" \
  grep -q "$full/filled.c3d: .*No space left on device" "$tmp/err"
check "no temporary named" bash -c "! grep -q 'tmp-' '$tmp/err'"
check "and none left" test ! -s "$tmp/left"

echo "$((checks - fails)) of $checks checks passed"
[ $fails -eq 0 ]
