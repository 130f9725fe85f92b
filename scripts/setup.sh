#!/usr/bin/env bash
# Installs what is missing (Debian packages only), then configures and builds hopstab in
# Release into build/. Safe to run again: it only installs and rebuilds what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake pkg-config git
  libeigen3-dev libboost-dev libboost-program-options-dev libtbb-dev
  libhdf5-dev hdf5-tools libgtest-dev libbenchmark-dev
  zlib1g-dev  # CRC-32 of the journal and the file seal (lib/io/journal.cpp)
  libnlopt-cxx-dev coinor-libipopt-dev
  python3 python3-h5py python3-matplotlib python3-numpy
  python3-scipy  # scripts/aslip_truncation_check.py: the independent all-orders check behind a manifest explanation
  clang libclang-rt-14-dev clang-format
  chromium
  python3-xarray python3-h5netcdf  # tests/cli/test_xarray.py: result files open in xarray
  strace  # tests/cli/test_status_counts.py: delays a reader's open to force a race
)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

JOBS=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$JOBS" "$@"
