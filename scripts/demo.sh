#!/usr/bin/env bash
# The end-to-end demo: builds dtcl (build-demo/), synthesises the built-in
# dataset if absent, trains the tiny config within a time budget, evaluates
# and draws. Usage: scripts/demo.sh [MINUTES] [extra dtcl demo options...]
set -euo pipefail
cd "$(dirname "$0")/.."
minutes="${1:-25}"
shift || true
build="${DTCL_BUILD_DIR:-build-demo}"
if [ ! -f "$build/build.ninja" ]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
ninja -C "$build" -j"${JOBS:-2}" dtcl
exec "$build/bin/dtcl" demo --minutes "$minutes" --data data/synth_demo --work-dir work_dirs/demo "$@"
