#!/bin/sh
# The annotator's round trip: gelos exports a TextGrid, the annotator moves
# a face boundary and relabels a head unit, gelos keeps the edited file
# until it is imported, and after `gelos import` every later run uses the
# correction for the labels and the cmp files; a change of the take's data
# since the correction gives a warning.
# usage: annotate_roundtrip.sh GELOS TMPDIR
set -u
gelos=$1
dir=$2/annotate_roundtrip
py=/usr/bin/python3
[ -x "$py" ] || py=$(command -v python3 || true)
if [ -z "$py" ]; then
    echo "skipped: python3 not installed"
    exit 77
fi
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$dir"
mkdir -p "$dir"
"$gelos" synth --preset small -n 3 --seed 5 --no-c3d -o "$dir/raw" > /dev/null || fail synth
"$gelos" ingest "$dir/raw" -o "$dir/corpus" > /dev/null || fail ingest
run() { "$gelos" annotate "$dir/corpus" --face-labels "$dir/raw/truth" "$@" > "$dir/out.txt" 2> "$dir/err.txt" ||
        { cat "$dir/err.txt"; fail "annotate $*"; }; }
run
# the take with the most oscillations
utt=$(for f in "$dir"/corpus/hts/head/labels/mono/*.lab; do echo "$(grep -c ' osc$' "$f") $(basename "$f" .lab)"; done |
      sort -rn | head -1 | cut -d' ' -f2)
tg=$dir/corpus/annotations/$utt.TextGrid
[ -f "$tg" ] || fail "no TextGrid for $utt"
n_osc_before=$(grep -c ' osc$' "$dir/corpus/hts/head/labels/mono/$utt.lab")
# edit: move the first face boundary 0.12 s later, relabel the second osc unit
"$py" - "$tg" <<'PY' || fail "editing the TextGrid"
import re, sys
p = sys.argv[1]
s = open(p).read()
face, rest = s.split('name = "head"', 1)
m = re.search(r'intervals \[1\]:\n\s+xmin = (\S+) \n\s+xmax = (\S+) ', face)
old = m.group(2); new = '%.2f' % (float(old) + 0.12)
face = face.replace('xmax = %s ' % old, 'xmax = %s ' % new, 1).replace('xmin = %s ' % old, 'xmin = %s ' % new, 1)
k = [i.start() for i in re.finditer(r'text = "osc"', rest)][1]
rest = rest[:k] + 'text = "neutral"' + rest[k + len('text = "osc"'):]
open(p, 'w').write(face + 'name = "head"' + rest)
open(p + '.boundary', 'w').write('%d\n' % round(float(new) * 1e7))
PY
want_b=$(cat "$tg.boundary")
cp "$tg" "$dir/edited.TextGrid"
# a run before the import keeps the edited file
run
cmp -s "$tg" "$dir/edited.TextGrid" || fail "an edited TextGrid was overwritten before its import"
grep -q "edited since gelos wrote it" "$dir/err.txt" || fail "no warning about the edited TextGrid"
"$gelos" import "$dir/corpus" "$tg" > /dev/null || fail import
[ -f "$dir/corpus/corrections/$utt.face.lab" ] && [ -f "$dir/corpus/corrections/$utt.head.lab" ] ||
    fail "no corrections written"
for round in 1 2; do
    run
    mono=$dir/corpus/hts/face/labels/mono/$utt.lab
    got_b=$(sed -n '1p' "$mono" | cut -d' ' -f2)
    [ "$got_b" = "$want_b" ] || fail "round $round: face boundary at $got_b, the correction says $want_b"
    n_osc=$(grep -c ' osc$' "$dir/corpus/hts/head/labels/mono/$utt.lab")
    [ "$n_osc" -lt "$n_osc_before" ] || fail "round $round: the relabelled unit is still an oscillation"
    # the full-context labels follow (no more unit numbered as many as before)
    grep -q "@1_" "$dir/corpus/hts/head/labels/full/$utt.lab" || fail "round $round: no full head labels"
    # the cmp file covers exactly the corrected labels
    end=$(tail -n 1 "$mono" | cut -d' ' -f2)
    size=$(wc -c < "$dir/corpus/hts/face/cmp/$utt.cmp")
    [ "$size" -eq $((12 + end / 100000 * 48)) ] || fail "round $round: cmp of $size bytes, labels end at $end"
    cat "$dir"/corpus/hts/face/scp/*.scp | grep -q "cmp/$utt.cmp" ||
        fail "round $round: the corrected take is in neither train.scp nor test.scp"
    # the export now shows the correction and is gelos's again
    grep -q "xmax = $(echo "$want_b" | awk '{ printf "%g", $1 / 1e7 }') " "$tg" ||
        fail "round $round: the re-exported TextGrid lost the moved boundary"
done
grep -q "corrections: 1 takes (0 on changed data)" "$dir/out.txt" || fail "summary: $(cat "$dir/out.txt")"
# the whole pipeline, twice (ingest, clean and segment rewrite their outputs;
# the correction stays the truth of its take)
for round in 1 2; do
    "$gelos" pipeline "$dir/raw" -o "$dir/corpus" > "$dir/out.txt" 2> "$dir/err.txt" ||
        { cat "$dir/err.txt"; fail "pipeline round $round"; }
    got_b=$(sed -n '1p' "$dir/corpus/hts/face/labels/mono/$utt.lab" | cut -d' ' -f2)
    [ "$got_b" = "$want_b" ] || fail "pipeline round $round: face boundary at $got_b, the correction says $want_b"
    n_osc=$(grep -c ' osc$' "$dir/corpus/hts/head/labels/mono/$utt.lab")
    [ "$n_osc" -lt "$n_osc_before" ] || fail "pipeline round $round: the relabelled unit is an oscillation again"
    end=$(tail -n 1 "$dir/corpus/hts/face/labels/mono/$utt.lab" | cut -d' ' -f2)
    size=$(wc -c < "$dir/corpus/hts/face/cmp/$utt.cmp")
    [ "$size" -eq $((12 + end / 100000 * 48)) ] || fail "pipeline round $round: cmp of $size bytes, labels end at $end"
done
grep -q "corrections: 1 takes" "$dir/out.txt" || fail "pipeline summary: $(cat "$dir/out.txt")"
# the data changes under the correction: still used, with a warning
sed -i 's/^data_hash .*/data_hash 0123456789abcdef/' "$dir/corpus/corrections/$utt.meta"
run
grep -q "correction was made on data" "$dir/err.txt" || fail "no warning for a correction on changed data"
got_b=$(sed -n '1p' "$dir/corpus/hts/face/labels/mono/$utt.lab" | cut -d' ' -f2)
[ "$got_b" = "$want_b" ] || fail "the stale correction was dropped"
echo "round trip of $utt: boundary moved to $want_b, $n_osc_before -> $n_osc oscillations, kept over 2 runs"
