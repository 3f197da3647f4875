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
  libblosc-dev                                             # blosc.h: vdb/LeafBufferBytes.h (also an OpenVDB dependency)
  libhdf5-dev hdf5-tools
  libcli11-dev libgtest-dev libbenchmark-dev nlohmann-json3-dev
  python3 python3-pip
  pybind11-dev python3-dev                                 # the Python module (python/)
  slurm-wlm slurm-client                                   # the farm test's one-node cluster
  shellcheck                                               # test repo.shellcheck: every *.sh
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
# pysplashsurf: splashsurf, the peer of the accuracy benchmark; usd-core: Pixar's USD for
# tools/usd/usd_sequence.py and the USD tests; pytest: the Python module's tests.
PIP_PACKAGES=(h5py numpy matplotlib pytest openjd-cli pysplashsurf usd-core)
if ! python3 -c "import h5py, numpy, matplotlib, pytest, pxr.Usd" 2>/dev/null || ! command -v openjd > /dev/null \
   || ! command -v pysplashsurf > /dev/null; then
  echo "setup: installing ${PIP_PACKAGES[*]} for $(command -v python3)"
  python3 -m pip install --quiet "${PIP_PACKAGES[@]}" 2>/dev/null \
    || python3 -m pip install --quiet --break-system-packages "${PIP_PACKAGES[@]}"
fi

cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release > "$BUILD_DIR.configure.log" 2>&1 \
  || { cat "$BUILD_DIR.configure.log"; exit 1; }
cmake --build "$BUILD_DIR" -j "$(nproc)"
echo "setup: built into $BUILD_DIR/"

# The Python module (built for the python3 on PATH): a .pth file in that interpreter's
# site-packages puts $BUILD_DIR/python on its path, so `import vdb_aniso_mesh` works anywhere.
if ls "$BUILD_DIR"/python/vdb_aniso_mesh*.so > /dev/null 2>&1; then
  module_dir=$(cd "$BUILD_DIR/python" && pwd)
  site=$(python3 -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
  if { [ -d "$site" ] || mkdir -p "$site"; } 2>/dev/null && echo "$module_dir" > "$site/vdb_aniso_mesh.pth" 2>/dev/null; then
    echo "setup: python3 imports vdb_aniso_mesh from $module_dir ($site/vdb_aniso_mesh.pth)"
  else
    echo "setup: to import vdb_aniso_mesh: export PYTHONPATH=$module_dir"
  fi
fi
