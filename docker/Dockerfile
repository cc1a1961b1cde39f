# The brainshift daemon image, in two stages.
# build: Debian 12 with every package of scripts/setup.sh, then scripts/build.sh of the
#   `brainshift` binary alone (BUILD_TARGET: no tests), the same scripts as the README and CI.
# runtime: Debian 12 with only the binary, the runtime libraries it links, config/ and a
#   non-root user; the daemon listens on 0.0.0.0:18944 and keeps its cases in the volume:
#     docker run -p 18944:18944 -v cases:/var/lib/brainshift IMAGE
# docker/check.sh builds it, checks that it answers GET_STATUS and that it is at most 1 GB.
FROM debian:12 AS build
COPY . /opt/brainshift
WORKDIR /opt/brainshift
RUN scripts/setup.sh && BUILD_TARGET=brainshift scripts/build.sh

FROM debian:12
# The packages of the libraries the binary needs: `readelf -d build/cli/brainshift` (NEEDED),
# then `dpkg -S` on each library `ldd` resolves them to. libc6, libgcc-s1, libstdc++6 and
# zlib1g are in the base; apt brings the packages' own dependencies.
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libcholmod3 libfmt9 libgmp10 libinsighttoolkit5.2 libmpfr6 libopenblas0-pthread \
      libopenigtlink1.11 libspdlog1.10 libssl3 libvtk9.1 libyaml-cpp0.7 \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /opt/brainshift/build/cli/brainshift /usr/local/bin/brainshift
# The binary's default parameter file is config/brainshift.yaml of the tree it was built in
# (/opt/brainshift of the build stage): the same path here.
COPY config/ /opt/brainshift/config/
RUN groupadd --gid 10001 brainshift \
 && useradd --uid 10001 --gid brainshift --no-create-home --home-dir /var/lib/brainshift --shell /usr/sbin/nologin brainshift \
 && install -d -o brainshift -g brainshift /var/lib/brainshift
USER brainshift
WORKDIR /var/lib/brainshift
EXPOSE 18944
VOLUME /var/lib/brainshift
# `docker stop` sends SIGTERM: jobs are cancelled, files closed, exit 0.
STOPSIGNAL SIGTERM
# Asks the daemon for its GET_STATUS answer on the port of CMD (change both together).
HEALTHCHECK --interval=30s --timeout=10s --start-period=60s --retries=3 \
  CMD ["brainshift", "status", "--to", "127.0.0.1:18944", "--timeout-ms", "5000"]
ENTRYPOINT ["brainshift", "serve"]
CMD ["--bind", "0.0.0.0", "--port", "18944", "--store", "/var/lib/brainshift"]
