#!/usr/bin/env bash
# Four rigrecon-capture daemons play four image folders at the recorded rate over udpm (ttl=0) inside a private
# network namespace made here; a subscriber records every tag_frame_t. One daemon is killed with SIGKILL
# mid-stream and restarted: its seq restarts at 0 and all its frames then arrive in order.
# usage: capture_netns_test.sh HELPER RIGRECON_CAPTURE
set -euo pipefail
source "$(dirname "$(readlink -f "$0")")/../netns/netns.sh"
helper=$1
capture=$2
url=$RIGRECON_UDPM_URL
n=60
fps=30
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cams="cam0 cam1 cam2 cam3"
for cam in $cams; do "$helper" frames "$tmp/$cam" $n 320 240 $fps; done

"$helper" subscribe "$url" "$tmp/rx.txt" 60 > "$tmp/sub.out" &
sub=$!
for _ in $(seq 100); do grep -q ready "$tmp/sub.out" && break; sleep 0.05; done

declare -A pid
start() {  # camera: starts its daemon in the background, pid in pid[camera]
  "$capture" --camera "$1" --backend images --source "$tmp/$1" --timestamps "$tmp/$1/timestamps.txt" \
    --rate realtime --once --lcm-url "$url" --status-period 0.2 --log-level warn > /dev/null 2>> "$tmp/$1.log" &
  pid[$1]=$!
}
for cam in $cams; do start $cam; done

# Kill cam3 mid-stream, once the subscriber has seen 15 of its 60 frames.
for _ in $(seq 200); do [[ $(grep -c '^cam3 ' "$tmp/rx.txt" || true) -ge 15 ]] && break; sleep 0.02; done
kill -KILL "${pid[cam3]}"
wait "${pid[cam3]}" 2>/dev/null || true
start cam3

status=0
for cam in $cams; do
  if ! wait "${pid[$cam]}"; then echo "FAIL: $cam exited non-zero"; cat "$tmp/$cam.log"; status=1; fi
done
sleep 0.3
kill -TERM $sub
wait $sub || status=1
"$helper" check "$tmp/rx.txt" $n $cams --restarted cam3 || status=1
if [[ $status -eq 0 ]]; then echo "1 passed, 0 failed"; else echo "0 passed, 1 failed"; fi
exit $status
