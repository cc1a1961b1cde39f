#!/usr/bin/env bash
# The main job on the embedded default: sets up, builds, and runs the engine benchmark
# on two small procedural brains, printing its table (a later issue replaces this with
# the daemon replaying a phantom session).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
"${BUILD_DIR:-$root/build}/cli/brainshift" bench engine --sizes 1000,5000 --out "${BUILD_DIR:-$root/build}/bench_engine.json"
