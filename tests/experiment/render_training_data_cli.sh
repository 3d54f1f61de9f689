#!/usr/bin/env bash
# tools/render_training_data.sh on a shrunk config: it renders the first training set's and the
# first validation set's sequences under their own roots with each set's synthetic_frames, prints
# the run's output_dir, keeps complete sequences, and refuses one of another length.
# Usage: render_training_data_cli.sh SOURCE_DIR BUILD_DIR
set -u
source_dir="$1"; build="$2"; tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
render() {  # render FRAMES [VARIANTS [TRAIN_ROOT [TEXTURES]]]
  local train="{\"dataset\": \"kitti-color\", \"root\": \"${3:-$tmp/train}\", \"sequences\": [\"00\", \"01\"],"
  train+=" \"synthetic_frames\": $1, \"synthetic_texture_variants\": ${2:-0}, \"synthetic_textures\": \"${4:-}\"}"
  SFVO_BUILD_DIR="$build" SFVO_TEXTURES="$source_dir/../shared/textures" bash "$source_dir/tools/render_training_data.sh" \
    "$source_dir/configs/synthetic.json" --set data.samples.width=128 --set data.samples.height=64 \
    --set "training.output_dir=$tmp/run" --set "data.train=[$train]" \
    --set "data.validation=[{\"dataset\": \"kitti-color\", \"root\": \"$tmp/val\", \"sequences\": [\"02\"], \"synthetic_frames\": 2}]"
}
out=$(render 3 2>"$tmp/stderr") || fail "render exited $?: $(cat "$tmp/stderr")"
[ "$out" = "$tmp/run" ] || fail "printed '$out', expected the output_dir $tmp/run"
for s in 00 01; do
  [ "$(wc -l <"$tmp/train/poses/$s.txt")" = 3 ] || fail "train/$s: expected 3 poses"
  [ -f "$tmp/train/sequences/$s/image_2/000002.png" ] || fail "train/$s: no colour frame 2"
done
[ "$(wc -l <"$tmp/val/poses/02.txt")" = 2 ] || fail "val/02: expected 2 poses under the validation set's own root"
[ ! -e "$tmp/train/poses/02.txt" ] || fail "the validation sequence was rendered under the training root"
# Seeds 101 + index: the two training sequences are different scenes.
cmp -s "$tmp/train/sequences/00/image_2/000000.png" "$tmp/train/sequences/01/image_2/000000.png" && fail "00 and 01 are the same"

before=$(stat -c %Y "$tmp/train/poses/00.txt")
sleep 1
render 3 >/dev/null 2>"$tmp/stderr" || fail "a second render exited $?: $(cat "$tmp/stderr")"
[ "$(stat -c %Y "$tmp/train/poses/00.txt")" = "$before" ] || fail "a complete sequence was rendered again"

render 4 >/dev/null 2>"$tmp/stderr"; code=$?
[ "$code" = 2 ] || fail "another synthetic_frames: exit $code, expected 2"
grep -q "$tmp/train/00 has 3 frames and 0 texture variants, the config asks for 4 and 0; remove it" "$tmp/stderr" ||
  fail "message: $(cat "$tmp/stderr")"
render 3 2 >/dev/null 2>"$tmp/stderr"; code=$?
[ "$code" = 2 ] || fail "other texture variants: exit $code, expected 2"
grep -q "has 3 frames and 0 texture variants, the config asks for 3 and 2" "$tmp/stderr" || fail "message: $(cat "$tmp/stderr")"

# A set with variants renders with them: another picture from the same seed and geometry source.
out=$(render 3 2 "$tmp/train_v" 2>"$tmp/stderr") || fail "render with variants exited $?: $(cat "$tmp/stderr")"
[ "$(cat "$tmp/train_v/00.texture_variants")" = 2 ] || fail "no variants stamp"
cmp -s "$tmp/train/sequences/00/image_2/000000.png" "$tmp/train_v/sequences/00/image_2/000000.png" &&
  fail "texture variants left the image unchanged"

# A set's synthetic_textures replaces SFVO_TEXTURES for its renders; a missing folder is refused
# (sfvo_synth would fill in procedural textures unnoticed).
mkdir -p "$tmp/one_photo"
cp "$source_dir/../shared/textures/baboon.jpg" "$tmp/one_photo/"
out=$(render 3 0 "$tmp/train_t" "$tmp/one_photo" 2>"$tmp/stderr") || fail "render with synthetic_textures exited $?: $(cat "$tmp/stderr")"
cmp -s "$tmp/train/sequences/00/image_2/000000.png" "$tmp/train_t/sequences/00/image_2/000000.png" &&
  fail "synthetic_textures left the image unchanged"
render 3 0 "$tmp/train_m" "$tmp/no_such_folder" >/dev/null 2>"$tmp/stderr"; code=$?
[ "$code" = 2 ] || fail "a missing synthetic_textures folder: exit $code, expected 2"
grep -q "00: synthetic_textures / SFVO_TEXTURES $tmp/no_such_folder: no such folder" "$tmp/stderr" || fail "message: $(cat "$tmp/stderr")"
[ ! -e "$tmp/train_m/poses/00.txt" ] || fail "rendered from a missing folder"
echo "render_training_data_cli: ok"
