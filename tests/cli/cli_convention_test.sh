#!/usr/bin/env bash
# The command-line convention (README "Programs", lib/common/cli_main.h), checked for every program in the
# build tree's bin/ and every script in tools/:
#   --help: usage with an "example" line on stdout, exit 0, quickly and without doing anything (no file written);
#   a bad flag: exit 2 and ONE line on stderr naming the flag (before any missing required option);
#   bad input (a file that is not what it should be): exit 2, one line, the file named at most once.
# usage: cli_convention_test.sh SOURCE_DIR BIN_DIR
set -uo pipefail
src=$1 bin=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0 passed=0
ok() { passed=$((passed + 1)); }
bad() { echo "FAILED: $*"; fail=$((fail + 1)); }

# Every program the tree builds must be here (a new one without a check fails the test).
programs=(rigrecon-capture rigrecon-reconstruct rigrecon-synth rigrecon-solve rigrecon-eval rigrecon-plot
          rigrecon-logstat rigrecon-planar-scene)
for p in "$bin"/rigrecon-*; do
  name=$(basename "$p")
  [[ " ${programs[*]} " == *" $name "* ]] || programs+=("$name")
done
scripts=(bootstrap test demo rigrecon-record rigrecon-replay rigrecon-spy)
for s in "$src"/tools/rigrecon-* "$src"/tools/bootstrap "$src"/tools/test "$src"/tools/demo; do
  [[ -f "$s" && -x "$s" ]] || continue
  name=$(basename "$s")
  [[ " ${scripts[*]} " == *" $name "* ]] || scripts+=("$name")
done

# check_help LABEL CMD...: exit 0, "example" in stdout, nothing on stderr, no shell source, nothing written.
check_help() {
  local label=$1; shift
  (cd "$tmp/cwd" && timeout 20 "$@" --help >"$tmp/out" 2>"$tmp/err" </dev/null)
  local code=$?
  if [[ $code -ne 0 ]]; then bad "$label --help exits $code: $(head -c 200 "$tmp/err")"; return; fi
  grep -qi '^ *example' "$tmp/out" || { bad "$label --help has no example line"; return; }
  grep -qi 'usage\|options' "$tmp/out" || { bad "$label --help shows no usage"; return; }
  [[ ! -s "$tmp/err" ]] || { bad "$label --help writes to stderr: $(head -c 200 "$tmp/err")"; return; }
  grep -qE '^(set -e|root=|while \[\[|  case )' "$tmp/out" && { bad "$label --help prints shell source"; return; }
  [[ -z "$(ls -A "$tmp/cwd")" ]] || { bad "$label --help wrote into its working directory: $(ls "$tmp/cwd")"; return; }
  ok
}
# check_error LABEL NEEDLE CMD...: exit 2, exactly one line on stderr that contains NEEDLE, NEEDLE at most once.
check_error() {
  local label=$1 needle=$2; shift 2
  (cd "$tmp/cwd" && timeout 20 "$@" >"$tmp/out" 2>"$tmp/err" </dev/null)
  local code=$?
  local lines; lines=$(grep -c . "$tmp/err")
  if [[ $code -ne 2 ]]; then bad "$label exits $code (want 2): $(head -c 300 "$tmp/err")"; return; fi
  [[ $lines -eq 1 ]] || { bad "$label: $lines lines on stderr (want 1): $(head -c 400 "$tmp/err")"; return; }
  grep -qF -- "$needle" "$tmp/err" || { bad "$label: the message does not name '$needle': $(cat "$tmp/err")"; return; }
  local times; times=$(grep -oF -- "$needle" "$tmp/err" | wc -l)
  [[ $times -le 1 ]] || { bad "$label: '$needle' repeated $times times: $(cat "$tmp/err")"; return; }
  ok
}

mkdir -p "$tmp/cwd"
touch "$tmp/stamp"
for p in "${programs[@]}"; do
  [[ -x "$bin/$p" ]] || { bad "$p not built in $bin"; continue; }
  check_help "$p" "$bin/$p"
  check_error "$p --no-such-flag" "--no-such-flag" "$bin/$p" --no-such-flag
  rm -rf "$tmp/cwd"/*
done
for sub in planar refplane; do
  for p in rigrecon-solve rigrecon-eval; do
    check_help "$p $sub" "$bin/$p" "$sub"
    check_error "$p $sub --no-such-flag" "--no-such-flag" "$bin/$p" "$sub" --no-such-flag
  done
done
for s in "${scripts[@]}"; do
  check_help "tools/$s" "$src/tools/$s"
  check_error "tools/$s --no-such-flag" "--no-such-flag" "$src/tools/$s" --no-such-flag
  rm -rf "$tmp/cwd"/*
done

# Bad input: files that exist but are not what the program expects.
echo '{"format": "nonsense", ' > "$tmp/garbage.json"
printf 'not a log' > "$tmp/garbage.lcm"
printf 'cameras: [[[\n' > "$tmp/garbage.yaml"
check_error "solve planar on garbage" garbage.json "$bin/rigrecon-solve" planar --in "$tmp/garbage.json" --out "$tmp/r.json"
check_error "solve refplane on garbage" garbage.json "$bin/rigrecon-solve" refplane --in "$tmp/garbage.json" \
  --reference 0 --out "$tmp/r.json"
check_error "eval planar on garbage" garbage.json "$bin/rigrecon-eval" planar --result "$tmp/garbage.json" \
  --truth "$tmp/garbage.json"
check_error "plot on garbage" garbage.json "$bin/rigrecon-plot" --result "$tmp/garbage.json" --out "$tmp/t.png"
check_error "reconstruct on a garbage rig YAML" garbage.yaml "$bin/rigrecon-reconstruct" --config "$tmp/garbage.yaml"
check_error "capture on a garbage rig YAML" garbage.yaml "$bin/rigrecon-capture" --config "$tmp/garbage.yaml" --camera c
check_error "synth with an unknown preset" nosuch "$bin/rigrecon-synth" --out "$tmp/s" --preset nosuch
check_error "planar-scene with an unknown motion" --motion "$bin/rigrecon-planar-scene" --observations "$tmp/o.json" \
  --truth "$tmp/t.json" --motion nosuch
check_error "replay of a missing log" missing.lcm "$src/tools/rigrecon-replay" "$tmp/missing.lcm"
check_error "record without an output" "output" "$src/tools/rigrecon-record" --lcm-url memq://
[[ -d "$tmp/s" ]] && bad "synth with a bad preset created its output folder"
for p in rigrecon-export rigrecon-import; do
  [[ -x "$bin/$p" ]] || continue
  check_error "$p on garbage" garbage.json "$bin/$p" $([[ $p == rigrecon-export ]] && echo "--result $tmp/garbage.json --format ply --out $tmp/x.ply" || echo "--in $tmp/garbage.json --out $tmp/x.json")
done
check_error "logstat on a file that is not a log" garbage.lcm "$bin/rigrecon-logstat" "$tmp/garbage.lcm"
check_error "reconstruct --replay of a file that is not a log" garbage.lcm "$bin/rigrecon-reconstruct" \
  --config "$src/docs/examples/rig-v4l2.yaml" --replay "$tmp/garbage.lcm"
[[ -x "$bin/rigrecon-view" ]] && check_error "view on a garbage log" garbage.lcm "$bin/rigrecon-view" --replay "$tmp/garbage.lcm" --listen 127.0.0.1:0

# The example configuration of docs/deploy.md loads (no cameras needed for --print-lcm).
if "$bin/rigrecon-reconstruct" --config "$src/docs/examples/rig-v4l2.yaml" --print-lcm > "$tmp/out" 2> "$tmp/err"; then ok
else bad "docs/examples/rig-v4l2.yaml does not load: $(cat "$tmp/err")"; fi

echo "$passed passed, $fail failed (programs: ${programs[*]}; scripts: ${scripts[*]})"
[[ $fail -eq 0 ]]
