#!/usr/bin/env bash
# The main job on the embedded default: sets up and builds, generates the colin27 phantom
# case (deterministic, seed 1, at first run only) and its console session recording,
# starts the daemon, replays the session against it (model upload and build, then one
# tracked US acquisition), stops the daemon, and prints the correction achieved against
# the phantom's ground truth, beside the rigid vessel registration baseline.
# Outputs under build/demo/ (PORT overrides the daemon's port, default 18944).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
port="${PORT:-18944}"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
bs="$build/cli/brainshift"
demo="$build/demo"
case_dir="$demo/colin27-s1"
mkdir -p "$demo"
if [ ! -f "$case_dir/case.json" ]; then
  "$bs" phantom colin27 --seed 1 --out "$case_dir"
fi
if [ ! -f "$demo/colin27-s1.session" ]; then
  "$bs" session --case "$case_dir" --out "$demo/colin27-s1.session"
fi
rm -rf "$demo/store" "$demo/replay"
"$bs" serve --store "$demo/store" --port "$port" > "$demo/serve.log" 2>&1 &
daemon=$!
trap 'kill -TERM $daemon 2>/dev/null || true' EXIT
for _ in $(seq 50); do
  (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null && break
  sleep 0.2
done
replayed=0
"$bs" replay "$demo/colin27-s1.session" --to "127.0.0.1:$port" --out "$demo/replay" || replayed=$?
kill -TERM $daemon
wait $daemon || true
trap - EXIT
if [ "$replayed" -ne 0 ]; then
  # A registration that did not converge ends its job Failed (NotConverged) and sends no
  # field: there is no correction to evaluate (the reason is in the replay's lines above).
  echo "the daemon's registration did not end Done (replay exit $replayed): no correction to evaluate" >&2
  exit 1
fi
# The rigid baseline on the same extracted data, with the bundle the daemon built.
"$bs" register --case "$case_dir" --bundle "$demo/store/cases/colin27-s1/model.bundle" --method rigid \
  --out "$demo/rigid" > /dev/null
field="$(ls "$demo"/replay/job_*_register_*/DISPLACEMENT.igtl | head -1)"
"$bs" evaluate --case "$case_dir" --field "$field" --rigid-field "$demo/rigid/displacement_field.nii"
echo "daemon results (OpenIGTLink messages as received): $(dirname "$field")"
echo "daemon log: $demo/serve.log; phantom case: $case_dir"
