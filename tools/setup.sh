#!/usr/bin/env bash
# Installs what the project needs on a fresh Debian 12 machine, then configures and builds
# (Release) into ./build. Safe to run again: installs are skipped when present, and the
# build is incremental.
#
#   tools/setup.sh            install + build
#   BUILD_DIR=b tools/setup.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}

APT_PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libopenvdb-dev libopenvdb-tools libboost-iostreams-dev   # OpenVDB 10.0.1 (+ Boost: docs/build.md pitfall 1)
  libeigen3-dev libtbb-dev zlib1g-dev
  libhdf5-dev hdf5-tools
  libcli11-dev libgtest-dev libbenchmark-dev nlohmann-json3-dev
  python3 python3-pip
  slurm-wlm slurm-client                                   # the farm test's one-node cluster
)
missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" > /dev/null
fi

# Python for the bench, plot and check scripts: h5py, numpy, matplotlib for the python3 on PATH.
# openjd-cli: the Open Job Description runner the farm test validates and runs the template with;
# pysplashsurf: splashsurf, the peer of the accuracy benchmark.
if ! python3 -c "import h5py, numpy, matplotlib" 2>/dev/null || ! command -v openjd > /dev/null \
   || ! command -v pysplashsurf > /dev/null; then
  echo "setup: installing h5py numpy matplotlib openjd-cli pysplashsurf for $(command -v python3)"
  python3 -m pip install --quiet h5py numpy matplotlib openjd-cli pysplashsurf 2>/dev/null \
    || python3 -m pip install --quiet --break-system-packages h5py numpy matplotlib openjd-cli pysplashsurf
fi

cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release > "$BUILD_DIR.configure.log" 2>&1 \
  || { cat "$BUILD_DIR.configure.log"; exit 1; }
cmake --build "$BUILD_DIR" -j "$(nproc)"
echo "setup: built into $BUILD_DIR/"
