#!/bin/sh
# What a person sees from files other software wrote: every bad file of a
# folder reported with its location, nothing written (no empty corpus
# folder either) unless --keep-going, warnings shown one line each without
# -v, --json carrying them, --point-scale, a legacy export's real rate.
# Usage: captures_cli.sh GELOS TMPDIR SHARED_DATA
gelos=$1
tmp=$2/captures_cli
seeds=$2/captures_seeds
shared=$3
fail() { echo "captures_cli: FAIL: $*"; [ -f "$tmp/err.txt" ] && cat "$tmp/err.txt"; exit 1; }
rm -rf "$tmp"
mkdir -p "$tmp/raw"
cp "$seeds/scale_disagree.c3d" "$tmp/raw/s1_a.c3d"
cp "$seeds/param_overrun.c3d" "$tmp/raw/s1_c.c3d"
printf 'Format Version,1.23,Export Frame Rate,100\n\n,Name,A,A,A\n,,Position,Position,Position\nFrame,Time (Seconds),X,Y,Z\n0,0,1,2,3\n' > "$tmp/raw/s1_b.csv"
printf 'Format Version,1.23,Export Frame Rate,100\n\n,Type,Marker,Marker,Marker\n,Name,A,A,A\n,,Position,Position,Position\nFrame,Time (Seconds),X,X,X\n0,0,1,2,3\n' > "$tmp/raw/s1_d.csv"

# two bad files among good ones: both reported with line and column, exit 1, nothing left
"$gelos" ingest --raw "$tmp/raw" -o "$tmp/corpus" > "$tmp/out.txt" 2> "$tmp/err.txt"
[ $? -eq 1 ] || fail "a folder with bad files did not exit 1"
grep -q "s1_b.csv:3:1: expected a \",Type" "$tmp/err.txt" || fail "s1_b.csv not reported with its location"
grep -q "s1_d.csv:6:4: column 4" "$tmp/err.txt" || fail "s1_d.csv not reported with its location"
grep -q "2 of 4 capture files failed; nothing written" "$tmp/err.txt" || fail "no summary of the failures"
[ ! -e "$tmp/corpus" ] || fail "a failed ingest left $tmp/corpus behind"
# warnings by default, one line each, without -v
grep -q "warning: .*s1_a.c3d: byte 12: header scale 0.0551 and POINT:SCALE 0.0215 disagree" "$tmp/err.txt" ||
    fail "the scale warning is not shown without -v"
grep -q "warning: .*s1_c.c3d: byte 514: parameter section header: 3 blocks declared" "$tmp/err.txt" ||
    fail "the parameter overrun warning is not shown"
grep -q "verbose shows them" "$tmp/err.txt" && fail "warnings still hidden behind -v"

# --keep-going: the good takes written, still exit 1
"$gelos" ingest --raw --keep-going "$tmp/raw" -o "$tmp/corpus" > "$tmp/out.txt" 2> "$tmp/err.txt"
[ $? -eq 1 ] || fail "--keep-going with bad files did not exit 1"
[ -f "$tmp/corpus/takes/s1_a.c3d" ] && [ -f "$tmp/corpus/takes/s1_c.c3d" ] || fail "--keep-going did not write the good takes"
[ ! -e "$tmp/corpus/takes/s1_b.c3d" ] || fail "a bad file became a take"
grep -q "2 of 4 capture files failed; the 2 that read are written" "$tmp/err.txt" || fail "no --keep-going summary"

# --json carries each file's outcome and warnings
rm -rf "$tmp/corpus"
"$gelos" ingest --raw --json "$tmp/raw" -o "$tmp/corpus" > "$tmp/out.json" 2> "$tmp/err.txt"
[ $? -eq 1 ] || fail "--json: exit code"
grep -q '"failed": 2' "$tmp/out.json" || fail "--json lacks the failure count"
grep -q 'POINT:SCALE 0.0215 disagree' "$tmp/out.json" || fail "--json lacks the warnings"
grep -q '"error": ".*s1_b.csv:3:1:' "$tmp/out.json" || fail "--json lacks the error with its location"
if [ -x /usr/bin/python3 ]; then
    /usr/bin/python3 -c "import json,sys; j=json.load(open(sys.argv[1])); assert len(j['files'])==4 and j['takes']==2 and not j['written'] and sum(not f['ok'] for f in j['files'])==2" "$tmp/out.json" ||
        fail "--json is not the expected JSON"
fi

# --point-scale decides, in info (and json carries the warning)
"$gelos" info --point-scale 0.0215 "$tmp/raw/s1_a.c3d" > "$tmp/out.txt" 2> "$tmp/err.txt" || fail "info --point-scale"
grep -q "POINT:SCALE 0.0215" "$tmp/out.txt" || fail "--point-scale not used"
grep -q "point scale 0.0215 given" "$tmp/err.txt" || fail "--point-scale not told"
"$gelos" info --point-scale 0 "$tmp/raw/s1_a.c3d" > /dev/null 2>&1
[ $? -eq 2 ] || fail "--point-scale 0 is not a usage error"
"$gelos" info --json "$tmp/raw/s1_a.c3d" > "$tmp/out.json" 2> /dev/null || fail "info --json"
grep -q '"warnings"' "$tmp/out.json" && grep -q 'disagree' "$tmp/out.json" || fail "info --json lacks the warnings"
"$gelos" ingest --raw --point-scale 0.0215 "$tmp/raw/s1_a.c3d" -o "$tmp/c2" > /dev/null 2> "$tmp/err.txt" || fail "ingest --point-scale"
"$gelos" fill --point-scale 0.0215 "$tmp/raw/s1_a.c3d" -o "$tmp/filled.c3d" > /dev/null 2> "$tmp/err.txt" || fail "fill --point-scale"
grep -q "point scale 0.0215 given" "$tmp/err.txt" || fail "fill --point-scale not told"

# a legacy 1.1 export reports its rate, not 'capture 0 Hz'
legacy="$shared/optitrack/olin_legacy_rowformat_v1.1.csv"
if [ -f "$legacy" ]; then
    "$gelos" info "$legacy" > "$tmp/out.txt" 2> "$tmp/err.txt" || fail "info on the legacy export"
    grep -q "capture 0 Hz" "$tmp/out.txt" && fail "the legacy export still says 'capture 0 Hz'"
    grep -q "rates      120 Hz, from the time stamps" "$tmp/out.txt" || fail "the legacy export's rate is not told"
fi
echo "captures_cli: ok"
