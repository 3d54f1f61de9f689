#!/usr/bin/env bash
# The held-out comparison of issue 8: renders synthetic test sequences with seeds no training set
# uses, runs every method over them with sfvo_infer, evaluates each run with sfvo_eval (one JSON per
# method and sequence) and writes the table (tools/results/results_table.py).
#
#   tools/results/evaluate.sh OUT_DIR [NAME=MODEL.pt ...] > table.md
#
# Rows: classic (SGBM + DIS), gt (the ground-truth oracle, where the sequence has dense ground
# truth) and one per NAME=MODEL.pt (exported models: e.g. sfvo=, coupled=, untrained= from
# `sfvo_export --untrained configs/synthetic.json`). Environment: SFVO_BUILD_DIR (build),
# SFVO_RESULTS_FRAMES (60).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:?usage: evaluate.sh OUT_DIR [NAME=MODEL.pt ...]}
shift
build=${SFVO_BUILD_DIR:-build}
frames=${SFVO_RESULTS_FRAMES:-60}
mkdir -p "$out"

# name layout seed dynamic width height
sequences=(
  "kitti_static kitti 9001 0 640 192"
  "kitti_dynamic kitti 9002 3 640 192"
)
for spec in "${sequences[@]}"; do
  read -r name layout seed dynamic width height <<<"$spec"
  [ -d "$out/data/$name" ] && continue
  "$build/tools/sfvo_synth" --layout "$layout" --out "$out/data/$name" --frames "$frames" --seed "$seed" \
    --dynamic "$dynamic" --width "$width" --height "$height" --no-gray >/dev/null
done

run() {  # run METHOD SEQUENCE ARGS...: one sfvo_infer run and its evaluation
  local method=$1 name=$2; shift 2
  mkdir -p "$out/$method"
  if ! "$build/infer/sfvo_infer" --dataset kitti-color --root "$out/data/$name" --sequence 00 --no-progress \
      --out "$out/$method/$name.txt" --save-ground-truth "$out/data/$name/groundtruth.txt" \
      --timing "$out/$method/$name-timing.csv" "$@" >"$out/$method/$name.log" 2>&1; then
    echo "evaluate.sh: $method on $name failed: $(tail -1 "$out/$method/$name.log")" >&2
    return 0
  fi
  "$build/tools/sfvo_eval" --gt "$out/data/$name/groundtruth.txt" --est "$out/$method/$name.txt" --format kitti \
    --json "$out/$method/$name.json" --plot "$out/$method/$name.png" >/dev/null
}

for spec in "${sequences[@]}"; do
  read -r name _ <<<"$spec"
  run classic "$name" --correspondence classic
  run gt "$name" --correspondence gt
  for entry in "$@"; do run "${entry%%=*}" "$name" --correspondence model --model "${entry#*=}"; done
done
/usr/bin/python3 tools/results/results_table.py "$out"
