#!/usr/bin/env python3
"""The C3D writer's points against numpy: for every NAME.c3d of DIR (written
by c3d_write_bits) and its NAME.f64 (the take's xyz doubles, then its mask
bytes), the data section's points must be, bit for bit, numpy's float32 of
each coordinate with a residual word of 0 where the mask is set and all
three coordinates are finite, and (0, 0, 0, -1) elsewhere.
usage: c3d_write_numpy.py DIR   (exit 77 without numpy)"""
import glob
import os
import struct
import sys

try:
    import numpy as np
except ImportError:
    print("numpy is not installed (Debian python3-numpy): skipped")
    sys.exit(77)

files = sorted(glob.glob(os.path.join(sys.argv[1], "*.c3d")))
if not files:
    print("no files in", sys.argv[1])
    sys.exit(1)
bad = 0
for path in files:
    raw = open(path, "rb").read()
    n_points, n_analog = struct.unpack_from("<HH", raw, 2)
    scale, data_start = struct.unpack_from("<fH", raw, 12)
    side = np.fromfile(path[:-4] + ".f64", dtype=np.uint8)
    n = side.size // 25
    xyz = side[: 24 * n].view("<f8").reshape(-1, n_points, 3)
    mask = side[24 * n :].reshape(-1, n_points)
    frames = xyz.shape[0]
    per = 4 * n_points + n_analog
    data = np.frombuffer(raw, dtype="<f4", count=frames * per, offset=(data_start - 1) * 512)
    got = data.reshape(frames, per)[:, : 4 * n_points].reshape(frames, n_points, 4)
    with np.errstate(over="ignore", invalid="ignore"):
        want = np.zeros((frames, n_points, 4), dtype=np.float32)
        want[..., :3] = xyz.astype(np.float32)
        ok = (mask != 0) & np.isfinite(xyz).all(axis=2)
    want[~ok] = np.array([0, 0, 0, -1], dtype=np.float32)
    diff = got.view(np.uint32) != want.view(np.uint32)
    if scale >= 0 or diff.any():
        bad += 1
        f, m, k = np.argwhere(diff)[0] if diff.any() else (0, 0, 0)
        print("FAIL: %s: frame %d point %d lane %d: %r, numpy %r (scale %g)"
              % (os.path.basename(path), f, m, k, got[f, m, k], want[f, m, k], scale))
    else:
        print("ok: %s: %d frames x %d points, %d written, %d missing"
              % (os.path.basename(path), frames, n_points, ok.sum(), (~ok).sum()))
sys.exit(1 if bad else 0)
