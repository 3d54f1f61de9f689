#!/usr/bin/env bash
# sfvo_match from the shell: outputs exist for good input, exit code 2 and one line for bad input.
# Usage: sfvo_match_cli.sh SFVO_MATCH FIXTURES_DIR
set -u
bin="$1"; fx="$2"; tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
expect_code() {  # expect_code CODE ARGS...: runs sfvo_match, checks the exit code and a one-line stderr
  local want="$1"; shift
  "$bin" "$@" >"$tmp/stdout" 2>"$tmp/stderr"; local got=$?
  [ "$got" = "$want" ] || fail "exit $got, expected $want: $* ($(cat "$tmp/stderr"))"
  if [ "$want" = 2 ]; then [ "$(wc -l <"$tmp/stderr")" = 1 ] || fail "expected one line on stderr: $(cat "$tmp/stderr")"; fi
}
flow=(--task flow --checkpoint "$fx/flow/checkpoint.pth" --image0 "$fx/flow/image0.png" --image1 "$fx/flow/image1.png")
stereo=(--task stereo --checkpoint "$fx/stereo/checkpoint.pth" --image0 "$fx/stereo/image0.png" --image1 "$fx/stereo/image1.png")

expect_code 0 "${flow[@]}" --out "$tmp/f.flo" --bidir --viz "$tmp/f.png"
for f in f_fw.flo f_bw.flo f_fw.png f_bw.png; do [ -s "$tmp/$f" ] || fail "missing $f"; done
expect_code 0 "${flow[@]}" --out "$tmp/e.npy" --scale eighth
head -c 128 "$tmp/e.npy" | grep -q "(2, 8, 12)" || fail "1/8 flow .npy is not [2, 8, 12]"
expect_code 0 "${stereo[@]}" --out "$tmp/d.pfm" --viz "$tmp/d.png"
[ -s "$tmp/d.pfm" ] && [ -s "$tmp/d.png" ] || fail "missing stereo outputs"

cp "$fx/flow/image0.png" "$tmp/broken.png"; truncate -s 100 "$tmp/broken.png"
expect_code 2 "${flow[@]/"$fx/flow/image0.png"/$tmp/broken.png}" --out "$tmp/x.flo"
grep -q "broken.png" "$tmp/stderr" || fail "unreadable image not named"
expect_code 0 "${flow[@]}" --out "$tmp/small.npy" --scale eighth --viz "$tmp/small.png"  # a 12x8 image
expect_code 2 --task flow --checkpoint "$fx/flow/checkpoint.pth" --image0 "$fx/flow/image0.png" --image1 "$tmp/small.png" --out "$tmp/x.flo"
grep -q "one size" "$tmp/stderr" || fail "size mismatch not explained: $(cat "$tmp/stderr")"
expect_code 2 "${flow[@]}" --out "$tmp/x.pfm"          # flow into a disparity format
expect_code 2 "${stereo[@]}" --out "$tmp/x.flo"        # disparity into a flow format
expect_code 2 "${stereo[@]}" --out "$tmp/x.pfm" --bidir
expect_code 2 --task depth --checkpoint x --image0 x --image1 x --out x.flo
expect_code 2 "${flow[@]}" --out "$tmp/x.flo" --scale half
expect_code 2 --task flow --checkpoint "$fx/flow/image0.npy" --image0 "$fx/flow/image0.png" --image1 "$fx/flow/image1.png" --out "$tmp/x.flo"
expect_code 2 --task flow --image0 a --image1 b --out x.flo
echo "sfvo_match CLI: all checks passed"
