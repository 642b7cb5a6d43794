#!/usr/bin/env bash
# Sets up (installs what is missing, builds from scratch into build/) and runs
# the whole test suite with ctest. Extra arguments go to ctest (e.g. -R Raster).
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
scripts/setup.sh --clean
jobs=$(nproc 2>/dev/null || echo 2)
ctest --test-dir build --output-on-failure -j "$jobs" "$@"
