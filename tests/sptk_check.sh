#!/bin/sh
# The .cmp files of CORPUS/hts/{face,head}/cmp: a 12-byte big-endian HTK
# header (nSamples = frames, sampPeriod 100000 at 100 fps, sampSize 48,
# parmKind USER = 9) and frames of 4 statics + delta + delta-delta whose
# dynamic rows equal SPTK's `delta -l 4 -d -0.5 0 0.5 -d 1 -2 1` applied to
# the statics (SPTK repeats the first and last frame beyond the edges).
# usage: sptk_check.sh CORPUS
set -u
corpus=$1
bin=/usr/libexec/sptk/bin
if [ ! -x "$bin/delta" ]; then
    bin=$(dirname "$(command -v delta 2>/dev/null || echo /nonexistent/delta)")
fi
if [ ! -x "$bin/delta" ] || [ ! -x "$bin/swab" ] || [ ! -x "$bin/bcp" ]; then
    echo "skipped: SPTK (delta, swab, bcp) not installed (Debian package 'sptk')"
    exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
n=0
fail=0
for f in "$corpus"/hts/face/cmp/*.cmp "$corpus"/hts/head/cmp/*.cmp; do
    [ -f "$f" ] || continue
    utt=$(basename "$f" .cmp)
    # header: od prints the 12 bytes, assembled big-endian here
    set -- $(od -An -v -tu1 -N12 "$f")
    ns=$(( ($1 << 24) | ($2 << 16) | ($3 << 8) | $4 ))
    per=$(( ($5 << 24) | ($6 << 16) | ($7 << 8) | $8 ))
    ss=$(( ($9 << 8) | ${10} ))
    pk=$(( (${11} << 8) | ${12} ))
    size=$(wc -c < "$f")
    lab=$(dirname "$(dirname "$f")")/labels/mono/$utt.lab
    end=$(tail -n 1 "$lab" | cut -d' ' -f2)
    if [ "$per" -ne 100000 ] || [ "$ss" -ne 48 ] || [ "$pk" -ne 9 ] || [ "$size" -ne $((12 + ns * 48)) ] ||
       [ "$((ns * 100000))" -ne "$end" ]; then
        echo "FAIL $f: header nSamples $ns sampPeriod $per sampSize $ss parmKind $pk, $size bytes, labels end at $end"
        fail=1
        continue
    fi
    tail -c +13 "$f" | "$bin/swab" +f > "$tmp/ours"
    "$bin/bcp" +f -l 12 -s 0 -e 3 "$tmp/ours" > "$tmp/statics"
    "$bin/delta" -l 4 -d -0.5 0 0.5 -d 1 -2 1 "$tmp/statics" > "$tmp/sptk"
    if cmp -s "$tmp/ours" "$tmp/sptk"; then
        n=$((n + 1))
    else
        echo "FAIL $f: statics + deltas differ from SPTK delta"
        cmp "$tmp/ours" "$tmp/sptk" | head -1
        fail=1
    fi
done
if [ "$n" -eq 0 ] && [ "$fail" -eq 0 ]; then
    echo "FAIL: no .cmp in $corpus/hts"
    exit 1
fi
echo "$n .cmp files: header right, delta and delta-delta identical to SPTK delta (byte for byte)"
exit $fail
