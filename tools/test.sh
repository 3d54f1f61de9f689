#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite (CTest over the Catch2 cases).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/build.sh
BUILD_DIR=${SFVO_BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)" "$@"
