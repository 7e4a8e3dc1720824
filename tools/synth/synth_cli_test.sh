#!/bin/sh
# rigrecon-synth end to end: a short small-preset render writes every documented file; bad options exit 2.
set -eu
BIN="${RIGRECON_BIN:?}/rigrecon-synth"
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
"$BIN" --out "$OUT/rig" --preset small --duration 1 --drop 0.2 --clock-offsets 0,10,20,30 --quiet
for f in groundtruth.json observations.json rig.yaml synth_info.json cam0.yaml cam3/timestamps.txt cam3/frame_000000.png; do
  [ -s "$OUT/rig/$f" ] || { echo "missing $f"; exit 1; }
done
grep -q '"format": "rigrecon.groundtruth/1"' "$OUT/rig/groundtruth.json" || grep -q '"format":"rigrecon.groundtruth/1"' "$OUT/rig/groundtruth.json"
pngs=$(ls "$OUT/rig/cam1" | grep -c '^frame_.*\.png$')
stamps=$(wc -l < "$OUT/rig/cam1/timestamps.txt")
[ "$pngs" -eq "$stamps" ] || { echo "cam1: $pngs images but $stamps timestamps"; exit 1; }
rc=0; "$BIN" --out "$OUT/bad" --fps 0 --quiet 2>/dev/null || rc=$?
[ "$rc" -eq 2 ] || { echo "bad option: exit $rc, expected 2"; exit 1; }
rc=0; "$BIN" --out "$OUT/bad" --preset nope --quiet 2>/dev/null || rc=$?
[ "$rc" -eq 2 ] || { echo "bad preset: exit $rc, expected 2"; exit 1; }
echo "rigrecon-synth CLI OK"
