// End-to-end training on a tiny synthetic sequence, through the same entry point as sfvo_train.
#include <catch2/catch.hpp>

#include <cmath>

#include <fstream>
#include <nlohmann/json.hpp>

#include "sfvo/config/experiment_config.h"
#include "sfvo/experiment/train_experiment.h"
#include "tests/dataset/synth_fixture.h"
#include "tests/support.h"

namespace {

sfvo::config::ExperimentConfig tiny_experiment(const std::string& output_dir) {
  const auto& sequence = sfvo::test::tiny_kitti();
  sfvo::config::ExperimentConfig c;
  c.data.train = {{"kitti-color", sequence.root, {"00"}, ""}};
  c.data.validation = c.data.train;
  c.data.samples.width = 128;
  c.data.samples.height = 64;
  c.model.stereo.num_transformer_layers = 1;
  c.model.flow.num_transformer_layers = 1;
  c.model.confidence.d_model = 32;
  c.model.confidence.num_heads = 2;
  c.model.confidence.ffn_dim = 64;
  c.training.batch_size = 2;
  c.training.lr = 5e-4;
  c.training.num_workers = 1;
  c.training.progress = sfvo::training::ProgressMode::kNever;
  c.training.device = "cpu";
  c.training.checkpoint_every_steps = 0;
  c.training.output_dir = output_dir;
  return c;
}

struct Log {
  std::vector<nlohmann::json> steps;
  std::vector<nlohmann::json> validations;
};

Log read_log(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  Log log;
  for (std::string line; std::getline(in, line);) {
    auto j = nlohmann::json::parse(line);
    (j["type"] == "train" ? log.steps : log.validations).push_back(j);
  }
  return log;
}

// Mean of a term ("total" or a term name) over `count` train records from `first`.
double mean_of(const Log& log, size_t first, size_t count, const std::string& term) {
  double sum = 0.0;
  for (size_t i = first; i < first + count; ++i) {
    const auto& r = log.steps.at(i);
    sum += term == "total" ? r["total"].get<double>() : r["terms"][term].get<double>();
  }
  return sum / static_cast<double>(count);
}

}  // namespace

TEST_CASE("a short CPU training run lowers the loss and the pose error on its training pairs", "[experiment][slow]") {
  auto config = tiny_experiment(sfvo::test::make_temp_dir("sfvo_train_run"));
  // 5 pairs, 2 batches of 2 per epoch: 60 steps. A few dozen steps on batches of 2 are a chaotic
  // trajectory: AVX-512 and AVX2 kernels round differently and take it to different places. After
  // 40 steps the total had fallen 10% with AVX2 kernels and risen 4% with AVX-512 ones (the
  // confidence terms rise while the pose is learned); after 60 it falls 1.49 and 1.27 times
  // (ATEN_CPU_CAPABILITY=avx2 DNNL_MAX_CPU_ISA=AVX2 against the default on an AVX-512 machine).
  config.training.epochs = 30;
  config.training.validate_every_epochs = 30;
  const auto result = sfvo::experiment::train_experiment(config);
  REQUIRE(result.status == sfvo::training::TrainStatus::kCompleted);
  CHECK(result.steps == 60);
  const Log log = read_log(config.training.output_dir + "/train_log.jsonl");
  REQUIRE(log.steps.size() == 60);
  // Means over the first and the last six steps (the batches of three epochs). From random
  // weights the pose error starts far above the zero-motion error (0.655 m per frame here) and
  // falls to it; the stereo and flow SSIM terms fall with the matching learned. Measured (AVX2 /
  // AVX-512): trans 2.10 / 2.00, rot 3.34 / 2.77, corr/stereo_t 9.1 / 4.0, corr/flow 2.0 / 1.4.
  const std::vector<std::pair<std::string, double>> factors = {
      {"trans", 1.5}, {"rot", 1.5}, {"corr/stereo_t", 1.5}, {"corr/stereo_t1", 1.5}, {"corr/flow_fwd", 1.2},
      {"corr/flow_bwd", 1.2}, {"total", 1.1}};
  for (const auto& [term, factor] : factors) {
    const double first = mean_of(log, 0, 6, term), last = mean_of(log, 54, 6, term);
    CAPTURE(term, first, last);
    CHECK(last * factor < first);
  }
  // The epoch-end validation ran the odometry over the sequence and logged its metrics.
  REQUIRE(log.validations.size() == 1);
  const double ate_m = log.validations[0]["metrics"]["ate_m"].get<double>();
  CHECK(std::isfinite(ate_m));
  CHECK(ate_m > 0.0);
}

TEST_CASE("the supervised correspondence stage lowers the end-point errors against the synthetic ground truth",
          "[experiment][slow]") {
  auto config = tiny_experiment(sfvo::test::make_temp_dir("sfvo_train_epe"));
  config.training.epochs = 20;  // 40 steps
  config.training.validate_every_epochs = 0;
  config.loss.correspondence_supervision_weight = 1.0;
  // At the end-to-end test's 5e-4 this stage is unstable (gradient norms up to 2750; with AVX2
  // kernels they then fell to 1e-5..1e-9 from step 20 on, one pair's flow stuck at 3.2 px), and
  // where it ended depended on the CPU's kernels.
  config.training.lr = 1e-4;
  const auto result = sfvo::experiment::train_experiment(config);
  REQUIRE(result.status == sfvo::training::TrainStatus::kCompleted);
  const Log log = read_log(config.training.output_dir + "/train_log.jsonl");
  REQUIRE(log.steps.size() == 40);
  // Measured, first four steps over the last four (AVX2 / AVX-512 kernels): stereo 10.4 / 11.4,
  // forward flow 4.7 / 6.4, backward flow 4.0 / 5.1 times lower.
  for (const auto& [term, factor] : std::vector<std::pair<std::string, double>>{
           {"epe/stereo_t", 3.0}, {"epe/flow_fwd", 2.0}, {"epe/flow_bwd", 2.0}}) {
    const double first = mean_of(log, 0, 4, term), last = mean_of(log, 36, 4, term);
    CAPTURE(term, first, last);
    CHECK(last * factor < first);
  }
}
