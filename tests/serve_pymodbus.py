#!/usr/bin/env python3
"""gelos serve against a Modbus client gelos did not write: Debian's pymodbus.

Usage: serve_pymodbus.py GELOS CORPUS

Starts `gelos serve CORPUS --port 0` (the port read from its output), then:
a laugh triggered over the control registers shows its first non-neutral
frame within 50 ms; 2 s of reading (20 Hz polls of the ring) see the frame
counter advance 200 +- 2 with no frame lost, and the p99 of the server's
publish-time jitter (its timestamp register) under 2 ms; writes to read-only
addresses get exception 02, bad values 03, unknown functions 01, a read of
126 registers 03; 300 random bytes, a half-sent request and a client that
stops reading do not hurt the other clients; SIGTERM ends the server within
1 s with exit 0. Exit 77 (skipped) without pymodbus.
"""
import os
import random
import re
import signal
import socket
import struct
import subprocess
import sys
import time

try:
    from pymodbus.client import ModbusTcpClient
except ImportError:
    print("serve_pymodbus: skipped (Debian python3-pymodbus is not installed)")
    sys.exit(77)

IR_STATE, IR_ACK, IR_FRAME, IR_N_MARKERS, IR_VERSION = 0, 1, 2, 10, 15
IR_CURRENT, IR_RING, RING_LEN, RING_STRIDE, FRAME_REGS = 100, 1000, 32, 128, 122
FR_TIME, FR_FLAGS, FR_MARKERS = 2, 4, 15

failures = 0


def check(ok, what):
    global failures
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures += 1


def u32(r, i):
    return (r[i] << 16) | r[i + 1]


def start_server(gelos, corpus):
    p = subprocess.Popen([gelos, "serve", corpus, "--port", "0"], stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        line = p.stdout.readline()
        if not line:
            break
        print("server: " + line.rstrip())
        m = re.search(r"listening on ([0-9.]+):(\d+)$", line.strip())
        if m:
            return p, int(m.group(2))
    p.kill()
    sys.exit("serve_pymodbus: the server did not say which port it listens on")


def regs(client, addr, count):
    r = client.read_input_registers(addr, count, slave=1)
    if r.isError():
        raise RuntimeError(f"read of {count} input registers at {addr}: {r}")
    return r.registers


def exception_of(r):
    return getattr(r, "exception_code", None) if r.isError() else None


def raw_request(port, pdu, tid=7):
    """One Modbus TCP request from a plain socket; the reply's PDU, or None."""
    with socket.create_connection(("127.0.0.1", port), timeout=2) as s:
        s.sendall(struct.pack(">HHHB", tid, 0, len(pdu) + 1, 1) + pdu)
        head = s.recv(7)
        if len(head) < 7:
            return None
        n = struct.unpack(">H", head[4:6])[0] - 1
        body = b""
        while len(body) < n:
            b = s.recv(n - len(body))
            if not b:
                return None
            body += b
        return body


def main():
    gelos, corpus = sys.argv[1], sys.argv[2]
    server, port = start_server(gelos, corpus)
    a = ModbusTcpClient("127.0.0.1", port=port, timeout=2)
    b = ModbusTcpClient("127.0.0.1", port=port, timeout=2)
    check(a.connect() and b.connect(), f"two clients connect to 127.0.0.1:{port}")
    st = regs(a, 0, 16)
    check(st[IR_N_MARKERS] == 33 and st[IR_VERSION] == 1 and st[14] == 100,
          f"status block: {st[IR_N_MARKERS]} markers, map version {st[IR_VERSION]}, {st[14]} Hz")
    time.sleep(0.1)
    neutral = regs(a, IR_CURRENT, FRAME_REGS)
    check(neutral[FR_FLAGS] & 1 == 0 and st[IR_STATE] == 0, "neutral before any command")

    # Trigger: parameters and sequence number in one write (function 16).
    seed = 5
    t0 = time.monotonic()
    w = a.write_registers(0, [1, 1, 0, 0, 0, 0, 1, seed >> 16, seed & 0xFFFF], slave=1)
    check(not w.isError(), "laugh command written (registers 0-8, function 16)")
    latency = None
    while time.monotonic() - t0 < 1.0:
        f = regs(a, IR_CURRENT, FRAME_REGS)
        if f[FR_FLAGS] & 1 and f[FR_MARKERS:FR_MARKERS + 99] != neutral[FR_MARKERS:FR_MARKERS + 99]:
            latency = time.monotonic() - t0
            break
    check(latency is not None and latency < 0.050,
          f"first non-neutral frame {latency * 1000:.1f} ms after the write (< 50 ms)"
          if latency is not None else "no laugh frame within 1 s")
    st = regs(b, 0, 16)
    check(st[IR_ACK] == 1 and st[IR_STATE] == 1 and st[9] == 1,
          f"the other client sees command 1 acknowledged, state {st[IR_STATE]}, {st[9]} laugh")

    # 2 s of reading at 20 Hz from the ring: every frame, its publish time.
    stamps = {}
    t_a = time.monotonic()
    c_start = u32(regs(b, 0, 16), IR_FRAME)
    t_start = (t_a + time.monotonic()) / 2
    last = c_start - 1
    while True:
        c = u32(regs(b, 0, 16), IR_FRAME)
        for k in range(max(last + 1, c - RING_LEN + 2), c + 1):
            r = regs(b, IR_RING + RING_STRIDE * (k % RING_LEN), FRAME_REGS)
            if u32(r, 0) == k:
                stamps[k] = u32(r, FR_TIME)
        last = c
        left = t_start + 2.0 - time.monotonic()
        if left <= 0.05:
            break
        time.sleep(0.05)
    # the last read 2 s after the first (its midpoint)
    time.sleep(max(0.0, t_start + 2.0 - time.monotonic() - 0.0003))
    c_end = u32(regs(b, 0, 16), IR_FRAME)
    advance = c_end - c_start
    check(abs(advance - 200) <= 2, f"frame counter advanced {advance} in 2 s (200 +- 2)")
    want = list(range(c_start, last + 1))
    lost = [k for k in want if k not in stamps]
    check(not lost, f"{len(stamps)} frames read from the ring at 20 Hz, {len(lost)} lost")
    # Jitter: each publish time's distance from the 10 ms grid (the frame's
    # deadline), measured from the earliest one, so one late wake-up counts
    # once; the spread of the intervals is printed too.
    got = [k for k in want if k in stamps]
    if len(got) > 100:
        off = [stamps[k] - 10000 * (k - got[0]) for k in got]
        base = min(off)
        late = sorted(o - base for o in off)
        p99 = late[int(0.99 * (len(late) - 1))]
        iv = sorted(abs(stamps[k] - stamps[k - 1] - 10000) for k in got[1:] if k - 1 in stamps)
        check(p99 < 2000, f"publish-time jitter over {len(late)} frames: p99 {p99} us from the "
                          f"10 ms grid, median {late[len(late) // 2]} us, max {late[-1]} us "
                          f"(p99 < 2 ms); intervals 10 ms +- {iv[len(iv) // 2]} us median, "
                          f"p99 {iv[int(0.99 * (len(iv) - 1))]} us")
    else:
        check(False, "too few publish times measured")

    # Exceptions.
    check(exception_of(a.write_register(100, 1, slave=1)) == 2,
          "write at 100 (the current frame's address) -> exception 02")
    check(exception_of(a.write_registers(9, [1], slave=1)) == 2,
          "write past the control block (9) -> exception 02")
    check(exception_of(a.write_register(5000, 1, slave=1)) == 2, "write at 5000 -> exception 02")
    check(exception_of(a.write_register(4, 1000, slave=1)) == 3,
          "speed 10.00 (register 4 = 1000) -> exception 03")
    check(exception_of(a.read_input_registers(5000, 125, slave=1)) == 2,
          "read of input registers 5000-5124 -> exception 02")
    rsp = raw_request(port, struct.pack(">BHH", 4, 100, 126))
    check(rsp == bytes([0x84, 3]), f"read of 126 input registers -> exception 03 ({rsp!r})")
    rsp = raw_request(port, bytes([0x2B, 0x0E, 1, 0]))
    check(rsp == bytes([0xAB, 1]), f"function 43 -> exception 01 ({rsp!r})")
    rsp = raw_request(port, bytes([0x01, 0, 0, 0, 8]))
    check(rsp == bytes([0x81, 1]), f"read coils -> exception 01 ({rsp!r})")

    # Hostile clients while `a` keeps reading.
    rng = random.Random(300)
    g = socket.create_connection(("127.0.0.1", port))
    g.sendall(bytes(rng.getrandbits(8) for _ in range(300)))
    half = socket.create_connection(("127.0.0.1", port))
    half.sendall(struct.pack(">HHHB", 1, 0, 6, 1) + bytes([4, 0]))  # 3 bytes short
    mute = socket.create_connection(("127.0.0.1", port))
    mute.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    req = struct.pack(">HHHBBHH", 9, 0, 6, 1, 4, IR_CURRENT, 125)
    mute.setblocking(False)
    sent = 0
    worst = 0.0
    c0 = u32(regs(a, 0, 16), IR_FRAME)
    t_h = time.monotonic()
    while time.monotonic() - t_h < 1.0:
        try:
            sent += mute.send(req * 64)
        except (BlockingIOError, BrokenPipeError, ConnectionResetError):
            pass
        t1 = time.monotonic()
        regs(a, IR_CURRENT, FRAME_REGS)
        worst = max(worst, time.monotonic() - t1)
    c1 = u32(regs(a, 0, 16), IR_FRAME)
    check(worst < 0.1 and c1 - c0 >= 90,
          f"with 300 random bytes, a half-sent request and a client that sent {sent // len(req)} "
          f"requests without reading: the other client's slowest read {worst * 1000:.1f} ms, "
          f"{c1 - c0} frames in 1 s")
    g.settimeout(2)
    try:
        closed = g.recv(4096) == b""
    except (ConnectionResetError, socket.timeout):
        closed = True
    check(closed, "the random-bytes connection was closed by the server")
    for s in (g, half, mute):
        s.close()
    check(len(regs(b, IR_CURRENT, FRAME_REGS)) == FRAME_REGS, "the server still serves")

    a.close()
    b.close()
    t_term = time.monotonic()
    server.send_signal(signal.SIGTERM)
    try:
        rc = server.wait(timeout=5)
    except subprocess.TimeoutExpired:
        server.kill()
        rc = None
    took = time.monotonic() - t_term
    for line in server.stdout:
        print("server: " + line.rstrip())
    check(rc == 0 and took < 1.0, f"SIGTERM: exit {rc} after {took * 1000:.0f} ms (0 within 1 s)")
    print(f"serve_pymodbus: {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
