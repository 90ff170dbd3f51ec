# The check helpers the CLI test scripts share; sourced by them (bash)
# after they set $tmp, their scratch folder:
#   check DESCRIPTION COMMAND...   runs COMMAND, counts it, names it when it fails
#   status COMMAND...              COMMAND's exit code, its output in $tmp/out and $tmp/err
fails=0; checks=0
check() { # check DESCRIPTION COMMAND...
  local what=$1; shift
  checks=$((checks + 1))
  if ! "$@"; then echo "FAILED: $what" >&2; fails=$((fails + 1)); fi
}
status() { "$@" > "$tmp/out" 2> "$tmp/err"; echo $?; }
