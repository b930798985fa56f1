#!/usr/bin/env bash
# Element-node quality of fungraph-build under the oracle's noise model (docs/pipeline.md):
# generates one synthetic scene, builds a graph per noise level and scores it with
# `fungraph-eval seg` (SceneFun3D AP, AP50, AP25 over the element nodes).
#   benchmarks/run_build_noise_sweep.sh BUILD_DIR [WORK_DIR]
# Env: PRESET, FRAMES, SIZE of the scene (theta_area follows the frame size; CONFIG, default
# configs/fungraph.json, the tuned settings).
# Prints a Markdown table. Levels: "paper-like" noise is the 0.5 row (miss 10 %, 5 % box jitter,
# 2 px mask noise, 5 % label confusion, 0.3 false positives per frame, scores in [0.3, 1]).
set -euo pipefail
build=${1:?usage: $0 BUILD_DIR [WORK_DIR]}
work=${2:-$(mktemp -d)}
bin=$build/bin
scenes=$work/scenes
mkdir -p "$scenes"
[ -d "$scenes/900001" ] || "$bin/fungraph-synth" --preset "${PRESET:-tiny}" --frames "${FRAMES:-60}" --size "${SIZE:-960x720}" \
  --set synth.lowres=false --out "$scenes" --log-level warn
echo "| noise level | miss | jitter | mask px | confusion | FP/frame | element nodes | AP | AP50 | AP25 |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for level in 0 0.25 0.5 1 2; do
  miss=$(python3 -c "print(min(0.9, 0.2*$level))")
  jitter=$(python3 -c "print(0.1*$level)")
  morph=$(python3 -c "print(4*$level)")
  conf=$(python3 -c "print(min(0.9, 0.1*$level))")
  fp=$(python3 -c "print(0.6*$level)")
  smin=$(python3 -c "print(1 - 0.7*min(1,$level*2))")
  out=$work/graphs-$level
  "$bin/fungraph-build" --scene "$scenes/900001" --detector oracle --config "${CONFIG:-configs/fungraph.json}" \
    --set oracle.seed=11 --set oracle.miss_rate="$miss" --set oracle.box_jitter="$jitter" \
    --set oracle.mask_morph_sigma_px="$morph" --set oracle.label_confusion="$conf" \
    --set oracle.false_positives_per_frame="$fp" --set oracle.score_min="$smin" \
    --out "$out" --overwrite --log-level warn
  "$bin/fungraph-eval" seg --scenes "$scenes" --graphs "$out" --out "$out/seg.json" --overwrite --log-level warn >/dev/null
  python3 - "$out" "$level" "$miss" "$jitter" "$morph" "$conf" "$fp" <<'PY'
import json, sys
out, level, miss, jitter, morph, conf, fp = sys.argv[1:]
r = json.load(open(f"{out}/seg.json"))
g = json.load(open(f"{out}/900001/graph.json"))
n = sum(1 for x in g["nodes"] if x["kind"] == "element")
def get(key):
    for k in (key, key.upper()):
        if k in r: return r[k]
    res = r.get("average", {})
    return res.get(key, float("nan"))
print(f"| {level} | {miss} | {jitter} | {morph} | {conf} | {fp} | {n} | {get('ap'):.3f} | {get('ap50'):.3f} | {get('ap25'):.3f} |")
PY
done
