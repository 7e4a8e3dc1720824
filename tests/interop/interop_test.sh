#!/usr/bin/env bash
# Real-client check: messages encoded by our C++ are decoded field for field by the Java classes in
# rigrecon_lcmtypes.jar (through Debian's lcm.jar) and by the generated Python modules (when built).
# usage: interop_test.sh WRITER JAR LCM_JAR JAVAC JAVA PYDIR PYTHON
set -euo pipefail
writer=$1 jar=$2 lcm_jar=$3 javac=$4 java=$5 pydir=${6:-} python=${7:-}   # CMake drops empty arguments
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$writer" "$tmp"
types=$(cd "$tmp" && ls *.bin | sed 's/\.bin$//')
[[ -n "$types" ]] || { echo "no messages written"; exit 1; }
fail=0 passed=0
"$javac" -nowarn -cp "$jar:$lcm_jar" -d "$tmp/classes" "$here/DumpLcm.java"
for t in $types; do
  "$java" -cp "$tmp/classes:$jar:$lcm_jar" DumpLcm "$tmp" "$t" > "$tmp/$t.java.txt"
  if diff -u "$tmp/$t.expected" "$tmp/$t.java.txt" > "$tmp/$t.java.diff"; then
    passed=$((passed + 1))
  else
    echo "Java decoding of $t differs:"; cat "$tmp/$t.java.diff"; fail=$((fail + 1))
  fi
  n=$(wc -l < "$tmp/$t.expected")
  echo "java   $t: $n fields"
done
if [[ -n "$pydir" && -x "$python" ]]; then
  for t in $types; do
    PYTHONPATH="$pydir" "$python" "$here/dump_lcm.py" "$tmp" "$t" > "$tmp/$t.py.txt"
    if diff -u "$tmp/$t.expected" "$tmp/$t.py.txt" > "$tmp/$t.py.diff"; then
      passed=$((passed + 1))
    else
      echo "Python decoding of $t differs:"; cat "$tmp/$t.py.diff"; fail=$((fail + 1))
    fi
    echo "python $t: $(wc -l < "$tmp/$t.expected") fields"
  done
else
  echo "python: message modules not generated (no lcm-gen >= 1.4); skipped"
fi
echo "$passed passed, $fail failed"
[[ $fail -eq 0 ]]
