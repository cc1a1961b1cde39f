#!/usr/bin/env bash
# Builds the protocol alone with clang and libFuzzer, then fuzzes framing and every message
# decoder for a bounded time over the seed corpus in protocol/fuzz/corpus.
#   usage: protocol/fuzz/run_fuzz.sh BUILD_DIR [SECONDS=60]
# Exits non-zero if the build fails or the fuzzer finds a crash, a sanitizer report, a leak
# or a timeout; the reproducer is then BUILD_DIR/fuzz-artifacts/crash-* (or leak-*, timeout-*).
# New interesting inputs accumulate in BUILD_DIR/fuzz-corpus; the committed seeds are read only.
set -euo pipefail
if [ $# -lt 1 ] || [ $# -gt 2 ]; then
  echo "usage: $0 BUILD_DIR [SECONDS]" >&2
  exit 2
fi
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="$1"
seconds="${2:-60}"

cmake -S "$root" -B "$build" \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DBRAINSHIFT_PROTOCOL_ONLY=ON -DBRAINSHIFT_FUZZ=ON
cmake --build "$build" -j2 --target brainshift_protocol_fuzz

mkdir -p "$build/fuzz-corpus" "$build/fuzz-artifacts"
# -seed fixed: the same mutation sequence each run (deterministic apart from timing).
"$build/protocol/brainshift_protocol_fuzz" \
  -seed=1 -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=2048 \
  -print_final_stats=1 -artifact_prefix="$build/fuzz-artifacts/" \
  "$build/fuzz-corpus" "$here/corpus"
