#!/usr/bin/env bash
# Runs the whole test suite of an existing build (scripts/setup.sh makes it).
# Usage: scripts/test.sh [extra ctest args]     Env: BUILD_DIR (default build)
# Fails when no test ran, so CI cannot pass by running nothing.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
[ -d "$BUILD_DIR" ] || { echo "no build in $BUILD_DIR: run scripts/setup.sh first" >&2; exit 2; }
cmake --build "$BUILD_DIR" --parallel "$(nproc)"
ctest --test-dir "$BUILD_DIR" --output-on-failure --no-tests=error -j "$(nproc)" "$@"
