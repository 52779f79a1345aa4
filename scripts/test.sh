#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${DTCL_BUILD_DIR:-build}
EXTRA=()
if [ "${CI:-}" = "true" ]; then EXTRA+=(-DDTCL_FATAL_WARNINGS=ON); fi
bash scripts/build.sh "${EXTRA[@]}"
cd "$BUILD_DIR"
ctest --output-on-failure -j "$(nproc)" --timeout 900 "$@"
