#!/usr/bin/env bash
# Gathers a wider pool of training photographs into one folder: ../shared/textures (16) and 15
# photographs from Debian's python3-skimage package (scikit-image's sample data: an astronaut, a
# cat, coffee, coins, brick, grass, gravel, the moon, a retina, ...). None of them is among
# opencv-doc's images, by bytes or by scene, so the held-out sequences (tools/results/evaluate.sh)
# stay held out. Render with it through SFVO_TEXTURES (tools/render_training_data.sh,
# tools/gpu/train_synthetic.sh).
#
#   tools/training_textures.sh OUT_DIR     (writes OUT_DIR/SOURCES.txt: each file's origin and sha256)
#
# The package is downloaded and unpacked, not installed (it would pull in SciPy); an installed one
# is used as it is. Environment: SFVO_TRAINING_TEXTURES (../shared/textures).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: tools/training_textures.sh OUT_DIR}
shared=${SFVO_TRAINING_TEXTURES:-../shared/textures}
# Photographs only: the package's charts, masks, logos and text pages make poor surfaces. The
# left view of the motorcycle stereo pair is renamed, since sfvo_synth skips files named *left*.
photos=(astronaut.png brick.png camera.png cell.png chelsea.png coffee.png coins.png grass.png gravel.png
  hubble_deep_field.jpg ihc.png moon.png retina.jpg rocket.jpg motorcycle_left.png)

data=/usr/lib/python3/dist-packages/skimage/data
if [ ! -f "$data/astronaut.png" ]; then
  unpacked=$(mktemp -d)
  trap 'rm -rf "$unpacked"' EXIT
  (cd "$unpacked" && apt-get download -q python3-skimage >/dev/null) ||
    { echo "training_textures.sh: could not download python3-skimage (apt-get download)" >&2; exit 2; }
  dpkg -x "$unpacked"/python3-skimage_*.deb "$unpacked/root"
  data=$unpacked/root$data
fi

mkdir -p "$out"
: >"$out/SOURCES.txt"
for file in "$shared"/*; do
  [ -f "$file" ] || continue
  cp "$file" "$out/"
  echo "$(sha256sum <"$file" | cut -d' ' -f1) shared/textures/$(basename "$file")" >>"$out/SOURCES.txt"
done
for name in "${photos[@]}"; do
  [ -f "$data/$name" ] || { echo "training_textures.sh: python3-skimage has no $name" >&2; exit 2; }
  target=skimage_${name/_left/}
  cp "$data/$name" "$out/$target"
  echo "$(sha256sum <"$data/$name" | cut -d' ' -f1) python3-skimage/$name -> $target" >>"$out/SOURCES.txt"
done
echo "training_textures.sh: $(($(wc -l <"$out/SOURCES.txt"))) photographs in $out" >&2
