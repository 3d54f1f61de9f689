#include "sfvo/pipeline/model_file.h"

#include <torch/script.h>

#include <filesystem>

#include "sfvo/core/error.h"

namespace sfvo::pipeline {

int64_t check_sfvo_model(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw_input_error(path, "model file not found");
  torch::jit::Module module;
  try {
    module = torch::jit::load(path, torch::kCPU);
  } catch (const c10::Error& e) {
    // The first line of LibTorch's message says what was wrong; the rest is a C++ backtrace.
    std::string reason = e.what_without_backtrace();
    reason = reason.substr(0, reason.find('\n'));
    throw_input_error(path, 0, "a TorchScript SFVO model (torch.jit.save archive)", "a file TorchScript cannot read (" + reason + ")");
  }
  if (!module.hasattr("sfvo_format_version")) {
    throw_input_error(path, 0, "an SFVO model (a TorchScript module with the attribute sfvo_format_version)",
                      "a TorchScript module without it: not an SFVO model");
  }
  const auto value = module.attr("sfvo_format_version");
  if (!value.isInt()) {
    throw_input_error(path, 0, "an integer sfvo_format_version", "an attribute of type " + value.tagKind());
  }
  const int64_t version = value.toInt();
  if (version != kSfvoFormatVersion) {
    throw_input_error(path, 0, "sfvo_format_version " + std::to_string(kSfvoFormatVersion) + " (this build)",
                      "version " + std::to_string(version));
  }
  return version;
}

}  // namespace sfvo::pipeline
