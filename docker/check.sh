#!/usr/bin/env bash
# Builds the image of docker/Dockerfile, checks that its daemon answers GET_STATUS (with the
# image's own `brainshift status`, the command of its HEALTHCHECK), prints the build time and
# the image size, and fails if the image is over 1 GB. Not part of CI: the build takes 20 min
# or more on 2 cores. Uses docker when a Docker engine answers, else podman (run as root).
#
# With podman: builds with --isolation=chroot (RUN steps in a chroot, no container runtime),
# since on machines like ours the runtime cannot start a container (crun: "setrlimit
# RLIMIT_NOFILE: Operation not permitted"), and --format docker (the OCI format drops
# HEALTHCHECK). For the same reason the daemon is not run as a container but from the
# mounted image (podman image mount), by chroot as the image's user, in a mount namespace of
# its own holding the store. With no debian:12 image and no registry, the base is made by debootstrap (Debian's
# package archive is enough) and podman import.
#
#   docker/check.sh                 # image brainshift:check, daemon on 127.0.0.1:28944
#   PORT=N IMAGE=name:tag docker/check.sh
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
image="${IMAGE:-brainshift:check}"
port="${PORT:-28944}"
limit_bytes=1000000000  # 1 GB

# A debian:12 base for podman from Debian's archive, with the apt sources of the official
# image (bookworm, bookworm-updates, bookworm-security).
make_base_image() {
  local rootfs
  rootfs="$(mktemp -d /var/tmp/brainshift-base.XXXXXX)"
  debootstrap --variant=minbase bookworm "$rootfs" http://deb.debian.org/debian
  rm -f "$rootfs/etc/apt/sources.list"
  cat > "$rootfs/etc/apt/sources.list.d/debian.sources" <<'SOURCES'
Types: deb
URIs: http://deb.debian.org/debian
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: http://deb.debian.org/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
SOURCES
  rm -rf "$rootfs"/var/lib/apt/lists/* "$rootfs"/var/cache/apt/*.bin "$rootfs"/var/cache/apt/archives/*.deb
  tar -C "$rootfs" -c . | podman import --change 'CMD ["bash"]' - docker.io/library/debian:12
  rm -rf "$rootfs"
}

# Runs `brainshift status` until the daemon answers (at most 60 s); $@ runs the binary.
wait_for_status() {
  for _ in $(seq 30); do
    if "$@" status --to "127.0.0.1:$port" --timeout-ms 2000; then return 0; fi
    sleep 2
  done
  echo "check: no GET_STATUS answer on 127.0.0.1:$port" >&2
  return 1
}

if docker info >/dev/null 2>&1; then
  engine=docker
  start=$SECONDS
  docker build -f "$root/docker/Dockerfile" -t "$image" "$root"
  build_s=$((SECONDS - start))
  container="$(docker run -d --rm -p "127.0.0.1:$port:18944" "$image")"
  trap 'docker stop "$container" >/dev/null' EXIT
  # The image's own binary, from the host's network, through the published port.
  wait_for_status docker run --rm --network host --entrypoint brainshift "$image"
  size="$(docker image inspect --format '{{.Size}}' "$image")"
elif command -v podman >/dev/null; then
  engine=podman
  podman image exists docker.io/library/debian:12 || make_base_image
  start=$SECONDS
  podman build --isolation=chroot --format docker --pull=never -f "$root/docker/Dockerfile" -t "$image" "$root"
  build_s=$((SECONDS - start))
  mnt="$(podman image mount "$image")"
  store="$(mktemp -d /var/tmp/brainshift-check-store.XXXXXX)"
  chown 10001:10001 "$store"  # the image's user brainshift (docker/Dockerfile)
  # The image's binary and libraries, its user and config; bound to 127.0.0.1 (not CMD's 0.0.0.0).
  unshare --mount --propagation private sh -c '
    mount --bind "$2" "$1/var/lib/brainshift" && mount --rbind /proc "$1/proc" &&
    exec chroot --userspec=10001:10001 "$1" brainshift serve --port "$3" --store /var/lib/brainshift' \
    sh "$mnt" "$store" "$port" &
  daemon=$!
  trap 'kill "$daemon" 2>/dev/null; wait "$daemon" || true; podman image unmount "$image" >/dev/null; rm -rf "$store"' EXIT
  wait_for_status chroot --userspec=10001:10001 "$mnt" brainshift
  size="$(podman image inspect --format '{{.Size}}' "$image")"
else
  echo "check: neither a Docker engine nor podman is here" >&2
  exit 1
fi

echo "check: $engine built $image in ${build_s} s; its daemon answered GET_STATUS"
echo "check: image size $size bytes ($((size / 1000000)) MB; limit $((limit_bytes / 1000000)) MB)"
if [ "$size" -gt "$limit_bytes" ]; then
  echo "check: the image is over 1 GB" >&2
  exit 1
fi
