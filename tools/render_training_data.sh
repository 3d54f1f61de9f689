#!/usr/bin/env bash
# Renders the sfvo_synth training data a config names, the way every synthetic run of issue 8 was
# trained: sequences 00..NN of the config's first training root plus its validation sequence, KITTI
# layout at the config's sample size, seed 101 + index, every third sequence with two moving cars,
# 120 frames. Complete sequences already there are kept.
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
read -r root width height output_dir sequences < <("$build/train/sfvo_train" --config "$config" "$@" --print-config |
  python3 -c '
import json, sys
c = json.load(sys.stdin)
train, validation = c["data"]["train"][0], c["data"]["validation"][0]
names = sorted(set(train["sequences"]) | set(validation["sequences"]))
s = c["data"]["samples"]
print(train["root"], s["width"], s["height"], c["training"]["output_dir"], ",".join(names))')
IFS=, read -ra names <<<"$sequences"
for name in "${names[@]}"; do
  [ -f "$root/poses/$name.txt" ] && continue  # written last: the sequence is complete
  index=$((10#$name))
  dynamic=$(( index % 3 == 2 ? 2 : 0 ))
  "$build/tools/sfvo_synth" --out "$root" --sequence "$name" --seed $((101 + index)) --frames 120 \
    --width "$width" --height "$height" --no-gray --dynamic "$dynamic" --textures "$textures" \
    --threads 2 >/dev/null &
done
wait
echo "$output_dir"
