#!/usr/bin/env bash
# Runs the whole test suite of an existing build (scripts/setup.sh makes it).
# Usage: scripts/test.sh [extra ctest args]     Env: BUILD_DIR (default build)
# Fails when no test ran, so CI cannot pass by running nothing. Then a short fuzzing pass
# (scripts/fuzz.sh, docs/fuzzing.md) fails on any crash: a fixed number of inputs per target from
# a fixed random seed, so it finds the same things on every machine and every run (exploring
# further is scripts/fuzz.sh's job, run by hand); FUNGRAPH_SKIP_FUZZ=1 skips it.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
[ -d "$BUILD_DIR" ] || { echo "no build in $BUILD_DIR: run scripts/setup.sh first" >&2; exit 2; }
cmake --build "$BUILD_DIR" --parallel "$(nproc)"
ctest --test-dir "$BUILD_DIR" --output-on-failure --no-tests=error -j "$(nproc)" "$@"
if [ "${FUNGRAPH_SKIP_FUZZ:-0}" != 1 ]; then
  FUNGRAPH_BIN="$BUILD_DIR/bin" scripts/fuzz.sh --runs "${FUNGRAPH_FUZZ_RUNS:-3000}" --seed 1 \
    --seconds-per-target 600
fi
