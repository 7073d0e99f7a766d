#!/usr/bin/env bash
# Installs the Debian packages shields needs. Idempotent: only missing packages are installed.
set -euo pipefail
PACKAGES=(
  cmake g++ make pkg-config
  libtomlplusplus-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  libgtest-dev
  libsqlite3-dev libgsl-dev libhdf5-dev
  libopenmpi-dev openmpi-bin
  python3-matplotlib python3-numpy python3-h5py
  pybind11-dev python3-pybind11 python3-dev python3-pandas python3-pytest
  ffmpeg
)
# Optional extra (LAMMPS for the side-by-side benchmark, bench/lammps/) with SHIELDS_SETUP_EXTRAS=1.
if [ "${SHIELDS_SETUP_EXTRAS:-0}" = "1" ]; then
  PACKAGES+=(lammps)
fi
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" = "0" ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
