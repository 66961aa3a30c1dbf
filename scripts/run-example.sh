#!/usr/bin/env bash
# The README's run command: sets everything up, runs the shipped dam-break case into
# runs/dam-break/ (ParaView: runs/dam-break/vtk/particles.pvd) and compares its surge front
# with Martin & Moyce's experiment (runs/dam-break/front.png).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh release
build/release/greenmps run cases/dam-break.toml --out runs/dam-break "$@"
/usr/bin/python3 tests/validation/dam_break.py runs/dam-break --plot runs/dam-break/front.png || true
echo "Open runs/dam-break/vtk/particles.pvd in ParaView; series in runs/dam-break/series/."
