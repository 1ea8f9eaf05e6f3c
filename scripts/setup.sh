#!/usr/bin/env bash
# Installs every Debian 12 package that liquepipe's build, tests and plots need.
# Idempotent: packages already present are left alone. Run as root (or with sudo).
set -euo pipefail
# --with-paraview also installs ParaView's pvpython and xvfb-run (about 700 MB;
# not by default): the CTest checks of what ParaView shows (*.paraview) run
# only where they are installed.

packages=(
  # toolchain
  g++ cmake make pkg-config git
  # FEniCSx 0.5 stack: dolfinx C++ (pulls PETSc 3.18 with MUMPS/hypre, HDF5, MPI), basix, ffcx + UFL
  libdolfinx-dev python3-ffcx python3-ufl python3-basix
  # meshing (gmsh C++ API)
  libgmsh-dev
  # config, CLI, logging, tests
  libtomlplusplus-dev libcli11-dev libspdlog-dev catch2
  # numerics: Boost.Math (quantiles of the calibration statistics), Eigen
  # (the calibration's least squares and SVD)
  libboost-dev libeigen3-dev
  # MPI launcher
  openmpi-bin
  # optimised BLAS/LAPACK: without it MUMPS factorises ~2.3x slower (reference BLAS)
  libopenblas0-pthread
  # plots and the Python tools (scripts/liquepipe_tools: tomlkit edits scenes)
  python3-matplotlib python3-numpy python3-h5py python3-tomlkit
)
for arg in "$@"; do
  case "$arg" in
    --with-paraview) packages+=(paraview python3-paraview xvfb xauth) ;;
    *) echo "setup: unknown option '$arg' (allowed: --with-paraview)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} Debian packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${missing[*]}"
$SUDO apt-get update -q
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
