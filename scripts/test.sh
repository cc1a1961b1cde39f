#!/usr/bin/env bash
# Sets up, builds and runs the whole test suite: a short engine benchmark, the intraop
# chain and short sweeps on the ellipsoid phantom (figures only, no pass/fail on them), the
# validation suite's short form (every row must be filled), a
# one-minute fuzz of the protocol decoders, the protocol tests under ASan + UBSan, then
# the ctest suite (unit tests of every library, daemon fault and process tests, interop
# with the OpenIGTLink reference programs), whose summary closes the output.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
"$build/cli/brainshift" bench engine --sizes 1000 --out "$build/bench_engine_short.json"
# The whole chain on the small phantom (phantom, model, both registrations, evaluation),
# then both sweeps in a short form on that case: figures only, it fails only if a stage
# fails (the full sweeps are in the README).
rm -rf "$build/ci-ellipsoid" "$build/ci-speed-accuracy" "$build/ci-robustness" "$build/ci-validate"
"$build/cli/brainshift" evaluate --phantom ellipsoid --seed 1 --keep "$build/ci-ellipsoid"
"$build/cli/brainshift" sweep speed-accuracy --case "$build/ci-ellipsoid" --configs default,steps-1 \
  --no-elastix --out "$build/ci-speed-accuracy"
"$build/cli/brainshift" sweep robustness --case "$build/ci-ellipsoid" --removed 0,96 --added 0,100 --draws 1 \
  --out "$build/ci-robustness"
# The validation suite's short form (2 ellipsoid cases, both truth families and
# hemispheres), with their freehand 2D sweeps as well; it exits non-zero unless every row
# is filled.
"$build/cli/brainshift" validate --suite short --no-elastix --sweep 2d --out "$build/ci-validate"
"$root/protocol/fuzz/run_fuzz.sh" "$build-fuzz" 60
"$root/protocol/fuzz/run_sanitized_tests.sh" "$build-sanitize"
cd "$build" && ctest -j2 --output-on-failure
