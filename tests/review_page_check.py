#!/usr/bin/env python3
"""The review page in a real browser: headless Chromium opens
CORPUS/review/index.html from the file system, and over the DevTools
protocol (a websocket, spoken here with the standard library alone) the
test asks the page whether every picture decoded and every <video> reached
a playable state (readyState >= 2, HAVE_CURRENT_DATA), then saves a
screenshot beside the page (review/page.png).

usage: review_page_check.py CHROMIUM CORPUS/review/index.html [N_VIDEOS]
exit 0 pass, 1 fail, 77 when Chromium is missing."""
import base64
import json
import os
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.request


def ws_connect(url):
    assert url.startswith("ws://")
    hostport, path = url[5:].split("/", 1)
    host, port = hostport.split(":")
    s = socket.create_connection((host, int(port)), timeout=30)
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall(("GET /%s HTTP/1.1\r\nHost: %s\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
               "Sec-WebSocket-Key: %s\r\nSec-WebSocket-Version: 13\r\n\r\n"
               % (path, hostport, key)).encode())
    head = b""
    while b"\r\n\r\n" not in head:
        chunk = s.recv(1)
        if not chunk:
            raise RuntimeError("the browser closed the websocket handshake")
        head += chunk
    if b" 101 " not in head.split(b"\r\n", 1)[0]:
        raise RuntimeError("websocket refused: %r" % head[:80])
    return s


def ws_send(s, text):
    data = text.encode()
    mask = os.urandom(4)
    n = len(data)
    if n < 126:
        hdr = struct.pack("!BB", 0x81, 0x80 | n)
    elif n < 65536:
        hdr = struct.pack("!BBH", 0x81, 0x80 | 126, n)
    else:
        hdr = struct.pack("!BBQ", 0x81, 0x80 | 127, n)
    s.sendall(hdr + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))


def recv_exact(s, n):
    out = b""
    while len(out) < n:
        chunk = s.recv(n - len(out))
        if not chunk:
            raise RuntimeError("the browser closed the websocket")
        out += chunk
    return out


def ws_recv(s):
    msg = b""
    while True:
        b0, b1 = recv_exact(s, 2)
        n = b1 & 0x7F
        if n == 126:
            n = struct.unpack("!H", recv_exact(s, 2))[0]
        elif n == 127:
            n = struct.unpack("!Q", recv_exact(s, 8))[0]
        payload = recv_exact(s, n)
        if (b0 & 0x0F) in (1, 0):
            msg += payload
            if b0 & 0x80:
                return msg.decode()


class Cdp:
    def __init__(self, url):
        self.s = ws_connect(url)
        self.next_id = 0

    def call(self, method, **params):
        self.next_id += 1
        ws_send(self.s, json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            m = json.loads(ws_recv(self.s))
            if m.get("id") == self.next_id:
                if "error" in m:
                    raise RuntimeError("%s: %s" % (method, m["error"]))
                return m["result"]


# Runs in the page: waits (up to 20 s) for every picture and video.
PROBE = r"""
new Promise(resolve => {
  const t0 = Date.now();
  const look = () => {
    const imgs = [...document.images].map(i => ({src: i.getAttribute('src'),
      complete: i.complete, width: i.naturalWidth}));
    const vids = [...document.querySelectorAll('video')].map(v => ({src: v.getAttribute('src'),
      readyState: v.readyState, width: v.videoWidth, height: v.videoHeight,
      duration: v.duration, error: v.error ? v.error.code : 0}));
    const ready = imgs.every(i => i.complete && i.width > 0) &&
                  vids.every(v => v.readyState >= 2 || v.error);
    if (ready || Date.now() - t0 > 20000) resolve(JSON.stringify({imgs, vids}));
    else setTimeout(look, 200);
  };
  look();
})
"""


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    chromium, page = sys.argv[1], os.path.abspath(sys.argv[2])
    want_videos = int(sys.argv[3]) if len(sys.argv) > 3 else None
    if not shutil.which(chromium):
        print("review_page_check: no %s (Debian chromium): skipped" % chromium)
        return 77
    profile = tempfile.mkdtemp(prefix="gelos-chromium-")
    args = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
            "--no-first-run", "--disable-background-networking", "--disable-component-update",
            "--disable-sync", "--user-data-dir=" + profile, "--remote-debugging-port=0",
            "--window-size=1600,1200", "--mute-audio", "about:blank"]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        port_file = os.path.join(profile, "DevToolsActivePort")
        t0 = time.time()
        while not os.path.exists(port_file) or os.path.getsize(port_file) == 0:
            if proc.poll() is not None or time.time() - t0 > 30:
                print("review_page_check: Chromium did not open its DevTools port")
                return 1
            time.sleep(0.1)
        port = open(port_file).read().split()[0]
        targets = json.load(urllib.request.urlopen("http://127.0.0.1:%s/json/list" % port))
        tab = next(t for t in targets if t.get("type") == "page")
        cdp = Cdp(tab["webSocketDebuggerUrl"])
        cdp.call("Page.enable")
        cdp.call("Page.navigate", url="file://" + page)
        # Page.navigate answers before the new document replaces about:blank:
        # wait until the page itself has loaded, or the probe would look at
        # the empty document.
        t0 = time.time()
        while True:
            try:
                r = cdp.call("Runtime.evaluate", returnByValue=True,
                             expression="location.protocol + ' ' + document.readyState")
                if r["result"].get("value") == "file: complete":
                    break
            except RuntimeError:
                pass  # the context went away with the navigation
            if time.time() - t0 > 30:
                print("review_page_check: the page did not load within 30 s")
                return 1
            time.sleep(0.1)
        res = cdp.call("Runtime.evaluate", expression=PROBE, awaitPromise=True,
                       returnByValue=True, timeout=30000)
        state = json.loads(res["result"]["value"])
        shot = cdp.call("Page.captureScreenshot", format="png")
        with open(os.path.join(os.path.dirname(page), "page.png"), "wb") as f:
            f.write(base64.b64decode(shot["data"]))
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
        shutil.rmtree(profile, ignore_errors=True)
    bad = 0
    for i in state["imgs"]:
        ok = i["complete"] and i["width"] > 0
        bad += not ok
        print("  picture %-24s %s (%d px wide)" % (i["src"], "shown" if ok else "NOT SHOWN",
                                                   i["width"]))
    for v in state["vids"]:
        ok = v["readyState"] >= 2 and not v["error"]
        bad += not ok
        print("  video   %-24s readyState %d, %d x %d, %.2f s%s" % (
            v["src"], v["readyState"], v["width"], v["height"], v["duration"] or 0,
            "" if ok else "  NOT PLAYABLE (error %d)" % v["error"]))
    if want_videos is not None and len(state["vids"]) != want_videos:
        print("review_page_check: %d videos in the page, expected %d"
              % (len(state["vids"]), want_videos))
        bad += 1
    if not state["imgs"]:
        print("review_page_check: no picture in the page")
        bad += 1
    print("review_page_check: %d pictures and %d videos, %d problems"
          % (len(state["imgs"]), len(state["vids"]), bad))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
