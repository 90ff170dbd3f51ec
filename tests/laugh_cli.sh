#!/bin/sh
# gelos generate MODELS: a laugh written as C3D (read back by test_laugh
# against the corpus's markers and the summary's frames) and as Motive CSV;
# bad input (an unknown class, too short a total, a head label no tree
# asks about, a corpus missing its head model) exits 1 naming what and
# writes nothing; a bad laugh option (generate's and render --generated's,
# one parser) exits 2 naming the first bad one exactly and writes nothing.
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
# bad laugh options, generate's and render --generated's alike (one parser):
# exit 2, the first bad one named exactly, nothing written
usage() { # expect MESSAGE COMMAND ARGS...
  msg=$1 cmd=$2; shift 2
  rm -rf "$D/u" && mkdir -p "$D/u"
  case $cmd in
    generate) "$G" generate "$C" --face A-B-A "$@" -o "$D/u/x.c3d" > /dev/null 2> "$D/err.txt" ;;
    render) "$G" render --generated "$C" "$@" -o "$D/u/x.png" > /dev/null 2> "$D/err.txt" ;;
    voice) "$G" generate --voice "$C/models/face.htsvoice" "$@" "$D/head.lab" > /dev/null 2> "$D/err.txt" ;;
  esac
  rc=$?
  test $rc -eq 2 || no "$cmd $*: exited $rc, expected 2"
  first=$(head -1 "$D/err.txt")
  name=$cmd; [ "$cmd" = voice ] && name=generate
  test "$first" = "gelos $name: $msg" || no "$cmd $*: said '$first', expected 'gelos $name: $msg'"
  test -z "$(ls -A "$D/u")" || no "$cmd $*: wrote $(ls -A "$D/u")"
}
for cmd in generate render; do
  usage "--oscillations: at most 1000" $cmd --oscillations 1001
  usage "--oscillations expects a non-negative integer, found '-1'" $cmd --oscillations -1
  usage "--oscillations expects a non-negative integer, found '2.5'" $cmd --oscillations 2.5
  usage "--duration: expected a number in [0.01, 86400], found '0'" $cmd --duration 0
  usage "--duration: expected a number in [0.01, 86400], found 'abc'" $cmd --duration abc
  usage "--speed: expected a number in [0.01, 100], found '101'" $cmd --speed 101
  usage "--blinks: expected on or off, found 'maybe'" $cmd --blinks maybe
  usage "--blinks: expected on or off, found 'ON'" $cmd --blinks=ON
  usage "--seed expects a non-negative integer, found 'x'" $cmd --seed x
  usage "--oscillations expects a non-negative integer, found 'x'" $cmd --oscillations x --blinks maybe
  usage "--blinks: expected on or off, found 'no'" $cmd --blinks no --seed x
done
usage "--gv: expected on or off, found 'yes'" generate --gv yes
usage "--blinks: expected on or off, found 'no'" generate --blinks no --gv yes
usage "--gv: expected on or off, found 'yes'" generate --gv yes --seed x
usage "give one of --duration, --label-times and --speed" generate --duration 3 --speed 1.2
usage "unknown option '--gv'" render --gv off
usage "--gv: expected on or off, found 'maybe'" voice --gv maybe
# the voice form is unchanged
"$G" generate --voice /nonexistent.htsvoice x.lab > /dev/null 2>&1
test $? -eq 1 || no "--voice with a missing voice did not exit 1"
test $fail -eq 0 && echo "laugh_cli: ok"
exit $fail
