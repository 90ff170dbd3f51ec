#!/usr/bin/env bash
# The module layering of DESIGN.md, checked on the sources:
#   core <- numeric, io <- corpus <- ingest, clean, segment, annotate, hmm <- render, serve <- cli
# (numeric/, the shared linear algebra, uses core alone; io does not need it)
# A file may include headers of its own folder and of the folders below it,
# never of a peer or of a folder above: a stage (ingest, clean, segment,
# annotate, hmm) no render/ header and no other stage's; io and core nothing
# above them. The libraries' CMake dependencies follow the same arrows.
# Usage: layering_check.sh SOURCE_DIR
set -u
src=${1:?usage: layering_check.sh SOURCE_DIR}
cd "$src" || exit 1

# What each folder may include besides itself.
declare -A allowed=(
  [core]=""
  [numeric]="core"
  [io]="core"
  [corpus]="core numeric io"
  [ingest]="core numeric io corpus"
  [clean]="core numeric io corpus"
  [segment]="core numeric io corpus"
  [annotate]="core numeric io corpus"
  [hmm]="core numeric io corpus"
  [render]="core numeric io corpus ingest clean segment annotate hmm"
  [serve]="core numeric io corpus ingest clean segment annotate hmm"
)
folders="core numeric io corpus ingest clean segment annotate hmm render serve cli samples"

# The folder of every header in the tree.
declare -A owner=()
for f in $folders; do
  [ -d "$f" ] || continue
  for h in "$f"/*.h; do
    [ -e "$h" ] || continue
    owner[$(basename "$h")]=$f
  done
done

bad=0
checked=0
owners=$(for h in "${!owner[@]}"; do printf '%s %s\n' "$h" "${owner[$h]}"; done)
rules=$(for f in "${!allowed[@]}"; do printf '%s %s\n' "$f" "${allowed[$f]}"; done)
for f in "${!allowed[@]}"; do
  [ -d "$f" ] || continue
  files=$(ls "$f"/*.c "$f"/*.h "$f"/*.cc 2>/dev/null)
  [ -n "$files" ] || continue
  checked=$((checked + $(printf '%s\n' "$files" | wc -l)))
  # one awk over every include of the folder: the header's owner against the rules
  out=$(grep -H -n '^[[:space:]]*#[[:space:]]*include[[:space:]]*"' $files |
    awk -v folder="$f" -v owners="$owners" -v rules="$rules" '
      BEGIN {
        n = split(owners, o, "\n"); for (k = 1; k <= n; k++) { split(o[k], w, " "); own[w[1]] = w[2] }
        n = split(rules, r, "\n")
        for (k = 1; k <= n; k++) { m = split(r[k], w, " "); if (w[1] == folder) { list = ""; for (q = 2; q <= m; q++) { ok[w[q]] = 1; list = list (list == "" ? "" : " ") w[q] } } }
      }
      {
        split($0, parts, ":"); file = parts[1]; line = parts[2]
        h = $0; sub(/^[^"]*"/, "", h); sub(/".*$/, "", h)
        b = h; sub(/^.*\//, "", b)
        if (!(b in own)) next
        if (own[b] == folder || (own[b] in ok)) next
        printf "%s:%s: includes %s of %s/, which %s/ may not use (it may use: %s)\n", file, line, h, own[b], folder, list == "" ? "nothing else" : list
      }')
  if [ -n "$out" ]; then
    echo "$out"
    bad=$((bad + $(printf '%s\n' "$out" | wc -l)))
  fi
  # the library's link dependencies: gelos::X or gelos_X of a folder it may not use
  if [ -f "$f/CMakeLists.txt" ]; then
    for o in $folders; do
      [ "$o" = "$f" ] && continue
      case " ${allowed[$f]} " in *" $o "*) continue ;; esac
      # (a header's name, gelos_numeric.h of core/, is not a link to numeric/)
      n=$(grep -n -E "(gelos::|gelos_)$o([^a-z_.]|$)" "$f/CMakeLists.txt" | grep -v '^[0-9]*:[[:space:]]*#' | head -1)
      if [ -n "$n" ]; then
        echo "$f/CMakeLists.txt:${n%%:*}: links $o, which $f/ may not use"
        bad=$((bad + 1))
      fi
    done
  fi
done

if [ "$checked" -eq 0 ]; then
  echo "layering_check: no sources found under $src"
  exit 1
fi
if [ "$bad" -gt 0 ]; then
  echo "layering_check: $bad includes or links against the layering, in $checked files"
  exit 1
fi
echo "layering_check: $checked files follow the layering"
