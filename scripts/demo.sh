#!/usr/bin/env bash
# The whole fungraph chain on a bundled synthetic scene, in a few minutes on 2 cores:
# scene -> 2D dataset (+ SAHI slices) -> scene graph -> task answers -> SceneFun3D scores -> viewer.
# Usage: scripts/demo.sh [OUT_DIR] [PRESET]      (defaults: /tmp/fungraph-demo, kitchen)
# Env:   BUILD_DIR (default build), FRAMES (default 120), SIZE (default 640x480)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-/tmp/fungraph-demo}
PRESET=${2:-kitchen}
BIN=${BUILD_DIR:-build}/bin
FRAMES=${FRAMES:-120}
SIZE=${SIZE:-640x480}
VISIT=900001
rm -rf "$OUT"
mkdir -p "$OUT"

echo "== 1. synthetic scene ($PRESET, $FRAMES frames) =="
"$BIN/fungraph-synth" --out "$OUT/scenes" --preset "$PRESET" --seed 7 --visit-id $VISIT \
  --frames "$FRAMES" --videos 1 --size "$SIZE"
echo "== 2. 2D dataset (COCO + YOLO) and SAHI slices =="
"$BIN/fungraph-dataset" project --scenes "$OUT/scenes" --out "$OUT/dataset" \
  --config configs/paper.json --set dataset.val_fraction=0
train_json="$OUT/dataset/annotations/instances_train.json"
"$BIN/fungraph-dataset" slice --coco "$train_json" --images "$OUT/dataset/images/train" --out "$OUT/sliced" \
  --size 640 --overlap 0.2 --min-area-ratio 0.6 || echo "(slicing skipped: see message above)"
echo "== 3. scene graph (oracle detections) =="
"$BIN/fungraph-build" --scene "$OUT/scenes/$VISIT" --detector oracle --config configs/fungraph.json \
  --out "$OUT/graphs"
echo "== 4. task queries =="
"$BIN/fungraph-query" --graph "$OUT/graphs/$VISIT/graph.json" \
  --descriptions "$OUT/scenes/$VISIT/${VISIT}_descriptions.json" --out "$OUT/answers/$VISIT.json"
echo "== 5. scores against the scan ground truth =="
"$BIN/fungraph-eval" seg --scenes "$OUT/scenes" --graphs "$OUT/graphs" --config configs/paper.json \
  --out "$OUT/eval/seg.json"
"$BIN/fungraph-eval" export --graphs "$OUT/graphs" --scenes "$OUT/scenes" \
  --grounding "$OUT/answers/$VISIT.json" --out "$OUT/submission"
"$BIN/fungraph-eval" queries --scenes "$OUT/scenes" --pred "$OUT/submission" \
  --out "$OUT/eval/queries.json"
"$BIN/fungraph-eval" links --scenes "$OUT/scenes" --graphs "$OUT/graphs" --out "$OUT/eval/links.json"
echo "== 6. browser viewer (one self-contained HTML file) =="
"$BIN/fungraph-view" --graph "$OUT/graphs/$VISIT/graph.json" --scene "$OUT/scenes/$VISIT" \
  --answers "$OUT/answers/$VISIT.json" --eval "$OUT/eval/links.json" --out "$OUT/view/$VISIT.html"
echo "== done: results in $OUT/eval (seg.md, queries.md, links.md); open $OUT/view/$VISIT.html =="
