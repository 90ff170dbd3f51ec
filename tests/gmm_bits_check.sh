#!/bin/sh
# GMM fits are the same bits whatever the thread count, and with or without
# the AVX2 clone of the EM loop (segment/gmm.c, target_clones): gmm_bits
# (the library as built) and gmm_bits_noclone (gmm.c compiled with
# GELOS_NO_CLONES) print every fitted value as a hexadecimal float.
# usage: gmm_bits_check.sh GMM_BITS GMM_BITS_NOCLONE TMPDIR
set -u
dir=$3/gmm_bits
mkdir -p "$dir"
"$1" > "$dir/clones.txt" || { cat "$dir/clones.txt"; echo "FAIL: gmm_bits"; exit 1; }
"$2" > "$dir/noclone.txt" || { cat "$dir/noclone.txt"; echo "FAIL: gmm_bits_noclone"; exit 1; }
fail=0
for f in clones noclone; do
    # one distinct fit per case, whatever the thread count
    n=$(grep -v '^#' "$dir/$f.txt" | sed 's/ threads [0-9]*:/:/' | sort -u | wc -l)
    cases=$(grep -v '^#' "$dir/$f.txt" | cut -d' ' -f1 | sort -u | wc -l)
    if [ "$n" -ne "$cases" ] || [ "$cases" -ne 3 ]; then
        echo "FAIL: $f: the fits differ between thread counts ($n distinct lines for $cases cases)"
        fail=1
    fi
done
if ! cmp -s "$dir/clones.txt" "$dir/noclone.txt"; then
    echo "FAIL: the fits with and without the AVX2 clone differ:"
    diff "$dir/clones.txt" "$dir/noclone.txt" | cut -c1-200
    fail=1
fi
head -1 "$dir/clones.txt" | grep -q 'avx2 1' ||
    echo "note: this CPU has no AVX2, so both programs ran the default loop"
grep -v '^#' "$dir/clones.txt" | cut -c1-120
[ $fail -eq 0 ] && echo "ok: 3 cases x 4 thread counts, the same bits with and without the AVX2 clone"
exit $fail
