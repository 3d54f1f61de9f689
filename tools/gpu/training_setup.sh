# Sourced by the GPU training scripts (train_synthetic.sh, train_ablation.sh) with their arguments
# (CONFIG [--set KEY=VALUE ...]): sets `config`, `train_args` (the rest, for sfvo_train), `out` (the
# folder that comes back from the call, ${OUT:-.device/out}), `build` (${SFVO_BUILD_DIR:-build-gpu-full},
# where full_check.sh builds the training programs alone when it has no sfvo_train, or a carried
# build, below), `start`
# and `data_output_dir`: the config's training.output_dir after tools/render_training_data.sh has
# rendered its data from ${SFVO_TEXTURES:-.device/shared/textures}.
#
# SFVO_CALL_SECONDS, when set, is the call's whole budget from here, build and rendering included:
# `training_seconds DEFAULT` then gives training what is left less SFVO_STOP_MARGIN (60 s) for the
# last step, the save and the tar, or less if SFVO_TRAIN_SECONDS (else DEFAULT) is less. In session
# 33 a build 40 s slower than the one before left a fixed SFVO_TRAIN_SECONDS no time for them, and
# the checkpoint came back only through a second call.
call_start=$(date +%s)
training_seconds() {
  local wanted=${SFVO_TRAIN_SECONDS:-$1} left
  if [ -n "${SFVO_CALL_SECONDS:-}" ]; then
    left=$(( SFVO_CALL_SECONDS - ($(date +%s) - call_start) - ${SFVO_STOP_MARGIN:-60} ))
    if [ "$left" -lt 30 ]; then
      echo "training_setup.sh: SFVO_CALL_SECONDS=$SFVO_CALL_SECONDS leaves $left s to train after the build and rendering" >&2
      return 2
    fi
    [ "$left" -lt "$wanted" ] && wanted=$left
  fi
  echo "$wanted"
}
config=${1:?usage: CONFIG [--set KEY=VALUE ...]}
shift
train_args=("$@")
out=${OUT:-.device/out}
build=${SFVO_BUILD_DIR:-build-gpu-full}
mkdir -p "$out"
# A build brought back from an earlier machine spares this one the build (carried_build.sh).
source tools/gpu/carried_build.sh
prebuilt=${SFVO_PREBUILT:-.device/gpu_bin}
if [ -z "${SFVO_BUILD_DIR:-}" ] && [ ! -x "$build/train/sfvo_train" ] && [ -x "$prebuilt/train/sfvo_train" ]; then
  if carried_build_usable "$prebuilt"; then
    build=$prebuilt
    echo "using the carried build in $prebuilt"
  else
    echo "the carried build in $prebuilt is of other sources or does not run here: building"
  fi
fi
if [ ! -x "$build/train/sfvo_train" ]; then
  SFVO_BUILD_TARGETS="${carried_programs[*]##*/}" SFVO_FULL_TESTS=0 SFVO_STAGES=none bash tools/gpu/full_check.sh \
    >"$out/build_stage.txt" 2>&1 || true
  tail -3 "$out/build_stage.txt"
  pack_carried_build "$build" "$out/training_binaries.tar.xz" || true
fi
start=$(date +%s)
data_output_dir=$(SFVO_BUILD_DIR="$build" SFVO_TEXTURES=${SFVO_TEXTURES:-.device/shared/textures} \
  bash tools/render_training_data.sh "$config" "${train_args[@]}")
echo "rendered the training data in $(( $(date +%s) - start )) s"
