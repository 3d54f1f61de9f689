#!/usr/bin/env bash
# Renders the sfvo_synth training data a config names, the way every synthetic run of issue 8 was
# trained: sequences 00..NN of the config's first training root plus its validation sequence, KITTI
# layout at the config's sample size, seed 101 + index, every third sequence with two moving cars,
# 120 frames. A config whose first training set is `euroc` gets EuRoC-layout sequences instead
# (names ending in their index, e.g. SYNTH_03): 752x480 distorted gray images as in the real
# dataset, seed 201 + index, every third with two moving boxes, 120 frames (6 s at 20 Hz).
# Complete sequences already there are kept.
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
# The config as sfvo_train resolves it, --set overrides included.
read -r dataset root width height output_dir sequences < <("$build/train/sfvo_train" --config "$config" "$@" --print-config |
  python3 -c '
import json, sys
c = json.load(sys.stdin)
train, validation = c["data"]["train"][0], c["data"]["validation"][0]
names = sorted(set(train["sequences"]) | set(validation["sequences"]))
s = c["data"]["samples"]
print(train["dataset"], train["root"], s["width"], s["height"], c["training"]["output_dir"], ",".join(names))')
IFS=, read -ra names <<<"$sequences"
for name in "${names[@]}"; do
  digits=${name##*[!0-9]}
  [ -n "$digits" ] || { echo "render_training_data.sh: sequence $name: expected a name ending in its index" >&2; exit 2; }
  index=$((10#$digits))
  dynamic=$(( index % 3 == 2 ? 2 : 0 ))
  if [ "$dataset" = euroc ]; then
    # The ground truth is written last: the sequence is complete.
    [ -f "$root/$name/mav0/state_groundtruth_estimate0/data.csv" ] && continue
    layout=(--layout euroc --seed $((201 + index)))
  else
    [ -f "$root/poses/$name.txt" ] && continue  # written last: the sequence is complete
    layout=(--layout kitti --seed $((101 + index)) --width "$width" --height "$height" --no-gray)
  fi
  "$build/tools/sfvo_synth" --out "$root" --sequence "$name" "${layout[@]}" --frames 120 --dynamic "$dynamic" \
    --textures "$textures" --threads 2 >/dev/null &
done
wait
echo "$output_dir"
