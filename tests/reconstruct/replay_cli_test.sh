#!/usr/bin/env bash
# rigrecon-reconstruct --replay through the CLI: the exact invocation of issue 6 works, two runs give
# byte-identical result logs and JSON, bad input exits 2.
# usage: replay_cli_test.sh MAKE_SCENE RIGRECON_RECONSTRUCT
set -euo pipefail
make_scene=$1 recon=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail=0
check() { if eval "$2"; then echo "ok: $1"; else echo "FAILED: $1"; fail=1; fi; }

"$make_scene" --out "$dir" --duration 6 --noise 0.3 --drop 0.05 --seed 11 >/dev/null
# The invocation the demo and the README use.
"$recon" --config "$dir/rig.yaml" --replay "$dir/tags.lcm" --out-json "$dir/RESULT.json" --log-level warn
check "RESULT.json is a planar result" "grep -q '\"format\": \"rigrecon.planar_result/1\"' '$dir/RESULT.json'"
for i in 1 2; do
  "$recon" --config "$dir/rig.yaml" --replay "$dir/tags.lcm" --out-json "$dir/r$i.json" --out-log "$dir/o$i.lcm" \
    --log-level warn
done
check "result logs are byte-identical" "cmp -s '$dir/o1.lcm' '$dir/o2.lcm'"
check "result JSON is byte-identical" "cmp -s '$dir/r1.json' '$dir/r2.json'"
check "result log has PLANAR_MOTION and RECONSTRUCT_STATUS" \
  "[[ \$(grep -a -c PLANAR_MOTION '$dir/o1.lcm') -gt 0 && \$(grep -a -c RECONSTRUCT_STATUS '$dir/o1.lcm') -gt 0 ]]"
check "--print-lcm" "'$recon' --config '$dir/rig.yaml' --print-lcm | grep -q '^channels=(TAGS_'"
echo "reconstruct: { window: 5 }" > "$dir/bad.yaml"
set +e
"$recon" --config "$dir/bad.yaml" --replay "$dir/tags.lcm" 2>"$dir/err.txt"
code=$?
set -e
check "a bad rig YAML exits 2 with a message ($code: $(head -c 120 "$dir/err.txt"))" "[[ $code -eq 2 && -s '$dir/err.txt' ]]"
[[ $fail -eq 0 ]] && echo "all passed" || echo "some FAILED"
exit $fail
