#!/usr/bin/env bash
# fungraph-dataset speed: projection-and-occlusion stage and whole job, side by side with the numpy
# baseline (what the SceneFun3D toolkit does), in one run, on one synthetic scene.
#
#   benchmarks/run_projection_benchmark.sh [BUILD_DIR]
#   env: SIZE=1920x1440 (hires as in SceneFun3D)  FRAMES=30  PRESET=tiny  ANNOTATIONS=64
#
# Prints frames/s for both, the ratio, and the extrapolated time of the paper's 132,635 frames on
# 16 cores (whole job, scaled linearly from this machine's cores).
set -euo pipefail
BUILD=${1:-build}
SIZE=${SIZE:-1920x1440}
FRAMES=${FRAMES:-30}
PRESET=${PRESET:-tiny}
export FUNGRAPH_BENCH_ANNOTATIONS=${ANNOTATIONS:-64}
PY=/usr/bin/python3  # Debian's python3 with python3-numpy
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$BUILD/bin/fungraph-synth" --out "$tmp/scenes" --preset "$PRESET" --visit-id 990001 \
  --frames "$FRAMES" --size "$SIZE" --log-level warn
export FUNGRAPH_BENCH_SCENE="$tmp/scenes/990001"
FUNGRAPH_BENCH_EXPORT="$tmp/export" "$BUILD/bin/bench_dataset_projection"
"$PY" "$(dirname "$0")/projection_baseline_numpy.py" "$tmp/export" --json "$tmp/numpy.json"
rm -rf "$tmp/export"
"$BUILD/bin/bench_dataset_projection" --benchmark_out="$tmp/cpp.json" \
  --benchmark_out_format=json
"$PY" - "$tmp/numpy.json" "$tmp/cpp.json" <<'PYEOF'
import json, os, sys
base = json.load(open(sys.argv[1]))
cpp = {b["name"].split("/")[0]: b for b in json.load(open(sys.argv[2]))["benchmarks"]}
cores = os.cpu_count()
one = cpp["BM_ProjectionStage1Thread"]["items_per_second"]
allt = cpp["BM_ProjectionStageAllThreads"]["items_per_second"]
job = cpp["BM_WholeJob"]["items_per_second"]
npf = base["projection_frames_per_s"]
print()
print(f"scene: {base['frames']} frames, {base['annotations']} annotations, "
      f"{base['annotation_points']} annotation points; machine: {cores} cores")
print(f"projection stage  numpy baseline (1 core): {npf:10.1f} frames/s")
print(f"projection stage  fungraph, 1 thread     : {one:10.1f} frames/s  ({one / npf:6.1f}x)")
print(f"projection stage  fungraph, {cores} threads    : {allt:10.1f} frames/s  ({allt / npf:6.1f}x)")
if base.get("with_png_decode_frames_per_s"):
    print(f"with depth PNG decode: numpy+PIL baseline  {base['with_png_decode_frames_per_s']:10.1f} frames/s")
print(f"whole job (scene stage + merge), fungraph, {cores} threads: {job:10.1f} frames/s")
cpu_ms = cpp["BM_WholeJob"]["cpu_ms_per_frame"]
print(f"whole job CPU time (all threads): {cpu_ms:.1f} ms per frame")
t16 = 132635 / (job / cores * 16)
print(f"extrapolated 132,635 frames on 16 cores: {t16 / 60:.1f} min from wall time "
      f"(linear in cores from {cores}; inflated when the machine is shared)")
print(f"extrapolated 132,635 frames on 16 cores: {132635 * cpu_ms / 1000 / 16 / 60:.1f} min from CPU time")
PYEOF
