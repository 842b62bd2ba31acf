#!/usr/bin/env bash
# Installs the dependencies, builds from scratch and runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
rm -rf build-tests
meson setup build-tests --buildtype=debugoptimized >/dev/null
ninja -C build-tests
status=0
meson test -C build-tests --print-errorlogs --num-processes 2 || status=$?
# One summary line, from meson's own log, that any reader can check.
python3 - build-tests/meson-logs/testlog.json <<'PY' || true
import json, sys
ok = bad = skipped = 0
for line in open(sys.argv[1]):
    r = json.loads(line).get("result")
    if r == "OK": ok += 1
    elif r == "SKIP": skipped += 1
    else: bad += 1
print(f"{ok} passed, {bad} failed, {skipped} skipped")
PY
exit $status
