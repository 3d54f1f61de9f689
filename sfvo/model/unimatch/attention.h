#pragma once

#include <torch/torch.h>

namespace sfvo::unimatch {

/// Single-head scaled dot-product attention softmax(q k^T / sqrt(C)) v, with an optional additive
/// mask broadcast over the leading batch dimension. On CUDA by the fused kernels, in float16 for
/// float32 inputs where attention_in_half_under_tf32 says so.
/// Shapes: q [N, Lq, C], k, v [N, Lk, C]; mask [G, Lq, Lk] with N % G == 0 (window n uses mask n % G)
/// or undefined; returns [N, Lq, C].
torch::Tensor single_head_attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                                           const torch::Tensor& mask = {});

/// True where single_head_attention and fused_attention_values compute float32 CUDA inputs in
/// float16 by the fused kernels (and return float32): TF32 is allowed for matrix products
/// (configure_cuda_math) and no gradient is needed. The result is as close to the float32 one as
/// TF32 products would be.
bool attention_in_half_under_tf32(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v);

/// Bytes of attention scores the CPU holds at once in inference (no gradient, not tracing).
int64_t inference_score_block_bytes();

/// single_head_attention computed over blocks of query rows so that no more than about
/// max_score_bytes of scores exist at once (at least one row per block); the same arithmetic per
/// row as the whole matrix. Shapes as single_head_attention.
torch::Tensor blockwise_attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                                  const torch::Tensor& mask, int64_t max_score_bytes);

/// True where fused_attention_values runs: a CUDA tensor and LibTorch >= 2.0.
bool fused_attention_available(const torch::Tensor& x);

/// softmax(q k^T / sqrt(C)) v by the fused CUDA kernel, for values of any width (flow vectors,
/// disparities, pixel coordinates) without materialising the [Lq, Lk] probabilities. With
/// `causal`, query i sees keys j <= i only. Shapes: q [N, Lq, C], k [N, Lk, C], v [N, Lk, D] ->
/// [N, Lq, D]. Float32 inputs run in float16 where attention_in_half_under_tf32 says so (float32
/// out). Throws unless fused_attention_available(q).
torch::Tensor fused_attention_values(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                                     bool causal = false);

/// Token layout of split-window attention: the [B, H, W, C] map cyclically shifted by
/// (-shift_h, -shift_w) (Swin) and cut into splits x splits windows.
struct WindowLayout {
  int64_t height = 0;
  int64_t width = 0;
  int64_t splits = 1;
  bool shifted = false;

  int64_t window_h() const { return height / splits; }
  int64_t window_w() const { return width / splits; }
  int64_t shift_h() const { return shifted ? window_h() / 2 : 0; }
  int64_t shift_w() const { return shifted ? window_w() / 2 : 0; }

  /// Shapes: [B, H*W, C] -> [B*splits^2, window_h*window_w, C] (window index = (b*K + i)*K + j).
  torch::Tensor partition(const torch::Tensor& tokens) const;
  /// Inverse of partition: [B*splits^2, window_h*window_w, C] -> [B, H*W, C].
  torch::Tensor merge(const torch::Tensor& windows) const;
};

/// Additive mask (0 or -100, as upstream) that keeps shifted windows from attending across the
/// wrap-around seams. Shapes: returns [splits^2, Lw, Lw], Lw = window_h * window_w, float32.
/// Built on the device from the H*W region labels of the windows, so that a traced model stores
/// those labels and computes the mask, rather than storing the Lw^2 mask itself.
torch::Tensor shifted_window_mask(const WindowLayout& layout, const torch::Device& device);

}  // namespace sfvo::unimatch
