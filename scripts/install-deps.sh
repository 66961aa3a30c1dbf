#!/usr/bin/env bash
# Installs the Debian 12 packages greenmps needs (run as root).
# Usage: scripts/install-deps.sh [run|all]
#   run: what building, running a case or a study and drawing the report need;
#   all (default): those and what the tests and CI add (the Slurm daemons of the Slurm test,
#        clang-format, clang-tidy, clang-14's libFuzzer).
# Idempotent: packages already present are left alone.
set -euo pipefail
set_name=${1:-all}
packages=(
  build-essential cmake ninja-build git
  libeigen3-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libgtest-dev libgmock-dev
  # the report (matplotlib) and `greenmps check`'s geometry picture (VTK's reader)
  python3 python3-numpy python3-matplotlib python3-vtk9
)
case "$set_name" in
  run) ;;
  all)
    packages+=(
      clang-format clang-tidy clang-14 libclang-rt-14-dev
      # tests/study/slurm_cluster.py: a single-node Slurm started by the test
      slurmctld slurmd slurm-client munge
    )
    ;;
  *)
    echo "install-deps: unknown set '$set_name' (run or all)" >&2
    exit 2
    ;;
esac
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: missing Debian packages: ${missing[*]}" >&2
  echo "install-deps: run this script as root (or: sudo apt-get install ${missing[*]})" >&2
  exit 1
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
dpkg_options=()
if [ -n "${CI:-}" ]; then
  # A throwaway CI machine: no fsync per unpacked file, no man-page index rebuilt after
  # every package (reinstalling python3-vtk9 and libvtk9.1 here: 12.5 s -> 9.3 s).
  dpkg_options=(-o Dpkg::Options::=--force-unsafe-io)
  echo "man-db man-db/auto-update boolean false" | debconf-set-selections
fi
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${dpkg_options[@]}" "${missing[@]}"
