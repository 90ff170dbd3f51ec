#!/usr/bin/env bash
# A corpus is what its inputs say: every stage records the hash of each
# file it read (io/gelos_provenance.h) and checks what the stages below it
# were made from. A take removed from RAW leaves every later stage's output
# on the next run of that stage; a later stage run on a stale earlier one
# stops naming the take and the command to run; a take cut short in takes/
# is named with its frames against the manifest's.
# Usage: provenance_cli.sh GELOS TMPDIR
set -u
gelos=$1
tmp=$2/provenance
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/cli_check.sh"
command -v python3 > /dev/null || { echo "python3 not found: skipped"; exit 77; }

"$gelos" synth --preset small -n 8 --no-audio -o "$tmp/raw" > /dev/null || exit 1
c=$tmp/corpus
run_all() { # ingest clean segment annotate, each must succeed
  "$gelos" ingest "$tmp/raw" -o "$c" > /dev/null 2>&1 &&
    "$gelos" clean "$c" > /dev/null 2>&1 &&
    "$gelos" segment --no-pictures "$c" > /dev/null 2>&1 &&
    "$gelos" annotate --no-review "$c" > /dev/null 2>&1
}
check "ingest, clean, segment and annotate" run_all

# 1. What the records say, against an independent FNV-1a 64 of the files.
cat > "$tmp/fnv.py" << 'EOF'
import json, os, sys
def fnv(p):
    h = 0xcbf29ce484222325
    for b in open(p, "rb").read():
        h = ((h ^ b) * 0x100000001b3) & 0xffffffffffffffff
    return "%016x" % h
c = sys.argv[1]
m = json.load(open(os.path.join(c, "manifest.json")))
for t in m["takes"]:
    assert t["fnv1a64"] == fnv(os.path.join(c, "takes", t["name"] + ".c3d")), t["name"]
names = sorted(t["name"] for t in m["takes"])
for rec, src in (("clean/inputs.json", "takes/%s.c3d"), ("segment/inputs.json", "clean/%s.c3d"),
                 ("hts/inputs.json", "clean/%s.c3d")):
    r = json.load(open(os.path.join(c, rec)))
    assert r["complete"] is True, rec
    assert sorted(t["name"] for t in r["takes"]) == names, rec
    for t in r["takes"]:
        p = src % t["name"]
        assert t["read"][p] == fnv(os.path.join(c, p)), (rec, p)
        for q, h in t["read"].items():
            assert h == fnv(os.path.join(c, q)), (rec, q)
r = json.load(open(os.path.join(c, "clean/inputs.json")))
assert "max_gap_s=2 " in r["options"], r["options"]
h = json.load(open(os.path.join(c, "hts/inputs.json")))
assert any(t["read"].get("segment/labels/%s.face.lab" % t["name"]) for t in h["takes"])
EOF
check "the manifest's and the stages' hashes are those of the files (python FNV-1a)" \
  python3 "$tmp/fnv.py" "$c"

# 2. A take removed from RAW: ingest drops it from takes/, segment run before
# clean stops naming it, and each stage run again drops its outputs.
gone=s1_u003
rm -f "$tmp/raw/$gone.csv" "$tmp/raw/c3d/$gone.c3d"
check "ingest of the other captures" test "$(status "$gelos" ingest "$tmp/raw" -o "$c")" = 0
check "ingest counts 7 takes" grep -q "ingest: 7 takes" "$tmp/out"
check "takes/ holds the 7" test "$(ls "$c/takes" | wc -l)" = 7
check "segment before clean exits 1" test "$(status "$gelos" segment --no-pictures "$c")" = 1
check "naming the removed take and what to run" \
  grep -q "take $gone, which is no longer in takes/: run 'gelos clean' again" "$tmp/err"
check "annotate before clean exits 1 too" test "$(status "$gelos" annotate --no-review "$c")" = 1
check "naming clean" grep -q "run 'gelos clean' again" "$tmp/err"
check "the stale labels were left alone" test -f "$c/segment/labels/$gone.face.lab"
check "clean" test "$(status "$gelos" clean "$c")" = 0
check "clean/ has 7 takes" test "$(ls "$c/clean" | grep -c '\.c3d$')" = 7
check "annotate before segment exits 1" test "$(status "$gelos" annotate --no-review "$c")" = 1
check "naming segment" grep -q "run 'gelos segment' again" "$tmp/err"
check "segment" test "$(status "$gelos" segment --no-pictures "$c")" = 0
check "segment/labels has 7 takes" test "$(ls "$c/segment/labels" | wc -l)" = 7
check "annotate" test "$(status "$gelos" annotate --no-review "$c")" = 0
for d in hts/face/labels/full hts/face/labels/mono hts/face/cmp hts/head/cmp hts/head/labels/full \
         hts/method2/cmp; do
  check "$d has 7 takes" test "$(ls "$c/$d" | wc -l)" = 7
done
check "no HTS list or scp names it" bash -c "! grep -rq '$gone' '$c/hts/face/scp' '$c/hts/head/scp' '$c/hts/face/lists'"
check "annotations/ has 7 TextGrids" test "$(ls "$c/annotations" | grep -c '\.TextGrid$')" = 7
check "and 7 EAFs" test "$(ls "$c/annotations" | grep -c '\.eaf$')" = 7
check "and no record of the removed take's" bash -c "! ls '$c/annotations/.gelos' | grep -q '$gone'"
check "the test split does not name it" bash -c "! grep -q '\"$gone\"' '$c/manifest.json'"
check "the records agree with the files again" python3 "$tmp/fnv.py" "$c"

# 3. Other captures under the same names: every take changed.
"$gelos" synth --preset small -n 8 --seed 5 --no-audio -o "$tmp/raw2" > /dev/null || exit 1
rm -f "$tmp/raw2/$gone.csv" "$tmp/raw2/c3d/$gone.c3d"
check "ingest of other captures" test "$(status "$gelos" ingest "$tmp/raw2" -o "$c")" = 0
check "segment without clean exits 1" test "$(status "$gelos" segment --no-pictures "$c")" = 1
check "naming a stale clean take and the file that changed" \
  grep -q "take s1_u001: the output of 'gelos clean' is stale: takes/s1_u001.c3d changed" "$tmp/err"
check "after clean, segment runs" bash -c "'$gelos' clean '$c' > /dev/null 2>&1 && '$gelos' segment --no-pictures '$c' > /dev/null 2>&1"

# 4. A take cut short in takes/: the next stage names it, frames against the manifest's.
t=$c/takes/s1_u002.c3d
frames=$(python3 -c "import json; print([t['frames'] for t in json.load(open('$c/manifest.json'))['takes'] if t['name'] == 's1_u002'][0])")
truncate -s $(($(stat -c %s "$t") / 2)) "$t"
check "clean of a corpus with a take cut in half exits 1" test "$(status "$gelos" clean "$c")" = 1
check "naming the take, its frames in the file and in the manifest ($frames)" \
  grep -Eq "take s1_u002: [0-9]+ frames in the file, $frames in the manifest" "$tmp/err"
check "segment stops the same way" test "$(status "$gelos" segment --no-pictures "$c")" = 1
check "naming it" grep -q "take s1_u002: .* frames in the file" "$tmp/err"
check "blinks too" test "$(status "$gelos" blinks "$c")" = 1
check "naming it" grep -q "take s1_u002: .* frames in the file" "$tmp/err"

# 5. A run that stopped after its first commit (the record marked incomplete):
# the next stage says so.
check "ingest again" test "$(status "$gelos" ingest "$tmp/raw2" -o "$c")" = 0
GELOS_TEST_KILL_AFTER=1 "$gelos" clean "$c" > /dev/null 2>&1
check "clean killed at its first commit" test $? = 137
check "its record says it did not finish" grep -q '"complete": false' "$c/clean/inputs.json"
check "segment then exits 1" test "$(status "$gelos" segment --no-pictures "$c")" = 1
check "saying the last clean did not finish" grep -q "the last 'gelos clean' did not finish" "$tmp/err"

# 6. A test split that leaves nothing to train on (one long take, and a split
# naming it): annotate stops instead of writing an empty train.scp.
o=$tmp/one
"$gelos" synth -n 1 --no-audio --no-csv -o "$tmp/raw1" > /dev/null || exit 1
check "one take ingested, cleaned, segmented" bash -c "'$gelos' ingest '$tmp/raw1' -o '$o' > /dev/null 2>&1 &&
  '$gelos' clean '$o' > /dev/null 2>&1 && '$gelos' segment --no-pictures '$o' > /dev/null 2>&1"
python3 - "$o/manifest.json" << 'EOF'
import json, sys
m = json.load(open(sys.argv[1]))
sp = m["test_split"]
sp["test"], sp["train"] = sp["train"] + sp["test"], []
json.dump(m, open(sys.argv[1], "w"), indent=2)
EOF
check "annotate with every take held out exits 1" \
  test "$(status "$gelos" annotate --no-review --no-export "$o")" = 1
check "saying there is nothing to train on" \
  grep -q "nothing to train on: the test split holds all 1 takes" "$tmp/err"
check "and writes no empty train.scp" test ! -e "$o/hts/face/scp/train.scp"

# 7. A read-only manifest is not replaced: ingest says so, exits 1, moves no take.
chmod 444 "$o/manifest.json"
cp "$o/manifest.json" "$tmp/manifest.before"
check "ingest over a read-only manifest exits 1" test "$(status "$gelos" ingest "$tmp/raw" -o "$o")" = 1
check "saying the manifest is read-only" grep -q "manifest.json: the file is read-only (mode 0444)" "$tmp/err"
check "the manifest is unchanged" cmp -s "$o/manifest.json" "$tmp/manifest.before"
check "and still read-only" test "$(stat -c %a "$o/manifest.json")" = 444
check "no take was moved in" test "$(ls "$o/takes" | wc -l)" = 1
check "segment (which records the split there) exits 1 too" \
  test "$(status "$gelos" segment --no-pictures "$o")" = 1
check "saying so" grep -q "read-only" "$tmp/err"
chmod 644 "$o/manifest.json"

echo "$((checks - fails)) of $checks checks passed"
[ $fails -eq 0 ]
