#!/usr/bin/env bash
# Stops and removes the containerised fleet. The gateway's store volume is
# kept (missions survive); `deploy/down.sh -v` removes it too.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
files=(-f "$here/docker-compose.yml")
# FLOTILLA_SITES=2: the two-site fleet of docker-compose.sites.yml.
[ "${FLOTILLA_SITES:-1}" = 2 ] && files+=(-f "$here/docker-compose.sites.yml")
docker-compose "${files[@]}" -p "${FLOTILLA_PROJECT:-flotilla}" down "$@"
