#include "sfvo/loss/correspondence_loss.h"

#include "sfvo/loss/masked_mean.h"
#include "sfvo/loss/ssim.h"
#include "sfvo/loss/warp.h"

namespace F = torch::nn::functional;

namespace sfvo::loss {
namespace {

void check_image(const char* name, const torch::Tensor& image, const torch::Tensor& reference) {
  TORCH_CHECK(image.dim() == 4 && image.sizes() == reference.sizes(), "correspondence_loss: expected ", name,
              " [B, C, H, W] = ", reference.sizes(), ", got ", image.sizes());
}

void check_field(const char* name, const torch::Tensor& field, int64_t channels, const torch::Tensor& like) {
  TORCH_CHECK(field.dim() == 4 && field.size(0) == like.size(0) && field.size(1) == channels &&
                  field.size(2) == like.size(2) && field.size(3) == like.size(3),
              "correspondence_loss: expected ", name, " [B, ", channels, ", h, w] with B, h, w of flow_forward ",
              like.sizes(), ", got ", field.sizes());
}

// Bilinear upsampling of a pixel-unit field, rescaled to pixels of the new size.
torch::Tensor upsample_pixels(const torch::Tensor& field, int64_t H, int64_t W) {
  const double sx = static_cast<double>(W) / static_cast<double>(field.size(3));
  const double sy = static_cast<double>(H) / static_cast<double>(field.size(2));
  const torch::Tensor up = F::interpolate(
      field, F::InterpolateFuncOptions().size(std::vector<int64_t>{H, W}).mode(torch::kBilinear).align_corners(true));
  if (field.size(1) == 1) return up * sx;
  return torch::cat({up.narrow(1, 0, 1) * sx, up.narrow(1, 1, 1) * sy}, 1);
}

torch::Tensor masked_ssim_loss(const torch::Tensor& reference, const Warped& warped, bool erode,
                               const torch::Tensor& keep = {}) {
  torch::Tensor mask = warped.in_bounds;  // [B, 1, H, W]
  if (keep.defined()) mask = mask * (keep > 0).to(mask.scalar_type());
  if (erode) mask = -F::max_pool2d(-mask, F::MaxPool2dFuncOptions(3).stride(1).padding(1));
  return masked_mean(ssim_loss_map(reference, warped.image), mask);
}

}  // namespace

LossTerms correspondence_loss(const CorrespondenceInputs& in, const CorrespondenceLossOptions& options) {
  check_image("right_t", in.right_t, in.left_t);
  check_image("left_t1", in.left_t1, in.left_t);
  check_image("right_t1", in.right_t1, in.left_t);
  TORCH_CHECK(in.flow_forward.dim() == 4 && in.flow_forward.size(1) == 2 && in.flow_forward.size(0) == in.left_t.size(0),
              "correspondence_loss: expected flow_forward [B, 2, h, w] with B = ", in.left_t.size(0), ", got ",
              in.flow_forward.sizes());
  check_field("flow_backward", in.flow_backward, 2, in.flow_forward);
  check_field("disparity_t", in.disparity_t, 1, in.flow_forward);
  check_field("disparity_t1", in.disparity_t1, 1, in.flow_forward);

  std::vector<torch::Tensor> images = {in.left_t, in.right_t, in.left_t1, in.right_t1};
  std::vector<torch::Tensor> fields = {in.flow_forward, in.flow_backward, in.disparity_t, in.disparity_t1};
  const int64_t h = in.flow_forward.size(2), w = in.flow_forward.size(3);
  const int64_t H = in.left_t.size(2), W = in.left_t.size(3);
  if (h != H || w != W) {
    if (options.resolution == CorrespondenceResolution::kFlow) {
      // Area resampling: the mean of each block of pixels, the image a 1/8 feature "sees".
      for (torch::Tensor& image : images) image = F::adaptive_avg_pool2d(image, F::AdaptiveAvgPool2dFuncOptions({h, w}));
    } else {
      for (torch::Tensor& field : fields) field = upsample_pixels(field, H, W);
    }
  }
  const torch::Tensor &left_t = images[0], &right_t = images[1], &left_t1 = images[2], &right_t1 = images[3];
  LossTerms terms;
  terms.add("flow_fwd", masked_ssim_loss(left_t, warp_by_flow(left_t1, fields[0]), options.erode_mask));
  terms.add("flow_bwd", masked_ssim_loss(left_t1, warp_by_flow(left_t, fields[1]), options.erode_mask));
  terms.add("stereo_t", masked_ssim_loss(left_t, warp_by_disparity(right_t, fields[2]), options.erode_mask));
  terms.add("stereo_t1", masked_ssim_loss(left_t1, warp_by_disparity(right_t1, fields[3]), options.erode_mask));
  return terms;
}

torch::Tensor flow_warp_loss(const torch::Tensor& reference, const torch::Tensor& source, const torch::Tensor& flow,
                             const torch::Tensor& mask, const CorrespondenceLossOptions& options) {
  check_image("source", source, reference);
  TORCH_CHECK(flow.dim() == 4 && flow.size(1) == 2 && flow.size(0) == reference.size(0),
              "flow_warp_loss: expected flow [B, 2, h, w] with B = ", reference.size(0), ", got ", flow.sizes());
  if (mask.defined()) check_field("mask", mask, 1, flow);
  const int64_t h = flow.size(2), w = flow.size(3), H = reference.size(2), W = reference.size(3);
  if (h == H && w == W) return masked_ssim_loss(reference, warp_by_flow(source, flow), options.erode_mask, mask);
  if (options.resolution == CorrespondenceResolution::kFlow) {
    auto area = [&](const torch::Tensor& image) {
      return F::adaptive_avg_pool2d(image, F::AdaptiveAvgPool2dFuncOptions({h, w}));
    };
    return masked_ssim_loss(area(reference), warp_by_flow(area(source), flow), options.erode_mask, mask);
  }
  torch::Tensor keep;
  if (mask.defined()) {
    keep = F::interpolate((mask > 0).to(flow.scalar_type()),
                          F::InterpolateFuncOptions().size(std::vector<int64_t>{H, W}).mode(torch::kNearest));
  }
  return masked_ssim_loss(reference, warp_by_flow(source, upsample_pixels(flow, H, W)), options.erode_mask, keep);
}

}  // namespace sfvo::loss
