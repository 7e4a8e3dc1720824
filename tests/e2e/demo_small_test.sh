#!/usr/bin/env bash
# A shorter end-to-end run of the demo pipeline (tools/demo --preset small): render, four capture daemons,
# the reconstruction service and the recorder over udpm in a private network namespace, then scoring against
# the ground truth with the demo's documented bounds. Also replays the recorded log in-process twice and
# checks that the results are byte-identical.
# usage: demo_small_test.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$1 build=$2
out="$build/e2e-demo-small"
export RIGRECON_BIN="$build/bin"   # the programs of the tree this test was built in (any build directory)
rm -rf "$out"
status=0
# 15 s: the live clock estimate (offsets untold) restarts the reconstruction a few seconds in; at 10 fps a 9 s run
# left 3-4 windows after it and failed its bounds once on a loaded machine (fresh clone of ba03572, ctest -j2).
"$src/tools/demo" --preset small --duration 15 --no-build --out "$out" || status=$?
for f in planar_result.json groundtruth.json demo.lcm topview.png points.ply summary.json log_summary.json; do
  [[ -s "$out/$f" ]] || { echo "missing $out/$f"; status=1; }
done
# Replay determinism on the recorded log.
bin="$build/bin"
"$bin/rigrecon-reconstruct" --config "$out/rig/rig.yaml" --replay "$out/demo.lcm" --out-json "$out/replay1.json" \
  --out-log "$out/replay1.lcm" --log-level warn
"$bin/rigrecon-reconstruct" --config "$out/rig/rig.yaml" --replay "$out/demo.lcm" --out-json "$out/replay2.json" \
  --out-log "$out/replay2.lcm" --log-level warn
if cmp -s "$out/replay1.json" "$out/replay2.json" && cmp -s "$out/replay1.lcm" "$out/replay2.lcm"; then
  echo "replay: two runs byte-identical ($(stat -c %s "$out/replay1.lcm") bytes of result messages)"
else
  echo "replay: runs differ"; status=1
fi
if [[ $status -eq 0 ]]; then echo "1 passed, 0 failed"; else echo "0 passed, 1 failed"; fi
exit $status
