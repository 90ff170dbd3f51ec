#!/usr/bin/env bash
# Label files that do not tile their take are errors at file:line, not
# silent repairs; take names HTS files cannot carry are refused at ingest
# before anything is written.
# Usage: labels_cli.sh GELOS TMPDIR
set -u
gelos=$1
tmp=$2/labels
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/cli_check.sh"

"$gelos" synth --preset small -n 3 --no-audio -o "$tmp/raw" > /dev/null || exit 1
c=$tmp/corpus
for s in "ingest $tmp/raw -o $c" "clean $c" "segment --no-pictures $c"; do
  "$gelos" $s > /dev/null 2>&1 || { echo "gelos $s failed"; exit 1; }
done
u=s1_u001
good=$c/segment/labels/$u.face.lab
# Three segments, ending at the take's end: "0 t1 X", "t1 t2 Y", "t2 end Z".
read -r _ t1 l1 < <(sed -n 1p "$good")
read -r _ t2 l2 < <(sed -n 2p "$good")
read -r _ end l3 < <(sed -n 3p "$good")
[ "$(wc -l < "$good")" = 3 ] || { echo "expected 3 segments in $good"; exit 1; }

try() { # try NAME CONTENT: annotate with $u's face labels replaced
  rm -rf "$tmp/$1"; cp -r "$c/segment/labels" "$tmp/$1"
  printf '%s' "$2" > "$tmp/$1/$u.face.lab"
  status "$gelos" annotate --face-labels "$tmp/$1" "$c"
}
check "the segment stage's labels annotate" \
  test "$(try same "$(cat "$good")"$'\n')" = 0
check "unsorted: exit 1" test "$(try unsorted "0 $t1 $l1"$'\n'"$t2 $end $l3"$'\n'"$t1 $t2 $l2"$'\n')" = 1
check "unsorted: file:line" grep -q "$u.face.lab:3:.*not in time order" "$tmp/err"
mid=$(( (t1 + t2) / 2 ))
check "overlap: exit 1" test "$(try overlap "0 $mid $l1"$'\n'"$t1 $t2 $l2"$'\n'"$t2 $end $l3"$'\n')" = 1
check "overlap: file:line" grep -q "$u.face.lab:2:.*overlap" "$tmp/err"
check "gap: exit 1" test "$(try gap "0 $t1 $l1"$'\n'"$mid $t2 $l2"$'\n'"$t2 $end $l3"$'\n')" = 1
check "gap: file:line" grep -q "$u.face.lab:2:.*a gap" "$tmp/err"
check "a gap at the start: exit 1" test "$(try start "$mid $t2 $l2"$'\n'"$t2 $end $l3"$'\n')" = 1
check "a gap at the start: file:line" grep -q "$u.face.lab:1:.*first segment starts" "$tmp/err"
check "past the end: exit 1" \
  test "$(try past "0 $t1 $l1"$'\n'"$t1 $t2 $l2"$'\n'"$t2 $((end + 10000000)) $l3"$'\n')" = 1
check "past the end: file:line" grep -q "$u.face.lab:3:.*past the take's end" "$tmp/err"
check "a blank line keeps the line numbers" \
  test "$(try blank "0 $t1 $l1"$'\n\n'"$t1 $t2 D"$'\n'"$t2 $end $l3"$'\n')" = 1
check "a class not A/B/C: file:line" grep -q "$u.face.lab:3:.*expected the label A, B or C, found \"D\"" "$tmp/err"
check "corrections are checked too" bash -c "mkdir -p '$c/corrections' && printf '0 $t1 $l1\n$mid $end $l3\n' > '$c/corrections/$u.head.lab' && ! '$gelos' annotate '$c' > /dev/null 2> '$tmp/err'"
check "a head label not neutral/osc: file:line" grep -q "corrections/$u.head.lab:1:.*expected the label neutral or osc" "$tmp/err"
rm -f "$c/corrections/$u.head.lab"

# Take names HTS label, script and MLF files cannot carry.
n=0
for name in "s1 u001" 's1.tmp-u001' $'s1\tu001' $'s1\nu001' 's1"u001' 's1*u001' "s1_$(printf 'x%.0s' $(seq 1 200))"; do
  n=$((n + 1))
  r=$tmp/names$n; mkdir -p "$r"
  cp "$tmp/raw/s2_u002.csv" "$r/"
  cp "$tmp/raw/$u.csv" "$r/$name.csv"
  check "name $n: ingest exits 1" test "$(status "$gelos" ingest "$r" -o "$tmp/names$n-corpus")" = 1
  check "name $n: nothing written" test ! -e "$tmp/names$n-corpus"
  check "name $n: the file is named, on one line" \
    bash -c "grep -q 'take name .*\\(holds\\|bytes\\)' '$tmp/err' && test \$(grep -c 'take name' '$tmp/err') = 1"
done
check "the name's fault is said" grep -q "HTS files carry at most 200" "$tmp/err"

echo "$((checks - fails)) of $checks checks passed"
[ $fails -eq 0 ]
