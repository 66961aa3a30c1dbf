#!/usr/bin/env bash
# Installs missing Debian packages (as root), then configures and builds a CMake preset.
# Usage: scripts/build.sh [PRESET] [DEPS]   (defaults: release, all; DEPS: run or all, the
# package set of scripts/install-deps.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
preset=${1:-release}
scripts/install-deps.sh "${2:-all}"
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j "$(nproc)"
