# Sourced by the GPU training scripts (train_synthetic.sh, train_ablation.sh) with their arguments
# (CONFIG [--set KEY=VALUE ...]): sets `config`, `train_args` (the rest, for sfvo_train), `out` (the
# folder that comes back from the call, ${OUT:-.device/out}), `build` (${SFVO_BUILD_DIR:-build-gpu-full},
# built first by full_check.sh with no tests and no benchmarks when it has no sfvo_train), `start`
# and `data_output_dir`: the config's training.output_dir after tools/render_training_data.sh has
# rendered its data from ${SFVO_TEXTURES:-.device/shared/textures}.
config=${1:?usage: CONFIG [--set KEY=VALUE ...]}
shift
train_args=("$@")
out=${OUT:-.device/out}
build=${SFVO_BUILD_DIR:-build-gpu-full}
mkdir -p "$out"
if [ ! -x "$build/train/sfvo_train" ]; then
  SFVO_FULL_TESTS=0 SFVO_STAGES=none bash tools/gpu/full_check.sh >"$out/build_stage.txt" 2>&1 || true
  tail -3 "$out/build_stage.txt"
fi
start=$(date +%s)
data_output_dir=$(SFVO_BUILD_DIR="$build" SFVO_TEXTURES=${SFVO_TEXTURES:-.device/shared/textures} \
  bash tools/render_training_data.sh "$config" "${train_args[@]}")
echo "rendered the training data in $(( $(date +%s) - start )) s"
