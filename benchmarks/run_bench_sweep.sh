#!/usr/bin/env bash
# What the stage cache saves in a threshold sweep (docs/cli/bench.md): one full run of a suite's
# base variant (cold cache: synth, detect, build, export, query) against a five-value sweep of the
# element confidence threshold (theta_bbox) over the same variant, also from a cold cache. A shell
# loop would cost five full runs; the sweep runs the detector once per scene and rebuilds from the
# recorded detections. Both in the same script, on the same machine, back to back.
#   benchmarks/run_bench_sweep.sh BUILD_DIR [WORK_DIR]      Env: SUITE, VARIANT, GRID
set -euo pipefail
build=${1:?usage: $0 BUILD_DIR [WORK_DIR]}
work=${2:-$(mktemp -d)}
suite=${SUITE:-configs/suites/regression.json}
variant=${VARIANT:-fungraph}
grid=${GRID:-detection_filter.min_element_confidence=0.2:0.6:0.1}
bench=$build/bin/fungraph-bench
rm -rf "$work/one" "$work/sweep"
t0=$(date +%s.%N)
"$bench" run --suite "$suite" --variant "$variant" --out "$work/one" --log-level error > /dev/null
t1=$(date +%s.%N)
"$bench" sweep --suite "$suite" --variant "$variant" --grid "$grid" --out "$work/sweep" --no-plot \
  --log-level error > /dev/null
t2=$(date +%s.%N)
python3 - "$t0" "$t1" "$t2" "$work/sweep/report.json" "$grid" <<'PY'
import json, sys
t0, t1, t2 = map(float, sys.argv[1:4])
report = json.load(open(sys.argv[4]))
n = len(json.load(open(sys.argv[4].replace("report.json", "sweep.json")))["rows"])
one, sweep = t1 - t0, t2 - t1
print(f"grid: {sys.argv[5]} ({n} values)")
print(f"one full run:        {one:7.1f} s")
print(f"sweep of {n} values:   {sweep:7.1f} s = {sweep / one:.2f} full runs "
      f"({sweep / (n * one):.0%} of a {n}-run shell loop)")
for stage, c in sorted(report["stages"].items()):
    print(f"  {stage:7s} {c['hits']:3d} hits {c['misses']:3d} misses {c['seconds_making']:7.1f} s making")
PY
