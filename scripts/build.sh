#!/usr/bin/env bash
# Configures and builds the project into build/ (Release, Ninja, ccache, PCH).
# Extra arguments are passed to cmake, e.g. scripts/build.sh -DDTCL_FATAL_WARNINGS=ON
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
BUILD_DIR=${DTCL_BUILD_DIR:-build}
JOBS=${DTCL_JOBS:-$(nproc)}
if [ ! -f "$BUILD_DIR/build.ninja" ] || [ $# -gt 0 ]; then
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@"
fi
cmake --build "$BUILD_DIR" -j "$JOBS" ${DTCL_TARGETS:+--target $DTCL_TARGETS}
