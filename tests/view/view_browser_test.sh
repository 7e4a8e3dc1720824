#!/usr/bin/env bash
# rigrecon-view on a recorded log (synthetic rig: tags log + the results rigrecon-reconstruct --replay wrote
# from it), served on 127.0.0.1 inside a private network namespace, loaded in headless Chromium: the DOM after
# the page's script ran must hold the four cameras (table rows and top view), a trajectory, the per-window
# latency plot, the service state and the WebSocket open; a screenshot is saved to OUT_DIR/view.png.
# usage: view_browser_test.sh MAKE_SCENE RIGRECON_RECONSTRUCT RIGRECON_VIEW OUT_DIR
set -euo pipefail
source "$(dirname "$(readlink -f "$0")")/../netns/netns.sh"
make_scene=$1 recon=$2 view=$3 out=$4
browser=$(command -v chromium || command -v chromium-browser || true)
if [[ -z "$browser" ]]; then
  echo "SKIPPED: no chromium on PATH (Debian package chromium; tools/bootstrap installs it)"
  exit 0
fi
rm -rf "$out"
mkdir -p "$out"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT
fail=0
check() { if eval "$2"; then echo "ok: $1"; else echo "FAILED: $1"; fail=1; fi; }

"$make_scene" --out "$out" --duration 6 --noise 0.3 --seed 5 >/dev/null
"$recon" --config "$out/rig.yaml" --replay "$out/tags.lcm" --out-log "$out/results.lcm" --log-level warn
port=18088
"$view" --config "$out/rig.yaml" --replay "$out/tags.lcm" --replay "$out/results.lcm" --speed 20 \
  --listen "127.0.0.1:$port" > "$out/view.log" 2>&1 &
pids+=($!)
for _ in $(seq 50); do
  (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null && break
  sleep 0.1
done
sleep 1.5   # 6 s of log at 20x: the replay is over, the state is final
state=$(python3 -c "import urllib.request,sys; sys.stdout.write(urllib.request.urlopen('http://127.0.0.1:$port/state.json').read().decode())")
check "state.json is rigrecon.view_state/1" "grep -q '\"format\":\"rigrecon.view_state/1\"' <<<\"\$state\""

chrome=(--headless --no-sandbox --disable-gpu --disable-dev-shm-usage --no-first-run --user-data-dir="$out/profile"
        --window-size=1300,1250 --virtual-time-budget=4000)
timeout 60 "$browser" "${chrome[@]}" --dump-dom "http://127.0.0.1:$port/" > "$out/dom.html" 2> "$out/chromium.log" || true
timeout 60 "$browser" "${chrome[@]}" --screenshot="$out/view.png" "http://127.0.0.1:$port/" >> "$out/chromium.log" 2>&1 || true
dom="$out/dom.html"
rows=$(grep -o 'class="camera-row"' "$dom" | wc -l)
check "four camera rows in the table ($rows)" "[[ $rows -eq 4 ]]"
check "top view draws four cameras" "grep -q 'id=\"topview\"[^>]*data-cameras=\"4\"' '$dom'"
traj=$(grep -o 'data-trajectory-points="[0-9]*"' "$dom" | grep -o '[0-9]*' || echo 0)
check "top view draws a trajectory ($traj samples)" "[[ ${traj:-0} -gt 50 ]]"
lat=$(grep -o 'data-latency-samples="[0-9]*"' "$dom" | grep -o '[0-9]*' || echo 0)
check "latency plot has windows ($lat)" "[[ ${lat:-0} -gt 5 ]]"
check "service state shown" "grep -q 'id=\"service-state\"' '$dom'"
check "WebSocket connected" "grep -q 'data-websocket=\"open\"' '$dom'"
check "reference-plane panel filled" "grep -q 'id=\"refplane\"[^>]*data-points=\"[1-9]' '$dom'"
check "status messages listed" "grep -q 'class=\"message\"' '$dom'"
check "screenshot saved ($out/view.png)" "[[ -s '$out/view.png' ]]"
[[ $fail -eq 0 ]] || { echo "--- view.log"; cat "$out/view.log"; echo "--- chromium.log"; tail -20 "$out/chromium.log"; }
[[ $fail -eq 0 ]] && echo "all passed" || echo "some FAILED"
exit $fail
