#!/usr/bin/env bash
# Runs the curated clang-tidy checks (.clang-tidy) over the C++ sources of the release build
# (src/, apps/, tests/), side by side on all cores; any finding fails. About 2.5 min on 2 cores;
# .ci/run runs it over every source, and a FILE-REGEX checks the files a change touches.
# Usage: scripts/tidy.sh [FILE-REGEX]   (default: every source of the three folders)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake --preset release >/dev/null   # writes build/release/compile_commands.json
log=build/release/tidy.log
# g++-only warning flags of the build are unknown to clang: not findings.
status=0
run-clang-tidy-14 -quiet -p build/release -j "$(nproc)" \
  -extra-arg=-Wno-unknown-warning-option "${1:-$PWD/(src|apps|tests)/}" >"$log" 2>&1 ||
  status=$?
sed 's/\x1b\[[0-9;]*m//g' "$log" |
  grep -v -E '^[0-9]+ warnings?( and [0-9]+ errors?)? generated|^Suppressed [0-9]+ warnings|^Use -header-filter|^clang-tidy-14 |^[0-9]+ warnings? treated as errors' ||
  true
if grep -q -E '(warning|error):' "$log" || [ "$status" -ne 0 ]; then
  echo "tidy: findings above (full log: $log)" >&2
  exit 1
fi
echo "tidy: no findings"
