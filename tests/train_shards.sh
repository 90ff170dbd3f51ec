#!/bin/sh
# Training spread over processes gives the model of one process, byte for
# byte: 2 shards pass by pass (gelos train --accumulate / --merge) and, as
# `mpi`, mpirun -n 2 gelos-train-mpi (exit 77 without OpenMPI).
# usage: train_shards.sh files|mpi GELOS GELOS_TRAIN_MPI TMPDIR ANNOTATED_CORPUS
set -u
mode=$1 gelos=$2 mpi=$3 dir=$4/train_shards_$1 src=$5
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$dir"
mkdir -p "$dir"
[ -d "$src/hts/face" ] || fail "no annotated corpus at $src"
cp -r "$src" "$dir/one" || fail "copying $src"
rm -rf "$dir/one/models/face" "$dir/one/models/head" "$dir/one/models/".*passes
cp -r "$dir/one" "$dir/many"
"$gelos" train "$dir/one" -s face -j 1 > "$dir/one.out" 2>&1 || { cat "$dir/one.out"; fail "plain training"; }

same() {
    for f in face/voice.gelos face/trees.inf face/contexts.txt face.htsvoice; do
        cmp "$dir/one/models/$f" "$dir/many/models/$f" || fail "models/$f differs ($1)"
    done
    [ -z "$(ls -a "$dir/many/models" | grep passes)" ] || fail "the passes folder is left ($1)"
    echo "$1: voice.gelos, trees.inf, contexts.txt and face.htsvoice byte-identical to one process"
}

if [ "$mode" = files ]; then
    scp=$dir/many/hts/face/scp/train.scp
    total=$(wc -l < "$scp")
    half=$(( (total + 1) / 2 ))
    # an interleaved split, as a scheduler might make
    awk 'NR % 2 == 1' "$scp" > "$dir/shard1.scp"
    awk 'NR % 2 == 0' "$scp" > "$dir/shard2.scp"
    passes=0
    while :; do
        "$gelos" train "$dir/many" -s face --accumulate "$dir/shard1.scp" -o "$dir/s1.stats" > /dev/null 2> "$dir/err" || { cat "$dir/err"; fail "accumulate 1, pass $((passes + 1))"; }
        "$gelos" train "$dir/many" -s face --accumulate "$dir/shard2.scp" -o "$dir/s2.stats" > /dev/null 2> "$dir/err" || { cat "$dir/err"; fail "accumulate 2, pass $((passes + 1))"; }
        out=$("$gelos" train "$dir/many" -s face --merge "$dir/s2.stats" "$dir/s1.stats" --json 2> "$dir/err") || { cat "$dir/err"; fail "merge, pass $((passes + 1))"; }
        passes=$((passes + 1))
        case "$out" in *'"done": true'*) break ;; esac
        [ $passes -lt 200 ] || fail "no end after 200 passes"
    done
    # a shard merged twice, or one missing, is refused
    "$gelos" train "$dir/many" -s face --accumulate "$dir/shard1.scp" -o "$dir/x.stats" > /dev/null 2>&1 ||
        fail "accumulate after the end should start a new run"
    "$gelos" train "$dir/many" -s face --merge "$dir/x.stats" > /dev/null 2> "$dir/err" && fail "a merge with a shard missing passed"
    grep -q "no records of take" "$dir/err" || { cat "$dir/err"; fail "the missing shard is not named"; }
    "$gelos" train "$dir/many" -s face --merge "$dir/x.stats" "$dir/x.stats" > /dev/null 2> "$dir/err" && fail "a shard merged twice passed"
    grep -q "already given" "$dir/err" || { cat "$dir/err"; fail "the repeated shard is not named"; }
    [ -z "$(ls -a "$dir/many/models" | grep passes)" ] || fail "a refused merge kept a pass"
    same "$passes passes over 2 shards ($half + $((total - half)) takes)"
    exit 0
fi

command -v mpirun > /dev/null 2>&1 || { echo "skipped: mpirun is not installed (Debian openmpi-bin)"; exit 77; }
[ -x "$mpi" ] || { echo "skipped: gelos-train-mpi was not built (no libopenmpi-dev at configure time)"; exit 77; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_plm_rsh_agent=
# OpenMPI's plugins keep allocations to the end, which LeakSanitizer reports
# (from modules already unloaded); gelos's own leaks are checked by every
# other test.
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
mpirun --oversubscribe -n 2 "$mpi" "$dir/many" --stream face > "$dir/mpi.out" 2>&1 || { cat "$dir/mpi.out"; fail "mpirun -n 2"; }
same "mpirun -n 2"
