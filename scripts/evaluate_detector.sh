#!/usr/bin/env bash
# Measures fungraph's trained element detectors (models/README.md) the paper's way, on the
# held-out synthetic rooms of scripts/make_detector_data.sh:
#   Table I   COCO mAP50:95 / mAP50 of each model on the held-out full frames, with and without
#             SAHI-sliced inference (fungraph-dataset detect, then fungraph-eval coco);
#   speed     milliseconds per frame in OpenCV DNN, one thread, with and without slicing;
#   Tables II and IV  graphs built with each model beside the noise-free oracle on the same rooms
#             (fungraph-bench run --suite configs/suites/trained-detector.json).
#
# Usage: scripts/evaluate_detector.sh DATA OUT [--models DIR] [--bin DIR] [--no-bench]
#   DATA  the folder scripts/make_detector_data.sh wrote (its T/ held-out split is "val")
#   OUT   OUT/table1.md, OUT/table1/*.json, OUT/speed.md, OUT/bench/tables/*.md
set -euo pipefail
cd "$(dirname "$0")/.."

data="" out="" models=models bin=build/bin bench=1
while [ $# -gt 0 ]; do
  case "$1" in
    --models) models=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --no-bench) bench=0; shift ;;
    -h|--help) sed -n 2,12p "$0"; exit 0 ;;
    -*) echo "evaluate_detector.sh: unknown option $1" >&2; exit 2 ;;
    *) if [ -z "$data" ]; then data=$1; elif [ -z "$out" ]; then out=$1; else
         echo "evaluate_detector.sh: unexpected argument $1" >&2; exit 2; fi; shift ;;
  esac
done
[ -n "$data" ] && [ -n "$out" ] || { sed -n 10,12p "$0" >&2; exit 2; }
gt="$data/T/annotations/instances_val.json"
[ -f "$gt" ] || { echo "evaluate_detector.sh: $gt not found (run scripts/make_detector_data.sh)" >&2; exit 4; }
mkdir -p "$out/table1"

# The network inputs the models were trained at (models/README.md): T sees whole 960x720 frames
# at 320x240, ST sees 320x320 slices at full resolution (and whole frames letterboxed).
declare -A input=([T]="--set dnn.input_width_px=320 --set dnn.input_height_px=240"
                  [ST]="--set dnn.input_width_px=320 --set dnn.input_height_px=320")
sahi="--sahi --set slicing.slice_width_px=320 --set slicing.slice_height_px=320"
# COCO mAP wants the low-score tail too (pycocotools keeps the top 100 per image).
low="--set dnn.min_score=0.01 --set dnn.letterbox=true"

echo "| Model | Trained on | Inference | mAP50:95 | mAP50 | ms / frame (1 thread) |" > "$out/table1.md"
echo "|---|---|---|---|---|---|" >> "$out/table1.md"
for m in T ST; do
  model="$models/fungraph-elements-$m.onnx"
  [ -f "$model" ] || { echo "evaluate_detector.sh: $model not found" >&2; exit 4; }
  for mode in full sahi; do
    name="$m-$mode"
    flags="${input[$m]} $low"
    [ "$mode" = sahi ] && flags="$flags $sahi"
    # shellcheck disable=SC2086
    line=$("$bin/fungraph-dataset" detect --coco "$gt" --images "$data/T/images/val" \
             --model "$model" --classes "${model%.onnx}.names" --out "$out/table1/$name.json" \
             --overwrite --threads 1 --log-level warn $flags)
    echo "$line"
    ms=$(sed -n 's/.* detections, \([0-9.]*\) ms per image.*/\1/p' <<< "$line")
    "$bin/fungraph-eval" coco --gt "$gt" --results "$out/table1/$name.json" \
      --out "$out/table1/$name.score.json" --overwrite --log-level warn
    read -r map map50 < <(/usr/bin/python3 -c "import json,sys; s=json.load(open(sys.argv[1])); \
print(f\"{100 * s['map']:.1f} {100 * s['map50']:.1f}\")" "$out/table1/$name.score.json")
    inference=$([ "$mode" = sahi ] && echo "SAHI 320 px slices + full frame" || echo "full frame")
    echo "| fungraph-elements-$m | $m | $inference | $map | $map50 | $ms |" >> "$out/table1.md"
  done
done
echo "[evaluate] Table I: $out/table1.md"
cat "$out/table1.md"

if [ "$bench" = 1 ]; then
  "$bin/fungraph-bench" run --suite configs/suites/trained-detector.json --out "$out/bench" \
    --log-level warn
  echo "[evaluate] Tables II and IV: $out/bench/tables/"
fi
