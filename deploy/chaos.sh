#!/usr/bin/env bash
# A seeded chaos soak of the containerised fleet: brings the compose fleet
# up under its own project (deploy/up.sh), sends a stream of random
# missions for M minutes and injects a random fault every ~15 s (kill -9
# of an agent's program, docker pause for 0.8-1.6 s, a network cut of
# 2-5 s, 5 % packet loss for 30 s, a gateway restart), then checks every
# mission against the world's record and the eight task tables against
# each other. The same seed draws the same missions and faults.
#
#   deploy/chaos.sh --seed 7 --minutes 10
#   deploy/chaos.sh --scenarios kill3,quorum     the suite's scenarios instead
#
# Needs the release build (cargo build --release --workspace).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/target/release/container-chaos"
if [ ! -x "$bin" ]; then
  echo "== building container-chaos (cargo build --release -p flotilla-tests)"
  (cd "$root" && cargo build --release --workspace)
fi
if [[ " $* " == *" --scenarios "* ]]; then
  exec "$bin" "$@"
fi
exec "$bin" --soak "$@"
