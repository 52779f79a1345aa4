#!/usr/bin/env bash
# The main job on the built-in default: synthesise the dataset if absent,
# train the tiny DTCLMapper config, evaluate, and write pictures.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
exec build/bin/dtcl demo "$@"
