#!/usr/bin/env python3
"""The C3D storage-form copies of bench_c3d_enc.sh read by numpy, apart from
gelos's reader: every file's points decoded from the bytes (Intel, MIPS and
DEC; float and int16 times POINT:SCALE, the scale read from the header)
must equal the Intel float original's: the same floats for the float
forms, within half a scale step for the integer forms, and missing where
the original is.
usage: c3d_enc_check.py ORIGINAL_DIR FORM_DIR FORM [MAX_FILES]"""
import glob
import os
import sys

import numpy as np


def decode(raw, proc, integer):
    """(points [frames, points, 4] as float64, header scale)"""
    def words(b, dt):
        return np.frombuffer(b, dtype=dt)
    def floats(b):
        if proc == 86:
            return words(b, ">f4").astype(np.float64)
        if proc == 85:  # VAX F: 16-bit halves swapped, exponent 2 higher
            a = np.frombuffer(b, dtype=np.uint8).reshape(-1, 4)[:, [2, 3, 0, 1]]
            u = np.ascontiguousarray(a).view("<u4").ravel().astype(np.int64)
            u = np.where((u >> 23) & 0xFF, u - (2 << 23), 0).astype(np.uint32)
            return u.view("<f4").astype(np.float64)
        return words(b, "<f4").astype(np.float64)
    i16 = ">i2" if proc == 86 else "<i2"
    u16 = ">u2" if proc == 86 else "<u2"
    n_points, n_analog = words(raw[2:6], u16)
    first, last = words(raw[6:10], u16)
    data_start = int(words(raw[16:18], u16)[0])
    scale = floats(raw[12:16])[0]
    frames = int(last) - int(first) + 1
    per = 4 * int(n_points) + int(n_analog)
    size = 2 if integer else 4
    b = raw[(data_start - 1) * 512:(data_start - 1) * 512 + frames * per * size]
    v = words(b, i16).astype(np.float64) if integer else floats(b)
    pts = v.reshape(frames, per)[:, :4 * int(n_points)].reshape(frames, int(n_points), 4)
    if integer:
        pts = np.concatenate([pts[..., :3] * scale, pts[..., 3:]], axis=2)
    return pts, scale


orig_dir, form_dir, form = sys.argv[1:4]
limit = int(sys.argv[4]) if len(sys.argv) > 4 else 1 << 30
proc = {"intel": 84, "dec": 85, "mips": 86}[form.split("-")[0]]
integer = form.endswith("-int")
bad = n = 0
for path in sorted(glob.glob(os.path.join(form_dir, "*.c3d")))[:limit]:
    raw = open(path, "rb").read()
    pb = raw[0]
    if raw[(pb - 1) * 512 + 3] != proc:
        print("FAIL: %s: processor byte %d, expected %d" % (path, raw[(pb - 1) * 512 + 3], proc))
        bad += 1
        continue
    got, scale = decode(raw, proc, integer)
    want, _ = decode(open(os.path.join(orig_dir, os.path.basename(path)), "rb").read(), 84, False)
    miss_g, miss_w = got[..., 3] < 0, want[..., 3] < 0
    err = np.abs(got[..., :3] - want[..., :3])[~miss_w]
    # half a step, and the float scale's own rounding (0.1 is 0.1000000015)
    tol = abs(scale) * 0.5 * (1 + 1e-3) if integer else 0.0
    if (miss_g != miss_w).any() or (err.size and err.max() > tol):
        if bad < 3:
            print("FAIL: %s: missing samples differ or error %g > %g" % (path, err.max(), tol))
        bad += 1
    n += 1
print("%s: %d files read by numpy, %s" % (form, n, "all equal to the Intel float original"
                                           + (" within half a step (%.3g mm)" % (abs(scale) / 2)
                                              if integer else "") if not bad else "%d differ" % bad))
sys.exit(1 if bad or not n else 0)
