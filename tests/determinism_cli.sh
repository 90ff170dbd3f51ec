#!/usr/bin/env bash
# The same corpus segmented and annotated (and cleaned, trained and evaluated)
# on one core with one BLAS thread
# and on two cores with two BLAS threads: every output byte for byte the
# same (the reports but for their timings); the review pictures drawn by
# one worker and by three.
# Usage: determinism_cli.sh GELOS TMPDIR
set -u
gelos=$1
tmp=$2/determinism
rm -rf "$tmp"; mkdir -p "$tmp"
command -v taskset > /dev/null || { echo "taskset (util-linux) not found: skipped"; exit 77; }
[ "$(nproc --all)" -ge 2 ] || { echo "one core only: skipped"; exit 77; }
taskset -c 0,1 true 2> /dev/null || { echo "cannot run on cores 0 and 1: skipped"; exit 77; }
fails=0; checks=0
check() { # check DESCRIPTION COMMAND...
  local what=$1; shift
  checks=$((checks + 1))
  if ! "$@"; then echo "FAILED: $what" >&2; fails=$((fails + 1)); fi
}

"$gelos" synth --preset small -n 8 --no-audio -o "$tmp/raw" > /dev/null || exit 1
c=$tmp/corpus
"$gelos" ingest "$tmp/raw" -o "$c" > /dev/null 2>&1 || exit 1
"$gelos" clean "$c" > /dev/null 2>&1 || exit 1

run() { # run NAME CORES THREADS: segment and annotate, outputs kept in $tmp/NAME
  OPENBLAS_NUM_THREADS=$3 OMP_NUM_THREADS=$3 taskset -c "$2" \
    "$gelos" segment --no-pictures "$c" > /dev/null 2>&1 || return 1
  OPENBLAS_NUM_THREADS=$3 OMP_NUM_THREADS=$3 taskset -c "$2" \
    "$gelos" annotate --no-review --no-export "$c" > /dev/null 2>&1 || return 1
  rm -rf "$tmp/$1"; cp -r "$c/segment" "$tmp/$1"; cp -r "$c/hts" "$tmp/$1/hts"
  # the timings are the one part that may differ
  sed -i '/^Time: /d' "$tmp/$1/report.txt"
  sed -i '/"seconds": {/,/}/d' "$tmp/$1/report.json"
}
check "segment on core 0, 1 BLAS thread" run one 0 1
check "segment on cores 0-1, 2 BLAS threads" run two 0,1 2
check "segment on cores 0-1, BLAS threads by default" run dflt 0,1 ""
for f in pca_face.txt pca_head.txt report.txt report.json; do
  check "$f: the same bytes on 1 and 2 cores" cmp "$tmp/one/$f" "$tmp/two/$f"
  check "$f: the same bytes with the default threads" cmp "$tmp/one/$f" "$tmp/dflt/$f"
done
check "the same face labels on 1 and 2 cores" diff -r "$tmp/one/labels" "$tmp/two/labels"
check "the same HTS corpus (labels, features, PCA of Method 2) on 1 and 2 cores" \
  diff -r "$tmp/one/hts" "$tmp/two/hts"
check "and with the default threads" diff -r "$tmp/one/hts" "$tmp/dflt/hts"
check "the face PCA has its 99 dimensions" grep -q "^dim 99" "$tmp/one/pca_face.txt"

# the review pictures drawn by one worker and by three at once
review() { # review NAME THREADS
  "$gelos" annotate --no-export --threads "$2" "$c" > /dev/null 2>&1 || return 1
  rm -rf "$tmp/review-$1"; cp -r "$c/review" "$tmp/review-$1"
}
check "review pictures on 1 worker" review one 1
check "review pictures on 3 workers" review three 3
check "a picture per take and the index" \
  test "$(find "$tmp/review-three" -name '*.png' | wc -l)" -eq 8 -a -s "$tmp/review-three/index.html"
check "the same review pictures and index on 1 and 3 workers" \
  diff -r "$tmp/review-one" "$tmp/review-three"

# clean, train and eval too: the ingested corpus taken through every later
# stage in one folder ($tmp/late, so paths in reports agree), on core 0 with
# one BLAS thread and on both cores with two, outputs kept in $tmp/late-NAME.
"$gelos" ingest "$tmp/raw" -o "$tmp/ingested" > /dev/null 2>&1 || exit 1
late() { # late NAME CORES THREADS
  local k=$tmp/late
  rm -rf "$k" "$tmp/late-$1"; cp -r "$tmp/ingested" "$k"
  OPENBLAS_NUM_THREADS=$3 OMP_NUM_THREADS=$3 taskset -c "$2" sh -c "
    '$gelos' clean '$k' && '$gelos' segment --no-pictures '$k' &&
    '$gelos' annotate --no-review --no-export '$k' && '$gelos' blinks '$k' &&
    '$gelos' train '$k' && '$gelos' train --stream method2 '$k' &&
    '$gelos' eval --no-videos --plots 0 '$k'" > /dev/null 2>&1 || return 1
  rm -f "$k/.lock"
  # the timings are the one part that may differ
  for s in face head method2; do
    sed -i '/"seconds": {/,/}/d' "$k/models/$s/log.json"
    sed -i '/^seconds per stage/,$d' "$k/models/$s/log.txt"
  done
  sed -i '/^Time: /d' "$k/segment/report.txt"
  sed -i '/"seconds": {/,/}/d' "$k/segment/report.json"
  mv "$k" "$tmp/late-$1"
}
check "clean to eval on core 0, 1 BLAS thread" late one 0 1
check "clean to eval on cores 0-1, 2 BLAS threads" late two 0,1 2
check "the same clean takes, neutral faces and reports on 1 and 2 cores" \
  diff -r "$tmp/late-one/clean" "$tmp/late-two/clean"
check "the same models (HSMMs, trees, voices, blinks) on 1 and 2 cores" \
  diff -r "$tmp/late-one/models" "$tmp/late-two/models"
check "the same evaluation (scores, generated takes) on 1 and 2 cores" \
  diff -r "$tmp/late-one/eval" "$tmp/late-two/eval"
check "the evaluation scored a take" grep -q '"face_rmse_mm"' "$tmp/late-one/eval/report.json"
check "the training wrote both voices" test -s "$tmp/late-one/models/face.htsvoice" -a -s "$tmp/late-one/models/head.htsvoice"

echo "$((checks - fails)) of $checks checks passed"
[ $fails -eq 0 ]
