#pragma once

#include <torch/torch.h>

namespace sfvo::unimatch {

/// Residual block of the CNN encoder: two 3x3 convolutions with instance norm (no affine terms,
/// as nn.InstanceNorm2d's defaults) and a 1x1 projection on the skip path when the shape changes.
/// Keys: conv1, conv2, downsample.0 (the official `downsample` Sequential; its norm has no state).
class ResidualBlockImpl : public torch::nn::Module {
 public:
  ResidualBlockImpl(int64_t in_planes, int64_t planes, int64_t stride);

  /// Shapes: [B, in_planes, H, W] -> [B, planes, H/stride, W/stride].
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Conv2d conv1{nullptr};
  torch::nn::Conv2d conv2{nullptr};
  torch::nn::Conv2d downsample_conv{nullptr};  // null when the skip path is the identity
};
TORCH_MODULE(ResidualBlock);

/// UniMatch's CNNEncoder for one output scale: [B, 3, H, W] -> [B, output_dim, H/8, W/8].
class CNNEncoderImpl : public torch::nn::Module {
 public:
  explicit CNNEncoderImpl(int64_t output_dim);

  /// Shapes: [B, 3, H, W] -> [B, output_dim, H/8, W/8] (H, W divisible by 8).
  torch::Tensor forward(const torch::Tensor& image);

 private:
  torch::nn::Conv2d conv1{nullptr};
  torch::nn::Sequential layer1{nullptr}, layer2{nullptr}, layer3{nullptr};
  torch::nn::Conv2d conv2{nullptr};
};
TORCH_MODULE(CNNEncoder);

}  // namespace sfvo::unimatch
