#!/usr/bin/env bash
# Configures and builds brainshift (Release, g++, two jobs) into build/ or $BUILD_DIR;
# every target, or only $BUILD_TARGET (e.g. BUILD_TARGET=brainshift: the binary, no tests).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=g++ -DCMAKE_C_COMPILER=gcc >/dev/null
cmake --build "$build" -j2 ${BUILD_TARGET:+--target "$BUILD_TARGET"}
