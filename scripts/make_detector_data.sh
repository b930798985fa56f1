#!/usr/bin/env bash
# Makes the detector training data of models/README.md: synthetic scenes over every preset with
# scan, pose and depth noise on, projected into a COCO/YOLO dataset (T) and SAHI-sliced (ST).
# The held-out split is the validation suite's ten rooms (configs/suites/validation.json: same
# ids, presets, seeds and synth options), so detector and graph figures are measured on scenes
# whose seeds the training scenes never use.
#
# Usage: scripts/make_detector_data.sh OUT [--train-scenes N] [--train-frames F] [--bin DIR]
#                                          [--slice-px S]
#   OUT/scenes/<visit_id>/        SceneFun3D-layout scenes (train 930001.., held-out 920001..920010)
#   OUT/splits/                   train_scenes.txt, val_scenes.txt (dataset.split = official)
#   OUT/T/                        fungraph-dataset project output (annotations/instances_*.json)
#   OUT/ST/<split>/               fungraph-dataset slice output (<split>_coco.json + slice images)
# Re-running skips scenes that exist and datasets already written.
set -euo pipefail
cd "$(dirname "$0")/.."

out=""
train_scenes=40
train_frames=60
bin=build/bin
slice_px=320
while [ $# -gt 0 ]; do
  case "$1" in
    --train-scenes) train_scenes=$2; shift 2 ;;
    --train-frames) train_frames=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --slice-px) slice_px=$2; shift 2 ;;
    -h|--help) sed -n 2,14p "$0"; exit 0 ;;
    -*) echo "make_detector_data.sh: unknown option $1" >&2; exit 2 ;;
    *) [ -z "$out" ] || { echo "make_detector_data.sh: one OUT folder, got $out and $1" >&2; exit 2; }
       out=$1; shift ;;
  esac
done
[ -n "$out" ] || { sed -n 9,10p "$0" >&2; exit 2; }
for tool in fungraph-synth fungraph-dataset; do
  [ -x "$bin/$tool" ] || { echo "make_detector_data.sh: $bin/$tool not built (scripts/setup.sh)" >&2; exit 2; }
done
mkdir -p "$out/scenes" "$out/splits"

# The validation suite's synth options (its scene_defaults), shared by both splits so the
# training frames look like the held-out ones: 960x720, one landscape video, noise on.
common=(--size 960x720 --videos 1 --log-level warn
        --set synth.lowres=false --set synth.pose_noise_deg=0.3 --set synth.pose_noise_m=0.005
        --set synth.depth_noise_m=0.003)

synth() {  # visit preset seed frames [extra --set ...]
  local visit=$1 preset=$2 seed=$3 frames=$4
  shift 4
  if [ -f "$out/scenes/$visit/${visit}_annotations.json" ]; then return; fi
  "$bin/fungraph-synth" --out "$out/scenes" --visit-id "$visit" --preset "$preset" --seed "$seed" \
    --frames "$frames" "${common[@]}" "$@" --overwrite
}

presets=(kitchen bedroom bathroom office tiny)
: > "$out/splits/train_scenes.txt"
for ((i = 0; i < train_scenes; i++)); do
  visit=$(printf "93%04d" $((i + 1)))
  preset=${presets[$((i % ${#presets[@]}))]}
  # Training seeds start at 5001; the held-out rooms use 101..110. A stronger laser-scan noise
  # than the default, and no instance images (only the oracle reads them).
  synth "$visit" "$preset" $((5001 + i)) "$train_frames" \
    --set synth.scan_noise_m=0.002 --set synth.instance_images=false
  echo "$visit" >> "$out/splits/train_scenes.txt"
  echo "[data] train scene $((i + 1))/$train_scenes: $visit ($preset)"
done

# Held-out: configs/suites/validation.json's rooms (80 frames).
heldout=(920001:kitchen:101 920002:bedroom:102 920003:bathroom:103 920004:kitchen:104
         920005:office:105 920006:bedroom:106 920007:kitchen:107 920008:bathroom:108
         920009:office:109 920010:bedroom:110)
: > "$out/splits/val_scenes.txt"
for entry in "${heldout[@]}"; do
  IFS=: read -r visit preset seed <<< "$entry"
  synth "$visit" "$preset" "$seed" 80
  echo "$visit" >> "$out/splits/val_scenes.txt"
  echo "[data] held-out scene: $visit ($preset)"
done
: > "$out/splits/test_scenes.txt"

# T: full frames. Images are symlinks into the scenes.
if [ ! -f "$out/T/annotations/instances_val.json" ]; then
  "$bin/fungraph-dataset" project --scenes "$out/scenes" --split-lists "$out/splits" \
    --out "$out/T" --log-level warn
fi
# ST: SAHI slices of T (the paper's 640 px of a 1920x1440 frame is a third of its width; a third
# of 960 is 320), the slicing group's overlaps and min_area_ratio.
for split in train val; do
  if [ ! -f "$out/ST/$split/${split}_coco.json" ]; then
    rm -rf "$out/ST/$split"
    "$bin/fungraph-dataset" slice --coco "$out/T/annotations/instances_$split.json" \
      --images "$out/T/images/$split" --out "$out/ST/$split" --name "$split" \
      --size "$slice_px" --log-level warn
  fi
done
echo "[data] done: $out/T (full frames), $out/ST (slices of ${slice_px} px)"
