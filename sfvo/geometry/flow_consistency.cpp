#include "sfvo/geometry/flow_consistency.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace F = torch::nn::functional;

namespace sfvo {
namespace {

// The consistency of `flow` (the source frame's) against `other` (the target frame's), [B, 1, H, W].
torch::Tensor consistent_with(const torch::Tensor& flow, const torch::Tensor& other, const FlowConsistencyOptions& options) {
  const int64_t H = flow.size(2), W = flow.size(3);
  // Non-finite vectors become zero before any arithmetic, and are marked so that they and any
  // sample they enter come out inconsistent.
  const auto flow_finite = torch::isfinite(flow).all(1, true);                                    // [B, 1, H, W]
  const auto other_finite = torch::isfinite(other).all(1, true);                                  // [B, 1, H, W]
  const auto flow_safe = torch::where(flow_finite, flow, torch::zeros_like(flow));                // [B, 2, H, W]
  const auto other_safe = torch::where(other_finite, other, torch::zeros_like(other));            // [B, 2, H, W]

  const auto xs = torch::arange(W, flow.options()).view({1, 1, W});
  const auto ys = torch::arange(H, flow.options()).view({1, H, 1});
  const auto x = xs + flow_safe.select(1, 0);  // [B, H, W] end pixel, u right
  const auto y = ys + flow_safe.select(1, 1);  //            v down
  const auto inside = (x >= -0.5) & (x <= W - 0.5) & (y >= -0.5) & (y <= H - 0.5);
  // Not loss::warp_by_flow (a layer above geometry, and zero-padded): within half a pixel of the
  // border its zeros would blend into the sample, where dense_correspondences still keeps the pixel.
  // Border padding clamps to the edge vector instead. align_corners = true puts -1 and 1 on the
  // centres of the first and last pixels.
  const double sx = W > 1 ? 2.0 / static_cast<double>(W - 1) : 0.0;
  const double sy = H > 1 ? 2.0 / static_cast<double>(H - 1) : 0.0;
  const auto grid = torch::stack({x * sx - 1, y * sy - 1}, -1);  // [B, H, W, 2]
  const auto sample = [&](const torch::Tensor& field) {
    return F::grid_sample(field, grid, F::GridSampleFuncOptions().mode(torch::kBilinear).padding_mode(torch::kBorder).align_corners(true));
  };
  const auto other_at_end = sample(other_safe);                                     // [B, 2, H, W]
  // The bilinear weight of non-finite neighbours; not `!= 0`, as the grid's normalisation leaves
  // weights of about 1e-15 on the neighbour of an end that is exactly on a pixel.
  const auto broken_at_end = sample((~other_finite).to(flow.scalar_type())) > 1e-6;  // [B, 1, H, W]

  const auto squared = [](const torch::Tensor& v) { return v.square().sum(1, true); };  // [B, 1, H, W]
  const auto mismatch = squared(flow_safe + other_at_end);
  const auto tolerance = options.alpha1 * (squared(flow_safe) + squared(other_at_end)) + options.alpha2;
  // A finite flow so large that its square overflows compares inf < inf: inconsistent, as it should be.
  return flow_finite & inside.unsqueeze(1) & ~broken_at_end & (mismatch < tolerance);
}

}  // namespace

void FlowConsistencyOptions::validate() const {
  std::ostringstream problems;
  if (!(std::isfinite(alpha1) && alpha1 >= 0)) problems << " alpha1 = " << alpha1 << " violates finite and >= 0;";
  if (!(std::isfinite(alpha2) && alpha2 >= 0)) problems << " alpha2 = " << alpha2 << " violates finite and >= 0;";
  if (!problems.str().empty()) throw std::invalid_argument("flow consistency:" + problems.str());
}

FlowConsistency flow_consistency(const torch::Tensor& flow_fw, const torch::Tensor& flow_bw,
                                 const FlowConsistencyOptions& options) {
  options.validate();
  TORCH_CHECK(flow_fw.dim() == 4 && flow_fw.size(1) == 2, "flow_consistency: expected flow_fw of shape [B, 2, H, W], got ",
              flow_fw.sizes());
  TORCH_CHECK(flow_bw.sizes() == flow_fw.sizes(), "flow_consistency: expected flow_bw of shape ", flow_fw.sizes(),
              " (as flow_fw), got ", flow_bw.sizes());
  TORCH_CHECK(flow_fw.is_floating_point() && flow_bw.scalar_type() == flow_fw.scalar_type() &&
                  flow_bw.device() == flow_fw.device(),
              "flow_consistency: expected floating-point flows of one dtype and device, got ", flow_fw.scalar_type(),
              " on ", flow_fw.device(), " and ", flow_bw.scalar_type(), " on ", flow_bw.device());
  FlowConsistency out;
  out.forward = consistent_with(flow_fw, flow_bw, options);
  out.backward = consistent_with(flow_bw, flow_fw, options);
  out.forward_share = out.forward.to(flow_fw.scalar_type()).mean({1, 2, 3});
  out.backward_share = out.backward.to(flow_fw.scalar_type()).mean({1, 2, 3});
  return out;
}

}  // namespace sfvo
