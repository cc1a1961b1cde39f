# brainshift on Debian 12, installed through the same setup script as the README and CI
# (scripts/setup.sh, then scripts/build.sh). Runs the daemon bound to 0.0.0.0 inside the
# container; publish the port with `docker run -p 18944:18944 -v cases:/var/lib/brainshift`.
# (No Docker engine runs on the development machines: keep this file thin.)
FROM debian:12
COPY . /opt/brainshift
WORKDIR /opt/brainshift
RUN scripts/setup.sh && scripts/build.sh
EXPOSE 18944
VOLUME /var/lib/brainshift
# `docker stop` sends SIGTERM: jobs are cancelled, files closed, exit 0.
STOPSIGNAL SIGTERM
ENTRYPOINT ["build/cli/brainshift", "serve"]
CMD ["--bind", "0.0.0.0", "--port", "18944", "--store", "/var/lib/brainshift"]
