#!/usr/bin/env bash
# Live latency of rigrecon-reconstruct over udpm inside a private network namespace: 4 cameras x 30 fps of
# synthetic tag frames in real time (reconstruct_live_feeder), the service with the rig's default window
# (F 60, S 10, history 600). Prints the service's own summary (latency exposure -> publish p50/p99 and window
# time p50/p99) and the last RECONSTRUCT_STATUS counters.
# usage: [NO_REFPLANE=1] [CLOCK_ESTIMATE=1] [SOLVER_THREADS=N] [REFINE_BUDGET_MS=X] [BACKGROUND_NICE=N] [RIG=table [OFFSETS_US=N]] bench/reconstruct/live_latency_bench.sh BUILD_DIR [DURATION_S]
# RIG=table: the realistic rig instead (rigrecon-synth --preset table, observations with 0.2 px noise, no images:
# 4 calibrated perspective cameras, the service in the perspective model, live clock estimation on as configured);
# OFFSETS_US=N renders clock offsets uniform in +-N us that the service is not told.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
source "$root/tests/netns/netns.sh"
build=$(readlink -f "$1")
duration=${2:-30}
dir=$(mktemp -d)
[[ -n "${KEEP_DIR:-}" ]] && echo "results kept in $dir" >&2 || trap 'rm -rf "$dir"' EXIT
feeder_args=()
if [[ "${RIG:-}" == table ]]; then
  synth=("$build/bin/rigrecon-synth" --out "$dir/rig" --preset table --duration "$duration" --noise 0.2 --no-images --quiet)
  [[ -n "${OFFSETS_US:-}" ]] && synth+=(--random-clock-offset "$OFFSETS_US")
  "${synth[@]}" >/dev/null
  sed -E -e "s#^( *url:).*#\1 \"$RIGRECON_UDPM_URL\"#" -e 's/^( *clock_offset_us:).*/\1 0/' "$dir/rig/rig.yaml" > "$dir/rig.yaml"
  cp "$dir"/rig/cam*.yaml "$dir/"
  feeder_args=(--observations "$dir/rig/observations.json" --config "$dir/rig.yaml")
else
  "$build/tests/reconstruct_make_scene" --out "$dir" --duration 1 --window 60 --step 10 --noise 0.5 \
    --lcm-url "$RIGRECON_UDPM_URL" >/dev/null
fi
sed -i 's/keyframe_history: .*/keyframe_history: 600/' "$dir/rig.yaml"
# SOLVER_THREADS=N: reconstruct.live_solver_threads (threads of a perspective window's bundle adjustment).
[[ -n "${SOLVER_THREADS:-}" ]] && sed -i "s/^reconstruct:\$/reconstruct:\n  live_solver_threads: $SOLVER_THREADS/" "$dir/rig.yaml"
# REFINE_BUDGET_MS=X: reconstruct.live_refine_budget_ms (wall-clock budget of a window's refinement).
[[ -n "${REFINE_BUDGET_MS:-}" ]] && sed -i "s/^reconstruct:\$/reconstruct:\n  live_refine_budget_ms: $REFINE_BUDGET_MS/" "$dir/rig.yaml"
# BACKGROUND_NICE=N: reconstruct.live_background_nice (priority of the reference-plane and clock threads).
[[ -n "${BACKGROUND_NICE:-}" ]] && sed -i "s/^reconstruct:\$/reconstruct:\n  live_background_nice: $BACKGROUND_NICE/" "$dir/rig.yaml"
# NO_REFPLANE=1: without the reference tag (planar solver only).
[[ "${NO_REFPLANE:-0}" == 1 ]] && sed -i '/reference_id:/d' "$dir/rig.yaml"
# CLOCK_ESTIMATE=1: with the live clock-offset estimation (reconstruct.clock.estimate; the scene's rig is told
# the true offsets, so it is off there by default).
[[ "${CLOCK_ESTIMATE:-0}" == 1 ]] && sed -i -E 's/^( *)estimate: false/\1estimate: true/' "$dir/rig.yaml"
"$build/bin/rigrecon-reconstruct" --config "$dir/rig.yaml" --out-log "$dir/results.lcm" 2>"$dir/service.log" &
pid=$!
# The hypervisor's steal time over the run (/proc/stat, all CPUs; USER_HZ ticks): a stolen vCPU stalls whatever
# runs on it, and on a 2-vCPU VM a few tens of ms stolen in one second are a window's latency.
steal() { awk '/^cpu /{print $9}' /proc/stat; }
( prev=$(steal); worst=0; while kill -0 $pid 2>/dev/null; do sleep 1; now=$(steal)
    (( now - prev > worst )) && worst=$((now - prev)); prev=$now; echo $worst > "$dir/steal_worst"; done ) &
sampler=$!
steal0=$(steal)
sleep 0.3
"$build/bench/reconstruct_live_feeder" --lcm-url "$RIGRECON_UDPM_URL" --duration "$duration" "${feeder_args[@]}"
sleep 0.5
kill -TERM $pid
wait $pid
wait $sampler 2>/dev/null || true
hz=$(getconf CLK_TCK)
grep -E "stopped|listening" "$dir/service.log"
echo "host steal during the run: $(( ($(steal) - steal0) * 1000 / hz )) ms in all, at most $(( $(cat "$dir/steal_worst" 2>/dev/null || echo 0) * 1000 / hz )) ms in one second"
echo "clock estimates logged: $(grep -cE 'clock offsets (applied|not applied)' "$dir/service.log" || true)"
