#!/bin/sh
# gelos train on broken corpora: each breakage makes it exit 1 with a
# message that names the file (and the take, line or frame where one
# applies), and CORPUS/models/ stays as it was, byte for byte, with no
# staging folder left behind. Then --help, and exit 2 for a bad option.
# usage: train_cli.sh GELOS TMPDIR [ANNOTATED_CORPUS]
# Without ANNOTATED_CORPUS a small one is made (synth, ingest, annotate).
set -u
gelos=$1
dir=$2/train_cli
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$dir"
mkdir -p "$dir"
if [ $# -ge 3 ] && [ -d "$3/hts" ]; then
    cp -r "$3" "$dir/base" || fail "copying $3"
else
    "$gelos" synth --preset small -n 3 --seed 3 --no-c3d -o "$dir/raw" > /dev/null || fail synth
    "$gelos" ingest "$dir/raw" -o "$dir/base" > /dev/null || fail ingest
    "$gelos" annotate "$dir/base" --face-labels "$dir/raw/truth" > /dev/null 2>&1 || fail annotate
fi
rm -rf "$dir/base/models/face" "$dir/base/models/head"
"$gelos" train "$dir/base" > "$dir/train.out" 2>&1 || { cat "$dir/train.out"; fail "training the intact corpus"; }
[ -f "$dir/base/models/face/voice.gelos" ] || fail "no models/face/voice.gelos"

# every name under models/ (hidden ones too) and every file's checksum
state() { (cd "$1/models" && find . | LC_ALL=C sort && find . -type f | LC_ALL=C sort | xargs cksum); }

n=0
# case NAME TRAIN-OPTIONS... : copies base to $c; the caller breaks it with
# the commands that follow, then calls expect
case_start() {
    n=$((n + 1))
    name=$1
    c=$dir/case$n
    rm -rf "$c"
    cp -r "$dir/base" "$c" || fail "copying the corpus for $name"
    h=$c/hts/face
    take=$(head -1 "$h/scp/train.scp" | sed 's|.*/||; s|\.cmp$||')
}
# expect PATTERN... : gelos train exits 1, stderr has every pattern, and
# models/ is unchanged
expect() {
    before=$(state "$c")
    "$gelos" train "$c" > "$c.out" 2> "$c.err"
    rc=$?
    [ $rc -eq 1 ] || { cat "$c.err"; fail "$name: exit code $rc, expected 1"; }
    for p in "$@"; do
        grep -q -- "$p" "$c.err" || { cat "$c.err"; fail "$name: the message does not say '$p'"; }
    done
    after=$(state "$c")
    [ "$before" = "$after" ] || { echo "$before" > "$c.before"; echo "$after" > "$c.after";
        diff "$c.before" "$c.after"; fail "$name: models/ changed"; }
    echo "ok: $name: exit 1, models/ unchanged: $(head -1 "$c.err")"
}
# big-endian int32 at byte 0 of an HTK parameter file
frames_of() { od -An -tu1 -N4 "$1" | awk '{ print $1 * 16777216 + $2 * 65536 + $3 * 256 + $4 }'; }
put_frames() {
    printf "$(printf '\\%03o\\%03o\\%03o\\%03o' $(($2 / 16777216 % 256)) $(($2 / 65536 % 256)) \
        $(($2 / 256 % 256)) $(($2 % 256)))" | dd of="$1" bs=1 seek=0 count=4 conv=notrunc 2> /dev/null
}
# bytes per frame: big-endian int16 at byte 8
frame_bytes() { od -An -tu1 -j8 -N2 "$1" | awk '{ print $1 * 256 + $2 }'; }

case_start "no hts/"
rm -rf "$c/hts"
expect "$c/hts/face" "gelos annotate"

case_start "a .cmp one frame shorter than its labels"
f=$h/cmp/$take.cmp
nf=$(frames_of "$f")
fb=$(frame_bytes "$f")
head -c $((12 + (nf - 1) * fb)) "$f" > "$f.new" && mv "$f.new" "$f"
put_frames "$f" $((nf - 1))
[ "$(frames_of "$f")" -eq $((nf - 1)) ] || fail "rewriting the header of $f"
expect "labels/full/$take.lab:[0-9]" "$((nf - 1)) frames"

case_start "a .cmp whose data ends before its header's frame count"
f=$h/cmp/$take.cmp
head -c $((12 + (nf - 2) * fb + 5)) "$f" > "$f.new" && mv "$f.new" "$f"
expect "cmp/$take.cmp"

case_start "a label appended after the features end"
last=$(tail -1 "$h/labels/full/$take.lab" | cut -d' ' -f2)
echo "$last $((last + 1000000)) x-A+x" >> "$h/labels/full/$take.lab"
echo "$last $((last + 1000000)) A" >> "$h/labels/mono/$take.lab"
expect "labels/full/$take.lab:4" "cmp/$take.cmp has $nf frames"

case_start "a NaN in a .cmp frame"
f=$h/cmp/$take.cmp
# frame 7, feature 3: quiet NaN, big-endian float32
printf '\177\300\000\000' | dd of="$f" bs=1 seek=$((12 + 7 * fb + 2 * 4)) count=4 conv=notrunc 2> /dev/null
expect "cmp/$take.cmp" "frame 7, feature 3"

case_start "a question file that does not parse"
# line 3 loses its opening brace
sed '3s/{//' "$h/questions/questions_qst001.hed" > "$h/q.new" && mv "$h/q.new" "$h/questions/questions_qst001.hed"
expect "questions_qst001.hed:3:"

case_start "a label shorter than its model's 5 states"
# the first label of the take split so that its first part lasts 3 frames
for kind in full mono; do
    awk 'NR == 1 { m = $1 + 300000; print $1, m, $3; print m, $2, $3; next } { print }' \
        "$h/labels/$kind/$take.lab" > "$h/labels/$kind/$take.new" &&
        mv "$h/labels/$kind/$take.new" "$h/labels/$kind/$take.lab"
done
expect "labels/full/$take.lab:1" "take $take" "3 frames"

case_start "a class in lists/mono.list that no training take shows"
echo "Z" >> "$h/lists/mono.list"
expect "lists/mono.list:" "class Z has no training frames"

case_start "head: a NaN in a .cmp frame (--stream head)"
f=$c/hts/head/cmp/$take.cmp
printf '\177\300\000\000' | dd of="$f" bs=1 seek=$((12 + 2 * 4)) count=4 conv=notrunc 2> /dev/null
before=$(state "$c")
"$gelos" train --stream head "$c" > "$c.out" 2> "$c.err"
rc=$?
[ $rc -eq 1 ] || fail "$name: exit code $rc, expected 1"
grep -q "hts/head/cmp/$take.cmp.*frame 0, feature 3" "$c.err" || { cat "$c.err"; fail "$name: message"; }
[ "$before" = "$(state "$c")" ] || fail "$name: models/ changed"
echo "ok: $name: exit 1, models/ unchanged: $(head -1 "$c.err")"

"$gelos" train --help > "$dir/help.txt" 2>&1 || fail "gelos train --help exited with $?"
grep -q "usage: gelos train" "$dir/help.txt" || fail "gelos train --help: no usage line"
grep -q -- "--states" "$dir/help.txt" || fail "gelos train --help does not show --states"
"$gelos" train --states 9 "$dir/base" > /dev/null 2> "$dir/usage.txt"
rc=$?
[ $rc -eq 2 ] || fail "gelos train --states 9: exit code $rc, expected 2"
"$gelos" train --no-such-option "$dir/base" > /dev/null 2>&1
rc=$?
[ $rc -eq 2 ] || fail "gelos train --no-such-option: exit code $rc, expected 2"
"$gelos" train > /dev/null 2>&1
rc=$?
[ $rc -eq 2 ] || fail "gelos train without CORPUS: exit code $rc, expected 2"
echo "ok: --help; exit 2 for --states 9 ($(head -1 "$dir/usage.txt")), an unknown option and no CORPUS"
echo "train_cli: $n broken corpora refused with exit 1 and models/ untouched"
