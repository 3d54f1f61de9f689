// sfvo_correspondence_error: a trained checkpoint's (or exported model's) stereo disparity and
// forward/backward flow at 1/8 against a sequence's dense ground truth (sfvo_synth data), beside
// the error of a zero field: whether the learned fields measure anything at all on the sequence.
#include <cxxopts.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/cli_main.h"
#include "sfvo/experiment/correspondence_error_study.h"
#include "tools/checkpoint_on_sequence_cli.h"

int main(int argc, char** argv) {
  cxxopts::Options cli("sfvo_correspondence_error",
                       "End-point error at 1/8 of a model's disparity and flow against dense ground truth");
  sfvo::tools::add_checkpoint_on_sequence_options(cli, "kitti, kitti-color, kitti-gray or euroc (sfvo_synth layouts)");
  cli.add_options()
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
    const auto opened = sfvo::tools::open_checkpoint_on_sequence(args, /*dense_ground_truth=*/true,
                                                                 args["height"].as<int64_t>(), args["width"].as<int64_t>());
    const auto study = sfvo::experiment::study_correspondence_error(opened.network, *opened.pairs,
                                                                    args["pairs"].as<size_t>(), opened.sequence->name());
    std::printf("sfvo_correspondence_error: %s, %zu pairs at %ldx%ld; end-point error at 1/8 (pixels of the 1/8 grid);\n"
                "weighted: each cell by the head's translation weight of its direction; outliers: cells off by more\n"
                "than %.0f px at 1/8; gain: how much of the true field the prediction carries along it (1: no\n"
                "shrinking toward zero)\n",
                study.sequence.c_str(), study.pairs, static_cast<long>(study.width), static_cast<long>(study.height),
                sfvo::experiment::kOutlierCells);
    std::printf("%-17s %10s %10s  %12s %12s  %16s  %14s %14s  %9s %9s  %6s %14s\n", "field", "mean", "median",
                "zero mean", "zero median", "pairs below zero", "weighted mean", "weighted zero", "outliers", "zero's",
                "gain", "weighted gain");
    nlohmann::json fields = nlohmann::json::object();
    for (const auto& f : study.fields) {
      std::printf("%-17s %10.4f %10.4f  %12.4f %12.4f  %14.0f %%  %14.4f %14.4f  %7.1f %% %7.1f %%  %6.3f %14.3f\n",
                  f.field.c_str(), f.mean, f.median, f.zero_mean, f.zero_median, 100.0 * f.beats_zero_share,
                  f.weighted_mean, f.weighted_zero_mean, 100.0 * f.outlier_share, 100.0 * f.zero_outlier_share, f.gain,
                  f.weighted_gain);
      fields[f.field] = {{"mean", f.mean},
                         {"median", f.median},
                         {"zero_mean", f.zero_mean},
                         {"zero_median", f.zero_median},
                         {"beats_zero_share", f.beats_zero_share},
                         {"weighted_mean", f.weighted_mean},
                         {"weighted_zero_mean", f.weighted_zero_mean},
                         {"outlier_share", f.outlier_share},
                         {"zero_outlier_share", f.zero_outlier_share},
                         {"gain", f.gain},
                         {"weighted_gain", f.weighted_gain},
                         {"pair_errors", f.pair_errors},
                         {"pair_zero_errors", f.pair_zero_errors}};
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
