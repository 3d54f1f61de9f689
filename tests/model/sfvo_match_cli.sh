#!/usr/bin/env bash
# sfvo_match from the shell: good input gives the official UniMatch's numbers in each format, bad
# input exit code 2 and one line.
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
# The files hold the official code's numbers (fixtures/unimatch; the parity tests' tolerances):
# .flo and .pfm at full resolution to 1e-2 px, the 1/8 .npy to 2e-3 px. Debian's python3 has numpy
# (tools/install_deps.sh); the GPU machine's is the one on PATH.
python=""
for candidate in /usr/bin/python3 python3; do
  "$candidate" -c "import numpy" 2>/dev/null && { python="$candidate"; break; }
done
[ -n "$python" ] || fail "no python3 with numpy (apt-get install python3-numpy)"
"$python" - "$tmp" "$fx" <<'PY' || fail "outputs differ from the official UniMatch's"
import sys
import numpy as np
tmp, fx = sys.argv[1], sys.argv[2]
def flo(path):
    with open(path, "rb") as f:
        assert np.frombuffer(f.read(4), "<f4")[0] == 202021.25, path
        w, h = np.frombuffer(f.read(8), "<i4")
        return np.frombuffer(f.read(), "<f4").reshape(h, w, 2).transpose(2, 0, 1)
def pfm(path):
    with open(path, "rb") as f:
        assert f.readline().strip() == b"Pf", path
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), "<f4" if scale < 0 else ">f4").reshape(h, w)
        return data[::-1]  # PFM rows run bottom to top
def npy(path):
    return np.load(path)
full = npy(f"{fx}/flow/final_full_res.npy")                  # [2, 2, H, W]: forward, backward
for name, expected in (("f_fw.flo", full[0]), ("f_bw.flo", full[1])):
    got = flo(f"{tmp}/{name}")
    assert got.shape == expected.shape and np.abs(got - expected).max() < 1e-2, (name, np.abs(got - expected).max())
eighth = npy(f"{tmp}/e.npy")
expected = npy(f"{fx}/flow/propagated_1_8.npy")[0]
assert eighth.shape == expected.shape and np.abs(eighth - expected).max() < 2e-3, np.abs(eighth - expected).max()
disparity = pfm(f"{tmp}/d.pfm")
expected = npy(f"{fx}/stereo/final_full_res.npy")[0]         # [H, W]
assert disparity.shape == expected.shape and np.abs(disparity - expected).max() < 1e-2, np.abs(disparity - expected).max()
assert np.abs(expected).max() > 1.0 and np.abs(full).max() > 1.0  # fields a zero output would miss
PY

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
