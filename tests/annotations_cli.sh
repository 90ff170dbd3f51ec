#!/usr/bin/env bash
# CORPUS/annotations: the WAV is the corpus's own copy (never RAW's storage)
# and follows RAW's audio when it changes; a TextGrid or EAF and its
# fingerprint are one commit, at every kill point.
# Usage: annotations_cli.sh GELOS TMPDIR
set -u
gelos=$1
tmp=$2/annotations
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/cli_check.sh"
inode() { stat -c %d:%i "$1"; }

"$gelos" synth --preset small -n 2 -o "$tmp/raw" > /dev/null || exit 1
c=$tmp/corpus
for s in "ingest $tmp/raw -o $c" "clean $c" "segment --no-pictures $c"; do
  "$gelos" $s > /dev/null 2>&1 || { echo "gelos $s failed"; exit 1; }
done
u=s1_u001
check "export" test "$(status "$gelos" export "$c")" = 0
a=$c/annotations
check "the WAV is beside the TextGrid" test -s "$a/$u.wav"
check "with RAW's bytes" cmp -s "$tmp/raw/$u.wav" "$a/$u.wav"
check "in storage of its own (not a hard link)" test "$(inode "$tmp/raw/$u.wav")" != "$(inode "$a/$u.wav")"
check "RAW's WAV has one link" test "$(stat -c %h "$tmp/raw/$u.wav")" = 1
# The audio changes in RAW: the next export copies it again.
printf 'XYZW' | dd of="$tmp/raw/$u.wav" bs=1 seek=2000 conv=notrunc 2> /dev/null
check "export after the audio changed" test "$(status "$gelos" export "$c")" = 0
check "the WAV follows RAW's" cmp -s "$tmp/raw/$u.wav" "$a/$u.wav"
# A corpus an earlier gelos made, its WAV a hard link to RAW's: replaced by a copy.
rm "$a/$u.wav"; ln "$tmp/raw/$u.wav" "$a/$u.wav"
check "export over a hard-linked WAV" test "$(status "$gelos" export "$c")" = 0
check "the WAV no longer shares RAW's storage" test "$(inode "$tmp/raw/$u.wav")" != "$(inode "$a/$u.wav")"
check "and keeps its bytes" cmp -s "$tmp/raw/$u.wav" "$a/$u.wav"
printf 'abcd' | dd of="$a/$u.wav" bs=1 seek=3000 conv=notrunc 2> /dev/null
check "writing into the corpus's WAV leaves RAW alone" bash -c "! cmp -s '$tmp/raw/$u.wav' '$a/$u.wav'"

# Kill points: killed after each commit of an export, the next export
# writes the same files as an uninterrupted one, without taking gelos's own
# file for an annotator's correction.
rm -rf "$a"
"$gelos" export "$c" --take $u > /dev/null 2>&1 || exit 1
cp "$a/$u.TextGrid" "$tmp/ref.TextGrid"; cp "$a/$u.eaf" "$tmp/ref.eaf"
n=1
while [ $n -le 40 ]; do
  rm -rf "$a"
  GELOS_TEST_KILL_AFTER=$n "$gelos" export "$c" --take $u > /dev/null 2>&1
  rc=$?
  [ $rc = 0 ] && break
  check "killed after commit $n (exit $rc)" test $rc = 137
  check "after commit $n: the next export runs" test "$(status "$gelos" export "$c" --take $u)" = 0
  check "after commit $n: nothing taken for an annotator's edit" bash -c "! grep -q 'edited since' '$tmp/err'"
  check "after commit $n: the TextGrid is the uninterrupted one" cmp -s "$a/$u.TextGrid" "$tmp/ref.TextGrid"
  check "after commit $n: the EAF is the uninterrupted one" cmp -s "$a/$u.eaf" "$tmp/ref.eaf"
  # and an annotator's real edit after that is still kept
  echo '# edit' >> "$a/$u.TextGrid"
  "$gelos" export "$c" --take $u > /dev/null 2> "$tmp/err"
  check "after commit $n: an annotator's edit is kept" grep -q '# edit' "$a/$u.TextGrid"
  check "after commit $n: and said so" grep -q 'edited since' "$tmp/err"
  n=$((n + 1))
done
check "the export has kill points to try ($n)" test $n -ge 4

echo "$((checks - fails)) of $checks checks passed"
[ $fails -eq 0 ]
