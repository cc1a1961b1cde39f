# brainshift on Debian 12, installed through the same setup script as the README and CI.
# (No Docker engine runs on the development machines: keep this file thin.)
FROM debian:12
COPY . /opt/brainshift
WORKDIR /opt/brainshift
RUN scripts/setup.sh && scripts/build.sh
# Until the daemon lands (its issue), the container runs the engine benchmark.
CMD ["build/cli/brainshift", "bench", "engine", "--sizes", "1000,5000"]
