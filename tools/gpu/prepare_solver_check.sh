#!/usr/bin/env bash
# Prepares .device/ (ignored) with the header-only dependencies the GPU machine lacks (Catch2,
# cxxopts), copied from this machine's Debian packages, and the UniMatch fixtures, for
# tools/gpu/solver_check.sh there.
set -euo pipefail
cd "$(dirname "$0")/../.."
bash tools/install_deps.sh
rm -rf .device/deps && mkdir -p .device/deps/include .device/deps/lib/cmake
cp -r /usr/include/catch2 /usr/include/cxxopts.hpp .device/deps/include/
cp -r /usr/lib/cmake/Catch2 /usr/lib/cmake/cxxopts .device/deps/lib/cmake/
# Catch2's CMake package checks that its (unused here) prebuilt main library exists.
cp /usr/lib/libCatch2WithMain.a .device/deps/lib/
# The UniMatch parity fixtures (about 38 MB) the core and model tests read.
mkdir -p .device/shared/fixtures
rm -rf .device/shared/fixtures/unimatch
cp -r ../shared/fixtures/unimatch .device/shared/fixtures/
du -sh .device
