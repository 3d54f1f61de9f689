#!/usr/bin/env bash
# On the GPU machine, one call: issue 8's end-to-end confidence ablation (paper Table IV). Both
# arms, decoupled and coupled, start from the same weights (the config's init) and seed, train
# side by side on one GPU on the same rendered data for at most SFVO_TRAIN_SECONDS (or what
# SFVO_CALL_SECONDS leaves: tools/gpu/training_setup.sh), and come back
# as weights-only checkpoints (sfvo_strip_checkpoint: two full checkpoints with their optimizer
# state are over the 64 MiB a call brings back) plus one tar per arm (log, config, loss plot,
# stdout, checksum) in ${OUT:-.device/out}. Builds first when build-gpu-full/ has no sfvo_train.
#
#   SFVO_TRAIN_SECONDS=480 bash tools/gpu/train_ablation.sh configs/synthetic_small_e2e.json [--set KEY=VALUE ...]
#
# Arguments after the config go to both arms' sfvo_train; each arm's output_dir is the config's
# with the arm's name in place of its last part (runs/e2e_decoupled, runs/e2e_coupled).
# SFVO_BUILD_DIR picks another build (default build-gpu-full), so that the script runs here too.
set -euo pipefail
cd "$(dirname "$0")/../.."
source tools/gpu/training_setup.sh "$@"
parent=$(dirname "$data_output_dir")
prefix=$(basename "$data_output_dir")
prefix=${prefix%_*}
seconds=$(training_seconds 480)
pids=()
for mode in decoupled coupled; do
  dir="$parent/${prefix}_$mode"
  mkdir -p "$dir"
  # SIGINT makes sfvo_train write its checkpoint and stop; --foreground sends it to sfvo_train alone,
  # once; timeout then exits 124 (0: the run finished first).
  timeout --foreground -s INT "$seconds" "$build/train/sfvo_train" --config "$config" "${train_args[@]}" \
    --set "solver.mode=$mode" --set "training.output_dir=$dir" >"$dir/train_stdout.txt" 2>&1 &
  pids+=($!)
done
for i in 0 1; do
  status=0
  wait "${pids[$i]}" || status=$?
  echo "arm $i: sfvo_train exit $status after $(( $(date +%s) - start )) s"
done
for mode in decoupled coupled; do
  dir="$parent/${prefix}_$mode"
  tail -3 "$dir/train_stdout.txt"
  if [ -f "$dir/checkpoint.pt" ]; then
    "$build/tools/sfvo_strip_checkpoint" --checkpoint "$dir/checkpoint.pt" --out "$out/${prefix}_$mode.pt"
    sha256sum "$out/${prefix}_$mode.pt" >"$dir/weights.sha256"
  fi
  tar -C "$dir" -cf "$out/${prefix}_${mode}_files.tar" --ignore-failed-read \
    train_log.jsonl config.json loss.png train_stdout.txt weights.sha256 2>/dev/null || true
done
ls -la "$out"
