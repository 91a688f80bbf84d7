#!/usr/bin/env bash
# Installs every Debian 12 package hdc-eval needs to build, test and run its tools.
# Idempotent; needs root (or sudo).
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git ccache mold
  libopencv-dev libopenimageio-dev openimageio-tools libopenexr-dev libhdf5-dev libeigen3-dev
  libceres-dev nlohmann-json3-dev libcli11-dev libyaml-cpp-dev libtbb-dev libdeflate-dev libpng-dev
  libgtest-dev libgmock-dev libbenchmark-dev libdnnl-dev
  libssl-dev
  python3 python3-numpy python3-torch python3-h5py python3-opencv python3-onnx
  python3-dev pybind11-dev python3-pybind11 python3-pytest python3-pil
  chromium
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} Debian packages present"
  exit 0
fi

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
