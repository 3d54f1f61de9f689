// sfvo_convergence: the PnP error of a trained SFVO checkpoint against the number of solver
// iterations, on a sequence with ground-truth poses: from the identity, and warm-started from the
// previous pair's motion as the odometry runs it. Prints the median errors per iteration and where
// each start settles; writes them as CSV and as a PNG figure. --oracle=flow|disparity|both swaps
// the network's fields for the ground truth (sfvo_synth data), so that a pose error can be put
// down to the flow, the disparity, or the confidence weights and the solver.
#include <cxxopts.hpp>

#include <cstdio>
#include <optional>
#include <vector>

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/cli_main.h"
#include "sfvo/core/error.h"
#include "sfvo/eval/line_chart.h"
#include "sfvo/experiment/convergence_study.h"
#include "tools/checkpoint_on_sequence_cli.h"

int main(int argc, char** argv) {
  cxxopts::Options cli("sfvo_convergence", "PnP error against solver iterations, from identity and warm-started");
  sfvo::tools::add_checkpoint_on_sequence_options(cli, "kitti, kitti-color, kitti-gray, euroc or rig");
  cli.add_options()
      ("pairs", "frame pairs to use (0: all)", cxxopts::value<size_t>()->default_value("60"))
      ("iterations", "iterations K to run", cxxopts::value<int>()->default_value("30"))
      ("oracle", "=both, =flow or =disparity: replace the network's flow, disparity or both by the ground truth (reduced to 1/8) and solve "
                 "under the head's weights: which part a pose error comes from (sfvo_synth data)",
       cxxopts::value<std::string>()->implicit_value("both"))
      ("csv", "CSV file to write", cxxopts::value<std::string>())
      ("plot", "PNG file to write", cxxopts::value<std::string>())
      ("h,help", "this help");
  return sfvo::run_main<cxxopts::exceptions::exception>("sfvo_convergence", [&]() -> int {
    const auto args = cli.parse(argc, argv);
    if (args.count("help")) {
      std::printf("%s\n", cli.help().c_str());
      return 0;
    }
    const int K = args["iterations"].as<int>();
    const bool oracle = args.count("oracle") > 0;
    const auto oracle_fields = sfvo::experiment::parse_oracle_fields(oracle ? args["oracle"].as<std::string>() : "both");
    if (K < 1 || K > 1000) throw sfvo::InputError("--iterations: expected 1..1000, got " + std::to_string(K));
    const auto opened = sfvo::tools::open_checkpoint_on_sequence(args, /*dense_ground_truth=*/oracle);
    const auto study = sfvo::experiment::study_convergence(
        opened.network, *opened.pairs, args["pairs"].as<size_t>(), K,
        oracle ? std::optional(oracle_fields) : std::nullopt, opened.sequence->name());
    const sfvo::experiment::ConvergenceCurve curves[2] = {study.from_identity, study.warm_started};
    using sfvo::experiment::settles_at;
    std::printf("sfvo_convergence: %s, %zu pairs at %ldx%ld, %s solver%s; median errors after each iteration\n",
                study.sequence.c_str(), study.pairs, static_cast<long>(opened.width), static_cast<long>(opened.height),
                sfvo::to_string(study.mode).c_str(),
                oracle ? (", ground-truth " + args["oracle"].as<std::string>() + " (oracle) under the head's weights").c_str() : "");
    std::printf("%4s  %14s %14s  %14s %14s\n", "K", "identity t [m]", "R [deg]", "warm t [m]", "R [deg]");
    for (int i = 0; i < K; ++i) {
      std::printf("%4d  %14.5f %14.4f  %14.5f %14.4f\n", i + 1, curves[0].translation_m[i], curves[0].rotation_deg[i],
                  curves[1].translation_m[i], curves[1].rotation_deg[i]);
    }
    std::printf("settles (within 5 %% of iteration %d): identity t %d, R %d; warm t %d, R %d\n", K,
                settles_at(curves[0].translation_m), settles_at(curves[0].rotation_deg),
                settles_at(curves[1].translation_m), settles_at(curves[1].rotation_deg));
    if (args.count("csv")) {
      sfvo::write_file_atomically(args["csv"].as<std::string>(), [&](std::ostream& out) {
        out << "iteration,identity_translation_m,identity_rotation_deg,warm_translation_m,warm_rotation_deg\n";
        for (int i = 0; i < K; ++i) {
          out << i + 1 << "," << curves[0].translation_m[i] << "," << curves[0].rotation_deg[i] << ","
              << curves[1].translation_m[i] << "," << curves[1].rotation_deg[i] << "\n";
        }
      });
    }
    if (args.count("plot")) {
      std::vector<double> x(K);
      for (int i = 0; i < K; ++i) x[i] = i + 1;
      auto chart = [&](const char* title, const char* unit, bool translation) {
        sfvo::eval::LineChartOptions o;
        o.title = title;
        o.x_label = "solver iterations";
        o.y_label = unit;
        o.log_y = true;
        return sfvo::eval::draw_line_chart(
            {{"from identity", x, translation ? curves[0].translation_m : curves[0].rotation_deg},
             {"warm-started", x, translation ? curves[1].translation_m : curves[1].rotation_deg}},
            o);
      };
      sfvo::eval::write_png(args["plot"].as<std::string>(),
                            {chart("median translation error", "m", true), chart("median rotation error", "deg", false)});
    }
    return 0;
  });
}
