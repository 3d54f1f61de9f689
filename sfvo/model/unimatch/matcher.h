#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "sfvo/model/unimatch/unimatch.h"

namespace sfvo::unimatch {

/// One matching result per direction, cropped back to the input size where full resolution.
struct MatchResult {
  /// [D, H, W] float32 CPU tensors: {forward} or {forward, backward} for flow, {disparity} for stereo.
  /// Full resolution: input pixels. Eighth: the model's 1/8 grid over the padded input, in 1/8 pixels.
  std::vector<torch::Tensor> outputs;
  /// Padding added on the left and top of the input before the model (the 1/8 grid covers it).
  int64_t pad_left = 0;
  int64_t pad_top = 0;
};

/// UniMatch from files to results: loads a checkpoint (official .pth or SFVO) for one task,
/// normalises and pads 8-bit images as the official demo does, runs the model, crops back.
class Matcher {
 public:
  /// Throws InputError when the checkpoint cannot be read, records another task (SFVO
  /// checkpoints' "task" metadata; official files named gmflow-* / gmstereo-*), or does not have
  /// exactly the UniMatch scale-1 keys and shapes (the message names them).
  Matcher(Task task, const std::string& checkpoint, const torch::Device& device);

  /// Shapes: image0, image1 [H, W, 3] uint8 RGB of one size (stereo: left, right).
  /// Throws InputError for images of different sizes or non-RGB layouts.
  MatchResult match(const torch::Tensor& image0, const torch::Tensor& image1, bool bidirectional,
                    bool full_resolution);

  UniMatch& model() { return model_; }

 private:
  Task task_;
  torch::Device device_;
  UniMatch model_{nullptr};
};

/// Reads an image file as [H, W, 3] uint8 RGB (gray is replicated to 3 channels, alpha dropped).
/// Throws InputError naming the file when it cannot be read or decoded.
torch::Tensor read_rgb_image(const std::string& path);

}  // namespace sfvo::unimatch
