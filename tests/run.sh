#!/usr/bin/env bash
# Installs the dependencies, builds from scratch and runs every test: the
# suite, the element tests again under valgrind's memcheck, and the suite
# built with AddressSanitizer and UndefinedBehaviorSanitizer
# (tests/run-sanitizers.sh). The last line sums all three.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
rm -rf build-tests
meson setup build-tests --buildtype=debugoptimized >/dev/null
# The CI machine has 2 cores.
ninja -C build-tests -j 2
status=0
meson test -C build-tests --print-errorlogs --num-processes 2 || status=$?
# Memcheck on the element tests (the `valgrind` setup in tests/meson.build):
# a few minutes on 2 cores, see docs/testing.md.
meson test -C build-tests --setup valgrind --suite element --print-errorlogs \
  --num-processes 2 || status=$?
tests/run-sanitizers.sh || status=$?
# One line per run and a last one over all of them, from meson's own logs,
# that any reader can check. A run without a log (its build failed) counts
# as a failure.
python3 - build-tests/meson-logs/testlog.json \
  build-tests/meson-logs/testlog-valgrind.json \
  build-asan/meson-logs/testlog-sanitize.json <<'PY' || status=1
import json, sys
names = ["suite", "valgrind (element tests)", "ASan+UBSan"]
total = [0, 0, 0]
for name, path in zip(names, sys.argv[1:]):
    ok = bad = skipped = 0
    try:
        lines = open(path).readlines()
    except OSError:
        lines = []
    for line in lines:
        r = json.loads(line).get("result")
        if r == "OK": ok += 1
        elif r == "SKIP": skipped += 1
        else: bad += 1
    if not lines:
        bad += 1
        print(f"{name}: no results ({path} missing)")
    else:
        print(f"{name}: {ok} passed, {bad} failed, {skipped} skipped")
    total = [total[0] + ok, total[1] + bad, total[2] + skipped]
print(f"{total[0]} passed, {total[1]} failed, {total[2]} skipped")
PY
exit $status
