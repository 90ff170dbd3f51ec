#!/bin/sh
# The C3D writer writes the same bytes whichever points loop the build and
# the CPU choose (io/c3d.c: AVX-512 where the CPU has it, SSE2, plain C):
# c3d_write_bits built with the library, with GELOS_NO_CLONES and with
# GELOS_C3D_PORTABLE prints a hash of every take it writes.
# usage: c3d_write_bits_check.sh BITS BITS_NOCLONE BITS_PORTABLE TMPDIR
set -u
dir=$4/c3d_write_bits
rm -rf "$dir" && mkdir -p "$dir"
fail=0
"$1" > "$dir/lib.txt" || { echo "FAIL: c3d_write_bits"; exit 1; }
"$2" > "$dir/noclone.txt" || { echo "FAIL: c3d_write_bits_noclone"; exit 1; }
"$3" > "$dir/portable.txt" || { echo "FAIL: c3d_write_bits_portable"; exit 1; }
for v in noclone portable; do
    if ! cmp -s "$dir/lib.txt" "$dir/$v.txt"; then
        echo "FAIL: the library's bytes and the $v build's differ:"
        diff "$dir/lib.txt" "$dir/$v.txt"
        fail=1
    fi
done
n=$(wc -l < "$dir/lib.txt")
[ "$n" -eq 41 ] || { echo "FAIL: expected 41 takes, found $n"; fail=1; }
grep -q avx512bw /proc/cpuinfo 2>/dev/null ||
    echo "note: this CPU has no AVX-512, so the library ran the SSE2 loop"
[ $fail -eq 0 ] && echo "ok: $n takes, the same bytes from the three builds"
exit $fail
