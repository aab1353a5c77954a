#!/usr/bin/env bash
# Builds a local Debian bookworm base image where no registry can be
# reached: debootstrap --variant=minbase from the Debian mirror this
# machine's apt already uses, stripped of docs and caches, then imported
# with `docker import`. Equivalent to debian:bookworm-slim for our
# binaries (same glibc as a bookworm host). About a minute, ~75 MB.
#
#   deploy/base-image.sh [TAG]      (default flotilla/bookworm-base:local)
#
# A connected user needs none of this: the Dockerfile's default BASE is
# debian:bookworm-slim.
set -euo pipefail
tag="${1:-flotilla/bookworm-base:local}"
# One build at a time (CI starts one in the background while it compiles;
# a test's deploy/up.sh then waits for it here and finds the image).
exec 9>"${TMPDIR:-/tmp}/flotilla-base-image.lock"
flock 9
if docker image inspect "$tag" >/dev/null 2>&1; then
  echo "== base image $tag already present"
  exit 0
fi
if ! command -v debootstrap >/dev/null; then
  echo "== installing debootstrap (apt)"
  apt-get install -y -qq debootstrap >/dev/null
fi
mirror="$(grep -hoE 'https?://[^ ]+/debian/?$' /etc/apt/sources.list.d/*.sources /etc/apt/sources.list 2>/dev/null | head -n1 || true)"
mirror="${mirror:-http://deb.debian.org/debian}"
dir="$(mktemp -d /tmp/flotilla-rootfs.XXXXXX)"
trap 'rm -rf "$dir"' EXIT
echo "== debootstrap bookworm from $mirror"
debootstrap --variant=minbase bookworm "$dir" "$mirror" >/dev/null
rm -rf "$dir"/usr/share/{doc,man,info,locale} "$dir"/var/cache/apt/* "$dir"/var/lib/apt/lists/*
echo "== docker import as $tag"
tar -C "$dir" -c . | docker import - "$tag" >/dev/null
docker image ls "$tag"
