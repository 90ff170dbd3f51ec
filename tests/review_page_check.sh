#!/bin/sh
# The review page with videos (gelos review --videos) opened from the file
# system in headless Chromium: every picture shown, every <video> playable.
# Skipped (77) without ffmpeg or Chromium.
# usage: review_page_check.sh GELOS PYTHON3 SCRIPT_DIR TMPDIR
set -u
gelos=$1 py=$2 here=$3 tmp=$4/review_page
chromium=$(command -v chromium || command -v chromium-browser || true)
if ! command -v ffmpeg >/dev/null 2>&1 || [ -z "$chromium" ]; then
  echo "review_page_check: needs ffmpeg and chromium (Debian): skipped"
  exit 77
fi
rm -rf "$tmp" && mkdir -p "$tmp" || exit 1
"$gelos" synth --preset small -n 2 --seed 9 -o "$tmp/raw" > /dev/null || exit 1
# the stages up to annotate (training is not needed to draw)
{ "$gelos" ingest "$tmp/raw" -o "$tmp/corpus" && "$gelos" clean "$tmp/corpus" &&
  "$gelos" segment --no-pictures "$tmp/corpus" && "$gelos" annotate --no-export "$tmp/corpus"; } \
  > "$tmp/stages.log" 2>&1 || { cat "$tmp/stages.log"; exit 1; }
"$gelos" review --videos "$tmp/corpus" > "$tmp/review.log" || { cat "$tmp/review.log"; exit 1; }
n=$(ls "$tmp/corpus/review/"*.mp4 | wc -l)
[ "$n" = 2 ] || { echo "FAIL: $n videos in review/"; exit 1; }
exec "$py" "$here/review_page_check.py" "$chromium" "$tmp/corpus/review/index.html" 2
