#!/usr/bin/env bash
# End-to-end Task 1 scoring speed: fungraph-eval vs the numpy reference (eval_reference.py) on the
# same folders in the same run (default 5 visits x 4 M scan points, 40 predictions each), RLE
# decoding and GT parsing included. Also checks both give the same numbers.
# Usage: benchmarks/run_eval_benchmark.sh [BUILD_DIR=build] [WORK_DIR=fresh temp dir] [POINTS=4000000]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
WORK=${2:-$(mktemp -d /tmp/fungraph-eval-bench.XXXXXX)}
POINTS=${3:-4000000}
PY=python3
for cand in /usr/bin/python3 python3; do
  if "$cand" -c 'import numpy' 2>/dev/null; then PY=$cand; break; fi
done
EVAL="$BUILD/bin/fungraph-eval"
[ -x "$EVAL" ] || { echo "missing $EVAL (build the fungraph-eval target)"; exit 4; }

if [ ! -f "$WORK/gt/420004.txt" ]; then
  echo "[bench] writing 5 visits x $POINTS points to $WORK"
  "$PY" benchmarks/eval_benchmark_data.py --out "$WORK" --visits 5 --points "$POINTS" --preds 40
fi
now() { date +%s.%N; }
t0=$(now); "$EVAL" seg --gt "$WORK/gt" --pred "$WORK/pred" --out "$WORK/fungraph.json" --overwrite --log-level warn >/dev/null
t1=$(now); "$EVAL" seg --gt "$WORK/gt" --pred "$WORK/pred" --out "$WORK/fungraph1.json" --overwrite --log-level warn --threads 1 >/dev/null
t2=$(now); "$PY" benchmarks/eval_reference.py seg --gt "$WORK/gt" --pred "$WORK/pred" --out "$WORK/reference.json"
t3=$(now)
"$PY" - "$WORK" "$t0" "$t1" "$t2" "$t3" <<'PYEOF'
import json, sys
w, t0, t1, t2, t3 = sys.argv[1], *map(float, sys.argv[2:])
ours = json.load(open(w + "/fungraph.json"))
ours1 = json.load(open(w + "/fungraph1.json"))
ref = json.load(open(w + "/reference.json"))
worst = 0.0
for k in ("ap", "ap50", "ap25", "ap10"):
    a, b = ours["average"][k], ref["average"][k]
    worst = max(worst, abs(a - b))
    assert ours1["average"][k] == a, "1 thread and N threads differ"
fg, fg1, py = t1 - t0, t2 - t1, t3 - t2
print(f"[bench] fungraph-eval (all cores): {fg:.2f} s   (1 thread): {fg1:.2f} s   numpy reference: {py:.2f} s")
print(f"[bench] speed-up: {py / fg:.1f}x (all cores), {py / fg1:.1f}x (1 thread); "
      f"ap {ours['average']['ap']:.6f}, max |difference| {worst:.2e}")
PYEOF
