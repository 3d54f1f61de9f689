#!/usr/bin/env bash
# The main job on an embedded default, with nothing downloaded: installs what is missing, builds,
# renders a KITTI-layout stereo sequence with exact ground truth (sfvo_synth), runs the odometry
# on it with the shipped learned model (models/sfvo_synthetic_small.pt, trained on sfvo_synth
# data only), with classic correspondences (SGBM + DIS) and with the ground-truth oracle, evaluates
# each (sfvo_eval) and writes the plots. Extra arguments go to sfvo_infer.
# Environment: SFVO_BUILD_DIR (build), SFVO_DEMO_OUT (<build>/demo), SFVO_DEMO_FRAMES (80),
# SFVO_DEMO_MODEL (models/sfvo_synthetic_small.pt).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/build.sh
BUILD_DIR=${SFVO_BUILD_DIR:-build}
OUT=${SFVO_DEMO_OUT:-$BUILD_DIR/demo}
FRAMES=${SFVO_DEMO_FRAMES:-80}
rm -rf "$OUT/data"
mkdir -p "$OUT"

# Colour cameras only: the dense ground truth of the oracle belongs to KITTI's camera 2.
"$BUILD_DIR/tools/sfvo_synth" --out "$OUT/data" --frames "$FRAMES" --seed 1 --width 640 --height 192 --no-gray

MODEL=${SFVO_DEMO_MODEL:-models/sfvo_synthetic_small.pt}
modes=(classic gt)
[ -f "$MODEL" ] && modes=(model classic gt)
for mode in "${modes[@]}"; do
  echo "== sfvo_infer --correspondence $mode"
  model_args=()
  [ "$mode" = model ] && model_args=(--model "$MODEL")
  "$BUILD_DIR/infer/sfvo_infer" --correspondence "$mode" "${model_args[@]}" --root "$OUT/data" --sequence 00 \
    --out "$OUT/$mode.txt" --save-ground-truth "$OUT/groundtruth.txt" --timing "$OUT/$mode-timing.csv" \
    --health "$OUT/$mode-health.csv" --covariance "$OUT/$mode-covariance.txt" "$@"
  "$BUILD_DIR/tools/sfvo_eval" --gt "$OUT/groundtruth.txt" --est "$OUT/$mode.txt" --format kitti \
    --json "$OUT/$mode-metrics.json" --plot "$OUT/$mode.png"
done
echo "demo outputs (trajectories, metrics, plots, timings, covariances) in $OUT"
