"""Counts the matrix work of an exported SFVO model per frame, the numerator of the roofline.

Usage: flop_count.py MODEL.pt

Runs the model's `stereo` method once (the odometry matches each frame's stereo once) and its
`pair` method once (flow, correspondences, confidence, PnP) on random textures of the exported
size, and counts, through a dispatch mode that sees every operator the TorchScript interpreter
runs, the FLOPs of matrix products and convolutions: 2 per multiply-add, from the operands' and
outputs' shapes. Element-wise work is left out: it is bound by memory, not by the matrix units.
"""
import sys
from collections import defaultdict
from math import prod

import torch
from torch.utils._python_dispatch import TorchDispatchMode


def matrix_flops(name, args, out):
    if name in ("aten.mm.default", "aten.addmm.default", "aten.bmm.default", "aten.baddbmm.default"):
        a = args[1] if name in ("aten.addmm.default", "aten.baddbmm.default") else args[0]
        # out [.., m, n] = a [.., m, k] @ b [.., k, n]
        return 2 * out.numel() * a.shape[-1]
    if name in ("aten.convolution.default", "aten._convolution.default"):
        weight = args[1]
        # Each output element sums C_in/groups x kh x kw products.
        return 2 * out.numel() * prod(weight.shape[1:])
    return 0


class MatrixFlopCounter(TorchDispatchMode):
    def __init__(self):
        super().__init__()
        self.flops = defaultdict(int)

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        out = func(*args, **(kwargs or {}))
        flops = matrix_flops(str(func), args, out)
        if flops:
            self.flops[str(func).split(".")[1]] += flops
        return out


def count(fn):
    with MatrixFlopCounter() as counter:
        fn()
    return counter.flops


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    model = torch.jit.load(sys.argv[1], map_location="cpu")
    height, width = model.input_height, model.input_width
    torch.manual_seed(0)

    def image():
        return torch.rand(1, 3, height, width) * 255.0

    f = 0.9 * width
    intrinsics = torch.tensor([[f, f, (width - 1) / 2.0, (height - 1) / 2.0]])
    baseline = torch.tensor([0.54])
    R, t = torch.eye(3).unsqueeze(0), torch.zeros(1, 3)
    left_t, right_t, left_t1, right_t1 = image(), image(), image(), image()
    with torch.no_grad():
        stereo_t = model.stereo(left_t, right_t)
        stereo_t1 = model.stereo(left_t1, right_t1)
        parts = {
            "stereo": count(lambda: model.stereo(left_t1, right_t1)),
            "pair": count(lambda: model.pair(left_t, left_t1, stereo_t[0], stereo_t[1], stereo_t1[0], stereo_t1[1],
                                             intrinsics, baseline, R, t)),
        }
    print(f"flop_count.py: {sys.argv[1]} at {height}x{width}, matrix GFLOP per frame (stereo of one frame + pair)")
    for name, ops in parts.items():
        detail = ", ".join(f"{k} {v / 1e9:.2f}" for k, v in sorted(ops.items(), key=lambda kv: -kv[1]))
        print(f"  {name:7s} {sum(ops.values()) / 1e9:8.2f}   ({detail})")
    print(f"  frame   {sum(sum(ops.values()) for ops in parts.values()) / 1e9:8.2f}")


if __name__ == "__main__":
    main()
