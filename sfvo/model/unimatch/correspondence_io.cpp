#include "sfvo/model/unimatch/correspondence_io.h"

#include <filesystem>

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/error.h"
#include "sfvo/core/npy.h"

namespace sfvo::unimatch {
namespace {

torch::Tensor as_cpu_float(const torch::Tensor& field, int64_t channels, const std::string& path) {
  if (field.dim() != 3 || field.size(0) != channels) {
    throw_input_error(path, "expected a [" + std::to_string(channels) + ", H, W] field, got " + c10::str(field.sizes()));
  }
  return field.to(torch::kCPU, torch::kFloat32).contiguous();
}

void write_raw(std::ostream& out, const void* data, size_t bytes) {
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
}

}  // namespace

void write_flo(const std::string& path, const torch::Tensor& flow) {
  const auto hwc = as_cpu_float(flow, 2, path).permute({1, 2, 0}).contiguous();  // [H, W, 2]
  const int32_t w = static_cast<int32_t>(hwc.size(1)), h = static_cast<int32_t>(hwc.size(0));
  write_file_atomically(path, [&](std::ostream& out) {
    const float tag = 202021.25f;  // "PIEH"
    write_raw(out, &tag, 4);
    write_raw(out, &w, 4);
    write_raw(out, &h, 4);
    write_raw(out, hwc.data_ptr<float>(), static_cast<size_t>(hwc.numel()) * sizeof(float));
  });
}

void write_pfm(const std::string& path, const torch::Tensor& disparity) {
  const auto image = as_cpu_float(disparity, 1, path)[0].flip({0}).contiguous();  // [H, W], bottom row first
  write_file_atomically(path, [&](std::ostream& out) {
    out << "Pf\n" << image.size(1) << " " << image.size(0) << "\n-1\n";  // negative scale: little-endian
    write_raw(out, image.data_ptr<float>(), static_cast<size_t>(image.numel()) * sizeof(float));
  });
}

void write_correspondence(const std::string& path, const torch::Tensor& field) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".flo") return write_flo(path, field);
  if (ext == ".pfm") return write_pfm(path, field);
  if (ext == ".npy") {
    if (field.dim() != 3) throw_input_error(path, "expected a [C, H, W] field, got " + c10::str(field.sizes()));
    return write_npy(path, field.to(torch::kCPU, torch::kFloat32).contiguous());
  }
  throw_input_error(path, "expected an output extension .flo, .pfm or .npy, got '" + ext + "'");
}

std::string with_suffix(const std::string& path, const std::string& suffix) {
  const std::filesystem::path p(path);
  return (p.parent_path() / (p.stem().string() + suffix + p.extension().string())).string();
}

}  // namespace sfvo::unimatch
