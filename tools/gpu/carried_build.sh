# Sourced by tools/gpu/training_setup.sh (and its test): a GPU machine's build of the training
# programs, brought back and carried to the next fresh machine. A machine's first build took 108 s
# of a 590 s call (140-185 s for everything, sessions 32-34); the carried one is ready in seconds.
# Run from the repository's root.

# What the training scripts run, as paths in a build folder: train_ablation.sh strips checkpoints.
carried_programs=(train/sfvo_train tools/sfvo_synth tools/sfvo_strip_checkpoint)

# The build's inputs: the C++, CUDA and CMake files. A build of other sources is not used, since
# it would train with code the checkout no longer has.
source_hash() {
  find sfvo train tools cmake CMakeLists.txt -type f \( -name '*.cpp' -o -name '*.h' -o -name '*.cu' -o -name '*.cuh' \
    -o -name '*.cmake' -o -name CMakeLists.txt \) | LC_ALL=C sort | xargs sha256sum | sha256sum | cut -d' ' -f1
}

# pack_carried_build BUILD ARCHIVE: the programs and their sources' hash, as an xz tar.
pack_carried_build() {
  local build=$1 archive=$2 program
  for program in "${carried_programs[@]}"; do [ -x "$build/$program" ] || return 1; done
  source_hash >"$build/source.sha256"
  tar -C "$build" -cf - "${carried_programs[@]}" source.sha256 | xz -1 >"$archive"
}

# carried_build_usable DIR: whether DIR (an unpacked archive) was built from these sources and its
# programs run here. They find OpenCV where full_check.sh unpacks .device/full_deps.tar.xz, and
# LibTorch in this machine's PyTorch: one of another version fails to start.
carried_build_usable() {
  local dir=$1 deps=${TMPDIR:-/tmp}/sfvo_full_deps program
  [ "$(cat "$dir/source.sha256" 2>/dev/null)" = "$(source_hash)" ] || return 1
  if [ -f .device/full_deps.tar.xz ]; then
    rm -rf "$deps" && mkdir -p "$deps" && tar -C "$deps" -xJf .device/full_deps.tar.xz || return 1
  fi
  for program in "${carried_programs[@]}"; do "$dir/$program" --help >/dev/null 2>&1 || return 1; done
}
