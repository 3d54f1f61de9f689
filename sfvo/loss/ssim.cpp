#include "sfvo/loss/ssim.h"

namespace F = torch::nn::functional;

namespace sfvo::loss {

torch::Tensor ssim(const torch::Tensor& x, const torch::Tensor& y) {
  TORCH_CHECK(x.dim() == 4 && x.sizes() == y.sizes(), "ssim: expected two [B, C, H, W] images of one shape, got ",
              x.sizes(), " and ", y.sizes());
  TORCH_CHECK(x.size(2) >= 2 && x.size(3) >= 2, "ssim: expected H, W >= 2 (reflection padding), got ", x.sizes());
  constexpr double kC1 = 0.01 * 0.01;
  constexpr double kC2 = 0.03 * 0.03;
  const auto pool = [](const torch::Tensor& t) {
    const torch::Tensor padded = F::pad(t, F::PadFuncOptions({1, 1, 1, 1}).mode(torch::kReflect));
    return F::avg_pool2d(padded, F::AvgPool2dFuncOptions(3).stride(1));
  };
  const torch::Tensor mu_x = pool(x);  // [B, C, H, W]
  const torch::Tensor mu_y = pool(y);
  const torch::Tensor sigma_x = pool(x * x) - mu_x * mu_x;
  const torch::Tensor sigma_y = pool(y * y) - mu_y * mu_y;
  const torch::Tensor sigma_xy = pool(x * y) - mu_x * mu_y;
  const torch::Tensor numerator = (2 * mu_x * mu_y + kC1) * (2 * sigma_xy + kC2);
  const torch::Tensor denominator = (mu_x * mu_x + mu_y * mu_y + kC1) * (sigma_x + sigma_y + kC2);
  return numerator / denominator;
}

torch::Tensor ssim_loss_map(const torch::Tensor& x, const torch::Tensor& y) {
  return torch::clamp((1 - ssim(x, y)) / 2, 0, 1);
}

}  // namespace sfvo::loss
