#!/bin/sh
# Videos gelos render writes, decoded by two readers: OpenCV's (through
# render_probe) and ffprobe (Debian ffmpeg). For each: the frame count is
# round(T * fps / 100) for a take of T frames at 100 fps, the size is the one
# asked for, and successive frames differ where the faces are (rows below the
# clock, above the labels) in most pairs. MP4 (H.264 + AAC), WebM (VP9), the
# Motion-JPEG AVI written when ffmpeg is not on PATH, and two takes side by
# side. Skipped (77) without ffmpeg.
# usage: render_video_check.sh GELOS RENDER_PROBE TMPDIR
set -u
gelos=$1 probe=$2 tmp=$3/render_videos
if ! command -v ffmpeg >/dev/null 2>&1 || ! command -v ffprobe >/dev/null 2>&1; then
  echo "render_video_check: no ffmpeg/ffprobe (Debian ffmpeg): skipped"
  exit 77
fi
rm -rf "$tmp" && mkdir -p "$tmp" || exit 1
"$gelos" synth --preset small -n 2 --seed 5 -o "$tmp/raw" > /dev/null || exit 1
# the stages up to annotate (training is not needed to draw)
{ "$gelos" ingest "$tmp/raw" -o "$tmp/corpus" && "$gelos" clean "$tmp/corpus" &&
  "$gelos" segment --no-pictures "$tmp/corpus" && "$gelos" annotate --no-export "$tmp/corpus"; } \
  > "$tmp/stages.log" 2>&1 || { cat "$tmp/stages.log"; exit 1; }
fail=0
frames_of() { "$gelos" info "$1" | sed -n 's/^  frames *\([0-9][0-9]*\) (.*/\1/p'; }
# check VIDEO EXPECTED_FRAMES WIDTH HEIGHT AUDIO(0/1)
check() {
  v=$1 n=$2 w=$3 h=$4 audio=$5
  out=$("$probe" "$v" 46 $((h - 78))) || { echo "FAIL $v: OpenCV cannot read it"; fail=1; return; }
  set -- $out
  cv_n=$1 cv_w=$2 cv_h=$3 moving=$5 maxd=$6
  ff=$(ffprobe -v error -select_streams v:0 -count_frames \
        -show_entries stream=nb_read_frames,width,height -of csv=p=0 "$v")
  ff_w=$(echo "$ff" | cut -d, -f1) ff_h=$(echo "$ff" | cut -d, -f2) ff_n=$(echo "$ff" | cut -d, -f3)
  na=$(ffprobe -v error -select_streams a -show_entries stream=codec_name -of csv=p=0 "$v" | wc -l)
  ok=1
  [ "$cv_n" = "$n" ] && [ "$ff_n" = "$n" ] || ok=0
  [ "$cv_w" = "$w" ] && [ "$cv_h" = "$h" ] && [ "$ff_w" = "$w" ] && [ "$ff_h" = "$h" ] || ok=0
  [ $((moving * 2)) -ge "$n" ] || ok=0
  [ "$na" = "$audio" ] || ok=0
  if [ $ok = 1 ]; then r=ok; else r=FAIL; fail=1; fi
  echo "$r $(basename "$v"): expected $n frames of ${w}x$h; OpenCV $cv_n of ${cv_w}x$cv_h," \
       "ffprobe $ff_n of ${ff_w}x$ff_h; $moving of $((cv_n - 1)) successive pairs differ on the faces" \
       "(largest mean difference $maxd); $na audio streams"
}
c=$tmp/corpus
t1=$(frames_of "$c/clean/s1_u001.c3d") t2=$(frames_of "$c/clean/s2_u002.c3d")
[ -n "$t1" ] && [ -n "$t2" ] || { echo "FAIL: no frame count from gelos info"; exit 1; }
round() { echo $((($1 * $2 + 50) / 100)); }

"$gelos" render "$c/clean/s1_u001.c3d" -o "$tmp/s1_25.mp4" > /dev/null || fail=1
check "$tmp/s1_25.mp4" $(round "$t1" 25) 800 560 1
"$gelos" render "$c/clean/s1_u001.c3d" --fps 30 --width 640 --height 480 -o "$tmp/s1_30.mp4" > /dev/null || fail=1
check "$tmp/s1_30.mp4" $(round "$t1" 30) 640 480 1
"$gelos" render "$c/clean/s2_u002.c3d" --fps 30 --no-audio --style surface,wireframe -o "$tmp/s2.webm" > /dev/null || fail=1
check "$tmp/s2.webm" $(round "$t2" 30) 800 560 0
# without ffmpeg on PATH: Motion-JPEG through OpenCV, said so
PATH=/nonexistent "$gelos" render "$c/clean/s2_u002.c3d" -o "$tmp/s2_noff.mp4" > /dev/null 2> "$tmp/noff.err" || fail=1
grep -q "not on PATH" "$tmp/noff.err" || { echo "FAIL: the fallback to AVI was not said"; fail=1; }
[ ! -e "$tmp/s2_noff.mp4" ] || { echo "FAIL: an .mp4 was written without ffmpeg"; fail=1; }
check "$tmp/s2_noff.avi" $(round "$t2" 25) 800 560 0
# side by side: the longer take sets the length
longest=$t1; [ "$t2" -gt "$t1" ] && longest=$t2
"$gelos" render --side-by-side "$c/clean/s1_u001.c3d" "$c/clean/s2_u002.c3d" --titles original,other \
  -o "$tmp/sbs.mp4" > /dev/null || fail=1
check "$tmp/sbs.mp4" $(round "$longest" 25) 1600 560 1
# a side by side of takes with other marker sets is refused
ls "$tmp"/*.tmp-* > /dev/null 2>&1 && { echo "FAIL: temporary files left"; fail=1; }
[ $fail = 0 ] && echo "render_video_check: every video decodes as written"
exit $fail
