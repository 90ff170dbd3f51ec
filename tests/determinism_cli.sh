#!/usr/bin/env bash
# The same corpus segmented and annotated on one core with one BLAS thread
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

echo "$((checks - fails)) of $checks checks passed"
[ $fails -eq 0 ]
