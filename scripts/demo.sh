#!/usr/bin/env bash
# The end-to-end demo: installs what is missing and builds dtcl exactly as
# scripts/test.sh does (scripts/build.sh, the same build directory), then runs
# `dtcl demo`: synthesises the built-in dataset if absent and prepares its GT
# cache, trains the tiny config's fixed schedule, evaluates and draws
# (docs/demo.md).
#
#   scripts/demo.sh [dtcl demo options...]     e.g. scripts/demo.sh --minutes 60
#
# DTCL_BUILD_DIR (default build/) and DTCL_JOBS are honoured as by
# scripts/build.sh. A second run installs nothing, rebuilds only what changed
# and resumes (or re-scores) the finished run in work_dirs/demo.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${DTCL_BUILD_DIR:-build}
# The former form `scripts/demo.sh MINUTES` still sets the safety stop.
if [ $# -gt 0 ] && [[ "$1" =~ ^[0-9]+([.][0-9]+)?$ ]]; then
  set -- --minutes "$@"
fi

if [ -x "$BUILD_DIR/bin/dtcl" ]; then build_note="seconds when up to date"; else build_note="~13 min on 2 cores the first time"; fi
if [ -f data/synth_demo/config.yaml ]; then data_note="reuses data/synth_demo"; else data_note="~40 s"; fi
cat <<EOF
demo: what this does and roughly how long it takes (2 idle CPU cores):
demo:   1. install missing Debian packages (scripts/deps.sh)     ~2 min on a bare machine, nothing otherwise
demo:   2. build the dtcl binary in $BUILD_DIR/ (scripts/build.sh)  $build_note
demo:   3. synthesise the 128-scene world into data/synth_demo    $data_note, then its GT cache (seconds)
demo:   4. train configs/dtcl_tiny_synth.yaml's fixed schedule     ~17 min for 7725 steps (projected time printed at the start)
demo:   5. evaluate, draw pictures, a merged scene map and a video into work_dirs/demo/
EOF

DTCL_TARGETS=dtcl bash scripts/build.sh
exec "$BUILD_DIR/bin/dtcl" demo --data data/synth_demo --work-dir work_dirs/demo "$@"
