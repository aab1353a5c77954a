#!/usr/bin/env bash
# Brings the containerised fleet up: stages the binaries, builds the image
# (on a local bookworm base where debian:bookworm-slim cannot be pulled),
# starts the compose fleet and waits until the eight agents hold a quorum.
#
#   deploy/up.sh                 FLOTILLA_BASE=debian:bookworm-slim to use the registry's base
#   FLOTILLA_SITES=2 deploy/up.sh   two sites joined by two linked routers
#                                   (docker-compose.sites.yml)
#
# Then, from the host (the router demands a password: deploy/secrets.sh
# wrote the operator's):
#   export FLOTILLA_ZENOH_USER=operator FLOTILLA_ZENOH_PASSWORD_FILE=deploy/secrets/operator.password
#   ./target/release/flotilla mission "Go to the kitchen" --connect tcp/127.0.0.1:7447 --fleet docker
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
export FLOTILLA_FLEET="${FLOTILLA_FLEET:-docker}"
export FLOTILLA_PORT="${FLOTILLA_PORT:-7447}"
if [ -z "${FLOTILLA_BASE:-}" ]; then
  if docker image inspect debian:bookworm-slim >/dev/null 2>&1; then
    export FLOTILLA_BASE=debian:bookworm-slim
  else
    # Try the registry once; where nothing can be pulled, build it here.
    if timeout 20 docker pull -q debian:bookworm-slim >/dev/null 2>&1; then
      export FLOTILLA_BASE=debian:bookworm-slim
    else
      echo "== debian:bookworm-slim cannot be pulled: building a local base"
      "$here/base-image.sh" flotilla/bookworm-base:local
      export FLOTILLA_BASE=flotilla/bookworm-base:local
    fi
  fi
fi
if [ "$FLOTILLA_BASE" = flotilla/bookworm-base:local ]; then
  "$here/base-image.sh" "$FLOTILLA_BASE"   # at once when it is there already
fi
"$here/secrets.sh"
"$here/stage.sh"
compose=(docker-compose -f "$here/docker-compose.yml")
case "${FLOTILLA_SITES:-1}" in
  1) ;;
  2) compose+=(-f "$here/docker-compose.sites.yml") ;;
  *) echo "FLOTILLA_SITES must be 1 or 2, not ${FLOTILLA_SITES}" >&2; exit 2 ;;
esac
compose+=(-p "${FLOTILLA_PROJECT:-flotilla}")
echo "== building flotilla/fleet:local on $FLOTILLA_BASE"
"${compose[@]}" build -q
echo "== starting the fleet ($FLOTILLA_FLEET)"
"${compose[@]}" up -d
cli="$root/target/release/flotilla"
# The host speaks to the fleet as the operator identity (deploy/secrets.sh).
export FLOTILLA_ZENOH_USER=operator FLOTILLA_ZENOH_PASSWORD_FILE="$here/secrets/operator.password"
deadline=$((SECONDS + 90))
echo "== waiting for the eight agents to hold a quorum"
until out="$("$cli" status --connect "tcp/127.0.0.1:$FLOTILLA_PORT" --fleet "$FLOTILLA_FLEET" 2>/dev/null)" \
  && grep -q '^agents (8 heard)' <<<"$out" \
  && grep -q '^missions (' <<<"$out" \
  && ! grep -q 'NoQuorum' <<<"$out"; do
  if [ $SECONDS -ge $deadline ]; then
    echo "the fleet did not reach quorum in 90 s; last status:" >&2
    echo "${out:-<no answer>}" >&2
    "${compose[@]}" ps >&2
    exit 1
  fi
  sleep 2
done
echo "$out"
echo "== fleet up: send missions as the operator with"
echo "   export FLOTILLA_ZENOH_USER=operator FLOTILLA_ZENOH_PASSWORD_FILE=$here/secrets/operator.password"
echo "   $cli mission \"Go to the kitchen\" --connect tcp/127.0.0.1:$FLOTILLA_PORT --fleet $FLOTILLA_FLEET"
