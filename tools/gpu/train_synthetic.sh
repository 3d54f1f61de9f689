#!/usr/bin/env bash
# On the GPU machine, one call: renders the sfvo_synth training data a config names and trains it
# for at most a wall-clock budget, then leaves the checkpoint (in 6 MB pieces: a larger file does not
# come back) and run_files.tar (log, config, loss plot, stdout, checksum) in ${OUT:-.device/out}.
# Join with `cat checkpoint.pt.part-* > checkpoint.pt` and check against checkpoint.sha256. Builds
# the training programs first when build-gpu-full/ has no sfvo_train and no carried .device/gpu_bin
# fits (tools/gpu/training_setup.sh); then training_binaries.tar.xz comes back too (8 files).
#
#   SFVO_TRAIN_SECONDS=420 bash tools/gpu/train_synthetic.sh configs/synthetic_small_long.json [--set KEY=VALUE ...]
#   SFVO_CALL_SECONDS=560 bash tools/gpu/train_synthetic.sh CONFIG   (the call's whole budget; training_setup.sh)
#
# Arguments after the config go to sfvo_train (e.g. --set training.output_dir=...); SFVO_BUILD_DIR
# picks another build (default build-gpu-full), so that the same script runs a long CPU run here.
#
# The data: tools/render_training_data.sh, textures from ${SFVO_TEXTURES:-.device/shared/textures}. The config's init
# checkpoint, if any, must have been carried to the path the config names.
set -euo pipefail
cd "$(dirname "$0")/../.."
source tools/gpu/training_setup.sh "$@"
output_dir=$data_output_dir
# SIGINT makes sfvo_train write its checkpoint and stop; --foreground sends it to sfvo_train alone,
# once; timeout then exits 124 (0: the run finished first).
seconds=$(training_seconds 420)
echo "training for at most $seconds s"
status=0
timeout --foreground -s INT "$seconds" "$build/train/sfvo_train" --config "$config" "${train_args[@]}" >"$out/train_stdout.txt" 2>&1 || status=$?
echo "sfvo_train exit $status after $(( $(date +%s) - start )) s"
tail -5 "$out/train_stdout.txt"
# At most 8 files come back from a call: the log, config, plot, stdout and checksum go in one tar,
# beside the checkpoint's pieces (6 for a full checkpoint of the small config).
if [ -f "$output_dir/checkpoint.pt" ]; then
  sha256sum "$output_dir/checkpoint.pt" >"$output_dir/checkpoint.sha256"
  split -b 6M "$output_dir/checkpoint.pt" "$out/checkpoint.pt.part-"
fi
# The build's log and the card's name go in the tar too: with them beside the six pieces and the
# tar, a call that built first had nine files, and the tar did not come back (session 32).
mkdir -p "$output_dir"
mv "$out/train_stdout.txt" "$output_dir/train_stdout.txt"
for f in build_stage.txt gpu.txt; do [ -f "$out/$f" ] && mv "$out/$f" "$output_dir/$f"; done
tar -C "$output_dir" -cf "$out/run_files.tar" --ignore-failed-read \
  train_log.jsonl config.json loss.png train_stdout.txt checkpoint.sha256 build_stage.txt gpu.txt 2>/dev/null || true
ls -la "$out"
