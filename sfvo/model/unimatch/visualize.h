#pragma once

#include <torch/torch.h>

#include <string>

namespace sfvo::unimatch {

/// Middlebury colour-wheel rendering of a flow field (hue = direction, saturation = magnitude
/// normalised by the largest finite magnitude). Shapes: [2, H, W] -> [H, W, 3] uint8 RGB.
torch::Tensor flow_to_color(const torch::Tensor& flow);

/// Disparity rendered with the inferno colour map, scaled by the largest finite disparity.
/// Shapes: [1, H, W] -> [H, W, 3] uint8 RGB.
torch::Tensor disparity_to_color(const torch::Tensor& disparity);

/// Writes an [H, W, 3] uint8 RGB image (PNG/JPEG by extension). Throws InputError naming the path
/// when it cannot be encoded or written.
void write_rgb_image(const std::string& path, const torch::Tensor& rgb);

}  // namespace sfvo::unimatch
