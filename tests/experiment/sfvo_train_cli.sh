#!/usr/bin/env bash
# sfvo_train from the shell on configs/synthetic.json (shrunk by --set): a run writes its files,
# a resumed run continues it with the losses of an uninterrupted run, the exported model runs in
# sfvo_infer, bad input exits 2 with one line naming the key or file.
# Usage: sfvo_train_cli.sh SFVO_TRAIN SFVO_SYNTH CONFIG_DIR SFVO_EXPORT SFVO_INFER SFVO_STRIP_CHECKPOINT
set -u
train="$1"; synth="$2"; configs="$3"; export_bin="$4"; infer="$5"; strip="$6"; tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
expect_code() {  # expect_code CODE ARGS...: runs sfvo_train, checks the exit code (and one stderr line for 2)
  local want="$1"; shift
  "$train" "$@" >"$tmp/stdout" 2>"$tmp/stderr"; local got=$?
  [ "$got" = "$want" ] || fail "exit $got, expected $want: $* ($(tail -3 "$tmp/stderr"))"
  if [ "$want" = 2 ]; then [ "$(wc -l <"$tmp/stderr")" = 1 ] || fail "expected one line on stderr: $(cat "$tmp/stderr")"; fi
}
"$synth" --out "$tmp/data" --frames 5 --seed 3 --width 128 --height 64 --no-gray --threads 2 >/dev/null || fail "sfvo_synth"
small=(--config "$configs/synthetic.json"
       --set "data.train=[{\"dataset\": \"kitti-color\", \"root\": \"$tmp/data\", \"sequences\": [\"00\"]}]"
       --set "data.validation=[{\"dataset\": \"kitti-color\", \"root\": \"$tmp/data\", \"sequences\": [\"00\"]}]"
       --set data.samples.width=128 --set data.samples.height=64
       --set model.stereo.num_transformer_layers=1 --set model.flow.num_transformer_layers=1
       --set model.confidence.d_model=32 --set model.confidence.ffn_dim=64
       --set training.progress=never --set training.device=cpu --set training.num_workers=1
       --set training.output_dir="$tmp/run")

expect_code 0 "${small[@]}" --set training.epochs=1
for f in checkpoint.pt config.json train_log.jsonl loss.png; do [ -s "$tmp/run/$f" ] || fail "missing run/$f"; done
[ "$(grep -c '"type":"train"' "$tmp/run/train_log.jsonl")" = 2 ] || fail "expected 2 steps in epoch 1"
grep -q '"type":"validation"' "$tmp/run/train_log.jsonl" || fail "no validation record"
grep -Eq '"ate_m":[0-9][0-9.eE+-]*[,}]' "$tmp/run/train_log.jsonl" || fail "validation without a numeric ATE"
# sfvo_synth data has dense ground truth: the validation measures the flow against a zero field's.
grep -Eq '"epe_zero/flow_fwd":[0-9][0-9.eE+-]*[,}]' "$tmp/run/train_log.jsonl" || fail "validation without epe_zero/flow_fwd"
grep -q '"num_transformer_layers": 1' "$tmp/run/config.json" || fail "resolved config lacks the override"
grep -q "warning" "$tmp/stderr" && fail "a rendered sequence gave a warning: $(cat "$tmp/stderr")"

# Left and right swapped: training runs (nothing is wrong with the files) but says so first.
cp -r "$tmp/data" "$tmp/swapped"
mv "$tmp/swapped/sequences/00/image_2" "$tmp/swapped/sequences/00/left"
mv "$tmp/swapped/sequences/00/image_3" "$tmp/swapped/sequences/00/image_2"
mv "$tmp/swapped/sequences/00/left" "$tmp/swapped/sequences/00/image_3"
expect_code 0 "${small[@]}" --set training.epochs=1 --set training.output_dir="$tmp/swapped_run" \
  --set "data.train=[{\"dataset\": \"kitti-color\", \"root\": \"$tmp/swapped\", \"sequences\": [\"00\"]}]"
grep -q "sfvo_train: warning: kitti/00: left and right look swapped" "$tmp/stderr" ||
  fail "swapped cameras not named: $(cat "$tmp/stderr")"

expect_code 0 "${small[@]}" --set training.epochs=2 --resume "$tmp/run/checkpoint.pt"
[ "$(grep -c '"type":"train"' "$tmp/run/train_log.jsonl")" = 4 ] || fail "resume did not continue to 4 steps"
# The interrupted-and-resumed run has the loss sequence of an uninterrupted one.
expect_code 0 "${small[@]}" --set training.epochs=2 --set training.output_dir="$tmp/straight"
totals() { grep -o '"type":"train".*"total":[^,]*' "$1" | sed 's/.*"total"://'; }
[ "$(totals "$tmp/run/train_log.jsonl")" = "$(totals "$tmp/straight/train_log.jsonl")" ] ||
  fail "resumed losses differ: $(totals "$tmp/run/train_log.jsonl" | tr '\n' ' ') vs $(totals "$tmp/straight/train_log.jsonl" | tr '\n' ' ')"

# Export the trained model and run it over the sequence with sfvo_infer.
"$export_bin" --checkpoint "$tmp/run/checkpoint.pt" --out "$tmp/model.pt" --iterations 10 >/dev/null || fail "sfvo_export"
"$infer" --model "$tmp/model.pt" --dataset kitti-color --root "$tmp/data" --sequence 00 --out "$tmp/traj.txt" \
  --health "$tmp/health.csv" --save-confidence "$tmp/conf" --no-progress >"$tmp/infer.out" 2>&1 || fail "sfvo_infer: $(cat "$tmp/infer.out")"
[ "$(wc -l <"$tmp/traj.txt")" = 5 ] || fail "expected 5 poses from sfvo_infer"
grep -qiE "nan|inf" "$tmp/traj.txt" && fail "non-finite poses from sfvo_infer: $(cat "$tmp/traj.txt")"
[ -s "$tmp/conf/000000.png" ] || fail "no confidence overlay"

# The stripped checkpoint (weights and config only) is under half the size, exports the same model
# (the same trajectory to the last digit) and cannot resume the run.
"$strip" --checkpoint "$tmp/run/checkpoint.pt" --out "$tmp/slim.pt" >/dev/null || fail "sfvo_strip_checkpoint"
[ "$(stat -c %s "$tmp/slim.pt")" -lt "$(( $(stat -c %s "$tmp/run/checkpoint.pt") / 2 ))" ] || fail "stripped checkpoint not smaller"
"$export_bin" --checkpoint "$tmp/slim.pt" --out "$tmp/model_slim.pt" --iterations 10 >/dev/null || fail "sfvo_export of the stripped checkpoint"
"$infer" --model "$tmp/model_slim.pt" --dataset kitti-color --root "$tmp/data" --sequence 00 --out "$tmp/traj_slim.txt" \
  --no-progress >/dev/null 2>&1 || fail "sfvo_infer on the stripped checkpoint's export"
cmp -s "$tmp/traj.txt" "$tmp/traj_slim.txt" || fail "the stripped checkpoint's model gives another trajectory"
expect_code 2 "${small[@]}" --set training.epochs=2 --resume "$tmp/slim.pt"
grep -q "optimizer" "$tmp/stderr" || fail "resume from a stripped checkpoint does not say what is missing: $(cat "$tmp/stderr")"
"$strip" --checkpoint "$tmp/missing.pt" --out "$tmp/x.pt" 2>"$tmp/stderr" && fail "stripping a missing file succeeded"
grep -q "missing.pt" "$tmp/stderr" || fail "missing checkpoint not named: $(cat "$tmp/stderr")"

# Self-supervised fine-tuning from the run's checkpoint with the backbone frozen (no poses used).
expect_code 0 "${small[@]}" --set training.epochs=1 --set loss.supervision=self --set training.freeze=backbone \
  --set training.init.from=sfvo --set training.init.checkpoint="$tmp/run/checkpoint.pt" \
  --set training.output_dir="$tmp/self"
grep -q '"photo/fwd"' "$tmp/self/train_log.jsonl" || fail "self-supervised run logged no photometric term"
grep -q '"trans"' "$tmp/self/train_log.jsonl" && fail "self-supervised run used the pose loss"

# Two Gloo ranks on loopback, one sample each of the global batch of 2.
if [ -n "${SFVO_LAUNCHER:-}" ]; then
  bash "$SFVO_LAUNCHER" --nproc 2 --port 29613 --log-dir "$tmp/ranks" -- "$train" "${small[@]}" \
    --set training.epochs=1 --set training.output_dir="$tmp/ddp" >"$tmp/ddp.out" 2>&1 || fail "2-rank run: $(tail -5 "$tmp/ddp.out")"
  [ "$(grep -c '"type":"train"' "$tmp/ddp/train_log.jsonl")" = 2 ] || fail "2-rank run: expected 2 steps"
fi

expect_code 2 "${small[@]}" --set training.lrr=1
grep -q "training.lrr" "$tmp/stderr" || fail "unknown key not named: $(cat "$tmp/stderr")"
expect_code 2 "${small[@]}" --set data.samples.width=100
grep -q "width" "$tmp/stderr" || fail "bad width not named: $(cat "$tmp/stderr")"
expect_code 2 --config "$tmp/missing.json"
grep -q "missing.json" "$tmp/stderr" || fail "missing config not named"
expect_code 2 "${small[@]}" --set "data.train=[{\"dataset\": \"kitti-color\", \"root\": \"$tmp/nowhere\", \"sequences\": [\"00\"]}]"
grep -q "nowhere" "$tmp/stderr" || fail "missing dataset not named: $(cat "$tmp/stderr")"
echo "sfvo_train CLI: ok"
