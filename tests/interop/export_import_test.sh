#!/usr/bin/env bash
# The batch path a new user takes, through the binaries: render a rig, solve it (the planar solver on the
# object's tags only, chosen by the observations' "tags"), export to every format, solve the reference plane
# metrically and export it to COLMAP (checked with pycolmap when it is installed in build/venv) / Kalibr / ROS /
# OpenCV; solve from an lcm-log of tag frames; import a TagSLAM-style CSV.
# usage: export_import_test.sh BIN_DIR MAKE_SCENE PYTHON
set -uo pipefail
bin=$1 make_scene=$2 python=${3:-}
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
fail=0
check() { if eval "$2"; then echo "ok: $1"; else echo "FAILED: $1"; fail=1; fi; }

"$bin/rigrecon-synth" --out "$d/rig" --preset small --no-images --quiet
check "rigrecon-synth writes tag roles into observations.json" "grep -q '\"object_ids\"' '$d/rig/observations.json'"
"$bin/rigrecon-solve" planar --in "$d/rig/observations.json" --out "$d/planar.json" --refine --model affine \
  > "$d/solve.txt" 2>&1
code=$?
check "solve planar on the renderer's output is OK ($(tail -1 "$d/solve.txt" | head -c 100))" \
  "[[ $code -eq 0 ]] && grep -q 'status OK' '$d/solve.txt'"
check "... and says which tags it used" "grep -q 'object tags from the observations' '$d/solve.txt'"
tag_size=$(python3 -c "import json;print(json.load(open('$d/rig/groundtruth.json'))['object']['tag_size'])")
ref=$(python3 -c "import json;print(json.load(open('$d/rig/groundtruth.json'))['world']['reference_tag'])")
"$bin/rigrecon-export" --result "$d/planar.json" --format ply --tag-size "$tag_size" --out "$d/p.ply" > /dev/null
check "PLY in metres with a units comment" "grep -q '^comment units: m ' '$d/p.ply'"
span=$(python3 - "$d/p.ply" <<'PY'
import sys
lines = open(sys.argv[1]).read().split("end_header\n")[1].split("\n")
xs = [float(l.split()[0]) for l in lines if l.strip()]
print(max(xs) - min(xs))
PY
)
check "PLY spans the box, not hundreds of units (x span $span m)" "python3 -c 'import sys; sys.exit(not 0.1 < $span < 1.0)'"
"$bin/rigrecon-export" --result "$d/planar.json" --format opencv --out "$d/cv" > /dev/null
check "affine result -> OpenCV P_affine" "grep -q '^P_affine: !!opencv-matrix' '$d/cv/cam0.yaml'"
"$bin/rigrecon-export" --result "$d/planar.json" --format kalibr --out "$d/k.yaml" 2> "$d/err.txt"
code=$?
check "affine result -> Kalibr refused with one line (exit $code)" \
  "[[ $code -eq 2 && \$(wc -l < '$d/err.txt') -eq 1 ]] && grep -q 'no affine camera model' '$d/err.txt'"

# The default --model auto on the renderer's output (every camera has K): a perspective result, which Kalibr takes.
"$bin/rigrecon-solve" planar --in "$d/rig/observations.json" --out "$d/persp.json" > "$d/psolve.txt" 2>&1
code=$?
check "solve planar (auto) on the renderer's output is perspective ($(head -c 100 "$d/psolve.txt" | tail -1))" \
  "[[ $code -eq 0 ]] && grep -q '\"model\": \"perspective\"' '$d/persp.json' && grep -q '\"T_camera_rig\"' '$d/persp.json'"
"$bin/rigrecon-export" --result "$d/persp.json" --format kalibr --out "$d/pk.yaml" > /dev/null 2>&1
check "perspective result -> Kalibr camchain" "grep -q '^cam1:' '$d/pk.yaml' && grep -q 'T_cn_cnm1' '$d/pk.yaml'"

"$bin/rigrecon-solve" refplane --in "$d/rig/observations.json" --reference "$ref" --metric --out "$d/ref.json" \
  > "$d/ref.txt" 2>&1
check "solve refplane --metric ($(head -1 "$d/ref.txt" | head -c 90))" "grep -q '\"frame_kind\": \"metric\"' '$d/ref.json'"
for f in colmap ros opencv; do
  "$bin/rigrecon-export" --result "$d/ref.json" --format $f --observations "$d/rig/observations.json" --out "$d/ref_$f" \
    > /dev/null 2>"$d/err.txt"
  check "refplane -> $f" "[[ -s '$d/ref_$f/$( [[ $f == colmap ]] && echo cameras.txt || echo cam0.yaml)' ]]"
done
"$bin/rigrecon-export" --result "$d/ref.json" --format kalibr --observations "$d/rig/observations.json" --out "$d/k.yaml" >/dev/null
check "refplane -> kalibr" "grep -q '^cam1:' '$d/k.yaml' && grep -q 'T_cn_cnm1' '$d/k.yaml'"
if [[ -n "$python" && -x "$python" ]] && "$python" -c 'import pycolmap' 2>/dev/null; then
  "$python" - "$d/ref_colmap" <<'PY' > "$d/pycolmap.txt" 2>&1
import sys, pycolmap
rec = pycolmap.Reconstruction(sys.argv[1])
assert rec.num_cameras() > 0 and rec.num_images() > 0 and rec.num_points3D() > 0, rec.summary()
print("pycolmap %s: %d cameras, %d images, %d points" % (pycolmap.__version__, rec.num_cameras(), rec.num_images(), rec.num_points3D()))
PY
  check "pycolmap reads the COLMAP model ($(tail -1 "$d/pycolmap.txt"))" "grep -q '^pycolmap' '$d/pycolmap.txt'"
else
  echo "pycolmap not installed in build/venv: the COLMAP model is checked against its grammar in exporter_test only"
fi

# An lcm-log of tag frames (unsynchronised cameras) straight into the batch solver, object tags from --config.
mkdir -p "$d/scene"
"$make_scene" --out "$d/scene" --duration 4 --noise 0.2 --seed 3 > /dev/null
"$bin/rigrecon-solve" planar --in "$d/scene/tags.lcm" --config "$d/scene/rig.yaml" --out "$d/log.json" > "$d/log.txt" 2>&1
code=$?
# (The frames of the four unsynchronised cameras are resampled on one grid: F about 30 fps x 4 s. Whether this
# short smooth scene is well conditioned is the solver's business: status OK or a failure status, exit 0 or 1.)
frames=$(grep -o 'F=[0-9]* K=4' "$d/log.txt" | grep -o '[0-9]*' | head -1)
check "solve planar --in LOG.lcm --config RIG reads the log ($(grep 'planar:' "$d/log.txt" | head -c 60))" \
  "[[ ( $code -eq 0 || $code -eq 1 ) && \${frames:-0} -gt 100 ]] && grep -q 'rig YAML' '$d/log.txt'"

# A TagSLAM-style CSV (seconds, OpenCV pixel origin) -> observations with roles -> solve.
python3 - "$d/rig/observations.json" "$d/tagslam.csv" <<'PY'
import json, sys
obs = json.load(open(sys.argv[1]))
with open(sys.argv[2], "w") as out:
    out.write("time,camera,tag_id,x0,y0,x1,y1,x2,y2,x3,y3\n")
    for f in obs["frames"]:
        tags = sorted({int(k.split(":")[0]) for k in f["points"]})
        for t in tags:
            c = [f["points"].get("%d:%d" % (t, k)) for k in range(4)]
            if None in c:
                continue
            out.write("%.6f,%s,%d,%s\n" % (f["utime"] * 1e-6, f["camera"], t,
                                           ",".join("%.6f,%.6f" % (p[0] - 0.5, p[1] - 0.5) for p in c)))
PY
"$bin/rigrecon-import" --in "$d/tagslam.csv" --pixel-origin opencv --config "$d/rig/rig.yaml" --image-size 640x480 \
  --out "$d/imported.json" > /dev/null
"$bin/rigrecon-solve" planar --in "$d/imported.json" --out "$d/imported_result.json" > "$d/imp.txt" 2>&1
code=$?
check "import TagSLAM CSV -> solve planar ($(grep 'planar:' "$d/imp.txt" | head -c 100))" "[[ $code -eq 0 ]]"
[[ $fail -eq 0 ]] && echo "all passed" || echo "some FAILED"
exit $fail
