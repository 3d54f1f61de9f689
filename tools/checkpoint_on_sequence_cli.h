#pragma once
// The options and set-up shared by the programs that measure one checkpoint on one sequence
// (sfvo_convergence, sfvo_confidence_maps, sfvo_correspondence_error).
#include <cxxopts.hpp>

#include <cstdint>
#include <string>

#include "sfvo/core/error.h"
#include "sfvo/experiment/checkpoint_on_sequence.h"

namespace sfvo::tools {

/// --checkpoint, --dataset (kitti-color by default; `dataset_help` says which kinds the program
/// takes), --root and --sequence (00 by default).
inline void add_checkpoint_on_sequence_options(cxxopts::Options& cli, const std::string& dataset_help) {
  cli.add_options()
      ("checkpoint", "SFVO training checkpoint or exported model", cxxopts::value<std::string>())
      ("dataset", dataset_help, cxxopts::value<std::string>()->default_value("kitti-color"))
      ("root", "dataset root", cxxopts::value<std::string>())
      ("sequence", "sequence name", cxxopts::value<std::string>()->default_value("00"));
}

/// Opens what those options name (experiment::open_checkpoint_on_sequence). Throws InputError with
/// the usage when --checkpoint or --root is missing.
inline experiment::CheckpointOnSequence open_checkpoint_on_sequence(const cxxopts::ParseResult& args,
                                                                    bool dense_ground_truth, int64_t height = 0,
                                                                    int64_t width = 0) {
  if (!args.count("checkpoint") || !args.count("root")) {
    throw InputError("usage: expected --checkpoint CKPT --root DIR (see --help)");
  }
  return experiment::open_checkpoint_on_sequence(args["checkpoint"].as<std::string>(),
                                                 args["dataset"].as<std::string>(), args["root"].as<std::string>(),
                                                 args["sequence"].as<std::string>(), dense_ground_truth,
                                                 /*solver_iterations=*/0, height, width);
}

}  // namespace sfvo::tools
