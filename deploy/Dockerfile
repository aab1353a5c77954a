# One image for every Flotilla service: the release binaries built on the
# host (`deploy/stage.sh` copies them into the build context), the shipped
# scenarios and the fleet file. Which program a container runs is the
# compose service's `command`.
#
# BASE defaults to what a connected user pulls; where no registry can be
# reached, `deploy/base-image.sh` builds the same Debian bookworm locally
# (debootstrap, `docker import`) and `deploy/up.sh` passes it as BASE.
# The binaries link against the host's glibc: build them on bookworm (or
# an older glibc) for this base.
ARG BASE=debian:bookworm-slim
FROM ${BASE}
COPY bin/ /usr/local/bin/
COPY share/ /opt/flotilla/
# Nobody needs root inside: the world, the agents and the gateway only
# talk Zenoh; the gateway's store is the one volume (/var/lib/flotilla).
RUN useradd --system --uid 10001 --home /var/lib/flotilla flotilla \
    && mkdir -p /var/lib/flotilla && chown flotilla /var/lib/flotilla
USER flotilla
WORKDIR /var/lib/flotilla
ENV RUST_LOG=info,zenoh=warn
