#pragma once

#include <torch/torch.h>

#include <string>

namespace sfvo {

/// Weights read from a file (a checkpoint, an export, an official UniMatch download) must be
/// finite: a damaged file can decode to NaN or inf, which would reach every loss and pose.
/// Throws InputError("<path>: <name>: expected finite values, got N of M NaN or inf[ (<cause>)]")
/// when a floating-point `value` holds any; other dtypes pass.
void require_finite(const std::string& path, const std::string& name, const torch::Tensor& value,
                    const std::string& cause = "");

}  // namespace sfvo
