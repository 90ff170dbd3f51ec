#!/bin/sh
# Every TextGrid gelos exported opens in Praat (run headless) with the
# tiers face, head and flags, and every interval Praat reads back (start,
# end, text) is the one gelos meant: face and head as gelos's own HTK
# label files (hts/<stream>/labels/mono/, 100 ns units) say, flags as the
# file's own text says. Then a TextGrid Praat itself saved, with a laugh's
# start moved by 0.1 s in Praat (as a text file, and as a UTF-16 short
# text file), is imported by gelos into a copy of the corpus: the
# corrections hold the moved boundary and nothing else changed.
# usage: praat_check.sh GELOS CORPUS TMPDIR
set -u
gelos=$1
corpus=$2
tmp=$3/praat_check
here=$(cd "$(dirname "$0")" && pwd)
if ! command -v praat > /dev/null 2>&1; then
    echo "skipped: praat not installed (Debian package 'praat')"
    exit 77
fi
rm -rf "$tmp"
mkdir -p "$tmp"
n=0
fail=0
for tg in "$corpus"/annotations/*.TextGrid; do
    [ -f "$tg" ] || continue
    utt=$(basename "$tg" .TextGrid)
    abs=$(cd "$(dirname "$tg")" && pwd)/$utt.TextGrid
    if ! praat --run "$here/praat_intervals.praat" "$abs" > "$tmp/$utt.praat.out" 2>&1; then
        echo "FAIL $utt: praat could not read it: $(cat "$tmp/$utt.praat.out")"
        fail=1
        continue
    fi
    # Praat's fixed$ writes 0 without decimals
    awk '$1 == "tiers" { print; next } { $2 = sprintf("%.9f", $2); $3 = sprintf("%.9f", $3); print }' \
        "$tmp/$utt.praat.out" > "$tmp/$utt.praat.txt"
    # what gelos meant: face and head from the label files, flags from the
    # file's text (long format: xmin, xmax, text lines of each interval)
    {
        echo "tiers 3"
        for s in face head; do
            awk -v s=$s 'NF >= 3 { printf "%s %.9f %.9f [%s]\n", s, $1 / 1e7, $2 / 1e7, $3 }' \
                "$corpus/hts/$s/labels/mono/$utt.lab"
        done
        awk '/name = "flags"/ { f = 1; next }
             f && /name = / { f = 0 }
             f && /intervals \[/ { i = 1; next }
             f && i && /xmin = / { a = $3 }
             f && i && /xmax = / { b = $3 }
             f && i && /text = / { t = $0; sub(/^[^"]*"/, "", t); sub(/" *$/, "", t)
                                   printf "flags %.9f %.9f [%s]\n", a, b, t; i = 0 }' "$tg"
    } > "$tmp/$utt.want.txt"
    if ! cmp -s "$tmp/$utt.praat.txt" "$tmp/$utt.want.txt"; then
        echo "FAIL $utt: praat read (<) against what gelos meant (>):"
        diff "$tmp/$utt.praat.txt" "$tmp/$utt.want.txt" | head -20
        fail=1
    else
        echo "ok $utt: $(grep -c '^face' "$tmp/$utt.praat.txt") face, $(grep -c '^head' "$tmp/$utt.praat.txt")" \
             "head, $(grep -c '^flags' "$tmp/$utt.praat.txt") flags intervals read back by Praat"
    fi
    n=$((n + 1))
done
if [ "$n" -eq 0 ]; then
    echo "FAIL: no TextGrid in $corpus/annotations"
    exit 1
fi
echo "$n TextGrids read by $(praat --version)"

# A TextGrid saved by Praat, imported by gelos.
utt=$(basename "$(ls "$corpus"/annotations/*.TextGrid | head -1)" .TextGrid)
cp -r "$corpus" "$tmp/corpus"
rm -rf "$tmp/corpus/corrections"
mkdir -p "$tmp/long" "$tmp/short"
moved=$(praat --run "$here/praat_edit.praat" "$(cd "$corpus/annotations" && pwd)/$utt.TextGrid" \
        "$tmp/long/$utt.TextGrid" "$tmp/short/$utt.TextGrid" 0.1 2>&1) ||
    { echo "FAIL: praat could not edit $utt: $moved"; exit 1; }
if head -c 2 "$tmp/short/$utt.TextGrid" | od -An -tx1 | grep -Eq 'fe ff|ff fe'; then
    echo "Praat saved the short text file in UTF-16"
else
    echo "Praat saved the short text file in UTF-8"
fi
for form in long short; do
    rm -rf "$tmp/corpus/corrections"
    if ! out=$("$gelos" import "$tmp/corpus" "$tmp/$form/$utt.TextGrid" 2>&1); then
        echo "FAIL: gelos import of Praat's $form TextGrid: $out"
        fail=1
        continue
    fi
    # the face labels with the laugh's start moved, frame-aligned (100 fps)
    awk -v m="$moved" 'NF >= 3 { k = n++; s[k] = $1; e[k] = $2; l[k] = $3 }
         END { t = sprintf("%d", m * 100 + 0.5) * 100000
               for (i = 1; i < n; i++) if (l[i] == "B") { s[i] = t; e[i - 1] = t; break }
               for (i = 0; i < n; i++) print s[i], e[i], l[i] }' \
        "$corpus/hts/face/labels/mono/$utt.lab" > "$tmp/want.face.lab"
    awk 'NF >= 3 { print $1, $2, $3 }' "$tmp/corpus/corrections/$utt.face.lab" > "$tmp/got.face.lab"
    awk 'NF >= 3 { print $1, $2, $3 }' "$corpus/hts/head/labels/mono/$utt.lab" > "$tmp/want.head.lab"
    awk 'NF >= 3 { print $1, $2, $3 }' "$tmp/corpus/corrections/$utt.head.lab" > "$tmp/got.head.lab"
    if cmp -s "$tmp/want.face.lab" "$tmp/got.face.lab" && cmp -s "$tmp/want.head.lab" "$tmp/got.head.lab"; then
        echo "ok: Praat's $form TextGrid imported, the laugh's start at $moved s"
    else
        echo "FAIL: Praat's $form TextGrid imported as (<) against (>):"
        diff "$tmp/got.face.lab" "$tmp/want.face.lab"
        diff "$tmp/got.head.lab" "$tmp/want.head.lab"
        fail=1
    fi
done
[ $fail -eq 0 ] && rm -rf "$tmp"
exit $fail
