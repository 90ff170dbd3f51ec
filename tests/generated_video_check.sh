#!/bin/sh
# Videos of generated laughs, decoded by OpenCV's reader (render_probe):
# gelos render --generated (as an MP4 through ffmpeg, and as the Motion-JPEG
# AVI written without ffmpeg on PATH), and gelos eval's side-by-side video
# of every test take (original, Methods 2-4). Each has round(T * fps / 100)
# frames for the T frames of the laugh gelos generate makes with the same
# parameters, or of the test take; no temporary file is left. The MP4
# checks are skipped (said so) without ffmpeg; the AVI needs only OpenCV.
# usage: generated_video_check.sh GELOS RENDER_PROBE CORPUS TMPDIR
set -u
gelos=$1 probe=$2 c=$3 tmp=$4/generated_videos
rm -rf "$tmp" && mkdir -p "$tmp" || exit 1
fail=0
round() { echo $((($1 * $2 + 50) / 100)); }
# check VIDEO EXPECTED_FRAMES WIDTH
check() {
  out=$("$probe" "$1" 46 482) || { echo "FAIL $1: OpenCV cannot read it"; fail=1; return; }
  set -- "$1" "$2" "$3" $out
  if [ "$4" = "$2" ] && [ "$5" = "$3" ] && [ "$6" = 560 ] && [ $(($8 * 2)) -ge "$2" ]; then
    echo "ok $(basename "$1"): $4 frames of ${5}x$6 (expected $2 of ${3}x560), $8 moving"
  else
    echo "FAIL $(basename "$1"): OpenCV read $4 frames of ${5}x$6, $8 moving; expected $2 of ${3}x560"
    fail=1
  fi
}
# the laugh gelos generate makes, its length
"$gelos" generate "$c" --face A-B-A --duration 2.5 --oscillations 2 --seed 9 -o "$tmp/laugh.c3d" \
  > "$tmp/gen.log" || { cat "$tmp/gen.log"; exit 1; }
T=$(sed -n 's/^generate: [^,]*, \([0-9][0-9]*\) frames.*/\1/p' "$tmp/gen.log")
[ -n "$T" ] || { echo "FAIL: no frame count from gelos generate"; exit 1; }
gen="--generated $c --face A-B-A --duration 2.5 --oscillations 2 --seed 9"
if command -v ffmpeg > /dev/null 2>&1; then
  "$gelos" render $gen -o "$tmp/gen.mp4" > /dev/null || fail=1
  check "$tmp/gen.mp4" $(round "$T" 25) 800
  "$gelos" render $gen --fps 30 "$c/clean/s1_u002.c3d" --titles original -o "$tmp/sbs.mp4" \
    > /dev/null || fail=1
  T2=$("$gelos" info "$c/clean/s1_u002.c3d" | sed -n 's/^  frames *\([0-9][0-9]*\) (.*/\1/p')
  [ "$T2" -gt "$T" ] || T2=$T
  check "$tmp/sbs.mp4" $(round "$T2" 30) 1600
else
  echo "generated_video_check: no ffmpeg (Debian ffmpeg): the MP4 checks skipped"
fi
PATH=/nonexistent "$gelos" render $gen -o "$tmp/noff.mp4" > /dev/null 2>&1 || fail=1
check "$tmp/noff.avi" $(round "$T" 25) 800
# gelos eval: one video per test take; --no-videos writes none
"$gelos" eval "$c" --resamples 50 --plots 0 --no-videos > /dev/null || fail=1
ls "$c"/eval/*.mp4 "$c"/eval/*.avi > /dev/null 2>&1 && { echo "FAIL: a video with --no-videos"; fail=1; }
"$gelos" eval "$c" --resamples 50 --plots 0 > /dev/null || fail=1
n=0
while read -r take; do
  [ -n "$take" ] || continue
  take=$(basename "$take"); take=${take%.*}
  v=$c/eval/$take.mp4
  [ -e "$v" ] || v=$c/eval/$take.avi
  Tt=$("$gelos" info "$c/clean/$take.c3d" | sed -n 's/^  frames *\([0-9][0-9]*\) (.*/\1/p')
  check "$v" $(round "$Tt" 25) 3200
  n=$((n + 1))
done < "$c/hts/face/scp/test.scp"
[ $n -gt 0 ] || { echo "FAIL: no test take"; fail=1; }
ls "$c"/eval/*.tmp-* "$tmp"/*.tmp-* > /dev/null 2>&1 && { echo "FAIL: temporary files left"; fail=1; }
[ $fail = 0 ] && echo "generated_video_check: every video decodes with its frames ($n test takes)"
# without ffmpeg the MP4 checks did not run: skipped (77), not passed
[ $fail = 0 ] && ! command -v ffmpeg > /dev/null 2>&1 && exit 77
exit $fail
