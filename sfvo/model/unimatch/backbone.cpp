#include "sfvo/model/unimatch/backbone.h"

#include "sfvo/model/unimatch/instance_norm.h"

namespace sfvo::unimatch {
namespace {

torch::nn::Conv2d conv(int64_t in, int64_t out, int64_t kernel, int64_t stride, int64_t padding, bool bias) {
  return torch::nn::Conv2d(
      torch::nn::Conv2dOptions(in, out, kernel).stride(stride).padding(padding).bias(bias));
}

}  // namespace

ResidualBlockImpl::ResidualBlockImpl(int64_t in_planes, int64_t planes, int64_t stride) {
  conv1 = register_module("conv1", conv(in_planes, planes, 3, stride, 1, false));
  conv2 = register_module("conv2", conv(planes, planes, 3, 1, 1, false));
  if (stride != 1 || in_planes != planes) {
    // Registered as "downsample" Sequential so the key is downsample.0.{weight,bias}; the
    // Sequential's second element (norm3) has no parameters.
    torch::nn::Sequential downsample;
    downsample_conv = conv(in_planes, planes, 1, stride, 0, true);
    downsample->push_back(downsample_conv);
    register_module("downsample", downsample);
  }
}

torch::Tensor ResidualBlockImpl::forward(const torch::Tensor& x) {
  auto y = instance_norm(conv1->forward(x), /*relu=*/true);
  y = instance_norm(conv2->forward(y), /*relu=*/true);
  const auto skip = downsample_conv ? instance_norm(downsample_conv->forward(x), /*relu=*/false) : x;
  return (skip + y).relu_();
}

CNNEncoderImpl::CNNEncoderImpl(int64_t output_dim) {
  conv1 = register_module("conv1", conv(3, 64, 7, 2, 3, false));  // 1/2
  auto make_layer = [](int64_t in, int64_t out, int64_t stride) {
    return torch::nn::Sequential(ResidualBlock(in, out, stride), ResidualBlock(out, out, 1));
  };
  layer1 = register_module("layer1", make_layer(64, 64, 1));    // 1/2
  layer2 = register_module("layer2", make_layer(64, 96, 2));    // 1/4
  layer3 = register_module("layer3", make_layer(96, 128, 2));   // 1/8
  conv2 = register_module("conv2", conv(128, output_dim, 1, 1, 0, true));
}

torch::Tensor CNNEncoderImpl::forward(const torch::Tensor& image) {
  TORCH_CHECK(image.dim() == 4 && image.size(1) == 3, "CNNEncoder: expected [B, 3, H, W], got ", image.sizes());
  auto x = instance_norm(conv1->forward(image), /*relu=*/true);  // [B, 64, H/2, W/2]
  x = layer1->forward(x);                                         // [B, 64, H/2, W/2]
  x = layer2->forward(x);                                         // [B, 96, H/4, W/4]
  x = layer3->forward(x);                                         // [B, 128, H/8, W/8]
  return conv2->forward(x);                                       // [B, C, H/8, W/8]
}

}  // namespace sfvo::unimatch
