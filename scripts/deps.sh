#!/usr/bin/env bash
# Installs the Debian 12 packages the project needs (idempotent, non-interactive).
# Every package the build, the tests or the demo use is listed here and only here.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config ccache git clang-format
  libtorch-dev libopenblas0-openmp libblas-dev libdnnl-dev
  libopencv-dev libeigen3-dev libyaml-cpp-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libgeos-dev liblz4-dev libzstd-dev zlib1g-dev libgloo-dev libsimdjson-dev
  libgoogle-perftools-dev
  python3-torch python3-torchvision
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
