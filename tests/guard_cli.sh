#!/usr/bin/env bash
# One writer per corpus, and what killed or interrupted runs leave behind.
# Kill points are exact: GELOS_TEST_KILL_AFTER=N makes gelos raise
# GELOS_TEST_KILL_SIGNAL (KILL, TERM, INT or STOP) right after its Nth atomic
# commit, so no check depends on timing.
# Usage: guard_cli.sh GELOS TMPDIR
set -u
gelos=$1
tmp=$2/guard
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/cli_check.sh"
command -v flock > /dev/null || { echo "flock (util-linux) not found: skipped"; exit 77; }

"$gelos" synth --preset small -n 3 --no-audio -o "$tmp/raw" > /dev/null || exit 1
c=$tmp/corpus
check "ingest" test "$(status "$gelos" ingest "$tmp/raw" -o "$c")" = 0
check "the corpus has its lock file" test -f "$c/.lock"

# 1. A lock held by another program (flock(1), the same lock gelos takes):
# every writer stops at once, names the holder, exits 1; a reader reads.
flock "$c/.lock" sh -c "echo '4242 corpus-editor' > '$c/.lock'; \
  for w in 'ingest $tmp/raw -o $c' 'clean $c' 'segment $c' 'annotate $c' 'blinks $c' \
           'train $c' 'eval $c' 'export $c' 'voice $c' 'pipeline $tmp/raw -o $c'; do \
    '$gelos' \$w > /dev/null 2> '$tmp/held.err'; echo \"\$w: \$?\"; \
    grep -q 'pid 4242 (corpus-editor)' '$tmp/held.err' || echo \"\$w: holder not named\"; \
  done" > "$tmp/held.out"
check "every writer exits 1 while another holds the lock" \
  test "$(grep -c ': 1$' "$tmp/held.out")" = 10
check "and names the holder" bash -c "! grep -q 'not named' '$tmp/held.out'"
check "the writers wrote nothing" test ! -e "$c/clean"
check "info reads the corpus meanwhile" \
  bash -c "flock '$c/.lock' '$gelos' info '$c/takes/s1_u001.c3d' > /dev/null"

# A gelos stopped while it holds the lock (SIGSTOP at its 2nd commit): the
# next writer names it; once it is killed (SIGKILL: no handler runs), the
# kernel has dropped its lock and the next run proceeds.
GELOS_TEST_KILL_AFTER=2 GELOS_TEST_KILL_SIGNAL=STOP "$gelos" clean "$c" > /dev/null 2>&1 &
holder=$!
for _ in $(seq 600); do
  [ "$(ps -o state= -p $holder 2> /dev/null | tr -d ' ')" = T ] && break
  sleep 0.1
done
check "the holder stopped at its kill point" test "$(ps -o state= -p $holder | tr -d ' ')" = T
check "a second writer exits 1" test "$(status "$gelos" segment "$c")" = 1
check "its message names the holder's pid and command" grep -q "pid $holder (gelos clean)" "$tmp/err"
check "and says the corpus is being written" grep -q "being written by another process" "$tmp/err"
kill -KILL $holder; wait $holder 2> /dev/null
check "after the holder's SIGKILL the next writer proceeds" test "$(status "$gelos" clean "$c")" = 0
check "and completes the stage" test -s "$c/clean/report.json"

# 2. Leftovers. SIGKILL during ingest leaves its staging folder; the next
# writer removes it (and temporaries of dead writers, not of live ones).
k=$tmp/killed
GELOS_TEST_KILL_AFTER=1 "$gelos" ingest "$tmp/raw" -o "$k" > /dev/null 2>&1
check "SIGKILL at the kill point exits 137" test $? = 137
check "the killed ingest left its staging folder" bash -c "ls -d '$k'/.ingest-* > /dev/null 2>&1"
mkdir -p "$k/clean"
sleep 1000 & live=$!
dead=$(sh -c 'echo $$')
: > "$k/clean/s1_u001.c3d.tmp-$dead-Ab12Cd"
: > "$k/clean/s1_u002.c3d.tmp-$live-Ab12Cd"
: > "$k/manifest.json.tmp-Xy34Zw"
mkdir -p "$k/models/.face.tmp-Q1w2E3"; : > "$k/models/.face.tmp-Q1w2E3/voice.gelos"
mkdir -p "$k/models/.head.old-R4t5Y6"; : > "$k/models/.head.old-R4t5Y6/voice.gelos"
check "the next writer runs" test "$(status "$gelos" ingest "$tmp/raw" -o "$k")" = 0
check "and says it removed leftovers" grep -q "removed what an interrupted run left" "$tmp/err"
check "the staging folder is gone" bash -c "! ls -d '$k'/.ingest-* > /dev/null 2>&1"
check "a dead writer's temporary is gone" test ! -e "$k/clean/s1_u001.c3d.tmp-$dead-Ab12Cd"
check "a temporary without a pid is gone" test ! -e "$k/manifest.json.tmp-Xy34Zw"
check "a live process's temporary is left alone" test -e "$k/clean/s1_u002.c3d.tmp-$live-Ab12Cd"
check "a training staging folder is gone" test ! -e "$k/models/.face.tmp-Q1w2E3"
check "models moved aside are put back" test -f "$k/models/head/voice.gelos"
kill $live; wait $live 2> /dev/null
check "the ingest is complete" test "$(ls "$k/takes/"*.c3d | wc -l)" = 3

# SIGTERM and SIGINT: the run removes its own temporaries and staging
# folder, says on one line what was left complete, and exits 143 / 130.
t=$tmp/termed
check "SIGTERM during ingest exits 143" \
  test "$(GELOS_TEST_KILL_AFTER=2 GELOS_TEST_KILL_SIGNAL=TERM status "$gelos" ingest "$tmp/raw" -o "$t")" = 143
check "one line" test "$(wc -l < "$tmp/err")" = 1
check "which says what stopped it and what is complete" \
  grep -q "stopped by SIGTERM during ingest; complete in $t: what it held before this run" "$tmp/err"
check "no staging folder left" bash -c "! ls -d '$t'/.ingest-* > /dev/null 2>&1"
check "no take half-ingested" test ! -e "$t/takes"
check "no temporary file left" test -z "$(find "$t" -name '*.tmp-*')"
p=$tmp/piped
check "SIGINT inside the pipeline's clean exits 130" \
  test "$(GELOS_TEST_KILL_AFTER=10 GELOS_TEST_KILL_SIGNAL=INT status "$gelos" pipeline "$tmp/raw" -o "$p")" = 130
check "and says ingest was complete" grep -q "stopped by SIGINT during clean; complete in $p: ingest;" "$tmp/err"
check "no temporary file left" test -z "$(find "$p" -name '*.tmp-*' -o -name '.ingest-*')"
check "the pipeline's next run completes" test "$(status "$gelos" pipeline "$tmp/raw" -o "$p")" = 0

# A SIGTERM from outside, at a moment the process chose (stopped at its 3rd
# commit, then sent SIGTERM and continued): the same cleanup.
GELOS_TEST_KILL_AFTER=3 GELOS_TEST_KILL_SIGNAL=STOP "$gelos" clean "$c" > /dev/null 2> "$tmp/term.err" &
pid=$!
for _ in $(seq 600); do
  [ "$(ps -o state= -p $pid 2> /dev/null | tr -d ' ')" = T ] && break
  sleep 0.1
done
kill -TERM $pid; kill -CONT $pid; wait $pid; rc=$?
check "kill -TERM exits 143" test $rc = 143
check "with its line" grep -q "stopped by SIGTERM during clean" "$tmp/term.err"
check "and the lock is free again" test "$(status "$gelos" clean "$c")" = 0

echo "$((checks - fails)) of $checks checks passed"
[ $fails -eq 0 ]
