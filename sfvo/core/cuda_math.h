#pragma once

namespace sfvo {

/// How float32 arithmetic runs on CUDA for the rest of the process (no effect on the CPU).
/// TensorFloat-32 rounds the inputs of matrix products and convolutions to 10 mantissa bits (as
/// many as float16 has) and accumulates in float32; on Hopper it is about 8 times float32's matrix
/// throughput. PyTorch leaves it off for matrix products by default, so a float32 run would
/// otherwise pay full price for precision that correspondence matching does not use. cuDNN's
/// autotuner times each convolution's algorithms once per shape: a sequence is one shape. Off
/// (`autotune` false), cuDNN's heuristics pick the algorithm without trying it, and without the
/// autotuner's workspaces.
void configure_cuda_math(bool tf32, bool autotune = true);

}  // namespace sfvo
