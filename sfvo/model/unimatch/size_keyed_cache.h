#pragma once

#include <torch/csrc/jit/frontend/tracer.h>
#include <torch/torch.h>

#include <cstdint>
#include <map>
#include <tuple>

namespace sfvo::unimatch {

/// Tensors that depend only on a feature-map size and device (position encodings, shifted-window
/// masks): computed once per (h, w, device), reused on every later forward pass. While a trace is
/// being recorded it computes afresh and caches nothing, so that the trace records the computation
/// (a few small ops) instead of the tensor as a constant of the size (23 MB for one mask at
/// 480x640). Bounded: cleared past 16 entries, as sizes change rarely.
class SizeKeyedCache {
 public:
  template <class Compute>
  torch::Tensor get(int64_t h, int64_t w, const torch::Device& device, Compute&& compute) {
    if (torch::jit::tracer::isTracing()) return compute();
    const auto key = std::make_tuple(h, w, static_cast<int>(device.type()), static_cast<int>(device.index()));
    const auto found = entries_.find(key);
    if (found != entries_.end()) return found->second;
    if (entries_.size() >= 16) entries_.clear();
    return entries_.emplace(key, compute()).first->second;
  }

 private:
  std::map<std::tuple<int64_t, int64_t, int, int>, torch::Tensor> entries_;
};

}  // namespace sfvo::unimatch
