#!/usr/bin/env bash
# The evidence of issue 8 for the small synthetic runs (configs/synthetic_small*.json): exports the
# end-to-end model, the two heads of the confidence ablation and the untrained network (fp16
# weights), runs the held-out comparison (tools/results/evaluate.sh), the solver-iteration curves
# (sfvo_convergence) and the confidence maps (sfvo_confidence_maps) of the end-to-end model, and
# writes them into docs/results/ (docs/results.md describes them).
#
#   tools/results/synthetic_small.sh [OUT_DIR]     (default runs/results_small)
#
# Models (a training checkpoint or an exported model each):
#   SFVO_CHECKPOINT      the end-to-end model (default models/sfvo_synthetic_small.pt, the shipped one)
#   SFVO_HEAD_DECOUPLED  the head-only arms on the shipped UniMatch (defaults runs/head_decoupled_s8/
#   SFVO_HEAD_COUPLED    and runs/head_coupled_s8/checkpoint.pt: docs/results.md, sessions 9-10,
#                        says how they are trained); a row whose file is absent is left out, with a
#                        line on stderr, since a fresh clone has no runs/
#   SFVO_COUPLED         if set, the coupled arm trained end to end like SFVO_CHECKPOINT (a `coupled`
#                        row; tools/results/train_ablation.sh trains both arms)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/results_small}
build=${SFVO_BUILD_DIR:-build}
docs=docs/results
sfvo=${SFVO_CHECKPOINT:-models/sfvo_synthetic_small.pt}
mkdir -p "$out/models" "$docs"
export_row() {  # export_row NAME CHECKPOINT: one fp16 export, or a note when the checkpoint is absent
  if [ ! -f "$2" ]; then
    echo "synthetic_small.sh: no $1 row: $2 not found" >&2
    return 0
  fi
  "$build/tools/sfvo_export" --checkpoint "$2" --weights fp16 --out "$out/models/$1.pt"
  names+=("$1")
}
names=()
[ -f "$sfvo" ] || { echo "synthetic_small.sh: SFVO_CHECKPOINT $sfvo not found" >&2; exit 1; }
export_row sfvo "$sfvo"
export_row head_decoupled "${SFVO_HEAD_DECOUPLED:-runs/head_decoupled_s8/checkpoint.pt}"
export_row head_coupled "${SFVO_HEAD_COUPLED:-runs/head_coupled_s8/checkpoint.pt}"
"$build/tools/sfvo_export" --untrained configs/synthetic_small.json --weights fp16 --out "$out/models/untrained.pt"
names+=(untrained)
if [ -n "${SFVO_COUPLED:-}" ]; then
  [ -f "$SFVO_COUPLED" ] || { echo "synthetic_small.sh: SFVO_COUPLED $SFVO_COUPLED not found" >&2; exit 1; }
  export_row coupled "$SFVO_COUPLED"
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
