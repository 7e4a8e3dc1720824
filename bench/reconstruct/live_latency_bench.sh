#!/usr/bin/env bash
# Live latency of rigrecon-reconstruct over udpm inside a private network namespace: 4 cameras x 30 fps of
# synthetic tag frames in real time (reconstruct_live_feeder), the service with the rig's default window
# (F 60, S 10, history 600). Prints the service's own summary (latency exposure -> publish p50/p99 and window
# time p50/p99) and the last RECONSTRUCT_STATUS counters.
# usage: [NO_REFPLANE=1] [CLOCK_ESTIMATE=1] bench/reconstruct/live_latency_bench.sh BUILD_DIR [DURATION_S]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
source "$root/tests/netns/netns.sh"
build=$(readlink -f "$1")
duration=${2:-30}
dir=$(mktemp -d)
[[ -n "${KEEP_DIR:-}" ]] && echo "results kept in $dir" >&2 || trap 'rm -rf "$dir"' EXIT
"$build/tests/reconstruct_make_scene" --out "$dir" --duration 1 --window 60 --step 10 --noise 0.5 \
  --lcm-url "$RIGRECON_UDPM_URL" >/dev/null
sed -i 's/keyframe_history: .*/keyframe_history: 600/' "$dir/rig.yaml"
# NO_REFPLANE=1: without the reference tag (planar solver only).
[[ "${NO_REFPLANE:-0}" == 1 ]] && sed -i '/reference_id:/d' "$dir/rig.yaml"
# CLOCK_ESTIMATE=1: with the live clock-offset estimation (reconstruct.clock.estimate; the scene's rig is told
# the true offsets, so it is off there by default).
[[ "${CLOCK_ESTIMATE:-0}" == 1 ]] && sed -i -E 's/^( *)estimate: false/\1estimate: true/' "$dir/rig.yaml"
"$build/bin/rigrecon-reconstruct" --config "$dir/rig.yaml" --out-log "$dir/results.lcm" 2>"$dir/service.log" &
pid=$!
sleep 0.3
"$build/bench/reconstruct_live_feeder" --lcm-url "$RIGRECON_UDPM_URL" --duration "$duration"
sleep 0.5
kill -TERM $pid
wait $pid
grep -E "stopped|listening" "$dir/service.log"
echo "clock estimates logged: $(grep -cE 'clock offsets (applied|not applied)' "$dir/service.log" || true)"
