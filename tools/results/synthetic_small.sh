#!/usr/bin/env bash
# The evidence of issue 8 for the two-stage small synthetic runs (configs/synthetic_small*.json):
# exports the trained decoupled and coupled checkpoints and the untrained network (fp16 weights),
# runs the held-out comparison (tools/results/evaluate.sh), the solver-iteration curves
# (sfvo_convergence) and the confidence-map figures (sfvo_confidence_maps), and copies the small
# outputs into docs/results/ (figures, table, JSON, training logs and loss plots).
#
#   tools/results/synthetic_small.sh [OUT_DIR]     (default runs/results_small)
#
# Needs runs/synthetic_small/checkpoint.pt and runs/synthetic_small_coupled/checkpoint.pt.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/results_small}
build=${SFVO_BUILD_DIR:-build}
docs=docs/results
mkdir -p "$out/models" "$docs"
"$build/tools/sfvo_export" --checkpoint runs/synthetic_small/checkpoint.pt --weights fp16 --out "$out/models/sfvo.pt"
"$build/tools/sfvo_export" --checkpoint runs/synthetic_small_coupled/checkpoint.pt --weights fp16 \
  --out "$out/models/coupled.pt"
"$build/tools/sfvo_export" --untrained configs/synthetic_small.json --weights fp16 --out "$out/models/untrained.pt"
SFVO_RESULTS_FRAMES=${SFVO_RESULTS_FRAMES:-60} bash tools/results/evaluate.sh "$out/eval" sfvo="$out/models/sfvo.pt" \
  coupled="$out/models/coupled.pt" untrained="$out/models/untrained.pt" >"$docs/synthetic_small_table.md"
for name in synthetic_small synthetic_small_coupled; do
  # The held-out dynamic sequence of evaluate.sh (seed 9002) at the size it was rendered.
  "$build/tools/sfvo_convergence" --checkpoint "runs/$name/checkpoint.pt" --root "$out/eval/data/kitti_dynamic" \
    --sequence 00 --pairs 59 --iterations 30 --csv "$docs/${name}_convergence.csv" \
    --plot "$docs/${name}_convergence.png" | tee "$docs/${name}_convergence.txt"
  "$build/tools/sfvo_confidence_maps" --checkpoint "runs/$name/checkpoint.pt" --root "$out/eval/data/kitti_dynamic" \
    --sequence 00 --pairs 59 --frame "${SFVO_FIGURE_FRAME:-30}" --plot "$docs/${name}_confidence.png" \
    --json "$docs/${name}_confidence.json" | tee "$docs/${name}_confidence.txt"
  cp "runs/$name/train_log.jsonl" "$docs/${name}_train_log.jsonl"
  cp "runs/$name/loss.png" "$docs/${name}_loss.png"
done
cp runs/synthetic_small_pretrain/train_log.jsonl "$docs/synthetic_small_pretrain_train_log.jsonl"
cp runs/synthetic_small_pretrain/loss.png "$docs/synthetic_small_pretrain_loss.png"
du -sh "$docs" "$out/models"/*
