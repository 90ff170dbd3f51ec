#!/bin/sh
# Every TextGrid gelos exported opens in Praat (run headless), with the
# tiers face, head, flags and as many intervals as gelos's own label files.
# usage: praat_check.sh CORPUS
set -u
corpus=$1
here=$(cd "$(dirname "$0")" && pwd)
if ! command -v praat > /dev/null 2>&1; then
    echo "skipped: praat not installed (Debian package 'praat')"
    exit 77
fi
n=0
fail=0
for tg in "$corpus"/annotations/*.TextGrid; do
    [ -f "$tg" ] || continue
    utt=$(basename "$tg" .TextGrid)
    out=$(praat --run "$here/praat_tiers.praat" "$(cd "$(dirname "$tg")" && pwd)/$utt.TextGrid" 2>&1)
    if [ $? -ne 0 ]; then
        echo "FAIL $utt: praat could not read it: $out"
        fail=1
        continue
    fi
    face=$(grep -c . "$corpus/hts/face/labels/mono/$utt.lab")
    head=$(grep -c . "$corpus/hts/head/labels/mono/$utt.lab")
    # the flags tier: as many intervals as gelos wrote into the file
    flags=$(awk '/name = "flags"/ { f = 1 } f && /intervals: size/ { print $4; exit }' "$tg")
    expect=$(printf 'tiers 3\nface intervals %s\nhead intervals %s\nflags intervals %s' "$face" "$head" "$flags")
    if [ "$out" != "$expect" ]; then
        echo "FAIL $utt: praat says"
        echo "$out"
        echo "expected"
        echo "$expect"
        fail=1
    else
        echo "ok $utt: $(echo "$out" | tr '\n' ' ')"
    fi
    n=$((n + 1))
done
if [ "$n" -eq 0 ]; then
    echo "FAIL: no TextGrid in $corpus/annotations"
    exit 1
fi
echo "$n TextGrids read by $(praat --version)"
exit $fail
