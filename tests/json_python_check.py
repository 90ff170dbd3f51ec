#!/usr/bin/env python3
"""gelos's JSON reader against Python's json module.

  json_python_check.py JSON_ECHO TMPDIR [--seed N] [--count N]

Random documents (nested objects and arrays, unicode from every UTF-8
length, every escape, surrogate pairs, numbers of every form, random
whitespace, a BOM now and then) are written to TMPDIR, some by a serializer
of this script that varies escapes and layout, some by json.dumps. JSON_ECHO
(tests/json_echo.c) reads each with gelos and prints it back compact; for
every document json.loads of gelos's output must equal json.loads of the
input, members in order.

Then invalid documents, a fixed list and random mutations of the valid ones:
gelos must reject exactly those that Python rejects, once Python is made
as strict as RFC 8259 and gelos are. Python's json accepts NaN, Infinity
and -Infinity, duplicate keys (the last wins), lone surrogate escapes,
numbers beyond the range of a double (read as inf) and any depth; gelos
refuses all of these, and keys holding U+0000, by design. Each of these is
also checked on its own: Python accepts it, gelos rejects it.

Exit 0 pass, 1 fail, 77 skipped (Debian's /usr/bin/python3 absent).
"""
import json
import math
import os
import random
import re
import subprocess
import sys

DEBIAN_PYTHON = "/usr/bin/python3"
MAX_DEPTH = 31  # GELOS_JSON_MAX_DEPTH - 1
BOM = b"\xef\xbb\xbf"


def need_debian_python():
    if not os.path.exists(DEBIAN_PYTHON):
        print("skipped: %s not found (Debian: apt-get install python3)" % DEBIAN_PYTHON)
        sys.exit(77)
    if os.path.realpath(sys.executable) != os.path.realpath(DEBIAN_PYTHON) \
            and not os.environ.get("GELOS_JSON_REEXEC"):
        os.environ["GELOS_JSON_REEXEC"] = "1"
        os.execv(DEBIAN_PYTHON, [DEBIAN_PYTHON] + sys.argv)


# ---- random values ---------------------------------------------------------

class Num:
    """A number kept as the text it is written with."""

    def __init__(self, text):
        self.text = text


def rand_char(rng, key):
    r = rng.random()
    if r < 0.35:
        return chr(rng.randrange(0x20, 0x7F))
    if r < 0.45:
        c = chr(rng.randrange(0, 0x20))
        return "\x01" if key and c == "\0" else c
    if r < 0.55:
        return rng.choice('"\\/\x7f')
    if r < 0.65:
        return chr(rng.randrange(0x80, 0x800))
    if r < 0.80:
        cp = rng.choice([rng.randrange(0x800, 0xD800), rng.randrange(0xE000, 0x10000)])
        return chr(cp) if not 0xD800 <= cp <= 0xDFFF else "x"
    if r < 0.85:
        return rng.choice(["\u2028", "\u2029", "\ufeff", "\ufffd", "\uffff", "\ud7ff", "\ue000"])
    return chr(rng.randrange(0x10000, 0x110000))


def rand_string(rng, key=False):
    return "".join(rand_char(rng, key) for _ in range(rng.choice([0, 1, 2, 5, 8, 20])))


def digits(rng, n, first_nonzero=False):
    s = "".join(rng.choice("0123456789") for _ in range(n))
    if first_nonzero and s:
        s = rng.choice("123456789") + s[1:]
    return s


def rand_number(rng):
    while True:
        r = rng.random()
        if r < 0.1:
            text = rng.choice(["0", "-0", "0.0", "-0.0", "0e0", "0E-0", "1", "-1",
                               "1.7976931348623157e308", "-1.7976931348623157E+308",
                               "2.2250738585072014e-308", "4.9e-324", "5e-324", "1e-400",
                               "-1e-400", "9007199254740993", "18446744073709551616",
                               "123456789012345678901234567890", "0.1", "1e308", "1E+308"])
        elif r < 0.3:
            text = str(rng.randrange(-10 ** rng.randrange(1, 30), 10 ** rng.randrange(1, 30)))
        elif r < 0.5:
            text = repr(rng.uniform(-1e6, 1e6) * 10 ** rng.randrange(-300, 300))
            if "inf" in text or "nan" in text:
                continue
        else:
            text = rng.choice(["", "-"])
            text += "0" if rng.random() < 0.2 else digits(rng, rng.randrange(1, 25), True)
            if rng.random() < 0.5:
                text += "." + digits(rng, rng.randrange(1, 25))
            if rng.random() < 0.5:
                text += rng.choice("eE") + rng.choice(["", "+", "-"]) + \
                    str(rng.randrange(0, 330))
        if math.isfinite(float(text)):
            return Num(text)


def rand_value(rng, depth):
    r = rng.random()
    if depth < 6 and (r < 0.3 or (depth == 0 and r < 0.85)):
        if rng.random() < 0.5:
            return [rand_value(rng, depth + 1) for _ in range(rng.choice([0, 1, 2, 3, 6]))]
        pairs, seen = [], set()
        for _ in range(rng.choice([0, 1, 2, 3, 5, 12])):
            k = rand_string(rng, key=True)
            if k not in seen:
                seen.add(k)
                pairs.append((k, rand_value(rng, depth + 1)))
        return dict(pairs)
    if r < 0.55:
        return rand_string(rng)
    if r < 0.85:
        return rand_number(rng)
    return rng.choice([True, False, None])


# ---- writing them ------------------------------------------------------------

SHORT = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\f": "\\f", "\n": "\\n", "\r": "\\r",
         "\t": "\\t"}


def u_escape(rng, cp):
    h = "%04x" % cp
    return "\\u" + (h.upper() if rng.random() < 0.5 else h)


def write_string(rng, s):
    out = ['"']
    for c in s:
        cp = ord(c)
        if c in SHORT and (cp >= 0x20 or rng.random() < 0.7):
            out.append(SHORT[c] if c in '"\\' or rng.random() < 0.7 else u_escape(rng, cp))
        elif cp < 0x20:
            out.append(u_escape(rng, cp))
        elif c == "/" and rng.random() < 0.5:
            out.append("\\/")
        elif rng.random() < 0.25:
            if cp >= 0x10000:
                cp -= 0x10000
                out.append(u_escape(rng, 0xD800 + (cp >> 10)) + u_escape(rng, 0xDC00 + (cp & 0x3FF)))
            else:
                out.append(u_escape(rng, cp))
        else:
            out.append(c)
    out.append('"')
    return "".join(out)


def ws(rng):
    return rng.choice(["", "", "", " ", "\n", "\t", "\r\n", "  ", " \n  "])


def write_value(rng, v):
    if isinstance(v, Num):
        return v.text
    if v is True:
        return "true"
    if v is False:
        return "false"
    if v is None:
        return "null"
    if isinstance(v, str):
        return write_string(rng, v)
    if isinstance(v, list):
        return "[" + ws(rng) + ("," + ws(rng)).join(
            write_value(rng, x) + ws(rng) for x in v) + "]"
    return "{" + ws(rng) + ("," + ws(rng)).join(
        write_string(rng, k) + ws(rng) + ":" + ws(rng) + write_value(rng, x) + ws(rng)
        for k, x in v.items()) + "}"


def to_python(v):
    """The value with numbers as Python numbers, for json.dumps."""
    if isinstance(v, Num):
        f = float(v.text)
        return int(v.text) if re.fullmatch(r"-?\d+", v.text) and abs(f) < 1e300 else f
    if isinstance(v, list):
        return [to_python(x) for x in v]
    if isinstance(v, dict):
        return {k: to_python(x) for k, x in v.items()}
    return v


def make_document(rng, i):
    v = rand_value(rng, 0)
    if i % 4 == 3:
        text = json.dumps(to_python(v), ensure_ascii=rng.random() < 0.5,
                          indent=rng.choice([None, 0, 2, "\t"]),
                          separators=rng.choice([None, (",", ":"), (" , ", " : ")]))
    else:
        text = ws(rng) + write_value(rng, v) + ws(rng)
    data = text.encode("utf-8")
    return BOM + data if rng.random() < 0.05 else data


# ---- what Python says ---------------------------------------------------------

class Strict(ValueError):
    pass


def strict_pairs(pairs):
    keys = [k for k, _ in pairs]
    if len(set(keys)) != len(keys):
        raise Strict("duplicate key")
    if any("\0" in k for k in keys):
        raise Strict("U+0000 in a key")
    return pairs


def strict_constant(name):
    raise Strict(name)


def strict_number(text):
    if not math.isfinite(float(text)):
        raise Strict("out of range")
    return text


def check_strings_and_depth(v):
    """Lone surrogates (not UTF-8) and nesting beyond MAX_DEPTH."""
    todo = [(v, 0)]
    while todo:
        x, depth = todo.pop()
        if isinstance(x, list):
            if depth + 1 > MAX_DEPTH:
                raise Strict("too deep")
            for item in x:
                if isinstance(item, tuple):  # a member of an object
                    item[0].encode("utf-8")
                    todo.append((item[1], depth + 1))
                else:
                    todo.append((item, depth + 1))
        elif isinstance(x, str):
            x.encode("utf-8")


REJECTED = object()


def python_loads(data, strict):
    """The document as pairs and lists, or REJECTED."""
    if data.startswith(BOM):
        data = data[len(BOM):]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        return REJECTED
    try:
        if not strict:
            return json.loads(text, object_pairs_hook=list)
        # objects become lists of pairs (tuples) so that the walk below
        # tells them from arrays
        v = json.loads(text, object_pairs_hook=strict_pairs, parse_constant=strict_constant,
                       parse_float=strict_number, parse_int=strict_number)
        check_strings_and_depth(v)
        return json.loads(text, object_pairs_hook=list)
    except (ValueError, UnicodeEncodeError, RecursionError):
        return REJECTED


# ---- invalid documents -----------------------------------------------------------

INVALID = [
    b"", b" ", b"\n", b"[1,]", b'{"a":1,}', b'{"a" 1}', b'{"a":}', b"{1:2}", b"'a'", b"01",
    b"-01", b"1.", b"1.e5", b".5", b"+1", b"1e", b"1e+", b"-", b"[-]", b"0x10", b"[1 2]",
    b"[1]]", b"[[1]", b"{", b"[", b'{"a"', b'"abc', b'"\x01"', b'"a\nb"', b'"\\x"', b'"\\u12"',
    b'"\\u12G4"', b'"\\', b"tru", b"nul", b"True", b"FALSE", b"// c\n1", b"/*x*/1", b"1 2",
    b"{} {}", b'{"a":1}{', b"\xef\xbb\xbf\xef\xbb\xbf1", b"\xef\xbb", b'"\xc0\xaf"',
    b'"\xe0\x80\xaf"', b'"\xed\xa0\x80"', b'"\xf4\x90\x80\x80"', b'"\xff"', b'"\x80"',
    b'"ab\xe2\x82"', b"[\x0c]", b"[1,\x0b2]", b"\x00", b"1\x00", b"[1,,2]", b"[,1]",
    b'{"a":1,,"b":2}', b'{"a"::1}', b'{,"a":1}', b"undefined", b"[undefined]", b"nan",
    b"inf", b"-inf", b"1_000", b"0.1.2", b"--1", b"1e5e5", b"\xe2\x80\xa8[]x",
    b'["a"\x00]', b"\xfe\xff\x00[\x00]",
]

# Python accepts these; gelos refuses them on purpose
GELOS_ONLY = [
    b"NaN", b"[Infinity]", b"-Infinity", b'{"a":1,"a":2}', b'{"a":{"b":1,"b":1}}',
    b'{"\\u0061":1,"a":2}', b'"\\ud800"', b'"\\udc00x"', b'["\\ud83d\\u0041"]', b'"\\uDFFF\\uD800"',
    b"1e400", b"[-1E+999]", b"1" + b"0" * 309, b'{"k\\u0000":1}', b"[" * 32 + b"]" * 32,
    b'{"a":' * 32 + b"1" + b"}" * 32,
]

INTERESTING = b'"\\,:[]{} \t\n0-+.eEux/\x00\x1f\x7f\x80\xbf\xc3\xed\xf0\xf4\xff'


def mutate(rng, data):
    b = bytearray(data)
    for _ in range(rng.randrange(1, 4)):
        op = rng.randrange(5)
        at = rng.randrange(len(b) + 1)
        if op == 0 and b:
            del b[min(at, len(b) - 1)]
        elif op == 1:
            b[at:at] = bytes([rng.choice(INTERESTING)])
        elif op == 2 and b:
            b[min(at, len(b) - 1)] = rng.choice(INTERESTING)
        elif op == 3:
            n = rng.randrange(1, 8)
            b[at:at] = b[at:at + n]
        else:
            del b[at:]
    return bytes(b)


# ---- running gelos ----------------------------------------------------------------

def gelos_read(echo, tmp, docs):
    """[(status, text)] for each document: ('ok', compact) or ('error', diag)."""
    paths = []
    os.makedirs(tmp, exist_ok=True)
    for name in os.listdir(tmp):
        if name.startswith("doc_"):
            os.remove(os.path.join(tmp, name))
    for i, data in enumerate(docs):
        p = os.path.join(tmp, "doc_%04d.json" % i)
        with open(p, "wb") as f:
            f.write(data)
        paths.append(p)
    r = subprocess.run([echo] + paths, capture_output=True)
    if r.returncode != 0:
        sys.stderr.write(r.stderr.decode("utf-8", "replace"))
        raise SystemExit("json_echo exited with %d" % r.returncode)
    lines = r.stdout.split(b"\n")
    if lines and lines[-1] == b"":
        lines.pop()
    if len(lines) != len(docs):
        raise SystemExit("json_echo printed %d lines for %d documents" % (len(lines), len(docs)))
    out = []
    for line in lines:
        status, _, text = line.partition(b"\t")
        out.append((status.decode("ascii", "replace"), text))
    return out


def show(data):
    s = repr(data)
    return s if len(s) < 200 else s[:200] + "..."


def main():
    need_debian_python()
    args = sys.argv[1:]
    seed, count = 20240611, 400
    if "--seed" in args:
        i = args.index("--seed")
        seed = int(args[i + 1])
        del args[i:i + 2]
    if "--count" in args:
        i = args.index("--count")
        count = int(args[i + 1])
        del args[i:i + 2]
    if len(args) != 2:
        print(__doc__)
        return 2
    echo, tmp = args
    tmp = os.path.join(tmp, "json_python")
    rng = random.Random(seed)
    failures = 0
    where = re.compile(rb"^.+:\d+:\d+: ")

    # 1. valid documents: the same values back, members in order
    valid = [make_document(rng, i) for i in range(count)]
    results = gelos_read(echo, os.path.join(tmp, "valid"), valid)
    compared = 0
    for data, (status, text) in zip(valid, results):
        want = python_loads(data, strict=True)
        if want is REJECTED:
            failures += 1
            print("FAIL: the generator made a document Python rejects: %s" % show(data))
            continue
        if status != "ok":
            failures += 1
            print("FAIL: gelos %s %s: %s" % (status, show(data), text.decode("utf-8", "replace")))
            continue
        try:
            got = json.loads(text.decode("utf-8"), object_pairs_hook=list)
        except ValueError as e:
            failures += 1
            print("FAIL: gelos wrote what Python cannot read (%s): %s" % (e, show(text)))
            continue
        if got != want:
            failures += 1
            print("FAIL: values differ for %s\n  gelos wrote %s" % (show(data), show(text)))
            continue
        compared += 1
    print("valid documents: %d generated, %d read back equal by Python" % (len(valid), compared))

    # 2. gelos rejects what a strict Python rejects, and reads what it reads
    mutated = [mutate(rng, valid[rng.randrange(len(valid))]) for _ in range(count)]
    docs = INVALID + mutated
    results = gelos_read(echo, os.path.join(tmp, "invalid"), docs)
    n_rejected = n_accepted = 0
    for data, (status, text) in zip(docs, results):
        want = python_loads(data, strict=True)
        if want is REJECTED:
            if status != "error":
                failures += 1
                print("FAIL: Python rejects, gelos accepts: %s" % show(data))
            elif not where.match(text):
                failures += 1
                print("FAIL: diagnostic without path:line:column: %s" % show(text))
            else:
                n_rejected += 1
            continue
        if status != "ok":
            failures += 1
            print("FAIL: Python accepts, gelos %s: %s: %s"
                  % (status, show(data), text.decode("utf-8", "replace")))
        elif json.loads(text.decode("utf-8"), object_pairs_hook=list) != want:
            failures += 1
            print("FAIL: values differ for %s\n  gelos wrote %s" % (show(data), show(text)))
        else:
            n_accepted += 1
    print("invalid and mutated documents: %d (%d fixed), %d rejected by both, %d read equal "
          "by both" % (len(docs), len(INVALID), n_rejected, n_accepted))

    # 3. what only gelos refuses
    results = gelos_read(echo, os.path.join(tmp, "gelos_only"), GELOS_ONLY)
    n_only = 0
    for data, (status, text) in zip(GELOS_ONLY, results):
        if python_loads(data, strict=False) is REJECTED:
            failures += 1
            print("FAIL: Python was expected to accept %s" % show(data))
        elif python_loads(data, strict=True) is not REJECTED:
            failures += 1
            print("FAIL: the strict Python was expected to reject %s" % show(data))
        elif status != "error" or not where.match(text):
            failures += 1
            print("FAIL: gelos was expected to reject %s, gave %s %s"
                  % (show(data), status, show(text)))
        else:
            n_only += 1
    print("accepted by Python, refused by gelos by design: %d of %d" % (n_only, len(GELOS_ONLY)))

    total = len(valid) + len(docs) + len(GELOS_ONLY)
    print("json_python_check: %d documents, %d failures" % (total, failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
