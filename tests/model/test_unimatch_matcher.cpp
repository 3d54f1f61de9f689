// The file-level matcher and the output formats that sfvo_match writes.
#include <catch2/catch.hpp>

#include <fstream>

#include "sfvo/checkpoint/state_dict.h"
#include "sfvo/core/error.h"
#include "sfvo/core/npy.h"
#include "sfvo/model/unimatch/correspondence_io.h"
#include "sfvo/model/unimatch/input_padder.h"
#include "sfvo/model/unimatch/matcher.h"
#include "sfvo/model/unimatch/visualize.h"
#include "tests/support.h"

namespace {

using sfvo::test::read_file;
using sfvo::test::unimatch_fixture;

}  // namespace

TEST_CASE("the matcher reproduces the fixture's full-resolution flow from the PNG files", "[model][matcher]") {
  sfvo::unimatch::Matcher matcher(sfvo::unimatch::Task::kFlow, unimatch_fixture("flow", "checkpoint.pth"), torch::kCPU);
  const auto result = matcher.match(sfvo::unimatch::read_rgb_image(unimatch_fixture("flow", "image0.png")),
                                    sfvo::unimatch::read_rgb_image(unimatch_fixture("flow", "image1.png")), true, true);
  REQUIRE(result.outputs.size() == 2);
  const auto expected = sfvo::read_npy(unimatch_fixture("flow", "final_full_res.npy"));  // [2, 2, H, W]
  CHECK(sfvo::test::max_abs_diff(result.outputs[0], expected[0]) < 1e-2);
  CHECK(sfvo::test::max_abs_diff(result.outputs[1], expected[1]) < 1e-2);
}

TEST_CASE("the matcher normalises stereo images before the model, as the official demo", "[model][matcher]") {
  sfvo::unimatch::Matcher matcher(sfvo::unimatch::Task::kStereo, unimatch_fixture("stereo", "checkpoint.pth"), torch::kCPU);
  const auto eighth = matcher.match(sfvo::unimatch::read_rgb_image(unimatch_fixture("stereo", "image0.png")),
                                    sfvo::unimatch::read_rgb_image(unimatch_fixture("stereo", "image1.png")), false, false);
  REQUIRE(eighth.outputs.size() == 1);
  CHECK(sfvo::test::max_abs_diff(eighth.outputs[0], sfvo::read_npy(unimatch_fixture("stereo", "propagated_1_8.npy"))[0]) < sfvo::test::kUniMatchEighthTolerance);
}

TEST_CASE("inputs of a size that is not a multiple of 16 are padded and cropped back", "[model][matcher]") {
  sfvo::unimatch::Matcher matcher(sfvo::unimatch::Task::kFlow, unimatch_fixture("flow", "checkpoint.pth"), torch::kCPU);
  using torch::indexing::Slice;
  const auto image0 = sfvo::unimatch::read_rgb_image(unimatch_fixture("flow", "image0.png")).index({Slice(0, 57), Slice(0, 90)}).contiguous();
  const auto image1 = sfvo::unimatch::read_rgb_image(unimatch_fixture("flow", "image1.png")).index({Slice(0, 57), Slice(0, 90)}).contiguous();
  const auto result = matcher.match(image0, image1, false, true);
  CHECK(result.outputs[0].sizes() == torch::IntArrayRef({2, 57, 90}));
  CHECK(result.pad_left == 3);  // 90 -> 96: 3 left, 3 right
  CHECK(result.pad_top == 3);   // 57 -> 64: 3 top, 4 bottom
  const sfvo::unimatch::InputPadder padder(57, 90, 16);
  const auto x = torch::rand({1, 3, 57, 90});
  CHECK(torch::equal(padder.unpad(padder.pad(x)), x));
}

TEST_CASE("the matcher rejects images of different sizes with both sizes in the message", "[model][matcher]") {
  sfvo::unimatch::Matcher matcher(sfvo::unimatch::Task::kFlow, unimatch_fixture("flow", "checkpoint.pth"), torch::kCPU);
  const auto a = torch::zeros({64, 96, 3}, torch::kUInt8), b = torch::zeros({64, 80, 3}, torch::kUInt8);
  CHECK_THROWS_WITH(matcher.match(a, b, false, true), Catch::Contains("96x64") && Catch::Contains("80x64"));
}

TEST_CASE("a checkpoint recorded for the other task is refused", "[model][matcher]") {
  auto state = sfvo::checkpoint::load_state_dict(unimatch_fixture("flow", "checkpoint.pth"));
  state.metadata["task"] = "flow";
  const auto path = sfvo::test::make_temp_dir("sfvo_matcher") + "/flow_model.pt";
  sfvo::checkpoint::save_state_dict(path, state);
  CHECK_THROWS_WITH(sfvo::unimatch::Matcher(sfvo::unimatch::Task::kStereo, path, torch::kCPU),
                    Catch::Contains("expected a stereo checkpoint") && Catch::Contains("'flow'"));
  CHECK_NOTHROW(sfvo::unimatch::Matcher(sfvo::unimatch::Task::kFlow, path, torch::kCPU));
}

TEST_CASE("a checkpoint of another architecture is refused with the offending keys", "[model][matcher]") {
  auto state = sfvo::checkpoint::load_state_dict(unimatch_fixture("flow", "checkpoint.pth"));
  state.entries.emplace_back("backbone.trident_conv.weight", torch::zeros({128, 128, 3, 3}));  // scale-2 model
  for (auto& entry : state.entries)
    if (entry.first == "upsampler.2.weight") entry.second = torch::zeros({144, 256, 1, 1});  // upsample_factor 4
  const auto path = sfvo::test::make_temp_dir("sfvo_matcher") + "/scale2.pt";
  sfvo::checkpoint::save_state_dict(path, state);
  CHECK_THROWS_WITH(sfvo::unimatch::Matcher(sfvo::unimatch::Task::kFlow, path, torch::kCPU),
                    Catch::Contains("unexpected (backbone.trident_conv.weight)") && Catch::Contains("upsampler.2.weight"));
}

TEST_CASE("an unreadable image is an InputError naming the file", "[model][matcher]") {
  const auto dir = sfvo::test::make_temp_dir("sfvo_image");
  std::ofstream(dir + "/broken.png") << "not a png";
  CHECK_THROWS_WITH(sfvo::unimatch::read_rgb_image(dir + "/broken.png"), Catch::Contains("broken.png"));
  CHECK_THROWS_AS(sfvo::unimatch::read_rgb_image(dir + "/absent.png"), sfvo::InputError);
}

TEST_CASE(".flo files carry the Middlebury tag, size and interleaved u, v", "[model][io]") {
  const auto dir = sfvo::test::make_temp_dir("sfvo_flo");
  const auto flow = torch::arange(2 * 3 * 4, torch::kFloat32).view({2, 3, 4});
  sfvo::unimatch::write_correspondence(dir + "/f.flo", flow);
  const auto bytes = read_file(dir + "/f.flo");
  REQUIRE(bytes.size() == 12 + 2 * 3 * 4 * 4);
  float tag, u01, v01;
  int32_t w, h;
  std::memcpy(&tag, bytes.data(), 4);
  std::memcpy(&w, bytes.data() + 4, 4);
  std::memcpy(&h, bytes.data() + 8, 4);
  std::memcpy(&u01, bytes.data() + 12 + 8, 4);  // pixel (0, 1): u then v
  std::memcpy(&v01, bytes.data() + 12 + 12, 4);
  CHECK(tag == 202021.25f);
  CHECK(w == 4);
  CHECK(h == 3);
  CHECK(u01 == 1.0f);
  CHECK(v01 == 13.0f);
}

TEST_CASE(".pfm disparity is stored bottom row first, little-endian", "[model][io]") {
  const auto dir = sfvo::test::make_temp_dir("sfvo_pfm");
  const auto disparity = torch::arange(6, torch::kFloat32).view({1, 2, 3});
  sfvo::unimatch::write_correspondence(dir + "/d.pfm", disparity);
  const auto bytes = read_file(dir + "/d.pfm");
  const std::string header = "Pf\n3 2\n-1\n";
  REQUIRE(bytes.substr(0, header.size()) == header);
  float first;
  std::memcpy(&first, bytes.data() + header.size(), 4);
  CHECK(first == 3.0f);  // the bottom row (3, 4, 5) comes first
  CHECK_THROWS_WITH(sfvo::unimatch::write_correspondence(dir + "/f.pfm", torch::zeros({2, 2, 3})), Catch::Contains("f.pfm"));
  CHECK_THROWS_WITH(sfvo::unimatch::write_correspondence(dir + "/f.png", disparity), Catch::Contains("'.png'"));
  CHECK(sfvo::unimatch::with_suffix("out/x.flo", "_bw") == "out/x_bw.flo");
}

TEST_CASE("the flow colour wheel maps rightward motion to red and zero to white", "[model][viz]") {
  auto flow = torch::zeros({2, 1, 2});
  flow[0][0][1] = 5.0f;  // pixel 1 moves right
  const auto rgb = sfvo::unimatch::flow_to_color(flow);
  CHECK(rgb[0][0][0].item<int>() == 255);
  CHECK(rgb[0][0][1].item<int>() == 255);
  CHECK(rgb[0][0][2].item<int>() == 255);
  CHECK(rgb[0][1][0].item<int>() == 255);
  CHECK(rgb[0][1][1].item<int>() == 0);
  CHECK(rgb[0][1][2].item<int>() == 0);
  const auto disparity = sfvo::unimatch::disparity_to_color(torch::tensor({0.0f, 8.0f}).view({1, 1, 2}));
  CHECK(disparity[0][0].sum().item<int>() < disparity[0][1].sum().item<int>());  // inferno: dark to bright
}
