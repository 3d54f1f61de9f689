// sfvo_train: trains the SFVO network end to end from a JSON experiment config (docs/training.md).
// --set values are whole JSON texts (arrays, objects), so repeated flags must not split on commas.
#define CXXOPTS_VECTOR_DELIMITER '\0'
#include <cxxopts.hpp>

#include <cstdio>
#include <iostream>

#include "sfvo/config/experiment_config.h"
#include "sfvo/core/cli_main.h"
#include "sfvo/core/error.h"
#include "sfvo/experiment/train_experiment.h"

int main(int argc, char** argv) {
  cxxopts::Options cli("sfvo_train", "Trains SFVO (UniMatch + confidence head + bidirectional PnP) end to end");
  cli.add_options()
      ("config", "experiment config (JSON), e.g. configs/kitti.json", cxxopts::value<std::string>())
      ("resume", "continue a run from one of its checkpoints", cxxopts::value<std::string>()->default_value(""))
      ("set", "override a key, e.g. --set training.lr=5e-5 (repeatable)", cxxopts::value<std::vector<std::string>>())
      ("print-config", "print the resolved config and exit")
      ("h,help", "this help");
  return sfvo::run_main<cxxopts::exceptions::exception>("sfvo_train", [&]() -> int {
    const auto args = cli.parse(argc, argv);
    if (args.count("help")) {
      std::cout << cli.help() << "\n";
      return 0;
    }
    if (!args.count("config")) throw sfvo::InputError("usage: expected --config FILE, got none (see --help)");
    const auto overrides = args.count("set") ? args["set"].as<std::vector<std::string>>() : std::vector<std::string>{};
    const auto config = sfvo::config::load_experiment_config(args["config"].as<std::string>(), overrides);
    if (args.count("print-config")) {
      std::cout << sfvo::config::to_json(config).dump(2) << "\n";
      return 0;
    }
    const auto result = sfvo::experiment::train_experiment(config, args["resume"].as<std::string>());
    std::printf("sfvo_train: %s\n", result.message.c_str());
    switch (result.status) {
      case sfvo::training::TrainStatus::kCompleted: return 0;
      case sfvo::training::TrainStatus::kInterrupted: return 130;
      case sfvo::training::TrainStatus::kAborted: return 1;
    }
    return 1;
  });
}
