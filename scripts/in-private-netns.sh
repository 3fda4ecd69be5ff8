#!/usr/bin/env bash
# Runs a command inside a new, private network namespace whose only interface
# is loopback, with multicast enabled and 224.0.0.0/4 routed on it, so that
# DDS discovery works and no packet can leave the machine (DESIGN.md, "Tests
# and the network").
#   scripts/in-private-netns.sh COMMAND [ARGS...]
set -euo pipefail
if [ "$#" -eq 0 ]; then
  echo "usage: in-private-netns.sh COMMAND [ARGS...]" >&2
  exit 2
fi
if [ -n "${SWARM_IN_PRIVATE_NETNS:-}" ]; then
  exec "$@"  # already inside one
fi
as_root=()
[ "$(id -u)" -eq 0 ] || as_root=(sudo --preserve-env)
exec "${as_root[@]}" unshare --net -- bash -c '
  set -e
  ip link set lo up
  ip link set lo multicast on
  ip route add 224.0.0.0/4 dev lo
  export SWARM_IN_PRIVATE_NETNS=1
  exec "$@"' in-private-netns "$@"
