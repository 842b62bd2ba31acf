#!/usr/bin/env bash
# Builds from scratch with AddressSanitizer and UndefinedBehaviorSanitizer
# in build-asan/ and runs the tests under them (`meson test --setup
# sanitize`: tests/meson.build has the options, and leaves out the Python
# evaluation test, whose interpreter is not built with the sanitizers).
# Results: build-asan/meson-logs/testlog-sanitize.json.
set -euo pipefail
cd "$(dirname "$0")/.."
rm -rf build-asan
meson setup build-asan --buildtype=debugoptimized \
  -Db_sanitize=address,undefined >/dev/null
# The CI machine has 2 cores.
ninja -C build-asan -j 2
meson test -C build-asan --setup sanitize --print-errorlogs --num-processes 2
