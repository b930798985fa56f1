#!/usr/bin/env bash
# Runs the whole test suite of an existing build (scripts/setup.sh makes it).
# Usage: scripts/test.sh [extra ctest args]     Env: BUILD_DIR (default build)
# Fails when no test ran, so CI cannot pass by running nothing. Then a short bounded fuzzing pass
# (scripts/fuzz.sh, about a minute in all, docs/fuzzing.md) fails on any crash; FUNGRAPH_SKIP_FUZZ=1
# skips it.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
[ -d "$BUILD_DIR" ] || { echo "no build in $BUILD_DIR: run scripts/setup.sh first" >&2; exit 2; }
cmake --build "$BUILD_DIR" --parallel "$(nproc)"
ctest --test-dir "$BUILD_DIR" --output-on-failure --no-tests=error -j "$(nproc)" "$@"
if [ "${FUNGRAPH_SKIP_FUZZ:-0}" != 1 ]; then
  targets=$(ls fuzz/fuzz_*.cpp | wc -l)
  FUNGRAPH_BIN="$BUILD_DIR/bin" scripts/fuzz.sh --seconds-per-target $(( (60 + targets - 1) / targets ))
fi
