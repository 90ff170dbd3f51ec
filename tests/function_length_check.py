#!/usr/bin/env python3
"""Functions over 100 lines, found in the library and CLI sources.

A function longer than a screenful hides its stages; STYLE habit 11 asks
for named stages with intermediate results one can inspect. The files in
CLEARED hold no such function, and this check fails when one appears in
them; in the other files the long functions are only listed, longest
first, as what is left to break up.

A function is a line starting with '{' at column 0 (the house style puts
a function's brace there and nothing else) up to its matching '}', braces
in comments and literals not counted; its name is the first identifier
before '(' on the nearest line above that has one. A brace after a line
"namespace [NAME]" opens no function: the functions inside it are counted.
Usage: function_length_check.py SOURCE_DIR [--list]"""
import os
import re
import sys

LIMIT = 100

# Files with no function over LIMIT lines: kept so.
CLEARED = """
core/afile.c core/alloc.c core/cleanup.c core/clocale.c core/diag.c core/figure.c core/lock.c
core/numparse.c core/rotation.c core/src.c core/status.c core/take.c core/text.c
numeric/linalg.c numeric/sym_eig.c io/capture_rows.c io/fullctx.c io/htk_label.c io/htk_param.c
io/hts_question.c io/json.c io/manifest.c io/neutral.c io/qtm_tsv.c io/textgrid.c io/tree.c
corpus/classes.c corpus/pca.c corpus/split.c clean/corpus.c segment/corpus.c annotate/corpus.c clean/donor.c clean/fill.c clean/model.c
clean/spline.c clean/take.c segment/labels.c segment/pictures.c annotate/export.c
annotate/review.c annotate/units.c hmm/blink.c hmm/blink_figure.c hmm/blink_file.c hmm/cluster.c
hmm/eval.c hmm/generate.c hmm/mlpg.c hmm/train.c render/cv_adapter.cc render/cv_host.c
render/cv_loader.c render/face.c render/faces.c render/figure.c render/plot.c render/video.c
serve/gen_source.c serve/take_source.c samples/audio.c samples/face_model.c cli/cli_guard.c
cli/cli_util.c cli/cmd_annotate.c cli/cmd_blinks.c cli/cmd_clean.c cli/cmd_demo.c
cli/cmd_export.c cli/cmd_import.c cli/cmd_info.c cli/cmd_ingest.c cli/cmd_review.c
cli/cmd_segment.c cli/cmd_synth.c cli/cmd_train.c cli/main.c cli/pipeline.c cli/render_take.c
cli/train_mpi.c
corpus/frames.c
segment/gmm.c
clean/artefacts.c
io/eaf.c io/htsvoice.c io/pca_model.c io/trc.c io/voice.c io/wav.c
io/columns.c
ingest/headpose.c ingest/ingest.c ingest/markerset.c
clean/ceres_adapter.cc annotate/import.c
samples/artefacts.c samples/sequence.c samples/synth.c samples/synth_write.c
hmm/hsmm.c hmm/laugh.c
hmm/blink_corpus.c hmm/train_corpus.c
segment/report.c render/ffmpeg.c render/mesh.c serve/serve.c
cli/cmd_eval.c cli/cmd_fill.c cli/cmd_generate.c cli/cmd_render.c cli/cmd_serve.c
io/c3d.c io/c3d_patch.c io/motive_csv.c io/motive_patch.c
""".split()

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
    missing = [c for c in CLEARED if not os.path.exists(os.path.join(root, c))]
    if missing:
        print("function_length_check: cleared files not found: " + " ".join(missing))
        return 1
    bad, rest = [], []
    for folder in SOURCE_FOLDERS:
        d = os.path.join(root, folder)
        if not os.path.isdir(d):
            continue
        for name in sorted(os.listdir(d)):
            if not name.endswith((".c", ".cc")):
                continue
            rel = folder + "/" + name
            for length, line, fn in functions(os.path.join(d, name)):
                if length > LIMIT:
                    (bad if rel in CLEARED else rest).append((length, rel, line, fn))
    for length, rel, line, fn in sorted(bad, reverse=True):
        print(f"{rel}:{line}: {fn} is {length} lines (over {LIMIT}) in a cleared file")
    if listing or bad:
        for length, rel, line, fn in sorted(rest, reverse=True):
            print(f"  left: {rel}:{line}: {fn} {length} lines")
    print(f"function_length_check: {len(bad)} long functions in the {len(CLEARED)} cleared files, "
          f"{len(rest)} left in the others")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
