#!/usr/bin/env python3
"""Functions over 100 lines, found in the library and CLI sources.

A function longer than a screenful hides its stages; STYLE habit 11 asks
for named stages with intermediate results one can inspect. No function
of the library or the CLI (the folders of SOURCE_FOLDERS, .c, .cc and .cpp
files) is over LIMIT lines, and this check fails, naming each, when one
is.

A function is a line starting with '{' at column 0 (the house style puts
a function's brace there and nothing else) up to its matching '}', braces
in comments and literals not counted; its name is the first identifier
before '(' on the nearest line above that has one. A brace after a line
"namespace [NAME]" opens no function: the functions inside it are counted.
Usage: function_length_check.py SOURCE_DIR [--list]   (--list: every function
over 60 lines too, longest first, as the next to look at)"""
import os
import re
import sys

LIMIT = 100

SOURCE_FOLDERS = ("core", "numeric", "io", "corpus", "ingest", "clean", "segment", "annotate",
                  "hmm", "render", "serve", "samples", "cli")


def code_only(text):
    """text with comments, string and character literals blanked (newlines
    kept), so braces inside them ('{', "}") are not counted."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n)
            out.append(c + re.sub(r"[^\n]", " ", text[i + 1:j - 1]) + c)
            i = j
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(path):
    """(length in lines, first line, name) of each function of path."""
    with open(path, encoding="utf-8", errors="replace") as f:
        lines = code_only(f.read()).split("\n")
    out = []
    i = 1
    while i < len(lines):
        if lines[i].startswith("{") and re.match(r"namespace\b", lines[i - 1].strip()):
            pass
        elif lines[i].startswith("{"):
            j = i - 1
            while j > 0 and "(" not in lines[j]:
                j -= 1
            names = re.findall(r"(\w+)\s*\(", lines[j])
            name = names[0] if names else "?"
            depth, k = 0, i
            while k < len(lines):
                depth += lines[k].count("{") - lines[k].count("}")
                if depth == 0:
                    break
                k += 1
            out.append((k - i + 1, i + 1, name))
            i = k
        i += 1
    return out


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    root = sys.argv[1]
    listing = "--list" in sys.argv[2:]
    bad, near, n_files = [], [], 0
    for folder in SOURCE_FOLDERS:
        d = os.path.join(root, folder)
        if not os.path.isdir(d):
            print(f"function_length_check: {d}: no such folder")
            return 1
        for name in sorted(os.listdir(d)):
            if not name.endswith((".c", ".cc", ".cpp")):
                continue
            n_files += 1
            rel = folder + "/" + name
            for length, line, fn in functions(os.path.join(d, name)):
                if length > LIMIT:
                    bad.append((length, rel, line, fn))
                elif length > 60:
                    near.append((length, rel, line, fn))
    for length, rel, line, fn in sorted(bad, reverse=True):
        print(f"{rel}:{line}: {fn} is {length} lines (over {LIMIT})")
    if listing:
        for length, rel, line, fn in sorted(near, reverse=True):
            print(f"  near: {rel}:{line}: {fn} {length} lines")
    print(f"function_length_check: {len(bad)} functions over {LIMIT} lines in {n_files} files")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
