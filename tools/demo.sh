#!/usr/bin/env bash
# The main job on an embedded default: installs what is missing, builds, and runs it. Until the
# learned pipeline ships, that is the SFVO PnP solver on generated stereo-VO pose problems.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/build.sh
BUILD_DIR=${SFVO_BUILD_DIR:-build}
"$BUILD_DIR/tools/sfvo_pnp_demo" "$@"
