#!/usr/bin/env bash
# Makes the seed inputs of the checkpoint target (fuzz/corpus/checkpoint): the states (checkpoint
# files without their header line) of four small runs that between them use every module and
# condition a checkpoint holds: the default scene (joints everywhere, fracture flow, matrix
# seepage), the fracture-injection demo (interface joints, a pre-existing crack, implicit-free
# fracture flow), the same on one side of a mirror plane (ghost nodes), and the fragments hard
# case (separate blocks, general contact). Meshes are cut to a few cells so that a state is tens
# of kilobytes. Run from the repository root.
set -euo pipefail
cd "$(dirname "$0")/.."
out=fuzz/corpus/checkpoint
mkdir -p "$out"
cargo build --release --quiet --bin hfdem
tmp=$(mktemp -d)
seed() { # name, scene text, end time
    local name=$1 text=$2
    printf '%s\n' "$text" >"$tmp/$name.ron"
    ./target/release/hfdem run "$tmp/$name.ron" --quiet --force --output "$tmp/$name" \
        --checkpoint-every "$3"
    tail -n +2 "$tmp/$name/checkpoint.ron" >"$out/$name"
}
seed default "$(sed -e 's/cells: (16, 16, 12)/cells: (4, 4, 2)/' -e 's/end: 1.0,/end: 0.02,/' \
    cases/demos/default.ron)" 0.01
seed injection "$(sed -e 's/cells: (12, 12, 12)/cells: (3, 3, 2)/' -e 's/end: 0.02,/end: 0.004,/' \
    cases/demos/fracture-injection.ron)" 0.002
# the same demo on one side of its plane of symmetry: a mirror plane and its ghost nodes
seed mirror "$(sed -e 's/min: (-1, -1, -1), max: (1, 1, 1), cells: (12, 12, 12), layer: Layer(axis: "z", at: 0.0, below: "lower", above: "upper")/min: (-1, -1, 0), max: (1, 1, 1), cells: (3, 3, 1)/' \
    -e 's/interfaces: true,/mirror: ["zmin"],/' -e 's/Fixed(on: "zmin", axes: "z"), //' -e 's/end: 0.02,/end: 0.004,/' \
    cases/demos/fracture-injection.ron)" 0.002
# the hard case's scene is the part of the case file inside `scene: Scene(...)`
python3 - "$tmp/fragments.ron" <<'PY'
import re, sys
text = open("cases/hard/fragments-colliding.ron").read()
start = text.index("Scene(")
depth = 0
for i, c in enumerate(text[start:], start):
    depth += c == "("
    depth -= c == ")"
    if c == ")" and depth == 0:
        break
scene = text[start:i + 1].replace("end: 1e-2,", "end: 2e-3,")
open(sys.argv[1], "w").write(scene)
PY
./target/release/hfdem run "$tmp/fragments.ron" --quiet --force --output "$tmp/fragments" \
    --checkpoint-every 1e-3
tail -n +2 "$tmp/fragments/checkpoint.ron" >"$out/fragments"
rm -r "$tmp"
ls -l "$out"
