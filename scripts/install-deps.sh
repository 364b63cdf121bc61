#!/usr/bin/env bash
# Installs the Debian packages psmc needs, only those that are missing (idempotent).
# Usage: scripts/install-deps.sh          (as root, or with sudo available)
set -euo pipefail
pkgs=(
  build-essential cmake pkg-config
  libeigen3-dev libyaml-cpp-dev libcli11-dev liburdfdom-dev libtinyxml-dev
  libmujoco-dev liborocos-kdl-dev libslicot-dev liblapack-dev libblas-dev gfortran
  libboost-dev libtbb-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-matplotlib python3-numpy python3-pytest python3-yaml pybind11-dev python3-pybind11
  clang libclang-rt-14-dev
  ffmpeg libosmesa6-dev libegl-dev python3-distributed python3-dask
)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "deps: all ${#pkgs[@]} packages present"
  exit 0
fi
echo "deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
