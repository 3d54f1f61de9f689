#!/usr/bin/env bash
# On the GPU machine, one call: the whole project (OpenCV included) against PyTorch's bundled
# LibTorch 2.x with CUDA, from .device/ as tools/gpu/prepare_full_build.sh leaves it. Unpacks the
# carried dependencies, builds everything, runs the whole test suite ([cuda] cases included), then
# every benchmark, each under its own time limit: pnp, sfvo, e2e (by stage, the exported model,
# CUDA graphs), train, match and, with UNIMATCH_SRC set to a checkout of the official code, the
# official Python UniMatch on the same card. If the full build fails it says why and falls back to
# tools/gpu/solver_check.sh (no OpenCV). Output goes to ${OUT:-.device/out}.
# SFVO_FULL_TESTS=0 skips the tests (a benchmark-only lease), =cuda runs only the [cuda] cases; SFVO_STAGES (comma-separated, default
# all) picks the benchmark stages, so that one lease can be split over calls of 10 minutes.
# SFVO_BUILD_TARGETS (space-separated) builds only those targets: what the training scripts need.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${OUT:-.device/out}
mkdir -p "$out"
deps=${TMPDIR:-/tmp}/sfvo_full_deps
rm -rf "$deps" && mkdir -p "$deps"
tar -C "$deps" -xJf .device/full_deps.tar.xz
torch_prefix=$(python3 -c 'import torch; print(torch.utils.cmake_prefix_path)')
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$out/gpu.txt"
python3 -c 'import torch; print("torch", torch.__version__, "cuda", torch.version.cuda)' | tee -a "$out/gpu.txt"
build=build-gpu-full
targets=()
for target in ${SFVO_BUILD_TARGETS:-}; do targets+=(--target "$target"); done
if ! cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_PREFIX_PATH="$torch_prefix;$deps;$PWD/.device/deps" -DOpenCV_DIR="$deps/lib/cmake/opencv4" \
    -DSFVO_SHARED_DIR="$PWD/.device/shared" -DCMAKE_CUDA_ARCHITECTURES=90 >"$out/configure.log" 2>&1 ||
   ! cmake --build "$build" -j "$(nproc)" "${targets[@]}" >"$out/build.log" 2>&1; then
  echo "full build failed:"
  tail -30 "$out/configure.log"
  [ -f "$out/build.log" ] && grep -E "error|Error" -A5 "$out/build.log" | head -60
  # The profiler's C++ API is the part most likely to differ in a new LibTorch, and unity batches
  # the likeliest to meet a CUDA-only name clash, the graph capture the newest CUDA-only code:
  # without all three, once more.
  echo "again without sfvo_bench's profiler, unity batches and CUDA graphs"
  if ! cmake -S . -B "$build" -DSFVO_BENCH_PROFILER=OFF -DSFVO_UNITY_BUILD=OFF -DSFVO_ENABLE_CUDA_GRAPHS=OFF >>"$out/configure.log" 2>&1 ||
     ! cmake --build "$build" -j "$(nproc)" "${targets[@]}" >"$out/build.log" 2>&1; then
    grep -E "error|Error" -A5 "$out/build.log" | head -40
    echo "falling back to tools/gpu/solver_check.sh (no OpenCV; the headline figures only)"
    SFVO_GPU_LEAN=${SFVO_GPU_LEAN:-2} exec bash tools/gpu/solver_check.sh
  fi
fi
echo "build ok"
# At most 8 files come back from a call: the build's logs only matter when it fails.
rm -f "$out/configure.log" "$out/build.log"
tests=${SFVO_FULL_TESTS:-1}
if [ "$tests" = 1 ]; then
  # 12 test processes with one OpenMP thread per core each would run 192 threads on 16 cores.
  OMP_NUM_THREADS=2 timeout 170 ctest --test-dir "$build" -j 12 --timeout 150 --output-on-failure >"$out/ctest.log" 2>&1 || true
  tail -5 "$out/ctest.log"
  grep -E "Failed|\*\*\*|Timeout" "$out/ctest.log" | head -20 || true
  # Whether a failure under -j 8 is the test's or the concurrency's: the failed ones again, alone.
  timeout 120 ctest --test-dir "$build" --rerun-failed --timeout 100 --output-on-failure >"$out/ctest_rerun.log" 2>&1 || true
  echo "-- failed ones rerun one at a time:"; tail -4 "$out/ctest_rerun.log"
fi
if [ "$tests" != 0 ]; then
  # A failing [cuda] case must not end the script before the benchmarks (set -e, pipefail).
  for t in core solver model pipeline deploy training; do
    if [ -x "$build/tests/$t/test_$t" ]; then
      echo "== test_$t [cuda]" | tee -a "$out/cuda_tests.log"
      "$build/tests/$t/test_$t" "[cuda]" >"$out/cuda_$t.tmp" 2>&1 || true
      cat "$out/cuda_$t.tmp" >>"$out/cuda_tests.log"
      tail -3 "$out/cuda_$t.tmp"
      grep -B3 -A12 "FAILED" "$out/cuda_$t.tmp" | head -80 || true
      rm -f "$out/cuda_$t.tmp"
    fi
  done
fi
bench=$build/tools/bench/sfvo_bench
stages=${SFVO_STAGES:-all}
stage() {
  local name=$1 limit=$2; shift 2
  [[ "$stages" == all || ",$stages," == *",${name#bench_},"* ]] || return 0
  echo "== $name"; timeout "$limit" "$@" 2>&1 | tee "$out/$name.txt" || echo "$name: exit $?"
}
stage bench_matmul 30 "$bench" matmul
stage bench_pnp 60 "$bench" pnp --repeats 50
stage bench_attention 40 "$bench" attention --tf32
# auto is the fused solver kernel on CUDA; the exported row runs the inference loader's path. A
# profiler trace per precision says where the frame's GPU time goes (traces stay here, sums return).
mkdir -p .device/traces
profile=(--profile .device/traces/e2e --profile-frames 5)
grep -q "SFVO_BENCH_PROFILER:BOOL=OFF" "$build/CMakeCache.txt" && profile=()
[ "${SFVO_E2E_PROFILE:-1}" = 0 ] && profile=()  # a short lease: the figures without the trace
stage bench_e2e ${SFVO_E2E_LIMIT:-150} "$bench" e2e --tf32 --precisions fp32,bf16,fp16 --cuda-graph "${profile[@]}"
if [[ "$stages" == all || ",$stages," == *",e2e,"* ]] && [ ${#profile[@]} -gt 0 ]; then
  python3 tools/gpu/summarise_trace.py .device/traces/e2e.fp32.json .device/traces/e2e.bf16.json \
    --frames 5 --top 30 --out-dir "$out" || echo "summarise_trace: exit $?"
fi
# The exports with the norms as the sfvo:: operators (the fused kernels in the export), each
# precision traced in; the network rows repeat bench_e2e's.
stage bench_e2e_kernels ${SFVO_E2E_LIMIT:-150} "$bench" e2e --tf32 --precisions fp32,bf16,fp16 --cuda-graph \
  --export-norm-kernels
# The tensor solver (SVD) in the same pipeline, for the before/after of the fused kernel.
stage bench_e2e_tensor 90 "$bench" e2e --tf32 --precisions fp32 --solver tensor --no-export
# The sync-free quaternion rotation update without a graph (auto is the SVD).
stage bench_e2e_quaternion 60 "$bench" e2e --tf32 --precisions fp32 --wahba quaternion --no-export
stage bench_sfvo 60 "$bench" sfvo --tf32 --sizes 480x640 --precisions fp32,bf16
stage bench_train ${SFVO_TRAIN_LIMIT:-150} "$bench" train --tf32 --sizes 320x640,352x1216 --batches 4,8 --iters 3 --warmup 1
stage bench_match_tf32 60 "$bench" match --devices cuda --tf32
if [ -n "${UNIMATCH_SRC:-}" ]; then
  stage bench_official_tf32 60 python3 tools/bench_unimatch_official.py "$UNIMATCH_SRC" --tf32
fi
# A trained checkpoint, carried, for the infer and precision stages.
checkpoint=${SFVO_PRECISION_CHECKPOINT:-runs/gpu_synthetic_small/checkpoint.pt}
# sfvo_infer on CUDA, plainly and with --cuda-graph: that checkpoint, or else the untrained network
# of configs/synthetic_small.json.
infer_source=$checkpoint
[ -f "$infer_source" ] || infer_source=configs/synthetic_small.json
if [[ "$stages" == all || ",$stages," == *",infer,"* ]]; then
  echo "== infer"
  timeout ${SFVO_INFER_LIMIT:-240} bash tools/gpu/infer_check.sh "$build" "$infer_source" 2>&1 | tee "$out/infer.txt" || echo "infer: exit $?"
fi
# The accuracy cost of mixed precision: the checkpoint on a held-out sfvo_synth sequence rendered
# here (evaluate.sh's static one: seed 9001, 640x192, 60 frames).
if [[ "$stages" == all || ",$stages," == *",precision,"* ]] && [ -f "$checkpoint" ]; then
  "$build/tools/sfvo_synth" --out .device-data/kitti_static --frames 60 --seed 9001 --width 640 --height 192 \
    --no-gray --textures .device/shared/textures >/dev/null
  stage bench_precision 120 "$bench" precision --tf32 --checkpoint "$checkpoint" --root .device-data/kitti_static \
    --sequence 00 --pairs 0
fi
