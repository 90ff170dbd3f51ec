#!/bin/sh
# gelos generate against /usr/bin/hts_engine (API 1.10) on labels that
# festival itself writes for Debian's slt voice: durations (-od) identical,
# mel-cepstrum (-om) and log F0 (-of) within 1e-4, the same voiced frames;
# with GV off (a copy of the voice with USE_GV 0) and on, with the labels'
# own times (-vp, also times moved off the frame grid) and speed factors
# (-r). Then bad input: a stream the voice lacks, totals shorter than the
# states: exit 1 and nothing written.
# Usage: gen_slt.sh GELOS TMPDIR. Exit 77 (skipped) without festival, the
# slt voice or hts_engine.
set -u
GELOS=$1
TMP=$2/gen_slt
VOICE=/usr/share/festival/voices/us/cmu_us_slt_arctic_hts/hts/cmu_us_slt_arctic_hts.htsvoice
HTS=/usr/bin/hts_engine
TOL=1e-4

for t in festival "$HTS"; do
    command -v "$t" > /dev/null 2>&1 || { echo "gen_slt: $t not installed: skipped"; exit 77; }
done
[ -r "$VOICE" ] || { echo "gen_slt: $VOICE not installed: skipped"; exit 77; }

rm -rf "$TMP" && mkdir -p "$TMP" || exit 1
cd "$TMP" || exit 1
fail=0
bad() { echo "FAIL: $*"; fail=1; }

# The labels, dumped by festival from its own synthesis of each sentence.
set -- "Hello world, this is a laughing test." \
       "He laughed, and laughed, until the tears ran down his face." \
       "Oh no! Not again, she said, giggling." \
       "The quick brown fox jumps over the lazy dog, twice."
i=0
for s in "$@"; do
    i=$((i + 1))
    cat > s$i.scm <<EOF
(voice_cmu_us_slt_arctic_hts)
(set! u (Utterance Text "$s"))
(utt.synth u)
(hts_dump_feats u hts_feats_list "s$i.lab")
EOF
    festival -b s$i.scm > festival$i.log 2>&1
    [ -s s$i.lab ] || { echo "gen_slt: festival wrote no labels for sentence $i:"; cat festival$i.log; exit 1; }
done
n_sent=$i

# Times off the frame grid (x 1.137, whole 100 ns units): -vp rounds them.
for i in $(seq 1 $n_sent); do
    awk '{ printf "%d %d %s\n", int($1 * 1.137), int($2 * 1.137), $3 }' s$i.lab > s${i}m.lab
done

sed 's/^USE_GV\[\([^]]*\)\]:1/USE_GV[\1]:0/' "$VOICE" > nogv.htsvoice
grep -a -q '^USE_GV\[MCP\]:0' nogv.htsvoice || { echo "gen_slt: could not switch GV off"; exit 1; }

# max |a - b| over the frames both call voiced, and the frames where
# they disagree; od prints float32 with enough digits to read them back.
compare() { # file_a file_b -> "maxdiff n_flag_mismatch n_values"
    od -An -v -f -w4 "$1" | tr -d ' ' > a.txt
    od -An -v -f -w4 "$2" | tr -d ' ' > b.txt
    paste a.txt b.txt | awk -v na=$(wc -l < a.txt) -v nb=$(wc -l < b.txt) '
        { ua = ($1 < -1e9); ub = ($2 < -1e9)
          if (ua != ub) flags++
          else if (!ua) { d = $1 - $2; if (d < 0) d = -d; if (d > m) m = d } }
        END { if (na != nb) flags = "length:" na "/" nb; printf "%.3g %s %d\n", m, flags + 0 == flags ? flags + 0 : flags, NR }'
}

worst_mgc_off=0 worst_lf0_off=0 worst_mgc_on=0 worst_lf0_on=0 runs=0 frames=0
# case: name voice gv hts-options gelos-options labels
run_case() {
    name=$1 v=$2 gv=$3 hopt=$4 gopt=$5 lab=$6
    "$HTS" -m "$v" $hopt -od h.dur -om h.mgc -of h.lf0 -ow /dev/null "$lab" > hts.log 2>&1 ||
        { bad "$name: hts_engine failed"; cat hts.log; return; }
    rm -f g.dur g.mgc g.lf0
    "$GELOS" generate --voice "$v" --gv $gv $gopt --durations-out g.dur --stream-out 0:g.mgc \
        --stream-out 1:g.lf0 "$lab" > gelos.log 2>&1 || { bad "$name: gelos generate failed"; cat gelos.log; return; }
    cmp -s h.dur g.dur || { bad "$name: durations differ"; diff h.dur g.dur | head -5; }
    set -- $(compare h.mgc g.mgc)
    md=$1
    [ "$2" = 0 ] || bad "$name: mel-cepstrum frames differ ($2)"
    set -- $(compare h.lf0 g.lf0)
    ml=$1
    [ "$2" = 0 ] || bad "$name: voiced flags differ ($2 frames)"
    frames=$((frames + $3))
    awk -v a=$md -v b=$ml -v t=$TOL 'BEGIN { exit !(a <= t && b <= t) }' ||
        bad "$name: mel-cepstrum $md, log F0 $ml above $TOL"
    if [ $gv = on ]; then
        worst_mgc_on=$(awk -v a=$worst_mgc_on -v b=$md 'BEGIN { print (b > a ? b : a) }')
        worst_lf0_on=$(awk -v a=$worst_lf0_on -v b=$ml 'BEGIN { print (b > a ? b : a) }')
    else
        worst_mgc_off=$(awk -v a=$worst_mgc_off -v b=$md 'BEGIN { print (b > a ? b : a) }')
        worst_lf0_off=$(awk -v a=$worst_lf0_off -v b=$ml 'BEGIN { print (b > a ? b : a) }')
    fi
    runs=$((runs + 1))
}

for i in $(seq 1 $n_sent); do
    run_case "s$i GV off" nogv.htsvoice off "" "" s$i.lab
    run_case "s$i GV on" "$VOICE" on "" "" s$i.lab
    run_case "s$i -vp" "$VOICE" on "-vp" "--label-times" s$i.lab
    run_case "s$i -vp off-grid" nogv.htsvoice off "-vp" "--label-times" s${i}m.lab
    run_case "s$i -r 1.25" "$VOICE" on "-r 1.25" "--speed 1.25" s$i.lab
    run_case "s$i -r 0.8" nogv.htsvoice off "-r 0.8" "--speed 0.8" s$i.lab
done
# the label times imposed exactly: each label's frames as festival's times say
for i in $(seq 1 $n_sent); do
    "$GELOS" generate --voice "$VOICE" --label-times --durations-out g.dur s${i}m.lab > /dev/null 2>&1
    awk '{ printf "%d %d\n", ($1 + 25000) / 50000, ($2 + 25000) / 50000 }' s${i}m.lab > want.txt
    awk '{ printf "%d %d\n", $1 / 50000, $2 / 50000 }' g.dur > got.txt
    cmp -s want.txt got.txt || bad "--label-times: the label boundaries of s${i}m are not its times' frames"
done

echo "gen_slt: $runs runs on $n_sent sentences ($frames frames of log F0) against hts_engine:"
echo "  GV off: largest difference mel-cepstrum $worst_mgc_off, log F0 $worst_lf0_off"
echo "  GV on:  largest difference mel-cepstrum $worst_mgc_on, log F0 $worst_lf0_on"
echo "  durations and voiced flags identical in every run (tolerance $TOL)"

# Bad input: exit 1, a message saying what, nothing written.
expect_fail() { # name, expected text, args...
    name=$1 want=$2
    shift 2
    rm -f out.dur out.bin
    "$GELOS" generate "$@" > err.log 2>&1
    rc=$?
    [ $rc = 1 ] || bad "$name: exit $rc, expected 1"
    grep -q "$want" err.log || { bad "$name: no '$want' in the message:"; cat err.log; }
    [ ! -e out.dur ] && [ ! -e out.bin ] || bad "$name: a file was written"
    echo "  $name: $(head -1 err.log)"
}
echo "bad input:"
expect_fail "stream 5" "streams 0 to 1" --voice "$VOICE" --durations-out out.dur --stream-out 5:out.bin s1.lab
expect_fail "--frames 10" "10 frames for" --voice "$VOICE" --frames 10 --durations-out out.dur --stream-out 0:out.bin s1.lab
awk 'NR == 2 { $2 = $1 + 100000 } { print }' s1.lab > short.lab
expect_fail "a 2-frame label" "label 2" --voice "$VOICE" --label-times --durations-out out.dur --stream-out 0:out.bin short.lab
: > empty.lab
expect_fail "no labels" "no labels" --voice "$VOICE" --durations-out out.dur empty.lab

exit $fail
