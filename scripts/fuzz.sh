#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ (clang, ASan + UBSan) into build-fuzz/
# and runs each one on a copy of its seed corpus (fuzz/corpus/<target>/).
#
#   scripts/fuzz.sh                      # every target, 600 s each
#   scripts/fuzz.sh --seconds 60 config  # one target, one minute
#   scripts/fuzz.sh --build-only
#   scripts/fuzz.sh --no-build nusc_map  # run what build-fuzz/ holds
#
# Bounds (docs/reliability.md): a single allocation above 256 MB
# (-malloc_limit_mb), a resident set above 2048 MB (-rss_limit_mb) or an
# input that runs longer than 10 s (-timeout) is a finding, like a crash.
# Findings land in build-fuzz/artifacts/<target>/, logs in
# build-fuzz/logs/<target>.log; the grown corpus stays in build-fuzz/corpus/.
# Environment: DTCL_FUZZ_BUILD_DIR (build-fuzz), DTCL_JOBS (nproc),
# DTCL_BUILD_LOCK (a file to flock around the compile, e.g. on a shared host),
# DTCL_NICE (0: the niceness of the build and of the runs).
set -euo pipefail
cd "$(dirname "$0")/.."

TARGETS_ALL=(config nuscenes nusc_map calib map_json state_dict weight_map feather)
SECONDS_EACH=600
BUILD_ONLY=0
BUILD=1
TARGETS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) SECONDS_EACH=$2; shift 2 ;;
    --build-only) BUILD_ONLY=1; shift ;;
    --no-build) BUILD=0; shift ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    *) TARGETS+=("$1"); shift ;;
  esac
done
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=("${TARGETS_ALL[@]}")

BUILD_DIR=${DTCL_FUZZ_BUILD_DIR:-build-fuzz}
NICE=(nice -n "${DTCL_NICE:-0}")
if [ "$BUILD" -eq 1 ]; then
  # The project's own dependencies, then what fuzzing adds: clang and its
  # runtime libraries (libFuzzer, ASan, UBSan).
  bash scripts/deps.sh
  if ! command -v clang++ >/dev/null ||
     ! dpkg-query -W -f='${Status}' libclang-rt-dev 2>/dev/null | grep -q "install ok installed"; then
    SUDO=""
    if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
    echo "fuzz: installing clang libclang-rt-dev"
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends clang libclang-rt-dev
  fi
  LOCK=()
  if [ -n "${DTCL_BUILD_LOCK:-}" ]; then LOCK=(flock "$DTCL_BUILD_LOCK"); fi
  if [ ! -f "$BUILD_DIR/build.ninja" ]; then
    CC=clang CXX=clang++ cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DDTCL_BUILD_FUZZERS=ON -DDTCL_BUILD_TESTS=OFF -DDTCL_BUILD_BENCHMARKS=OFF -DDTCL_USE_PCH=OFF
  fi
  BINARIES=()
  for t in "${TARGETS[@]}"; do BINARIES+=("dtcl_fuzz_$t"); done
  "${LOCK[@]}" "${NICE[@]}" cmake --build "$BUILD_DIR" -j "${DTCL_JOBS:-$(nproc)}" --target "${BINARIES[@]}"
fi
[ "$BUILD_ONLY" -eq 0 ] || exit 0

# The parsers take files: put the targets' scratch files in memory.
export TMPDIR=${TMPDIR:-/dev/shm}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/fuzz/lsan.supp:print_suppressions=0}
status=0
for t in "${TARGETS[@]}"; do
  corpus="$BUILD_DIR/corpus/$t" artifacts="$BUILD_DIR/artifacts/$t" log="$BUILD_DIR/logs/$t.log"
  mkdir -p "$corpus" "$artifacts" "$(dirname "$log")"
  cp -n fuzz/corpus/"$t"/* "$corpus"/
  echo "fuzz: $t for ${SECONDS_EACH} s (log $log)"
  if ! "${NICE[@]}" "$BUILD_DIR/bin/dtcl_fuzz_$t" "$corpus" -max_total_time="$SECONDS_EACH" \
       -rss_limit_mb=2048 -malloc_limit_mb=256 -timeout=10 -print_final_stats=1 \
       -artifact_prefix="$artifacts/" > "$log" 2>&1; then
    echo "fuzz: $t FOUND a crash, hang or over-allocation: see $log and $artifacts/"
    status=1
  fi
  grep -E '^stat::number_of_executed_units|^Done [0-9]+ runs' "$log" | sed "s/^/fuzz: $t: /" || true
done
exit $status
