#!/usr/bin/env bash
# The long GPU call's carry (.device/deps, .device/shared, .device/full_deps.tar.xz) and the tree
# together must stay under the 64 MiB a call takes; the tracked PNG figures of docs/ are about 8 MB
# of it and no GPU run reads them. `park` moves them into the ignored .device/parked_images/ (paths
# kept), `restore` moves them back; run `restore` after the call, whatever it returned.
#
#   bash tools/gpu/park_images.sh park|restore
set -euo pipefail
cd "$(dirname "$0")/../.."
parked=.device/parked_images
case ${1:-} in
  park)
    git ls-files -z 'docs/*.png' | while IFS= read -r -d '' file; do
      [ -f "$file" ] || continue
      mkdir -p "$parked/$(dirname "$file")"
      mv "$file" "$parked/$file"
    done ;;
  restore)
    [ -d "$parked" ] || exit 0
    (cd "$parked" && find . -type f -name '*.png' -print0) | while IFS= read -r -d '' file; do
      mkdir -p "$(dirname "$file")"
      mv "$parked/$file" "$file"
    done ;;
  *) echo "usage: park_images.sh park|restore" >&2; exit 2 ;;
esac
