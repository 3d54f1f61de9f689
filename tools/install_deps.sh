#!/usr/bin/env bash
# Installs the Debian 12 packages the project builds and runs with (idempotent; needs root or sudo).
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libtorch-dev libopenblas0-pthread
  libopencv-dev libeigen3-dev libyaml-cpp-dev
  libcxxopts-dev nlohmann-json3-dev catch2
  opencv-doc
  libgloo-dev
  python3-torch  # the export test loads exported models with Python's torch.jit.load
  python3-numpy  # the sfvo_match test reads its .npy, .flo and .pfm outputs against the fixtures
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "Installing Debian packages: ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
