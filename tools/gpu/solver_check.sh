#!/usr/bin/env bash
# On the GPU machine: builds everything that needs no OpenCV (core, geometry, solver, checkpoint,
# UniMatch) against PyTorch's bundled LibTorch 2.x with CUDA, runs their tests ([cuda] included)
# and the PnP and UniMatch benchmarks; with UNIMATCH_SRC set to a checkout of the official code,
# also times it (tools/bench_unimatch_official.py) in the same run. Needs .device/ from
# tools/gpu/prepare_solver_check.sh. Output goes to ${OUT:-.device/out}.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${OUT:-.device/out}
mkdir -p "$out"
torch_prefix=$(python3 -c 'import torch; print(torch.utils.cmake_prefix_path)')
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$out/gpu.txt"
python3 -c 'import torch; print("torch", torch.__version__, "cuda", torch.version.cuda)' | tee -a "$out/gpu.txt"
cmake -S . -B build-gpu -G Ninja -DCMAKE_BUILD_TYPE=Release -DSFVO_WITHOUT_OPENCV=ON \
  -DCMAKE_PREFIX_PATH="$torch_prefix;$PWD/.device/deps" -DSFVO_SHARED_DIR="$PWD/.device/shared" \
  -DCMAKE_CUDA_ARCHITECTURES=90 >"$out/configure.log" 2>&1 || { tail -40 "$out/configure.log"; exit 1; }
# SFVO_GPU_LEAN=1 builds only what the [cuda] tests and the benchmarks need (a short device lease).
targets=()
[ -n "${SFVO_GPU_LEAN:-}" ] && targets=(--target sfvo_bench test_solver test_model test_loss test_core)
# SFVO_GPU_LEAN=2: the benchmark, the solver and model tests only, the headline figures only.
[ "${SFVO_GPU_LEAN:-}" = 2 ] && targets=(--target sfvo_bench test_solver test_model test_core)
# SFVO_GPU_LEAN=3 (a lease of about 5 minutes): the benchmark alone; attention and the e2e profile.
[ "${SFVO_GPU_LEAN:-}" = 3 ] && targets=(--target sfvo_bench)
# SFVO_GPU_LEAN=4 (a lease of about 4 minutes): e2e with CUDA graphs first (fp32, bf16 and fp16,
# no export), attention, then the core and model [cuda] cases; no profile.
[ "${SFVO_GPU_LEAN:-}" = 4 ] && targets=(--target sfvo_bench test_core test_model)
# SFVO_GPU_LEAN=5 (the shortest, for a lease nearly spent): the benchmark alone; e2e with CUDA
# graphs, then attention. No tests, no profile.
[ "${SFVO_GPU_LEAN:-}" = 5 ] && targets=(--target sfvo_bench)
# SFVO_GPU_LEAN=6 (a lease of about 4 minutes): the project's own CUDA kernels against LibTorch's
# layers in one run (e2e with CUDA graphs, and pnp, each with and without them), then the core,
# solver and model [cuda] cases.
[ "${SFVO_GPU_LEAN:-}" = 6 ] && targets=(--target sfvo_bench test_core test_solver test_model)
if ! cmake --build build-gpu -j 16 "${targets[@]}" >"$out/build.log" 2>&1; then
  grep -E "error|Error" -A5 "$out/build.log" | head -60
  # The profiler's C++ API is the part most likely to differ in a new LibTorch, and unity batches
  # the likeliest to meet a CUDA-only name clash, the graph capture the newest CUDA-only code:
  # without all three, once more.
  echo "build failed; again without sfvo_bench's profiler, unity batches and CUDA graphs"
  cmake -S . -B build-gpu -DSFVO_BENCH_PROFILER=OFF -DSFVO_UNITY_BUILD=OFF -DSFVO_ENABLE_CUDA_GRAPHS=OFF >>"$out/configure.log" 2>&1
  cmake --build build-gpu -j 16 "${targets[@]}" >"$out/build.log" 2>&1 || { grep -E "error|Error" -A5 "$out/build.log" | head -60; exit 1; }
fi
echo "build ok"
# Each stage bounded, so one slow stage cannot cost the others' results.
stage() { local name=$1 limit=$2; shift 2; echo "== $name"; timeout "$limit" "$@" 2>&1 | tee "$out/$name.txt" || echo "$name: exit $?"; }
if [ "${SFVO_GPU_LEAN:-}" = 4 ] || [ "${SFVO_GPU_LEAN:-}" = 5 ]; then
  stage bench_e2e 70 ./build-gpu/tools/bench/sfvo_bench e2e --tf32 --precisions fp32,bf16,fp16 --warmup 3 --iters 10 \
    --cuda-graph --no-export
  stage bench_attention 20 ./build-gpu/tools/bench/sfvo_bench attention --tf32 --iters 10
  if [ "${SFVO_GPU_LEAN}" = 4 ]; then
    stage test_core 30 ./build-gpu/tests/core/test_core "[cuda]"
    stage test_model 60 ./build-gpu/tests/model/test_model "[cuda]"
  fi
  rm -f "$out/configure.log" "$out/build.log"
  exit 0
fi
if [ "${SFVO_GPU_LEAN:-}" = 6 ]; then
  e2e=(./build-gpu/tools/bench/sfvo_bench e2e --tf32 --precisions fp32,bf16,fp16 --warmup 3 --iters 10 --cuda-graph --no-export)
  # SFVO_PLAIN_INSTANCE_NORM=1 / SFVO_PLAIN_LAYER_NORM=1: LibTorch's norms; SFVO_FUSED_PNP_BLOCKS=1:
  # one block per problem; --recompute-flow-features: frame t's flow CNN features computed again.
  stage bench_e2e 70 "${e2e[@]}"
  stage bench_e2e_plain_layer_norm 70 env SFVO_PLAIN_LAYER_NORM=1 "${e2e[@]}"
  stage bench_e2e_plain 70 env SFVO_PLAIN_INSTANCE_NORM=1 SFVO_PLAIN_LAYER_NORM=1 SFVO_FUSED_PNP_BLOCKS=1 "${e2e[@]}" \
    --recompute-flow-features
  stage bench_pnp 40 ./build-gpu/tools/bench/sfvo_bench pnp --repeats 10
  stage bench_pnp_one_block 40 env SFVO_FUSED_PNP_BLOCKS=1 ./build-gpu/tools/bench/sfvo_bench pnp --repeats 10
  stage test_cuda 150 bash -c 'for t in core solver model; do ./build-gpu/tests/$t/test_$t "[cuda]" 2>&1 | tail -40; done'
  rm -f "$out/configure.log" "$out/build.log"
  exit 0
fi
if [ "${SFVO_GPU_LEAN:-}" = 3 ]; then
  stage bench_attention 30 ./build-gpu/tools/bench/sfvo_bench attention --tf32 --iters 10
  mkdir -p .device/traces
  profile=(--profile .device/traces/e2e --profile-frames 5)
  grep -q "SFVO_BENCH_PROFILER:BOOL=OFF" build-gpu/CMakeCache.txt && profile=()
  stage bench_e2e 90 ./build-gpu/tools/bench/sfvo_bench e2e --tf32 --precisions fp32,bf16 --warmup 3 --iters 15 "${profile[@]}"
  python3 tools/gpu/summarise_trace.py .device/traces/e2e.fp32.json .device/traces/e2e.bf16.json \
    --frames 5 --top 30 --out-dir "$out" || echo "summarise_trace: exit $?"
  rm -f "$out/configure.log" "$out/build.log"
  exit 0
fi
if [ -z "${SFVO_GPU_LEAN:-}" ]; then
  ctest --test-dir build-gpu -j 8 --output-on-failure >"$out/ctest.log" 2>&1 || true
  tail -5 "$out/ctest.log"
  grep -E "Failed|\*\*\*" "$out/ctest.log" | head -20 || true
elif [ "${SFVO_GPU_LEAN}" = 2 ] && [ -n "${SFVO_GPU_QUICK:-}" ]; then
  : # SFVO_GPU_QUICK=1 (a lease of a few minutes): the [cuda] cases below, and the e2e figures only.
elif [ "${SFVO_GPU_LEAN}" = 2 ]; then
  ./build-gpu/tests/solver/test_solver >"$out/test_solver.log" 2>&1 || true
  tail -2 "$out/test_solver.log"
  grep -B3 -A12 "FAILED" "$out/test_solver.log" | head -80 || true
else
  ./build-gpu/tests/solver/test_solver 2>&1 | tail -2
  ./build-gpu/tests/model/test_model "[sfvo],[objective],[parity]" 2>&1 | tail -2
  ./build-gpu/tests/loss/test_loss 2>&1 | tail -2
fi
for t in core solver model; do
  if [ -x ./build-gpu/tests/$t/test_$t ]; then ./build-gpu/tests/$t/test_$t "[cuda]" 2>&1 | tail -4 || true; fi
done
[ -z "${SFVO_GPU_QUICK:-}" ] && stage bench_matmul 30 ./build-gpu/tools/bench/sfvo_bench matmul
stage bench_pnp 60 ./build-gpu/tools/bench/sfvo_bench pnp --repeats "$([ -n "${SFVO_GPU_QUICK:-}" ] && echo 10 || echo 50)"
if [ "${SFVO_GPU_LEAN:-}" = 2 ]; then
  # auto is the fused kernel on CUDA; a profiler trace per precision says where the frame's GPU
  # time goes (the traces stay on the machine, their sums come back).
  stage bench_attention 40 ./build-gpu/tools/bench/sfvo_bench attention --tf32
  mkdir -p .device/traces
  profile=(--profile .device/traces/e2e --profile-frames 5)
  grep -q "SFVO_BENCH_PROFILER:BOOL=OFF" build-gpu/CMakeCache.txt && profile=()
  stage bench_e2e 120 ./build-gpu/tools/bench/sfvo_bench e2e --tf32 --precisions fp32,bf16 --cuda-graph "${profile[@]}"
  python3 tools/gpu/summarise_trace.py .device/traces/e2e.fp32.json .device/traces/e2e.bf16.json \
    --frames 5 --top 30 --out-dir "$out" || echo "summarise_trace: exit $?"
  [ -z "${SFVO_GPU_QUICK:-}" ] && stage bench_sfvo 60 ./build-gpu/tools/bench/sfvo_bench sfvo --tf32 --sizes 480x640 --precisions fp32,bf16
  # At most 8 files come back from a call; these are in the output above or only needed on failure.
  rm -f "$out/configure.log" "$out/build.log" "$out/bench_matmul.txt"
  exit 0
fi
stage bench_sfvo 90 ./build-gpu/tools/bench/sfvo_bench sfvo --tf32 --precisions fp32,bf16
stage bench_e2e 90 ./build-gpu/tools/bench/sfvo_bench e2e --tf32 --precisions fp32,bf16 --cuda-graph
stage bench_train 150 ./build-gpu/tools/bench/sfvo_bench train --tf32 --iters 5 --warmup 2
stage bench_match_tf32 60 ./build-gpu/tools/bench/sfvo_bench match --devices cuda --tf32
stage bench_match_fp32 40 ./build-gpu/tools/bench/sfvo_bench match --devices cuda --precisions fp32
if [ -n "${UNIMATCH_SRC:-}" ]; then
  stage bench_official_tf32 60 python3 tools/bench_unimatch_official.py "$UNIMATCH_SRC" --tf32
  stage bench_official_fp32 40 python3 tools/bench_unimatch_official.py "$UNIMATCH_SRC" --precisions fp32
fi
