#!/usr/bin/env bash
# The build tree installs (cmake --install) and packages (cpack -G DEB); the package's units name the
# installed programs and pass `systemd-analyze verify`; the installed scripts find the installed programs.
# usage: install_test.sh BUILD_DIR
set -euo pipefail
build=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() { if eval "$2"; then echo "ok: $1"; else echo "FAILED: $1"; fail=1; fi; }

cmake --install "$build" --prefix "$tmp/local" > "$tmp/install.log"
check "cmake --install: programs in bin/" "[[ -x '$tmp/local/bin/rigrecon-reconstruct' && -x '$tmp/local/bin/rigrecon-capture' ]]"
check "cmake --install: unit names the installed program" \
  "grep -q '^ExecStart=$tmp/local/bin/rigrecon-reconstruct ' '$tmp/local/lib/systemd/system/rigrecon-reconstruct.service'"

if ! command -v cpack >/dev/null || ! command -v dpkg-deb >/dev/null; then
  echo "SKIPPED: cpack / dpkg-deb not installed (packages cmake, dpkg)"
  [[ $fail -eq 0 ]]; exit
fi
(cd "$build" && cpack -G DEB -B "$tmp/pkg" > "$tmp/cpack.log" 2>&1) || { cat "$tmp/cpack.log"; exit 1; }
deb=$(ls "$tmp"/pkg/*.deb | head -1)
check "cpack -G DEB made $(basename "$deb")" "[[ -s '$deb' ]]"
dpkg-deb -x "$deb" "$tmp/unpacked"
dpkg-deb -f "$deb" Depends > "$tmp/depends"
check "package depends on the shared libraries it links (dpkg-shlibdeps): $(head -c 120 "$tmp/depends")..." \
  "grep -q 'libopencv' '$tmp/depends' && grep -q 'liblcm' '$tmp/depends'"
for f in usr/bin/rigrecon-reconstruct usr/bin/rigrecon-capture usr/bin/rigrecon-solve usr/bin/rigrecon-record \
         usr/bin/rigrecon-replay usr/bin/rigrecon-spy usr/share/java/rigrecon_lcmtypes.jar \
         usr/lib/systemd/system/rigrecon-reconstruct.service usr/lib/systemd/system/rigrecon-capture@.service; do
  [[ -e "$tmp/unpacked/$f" ]] || { echo "FAILED: package lacks /$f"; fail=1; }
done
if [[ -d "$build/lcmtypes/python/rigrecon" ]]; then
  check "package holds the Python types" "[[ -f '$tmp/unpacked/usr/lib/python3/dist-packages/rigrecon/tag_frame_t.py' ]]"
else
  echo "python: no Python types in this tree; not packaged (skipped)"
fi
unit="$tmp/unpacked/usr/lib/systemd/system/rigrecon-reconstruct.service"
check "reconstruct unit: ExecStart=/usr/bin/rigrecon-reconstruct" "grep -q '^ExecStart=/usr/bin/rigrecon-reconstruct ' '$unit'"
check "reconstruct unit: RestartPreventExitStatus=2" "grep -q '^RestartPreventExitStatus=2' '$unit'"
check "capture unit: ExecStart=/usr/bin/rigrecon-capture" \
  "grep -q '^ExecStart=/usr/bin/rigrecon-capture ' '$tmp/unpacked/usr/lib/systemd/system/rigrecon-capture@.service'"
# systemd-analyze verify checks the unit syntax and that ExecStart's program exists: the package's units with
# /usr/bin pointed at the unpacked tree (nothing is installed on this machine).
if command -v systemd-analyze >/dev/null; then
  for u in rigrecon-reconstruct.service rigrecon-capture@.service; do
    sed "s|=/usr/bin/|=$tmp/unpacked/usr/bin/|" "$tmp/unpacked/usr/lib/systemd/system/$u" > "$tmp/$u"
    name=$u; [[ $u == *@.service ]] && name=${u/@.service/@cam0.service}
    if SYSTEMD_LOG_LEVEL=warning systemd-analyze verify --man=no "$tmp/$name" > "$tmp/verify.log" 2>&1; then
      echo "ok: systemd-analyze verify $u"
    else
      echo "FAILED: systemd-analyze verify $u:"; cat "$tmp/verify.log"; fail=1
    fi
  done
else
  echo "systemd-analyze not installed: unit verification skipped"
fi
# The installed scripts find the installed programs (no checkout around them).
info=$(RIGRECON_BIN= "$tmp/unpacked/usr/bin/rigrecon-record" --help | head -1)
check "installed rigrecon-record runs" "[[ '$info' == usage:* ]]"
check "installed rigrecon-solve runs" "'$tmp/unpacked/usr/bin/rigrecon-solve' --help > /dev/null"
[[ $fail -eq 0 ]] && echo "all passed" || echo "some FAILED"
exit $fail
