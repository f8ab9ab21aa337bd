#!/usr/bin/env bash
# Installs the Debian 12 packages demcal builds and tests with. Run as root or with sudo.
# Pass --bench to add the peer engines the benchmarks and validation scripts compare against.
set -euo pipefail
packages=(build-essential cmake pkg-config libeigen3-dev libceres-dev libnlopt-cxx-dev libgsl-dev
          libsqlite3-dev sqlite3 libhdf5-dev libtomlplusplus-dev libcli11-dev libfmt-dev libgtest-dev
          libxxhash-dev nlohmann-json3-dev libopenturns-dev libopenmpi-dev openmpi-bin
          libopenblas0-pthread gnuplot-nox python3)
# python3: the stand-in engines of the external-simulator test (tests/simulators).
# libopenblas0-pthread: the system BLAS (libblas.so.3) must not be ATLAS, which Ceres pulls in and
# whose sums follow memory alignment (CMakeLists.txt, BLA_VENDOR); OpenBLAS's alternative outranks it.
if [ "${1:-}" = "--bench" ]; then packages+=(yade lammps python3-numpy python3-scipy); fi
sudo=""
if [ "$(id -u)" != 0 ]; then sudo="sudo"; fi
missing=()
for p in "${packages[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
[ ${#missing[@]} -eq 0 ] && exit 0
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get install -y --no-install-recommends "${missing[@]}" || { $sudo apt-get update && $sudo apt-get install -y --no-install-recommends "${missing[@]}"; }
