// sfvo_synth: renders a synthetic stereo sequence with exact ground truth in the KITTI or EuRoC layout.
#include "sfvo/core/cli_main.h"
#include "sfvo/core/error.h"
#include "sfvo/dataset/synthetic/synth_options.h"

#include <cxxopts.hpp>

#include <cstdio>
#include <exception>
#include <iostream>

int main(int argc, char** argv) {
  cxxopts::Options cli("sfvo_synth", "Render a stereo sequence with exact ground truth (KITTI or EuRoC layout)");
  cli.add_options()
      ("layout", "kitti or euroc", cxxopts::value<std::string>()->default_value("kitti"))
      ("out", "output dataset root", cxxopts::value<std::string>())
      ("frames", "number of frames", cxxopts::value<int>()->default_value("100"))
      ("seed", "random seed (scene, trajectory, textures)", cxxopts::value<uint64_t>()->default_value("0"))
      ("width", "image width (0: KITTI 640, EuRoC 752)", cxxopts::value<int>()->default_value("0"))
      ("height", "image height (0: KITTI 192, EuRoC 480)", cxxopts::value<int>()->default_value("0"))
      ("dynamic", "independently moving objects", cxxopts::value<int>()->default_value("0"))
      ("sequence", "sequence name (default 00 / SYNTH_01)", cxxopts::value<std::string>()->default_value(""))
      ("textures", "texture folder (repeatable; default ../shared/textures and opencv-doc's images)",
       cxxopts::value<std::vector<std::string>>())
      ("texture-variants", "seeded variants of each photograph (crop, turn, mirror, channels, contrast, gamma)",
       cxxopts::value<int>()->default_value("0"))
      ("threads", "render threads (0: all cores)", cxxopts::value<int>()->default_value("0"))
      ("no-antialias", "skip silhouette anti-aliasing")
      ("no-gray", "KITTI: skip the gray cameras image_0/image_1")
      ("h,help", "show this help");
  return sfvo::run_main<cxxopts::exceptions::exception>("sfvo_synth", [&]() -> int {
    const auto args = cli.parse(argc, argv);
    if (args.count("help")) {
      std::cout << cli.help() << "\n";
      return 0;
    }
    if (!args.count("out")) throw sfvo::InputError("--out is required");
    sfvo::dataset::synthetic::SynthOptions options;
    options.layout = args["layout"].as<std::string>();
    options.out_dir = args["out"].as<std::string>();
    options.frames = args["frames"].as<int>();
    options.seed = args["seed"].as<uint64_t>();
    options.width = args["width"].as<int>();
    options.height = args["height"].as<int>();
    options.dynamic_objects = args["dynamic"].as<int>();
    options.sequence = args["sequence"].as<std::string>();
    if (args.count("textures")) options.texture_folders = args["textures"].as<std::vector<std::string>>();
    options.texture_variants = args["texture-variants"].as<int>();
    options.threads = args["threads"].as<int>();
    options.antialias = !args.count("no-antialias");
    options.gray = !args.count("no-gray");
    const auto result = sfvo::dataset::synthetic::generate_sequence(options);
    std::printf("sfvo_synth: %zu frames (%d photo textures) in %.1f s -> %s\n", result.times_s.size(),
                result.photo_textures, result.seconds, result.sequence_dir.c_str());
    return 0;
  });
}
