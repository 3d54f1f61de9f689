#include "tests/model/sfvo_test_scene.h"

namespace F = torch::nn::functional;

namespace sfvo::test {

model::SfvoNetworkOptions tiny_network_options(int64_t unimatch_layers) {
  model::SfvoNetworkOptions o;
  o.stereo.num_transformer_layers = unimatch_layers;
  o.flow.num_transformer_layers = unimatch_layers;
  o.confidence.d_model = 32;
  o.confidence.num_heads = 2;
  o.confidence.ffn_dim = 64;
  return o;
}

PlaneScene plane_scene(int64_t height, int64_t width, double depth_m, double forward_m, int64_t seed) {
  torch::manual_seed(seed);
  const double fx = 0.8 * width, cx = (width - 1) / 2.0, cy = (height - 1) / 2.0, baseline = 0.5;
  // A texture on the plane Z = depth_m, parametrised by the plane's metric coordinates (x, y).
  const auto texture = F::interpolate(torch::rand({1, 3, 24, 48}),
                                      F::InterpolateFuncOptions().size(std::vector<int64_t>{96, 192}).mode(torch::kBilinear).align_corners(true)) * 255.0;
  const double half_w = depth_m * (width / 2.0 + 8) / fx * 1.6, half_h = half_w / 2.0;  // plane extent, metres
  auto render = [&](double camera_x, double plane_depth) {
    // Pixel (u, v) of a camera at (camera_x, 0, depth_m - plane_depth) sees plane point
    // x = camera_x + (u - cx) plane_depth / fx, y = (v - cy) plane_depth / fx.
    const auto u = torch::arange(width, torch::kFloat64).view({1, width}).expand({height, width});
    const auto v = torch::arange(height, torch::kFloat64).view({height, 1}).expand({height, width});
    const auto x = camera_x + (u - cx) * plane_depth / fx, y = (v - cy) * plane_depth / fx;
    const auto grid = torch::stack({x / half_w, y / half_h}, 2).unsqueeze(0).to(torch::kFloat32);  // [1, H, W, 2]
    return F::grid_sample(texture, grid, F::GridSampleFuncOptions().mode(torch::kBilinear).align_corners(true));
  };
  PlaneScene scene;
  scene.depth_m = depth_m;
  const double next_depth = depth_m - forward_m;
  scene.inputs.left_t = render(0.0, depth_m);
  scene.inputs.right_t = render(baseline, depth_m);
  scene.inputs.left_t1 = render(0.0, next_depth);
  scene.inputs.right_t1 = render(baseline, next_depth);
  scene.inputs.intrinsics = torch::tensor({fx, fx, cx, cy}, torch::kFloat32).view({1, 4});
  scene.inputs.baseline_m = torch::tensor({baseline}, torch::kFloat32);
  scene.T_next_cur = torch::eye(4, torch::kFloat32).unsqueeze(0);
  scene.T_next_cur[0][2][3] = -forward_m;
  return scene;
}

}  // namespace sfvo::test
