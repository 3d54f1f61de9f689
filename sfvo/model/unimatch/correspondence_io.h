#pragma once

#include <torch/torch.h>

#include <string>

namespace sfvo::unimatch {

/// Writes a [2, H, W] flow as Middlebury .flo (float32, little-endian), atomically.
void write_flo(const std::string& path, const torch::Tensor& flow);

/// Writes a [1, H, W] disparity as a little-endian grayscale PFM ("Pf", bottom row first), atomically.
void write_pfm(const std::string& path, const torch::Tensor& disparity);

/// Writes by extension: .flo (flow), .pfm (disparity), .npy (float32 [C, H, W], either).
/// Throws InputError naming the path for another extension or a format that cannot hold `field`.
void write_correspondence(const std::string& path, const torch::Tensor& field);

/// `path` with `suffix` inserted before the extension: ("out.flo", "_fw") -> "out_fw.flo".
std::string with_suffix(const std::string& path, const std::string& suffix);

}  // namespace sfvo::unimatch
