#!/usr/bin/env bash
# Installs every Debian 12 package brainshift needs to build, test and run.
# Idempotent: when every package is already installed it changes nothing and
# only prints "setup: all packages present".
set -euo pipefail

PACKAGES=(
  # toolchain
  build-essential cmake pkg-config git clang libclang-rt-14-dev
  # numerics: Eigen, sparse Cholesky (CHOLMOD) on OpenBLAS, k-d trees
  libeigen3-dev libsuitesparse-dev libopenblas-dev liblapack-dev libnanoflann-dev
  # imaging, meshing, visualization file formats
  libinsighttoolkit5-dev libvtk9-dev libcgal-dev
  # network protocol and its reference peers
  libopenigtlink-dev openigtlink-examples
  # config, logging, JSON, tests
  libyaml-cpp-dev libspdlog-dev libfmt-dev nlohmann-json3-dev catch2
  # SHA-256 checksums of model bundles and inputs (provenance)
  libssl-dev zlib1g-dev
  # phantom anatomy, reference registration tool, charts
  mricron-data elastix python3-matplotlib
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup: done"
