#!/usr/bin/env bash
# Parameter generation: gelos generate --voice against libHTSEngine (API
# 1.10, hts_gen_peer: state then parameter sequence, no vocoder) on the same
# voices and labels, interleaved and repeated by hyperfine, outputs compared:
#  1. Debian's slt voice (festival + festvox-us-slt-hts) on labels festival
#     writes for a paragraph (45 mel-cepstra + MSD log F0, GV on);
#  2. the corpus's face voice on its own full-context labels, one after the
#     other, cut at 200,000 frames (2,000 s), label times imposed (-vp);
#  3. the whole laugh path on 200,000 frames: gelos generate MODELS (face +
#     head models, MLPG, inverse PCA, the neutral face, blinks, the head
#     carrying the face) writing C3D and Motive CSV: frames per second.
# Appends to bench/results/generate.txt.
# Usage: bench/bench_generate.sh BUILD_DIR CORPUS [RUNS]   (a Release build)
set -euo pipefail
build=${1:?usage: bench_generate.sh BUILD_DIR CORPUS [RUNS]}
corpus=${2:?usage: bench_generate.sh BUILD_DIR CORPUS [RUNS]}
runs=${3:-10}
here=$(cd "$(dirname "$0")" && pwd)
gelos=$build/cli/gelos
peer=$build/bench/hts_gen_peer
py=/usr/bin/python3
slt=/usr/share/festival/voices/us/cmu_us_slt_arctic_hts/hts/cmu_us_slt_arctic_hts.htsvoice
for t in hyperfine festival; do
  command -v $t > /dev/null || { echo "bench_generate: $t not installed"; exit 1; }
done
[ -x "$peer" ] || { echo "bench_generate: $peer not built (Debian libhtsengine-dev)"; exit 1; }
[ -r "$slt" ] || { echo "bench_generate: $slt not installed (Debian festvox-us-slt-hts)"; exit 1; }
[ -r "$corpus/models/face.htsvoice" ] || { echo "bench_generate: $corpus has no trained face voice"; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
out="$here/results/generate.txt"
mkdir -p "$here/results"
stamp="$(date -u +%Y-%m-%d) ($(nproc) cores)"

# ratio of the peer's mean time over gelos's, with the spread of both
ratio() { # json -> "gelos A s ± a, peer B s ± b: gelos R ± r x faster"
  "$py" - "$1" <<'PY'
import json, math, sys
r = json.load(open(sys.argv[1]))["results"]
p, g = r[0], r[1]
q = p["mean"] / g["mean"]
dq = q * math.sqrt((p["stddev"] / p["mean"]) ** 2 + (g["stddev"] / g["mean"]) ** 2)
print(f"gelos {g['mean']:.4f} s ± {g['stddev']:.4f}, libHTSEngine {p['mean']:.4f} s ± {p['stddev']:.4f} "
      f"({len(g['times'])} runs each, one hyperfine invocation, warm cache): gelos {q:.2f} ± {dq:.2f} x as fast")
PY
}
same() { # a b dims -> largest difference
  "$py" - "$1" "$2" <<'PY'
import sys
import numpy as np
a, b = (np.fromfile(f, dtype=np.float32).astype(float) for f in sys.argv[1:3])
if a.size != b.size:
    print(f"DIFFERENT LENGTHS {a.size} and {b.size}")
else:
    d = np.abs(a - b).max()
    print("identical" if d == 0 else f"largest difference {d:.2g}")
PY
}

# 1. slt
cat > slt.scm <<'SCM'
(voice_cmu_us_slt_arctic_hts)
(set! u (Utterance Text "He laughed and laughed until the tears ran down his face, and then he laughed some more, because nobody in the room could keep a straight face while the old dog tried, once again, to catch its own tail on the polished kitchen floor. The quick brown fox jumps over the lazy dog twice, and the children giggled at every single jump."))
(utt.synth u)
(hts_dump_feats u hts_feats_list "slt.lab")
SCM
festival -b slt.scm > festival.log 2>&1
"$peer" "$slt" slt.lab p
"$gelos" generate --voice "$slt" slt.lab --stream-out 0:g.0 --stream-out 1:g.1 2> /dev/null > g.txt
frames=$(sed -n 's/.* \([0-9]*\) frames (.*/\1/p' g.txt)
c0=$(same p.0 g.0); c1=$(same p.1 g.1)
hyperfine -N --warmup 3 --runs "$runs" --export-json slt.json \
  "$peer $slt slt.lab p" \
  "$gelos generate --voice $slt slt.lab --stream-out 0:g.0 --stream-out 1:g.1" > slt.hf 2>&1
line1="$stamp generate, slt voice, $(wc -l < slt.lab) labels, $frames frames: $(ratio slt.json); mel-cepstrum $c0, log F0 $c1"

# 2. the face voice on 200,000 frames of the corpus's labels
"$py" - "$corpus/hts/face/labels/full" face.lab <<'PY'
import glob, os, sys
end_at = 200000 * 100000  # 200,000 frames of 10 ms in 100 ns
out, t = [], 0
for f in sorted(glob.glob(os.path.join(sys.argv[1], "*.lab"))):
    for line in open(f):
        a, b, lab = line.split()
        a, b = int(a), int(b)
        if t + (b - a) >= end_at:
            out.append(f"{t} {end_at} {lab}")
            t = end_at
            break
        out.append(f"{t} {t + b - a} {lab}")
        t += b - a
    if t >= end_at:
        break
open(sys.argv[2], "w").write("\n".join(out) + "\n")
PY
fv=$corpus/models/face.htsvoice
"$peer" "$fv" face.lab fp -vp
"$gelos" generate --voice "$fv" face.lab --label-times --stream-out 0:fg.0 > fg.txt 2> /dev/null
frames=$(sed -n 's/.* \([0-9]*\) frames (.*/\1/p' fg.txt)
c0=$(same fp.0 fg.0)
hyperfine -N --warmup 2 --runs "$runs" --export-json face.json \
  "$peer $fv face.lab fp -vp" \
  "$gelos generate --voice $fv face.lab --label-times --stream-out 0:fg.0" > face.hf 2>&1
line2="$stamp generate, face voice of $corpus, $(wc -l < face.lab) labels, $frames frames (-vp): $(ratio face.json); face PCs $c0"

# 3. the whole laugh path, 200,000 frames
seq=A; for i in $(seq 1 60); do seq="$seq-B-A"; done
hyperfine -N --warmup 1 --runs "$((runs < 5 ? runs : 5))" --export-json hf-laugh.json \
  "$gelos generate $corpus --face $seq --duration 2000 -o laugh.c3d" \
  "$gelos generate $corpus --face $seq --duration 2000 -o laugh.csv" > laugh.hf 2>&1
line3=$("$py" - hf-laugh.json "$stamp" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))["results"]
parts = []
for x, kind in zip(r, ("C3D", "Motive CSV")):
    parts.append(f"{kind} {x['mean']:.3f} s ± {x['stddev']:.3f} ({200000 / x['mean']:,.0f} frames/s)")
print(f"{sys.argv[2]} generate, the whole laugh path (A + 60 x B-A, 2,000 s, 200,000 frames, blinks on): "
      + "; ".join(parts))
PY
)
for l in "$line1" "$line2" "$line3"; do echo "$l"; echo "$l" >> "$out"; done
