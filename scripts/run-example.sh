#!/usr/bin/env bash
# The README's run command: sets everything up, then runs the green-water example
# (studies/example.toml: C4 without protection and with the 75 mm solid vertical plate,
# h1/l0 = 32) into runs/example/, one member per core, and writes its report
# (runs/example/report/report.md). Run again, it skips the members already complete.
# Extra arguments go to `greenmps study` (e.g. --jobs 1).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh release run   # the packages to build and run, not the test tools
build/release/greenmps study studies/example.toml --jobs 2 "$@"
echo "Open runs/example/c4-none/vtk/particles.pvd in ParaView (series in its series/);"
echo "the comparison with the paper: runs/example/report/report.md and its figures."
