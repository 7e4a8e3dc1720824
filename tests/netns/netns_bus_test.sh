#!/usr/bin/env bash
# Two processes exchange messages over udpm (ttl=0) inside a private network namespace made here.
# usage: netns_bus_test.sh BUS_PEER
set -euo pipefail
source "$(dirname "$(readlink -f "$0")")/netns.sh"
peer=$1
n=500
out=$(mktemp)
trap 'rm -f "$out"' EXIT
"$peer" sub "$RIGRECON_UDPM_URL" TAGS_cam0 $n 20 > "$out" &
sub=$!
for _ in $(seq 100); do grep -q ready "$out" && break; sleep 0.05; done
"$peer" pub "$RIGRECON_UDPM_URL" TAGS_cam0 $n
status=0
wait $sub || status=$?
cat "$out"
ip route show | grep -q "224.0.0.0/4 dev lo" || { echo "multicast route missing"; exit 1; }
if [[ $status -eq 0 ]]; then echo "1 passed, 0 failed"; else echo "0 passed, 1 failed"; fi
exit $status
