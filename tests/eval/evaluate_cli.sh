#!/usr/bin/env bash
# tools/results/evaluate.sh on one short KITTI-layout sequence: the classic, gt and still rows and a
# model row. Each run is evaluated against the ground truth of its own frames, and the sequence's
# ground truth is written once: a model run shortened with --max-frames (as a run stopped part-way
# is) shortens neither it nor the evaluation of the runs before it.
# Usage: evaluate_cli.sh SOURCE_DIR BUILD_DIR MODEL
set -u
source_dir="$1"; build="$2"; model="$3"; tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
evaluate() {
  SFVO_BUILD_DIR="$build" SFVO_RESULTS_FRAMES=5 SFVO_RESULTS_SEQUENCES=kitti_static \
    SFVO_RESULTS_TEXTURES="$source_dir/../shared/textures" bash "$source_dir/tools/results/evaluate.sh" "$tmp/out" "$@"
}
poses() { /usr/bin/python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["matched_poses"])' "$1"; }

evaluate >"$tmp/table.md" 2>"$tmp/stderr" || fail "evaluate.sh exited $?: $(cat "$tmp/stderr")"
gt="$tmp/out/data/kitti_static/groundtruth.txt"
[ "$(wc -l <"$gt")" = 5 ] || fail "the sequence's ground truth has $(wc -l <"$gt") poses, expected 5"
for method in classic gt still; do
  grep -q "^| $method | kitti_static | " "$tmp/table.md" || fail "no $method row: $(cat "$tmp/table.md")"
done
[ "$(poses "$tmp/out/classic/kitti_static.json")" = 5 ] || fail "classic: expected 5 poses evaluated"
cp "$gt" "$tmp/gt_before.txt"

SFVO_RESULTS_REUSE=1 SFVO_RESULTS_MODEL_ARGS="--max-frames 3" evaluate short="$model" >"$tmp/table2.md" 2>"$tmp/stderr" ||
  fail "evaluate.sh with a model row exited $?: $(cat "$tmp/stderr")"
cmp -s "$gt" "$tmp/gt_before.txt" || fail "a shortened run rewrote the sequence's ground truth ($(wc -l <"$gt") poses)"
[ "$(wc -l <"$tmp/out/short/kitti_static-gt.txt")" = 3 ] || fail "the short run's own ground truth: expected 3 poses"
[ "$(poses "$tmp/out/short/kitti_static.json")" = 3 ] || fail "short: expected 3 poses evaluated"
[ "$(poses "$tmp/out/classic/kitti_static.json")" = 5 ] || fail "classic, evaluated again: expected 5 poses"
grep -q '^| short | kitti_static | ' "$tmp/table2.md" || fail "no model row: $(cat "$tmp/table2.md")"
echo "evaluate_cli: ok"
