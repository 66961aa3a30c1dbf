#!/usr/bin/env bash
# The README's test command: sets everything up and runs every test (unit + validation).
# Usage: scripts/test.sh [extra ctest arguments, e.g. -L unit]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh release
ctest --preset release -j "$(nproc)" "$@"
