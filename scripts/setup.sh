#!/usr/bin/env bash
# Installs the Debian 12 packages tubemesh needs to build and test, skipping those present.
# Usage: scripts/setup.sh [--fuzz]   (--fuzz adds clang and its sanitizer runtime)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libcgal-dev libgmp-dev libmpfr-dev libboost-dev
  libtbb-dev libcli11-dev nlohmann-json3-dev zlib1g-dev libvtk9-dev libsuitesparse-dev libglpk-dev libosd-dev libexodusii-dev
  libgtest-dev libbenchmark-dev
  gmsh clang-format
  openfoam calculix-ccx python3 python3-meshio python3-netcdf4 python3-vtk9
)
if [[ "${1:-}" == "--fuzz" ]]; then packages+=(clang libclang-rt-14-dev); fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [[ ${#missing[@]} -eq 0 ]]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
"${sudo_cmd[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
