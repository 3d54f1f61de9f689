// sfvo_correspondence_error: a trained checkpoint's (or exported model's) stereo disparity and
// forward/backward flow at 1/8 against a sequence's dense ground truth (sfvo_synth data), beside
// the error of a zero field: whether the learned fields measure anything at all on the sequence.
#include <cxxopts.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/cli_main.h"
#include "sfvo/core/error.h"
#include "sfvo/experiment/checkpoint_on_sequence.h"
#include "sfvo/experiment/correspondence_error_study.h"

int main(int argc, char** argv) {
  cxxopts::Options cli("sfvo_correspondence_error",
                       "End-point error at 1/8 of a model's disparity and flow against dense ground truth");
  cli.add_options()
      ("checkpoint", "SFVO training checkpoint or exported model", cxxopts::value<std::string>())
      ("dataset", "kitti, kitti-color, kitti-gray or euroc (sfvo_synth layouts)", cxxopts::value<std::string>()->default_value("kitti-color"))
      ("root", "dataset root", cxxopts::value<std::string>())
      ("sequence", "sequence name", cxxopts::value<std::string>()->default_value("00"))
      ("pairs", "frame pairs to use (0: all)", cxxopts::value<size_t>()->default_value("60"))
      ("width", "input width (0: the trained size)", cxxopts::value<int64_t>()->default_value("0"))
      ("height", "input height (0: the trained size)", cxxopts::value<int64_t>()->default_value("0"))
      ("json", "write the figures as JSON to this file", cxxopts::value<std::string>())
      ("h,help", "this help");
  return sfvo::run_main<cxxopts::exceptions::exception>("sfvo_correspondence_error", [&]() -> int {
    const auto args = cli.parse(argc, argv);
    if (args.count("help")) {
      std::printf("%s\n", cli.help().c_str());
      return 0;
    }
    if (!args.count("checkpoint") || !args.count("root")) {
      throw sfvo::InputError("usage: expected --checkpoint CKPT --root DIR (see --help)");
    }
    const auto opened = sfvo::experiment::open_checkpoint_on_sequence(
        args["checkpoint"].as<std::string>(), args["dataset"].as<std::string>(), args["root"].as<std::string>(),
        args["sequence"].as<std::string>(), /*dense_ground_truth=*/true, /*solver_iterations=*/0,
        args["height"].as<int64_t>(), args["width"].as<int64_t>());
    const auto study = sfvo::experiment::study_correspondence_error(opened.network, *opened.pairs,
                                                                    args["pairs"].as<size_t>(), opened.sequence->name());
    std::printf("sfvo_correspondence_error: %s, %zu pairs at %ldx%ld; end-point error at 1/8 (pixels of the 1/8 grid);\n"
                "weighted: each cell by the head's translation weight of its direction\n",
                study.sequence.c_str(), study.pairs, static_cast<long>(study.width), static_cast<long>(study.height));
    std::printf("%-9s %10s %10s  %12s %12s  %16s  %14s %14s\n", "field", "mean", "median", "zero mean", "zero median",
                "pairs below zero", "weighted mean", "weighted zero");
    nlohmann::json fields = nlohmann::json::object();
    for (const auto& f : study.fields) {
      std::printf("%-9s %10.4f %10.4f  %12.4f %12.4f  %14.0f %%  %14.4f %14.4f\n", f.field.c_str(), f.mean, f.median,
                  f.zero_mean, f.zero_median, 100.0 * f.beats_zero_share, f.weighted_mean, f.weighted_zero_mean);
      fields[f.field] = {{"mean", f.mean},
                         {"median", f.median},
                         {"zero_mean", f.zero_mean},
                         {"zero_median", f.zero_median},
                         {"beats_zero_share", f.beats_zero_share},
                         {"weighted_mean", f.weighted_mean},
                         {"weighted_zero_mean", f.weighted_zero_mean}};
    }
    if (args.count("json")) {
      const nlohmann::json report = {{"sequence", study.sequence}, {"pairs", study.pairs}, {"width", study.width},
                                     {"height", study.height},     {"fields", fields}};
      sfvo::write_file_atomically(args["json"].as<std::string>(),
                                  [&](std::ostream& out) { out << report.dump(2) << "\n"; });
    }
    return 0;
  });
}
