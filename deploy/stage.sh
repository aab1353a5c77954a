#!/usr/bin/env bash
# Stages the build context of deploy/Dockerfile in deploy/context/: the
# release binaries (built here if missing), the scenarios, the fleet
# file and the learned policy (models/vla-v3.*, for `agent --policy vla
# --model /opt/flotilla/models/vla-v3.json`). Only what the image needs travels to the Docker daemon.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
ctx="$root/deploy/context"
bins=(sim-world agent fleet-coordinator flotilla)
missing=0
for b in "${bins[@]}"; do [ -x "$root/target/release/$b" ] || missing=1; done
if [ "$missing" = 1 ]; then
  echo "== building the release binaries (cargo build --release)"
  (cd "$root" && cargo build --release -p flotilla-sim-world -p flotilla-agent -p flotilla-fleet-coordinator -p flotilla-cli)
fi
rm -rf "$ctx"
mkdir -p "$ctx/bin" "$ctx/share/scenarios" "$ctx/share/models"
for b in "${bins[@]}"; do cp "$root/target/release/$b" "$ctx/bin/"; done
strip "$ctx"/bin/* 2>/dev/null || true
cp "$root"/sim-world/scenarios/*.json "$ctx/share/scenarios/"
cp "$root/agent/fleet.json" "$ctx/share/fleet.json"
cp "$root"/models/vla-v3.onnx "$root"/models/vla-v3.json "$ctx/share/models/"
cp "$root/deploy/Dockerfile" "$ctx/Dockerfile"
du -sh "$ctx" | awk '{print "== build context staged: " $1}'
