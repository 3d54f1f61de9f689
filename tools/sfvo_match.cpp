// sfvo_match: UniMatch flow or disparity for one image pair, from the shell.
#include <cxxopts.hpp>

#include <cstdio>
#include <exception>
#include <string>

#include "sfvo/core/cli_main.h"
#include "sfvo/core/error.h"
#include "sfvo/model/unimatch/correspondence_io.h"
#include "sfvo/model/unimatch/matcher.h"
#include "sfvo/model/unimatch/visualize.h"

namespace {

torch::Device parse_device(const std::string& name) {
  if (name == "cpu") return torch::kCPU;
  if (name == "cuda") {
    if (!torch::cuda::is_available()) throw sfvo::InputError("expected a visible CUDA device for --device cuda, got none");
    return torch::kCUDA;
  }
  throw sfvo::InputError("expected --device cpu or cuda, got '" + name + "'");
}

int run(int argc, char** argv) {
  cxxopts::Options options("sfvo_match", "UniMatch optical flow or stereo disparity of two images");
  options.add_options()
      ("task", "flow or stereo", cxxopts::value<std::string>())
      ("checkpoint", "official UniMatch .pth or SFVO checkpoint", cxxopts::value<std::string>())
      ("image0", "first image (stereo: left)", cxxopts::value<std::string>())
      ("image1", "second image (stereo: right)", cxxopts::value<std::string>())
      ("out", "output .flo (flow), .pfm (disparity) or .npy", cxxopts::value<std::string>())
      ("bidir", "flow: also the backward flow; writes OUT_fw and OUT_bw")
      ("scale", "full (upsampled, pixels) or eighth (1/8 grid, 1/8 pixels)", cxxopts::value<std::string>()->default_value("full"))
      ("device", "cpu or cuda", cxxopts::value<std::string>()->default_value("cpu"))
      ("viz", "also write a colour rendering (PNG)", cxxopts::value<std::string>())
      ("h,help", "print this help");
  const auto args = options.parse(argc, argv);
  if (args.count("help")) {
    std::printf("%s\n", options.help().c_str());
    return 0;
  }
  for (const char* required : {"task", "checkpoint", "image0", "image1", "out"}) {
    if (!args.count(required)) throw sfvo::InputError(std::string("expected --") + required + ", got none (see --help)");
  }
  const auto task = sfvo::unimatch::task_from_string(args["task"].as<std::string>());
  const std::string scale = args["scale"].as<std::string>();
  if (scale != "full" && scale != "eighth") throw sfvo::InputError("expected --scale full or eighth, got '" + scale + "'");
  const bool bidir = args.count("bidir") > 0;
  const std::string out = args["out"].as<std::string>();
  const bool npy = out.size() > 4 && out.substr(out.size() - 4) == ".npy";
  const std::string expected_ext = task == sfvo::unimatch::Task::kFlow ? ".flo" : ".pfm";
  if (!npy && (out.size() < 4 || out.substr(out.size() - 4) != expected_ext)) {
    throw sfvo::InputError("expected --out ending in " + expected_ext + " or .npy for task " + sfvo::unimatch::to_string(task) + ", got '" + out + "'");
  }

  const auto image0 = sfvo::unimatch::read_rgb_image(args["image0"].as<std::string>());
  const auto image1 = sfvo::unimatch::read_rgb_image(args["image1"].as<std::string>());
  sfvo::unimatch::Matcher matcher(task, args["checkpoint"].as<std::string>(), parse_device(args["device"].as<std::string>()));
  const auto result = matcher.match(image0, image1, bidir, scale == "full");

  const char* suffixes[] = {"_fw", "_bw"};
  for (size_t i = 0; i < result.outputs.size(); ++i) {
    const auto& field = result.outputs[i];
    const std::string suffix = bidir ? suffixes[i] : "";
    sfvo::unimatch::write_correspondence(sfvo::unimatch::with_suffix(out, suffix), field);
    if (args.count("viz")) {
      const auto rgb = task == sfvo::unimatch::Task::kFlow ? sfvo::unimatch::flow_to_color(field)
                                                           : sfvo::unimatch::disparity_to_color(field);
      sfvo::unimatch::write_rgb_image(sfvo::unimatch::with_suffix(args["viz"].as<std::string>(), suffix), rgb);
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return sfvo::run_main<cxxopts::exceptions::exception>("sfvo_match", [&]() -> int {
    return run(argc, argv);
  });
}
