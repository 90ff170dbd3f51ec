#!/bin/sh
# The C3D reader decodes the same bits with its AVX-512 integer loop (the
# library's, where the CPU has AVX-512), its SSE2 integer and VAX loops
# (io/c3d.c compiled with GELOS_NO_CLONES into c3d_read_bits_noclone) and
# the plain C ones (GELOS_C3D_PORTABLE, c3d_read_bits_portable), on
# c3d.org's samples of every processor type and storage form (skipped, 77,
# when the shared data are not there).
# usage: c3d_read_bits_check.sh BITS BITS_NOCLONE BITS_PORTABLE TMPDIR SAMPLE...
set -u
bits=$1 noclone=$2 portable=$3 dir=$4/c3d_read_bits
shift 4
mkdir -p "$dir"
"$bits" "$@" > "$dir/lib.txt"
rc=$?
[ $rc -eq 77 ] && { echo "no C3D samples found: skipped"; exit 77; }
[ $rc -eq 0 ] || { echo "FAIL: c3d_read_bits"; exit 1; }
for v in noclone portable; do
    eval "prog=\$$v"
    "$prog" "$@" > "$dir/$v.txt" || { echo "FAIL: c3d_read_bits_$v"; exit 1; }
    if ! cmp -s "$dir/lib.txt" "$dir/$v.txt"; then
        echo "FAIL: the library's values and the $v build's differ:"
        diff "$dir/lib.txt" "$dir/$v.txt"
        exit 1
    fi
done
cat "$dir/lib.txt"
echo "ok: $(wc -l < "$dir/lib.txt") files, the same bits from the three builds"
