#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite (CTest over the Catch2 cases).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/build.sh
BUILD_DIR=${SFVO_BUILD_DIR:-build}
# install_deps.sh installed every optional test dependency (Gloo, python3-torch): a test that would
# skip for want of one fails instead (tests/support.h).
SFVO_TESTS_REQUIRE_ALL=1 ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)" "$@"
