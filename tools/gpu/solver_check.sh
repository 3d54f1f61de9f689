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
cmake --build build-gpu -j 16 >"$out/build.log" 2>&1 || { grep -E "error|Error" -A5 "$out/build.log" | head -60; exit 1; }
echo "build ok"
ctest --test-dir build-gpu -j 8 --output-on-failure >"$out/ctest.log" 2>&1 || true
tail -5 "$out/ctest.log"
grep -E "Failed|\*\*\*" "$out/ctest.log" | head -20 || true
for t in solver model; do ./build-gpu/tests/$t/test_$t "[cuda]" 2>&1 | tail -2; done
./build-gpu/tools/bench/sfvo_bench pnp --repeats 50 | tee "$out/bench_pnp.txt"
./build-gpu/tools/bench/sfvo_bench match --devices cuda --tf32 | tee "$out/bench_match_tf32.txt"
./build-gpu/tools/bench/sfvo_bench match --devices cuda --precisions fp32 | tee "$out/bench_match_fp32.txt"
if [ -n "${UNIMATCH_SRC:-}" ]; then
  python3 tools/bench_unimatch_official.py "$UNIMATCH_SRC" --tf32 | tee "$out/bench_official_tf32.txt"
  python3 tools/bench_unimatch_official.py "$UNIMATCH_SRC" --precisions fp32 | tee "$out/bench_official_fp32.txt"
fi
