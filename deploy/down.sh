#!/usr/bin/env bash
# Stops and removes the containerised fleet. The gateway's store volume is
# kept (missions survive); `deploy/down.sh -v` removes it too.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
docker-compose -f "$here/docker-compose.yml" -p "${FLOTILLA_PROJECT:-flotilla}" down "$@"
