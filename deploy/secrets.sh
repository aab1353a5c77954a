#!/usr/bin/env bash
# Generates the fleet's Zenoh credentials in deploy/secrets/ (gitignored,
# never copied into an image): one random password per identity and the
# router's `user:password` dictionary. The identities are those of
# flotilla_protocol::acl: world, gateway, operator, agent-<id> for each
# agent of the fleet file, and router (what a linked site's router
# presents: deploy/docker-compose.sites.yml). Existing secrets are kept; `--force` renews them.
#
#   deploy/secrets.sh [--force] [FLEET_FILE]      (default agent/fleet.json)
#
# Containers read their password from a read-only bind mount of
# secrets/<identity>.password; the router reads secrets/credentials. An
# operator on the host uses the operator identity:
#   export FLOTILLA_ZENOH_USER=operator FLOTILLA_ZENOH_PASSWORD_FILE=deploy/secrets/operator.password
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
force=0
if [ "${1:-}" = --force ]; then force=1; shift; fi
fleet_file="${1:-$here/../agent/fleet.json}"
dir="$here/secrets"
ids="$(grep -oE '"id": *"[^"]+"' "$fleet_file" | sed -E 's/.*"([^"]+)"$/\1/')"
[ -n "$ids" ] || { echo "no agent ids in $fleet_file" >&2; exit 1; }
users="world gateway operator router $(for i in $ids; do printf 'agent-%s ' "$i"; done)"
if [ -f "$dir/credentials" ] && [ "$force" = 0 ]; then
  complete=1
  for user in $users; do
    grep -q "^$user:" "$dir/credentials" && [ -f "$dir/$user.password" ] || complete=0
  done
  if [ "$complete" = 1 ]; then
    echo "== Zenoh credentials present in $dir (--force to renew)"
    exit 0
  fi
  echo "== Zenoh credentials in $dir lack an identity: renewing them all"
fi
umask 077
rm -rf "$dir"
mkdir -p "$dir"
: > "$dir/credentials"
for user in $users; do
  pw="$(head -c 24 /dev/urandom | base64 | tr -d '/+=' | head -c 28)"
  printf '%s\n' "$pw" > "$dir/$user.password"
  printf '%s:%s\n' "$user" "$pw" >> "$dir/credentials"
done
# The containers run as uid 10001 (deploy/Dockerfile) and read theirs
# through bind mounts: give them to that uid where we may, else make them
# readable (the directory itself stays private to this user). The
# operator's stays this user's.
for f in "$dir"/*; do
  [ "$f" = "$dir/operator.password" ] && continue
  chown 10001:10001 "$f" 2>/dev/null || chmod 644 "$f"
done
chmod 700 "$dir"
echo "== Zenoh credentials for $(wc -l < "$dir/credentials") identities written to $dir"
