#!/usr/bin/env bash
# The held-out comparison of issue 8: renders synthetic test sequences with seeds no training set
# uses, runs every method over them with sfvo_infer, evaluates each run with sfvo_eval (one JSON per
# method and sequence) and writes the table (tools/results/results_table.py).
#
#   tools/results/evaluate.sh OUT_DIR [NAME=MODEL.pt ...] > table.md
#
# Rows: classic (SGBM + DIS), gt (the ground-truth oracle, where the sequence has dense ground
# truth), still (every pose the first: the floor for small motions; RPE only, since the alignment
# of one point is singular) and one per NAME=MODEL.pt (exported models: e.g. sfvo=, coupled=,
# untrained= from `sfvo_export --untrained configs/synthetic.json`). SFVO_RESULTS_REUSE=1 keeps
# the runs whose JSON is already in OUT_DIR and evaluates their trajectories again (an interrupted
# evaluation, rows added to a table, or a newer sfvo_eval). `tools/results/results_table.py --axes
# OUT_DIR` gives the same runs' RPE by camera axis (biases, and yaw traded against sideways motion).
# Each run leaves METHOD/SEQUENCE.{txt,json,log,png}, -timing.csv and -gt.txt (the ground truth of
# its own frames, which it is evaluated against); data/SEQUENCE/groundtruth.txt is written once, from
# the classic run.
# Environment: SFVO_BUILD_DIR (build), SFVO_RESULTS_FRAMES (60), SFVO_RESULTS_MODEL_ARGS (more
# sfvo_infer flags for every model row, split at spaces), SFVO_RESULTS_SEQUENCES (which of
# the sequences below; default the two KITTI-layout ones every earlier table used; the _b and _c
# ones are four more of the same kind, the _d ones two more),
# SFVO_RESULTS_TEXTURES (the held-out texture folder; default opencv-doc's images that show no
# training texture's scene, see heldout_textures; before session 19 the held-out sequences drew
# from the training photographs too). The EuRoC-layout sequences are distorted, unrectified
# gray images as in the real dataset; their dense ground truth (for the gt row) is sfvo_synth's
# extension of the layout, which sequences rendered before session 31 lack.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:?usage: evaluate.sh OUT_DIR [NAME=MODEL.pt ...]}
shift
build=${SFVO_BUILD_DIR:-build}
frames=${SFVO_RESULTS_FRAMES:-60}
mkdir -p "$out"

# name layout seed dynamic width height
all_sequences=(
  "kitti_static kitti 9001 0 640 192"
  "kitti_dynamic kitti 9002 3 640 192"
  "euroc_static euroc 9003 0 752 480"
  "euroc_dynamic euroc 9004 3 752 480"
  # Four more KITTI-layout ones (session 28): two sequences decided too little between two models.
  "kitti_static_b kitti 9011 0 640 192"
  "kitti_dynamic_b kitti 9012 3 640 192"
  "kitti_static_c kitti 9013 0 640 192"
  "kitti_dynamic_c kitti 9014 3 640 192"
  # Two more (session 30), for a check on sequences that no choice between models had looked at.
  "kitti_static_d kitti 9015 0 640 192"
  "kitti_dynamic_d kitti 9016 3 640 192"
  # Two more EuRoC-layout ones (session 35), for a check of a threshold read off the two above.
  "euroc_static_b euroc 9005 0 752 480"
  "euroc_dynamic_b euroc 9006 3 752 480"
)
read -ra selected <<<"${SFVO_RESULTS_SEQUENCES:-kitti_static kitti_dynamic}"
sequences=()
for name in "${selected[@]}"; do
  found=
  for spec in "${all_sequences[@]}"; do [ "${spec%% *}" = "$name" ] && found=$spec; done
  [ -n "$found" ] || { echo "evaluate.sh: SFVO_RESULTS_SEQUENCES: no sequence $name" >&2; exit 2; }
  sequences+=("$found")
done
# Held-out textures: photographs no training set draws from. Training sets are rendered from
# ../shared/textures (tools/render_training_data.sh), and 12 of those files are also among
# opencv-doc's sample images, byte for byte, with other views of the same scenes beside them
# (graf1 and graf3, aero1 and aero3, leuvenA and leuvenB). The held-out folder links opencv-doc's
# images whose bytes and whose scene (the name without its trailing view number or letter) match
# no training texture. SFVO_RESULTS_TEXTURES names another folder instead.
texture_scene() { local stem; stem=$(basename "${1%.*}"); stem=${stem%%[0-9]*}; echo "${stem%[A-Z]}"; }
heldout_textures() {
  if [ -n "${SFVO_RESULTS_TEXTURES:-}" ]; then realpath "$SFVO_RESULTS_TEXTURES"; return; fi
  local source=/usr/share/doc/opencv-doc/examples/data training=${SFVO_TRAINING_TEXTURES:-../shared/textures}
  local dir=$out/heldout_textures file used scenes
  [ -d "$source" ] || { echo "evaluate.sh: no $source (apt-get install opencv-doc) for the held-out textures" >&2; exit 2; }
  used=$(md5sum "$training"/* 2>/dev/null | cut -d' ' -f1)
  scenes=$(for file in "$training"/*; do texture_scene "$file"; done)
  mkdir -p "$dir"
  for file in "$source"/*.jpg "$source"/*.png; do
    [ -f "$file" ] || continue
    grep -qx "$(md5sum <"$file" | cut -d' ' -f1)" <<<"$used" && continue
    grep -qxF "$(texture_scene "$file")" <<<"$scenes" && continue
    ln -sfn "$file" "$dir/$(basename "$file")"
  done
  realpath "$dir"
}
textures=$(heldout_textures)

for spec in "${sequences[@]}"; do
  read -r name layout seed dynamic width height <<<"$spec"
  stamp="$out/data/$name/textures.txt"
  if [ -d "$out/data/$name" ]; then
    # A sequence rendered from other textures (or before the held-out folder existed) is not reused.
    [ "$(cat "$stamp" 2>/dev/null)" = "$textures" ] && continue
    echo "evaluate.sh: $out/data/$name was rendered from other textures than $textures; remove it" >&2
    exit 2
  fi
  gray=(); [ "$layout" = kitti ] && gray=(--no-gray)
  "$build/tools/sfvo_synth" --layout "$layout" --out "$out/data/$name" --frames "$frames" --seed "$seed" \
    --dynamic "$dynamic" --width "$width" --height "$height" --textures "$textures" "${gray[@]}" >/dev/null
  echo "$textures" >"$stamp"
done

# EuRoC's ground truth starts after its first image: TUM files pair the poses by timestamp.
trajectory_format() { if [ "$1" = euroc ]; then echo tum; else echo kitti; fi; }

run() {  # run METHOD SEQUENCE LAYOUT ARGS...: one sfvo_infer run and its evaluation
  local method=$1 name=$2 layout=$3; shift 3
  local dataset=(--dataset kitti-color --sequence 00) format
  format=$(trajectory_format "$layout")
  [ "$layout" = euroc ] && dataset=(--dataset euroc --sequence SYNTH_01)
  mkdir -p "$out/$method"
  # Each run writes the ground truth of its own frames beside its trajectory: sfvo_infer rewrites
  # that file as it goes, and a run stopped part-way (or one given --max-frames) must not shorten
  # the ground truth that every other run of the sequence is evaluated against (session 35).
  local gt="$out/$method/$name-gt.txt" shared_gt="$out/data/$name/groundtruth.txt"
  # A reused run (its JSON marks it complete) keeps its trajectory and is evaluated again.
  if [ "${SFVO_RESULTS_REUSE:-0}" != 1 ] || [ ! -f "$out/$method/$name.json" ]; then
    if ! "$build/infer/sfvo_infer" "${dataset[@]}" --root "$out/data/$name" --no-progress --format "$format" \
        --out "$out/$method/$name.txt" --save-ground-truth "$gt" \
        --timing "$out/$method/$name-timing.csv" "$@" >"$out/$method/$name.log" 2>&1; then
      echo "evaluate.sh: $method on $name failed: $(tail -1 "$out/$method/$name.log")" >&2
      return 0
    fi
  fi
  # Runs reused from before session 36 have no file of their own.
  [ -f "$gt" ] || gt=$shared_gt
  # The sequence's ground truth (for the still row and the tools/results scripts) is the classic
  # run's, which has every frame (no SFVO_RESULTS_MODEL_ARGS such as --max-frames), written once and
  # replaced whole. Whatever order the runs come in, a model run never writes it.
  if [ "$method" = classic ] && [ ! -f "$shared_gt" ] && [ -f "$gt" ]; then
    cp "$gt" "$shared_gt.part" && mv "$shared_gt.part" "$shared_gt"
  fi
  "$build/tools/sfvo_eval" --gt "$gt" --est "$out/$method/$name.txt" --format "$format" \
    --json "$out/$method/$name.json" --plot "$out/$method/$name.png" >/dev/null ||
    echo "evaluate.sh: sfvo_eval of $method on $name failed" >&2
}

still() {  # still SEQUENCE LAYOUT: identity poses at the ground truth's frames, RPE only
  local name=$1 layout=$2 gt="$out/data/$1/groundtruth.txt" format
  format=$(trajectory_format "$layout")
  [ -f "$gt" ] || { echo "evaluate.sh: still on $name: no $gt (the classic run writes it)" >&2; return 0; }
  mkdir -p "$out/still"
  /usr/bin/python3 - "$gt" "$format" "$out/still/$name.txt" <<'PY'
import sys
gt, fmt, out = sys.argv[1:]
rows = [l.split() for l in open(gt) if l.strip() and not l.startswith("#")]
with open(out, "w") as f:
    for r in rows:
        f.write(f"{r[0]} 0 0 0 0 0 0 1\n" if fmt == "tum" else "1 0 0 0 0 1 0 0 0 0 1 0\n")
PY
  "$build/tools/sfvo_eval" --gt "$gt" --est "$out/still/$name.txt" --format "$format" --align none \
    --json "$out/still/$name.json" >/dev/null || { echo "evaluate.sh: sfvo_eval of still on $name failed" >&2; return 0; }
  /usr/bin/python3 - "$out/still/$name.json" <<'PY'
import json, sys
metrics = json.load(open(sys.argv[1]))
json.dump({k: v for k, v in metrics.items() if not k.startswith("ate_")}, open(sys.argv[1], "w"), indent=2)
PY
}

for spec in "${sequences[@]}"; do
  read -r name layout _ <<<"$spec"
  run classic "$name" "$layout" --correspondence classic
  still "$name" "$layout"
  run gt "$name" "$layout" --correspondence gt
  for entry in "$@"; do
    run "${entry%%=*}" "$name" "$layout" --correspondence model --model "${entry#*=}" ${SFVO_RESULTS_MODEL_ARGS:-}
  done
done
/usr/bin/python3 tools/results/results_table.py "$out"
