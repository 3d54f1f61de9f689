#!/usr/bin/env bash
# Issue 8's end-to-end confidence ablation (paper Table IV): every arm trained the way the shipped
# model was (docs/results.md, sessions 3 and 5), UniMatch included, from one shared correspondence
# pretraining. The arms differ in solver.mode only.
#
#   tools/results/train_ablation.sh OUT_DIR [ARM ...]      (arms: decoupled coupled; default both)
#
#   OUT_DIR/pretrain     configs/synthetic_small_pretrain.json, 4 epochs             712 steps
#   OUT_DIR/ARM/e2e      configs/synthetic_small.json, from pretrain's UniMatch,
#                        5 epochs                                                    890 steps
#   OUT_DIR/ARM/long1    configs/synthetic_small_long.json from e2e, lr 5e-5,
#                        warm-up 200                                                2856 steps
#   OUT_DIR/ARM/long2    the same from long1, warm-up 100, 5 epochs                 1785 steps
#
# The shipped model's GPU runs of the first three stages were cut by their time budget, at 679,
# 751 and 2767 steps of these schedules; here every stage completes its epochs.
#
# Resumable across sessions: a stage with OUT_DIR/.../done is skipped, one with a checkpoint and no
# `done` is resumed (bitwise, docs/training.md), so SIGINT (exit 130) and a rerun lose nothing. The
# arms run side by side, SFVO_THREADS_PER_ARM (1) threads each; the pretraining gets all of them.
# Environment: SFVO_BUILD_DIR (build), SFVO_TEXTURES (../shared/textures).
set -uo pipefail
cd "$(dirname "$0")/../.."
out=${1:?usage: train_ablation.sh OUT_DIR [ARM ...]}
shift
arms=("$@")
[ ${#arms[@]} -gt 0 ] || arms=(decoupled coupled)
build=${SFVO_BUILD_DIR:-build}
threads=${SFVO_THREADS_PER_ARM:-1}
for arm in "${arms[@]}"; do
  case $arm in decoupled|coupled) ;; *) echo "train_ablation.sh: unknown arm '$arm' (decoupled, coupled)" >&2; exit 2 ;; esac
done

stage() {  # stage THREADS DIR CONFIG [--set KEY=VALUE ...]: one training stage, resumed where it stopped
  local threads=$1 dir=$2 config=$3
  shift 3
  [ -f "$dir/done" ] && return 0
  local resume=()
  [ -f "$dir/checkpoint.pt" ] && resume=(--resume "$dir/checkpoint.pt")
  mkdir -p "$dir"
  local status=0
  OMP_NUM_THREADS=$threads "$build/train/sfvo_train" --config "$config" "${resume[@]}" \
    --set training.output_dir="$dir" --set training.progress=never "$@" >>"$dir/stdout.txt" 2>&1 || status=$?
  tail -n 1 "$dir/stdout.txt"
  [ $status -eq 0 ] && touch "$dir/done"
  return $status
}

arm_chain() {  # arm_chain ARM: the three stages of one arm
  local arm=$1 dir=$out/$1
  stage "$threads" "$dir/e2e" configs/synthetic_small.json --set solver.mode="$arm" \
    --set training.init.checkpoint="$out/pretrain/checkpoint.pt" --set training.epochs=5 &&
  stage "$threads" "$dir/long1" configs/synthetic_small_long.json --set solver.mode="$arm" \
    --set training.init.checkpoint="$dir/e2e/checkpoint.pt" --set training.lr=5e-5 \
    --set training.scheduler.warmup_steps=200 &&
  stage "$threads" "$dir/long2" configs/synthetic_small_long.json --set solver.mode="$arm" \
    --set training.init.checkpoint="$dir/long1/checkpoint.pt" --set training.lr=5e-5 \
    --set training.scheduler.warmup_steps=100 --set training.epochs=5
}

# All the data first: the arms side by side would otherwise render the same sequences twice at once.
for config in configs/synthetic_small_pretrain.json configs/synthetic_small.json configs/synthetic_small_long.json; do
  SFVO_BUILD_DIR=$build bash tools/render_training_data.sh "$config" >/dev/null || exit 1
done
stage $((threads * ${#arms[@]})) "$out/pretrain" configs/synthetic_small_pretrain.json --set training.epochs=4 || exit $?
pids=()
for arm in "${arms[@]}"; do
  arm_chain "$arm" &
  pids+=($!)
done
status=0
for pid in "${pids[@]}"; do wait "$pid" || status=$?; done
exit $status
