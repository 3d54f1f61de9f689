// sfvo_pnp_demo: solves generated bidirectional PnP problems (0.5 px noise, 30% outliers that the
// weights down-weight) and prints the true and estimated motions. The README's main job until the
// learned pipeline ships.
#include <cxxopts.hpp>

#include "sfvo/core/cli_main.h"

#include <cstdio>
#include <exception>

#include "sfvo/solver/synthetic_problem.h"

int main(int argc, char** argv) {
  return sfvo::run_main<cxxopts::exceptions::exception>("sfvo_pnp_demo", [&]() -> int {
    cxxopts::Options parser("sfvo_pnp_demo", "Solve generated stereo-VO pose problems with the SFVO PnP solver");
    parser.add_options()("problems", "number of problems", cxxopts::value<int>()->default_value("5"))(
        "points", "correspondences per direction", cxxopts::value<int>()->default_value("4800"))(
        "seed", "random seed", cxxopts::value<int>()->default_value("1"))("h,help", "usage");
    const auto args = parser.parse(argc, argv);
    if (args.count("help")) {
      std::printf("%s\n", parser.help().c_str());
      return 0;
    }
    torch::manual_seed(args["seed"].as<int>());
    sfvo::SyntheticSpec spec;
    spec.batch = args["problems"].as<int>();
    spec.points = args["points"].as<int>();
    auto data = sfvo::make_problem(spec);
    sfvo::add_observation_noise(data.problem, 0.5, 0.3, 500.0);
    const auto solution = sfvo::PnpSolver()->forward(data.problem);
    const auto rot_err = sfvo::rotation_error_deg(solution.R_next_cur, data.R_true);
    const auto trans_err = sfvo::translation_error_m(solution.t_next_cur, data.t_true);
    std::printf("%lld problems, 2 x %lld correspondences, 0.5 px noise, 30%% outliers (down-weighted)\n",
                static_cast<long long>(spec.batch), static_cast<long long>(spec.points));
    std::printf("%3s %10s %28s %28s %10s %10s\n", "#", "angle deg", "t true (m)", "t estimated (m)", "rot err", "trans err");
    for (int64_t b = 0; b < spec.batch; ++b) {
      const auto t = data.t_true[b];
      const auto e = solution.t_next_cur[b];
      std::printf("%3lld %10.3f  (%7.3f %7.3f %7.3f)  (%7.3f %7.3f %7.3f) %8.4f deg %8.4f m%s\n", static_cast<long long>(b),
                  sfvo::rotation_angle(data.R_true[b]).item<double>() * 180.0 / M_PI, t[0].item<double>(),
                  t[1].item<double>(), t[2].item<double>(), e[0].item<double>(), e[1].item<double>(),
                  e[2].item<double>(), rot_err[b].item<double>(), trans_err[b].item<double>(),
                  solution.valid[b].item<bool>() ? "" : "  (invalid)");
    }
    return 0;
  });
}
