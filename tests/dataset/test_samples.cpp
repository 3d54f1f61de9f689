#include "sfvo/dataset/kitti.h"
#include "sfvo/dataset/loader.h"
#include "sfvo/dataset/samples.h"
#include "tests/dataset/synth_fixture.h"
#include "tests/support.h"

#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <set>

using namespace sfvo::dataset;

namespace {

std::shared_ptr<const StereoSequence> tiny_colour() {
  return std::make_shared<KittiSequence>(sfvo::test::tiny_kitti().root, "00", KittiCamera::kColor);
}

// Largest difference between the sample's forward flow and the rigid flow from its depth, camera and
// pose over valid pixels.
double rigid_flow_error(const StereoPairSample& s) {
  const auto depth = s.depth.accessor<float, 3>();
  const auto flow = s.flow_fw.accessor<float, 3>();
  const auto valid = s.flow_fw_valid.accessor<bool, 3>();
  double worst = 0.0;
  for (int64_t y = 0; y < s.depth.size(1); ++y) {
    for (int64_t x = 0; x < s.depth.size(2); ++x) {
      if (!valid[0][y][x]) continue;
      const double z = depth[0][y][x];
      const Eigen::Vector3d X(z * (x - s.camera.cx) / s.camera.fx, z * (y - s.camera.cy) / s.camera.fy, z);
      const Eigen::Vector3d Xn = s.T_next_cur * X;
      const double u = s.camera.fx * Xn.x() / Xn.z() + s.camera.cx - x;
      const double v = s.camera.fy * Xn.y() / Xn.z() + s.camera.cy - y;
      worst = std::max(worst, std::hypot(flow[0][y][x] - u, flow[1][y][x] - v));
    }
  }
  return worst;
}

}  // namespace

TEST_CASE("a sample holds four images, the camera and T_next_cur of the left camera", "[dataset][samples]") {
  const auto seq = tiny_colour();
  StereoPairDataset data({seq}, SampleOptions{});
  REQUIRE(data.size() == seq->size() - 1);
  const StereoPairSample s = data.get(2, 0);
  CHECK(s.left.sizes() == torch::IntArrayRef({3, 96, 160}));
  CHECK(s.right_next.scalar_type() == torch::kFloat32);
  CHECK(s.left.max().item<float>() <= 255.0f);
  CHECK(s.left.max().item<float>() > 100.0f);
  const Eigen::Isometry3d expected = seq->T_w_c(3).inverse() * seq->T_w_c(2);
  CHECK((s.T_next_cur.matrix() - expected.matrix()).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(s.T_next_cur_tensor.scalar_type() == torch::kFloat64);
  CHECK(s.T_next_cur_tensor[2][3].item<double>() == Approx(expected.translation().z()));
  CHECK(s.T_next_cur_tensor[0][1].item<double>() == Approx(expected.linear()(0, 1)));
  CHECK(s.sequence == "kitti/00");
  CHECK(s.index == 2);
  REQUIRE(s.flow_fw.defined());
  REQUIRE(s.flow_bw.defined());
  CHECK(s.flow_fw.sizes() == torch::IntArrayRef({2, 96, 160}));
  CHECK(rigid_flow_error(s) < 0.02);
}

TEST_CASE("cropping shifts the principal point and keeps flow consistent with depth and pose", "[dataset][samples]") {
  SampleOptions options;
  options.width = 128;
  options.height = 64;
  options.resize_mode = "random_crop";
  StereoPairDataset data({tiny_colour()}, options);
  const StereoPairSample full = StereoPairDataset({tiny_colour()}, SampleOptions{}).get(1, 0);
  for (uint64_t seed : {1u, 2u, 3u}) {
    const StereoPairSample s = data.get(1, seed);
    CHECK(s.left.sizes() == torch::IntArrayRef({3, 64, 128}));
    const int left = static_cast<int>(std::lround(full.camera.cx - s.camera.cx));
    const int top = static_cast<int>(std::lround(full.camera.cy - s.camera.cy));
    CHECK(s.camera.fx == full.camera.fx);
    CHECK(sfvo::test::max_abs_diff(s.left, full.left.slice(1, top, top + 64).slice(2, left, left + 128)) == 0.0);
    CHECK(rigid_flow_error(s) < 0.02);
  }
}

TEST_CASE("resizing scales intrinsics, disparity and flow together", "[dataset][samples]") {
  SampleOptions options;
  options.width = 96;
  options.height = 64;
  options.factor = 32;
  StereoPairDataset data({tiny_colour()}, options);
  const StereoPairSample s = data.get(0, 0);
  CHECK(s.left.sizes() == torch::IntArrayRef({3, 64, 96}));
  CHECK(s.camera.fx == Approx(tiny_colour()->camera().fx * 96.0 / 160.0));
  CHECK(s.camera.cx == Approx((tiny_colour()->camera().cx + 0.5) * 0.6 - 0.5));
  // Disparity and depth are resampled at the same pixels, so d = fx' b / z holds exactly.
  const torch::Tensor expected = s.camera.fx * s.camera.baseline_m / s.depth;
  const torch::Tensor mask = s.disparity_valid;
  CHECK(((s.disparity - expected).abs() * mask).max().item<double>() < 0.6 * 96.0 / 160.0 / 256.0 + 1e-3);
  // Nearest resampling moves each pixel by under half a source pixel: the rigid flow stays close.
  CHECK(rigid_flow_error(s) < 0.3);
}

TEST_CASE("photometric augmentation is deterministic per seed and shared or per image by config", "[dataset][samples]") {
  SampleOptions options;
  options.augment = true;
  StereoPairDataset shared({tiny_colour()}, options);
  const auto a = shared.get(1, 11);
  const auto b = shared.get(1, 11);
  const auto c = shared.get(1, 12);
  const auto plain = StereoPairDataset({tiny_colour()}, SampleOptions{}).get(1, 11);
  CHECK(sfvo::test::max_abs_diff(a.left, b.left) == 0.0);
  CHECK(sfvo::test::max_abs_diff(a.left, c.left) > 1.0);
  CHECK(sfvo::test::max_abs_diff(a.left, plain.left) > 1.0);
  CHECK(a.left.min().item<float>() >= 0.0f);
  CHECK(a.left.max().item<float>() <= 255.0f);
  auto mapping_agrees = [](const StereoPairSample& s, const StereoPairSample& p) {
    // The same input value maps to the same output value in every image (one draw for all four).
    const auto in_l = p.left.flatten(), out_l = s.left.flatten(), in_r = p.right.flatten(), out_r = s.right.flatten();
    for (int64_t i = 0; i < in_l.numel(); i += 97) {
      const auto same = (in_r == in_l[i]).nonzero();
      if (same.size(0) == 0) continue;
      const float expected = out_l[i].item<float>();
      if (std::abs(out_r[same[0][0].item<int64_t>()].item<float>() - expected) > 1.0f) return false;
    }
    return true;
  };
  CHECK(mapping_agrees(a, plain));
  options.augment_per_image = true;
  const auto d = StereoPairDataset({tiny_colour()}, options).get(1, 11);
  CHECK_FALSE(mapping_agrees(d, plain));
}

TEST_CASE("collate stacks samples into batches", "[dataset][samples]") {
  StereoPairDataset data({tiny_colour()}, SampleOptions{});
  const auto batch = collate({data.get(0, 0), data.get(1, 0), data.get(2, 0)});
  CHECK(batch.left.sizes() == torch::IntArrayRef({3, 3, 96, 160}));
  CHECK(batch.intrinsics.sizes() == torch::IntArrayRef({3, 4}));
  CHECK(batch.T_next_cur.sizes() == torch::IntArrayRef({3, 4, 4}));
  CHECK(batch.pose_valid.all().item<bool>());
  CHECK(batch.flow_fw.sizes() == torch::IntArrayRef({3, 2, 96, 160}));
  CHECK(batch.indices == std::vector<size_t>{0, 1, 2});
  CHECK_THROWS_AS(collate({}), std::invalid_argument);
}

TEST_CASE("the loader hands out every sample once in a seed-determined order", "[dataset][loader]") {
  auto data = std::make_shared<StereoPairDataset>(std::vector<std::shared_ptr<const StereoSequence>>{tiny_colour()},
                                                  SampleOptions{});
  auto run = [&](int workers, uint64_t seed, int64_t epoch) {
    LoaderOptions options;
    options.batch_size = 2;
    options.workers = workers;
    options.seed = seed;
    options.drop_last = false;
    PrefetchLoader loader(data, options);
    if (epoch != 0) loader.start_epoch(epoch);
    std::vector<size_t> order;
    torch::Tensor first;
    while (auto batch = loader.next()) {
      if (!first.defined()) first = batch->left;
      order.insert(order.end(), batch->indices.begin(), batch->indices.end());
    }
    std::printf("loader: %d workers, %.1f samples/s (160x96 stereo pairs with ground truth)\n", workers,
                loader.samples_per_second());
    return std::pair{order, first};
  };
  const auto [one, first_one] = run(1, 5, 0);
  const auto [three, first_three] = run(3, 5, 0);
  CHECK(one == three);
  CHECK(sfvo::test::max_abs_diff(first_one, first_three) == 0.0);
  CHECK(std::set<size_t>(one.begin(), one.end()).size() == data->size());
  CHECK(one.size() == data->size());
  CHECK(run(2, 5, 1).first != one);
}

TEST_CASE("sharded loaders together hand out the batches of one loader with the combined batch", "[dataset][loader]") {
  auto data = std::make_shared<StereoPairDataset>(std::vector<std::shared_ptr<const StereoSequence>>{tiny_colour()},
                                                  SampleOptions{});
  auto indices = [&](int batch_size, int rank, int world, int64_t epoch, int64_t first_batch) {
    LoaderOptions options;
    options.batch_size = batch_size;
    options.workers = 2;
    options.seed = 9;
    options.rank = rank;
    options.world_size = world;
    PrefetchLoader loader(data, options);
    loader.start_epoch(epoch, first_batch);
    std::vector<std::vector<size_t>> batches;
    while (auto batch = loader.next()) batches.push_back(batch->indices);
    return batches;
  };
  // 5 pairs, global batch 2: two batches per epoch, the fifth pair dropped.
  const auto combined = indices(2, 0, 1, 3, 0);
  const auto rank0 = indices(1, 0, 2, 3, 0), rank1 = indices(1, 1, 2, 3, 0);
  REQUIRE(combined.size() == 2);
  REQUIRE(rank0.size() == 2);
  REQUIRE(rank1.size() == 2);
  for (size_t k = 0; k < combined.size(); ++k) {
    CHECK(combined[k] == std::vector<size_t>{rank0[k][0], rank1[k][0]});
  }
  // Resuming at batch 1 hands out what an uninterrupted epoch hands out from there.
  const auto resumed = indices(2, 0, 1, 3, 1);
  REQUIRE(resumed.size() == 1);
  CHECK(resumed[0] == combined[1]);
  LoaderOptions bad;
  bad.world_size = 2;
  bad.rank = 2;
  bad.drop_last = false;
  CHECK_THROWS_WITH(PrefetchLoader(data, bad), Catch::Contains("rank = 2") && Catch::Contains("drop_last"));
}

TEST_CASE("the loader stops cleanly mid-epoch and reports a broken image for its batch", "[dataset][loader]") {
  const std::string root = sfvo::test::make_temp_dir("loader_broken");
  std::filesystem::copy(sfvo::test::tiny_kitti().root, root, std::filesystem::copy_options::recursive);
  auto seq = std::make_shared<KittiSequence>(root, "00", KittiCamera::kColor);
  auto data = std::make_shared<StereoPairDataset>(std::vector<std::shared_ptr<const StereoSequence>>{seq}, SampleOptions{});
  LoaderOptions options;
  options.batch_size = 1;
  options.shuffle = false;
  options.workers = 2;
  {
    PrefetchLoader loader(data, options);
    CHECK(loader.next().has_value());
  }  // destroyed with batches in flight
  std::filesystem::resize_file(root + "/sequences/00/image_3/000003.png", 10);
  PrefetchLoader loader(data, options);
  CHECK(loader.next().has_value());
  CHECK(loader.next().has_value());
  // Batches 2 and 3 (pairs 2-3 and 3-4) need the truncated right image of frame 3; the loader goes on after them.
  CHECK_THROWS_WITH(loader.next(), Catch::Contains("image_3/000003.png"));
  CHECK_THROWS_WITH(loader.next(), Catch::Contains("image_3/000003.png"));
  CHECK(loader.next().has_value());
  CHECK_FALSE(loader.next().has_value());
  std::filesystem::remove_all(root);
}
