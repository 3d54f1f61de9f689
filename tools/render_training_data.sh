#!/usr/bin/env bash
# Renders the sfvo_synth training data a config names, the way every synthetic run of issue 8 was
# trained: the sequences 00..NN of the config's first training set and first validation set, each
# under its own root, KITTI layout at the config's sample size, seed 101 + index, every third
# sequence with two moving cars, the set's synthetic_frames frames (120 unless it says). A set whose
# dataset is `euroc` gets EuRoC-layout sequences instead (names ending in their index, e.g.
# SYNTH_03): 752x480 distorted gray images as in the real dataset, seed 201 + index, every third
# with two moving boxes (120 frames are 6 s at 20 Hz). The set's synthetic_texture_variants (0)
# goes to sfvo_synth's --texture-variants, and its synthetic_textures (SFVO_TEXTURES when empty) to
# --textures. Complete sequences already there are kept; one of another length or with other
# variants is an error, not reused.
#
#   tools/render_training_data.sh CONFIG [--set KEY=VALUE ...]   (prints the run's output_dir)
#
# Environment: SFVO_BUILD_DIR (build), SFVO_TEXTURES (../shared/textures).
set -euo pipefail
cd "$(dirname "$0")/.."
config=$1
shift
build=${SFVO_BUILD_DIR:-build}
textures=${SFVO_TEXTURES:-../shared/textures}
# The config as sfvo_train resolves it, --set overrides included: one line per sequence.
plan=$("$build/train/sfvo_train" --config "$config" "$@" --print-config |
  python3 -c '
import json, sys
c = json.load(sys.stdin)
s = c["data"]["samples"]
print(c["training"]["output_dir"])
seen = set()
for key in ("train", "validation"):
    for item in c["data"][key][:1]:
        for name in item["sequences"]:
            if (item["root"], name) in seen: continue
            seen.add((item["root"], name))
            print(item["dataset"], item["root"], item["synthetic_frames"], item["synthetic_texture_variants"],
                  s["width"], s["height"], name, item["synthetic_textures"])')
output_dir=$(head -1 <<<"$plan")
renders=()
while read -r dataset root frames variants width height name set_textures; do
  digits=${name##*[!0-9]}
  [ -n "$digits" ] || { echo "render_training_data.sh: sequence $name: expected a name ending in its index" >&2; exit 2; }
  index=$((10#$digits))
  dynamic=$(( index % 3 == 2 ? 2 : 0 ))
  if [ "$dataset" = euroc ]; then
    # The ground truth is written last: the sequence is complete.
    done_file=$root/$name/mav0/state_groundtruth_estimate0/data.csv
    rendered=$(( $(wc -l 2>/dev/null <"$root/$name/mav0/cam0/data.csv" || echo 1) - 1 ))  # less its header
    layout=(--layout euroc --seed $((201 + index)))
  else
    done_file=$root/poses/$name.txt  # written last: the sequence is complete
    rendered=$(wc -l 2>/dev/null <"$done_file" || echo 0)
    layout=(--layout kitti --seed $((101 + index)) --width "$width" --height "$height" --no-gray)
  fi
  # The variants a sequence was rendered with (none before they existed, session 33).
  stamp=$root/$name.texture_variants
  if [ -f "$done_file" ]; then
    had=$(cat "$stamp" 2>/dev/null || echo 0)
    [ "$rendered" -eq "$frames" ] && [ "$had" -eq "$variants" ] && continue
    echo "render_training_data.sh: $root/$name has $rendered frames and $had texture variants," \
      "the config asks for $frames and $variants; remove it" >&2
    exit 2
  fi
  photos=${set_textures:-$textures}
  # sfvo_synth tops a missing folder up with procedural textures: a typo would go unnoticed.
  [ -d "$photos" ] ||
    { echo "render_training_data.sh: $name: synthetic_textures / SFVO_TEXTURES $photos: no such folder" >&2; exit 2; }
  mkdir -p "$root"
  { "$build/tools/sfvo_synth" --out "$root" --sequence "$name" "${layout[@]}" --frames "$frames" --dynamic "$dynamic" \
      --textures "$photos" --texture-variants "$variants" --threads 2 >/dev/null && echo "$variants" >"$stamp"; } &
  renders+=("$!:$root/$name")
done < <(tail -n +2 <<<"$plan")
failed=0
for render in ${renders[@]+"${renders[@]}"}; do
  wait "${render%%:*}" || { echo "render_training_data.sh: sfvo_synth failed for ${render#*:}" >&2; failed=1; }
done
[ "$failed" = 0 ] || exit 1
echo "$output_dir"
