#!/usr/bin/env bash
# The gelos command as a person uses it: help, exit codes, errors that say
# where, no progress when piped, the demo's outputs.
# Usage: test_cli.sh GELOS TMPDIR
set -u
gelos=$1
tmp=$2/cli
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/cli_check.sh"

check "no arguments is a usage error" test "$(status "$gelos")" = 2
check "help exits 0" test "$(status "$gelos" help)" = 0
check "help lists the commands" grep -q "synth" "$tmp/out"
check "version" test "$(status "$gelos" --version)" = 0
check "unknown command exits 2" test "$(status "$gelos" frobnicate)" = 2
check "unknown command is named" grep -q "frobnicate" "$tmp/err"
for c in demo synth info ingest pipeline; do
  check "$c --help exits 0" test "$(status "$gelos" "$c" --help)" = 0
  check "$c --help shows usage" grep -q "usage: gelos $c" "$tmp/out"
  check "help $c is the same" test "$(status "$gelos" help "$c")" = 0
  check "$c: unknown option exits 2" test "$(status "$gelos" "$c" --no-such-option)" = 2
done
"$gelos" synth --help > "$tmp/out"
check "synth --help shows defaults" grep -q "(default: small)" "$tmp/out"
check "synth --help shows the seed default" grep -q "(default: 1)" "$tmp/out"
check "synth without output is a usage error" test "$(status "$gelos" synth)" = 2
check "bad preset is a usage error" test "$(status "$gelos" synth --preset huge -o "$tmp/x")" = 2
check "bad seed is a usage error" test "$(status "$gelos" synth --seed abc -o "$tmp/x")" = 2
check "info on a missing file fails with 1" test "$(status "$gelos" info "$tmp/none.c3d")" = 1
check "the error names the file" grep -q "none.c3d" "$tmp/err"
printf 'garbage\x01\x02' > "$tmp/bad.c3d"
check "info on a corrupt C3D fails with 1" test "$(status "$gelos" info "$tmp/bad.c3d")" = 1
check "the error gives a byte offset" grep -q "byte" "$tmp/err"
printf 'Format Version,1.23,Take Name,x\n\nType,Marker\nName,A\nID,1\n,Position\nFrame,Time (Seconds),X\n0,0,1.2.3\n' > "$tmp/bad.csv"
check "info on a corrupt CSV fails with 1" test "$(status "$gelos" info "$tmp/bad.csv")" = 1
check "the CSV error gives line:column" grep -qE "bad.csv:[0-9]+:[0-9]+:" "$tmp/err"

# The demo, piped: no progress escape codes, every output where it says.
check "demo runs" test "$(status "$gelos" demo --dir "$tmp/demo")" = 0
check "demo prints no terminal escapes when piped" bash -c "! grep -q $'\033' '$tmp/out' '$tmp/err'"
check "demo says where the takes are" grep -q "$tmp/demo/corpus/takes/" "$tmp/out"
check "demo wrote the manifest" test -s "$tmp/demo/corpus/manifest.json"
check "demo wrote takes" bash -c "ls '$tmp/demo/corpus/takes/'*.c3d > /dev/null"
check "demo wrote the truth" test -s "$tmp/demo/raw/truth/manifest.json"
n_csv=$(ls "$tmp/demo/raw/"*.csv | wc -l)
n_take=$(ls "$tmp/demo/corpus/takes/"*.c3d | wc -l)
check "one take per utterance ($n_csv csv, $n_take takes)" test "$n_csv" = "$n_take"
check "demo cleaned every take" test "$(ls "$tmp/demo/corpus/clean/"*.c3d | wc -l)" = "$n_csv"
check "demo wrote the clean report" test -s "$tmp/demo/corpus/clean/report.txt"
check "demo segmented every take" test "$(ls "$tmp/demo/corpus/segment/labels/"*.face.lab | wc -l)" = "$n_csv"
check "demo wrote the PCA models" test -s "$tmp/demo/corpus/segment/pca_face.txt"
check "demo shows the Table 2 analogue" grep -q "A-B-A" "$tmp/out"
check "demo wrote the HTS corpus" test -d "$tmp/demo/corpus/hts/face" -a -d "$tmp/demo/corpus/hts/head"
check "demo wrote the review index" test -s "$tmp/demo/corpus/review/index.html"
check "demo wrote the blink model" test -s "$tmp/demo/corpus/models/blinks.json"
check "demo ends with a generated laugh beside a take" bash -c "test -s '$tmp/demo/laugh.mp4' || test -s '$tmp/demo/laugh.avi'"
take1=$(ls "$tmp/demo/corpus/takes/"*.c3d | head -1)
check "render writes a video" test "$(status "$gelos" render "$take1" -o "$tmp/take1.avi" --fps 25)" = 0
check "the video is an AVI" test "$(head -c 4 "$tmp/take1.avi")$(dd if="$tmp/take1.avi" bs=1 skip=8 count=3 2> /dev/null)" = RIFFAVI
check "render writes one frame as PNG" test "$(status "$gelos" render "$take1" -o "$tmp/take1.png" --at 1)" = 0
check "the frame is a PNG" sh -c "head -c 4 '$tmp/take1.png' | grep -q PNG"
check "render of a missing take fails with 1" test "$(status "$gelos" render "$tmp/none.c3d" -o "$tmp/x.avi")" = 1
check "and leaves no video" test ! -e "$tmp/x.avi"
check "render without -o is a usage error" test "$(status "$gelos" render "$take1")" = 2
check "demo wrote TextGrids" test "$(ls "$tmp/demo/corpus/annotations/"*.TextGrid | wc -l)" = "$n_csv"
first=$(ls "$tmp/demo/corpus/takes/"*.c3d | head -1)
check "info reads an ingested take" test "$(status "$gelos" info --json "$first")" = 0
if command -v python3 > /dev/null; then
  check "info --json is JSON" python3 -c "import json,sys; d=json.load(open('$tmp/out')); sys.exit(0 if d['frames'] > 0 else 1)"
  check "the manifest is JSON with every take" python3 -c "
import json,sys; m=json.load(open('$tmp/demo/corpus/manifest.json')); sys.exit(0 if len(m['takes']) == $n_csv else 1)"
fi

# A corrupt capture among good ones: exit 1, the file named, the corpus as it was.
mkdir -p "$tmp/mixed"
cp "$tmp/demo/raw/s1_u001.csv" "$tmp/demo/raw/s1_u002.csv" "$tmp/mixed/"
head -c 3000 "$tmp/demo/raw/s1_u003.csv" > "$tmp/mixed/s1_u003.csv"
printf '\n12,0.12,1.0,zz\n' >> "$tmp/mixed/s1_u003.csv"
check "ingest with a corrupt file fails with 1" test "$(status "$gelos" ingest "$tmp/mixed" -o "$tmp/mixedout")" = 1
check "the error names the corrupt file and line" grep -qE "s1_u003.csv:[0-9]+" "$tmp/err"
check "no take written" bash -c "! ls '$tmp/mixedout/takes/'*.c3d 2> /dev/null"
check "no manifest written" test ! -e "$tmp/mixedout/manifest.json"
check "no staging left behind" bash -c "! ls -d '$tmp/mixedout/'.ingest-* 2> /dev/null"
cp -r "$tmp/demo/corpus" "$tmp/kept"
before=$(cd "$tmp/kept" && find . -type f ! -name .lock | sort | xargs sha256sum)
check "ingest over an existing corpus fails with 1" test "$(status "$gelos" ingest "$tmp/mixed" -o "$tmp/kept")" = 1
after=$(cd "$tmp/kept" && find . -type f ! -name .lock | sort | xargs sha256sum)
check "and leaves the existing corpus byte for byte" test "$before" = "$after"

# Nothing half-written: ingest into a folder where a take cannot be written.
mkdir -p "$tmp/ro/takes"; touch "$tmp/ro/takes/keep"
chmod 555 "$tmp/ro/takes"
if [ "$(id -u)" != 0 ]; then
  check "ingest into a read-only folder fails" test "$(status "$gelos" ingest "$tmp/demo/raw" -o "$tmp/ro")" = 1
  check "and leaves no manifest" test ! -e "$tmp/ro/manifest.json"
fi
chmod 755 "$tmp/ro/takes"

# The whole pipeline on the real NaturalPoint facial capture (large head
# turns, no eyelid markers: the blinks stage says it skipped).
real=$(cd "$(dirname "$0")/../.." && pwd)/shared/data/c3d/s29_Facial-Sing.c3d
if [ -f "$real" ]; then
  rm -rf "$tmp/s29raw" "$tmp/s29"; mkdir -p "$tmp/s29raw"; cp "$real" "$tmp/s29raw/"
  out=$("$gelos" pipeline "$tmp/s29raw" -o "$tmp/s29" --markerset arena-facial 2>&1); rc=$?
  check "pipeline on the real facial capture exits 0" test "$rc" = 0
  check "and writes its HTS corpus" test -s "$tmp/s29/hts/face/cmp/s29_Facial-Sing.cmp"
  check "and skips the blinks with a reason" sh -c "printf '%s' \"\$1\" | grep -q 'blinks: skipped (.*no eyelid markers'" sh "$out"
else
  echo "skipped: $real not found (the shared real-data folder is absent)"
fi

# TRC, QTM TSV and plain columns: info, ingest and fill take them.
fx=$(cd "$(dirname "$0")" && pwd)/fixtures
check "info reads a TRC file" test "$(status "$gelos" info "$fx/laugh_s2_u014.trc")" = 0
check "info names the format TRC" grep -q "format     TRC" "$tmp/out"
check "info shows the TRC Units" grep -q "Units      mm" "$tmp/out"
check "info reads a QTM TSV export" test "$(status "$gelos" info --json "$fx/laugh_s2_u015.tsv")" = 0
check "with its 4 missing samples" grep -q '"missing_samples": 4' "$tmp/out"
check "info --columns reads a .csv as columns" test "$(status "$gelos" info --columns rate=120,units=m "$fx/laugh_s2_u016.csv")" = 0
check "in mm" grep -q "format     columns" "$tmp/out"
check "a bad --columns is a usage error" test "$(status "$gelos" info --columns rate=fast "$fx/laugh_s2_u016.csv")" = 2
check "which names the item" grep -q "rate=fast" "$tmp/err"
mkdir -p "$tmp/fmt"
cp "$fx/laugh_s2_u014.trc" "$fx/laugh_s2_u015.tsv" "$tmp/fmt/"
check "ingest takes .trc and .tsv from a folder" test "$(status "$gelos" ingest --raw "$tmp/fmt" -o "$tmp/fmt-corpus")" = 0
check "both takes written" test -s "$tmp/fmt-corpus/takes/laugh_s2_u014.c3d" -a -s "$tmp/fmt-corpus/takes/laugh_s2_u015.c3d"
check "ingest --columns takes a .csv" test "$(status "$gelos" ingest --raw --columns rate=120,units=m "$fx/laugh_s2_u016.csv" -o "$tmp/col-corpus")" = 0
check "the columns take written" test -s "$tmp/col-corpus/takes/laugh_s2_u016.c3d"
check "fill reads a TRC and writes a TRC" test "$(status "$gelos" fill --method linear "$fx/laugh_s2_u014.trc" -o "$tmp/filled.trc")" = 0
check "the filled TRC has no missing sample" bash -c "'$gelos' info --json '$tmp/filled.trc' | grep -q '\"missing_samples\": 0'"
check "pipeline checks --columns too" test "$(status "$gelos" pipeline --columns units=inch "$tmp/fmt" -o "$tmp/fmt-p")" = 2
check "fill reads a QTM export" test "$(status "$gelos" fill --method linear "$fx/laugh_s2_u015.tsv" -o "$tmp/filled.c3d")" = 0

echo "test_cli: $checks checks, $fails failed"
[ "$fails" = 0 ]
