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
# Wall and CPU (user + system) seconds of each run, from /usr/bin/time when present.
run() {
  local tag=$1; shift
  if [ -x /usr/bin/time ]; then
    /usr/bin/time -f "%e %U %S" -o "$WORK/time_$tag" "$@"
  else
    local a b; a=$(date +%s.%N); "$@"; b=$(date +%s.%N)
    echo "$(echo "$b - $a" | bc) 0 0" > "$WORK/time_$tag"
  fi
}
run fg "$EVAL" seg --gt "$WORK/gt" --pred "$WORK/pred" --out "$WORK/fungraph.json" --overwrite --log-level warn >/dev/null
run fg1 "$EVAL" seg --gt "$WORK/gt" --pred "$WORK/pred" --out "$WORK/fungraph1.json" --overwrite --log-level warn --threads 1 >/dev/null
run py "$PY" benchmarks/eval_reference.py seg --gt "$WORK/gt" --pred "$WORK/pred" --out "$WORK/reference.json"
"$PY" - "$WORK" <<'PYEOF'
import json, sys
w = sys.argv[1]
def t(tag):
    wall, user, sys_ = map(float, open(f"{w}/time_{tag}").read().split()[-3:])
    return wall, user + sys_
ours = json.load(open(w + "/fungraph.json"))
ours1 = json.load(open(w + "/fungraph1.json"))
ref = json.load(open(w + "/reference.json"))
worst = 0.0
for k in ("ap", "ap50", "ap25", "ap10"):
    a, b = ours["average"][k], ref["average"][k]
    worst = max(worst, abs(a - b))
    assert ours1["average"][k] == a, "1 thread and N threads differ"
(fg, fgc), (fg1, fg1c), (py, pyc) = t("fg"), t("fg1"), t("py")
print(f"[bench] wall s: fungraph-eval {fg:.2f} (all cores), {fg1:.2f} (1 thread); numpy reference {py:.2f}")
print(f"[bench] cpu  s: fungraph-eval {fgc:.2f} (all cores), {fg1c:.2f} (1 thread); numpy reference {pyc:.2f}")
print(f"[bench] speed-up wall: {py / fg:.1f}x (all cores), {py / fg1:.1f}x (1 thread); "
      f"cpu: {pyc / max(fg1c, 1e-9):.1f}x (1 thread)")
print(f"[bench] ap {ours['average']['ap']:.6f}, max |difference| to the reference {worst:.2e}; "
      f"1 and N threads identical")
PYEOF
