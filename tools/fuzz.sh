#!/usr/bin/env bash
# Builds the libFuzzer targets with clang into build-fuzz/ and runs each for a while over a copy of
# its seed corpus. Any outcome other than success or sfvo::InputError is a finding: libFuzzer
# writes the input as crash-* into the run's folder and the script lists them at the end.
#
#   tools/fuzz.sh [seconds per target, default 120] [target ...]
#
# Targets: fuzz_text_inputs fuzz_evaluation fuzz_npy fuzz_zip_checksums fuzz_checkpoint_pickle
# fuzz_checkpoint_archive (all by default). docs/fuzzing.md says what each covers.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
seconds=${1:-120}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(fuzz_text_inputs fuzz_evaluation fuzz_npy fuzz_zip_checksums fuzz_checkpoint_pickle fuzz_checkpoint_archive)
command -v clang++ >/dev/null || { echo "fuzz.sh: needs clang++ (apt-get install clang)" >&2; exit 2; }

BUILD_DIR=$(realpath -m "${SFVO_FUZZ_BUILD_DIR:-build-fuzz}")
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Release \
  -DSFVO_BUILD_FUZZERS=ON -DSFVO_BUILD_TESTS=OFF -DSFVO_BUILD_TOOLS=OFF >/dev/null
# Only the fuzz targets: the programs of this tree would link instrumented libraries without ASan.
nice cmake --build "$BUILD_DIR" -j "${SFVO_JOBS:-$(nproc)}" --target "${targets[@]}"

work=$(realpath -m "${SFVO_FUZZ_WORK:-$BUILD_DIR/runs}")
found=0
for target in "${targets[@]}"; do
  case $target in
    fuzz_text_inputs) seeds=fuzz/corpus_text; extra=(-max_len=4096) ;;
    fuzz_evaluation) seeds=fuzz/corpus_evaluation; extra=(-max_len=16384) ;;
    fuzz_npy) seeds=fuzz/corpus_npy; extra=(-max_len=1024) ;;
    fuzz_zip_checksums) seeds=fuzz/corpus_archive; extra=(-max_len=2048 -dict=$root/fuzz/zip.dict) ;;
    fuzz_checkpoint_pickle) seeds=fuzz/corpus; extra=(-max_len=4096 -dict=$root/fuzz/pickle.dict) ;;
    fuzz_checkpoint_archive) seeds=fuzz/corpus_archive; extra=(-max_len=2048) ;;
    *) echo "fuzz.sh: unknown target $target" >&2; exit 2 ;;
  esac
  corpus=$work/$target/corpus
  mkdir -p "$corpus" "$work/$target/findings"
  cp -n "$seeds"/* "$corpus"/
  # Fork mode keeps going after a finding; leak detection is off for LibTorch 1.13's
  # PyTorchStreamReader, which leaks its miniz state when its constructor throws (upstream's).
  (cd "$work/$target/findings" &&
    ASAN_OPTIONS=detect_leaks=0 nice "$BUILD_DIR/fuzz/$target" "$corpus" "${extra[@]}" \
      -fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1 -max_total_time="$seconds" \
      -rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=10 > ../fuzz.log 2>&1) || true
  stats=$(grep -o '#[0-9]*: cov: [0-9]*' "$work/$target/fuzz.log" | tail -1 || true)
  count=$(find "$work/$target/findings" -name 'crash-*' -o -name 'oom-*' -o -name 'timeout-*' | wc -l)
  echo "$target: ${seconds} s, executions and coverage ${stats:-unknown (see $work/$target/fuzz.log)}, findings: $count"
  found=$((found + count))
done
if [ "$found" -gt 0 ]; then
  echo "findings are in $work/*/findings; replay one with: ASAN_OPTIONS=detect_leaks=0 $BUILD_DIR/fuzz/<target> <file>"
  exit 1
fi
