#include "sfvo/model/unimatch/attention.h"

#include <algorithm>
#include <cmath>

#include <ATen/Context.h>
#include <torch/csrc/jit/frontend/tracer.h>

#include "sfvo/core/torch_compat.h"

namespace sfvo::unimatch {

namespace {

torch::Tensor whole_matrix_attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                                     const torch::Tensor& mask) {
  const int64_t n = q.size(0), lq = q.size(1), lk = k.size(1);
  auto scores = torch::bmm(q, k.transpose(1, 2)) / std::sqrt(static_cast<double>(q.size(2)));  // [N, Lq, Lk]
  if (mask.defined()) {
    const int64_t g = mask.size(0);
    scores = (scores.view({n / g, g, lq, lk}) + mask).view({n, lq, lk});
  }
  return torch::bmm(torch::softmax(scores, -1), v);  // [N, Lq, C]
}

bool needs_gradient(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v) {
  return torch::GradMode::is_enabled() && (q.requires_grad() || k.requires_grad() || v.requires_grad());
}

#if SFVO_TORCH_AT_LEAST(2, 0)
// The fused kernels, for [N, Lq, C] tokens and an optional [G, Lq, Lk] mask.
torch::Tensor fused_single_head_attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                                          const torch::Tensor& mask) {
  const int64_t n = q.size(0), lq = q.size(1);
  // The fused kernels take [N, heads, L, E] only (3-D input falls back to the unfused math).
  if (!mask.defined()) return at::scaled_dot_product_attention(q.unsqueeze(1), k.unsqueeze(1), v.unsqueeze(1)).squeeze(1);
  // Windows as heads: [N/G, G, L, C] with the [1, G, Lq, Lk] mask broadcast over the batch,
  // instead of materialising an [N, Lq, Lk] copy of the mask.
  const int64_t g = mask.size(0);
  auto heads = [&](const torch::Tensor& x) { return x.reshape({n / g, g, x.size(1), x.size(2)}); };
  return at::scaled_dot_product_attention(heads(q), heads(k), heads(v), mask.to(q.scalar_type()).unsqueeze(0))
      .reshape({n, lq, v.size(2)});  // the fused kernels may return a transposed layout
}
#endif

}  // namespace

int64_t inference_score_block_bytes() {
  // 96 MiB: the confidence head's 4 x 4800 x 4800 scores at 480x640 (368 MB) in four blocks. Much
  // smaller blocks cost time on the dev CPU (2 threads, 4800 keys: 436-row blocks took 0.38 s where
  // the whole matrix took 0.20 s and 1200-row blocks 0.26 s), for little more memory saved.
  return int64_t{96} << 20;
}

torch::Tensor blockwise_attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                                  const torch::Tensor& mask, int64_t max_score_bytes) {
  const int64_t n = q.size(0), lq = q.size(1), lk = k.size(1);
  const int64_t row_bytes = n * lk * static_cast<int64_t>(q.element_size());
  const int64_t rows = std::max<int64_t>(1, max_score_bytes / std::max<int64_t>(row_bytes, 1));
  if (rows >= lq) return whole_matrix_attention(q, k, v, mask);
  // Softmax runs along keys, so query rows are independent: each block is exact, and the output
  // is written in place rather than concatenated (no second full-size copy).
  auto out = torch::empty({n, lq, v.size(2)}, v.options());
  for (int64_t start = 0; start < lq; start += rows) {
    const int64_t len = std::min(rows, lq - start);
    out.narrow(1, start, len)
        .copy_(whole_matrix_attention(q.narrow(1, start, len), k, v, mask.defined() ? mask.narrow(1, start, len) : mask));
  }
  return out;
}

torch::Tensor single_head_attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                                           const torch::Tensor& mask) {
  TORCH_CHECK(q.dim() == 3 && k.dim() == 3 && v.dim() == 3 && q.size(0) == k.size(0) && k.sizes() == v.sizes() &&
                  q.size(2) == k.size(2),
              "single_head_attention: expected q [N, Lq, C], k = v [N, Lk, C], got ", q.sizes(), ", ",
              k.sizes(), ", ", v.sizes());
  const int64_t n = q.size(0), lq = q.size(1), lk = k.size(1);
  if (mask.defined()) {
    TORCH_CHECK(mask.dim() == 3 && n % mask.size(0) == 0 && mask.size(1) == lq && mask.size(2) == lk,
                "single_head_attention: expected mask [G, ", lq, ", ", lk, "] with N = ", n,
                " divisible by G, got ", mask.sizes());
  }
#if SFVO_TORCH_AT_LEAST(2, 0)
  // The fused kernel on the GPU; the CPU keeps the reference arithmetic of the official code so
  // that CPU results do not depend on the LibTorch version.
  if (q.is_cuda()) {
    if (attention_in_half_under_tf32(q, k, v)) {
      return fused_single_head_attention(q.to(torch::kHalf), k.to(torch::kHalf), v.to(torch::kHalf), mask)
          .to(torch::kFloat32);
    }
    return fused_single_head_attention(q, k, v, mask);
  }
#endif
  // Inference on the CPU: the confidence head's global attention at 480x640 would hold 368 MB of
  // scores at once; blocks of query rows keep that bounded. Training keeps the whole matrix (autograd
  // saves every block's probabilities anyway), and a trace keeps it so the graph has no size-fixed loop.
  if (!needs_gradient(q, k, v) && !torch::jit::tracer::isTracing()) {
    return blockwise_attention(q, k, v, mask, inference_score_block_bytes());
  }
  return whole_matrix_attention(q, k, v, mask);
}

bool attention_in_half_under_tf32(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v) {
  // TF32 products round their inputs to 10 mantissa bits, float16's, and accumulate in float32, as
  // the float16 fused kernels do; but the float32 fused kernels have no tensor-core path and took
  // 6.5 times as long (H100, sfvo_bench attention: 0.81 against 0.12 ms for the head's attention,
  // max |error| 5e-7 and 1.6e-4, the unfused TF32 products' 2.1e-4). Float16's range, 65504, is far
  // above the layer-normed, projected tokens these attentions see. Training keeps float32: its
  // gradients are not checked against float16's range.
  return compat::kHasScaledDotProductAttention && q.is_cuda() && q.scalar_type() == torch::kFloat32 && k.scalar_type() == torch::kFloat32 &&
         v.scalar_type() == torch::kFloat32 && at::globalContext().allowTF32CuBLAS() && !needs_gradient(q, k, v);
}

bool fused_attention_available(const torch::Tensor& x) { return compat::kHasScaledDotProductAttention && x.is_cuda(); }

torch::Tensor fused_attention_values(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                                     bool causal) {
  TORCH_CHECK(q.dim() == 3 && k.dim() == 3 && v.dim() == 3 && q.size(0) == k.size(0) && k.size(0) == v.size(0) &&
                  q.size(2) == k.size(2) && k.size(1) == v.size(1),
              "fused_attention_values: expected q [N, Lq, C], k [N, Lk, C], v [N, Lk, D], got ", q.sizes(), ", ",
              k.sizes(), ", ", v.sizes());
#if SFVO_TORCH_AT_LEAST(2, 0)
  TORCH_CHECK(q.is_cuda(), "fused_attention_values: expected CUDA tensors, got ", q.device());
  // Under TF32 the coordinate and flow attentions take the float16 kernels as well: TF32 products
  // would round the probabilities and values to the same 10 mantissa bits, and pixel coordinates
  // (integers below 2048) are exact in float16. In float32 these four attentions were 2.2 of the
  // frame's 14.2 ms of GPU time (H100, session 23).
  if (attention_in_half_under_tf32(q, k, v)) {
    return fused_attention_values(q.to(torch::kHalf), k.to(torch::kHalf), v.to(torch::kHalf), causal)
        .to(torch::kFloat32);
  }
  // The fused kernels want value widths in multiples of 8; zero columns do not change the others.
  const int64_t d = v.size(2), padded = (d + 7) / 8 * 8;
  namespace F = torch::nn::functional;
  const auto v_padded = d == padded ? v : F::pad(v, F::PadFuncOptions({0, padded - d}));
  // [N, 1, L, E]: the fused kernels take 4-D input only.
  return at::scaled_dot_product_attention(q.unsqueeze(1), k.unsqueeze(1), v_padded.unsqueeze(1), {}, 0.0, causal)
      .squeeze(1)
      .narrow(2, 0, d);
#else
  TORCH_CHECK(false, "fused_attention_values: needs LibTorch >= 2.0, got ", compat::torch_version());
#endif
}

torch::Tensor WindowLayout::partition(const torch::Tensor& tokens) const {
  const int64_t b = tokens.size(0), c = tokens.size(2), k = splits;
  auto x = tokens.view({b, height, width, c});
  if (shifted) x = torch::roll(x, {-shift_h(), -shift_w()}, {1, 2});
  return x.view({b, k, window_h(), k, window_w(), c})
      .permute({0, 1, 3, 2, 4, 5})
      .reshape({b * k * k, window_h() * window_w(), c});  // [B*K*K, Lw, C]
}

torch::Tensor WindowLayout::merge(const torch::Tensor& windows) const {
  const int64_t k = splits, c = windows.size(2), b = windows.size(0) / (k * k);
  auto x = windows.view({b, k, k, window_h(), window_w(), c})
               .permute({0, 1, 3, 2, 4, 5})
               .reshape({b, height, width, c});  // [B, H, W, C]
  if (shifted) x = torch::roll(x, {shift_h(), shift_w()}, {1, 2});
  return x.view({b, height * width, c});
}

namespace {

// [start, stop) of Python's slice(start, stop) over n items (stop == kEnd for None).
constexpr int64_t kEnd = INT64_MAX;
std::pair<int64_t, int64_t> python_slice(int64_t start, int64_t stop, int64_t n) {
  auto wrap = [n](int64_t i) { return i < 0 ? std::max<int64_t>(i + n, 0) : std::min(i, n); };
  const int64_t s = wrap(start), e = stop == kEnd ? n : wrap(stop);
  return {s, std::max(s, e)};
}

// The region label of each position of each shifted window, [splits^2, Lw] float32 on the CPU.
// Upstream's generate_shift_window_attn_mask labels the slices (0, -wh), (-wh, -sh), (-sh, None)
// of each axis 0, 1, 2 and the pairs of them 3 * row + column, later ones overwriting earlier
// ones, with Python's slice semantics (slice(-0, None) is the whole axis), so that tiny windows
// behave identically. Built from tensor operations, not element writes: a trace does not see
// writes through an accessor and kept the zeros, so that every exported model with two or more
// transformer layers ran its shifted windows unmasked.
torch::Tensor shifted_window_labels(const WindowLayout& layout) {
  const int64_t h = layout.height, w = layout.width, wh = layout.window_h(), ww = layout.window_w();
  // The last of the three slices of an axis of n that holds each index: the slices are
  // [0, s1), [s1, max(s1, s2)) and [s2, n), so the last one holding i is 2 from s2 on, else 1 from s1 on.
  auto axis_region = [](int64_t n, int64_t window) {
    const int64_t shift = window / 2;
    const int64_t s1 = python_slice(-window, -shift, n).first, s2 = python_slice(-shift, kEnd, n).first;
    const auto i = torch::arange(n, torch::kLong);
    const auto one = torch::ones_like(i), zero = torch::zeros_like(i);
    return torch::where(i >= s2, 2 * one, torch::where(i >= s1, one, zero));
  };
  const auto labels = (3 * axis_region(h, wh).view({h, 1}) + axis_region(w, ww).view({1, w})).to(torch::kFloat32);
  WindowLayout unshifted = layout;
  unshifted.shifted = false;
  return unshifted.partition(labels.reshape({1, h * w, 1})).squeeze(2);  // [K*K, Lw]
}

// -100 where two positions of a window lie in different regions: [G, Lw] -> [G, Lw, Lw].
torch::Tensor shifted_window_mask_from_labels(const torch::Tensor& labels) {
  const auto different = labels.unsqueeze(1) != labels.unsqueeze(2);
  return different.to(torch::kFloat32) * -100.0f;
}

}  // namespace

torch::Tensor shifted_window_mask(const WindowLayout& layout, const torch::Device& device) {
  return shifted_window_mask_from_labels(shifted_window_labels(layout).to(device));
}

}  // namespace sfvo::unimatch
