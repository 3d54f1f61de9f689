// sfvo_convergence: the PnP error of a trained SFVO checkpoint against the number of solver
// iterations, on a sequence with ground-truth poses: from the identity, and warm-started from the
// previous pair's motion as the odometry runs it. Prints the median errors per iteration and where
// each start settles; writes them as CSV and as a PNG figure. --oracle=flow|disparity|both swaps
// the network's fields for the ground truth (sfvo_synth data), so that a pose error can be put
// down to the flow, the disparity, or the confidence weights and the solver.
#include <cxxopts.hpp>
#include <torch/torch.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <vector>

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/cli_main.h"
#include "sfvo/core/error.h"
#include "sfvo/dataset/samples.h"
#include "sfvo/eval/line_chart.h"
#include "sfvo/experiment/checkpoint_on_sequence.h"
#include "sfvo/experiment/reduced_ground_truth.h"
#include "sfvo/experiment/sfvo_task.h"
#include "sfvo/geometry/so3.h"

namespace {

// Median errors after each iteration 1..K, over the pairs.
struct Curve {
  std::vector<double> rotation_deg, translation_m;
};

Curve median_curve(const std::vector<std::vector<double>>& rotation, const std::vector<std::vector<double>>& translation) {
  Curve curve;
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? NAN : v[v.size() / 2];
  };
  for (size_t i = 0; i < rotation.size(); ++i) {
    curve.rotation_deg.push_back(median(rotation[i]));
    curve.translation_m.push_back(median(translation[i]));
  }
  return curve;
}

// The first iteration from which the error stays within 5 % (or 1e-4 absolute) of its final value.
int settles_at(const std::vector<double>& errors) {
  const double final_error = errors.back();
  const double band = std::max(0.05 * final_error, 1e-4);
  int first = static_cast<int>(errors.size());
  for (int i = static_cast<int>(errors.size()) - 1; i >= 0 && std::abs(errors[i] - final_error) <= band; --i) first = i + 1;
  return first;
}

}  // namespace

int main(int argc, char** argv) {
  cxxopts::Options cli("sfvo_convergence", "PnP error against solver iterations, from identity and warm-started");
  cli.add_options()
      ("checkpoint", "SFVO training checkpoint", cxxopts::value<std::string>())
      ("dataset", "kitti, kitti-color, kitti-gray, euroc or rig", cxxopts::value<std::string>()->default_value("kitti-color"))
      ("root", "dataset root", cxxopts::value<std::string>())
      ("sequence", "sequence name", cxxopts::value<std::string>()->default_value("00"))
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
    if (!args.count("checkpoint") || !args.count("root")) {
      throw sfvo::InputError("usage: expected --checkpoint CKPT --root DIR (see --help)");
    }
    const int K = args["iterations"].as<int>();
    const bool oracle = args.count("oracle") > 0;
    const auto oracle_fields = sfvo::experiment::parse_oracle_fields(oracle ? args["oracle"].as<std::string>() : "both");
    if (K < 1 || K > 1000) throw sfvo::InputError("--iterations: expected 1..1000, got " + std::to_string(K));
    const auto opened = sfvo::experiment::open_checkpoint_on_sequence(
        args["checkpoint"].as<std::string>(), args["dataset"].as<std::string>(), args["root"].as<std::string>(),
        args["sequence"].as<std::string>(), /*dense_ground_truth=*/oracle);
    auto network = opened.network;
    const auto& sequence = opened.sequence;
    const auto& pairs = *opened.pairs;
    const int64_t height = opened.height, width = opened.width;
    auto solver_options = network->solver()->options();
    solver_options.iterations = K;
    solver_options.record_history = true;
    sfvo::PnpSolver solver(solver_options);

    size_t count = args["pairs"].as<size_t>();
    // The oracle needs frame t+1's disparity: the next pair's.
    const size_t usable = oracle && pairs.size() > 0 ? pairs.size() - 1 : pairs.size();
    count = count == 0 ? usable : std::min(count, usable);
    if (count < 2) throw sfvo::InputError(sequence->name() + ": expected at least 2 frame pairs with ground truth");

    // errors[start][iteration][pair]
    std::vector<std::vector<double>> rot[2], trans[2];
    for (int s = 0; s < 2; ++s) rot[s].assign(K, {}), trans[s].assign(K, {});
    torch::NoGradGuard no_grad;
    torch::Tensor R_previous, t_previous;
    for (size_t k = 0; k < count; ++k) {
      const auto batch = sfvo::dataset::collate({pairs.get(k, 0)});
      auto inputs = sfvo::experiment::network_inputs(batch);
      inputs.solve = false;
      auto out = network->forward(inputs);
      if (oracle) {
        const auto next = sfvo::dataset::collate({pairs.get(k + 1, 0)});
        out.correspondences = sfvo::experiment::oracle_correspondences(out, batch, next, oracle_fields,
                                                                       network->options().min_disparity);
      }
      const auto problem = sfvo::model::pnp_problem(out);
      const auto T = batch.T_next_cur.to(torch::kFloat64);
      const auto R_true = T.narrow(1, 0, 3).narrow(2, 0, 3), t_true = T.narrow(1, 0, 3).select(2, 3);
      const auto from_identity = solver->forward(problem);
      for (int start = 0; start < 2; ++start) {
        if (start == 1 && !R_previous.defined()) continue;
        const auto solution = start == 0 ? from_identity : solver->forward(problem, R_previous, t_previous);
        for (int i = 0; i < K; ++i) {
          const auto& [R, t] = solution.history.at(i);
          const auto dR = torch::matmul(R.to(torch::kFloat64), R_true.transpose(1, 2));
          rot[start][i].push_back(sfvo::rotation_angle(dR).item<double>() * 180.0 / M_PI);
          trans[start][i].push_back((t.to(torch::kFloat64) - t_true).norm().item<double>());
        }
      }
      R_previous = from_identity.R_next_cur;
      t_previous = from_identity.t_next_cur;
    }
    const Curve curves[2] = {median_curve(rot[0], trans[0]), median_curve(rot[1], trans[1])};
    std::printf("sfvo_convergence: %s, %zu pairs at %ldx%ld, %s solver%s; median errors after each iteration\n",
                sequence->name().c_str(), count, static_cast<long>(width), static_cast<long>(height),
                sfvo::to_string(solver_options.mode).c_str(),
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
