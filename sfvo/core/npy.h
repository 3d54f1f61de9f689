#pragma once

#include <torch/torch.h>

#include <string>

namespace sfvo {

/// Reads a NumPy .npy file (format 1.0, 2.0 or 3.0; C order; little-endian float32, float64,
/// int32, int64, uint8, int16, bool) into a CPU tensor of the same dtype and shape.
/// Throws InputError naming the file for anything else: a truncated file, a malformed header,
/// Fortran order, an unsupported dtype, or a data size that does not match the shape.
torch::Tensor read_npy(const std::string& path);

/// Parses .npy content held in memory; `source` names it in errors.
torch::Tensor parse_npy(const std::string& bytes, const std::string& source);

/// Writes a tensor (any device; made contiguous on the CPU) as a .npy file, atomically.
void write_npy(const std::string& path, const torch::Tensor& tensor);

}  // namespace sfvo
