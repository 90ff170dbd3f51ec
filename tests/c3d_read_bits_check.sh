#!/bin/sh
# The C3D reader decodes the same bits with its SSE2 integer loop and with
# the plain C one (io/c3d.c compiled with GELOS_C3D_PORTABLE into
# c3d_read_bits_portable), on c3d.org's samples of every processor type and
# storage form (skipped, 77, when the shared data are not there).
# usage: c3d_read_bits_check.sh BITS BITS_PORTABLE TMPDIR SAMPLE...
set -u
bits=$1 portable=$2 dir=$3/c3d_read_bits
shift 3
mkdir -p "$dir"
"$bits" "$@" > "$dir/lib.txt"
rc=$?
[ $rc -eq 77 ] && { echo "no C3D samples found: skipped"; exit 77; }
[ $rc -eq 0 ] || { echo "FAIL: c3d_read_bits"; exit 1; }
"$portable" "$@" > "$dir/portable.txt" || { echo "FAIL: c3d_read_bits_portable"; exit 1; }
if ! cmp -s "$dir/lib.txt" "$dir/portable.txt"; then
    echo "FAIL: the library's values and the plain C loops' differ:"
    diff "$dir/lib.txt" "$dir/portable.txt"
    exit 1
fi
cat "$dir/lib.txt"
echo "ok: $(wc -l < "$dir/lib.txt") files, the same bits from both builds"
