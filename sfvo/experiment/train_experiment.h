#pragma once

#include <string>

#include "sfvo/config/experiment_config.h"
#include "sfvo/training/trainer.h"

namespace sfvo::experiment {

/// Trains the SFVO network as `config` says (what sfvo_train runs): opens the training and
/// validation sequences, builds the network (seeded by training.seed), shards the data over the
/// ranks of RANK/WORLD_SIZE/MASTER_ADDR/MASTER_PORT when WORLD_SIZE > 1, and runs the Trainer with
/// the odometry validator. `resume_from` continues a run from one of its checkpoints.
/// Throws InputError for missing or malformed data, config values or checkpoints, and
/// std::invalid_argument for inconsistent options (the message names the keys).
training::TrainResult train_experiment(const config::ExperimentConfig& config, const std::string& resume_from = "");

}  // namespace sfvo::experiment
