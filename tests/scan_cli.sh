#!/usr/bin/env bash
# Folder scans that stay inside RAW: the corpus written inside the input
# folder is not read back, links leading out of RAW are not followed, each
# real folder is read once (loops), a file reached under two names is one
# capture. The folders are built here.
# Usage: scan_cli.sh GELOS TMPDIR
set -u
gelos=$1
tmp=$2/scan
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/cli_check.sh"
ntakes() { ls "$1/takes/" 2> /dev/null | grep -c '\.c3d$'; }

"$gelos" synth --preset small -n 3 --no-audio -o "$tmp/src" > /dev/null || exit 1

# C3D captures at the top of RAW, the corpus inside RAW: the second ingest
# (after clean wrote CORPUS/clean/*.c3d with the same names) must read the
# captures, not the corpus's own files.
r=$tmp/raw; mkdir -p "$r"; cp "$tmp/src/c3d/"*.c3d "$r/"
check "first ingest into RAW/corpus" test "$(status "$gelos" ingest "$r" -o "$r/corpus")" = 0
check "clean" test "$(status "$gelos" clean "$r/corpus")" = 0
check "second ingest" test "$(status "$gelos" ingest "$r" -o "$r/corpus")" = 0
check "3 takes" test "$(ntakes "$r/corpus")" = 3
check "every source is a capture of RAW, none the corpus's" \
  test "$(grep '"source"' "$r/corpus/manifest.json" | grep -vc /corpus/)" = 3
check "no duplicate taken from the corpus" bash -c "! grep -q 'corpus/clean' '$r/corpus/manifest.json'"
# Another gelos corpus inside RAW is not read either.
check "ingest into a corpus beside RAW/corpus" test "$(status "$gelos" ingest "$r" -o "$tmp/outside")" = 0
check "3 takes, RAW/corpus left out" test "$(ntakes "$tmp/outside")" = 3
check "with a warning naming it" grep -q "corpus.*skipped" "$tmp/err"

# A link up to RAW's parent: a sibling folder's takes stay out.
mkdir -p "$tmp/up/raw" "$tmp/up/sibling"
cp "$tmp/src/"s1_u001.csv "$tmp/up/raw/"
cp "$tmp/src/"s2_u002.csv "$tmp/up/sibling/"
ln -s .. "$tmp/up/raw/up"
check "ingest with up -> .." test "$(status "$gelos" ingest "$tmp/up/raw" -o "$tmp/up/corpus")" = 0
check "only RAW's take" test "$(ntakes "$tmp/up/corpus")" = 1
check "the link is named as skipped" grep -q "raw/up: a symbolic link leading out of" "$tmp/err"
ln -s "$tmp/up/sibling/s2_u002.csv" "$tmp/up/raw/borrowed.csv"
check "ingest with a file link out of RAW" test "$(status "$gelos" ingest "$tmp/up/raw" -o "$tmp/up/corpus2")" = 0
check "the linked file stays out" test "$(ntakes "$tmp/up/corpus2")" = 1

# Loops: each real folder once.
mkdir -p "$tmp/loop/raw/a/b"
cp "$tmp/src/"*.csv "$tmp/loop/raw/a/b/"
ln -s .. "$tmp/loop/raw/a/b/back"
ln -s . "$tmp/loop/raw/self"
ln -s a "$tmp/loop/raw/again"
check "ingest with loops" test "$(status "$gelos" ingest "$tmp/loop/raw" -o "$tmp/loop/corpus")" = 0
check "3 takes" test "$(ntakes "$tmp/loop/corpus")" = 3
check "no capture found twice" bash -c "! grep -q also_found '$tmp/loop/corpus/manifest.json'"
check "the folder read again is named" grep -q "a symbolic link to a folder already read" "$tmp/err"
# The same file under two names (a link inside RAW) is one capture.
ln -s a/b/s1_u001.csv "$tmp/loop/raw/alias.csv"
check "ingest with an alias" test "$(status "$gelos" ingest "$tmp/loop/raw" -o "$tmp/loop/corpus3")" = 0
check "still 3 takes" test "$(ntakes "$tmp/loop/corpus3")" = 3
check "the alias read once" grep -q "alias.csv: the same file as" "$tmp/err"

# The session is the file name's: a C3D written by gelos records its
# session ("s1"), and a copy of it under another session's name moves there.
mkdir -p "$tmp/sess"
cp "$tmp/src/c3d/s1_u001.c3d" "$tmp/sess/s7_u001.c3d"
cp "$tmp/src/c3d/s1_u001.c3d" "$tmp/sess/nosession.c3d"
check "ingest of renamed C3D" test "$(status "$gelos" ingest "$tmp/sess" -o "$tmp/sess/corpus")" = 0
check "s7_u001 in session s7" python3 -c "
import json, sys
m = json.load(open(sys.argv[1]))
s = {t['name']: t['session'] for t in m['takes']}
sys.exit(0 if s == {'s7_u001': 's7', 'nosession': 's1'} else print(s) or 1)" "$tmp/sess/corpus/manifest.json"

echo "$((checks - fails)) of $checks checks passed"
[ $fails -eq 0 ]
