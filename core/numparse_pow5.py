#!/usr/bin/python3
# The table pow5 of core/numparse.c: python3 core/numparse_pow5.py
# 5^q for q in [-342, 308] as T * 2^e, T a 128-bit integer in [2^127, 2^128):
# truncated for q >= 0 (exact while 5^q < 2^128), rounded up for q < 0.
lines = []
for q in range(-342, 309):
    if q >= 0:
        v = 5 ** q
        b = v.bit_length()
        if b >= 128:
            T = v >> (b - 128); e = b - 128
        else:
            T = v << (128 - b); e = b - 128
    else:
        d = 5 ** (-q)
        s = 127 + d.bit_length()
        if (1 << s) // d < (1 << 127):
            s += 1
        T = -(-(1 << s) // d); e = -s
        assert (1 << s) // d >= (1 << 127)
    assert (1 << 127) <= T < (1 << 128), q
    lines.append("    {0x%016xu, 0x%016xu, %d}," % (T >> 64, T & ((1 << 64) - 1), e))
print("\n".join(lines))
