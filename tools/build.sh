#!/usr/bin/env bash
# Configures and builds the project into build/ (installing the Debian dependencies if missing).
# Release by default: debug information grows the precompiled header from 570 MB to 714 MB and adds
# about a quarter to every translation unit; SFVO_BUILD_TYPE=RelWithDebInfo when you need it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install_deps.sh
BUILD_DIR=${SFVO_BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=${SFVO_BUILD_TYPE:-Release} "$@" >/dev/null
# Two jobs at most: each LibTorch translation unit needs about 1.5 GB of memory to compile.
cmake --build "$BUILD_DIR" -j "${SFVO_JOBS:-$(nproc)}"
