// sfvo_strip_checkpoint: a training checkpoint without its optimizer state and RNG states (about a
// third of the file): the weights and the resolved config, for sharing a trained model, evaluating
// it or initialising another run (training.init.from = "sfvo"); it cannot resume the run.
#include <cxxopts.hpp>

#include <cstdio>

#include "sfvo/core/cli_main.h"
#include "sfvo/core/error.h"
#include "sfvo/deploy/export.h"
#include "sfvo/training/checkpoint.h"

int main(int argc, char** argv) {
  cxxopts::Options cli("sfvo_strip_checkpoint", "Weights and config of an SFVO training checkpoint, nothing else");
  cli.add_options()
      ("checkpoint", "SFVO training checkpoint to read", cxxopts::value<std::string>())
      ("out", "weights-only checkpoint to write (atomically)", cxxopts::value<std::string>())
      ("h,help", "this help");
  return sfvo::run_main<cxxopts::exceptions::exception>("sfvo_strip_checkpoint", [&]() -> int {
    const auto args = cli.parse(argc, argv);
    if (args.count("help")) {
      std::printf("%s\n", cli.help().c_str());
      return 0;
    }
    if (!args.count("checkpoint") || !args.count("out")) {
      throw sfvo::InputError("usage: expected --checkpoint CKPT --out FILE (see --help)");
    }
    const auto in = args["checkpoint"].as<std::string>(), out = args["out"].as<std::string>();
    if (in == out) throw sfvo::InputError("--out: expected another file than --checkpoint, got " + out);
    sfvo::training::TrainingProgress progress;
    auto network = sfvo::deploy::network_from_checkpoint(in, &progress.resolved_config);
    sfvo::training::save_checkpoint(out, *network, /*optimizer=*/nullptr, progress);
    std::printf("sfvo_strip_checkpoint: %s -> %s\n", in.c_str(), out.c_str());
    return 0;
  });
}
