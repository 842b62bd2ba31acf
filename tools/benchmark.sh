#!/usr/bin/env bash
# Installs, builds, and runs the quality benchmark against the peers.
# Usage: tools/benchmark.sh [--quick] [--clips DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
tools/build.sh
exec tools/benchmark-peers "$@"
