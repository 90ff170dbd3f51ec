#!/bin/sh
# Every C and C++ source of the repository is as clang-format (with the
# repository's .clang-format) writes it. Exit 77 when clang-format is absent
# (scripts/setup installs it) or the tree is not a git checkout.
# Usage: format_check.sh SOURCE_DIR
src=${1:?usage: format_check.sh SOURCE_DIR}
cf=$(command -v clang-format-14 || command -v clang-format) || {
  echo "format_check: clang-format is not installed (scripts/setup installs it)"; exit 77; }
cd "$src" || exit 1
files=$(git ls-files '*.c' '*.h' '*.cc' '*.cpp' 2>/dev/null) || {
  echo "format_check: $src is not a git checkout"; exit 77; }
[ -n "$files" ] || { echo "format_check: no sources listed in $src"; exit 1; }
n=$(echo "$files" | wc -w)
# one run over every file; --dry-run -Werror names each place that differs
if out=$("$cf" --style=file --dry-run -Werror $files 2>&1); then
  echo "format_check: $n files as clang-format writes them"
  exit 0
fi
bad=$(echo "$out" | sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: error: code should be clang-formatted.*/\1/p' | sort -u)
[ -n "$bad" ] || { echo "$out"; echo "format_check: clang-format failed"; exit 1; }
for f in $bad; do echo "format_check: $f is not formatted; run: $cf -i $f"; done
echo "format_check: $(echo "$bad" | wc -l) of $n files differ from clang-format's layout"
exit 1
