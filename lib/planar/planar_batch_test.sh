#!/bin/bash
# End-to-end test of the planar batch tools: generate a scene, solve it, score it; malformed input exits non-zero.
# Usage: planar_batch_test.sh BIN_DIR   (needs rigrecon-planar-scene, rigrecon-solve, rigrecon-eval built)
set -euo pipefail
BIN=${1:?bin dir}
DIR=$(mktemp -d)
trap 'rm -rf "$DIR"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

"$BIN/rigrecon-planar-scene" --observations "$DIR/obs.json" --truth "$DIR/truth.json" --cameras 3 --points 6 --frames 40 --seed 3
"$BIN/rigrecon-solve" planar --in "$DIR/obs.json" --out "$DIR/result.json" | tee "$DIR/solve.txt"
grep -q '"format": "rigrecon.planar_result/1"' "$DIR/result.json" || fail "result format tag"
grep -q '"status": "OK"' "$DIR/result.json" || fail "status OK"
"$BIN/rigrecon-eval" planar --result "$DIR/result.json" --truth "$DIR/truth.json" --json "$DIR/eval.json" | tee "$DIR/eval.txt"
grep -q "motion:" "$DIR/eval.txt" || fail "eval prints motion errors"
python3 - "$DIR/eval.json" <<'PY'
import json, sys
e = json.load(open(sys.argv[1]))
for k in ("angle_max_rad", "t_rel", "points_rel", "camera_rel"):
    assert e[k] < 1e-8, (k, e[k])
PY

# Noisy, refined.
"$BIN/rigrecon-planar-scene" --observations "$DIR/obs2.json" --truth "$DIR/truth2.json" --cameras 2 --points 8 --frames 60 --noise 1.0 --motion smooth
"$BIN/rigrecon-solve" planar --in "$DIR/obs2.json" --out "$DIR/result2.json" --refine || fail "refined smooth solve"
"$BIN/rigrecon-eval" planar --result "$DIR/result2.json" --truth "$DIR/truth2.json"

# Degenerate input: status in the file, exit code 1.
"$BIN/rigrecon-planar-scene" --observations "$DIR/obs3.json" --truth "$DIR/truth3.json" --motion translation
set +e
"$BIN/rigrecon-solve" planar --in "$DIR/obs3.json" --out "$DIR/result3.json"; rc=$?
set -e
[ "$rc" = 1 ] || fail "degenerate solve exit code $rc"
grep -q '"status": "NO_ROTATION"' "$DIR/result3.json" || fail "NO_ROTATION status"

# Malformed input: exit code 2 and a message.
echo '{"format": "rigrecon.observations/1", "cameras": [{"id": "a"}], "frames": [{"utime": 0, "camera": "b", "points": {}}]}' > "$DIR/bad.json"
set +e
"$BIN/rigrecon-solve" planar --in "$DIR/bad.json" --out "$DIR/x.json" 2> "$DIR/err.txt"; rc=$?
"$BIN/rigrecon-eval" planar --result "$DIR/obs.json" --truth "$DIR/truth.json" 2> "$DIR/err2.txt"; rc2=$?
set -e
[ "$rc" = 2 ] || fail "malformed observations exit code $rc"
grep -q "unknown camera" "$DIR/err.txt" || fail "message for malformed observations"
[ "$rc2" = 2 ] || fail "wrong format for eval exit code $rc2"
# --model perspective on cameras without K: exit 2, one line naming the camera; --model affine keeps the affine
# output (no "model" key).
set +e
"$BIN/rigrecon-solve" planar --in "$DIR/obs.json" --out "$DIR/p.json" --model perspective 2> "$DIR/err3.txt"; rc=$?
"$BIN/rigrecon-solve" planar --in "$DIR/obs.json" --out "$DIR/p.json" --model fisheye 2> "$DIR/err4.txt"; rc4=$?
set -e
[ "$rc" = 2 ] || fail "--model perspective without K exit code $rc"
grep -q "camera 'cam0' has no K" "$DIR/err3.txt" || fail "message names the camera without K: $(cat "$DIR/err3.txt")"
[ "$(grep -c error "$DIR/err3.txt")" = 1 ] || fail "one error line"
[ "$rc4" = 2 ] || fail "--model fisheye exit code $rc4"
"$BIN/rigrecon-solve" planar --in "$DIR/obs.json" --out "$DIR/a.json" --model affine > /dev/null
! grep -q '"model"' "$DIR/a.json" || fail "affine output gained a model key"
cmp -s <(grep -v solve_time_ms "$DIR/a.json") <(grep -v solve_time_ms "$DIR/result.json") || fail "--model affine differs from auto on cameras without K"
echo "planar batch tools OK"
