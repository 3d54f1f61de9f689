"""Loads an exported SFVO model with Python's torch.jit.load and runs it on .npy inputs.

Usage: run_exported.py MODEL DIR  -- reads DIR/<input>.npy, writes DIR/py_<output>.npy.
"""
import sys

import numpy as np
import torch

INPUTS = ["left_t", "right_t", "left_t1", "right_t1", "intrinsics", "baseline_m", "R_init", "t_init"]
OUTPUTS = ["R", "t", "valid", "disparity_t", "disparity_t1", "flow_forward", "flow_backward", "intrinsics_eighth",
           "rotation_forward", "translation_forward", "rotation_backward", "translation_backward"]

model_path, folder = sys.argv[1], sys.argv[2]
model = torch.jit.load(model_path)
assert model.sfvo_format_version == 1, model.sfvo_format_version
args = [torch.from_numpy(np.load(f"{folder}/{name}.npy")) for name in INPUTS]
with torch.no_grad():
    outputs = model(*args)
assert len(outputs) == len(OUTPUTS), len(outputs)
for name, value in zip(OUTPUTS, outputs):
    np.save(f"{folder}/py_{name}.npy", value.to(torch.float32).numpy())
print(f"run_exported.py: {model_path} {model.input_width}x{model.input_height} ok")
