#!/usr/bin/env bash
# Installs missing Debian packages (as root), then configures and builds a CMake preset.
# Usage: scripts/build.sh [PRESET]   (default: release)
set -euo pipefail
cd "$(dirname "$0")/.."
preset=${1:-release}
scripts/install-deps.sh
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j "$(nproc)"
