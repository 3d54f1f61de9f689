#!/usr/bin/env bash
# On the GPU machine: builds core, geometry and the solver against PyTorch's bundled LibTorch 2.x
# with CUDA, runs their tests ([cuda] included) and the PnP benchmark. Needs .device/deps from
# tools/gpu/prepare_solver_check.sh. Output goes to ${OUT:-.device/out}.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${OUT:-.device/out}
mkdir -p "$out"
torch_prefix=$(python3 -c 'import torch; print(torch.utils.cmake_prefix_path)')
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$out/gpu.txt"
python3 -c 'import torch; print("torch", torch.__version__, "cuda", torch.version.cuda)' | tee -a "$out/gpu.txt"
cmake -S . -B build-gpu -G Ninja -DCMAKE_BUILD_TYPE=Release -DSFVO_SOLVER_ONLY=ON \
  -DCMAKE_PREFIX_PATH="$torch_prefix;$PWD/.device/deps" -DSFVO_SHARED_DIR="$PWD/.device/shared" \
  -DCMAKE_CUDA_ARCHITECTURES=90 >"$out/configure.log" 2>&1 || { tail -40 "$out/configure.log"; exit 1; }
cmake --build build-gpu -j 16 >"$out/build.log" 2>&1 || { grep -E "error|Error" -A5 "$out/build.log" | head -60; exit 1; }
echo "build ok"
ctest --test-dir build-gpu -j 8 --output-on-failure >"$out/ctest.log" 2>&1 || true
tail -5 "$out/ctest.log"
grep -E "Failed|\*\*\*" "$out/ctest.log" | head -20 || true
./build-gpu/tests/solver/test_solver "[cuda]" -s 2>&1 | tail -3
./build-gpu/tools/bench/sfvo_bench pnp --repeats 50 | tee "$out/bench_pnp.txt"
