#!/usr/bin/env bash
# gelos serve against Debian's mbpoll, a Modbus master gelos did not write:
# one read of 125 input registers from the current frame gives 125 values
# whose frame counter and marker count agree with the status block; 126 are
# refused (mbpoll will not send more than the protocol's 125, and the
# server answers a hand-made request for 126 with exception 03, checked in
# serve_pymodbus); reads and writes outside the map get "Illegal data
# address"; SIGTERM ends the server within 1 s with exit 0.
# Usage: serve_mbpoll.sh GELOS CORPUS TMPDIR    (exit 77 without mbpoll)
set -u
gelos=$1; corpus=$2; tmp=$3/serve_mbpoll
command -v mbpoll > /dev/null || { echo "serve_mbpoll: skipped (Debian mbpoll is not installed)"; exit 77; }
rm -rf "$tmp"; mkdir -p "$tmp"
fail=0
check() { if [ "$1" = 0 ]; then echo "ok   $2"; else echo "FAIL $2"; fail=$((fail + 1)); fi; }

"$gelos" serve "$corpus" --port 0 > "$tmp/server.txt" 2>&1 &
pid=$!
port=
for _ in $(seq 1 600); do
  port=$(sed -n 's/^serve: listening on [0-9.]*:\([0-9]*\)$/\1/p' "$tmp/server.txt")
  [ -n "$port" ] && break
  kill -0 $pid 2> /dev/null || break
  sleep 0.1
done
if [ -z "$port" ]; then
  cat "$tmp/server.txt"; kill $pid 2> /dev/null; echo "serve_mbpoll: the server did not start"; exit 1
fi
mb() { mbpoll -m tcp -a 1 -p "$port" -0 -1 -t "$@" 127.0.0.1; }
# mbw REF VALUE: write one holding register
mbw() { mbpoll -m tcp -a 1 -p "$port" -0 -1 -t 4 -r "$1" 127.0.0.1 "$2"; }
# values only, one per line: "[100]: 	123" or "[104]: 	65438 (-98)"
vals() { sed -n 's/^\[\([0-9]*\)\]: *\t*\([0-9]*\).*/\1 \2/p'; }

mb 3 -r 100 -c 125 > "$tmp/read125.txt" 2>&1
rc=$?
n=$(vals < "$tmp/read125.txt" | wc -l)
check $(( rc != 0 || n != 125 )) "mbpoll reads 125 input registers at 100 in one request (exit $rc, $n values)"
mb 3 -r 0 -c 16 > "$tmp/status.txt" 2>&1
counter=$(vals < "$tmp/read125.txt" | awk '$1 == 100 {h = $2} $1 == 101 {print h * 65536 + $2}')
status_counter=$(vals < "$tmp/status.txt" | awk '$1 == 2 {h = $2} $1 == 3 {print h * 65536 + $2}')
markers=$(vals < "$tmp/status.txt" | awk '$1 == 10 {print $2}')
check $(( counter < 1 || status_counter < counter || markers != 33 )) \
  "frame $counter read, status block at frame $status_counter later, $markers markers"
tail_zero=$(vals < "$tmp/read125.txt" | awk '$1 >= 222 && $2 != 0' | wc -l)
check $(( tail_zero != 0 )) "the 3 registers past the frame record (222-224) read 0"

mb 3 -r 100 -c 126 > "$tmp/read126.txt" 2>&1
rc=$?
grep -q "out of range (126)" "$tmp/read126.txt"
check $(( rc == 0 || $? != 0 )) "mbpoll refuses a read of 126 registers (exit $rc: $(head -1 "$tmp/read126.txt"))"
mb 3 -r 5000 -c 125 > "$tmp/read5000.txt" 2>&1
grep -q "Illegal data address" "$tmp/read5000.txt"
check $? "read of input registers 5000-5124: $(grep -o 'Illegal data address' "$tmp/read5000.txt" | head -1)"
mbw 100 7 > "$tmp/write100.txt" 2>&1
grep -q "Illegal data address" "$tmp/write100.txt"
check $? "write at 100 (read-only frame): $(grep -o 'Illegal data address' "$tmp/write100.txt" | head -1)"
mbw 2 3 > "$tmp/write2.txt" 2>&1
grep -q "Written 1 references" "$tmp/write2.txt"
check $? "write of 3 oscillations to control register 2 accepted"
mb 4 -r 0 -c 9 > "$tmp/control.txt" 2>&1
osc=$(vals < "$tmp/control.txt" | awk '$1 == 2 {print $2}')
check $(( osc != 3 )) "control register 2 reads back $osc"

t0=$(date +%s%N)
kill -TERM $pid
wait $pid
rc=$?
ms=$(( ($(date +%s%N) - t0) / 1000000 ))
cat "$tmp/server.txt"
check $(( rc != 0 || ms >= 1000 )) "SIGTERM: exit $rc after $ms ms (0 within 1 s)"
echo "serve_mbpoll: $fail failed"
[ $fail = 0 ]
