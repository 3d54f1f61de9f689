#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <vector>

#include "sfvo/core/torch_compat.h"
#include "sfvo/training/checkpoint.h"
#include "sfvo/training/lr_schedule.h"
#include "sfvo/training/trainer.h"
#include "tests/support.h"
#include "tests/training/tiny_task.h"

using namespace sfvo::training;
using sfvo::test::TinyModel;
using sfvo::test::TinyStream;
using Catch::Matchers::Contains;

namespace {

TrainingOptions tiny_options(const std::string& dir) {
  TrainingOptions options;
  options.epochs = 3;
  options.batch_size = 8;
  options.lr = 1e-2;
  options.grad_clip_norm = 1.0;
  options.seed = 5;
  options.device = "cpu";
  options.checkpoint_every_steps = 0;
  options.progress = ProgressMode::kNever;
  options.output_dir = dir;
  options.scheduler.type = SchedulerType::kCosine;
  options.scheduler.warmup_steps = 2;
  return options;
}

std::vector<double> totals(const std::vector<StepRecord>& records) {
  std::vector<double> out;
  for (const auto& r : records) out.push_back(r.total);
  return out;
}

}  // namespace

TEST_CASE("a resumed run reproduces the uninterrupted run's losses and weights exactly", "[training][trainer][resume]") {
  const std::string dir_a = sfvo::test::make_temp_dir("resume_a");
  const std::string dir_b = sfvo::test::make_temp_dir("resume_b");
  const TrainingOptions options_a = tiny_options(dir_a);
  TrainingOptions options_b = tiny_options(dir_b);

  torch::manual_seed(11);
  TinyModel model_a;
  TinyStream stream_a(5, 8, 3);
  auto task_a = make_training_task(model_a, stream_a);
  Trainer trainer_a(options_a, "{}");
  const TrainResult full = trainer_a.fit(*task_a);
  REQUIRE(full.status == TrainStatus::kCompleted);
  REQUIRE(full.iterations == 15);

  // Stopped mid-epoch (iteration 7 is batch 2 of epoch 1), then resumed into a fresh model.
  torch::manual_seed(11);
  TinyModel model_b;
  TinyStream stream_b(5, 8, 3);
  stream_b.stop_at_iteration = 7;
  auto task_b = make_training_task(model_b, stream_b);
  const TrainResult stopped = Trainer(options_b, "{}").fit(*task_b);
  REQUIRE(stopped.status == TrainStatus::kInterrupted);
  CHECK(stopped.iterations == 8);

  torch::manual_seed(999);  // whatever the state before, the checkpoint decides
  TinyModel model_c;
  TinyStream stream_c(5, 8, 3);
  auto task_c = make_training_task(model_c, stream_c);
  Trainer trainer_c(options_b, "{}");
  const TrainResult resumed = trainer_c.fit(*task_c, nullptr, stopped.checkpoint);
  REQUIRE(resumed.status == TrainStatus::kCompleted);
  CHECK(resumed.iterations == 15);

  CHECK(totals(trainer_c.history()) == totals(trainer_a.history()));
  const auto a = model_a.module().named_parameters();
  for (const auto& item : model_c.module().named_parameters()) CHECK(torch::equal(item.value(), a[item.key()]));
  // Dropout was active, so the match above needed the restored RNG; the weights did move.
  CHECK(sfvo::test::max_abs_diff(model_a.net->fc1->weight, TinyModel().net->fc1->weight) > 1e-3);
}

TEST_CASE("without the RNG state a resumed run would differ (the resume test can fail)", "[training][trainer][resume]") {
  const std::string dir = sfvo::test::make_temp_dir("resume_rng");
  torch::manual_seed(11);
  TinyModel model_a;
  TinyStream stream_a(5, 8, 3);
  auto task_a = make_training_task(model_a, stream_a);
  Trainer trainer_a(tiny_options(dir + "/a"), "{}");
  trainer_a.fit(*task_a);

  torch::manual_seed(11);
  TinyModel model_b;
  TinyStream stream_b(5, 8, 3);
  stream_b.stop_at_iteration = 7;
  auto task_b = make_training_task(model_b, stream_b);
  const TrainResult stopped = Trainer(tiny_options(dir + "/b"), "{}").fit(*task_b);
  // Weights and optimizer from the checkpoint but a different dropout stream: losses diverge.
  TinyModel model_c;
  load_checkpoint(stopped.checkpoint, model_c.module(), nullptr, false);
  TinyStream stream_c(5, 8, 3);
  stream_c.start_epoch(1, 3);
  model_c.module().train();
  torch::manual_seed(123);
  const double loss = model_c.training_step(*stream_c.next()).total.item<double>();
  CHECK(loss != trainer_a.history()[8].total);
}

TEST_CASE("a non-finite loss skips its step and leaves the weights unchanged", "[training][trainer][nonfinite]") {
  const std::string dir = sfvo::test::make_temp_dir("nonfinite");
  TrainingOptions options = tiny_options(dir);
  options.max_consecutive_nonfinite = 3;
  TinyModel model;
  TinyStream stream(5, 8, 3);
  stream.poison_iterations = {3, 4};
  // The weights as each batch is drawn, i.e. after the previous iteration's step (or skip).
  std::map<int64_t, std::vector<torch::Tensor>> weights_before;
  stream.on_next = [&](int64_t iteration) {
    for (const auto& p : model.module().parameters()) weights_before[iteration].push_back(p.detach().clone());
  };
  auto task = make_training_task(model, stream);
  Trainer trainer(options, "{}");
  std::vector<StepRecord> observed;
  trainer.set_step_observer([&](const StepRecord& record) { observed.push_back(record); });
  const TrainResult result = trainer.fit(*task);
  REQUIRE(result.status == TrainStatus::kCompleted);
  // The observer saw every record, skipped ones included, as the history has them.
  REQUIRE(observed.size() == 15);
  CHECK(observed[3].skipped);
  CHECK(observed[7].total == trainer.history()[7].total);
  // Skipped iterations 3 and 4 changed no weight (no optimizer step, so neither momentum nor weight
  // decay moved them); the steps around them did.
  auto same = [&](int64_t a, int64_t b) {
    for (size_t i = 0; i < weights_before[a].size(); ++i) {
      if (!torch::equal(weights_before[a][i], weights_before[b][i])) return false;
    }
    return true;
  };
  REQUIRE(weights_before.count(6));
  CHECK(same(3, 4));
  CHECK(same(3, 5));
  CHECK_FALSE(same(2, 3));
  CHECK_FALSE(same(5, 6));
  CHECK(result.iterations == 15);
  CHECK(result.steps == 13);
  const auto& h = trainer.history();
  CHECK(h[3].skipped);
  CHECK(h[4].skipped);
  CHECK(h[3].skip_reason == "non-finite loss");
  CHECK(h[3].step == 3);
  CHECK(h[4].step == 3);
  CHECK(!h[5].skipped);
  CHECK(h[5].step == 4);
}

TEST_CASE("K non-finite losses in a row abort with a message naming the limit", "[training][trainer][nonfinite]") {
  const std::string dir = sfvo::test::make_temp_dir("abort");
  TrainingOptions options = tiny_options(dir);
  options.max_consecutive_nonfinite = 3;
  TinyModel model;
  TinyStream stream(5, 8, 3);
  stream.poison_iterations = {2, 3, 4, 5};
  auto task = make_training_task(model, stream);
  const TrainResult result = Trainer(options, "{}").fit(*task);
  CHECK(result.status == TrainStatus::kAborted);
  CHECK(result.iterations == 5);
  CHECK(result.steps == 2);
  CHECK_THAT(result.message, Contains("3 non-finite steps in a row (training.max_consecutive_nonfinite = 3)"));
  CHECK_THAT(result.message, Contains("iteration 4"));
}

TEST_CASE("freezing the backbone by prefix leaves its parameters unchanged", "[training][trainer][freeze]") {
  const std::string dir = sfvo::test::make_temp_dir("freeze");
  TrainingOptions options = tiny_options(dir);
  options.epochs = 1;
  options.freeze = FreezeGroup::kBackbone;
  TinyModel model;
  const torch::Tensor fc1 = model.net->fc1->weight.detach().clone();
  const torch::Tensor fc2 = model.net->fc2->weight.detach().clone();
  TinyStream stream(5, 8, 3);
  auto task = make_training_task(model, stream);
  REQUIRE(Trainer(options, "{}").fit(*task).status == TrainStatus::kCompleted);
  CHECK(torch::equal(model.net->fc1->weight, fc1));
  CHECK(sfvo::test::max_abs_diff(model.net->fc2->weight, fc2) > 1e-4);
}

TEST_CASE("a freeze prefix that matches nothing is an error naming it", "[training][trainer][freeze]") {
  TinyModel model;
  CHECK_THROWS_WITH(freeze_by_prefix(model.module(), {"fc1.", "backbone."}),
                    Contains("freeze prefix \"backbone.\" matches no parameter"));
}

TEST_CASE("SIGINT makes the loop save a checkpoint and return cleanly", "[training][trainer][signal]") {
  const std::string dir = sfvo::test::make_temp_dir("sigint");
  TinyModel model;
  TinyStream stream(5, 8, 3);
  stream.sigint_at_iteration = 4;
  auto task = make_training_task(model, stream);
  struct sigaction before {};
  sigaction(SIGINT, nullptr, &before);
  // The handler tells the user, on stderr, that the stop is on its way: capture fd 2 meanwhile.
  std::string notice;
  TrainResult result;
  {
    const sfvo::test::StderrCapture capture(dir + "/stderr.txt");
    result = Trainer(tiny_options(dir), "{\"x\": 1}").fit(*task);
    notice = capture.text();
  }
  CHECK_THAT(notice, Catch::Matchers::Contains("stop requested: the checkpoint is written after this step"));
  CHECK(result.status == TrainStatus::kInterrupted);
  CHECK(result.iterations == 5);  // the step in progress finished
  REQUIRE(std::filesystem::exists(dir + "/checkpoint.pt"));
  TinyModel back;
  const TrainingProgress progress = load_checkpoint(dir + "/checkpoint.pt", back.module(), nullptr, false);
  CHECK(progress.iteration == 5);
  CHECK(progress.resolved_config == "{\"x\": 1}");
  CHECK(torch::equal(back.net->fc2->weight, model.net->fc2->weight));
  // The handler is gone after fit: the previous SIGINT disposition is back.
  struct sigaction after {};
  sigaction(SIGINT, nullptr, &after);
  CHECK(after.sa_handler == before.sa_handler);
}

namespace {

struct CountingValidator : Validator {
  std::vector<int64_t> epochs;
  bool was_training = true;
  ValidationMetrics validate(torch::nn::Module& module, int64_t epoch, int64_t step) override {
    epochs.push_back(epoch);
    was_training = was_training && module.is_training();
    return {{"ate_m", 0.5 + epoch}, {"rpe_trans_m", 0.01}};
  }
};

// Four epochs, validated after the second and the fourth.
TrainingOptions validating_options(const std::string& dir) {
  TrainingOptions options = tiny_options(dir);
  options.epochs = 4;
  options.validate_every_epochs = 2;
  return options;
}

int validation_lines(const std::string& dir) {
  std::ifstream log(dir + "/train_log.jsonl");
  std::string line;
  int count = 0;
  while (std::getline(log, line)) count += line.find("\"type\":\"validation\"") != std::string::npos;
  return count;
}

}  // namespace

TEST_CASE("the validator runs every validate_every_epochs epochs in eval mode", "[training][trainer][validation]") {
  const std::string dir = sfvo::test::make_temp_dir("validate");
  const TrainingOptions options = validating_options(dir);
  TinyModel model;
  TinyStream stream(2, 8, 3);
  auto task = make_training_task(model, stream);
  CountingValidator validator;
  REQUIRE(Trainer(options, "{}").fit(*task, &validator).status == TrainStatus::kCompleted);
  CHECK(validator.epochs == std::vector<int64_t>{1, 3});
  CHECK(validation_lines(dir) == 2);
  CHECK_FALSE(validator.was_training);
  CHECK(model.module().is_training());
}

namespace {

// A run whose time is up while it validates: the stop arrives inside the first validation.
struct StoppingValidator : CountingValidator {
  ValidationMetrics validate(torch::nn::Module& module, int64_t epoch, int64_t step) override {
    auto metrics = CountingValidator::validate(module, epoch, step);
    if (epochs.size() == 1) request_stop();
    return metrics;
  }
};

}  // namespace

TEST_CASE("a stop during the validation saves at once; the resumed run validates that epoch again",
          "[training][trainer][validation][resume]") {
  const std::string dir = sfvo::test::make_temp_dir("validate_stop");
  const TrainingOptions options = validating_options(dir);
  TinyModel model;
  TinyStream stream(2, 8, 3);
  auto task = make_training_task(model, stream);
  StoppingValidator stopping;
  const TrainResult stopped = Trainer(options, "{}").fit(*task, &stopping);
  REQUIRE(stopped.status == TrainStatus::kInterrupted);
  CHECK_THAT(stopped.message, Contains("in the validation after epoch 1"));
  CHECK(stopped.iterations == 4);  // epochs 0 and 1, 2 batches each, and no batch of epoch 2
  CHECK(stopping.epochs == std::vector<int64_t>{1});
  CHECK(validation_lines(dir) == 0);  // a cut-short validation's metrics are not logged

  TinyModel model_b;
  TinyStream stream_b(2, 8, 3);
  auto task_b = make_training_task(model_b, stream_b);
  CountingValidator counting;
  const TrainResult resumed = Trainer(options, "{}").fit(*task_b, &counting, stopped.checkpoint);
  REQUIRE(resumed.status == TrainStatus::kCompleted);
  CHECK(resumed.iterations == 8);
  CHECK(counting.epochs == std::vector<int64_t>{1, 3});
  CHECK(validation_lines(dir) == 2);
}

TEST_CASE("mixed precision on the CPU is rejected naming the option", "[training][trainer]") {
  TrainingOptions options = tiny_options(sfvo::test::make_temp_dir("amp"));
  options.mixed_precision = MixedPrecision::kBf16;
  CHECK_THROWS_WITH(Trainer(options, "{}"), Contains("training.mixed_precision = \"bf16\" needs a CUDA device"));
}

TEST_CASE("the learning rate warms up linearly then follows its schedule", "[training][schedule]") {
  SchedulerOptions cosine;
  cosine.type = SchedulerType::kCosine;
  cosine.warmup_steps = 10;
  cosine.min_lr = 1e-5;
  const LrSchedule schedule(1e-4, cosine, 110);
  CHECK(schedule.at(0) == Approx(1e-5));
  CHECK(schedule.at(9) == Approx(1e-4));
  CHECK(schedule.at(10) == Approx(1e-4));
  CHECK(schedule.at(4) == Approx(5e-5));  // the warm-up's middle: linear, not a jump
  CHECK(schedule.at(60) == Approx(0.5 * (1e-4 + 1e-5)));
  // A quarter into the decay the cosine is at min + (lr - min)(1 + cos(pi/4))/2 = 8.682e-5, where a
  // linear decay would be at 7.75e-5.
  CHECK(schedule.at(35) == Approx(1e-5 + 4.5e-5 * (1.0 + std::sqrt(0.5))).epsilon(1e-9));
  CHECK(schedule.at(35) == Approx(8.682e-5).epsilon(1e-4));
  CHECK(schedule.at(110) == Approx(1e-5));
  SchedulerOptions step;
  step.type = SchedulerType::kStep;
  step.step_size_steps = 100;
  step.gamma = 0.1;
  const LrSchedule stepped(1.0, step, 1000);
  CHECK(stepped.at(99) == Approx(1.0));
  CHECK(stepped.at(100) == Approx(0.1));
  CHECK(stepped.at(250) == Approx(0.01));
}

TEST_CASE("a checkpoint is written every checkpoint_every_steps optimizer steps", "[training][trainer][checkpoint]") {
  const std::string dir = sfvo::test::make_temp_dir("every");
  TrainingOptions options = tiny_options(dir);
  options.epochs = 1;
  options.checkpoint_every_steps = 2;
  // Before each batch, the stream notes the step of the checkpoint on disk (-1: none yet).
  struct Watching : TinyStream {
    using TinyStream::TinyStream;
    std::string path;
    std::vector<int64_t> seen;
    std::optional<sfvo::test::TinyBatch> next() override {
      TinyModel probe;
      seen.push_back(std::filesystem::exists(path) ? load_checkpoint(path, probe.module(), nullptr, false).step : -1);
      return TinyStream::next();
    }
  } stream(5, 8, 3);
  stream.path = dir + "/checkpoint.pt";
  TinyModel model;
  auto task = make_training_task(model, static_cast<TinyStream&>(stream));
  REQUIRE(Trainer(options, "{}").fit(*task).status == TrainStatus::kCompleted);
  CHECK(stream.seen == std::vector<int64_t>{-1, -1, 2, 2, 4});
  TinyModel back;
  CHECK(load_checkpoint(stream.path, back.module(), nullptr, false).step == 5);
}

TEST_CASE("init.from = sfvo starts from a checkpoint's weights", "[training][trainer][init]") {
  const std::string dir = sfvo::test::make_temp_dir("init");
  torch::manual_seed(21);
  TinyModel source;
  save_checkpoint(dir + "/source.pt", source.module(), nullptr, {});
  TrainingOptions options = tiny_options(dir + "/run");
  options.epochs = 1;
  options.lr = 1e-12;  // the run barely moves the weights: they must be the source's
  options.scheduler.type = SchedulerType::kConstant;
  options.init.from = InitFrom::kSfvo;
  options.init.checkpoint = dir + "/source.pt";
  torch::manual_seed(22);
  TinyModel model;
  REQUIRE(sfvo::test::max_abs_diff(model.net->fc1->weight, source.net->fc1->weight) > 1e-2);
  TinyStream stream(2, 8, 3);
  auto task = make_training_task(model, stream);
  REQUIRE(Trainer(options, "{}").fit(*task).status == TrainStatus::kCompleted);
  CHECK(sfvo::test::max_abs_diff(model.net->fc1->weight, source.net->fc1->weight) < 1e-6);
}

TEST_CASE("a resume with other ranks or another seed is refused naming the key", "[training][trainer][resume]") {
  const std::string dir = sfvo::test::make_temp_dir("ranks");
  TinyModel model;
  TrainingProgress progress;
  progress.world_size = 2;
  torch::optim::AdamW optimizer(model.module().parameters(), torch::optim::AdamWOptions(1e-3));
  save_checkpoint(dir + "/c.pt", model.module(), &optimizer, progress);
  TinyStream stream(2, 8, 3);
  auto task = make_training_task(model, stream);
  CHECK_THROWS_WITH(Trainer(tiny_options(dir), "{}").fit(*task, nullptr, dir + "/c.pt"),
                    Contains("meta/world_size: expected 1"));
  progress.world_size = 1;
  progress.data_seed = 6;
  save_checkpoint(dir + "/d.pt", model.module(), &optimizer, progress);
  CHECK_THROWS_WITH(Trainer(tiny_options(dir), "{}").fit(*task, nullptr, dir + "/d.pt"),
                    Contains("meta/data_seed: expected 5 (training.seed"));
}

TEST_CASE("a CUDA device that is not there is an error naming the option", "[training][trainer]") {
  if (sfvo::compat::cuda_available()) return;
  TrainingOptions options = tiny_options(sfvo::test::make_temp_dir("nocuda"));
  options.device = "cuda:0";
  CHECK_THROWS_WITH(Trainer(options, "{}"), Contains("training.device = \"cuda:0\": expected a visible CUDA device"));
}

TEST_CASE("bf16 and fp16 mixed precision train the tiny task on CUDA", "[training][trainer][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  for (const MixedPrecision precision : {MixedPrecision::kBf16, MixedPrecision::kFp16}) {
    const std::string dir = sfvo::test::make_temp_dir("amp");
    TrainingOptions options = tiny_options(dir);
    options.device = "cuda";
    options.epochs = 4;
    options.mixed_precision = precision;
    options.scheduler.type = SchedulerType::kConstant;
    torch::manual_seed(5);
    TinyModel model(0.0);
    TinyStream stream(10, 32, 3);
    struct OnDevice : TinyStream {
      using TinyStream::TinyStream;
      std::optional<sfvo::test::TinyBatch> next() override {
        auto batch = TinyStream::next();
        if (batch) batch->x = batch->x.cuda(), batch->y = batch->y.cuda();
        return batch;
      }
    } device_stream(10, 32, 3);
    auto task = make_training_task(model, static_cast<TinyStream&>(device_stream));
    Trainer trainer(options, "{}");
    const TrainResult result = trainer.fit(*task);
    INFO(to_string(precision));
    REQUIRE(result.status == TrainStatus::kCompleted);
    const auto& h = trainer.history();
    CHECK(std::isfinite(h.back().total));
    CHECK(h.back().total < 0.5 * h.front().total);
  }
}
