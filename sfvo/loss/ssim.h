#pragma once

#include <torch/torch.h>

namespace sfvo::loss {

/// Structural similarity per pixel over 3x3 windows (average pooling, reflection padding at the
/// border so the map keeps the image size), C1 = 0.01^2, C2 = 0.03^2 for images in [0, 1]
/// (Wang et al. 2004, as Monodepth computes it).
/// Shapes: x, y [B, C, H, W] (H, W >= 2); returns [B, C, H, W].
torch::Tensor ssim(const torch::Tensor& x, const torch::Tensor& y);

/// The Monodepth SSIM loss per pixel: clamp((1 - ssim(x, y)) / 2, 0, 1).
/// Shapes: x, y [B, C, H, W]; returns [B, C, H, W].
torch::Tensor ssim_loss_map(const torch::Tensor& x, const torch::Tensor& y);

}  // namespace sfvo::loss
