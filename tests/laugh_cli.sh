#!/bin/sh
# gelos generate MODELS: a laugh written as C3D (read back by test_laugh
# against the corpus's markers and the summary's frames) and as Motive CSV;
# bad input (an unknown class, too short a total, a head label no tree
# asks about, a corpus missing its head model) exits 1 naming what and
# writes nothing.
#   laugh_cli.sh GELOS TEST_LAUGH CORPUS TMP
set -u
G=$1 T=$2 C=$3 D=$4
rm -rf "$D" && mkdir -p "$D" || exit 1
fail=0
no() { echo "FAIL: $*" >&2; fail=1; }

"$G" generate "$C" --face A-B-A --oscillations 4 --seed 5 -o "$D/a.c3d" --head-frame-out "$D/a_head.c3d" > "$D/out.txt" || no "generate exited $?"
test -s "$D/a.c3d" && test -s "$D/a.json" && test -s "$D/a_head.c3d" || no "files missing"
"$T" "$C" "$D/a.c3d" "$D/a.json" || no "test_laugh on the CLI's C3D"
grep -q '"seed": 5' "$D/a.json" || no "seed not in the summary"
"$G" generate "$C" --face C-B-C --duration 4.5 --blinks off -o "$D/b.csv" > /dev/null || no "csv exited $?"
grep -q '"frames": 450' "$D/b.json" || no "--duration 4.5 is not 450 frames"
head -1 "$D/b.csv" | grep -q 'Format Version' || no "b.csv is not a Motive CSV"

# bad input: exit 1, the message names it, nothing written
bad() { # expect WHAT ARGS...
  what=$1; shift
  rm -f "$D/x.c3d" "$D/x.json"
  "$G" generate "$@" -o "$D/x.c3d" > /dev/null 2> "$D/err.txt"
  rc=$?
  test $rc -eq 1 || no "$* exited $rc, expected 1"
  grep -q -- "$what" "$D/err.txt" || { no "$*: message without '$what'"; cat "$D/err.txt" >&2; }
  test ! -e "$D/x.c3d" && test ! -e "$D/x.json" || no "$*: wrote a file"
}
bad '"D"' "$C" --face A-D-A
bad 'total length' "$C" --face A-B-A --duration 0.1
printf 'neutral\nnod\nneutral\n' > "$D/head.lab"
bad 'nod' "$C" --face A-B-A --head "$D/head.lab"
mkdir -p "$D/broken/models/face" "$D/broken/segment" "$D/broken/clean"
cp "$C/models/face/voice.gelos" "$D/broken/models/face/"
cp "$C/segment/pca_face.txt" "$C/segment/pca_head.txt" "$D/broken/segment/"
cp "$C/clean/neutral.json" "$D/broken/clean/"
bad 'models/head/voice.gelos' "$D/broken" --face A-B-A
# the voice form is unchanged
"$G" generate --voice /nonexistent.htsvoice x.lab > /dev/null 2>&1
test $? -eq 1 || no "--voice with a missing voice did not exit 1"
test $fail -eq 0 && echo "laugh_cli: ok"
exit $fail
