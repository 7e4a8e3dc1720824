#!/usr/bin/env bash
# Live service over udpm (ttl=0) inside a private network namespace: rigrecon-reconstruct listens, rigrecon-
# record records the rig's channels with lcm-logger, rigrecon-replay plays a synthetic tags log at real
# time; SIGTERM stops the service within a second with its JSON written; the log lcm-logger recorded replays
# in-process. Then the recorded log (tags AND the results of the first service) is replayed twice into a fresh
# service with the default rigrecon-replay: only the TAGS_ channels play (no old results mixed in), the second
# play starts a new reconstruction (a log line) instead of being dropped as time_backwards, and the latency is
# measured against the replayed clock.
# usage: live_netns_test.sh MAKE_SCENE RIGRECON_RECONSTRUCT TOOLS_DIR
set -euo pipefail
source "$(dirname "$(readlink -f "$0")")/../netns/netns.sh"
make_scene=$1 recon=$2 tools=$3
export RIGRECON_BIN="$(dirname "$recon")"
dir=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$dir"; }
trap cleanup EXIT
fail=0
check() { if eval "$2"; then echo "ok: $1"; else echo "FAILED: $1"; fail=1; fi; }

"$make_scene" --out "$dir" --duration 5 --lcm-url "$RIGRECON_UDPM_URL" --prefix LIVE_ >/dev/null
"$recon" --config "$dir/rig.yaml" --out-json "$dir/live.json" --log-level warn & recon_pid=$!
pids+=($recon_pid)
"$tools/rigrecon-record" --config "$dir/rig.yaml" --force "$dir/recorded.lcm" & rec_pid=$!
pids+=($rec_pid)
sleep 0.5
"$tools/rigrecon-replay" --config "$dir/rig.yaml" "$dir/tags.lcm"
sleep 1.2   # at least one status period after the last frame
t0=$(date +%s%N)
kill -TERM $recon_pid
set +e
wait $recon_pid
code=$?
set -e
stop_ms=$(( ($(date +%s%N) - t0) / 1000000 ))
kill -INT $rec_pid
wait $rec_pid || true
# 1 s is the target (4 ms measured on an idle machine); 3 s leaves room for a window in progress on a loaded one.
check "service exits 0 on SIGTERM (code $code) within 3 s (${stop_ms} ms)" "[[ $code -eq 0 && $stop_ms -lt 3000 ]]"
check "live JSON written" "grep -q '\"format\": \"rigrecon.planar_result/1\"' '$dir/live.json'"
check "recorder saw the tags" "[[ \$(grep -a -c LIVE_TAGS_cam0 '$dir/recorded.lcm') -gt 100 ]]"
check "recorder saw the results" \
  "[[ \$(grep -a -c LIVE_PLANAR_MOTION '$dir/recorded.lcm') -gt 0 && \$(grep -a -c LIVE_RECONSTRUCT_STATUS '$dir/recorded.lcm') -gt 2 ]]"
# lcm-logger's log works with --replay (it also holds our result channels, which the replay ignores).
"$recon" --config "$dir/rig.yaml" --replay "$dir/recorded.lcm" --out-json "$dir/replayed.json" --log-level warn
check "lcm-logger's log replays in-process" "grep -q '\"format\": \"rigrecon.planar_result/1\"' '$dir/replayed.json'"
# (Live results are not compared with the replay: udpm and wall-clock pacing are lossy, docs/architecture.md §7.)

stat() { "$RIGRECON_BIN/rigrecon-logstat" "$1" --channel-prefix LIVE_ | python3 -c "import json,sys; j=json.load(sys.stdin); print($2)"; }
first=$(stat "$dir/recorded.lcm" "j['planar_messages']")   # windows of the first service (solved or not)
"$recon" --config "$dir/rig.yaml" --log-level info 2> "$dir/service2.log" & recon_pid=$!
pids+=($recon_pid)
"$tools/rigrecon-record" --config "$dir/rig.yaml" --force "$dir/second.lcm" & rec_pid=$!
pids+=($rec_pid)
sleep 0.5
"$tools/rigrecon-replay" --config "$dir/rig.yaml" "$dir/recorded.lcm"
"$tools/rigrecon-replay" --config "$dir/rig.yaml" "$dir/recorded.lcm"
sleep 1.2
kill -TERM $recon_pid; wait $recon_pid || true
kill -INT $rec_pid; wait $rec_pid || true
second=$(stat "$dir/second.lcm" "j['planar_messages']")
backwards=$(stat "$dir/second.lcm" "j.get('reconstruct_status', {}).get('rejected', {}).get('time_backwards', 0)")
# Two plays solve about twice the first service's windows; replaying the recorded results too would add them.
check "both plays made windows and no recorded result was replayed ($second windows, first service $first)" \
  "[[ $first -gt 3 && $second -ge $(( 3 * first / 2 )) && $second -le $(( 5 * first / 2 )) ]]"
check "the second play started a new reconstruction (log line)" "grep -q 'starting a new reconstruction' '$dir/service2.log'"
check "few frames rejected as time_backwards ($backwards)" "[[ $backwards -lt 20 ]]"
p99=$(stat "$dir/second.lcm" "int(j.get('reconstruct_status', {}).get('latency_ms_p99', 1e9))")
check "latency against the replayed clock (p99 $p99 ms)" "[[ $p99 -lt 2000 ]]"
[[ $fail -eq 0 ]] && echo "all passed" || echo "some FAILED"
exit $fail
