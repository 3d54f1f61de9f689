#include "sfvo/experiment/train_experiment.h"

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <vector>

#include "sfvo/dataset/data_options.h"
#include "sfvo/dataset/sequence_check.h"
#include "sfvo/experiment/confidence_collapse_watch.h"
#include "sfvo/experiment/odometry_validator.h"
#include "sfvo/experiment/sfvo_task.h"
#include "sfvo/training/distributed.h"

namespace sfvo::experiment {
namespace {

// A swapped or unrectified rig trains the network on wrong geometry without any error: say so
// before the first step (sfvo_check_data looks at whole sequences).
void warn_about_calibration(const std::vector<std::shared_ptr<const dataset::StereoSequence>>& sequences) {
  for (const auto& sequence : sequences) {
    for (const auto& line : dataset::check_stereo_calibration(*sequence).messages()) {
      std::fprintf(stderr, "sfvo_train: warning: %s: %s\n", sequence->name().c_str(), line.c_str());
    }
  }
}

}  // namespace

training::TrainResult train_experiment(const config::ExperimentConfig& config, const std::string& resume_from) {
  config::validate(config, "config");
  if (config.data.train.empty()) throw std::invalid_argument("data.train = [] violates non-empty: nothing to train on");
  const int64_t divisor = config.model.size_divisor();
  if (config.data.samples.factor % divisor != 0) {
    throw std::invalid_argument("data.samples.factor = " + std::to_string(config.data.samples.factor) +
                                " violates a multiple of the network's size divisor " + std::to_string(divisor));
  }

  const auto env = training::DistributedEnv::from_environment();
  std::shared_ptr<training::Distributed> distributed;
  if (env.world_size > 1) {
    distributed = training::Distributed::connect(env, training::resolve_training_device(config.training.device, env.local_rank));
  }
  training::Trainer trainer(config.training, config::to_json(config).dump(2), distributed);
  const int rank = distributed ? distributed->rank() : 0, world = distributed ? distributed->world_size() : 1;

  // The same initial weights on every rank and in every run of this config (rank 0's are broadcast
  // anyway; a resumed run overwrites them).
  torch::manual_seed(static_cast<uint64_t>(config.training.seed));
  model::SfvoNetwork network(config.model, config.solver);

  dataset::SampleOptions samples = config.data.samples;
  samples.require_pose = config.loss.supervision == model::Supervision::kPose;
  samples.load_dense_ground_truth = config.loss.correspondence_supervision_weight > 0 || config.loss.flow_gain_weight > 0;
  const auto train_sequences = dataset::open_sequence_sets(config.data.train);
  if (rank == 0) warn_about_calibration(train_sequences);
  auto train_set = std::make_shared<const dataset::StereoPairDataset>(train_sequences, samples);
  dataset::LoaderOptions loader;
  loader.batch_size = static_cast<int>(training::local_batch_size(config.training.batch_size, world));
  loader.workers = config.training.num_workers;
  loader.prefetch_batches = config.data.prefetch_batches;
  loader.seed = static_cast<uint64_t>(config.training.seed);
  loader.rank = rank;
  loader.world_size = world;
  LoaderBatchStream stream(train_set, loader, trainer.device());
  SfvoTrainableModel model(network, config.loss);
  auto task = training::make_training_task(model, stream);

  std::unique_ptr<OdometryValidator> validator;
  if (!config.data.validation.empty() && config.training.validate_every_epochs > 0) {
    OdometryValidatorOptions options;
    options.max_frames = static_cast<size_t>(config.data.validation_max_frames);
    options.correspondences.width = samples.width;
    options.correspondences.height = samples.height;
    options.correspondences.size_divisor = samples.factor;
    options.correspondences.min_disparity = config.model.min_disparity;
    options.correspondences.device = trainer.device();
    options.odometry.solver = config.solver;
    dataset::SampleOptions checked = samples;
    checked.augment = false;
    checked.require_pose = false;
    checked.load_dense_ground_truth = true;
    options.correspondence_samples = checked;
    validator = std::make_unique<OdometryValidator>(network, dataset::open_sequence_sets(config.data.validation),
                                                    options, rank, world);
  }
  ConfidenceCollapseWatch collapse_watch(config.loss.terms.confidence.reference_margin);
  trainer.set_step_observer([&collapse_watch](const training::StepRecord& record) {
    for (const auto& warning : collapse_watch.observe(record)) {
      std::fprintf(stderr, "\nsfvo_train: warning: %s\n", warning.c_str());
    }
  });
  return trainer.fit(*task, validator.get(), resume_from);
}

}  // namespace sfvo::experiment
