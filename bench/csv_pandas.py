#!/usr/bin/python3
"""The peer of `bench_io csv DIR`: parse every Motive CSV in DIR with
pandas.read_csv and print the same checksum (lengths in mm, rotations and
qualities as written, empty cells counted)."""
import glob
import math
import os
import sys
import time

import pandas as pd


def main():
    files = sorted(glob.glob(os.path.join(sys.argv[1], "*.csv")))
    t0 = time.perf_counter()
    total, empty, nbytes = 0.0, 0, 0
    for path in files:
        nbytes += os.path.getsize(path)
        with open(path, encoding="utf-8-sig") as f:
            first = f.readline().rstrip("\r\n").split(",")
            header = dict(zip(first[0::2], first[1::2]))
            rows = [f.readline() for _ in range(6)]
        scale = {"Meters": 1000.0, "Centimeters": 10.0}.get(header.get("Length Units"), 1.0)
        # rows: blank, Type, Name, ID, quantity, Frame/Time axis
        quantity = rows[4].rstrip("\r\n").split(",")[2:]
        df = pd.read_csv(path, skiprows=7, header=None, dtype="float64", encoding="utf-8-sig")
        data = df.iloc[:, 2:].to_numpy()
        empty += int(pd.isna(data).sum())
        for j, q in enumerate(quantity):
            col = data[:, j]
            s = float(col[~pd.isna(col)].sum())
            total += s * (scale if q in ("Position", "Mean Marker Error") else 1.0)
    t = time.perf_counter() - t0
    print("pandas files=%d bytes=%d seconds=%.4f MBps=%.1f sum=%.10e empty=%d"
          % (len(files), nbytes, t, nbytes / 1e6 / t, total, empty))


if __name__ == "__main__":
    main()
