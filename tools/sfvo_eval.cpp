// sfvo_eval: ATE / RPE / KITTI odometry metrics of an estimated trajectory against ground truth,
// with evo's and the KITTI devkit's definitions (docs/evaluation.md).
#include <cxxopts.hpp>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>

#include "sfvo/core/cli_main.h"
#include "sfvo/core/error.h"
#include "sfvo/eval/evaluation.h"
#include "sfvo/eval/plot.h"
#include "sfvo/eval/report.h"

namespace {

sfvo::eval::TrajectoryFormat format_of(const cxxopts::ParseResult& args, const std::string& flag) {
  if (args.count(flag)) return sfvo::eval::parse_trajectory_format(args[flag].as<std::string>(), "--" + flag);
  if (args.count("format")) return sfvo::eval::parse_trajectory_format(args["format"].as<std::string>(), "--format");
  throw sfvo::InputError("--" + flag + ": expected a format (kitti, tum, euroc) via --format or --" + flag +
                         ", got none");
}

}  // namespace

int main(int argc, char** argv) {
  cxxopts::Options options("sfvo_eval", "Trajectory metrics (ATE, RPE, KITTI odometry) of an estimate against ground truth");
  options.add_options()
      ("gt", "ground-truth trajectory file", cxxopts::value<std::string>())
      ("est", "estimated trajectory file", cxxopts::value<std::string>())
      ("format", "format of both files: kitti, tum, euroc", cxxopts::value<std::string>())
      ("gt-format", "format of --gt (overrides --format)", cxxopts::value<std::string>())
      ("est-format", "format of --est (overrides --format)", cxxopts::value<std::string>())
      ("align", "alignment of the estimate onto the ground truth: se3, sim3, none",
       cxxopts::value<std::string>()->default_value("se3"))
      ("t-max-diff", "largest timestamp difference for association [s]",
       cxxopts::value<double>()->default_value("0.01"))
      ("t-offset", "offset added to the estimate's timestamps [s]", cxxopts::value<double>()->default_value("0"))
      ("json", "write the metrics as JSON to this file", cxxopts::value<std::string>())
      ("plot", "write a PNG plot (top view and ATE over the trajectory) to this file", cxxopts::value<std::string>())
      ("h,help", "print this help");
  return sfvo::run_main<cxxopts::exceptions::exception>("sfvo_eval", [&]() -> int {
    const cxxopts::ParseResult args = options.parse(argc, argv);
    if (args.count("help")) {
      std::cout << options.help() << std::endl;
      return 0;
    }
    if (!args.count("gt") || !args.count("est")) {
      throw sfvo::InputError("usage: expected --gt FILE and --est FILE, got " +
                             std::string(args.count("gt") ? "no --est" : "no --gt") + " (see --help)");
    }
    const std::string gt_path = args["gt"].as<std::string>();
    const std::string est_path = args["est"].as<std::string>();
    const sfvo::eval::TrajectoryFormat gt_format = format_of(args, "gt-format");
    const sfvo::eval::TrajectoryFormat est_format = format_of(args, "est-format");

    sfvo::eval::EvaluationOptions evaluation;
    evaluation.alignment = sfvo::eval::parse_alignment(args["align"].as<std::string>(), "--align");
    evaluation.association.max_time_diff_s = args["t-max-diff"].as<double>();
    evaluation.association.time_offset_s = args["t-offset"].as<double>();
    if (!(evaluation.association.max_time_diff_s >= 0.0)) {
      throw sfvo::InputError("--t-max-diff: expected a value >= 0, got " + args["t-max-diff"].as<std::string>());
    }

    const sfvo::eval::EvaluationResult result =
        sfvo::eval::evaluate_files(gt_path, gt_format, est_path, est_format, evaluation);
    std::cout << "ground truth:  " << gt_path << " (" << sfvo::eval::to_string(gt_format) << ")\n"
              << "estimate:      " << est_path << " (" << sfvo::eval::to_string(est_format) << ")\n"
              << sfvo::eval::format_report(result) << std::flush;
    if (args.count("json")) sfvo::eval::write_json_report(args["json"].as<std::string>(), result);
    if (args.count("plot")) {
      sfvo::eval::PlotOptions plot;
      // KITTI poses are camera frames (y down, z forward): their ground plane is x-z.
      plot.plane = gt_format == sfvo::eval::TrajectoryFormat::kKitti ? sfvo::eval::TopViewPlane::kXZ
                                                                      : sfvo::eval::TopViewPlane::kXY;
      plot.title = std::filesystem::path(est_path).filename().string() + " against " +
                   std::filesystem::path(gt_path).filename().string();
      sfvo::eval::write_evaluation_plot(args["plot"].as<std::string>(), result, plot);
    }
    return 0;
  });
}
