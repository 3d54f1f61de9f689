#!/usr/bin/env bash
# On the GPU machine, after tools/gpu/full_check.sh's build: sfvo_infer on CUDA as a user runs it,
# over a sfvo_synth sequence rendered there at 480x640 (seed 9001, 40 frames), with a model
# exported there for CUDA at that size; plainly, with --cuda-graph (one CPU thread, then every
# core), and as bf16 and fp16 --norm-kernels exports with --cuda-graph. Prints each run's summary
# (frames/s, mean stage times, the process's peak GPU memory in the first frame pair and after it),
# the median stage times per frame after the first three frames, and how far apart the plain and
# graph trajectories are.
# Then, for a trained SOURCE, the accuracy cost of mixed precision as a user meets it: the model
# exported at its training size in fp32, bf16 and fp16 (the last two with --norm-kernels), each run
# with --cuda-graph over a held-out 640x192 sequence (seed 9001, 60 frames; sfvo_infer resizes it
# to the model's size) and scored by sfvo_eval.
# Usage: infer_check.sh BUILD_DIR SOURCE, SOURCE a training checkpoint or an exported model (.pt)
# or an experiment config (.json: its untrained network, when no checkpoint fits beside the other
# carried files; the timings and the comparison hold, the trajectory itself means nothing).
set -euo pipefail
build=$1 source=$2
data=.device-data/kitti_480
if [ ! -d "$data" ]; then
  "$build/tools/sfvo_synth" --out "$data" --frames 40 --seed 9001 --width 640 --height 480 --no-gray \
    --textures .device/shared/textures >/dev/null
fi
model=.device-data/model_480x640_cuda.pt
weights=(--checkpoint "$source")
[[ "$source" == *.json ]] && weights=(--untrained "$source")
"$build/tools/sfvo_export" "${weights[@]}" --out "$model" --height 480 --width 640 --device cuda
# The mixed-precision exports for CUDA, for their time and their process's peak memory (sfvo_infer
# prints it), one configuration per process.
for precision in bf16 fp16; do
  "$build/tools/sfvo_export" "${weights[@]}" --out ".device-data/model_480x640_cuda_$precision.pt" --height 480 \
    --width 640 --device cuda --precision "$precision" --norm-kernels
done
# graph_all_cores: the graph run with LibTorch's CPU operators on every core, as sfvo_infer ran
# before --cpu-threads (its default on CUDA is one thread). graph_no_autotune: the graph run with
# cuDNN's heuristics instead of its autotuner, to see whether the autotuner makes the float32 first
# pair's peak (4.8 GB in session 28; capping cuDNN's workspace with CUDNN_CONV_WSCAP_DBG=1 did not
# move it) and what the heuristics cost per frame.
modes=(plain graph graph_no_autotune graph_all_cores graph_bf16 graph_fp16)
for mode in "${modes[@]}"; do
  flags=()
  [ "$mode" != plain ] && flags=(--cuda-graph)
  [ "$mode" = graph_all_cores ] && flags+=(--cpu-threads "$(nproc)")
  file=$model
  case $mode in
    graph_bf16) file=.device-data/model_480x640_cuda_bf16.pt ;;
    graph_fp16) file=.device-data/model_480x640_cuda_fp16.pt ;;
  esac
  [ "$mode" = graph_no_autotune ] && flags+=(--no-cudnn-autotune)
  echo "== sfvo_infer $mode"
  "$build/infer/sfvo_infer" --model "$file" --device cuda --root "$data" --sequence 00 --no-progress \
    --out ".device-data/trajectory_$mode.txt" --timing ".device-data/timing_$mode.csv" "${flags[@]}"
done
python3 - <<'PY'
import csv, statistics
def rows(path):
    return [[float(x) for x in line.split()] for line in open(path) if line.strip()]
a, b = rows(".device-data/trajectory_plain.txt"), rows(".device-data/trajectory_graph.txt")
diff = max(abs(x - y) for ra, rb in zip(a, b) for x, y in zip(ra, rb))
print(f"trajectories: {len(a)} and {len(b)} poses, max |plain - graph| over all entries {diff:.3e} m")
for mode in ("plain", "graph", "graph_no_autotune", "graph_all_cores", "graph_bf16", "graph_fp16"):
    with open(f".device-data/timing_{mode}.csv") as f:
        records = list(csv.DictReader(f))[3:]
    stages = [k for k in records[0] if k not in ("frame", "total_s")]
    medians = {k: statistics.median(float(r[k]) for r in records) * 1e3 for k in stages + ["total_s"]}
    print(f"{mode:5s} median ms per frame after 3: " + "  ".join(f"{k[:-2]} {v:.2f}" for k, v in medians.items()))
PY
[[ "$source" == *.json ]] && exit 0
acc=.device-data/kitti_static
if [ ! -d "$acc" ]; then
  "$build/tools/sfvo_synth" --out "$acc" --frames 60 --seed 9001 --width 640 --height 192 --no-gray \
    --textures .device/shared/textures >/dev/null
fi
for precision in fp32 bf16 fp16; do
  kernels=()
  [ "$precision" != fp32 ] && kernels=(--norm-kernels)
  "$build/tools/sfvo_export" --checkpoint "$source" --out ".device-data/model_$precision.pt" \
    --device cuda --precision "$precision" "${kernels[@]}"
  "$build/infer/sfvo_infer" --model ".device-data/model_$precision.pt" --device cuda --root "$acc" --sequence 00 \
    --cuda-graph --no-progress --out ".device-data/static_$precision.txt" --save-ground-truth .device-data/static_gt.txt \
    --timing ".device-data/static_timing_$precision.csv"
  "$build/tools/sfvo_eval" --gt .device-data/static_gt.txt --est ".device-data/static_$precision.txt" --format kitti \
    --json ".device-data/static_$precision.json" >/dev/null
done
python3 - <<'PY'
import json
def rows(path):
    return [[float(x) for x in line.split()] for line in open(path) if line.strip()]
reference = rows(".device-data/static_fp32.txt")
for p in ("fp32", "bf16", "fp16"):
    m = json.load(open(f".device-data/static_{p}.json"))
    est = rows(f".device-data/static_{p}.txt")
    gap = max(abs(x - y) for ra, rb in zip(reference, est) for x, y in zip(ra, rb))
    print(f"held-out sequence, {p}: ATE {m['ate_rmse']:.4f} m  RPE_t {m['rpe_trans_rmse']:.4f} m  "
          f"RPE_r {m['rpe_rot_deg_rmse']:.4f} deg  KITTI t_err {m['kitti_t_err_percent']}  "
          f"max |pose - fp32 pose| {gap:.3e}")
PY
