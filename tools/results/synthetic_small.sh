#!/usr/bin/env bash
# The evidence of issue 8 for the small synthetic runs (configs/synthetic_small*.json): exports the
# end-to-end checkpoint, the two heads of the confidence ablation and the untrained network (fp16
# weights), runs the held-out comparison (tools/results/evaluate.sh), the solver-iteration curves
# (sfvo_convergence) and the confidence maps (sfvo_confidence_maps) of the end-to-end model, and
# writes them into docs/results/ (docs/results.md describes them).
#
#   tools/results/synthetic_small.sh [OUT_DIR]     (default runs/results_small)
#
# Checkpoints: SFVO_CHECKPOINT (runs/synthetic_small/checkpoint.pt), SFVO_HEAD_DECOUPLED
# (runs/head_decoupled/checkpoint.pt), SFVO_HEAD_COUPLED (runs/head_coupled/checkpoint.pt), and
# SFVO_COUPLED, if set: the coupled arm trained end to end like SFVO_CHECKPOINT (a `coupled` row;
# tools/results/train_ablation.sh trains both, e.g. SFVO_CHECKPOINT=runs/ablation/decoupled/long2/checkpoint.pt
# SFVO_COUPLED=runs/ablation/coupled/long2/checkpoint.pt).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/results_small}
build=${SFVO_BUILD_DIR:-build}
docs=docs/results
sfvo=${SFVO_CHECKPOINT:-runs/synthetic_small/checkpoint.pt}
mkdir -p "$out/models" "$docs"
"$build/tools/sfvo_export" --checkpoint "$sfvo" --weights fp16 --out "$out/models/sfvo.pt"
"$build/tools/sfvo_export" --checkpoint "${SFVO_HEAD_DECOUPLED:-runs/head_decoupled/checkpoint.pt}" --weights fp16 \
  --out "$out/models/head_decoupled.pt"
"$build/tools/sfvo_export" --checkpoint "${SFVO_HEAD_COUPLED:-runs/head_coupled/checkpoint.pt}" --weights fp16 \
  --out "$out/models/head_coupled.pt"
"$build/tools/sfvo_export" --untrained configs/synthetic_small.json --weights fp16 --out "$out/models/untrained.pt"
names=(sfvo head_decoupled head_coupled untrained)
if [ -n "${SFVO_COUPLED:-}" ]; then
  "$build/tools/sfvo_export" --checkpoint "$SFVO_COUPLED" --weights fp16 --out "$out/models/coupled.pt"
  names+=(coupled)
fi
models=()
for name in "${names[@]}"; do models+=("$name=$out/models/$name.pt"); done
SFVO_RESULTS_FRAMES=${SFVO_RESULTS_FRAMES:-60} bash tools/results/evaluate.sh "$out/eval" "${models[@]}" \
  >"$docs/table_small.md"
# The held-out dynamic sequence of evaluate.sh (seed 9002).
"$build/tools/sfvo_convergence" --checkpoint "$sfvo" --root "$out/eval/data/kitti_dynamic" --sequence 00 \
  --pairs 59 --iterations 30 --csv "$docs/convergence.csv" --plot "$docs/convergence.png" | tee "$docs/convergence.txt"
# The same head and solver on the ground-truth disparity and flow (reduced to 1/8), static sequence:
# the solver's own convergence under the learned weights, whatever the correspondences' error.
"$build/tools/sfvo_convergence" --checkpoint "$sfvo" --root "$out/eval/data/kitti_static" --sequence 00 \
  --pairs 0 --iterations 30 --oracle=both --csv "$docs/convergence_oracle.csv" --plot "$docs/convergence_oracle.png" |
  tee "$docs/convergence_oracle.txt"
"$build/tools/sfvo_confidence_maps" --checkpoint "$sfvo" --root "$out/eval/data/kitti_dynamic" --sequence 00 \
  --pairs 59 --frame 30 --plot "$docs/confidence.png" --json "$docs/confidence.json" | tee "$docs/confidence.txt"
