#include "sfvo/model/unimatch/propagation.h"

#include <cmath>

#include "sfvo/model/unimatch/attention.h"
#include "sfvo/model/unimatch/precision.h"

namespace sfvo::unimatch {

SelfAttnPropagationImpl::SelfAttnPropagationImpl(int64_t in_channels) {
  q_proj = register_module("q_proj", torch::nn::Linear(in_channels, in_channels));
  k_proj = register_module("k_proj", torch::nn::Linear(in_channels, in_channels));
}

torch::Tensor SelfAttnPropagationImpl::forward(const torch::Tensor& feature, const torch::Tensor& flow) {
  TORCH_CHECK(feature.dim() == 4 && flow.dim() == 4 && feature.size(0) == flow.size(0) &&
                  feature.size(2) == flow.size(2) && feature.size(3) == flow.size(3),
              "SelfAttnPropagation: expected feature [B, C, H, W] and flow [B, D, H, W], got ", feature.sizes(),
              " and ", flow.sizes());
  const int64_t b = feature.size(0), c = feature.size(1), h = feature.size(2), w = feature.size(3);
  const int64_t d = flow.size(1);
  const auto query = q_proj->forward(feature.flatten(2).transpose(1, 2));  // [B, HW, C]
  const auto key = k_proj->forward(query);                                  // [B, HW, C] (sic, see header)
  const auto value = flow.flatten(2).transpose(1, 2);                       // [B, HW, D]
  if (fused_attention_available(query)) {
    FullPrecisionScope full_precision;  // flow values must not round to bf16
    const auto out = fused_attention_values(query.to(torch::kFloat32), key.to(torch::kFloat32), value.to(torch::kFloat32));
    return out.transpose(1, 2).reshape({b, d, h, w});
  }
  const auto scores = torch::bmm(query, key.transpose(1, 2)) / std::sqrt(static_cast<double>(c));  // [B, HW, HW]
  const auto prob = torch::softmax(scores, -1);  // [B, HW, HW]
  FullPrecisionScope full_precision;              // the weighted mean of flow values stays exact
  const auto out = torch::bmm(prob, value.to(prob.scalar_type()));  // [B, HW, D]
  return out.transpose(1, 2).reshape({b, d, h, w});
}

}  // namespace sfvo::unimatch
