#!/usr/bin/env bash
# Installs what cutflow needs on Debian 12 (only the packages that are missing), then configures
# and builds it in Release into ./build. Runs apt-get directly as root, through sudo otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(build-essential cmake git pkg-config ccache
          libcgal-dev libeigen3-dev libboost-dev libboost-iostreams-dev libgmp-dev libmpfr-dev
          libsuitesparse-dev libopenblas-dev libmetis-dev doctest-dev zlib1g-dev
          slurm-wlm munge  # slurm-wlm, munge: the slurm test (scripts/slurm)
          chromium  # chromium: the report.html tests (headless, SwiftShader WebGL)
          librsvg2-dev  # librsvg2-dev (with libcairo2-dev): pattern.pdf
          python3-dev pybind11-dev python3-pybind11 python3-numpy python3-pytest  # the Python module and its tests
          doxygen)  # the API reference (cmake --build build --target docs)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "cutflow setup: installing ${missing[*]}"
  if [ "$(id -u)" -eq 0 ]; then sudo_cmd=(); else sudo_cmd=(sudo); fi
  "${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -q
  "${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$jobs"
