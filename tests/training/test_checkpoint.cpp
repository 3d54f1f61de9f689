#include <catch2/catch.hpp>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <limits>

#include "sfvo/checkpoint/state_dict.h"
#include "sfvo/core/error.h"
#include "sfvo/training/checkpoint.h"
#include "tests/support.h"
#include "tests/training/tiny_task.h"

using namespace sfvo::training;
using sfvo::test::TinyNet;
using Catch::Matchers::Contains;
using Catch::Matchers::Equals;
using Catch::Matchers::StartsWith;

namespace {

// A module whose fc2 has a different shape, or an extra parameter, than TinyNet.
struct OtherNetImpl : torch::nn::Module {
  OtherNetImpl(int64_t out, bool extra) {
    register_module("fc1", torch::nn::Linear(4, 16));
    register_module("drop", torch::nn::Dropout(0.1));
    register_module("fc2", torch::nn::Linear(16, out));
    register_buffer("calls", torch::zeros({1}, torch::kLong));
    if (extra) register_parameter("extra", torch::zeros({3}));
  }
};
TORCH_MODULE(OtherNet);

torch::optim::AdamW stepped_optimizer(TinyNet& net) {
  torch::optim::AdamW optimizer(net->parameters(), torch::optim::AdamWOptions(1e-2));
  for (int i = 0; i < 3; ++i) {
    optimizer.zero_grad();
    net->forward(torch::randn({8, 4})).pow(2).mean().backward();
    optimizer.step();
  }
  return optimizer;
}

}  // namespace

TEST_CASE("a checkpoint restores parameters, buffers, optimizer state, progress and the RNG", "[training][checkpoint]") {
  torch::manual_seed(1);
  TinyNet net;
  auto optimizer = stepped_optimizer(net);
  net->named_buffers()["calls"].fill_(7);
  TrainingProgress progress;
  progress.step = 3;
  progress.epoch = 1;
  progress.batch_in_epoch = 2;
  progress.iteration = 4;
  progress.log_lines = 5;
  progress.loss_scale = 512;
  progress.resolved_config = R"({"training":{}})";
  const std::string path = sfvo::test::make_temp_dir("ckpt") + "/checkpoint.pt";
  save_checkpoint(path, *net, &optimizer, progress);
  const torch::Tensor next_random = torch::rand({5});

  torch::manual_seed(2);
  TinyNet other;
  auto other_optimizer = stepped_optimizer(other);
  const TrainingProgress loaded = load_checkpoint(path, *other, &other_optimizer);
  CHECK(torch::equal(torch::rand({5}), next_random));
  CHECK(loaded.step == 3);
  CHECK(loaded.epoch == 1);
  CHECK(loaded.batch_in_epoch == 2);
  CHECK(loaded.iteration == 4);
  CHECK(loaded.log_lines == 5);
  CHECK(loaded.loss_scale == 512);
  CHECK(loaded.resolved_config == progress.resolved_config);
  auto a = net->named_parameters(), b = other->named_parameters();
  for (const auto& item : a) CHECK(torch::equal(item.value(), b[item.key()]));
  CHECK(other->named_buffers()["calls"].item<int64_t>() == 7);
  // The optimizer continues identically: one more step from the same gradient gives the same weights.
  for (auto* pair : {&optimizer, &other_optimizer}) {
    pair->zero_grad();
  }
  torch::manual_seed(9);
  const torch::Tensor x = torch::randn({8, 4});
  net->eval();
  other->eval();
  net->forward(x).pow(2).mean().backward();
  other->forward(x).pow(2).mean().backward();
  optimizer.step();
  other_optimizer.step();
  for (const auto& item : a) CHECK(torch::equal(item.value(), b[item.key()]));
}

TEST_CASE("loading names a missing parameter", "[training][checkpoint]") {
  TinyNet net;
  const std::string path = sfvo::test::make_temp_dir("ckpt") + "/c.pt";
  save_checkpoint(path, *net, nullptr, {});
  OtherNet other(1, true);
  CHECK_THROWS_WITH(load_checkpoint(path, *other, nullptr), Equals(path + ": model/extra: missing from the checkpoint"));
}

TEST_CASE("loading names a mis-shaped parameter with both shapes and changes nothing", "[training][checkpoint]") {
  TinyNet net;
  const std::string path = sfvo::test::make_temp_dir("ckpt") + "/c.pt";
  save_checkpoint(path, *net, nullptr, {});
  OtherNet other(2, false);
  const torch::Tensor before = other->named_parameters()["fc1.weight"].clone();
  CHECK_THROWS_WITH(load_checkpoint(path, *other, nullptr),
                    Equals(path + ": model/fc2.weight: expected [2, 16] Float, got [1, 16] Float"));
  CHECK(torch::equal(other->named_parameters()["fc1.weight"], before));
}

TEST_CASE("loading refuses NaN or inf weights and optimizer moments by name and changes nothing",
          "[training][checkpoint]") {
  torch::manual_seed(3);
  TinyNet damaged;
  auto optimizer = stepped_optimizer(damaged);
  {
    torch::NoGradGuard no_grad;
    damaged->named_parameters()["fc2.bias"][0] = std::numeric_limits<float>::infinity();
  }
  const std::string dir = sfvo::test::make_temp_dir("ckpt_nonfinite");
  save_checkpoint(dir + "/weights.pt", *damaged, &optimizer, {});
  TinyNet net;
  const torch::Tensor before = net->named_parameters()["fc1.weight"].clone();
  CHECK_THROWS_WITH(load_checkpoint(dir + "/weights.pt", *net, nullptr),
                    StartsWith(dir + "/weights.pt: model/fc2.bias: expected finite values, got 1 of "));
  CHECK_THROWS_WITH(load_checkpoint_weights(dir + "/weights.pt", *net), Contains("model/fc2.bias: expected finite"));
  CHECK(torch::equal(net->named_parameters()["fc1.weight"], before));
  // One NaN in each parameter's second moment: the first parameter in module order is named.
  TinyNet clean;
  auto clean_optimizer = stepped_optimizer(clean);
  for (auto& entry : clean_optimizer.state()) {
    auto& state = static_cast<torch::optim::AdamWParamState&>(*entry.second);
    state.exp_avg_sq().view(-1)[0] = std::numeric_limits<float>::quiet_NaN();
  }
  save_checkpoint(dir + "/moments.pt", *clean, &clean_optimizer, {});
  TinyNet resumed;
  auto resumed_optimizer = stepped_optimizer(resumed);
  CHECK_NOTHROW(load_checkpoint(dir + "/moments.pt", *resumed, nullptr));  // weights alone are finite
  CHECK_THROWS_WITH(load_checkpoint(dir + "/moments.pt", *resumed, &resumed_optimizer),
                    Contains("optimizer/fc1.weight/exp_avg_sq: expected finite values, got 1 of 64"));
}

TEST_CASE("loading names a checkpoint tensor the module does not have", "[training][checkpoint]") {
  OtherNet bigger(1, true);
  const std::string path = sfvo::test::make_temp_dir("ckpt") + "/c.pt";
  save_checkpoint(path, *bigger, nullptr, {});
  TinyNet net;
  CHECK_THROWS_WITH(load_checkpoint(path, *net, nullptr), Contains("model/extra: expected no such tensor"));
}

TEST_CASE("loading a file that is not a checkpoint names the file", "[training][checkpoint]") {
  const std::string path = sfvo::test::make_temp_dir("ckpt") + "/garbage.pt";
  std::ofstream(path) << "not a zip archive";
  TinyNet net;
  CHECK_THROWS_AS(load_checkpoint(path, *net, nullptr), sfvo::InputError);
  CHECK_THROWS_WITH(load_checkpoint(path, *net, nullptr), StartsWith(path + ": cannot read as a torch archive"));
  CHECK_THROWS_WITH(load_checkpoint(path + ".missing", *net, nullptr), StartsWith(path + ".missing: "));
}

TEST_CASE("a checkpoint write that fails half way leaves the previous checkpoint intact", "[training][checkpoint]") {
  const std::string dir = sfvo::test::make_temp_dir("ckpt");
  const std::string path = dir + "/checkpoint.pt";
  torch::manual_seed(3);
  TinyNet first;
  TrainingProgress progress;
  progress.step = progress.iteration = 1;
  save_checkpoint(path, *first, nullptr, progress);
  const auto size_before = std::filesystem::file_size(path);

  // The child writes a second checkpoint under a file size limit below its size: the write fails as
  // on a full disk (EFBIG instead of SIGXFSZ, which is ignored).
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    std::signal(SIGXFSZ, SIG_IGN);
    struct rlimit limit {};
    limit.rlim_cur = limit.rlim_max = 1024;
    ::setrlimit(RLIMIT_FSIZE, &limit);
    TinyNet second;
    progress.step = progress.iteration = 2;
    try {
      save_checkpoint(path, *second, nullptr, progress);
    } catch (const sfvo::InputError&) {
      ::_exit(3);
    } catch (...) {
      ::_exit(4);
    }
    ::_exit(0);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 3);  // the failure was reported as an InputError
  CHECK(std::filesystem::file_size(path) == size_before);
  TinyNet back;
  CHECK(load_checkpoint(path, *back, nullptr, false).step == 1);
  CHECK(torch::equal(back->fc1->weight, first->fc1->weight));
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) files += entry.is_regular_file();
  CHECK(files == 1);  // no temporary left behind
}

TEST_CASE("a checkpoint's entries can be read without its module, under the documented keys", "[training][checkpoint]") {
  TinyNet net;
  torch::optim::AdamW optimizer = stepped_optimizer(net);
  TrainingProgress progress;
  progress.step = progress.iteration = 3;
  progress.resolved_config = "{\"training\": {}}";
  const std::string path = sfvo::test::make_temp_dir("ckpt") + "/c.pt";
  save_checkpoint(path, *net, &optimizer, progress);
  const CheckpointContents contents = read_checkpoint(path);
  CHECK(contents.strings.at("meta/format") == "sfvo-checkpoint");
  CHECK(contents.strings.at("config/resolved") == progress.resolved_config);
  CHECK(contents.strings.at("optimizer/type") == "adamw");
  CHECK(contents.integers.at("meta/version") == 1);
  CHECK(contents.integers.at("meta/step") == 3);
  CHECK(contents.integers.at("optimizer/fc1.weight/step") == 3);
  CHECK(contents.floats.at("meta/loss_scale") == 1.0);
  CHECK(torch::equal(contents.tensors.at("model/fc1.weight"), net->fc1->weight));
  CHECK(contents.tensors.at("model/calls").scalar_type() == torch::kLong);
  CHECK(contents.tensors.at("optimizer/fc2.bias/exp_avg_sq").sizes() == net->fc2->bias.sizes());
  CHECK(contents.tensors.count("rng/torch_cpu") == 1);
  size_t model_entries = 0;
  for (const auto& entry : contents.tensors) model_entries += entry.first.rfind("model/", 0) == 0;
  CHECK(model_entries == 5);  // 4 parameters and 1 buffer
}

TEST_CASE("the checkpoint importer reads a training checkpoint's weights by their module names", "[training][checkpoint]") {
  torch::manual_seed(5);
  TinyNet net;
  auto optimizer = stepped_optimizer(net);
  TrainingProgress progress;
  progress.step = 3;
  const std::string path = sfvo::test::make_temp_dir("ckpt_import") + "/run.ckpt";
  save_checkpoint(path, *net, &optimizer, progress);
  const auto state = sfvo::checkpoint::load_state_dict(path);
  CHECK(state.format == "sfvo-checkpoint");
  CHECK(state.metadata.at("meta/step") == "3");
  size_t parameters = 0;
  for (const auto& item : net->named_parameters()) {
    const torch::Tensor* stored = state.find(item.key());
    REQUIRE(stored != nullptr);
    CHECK(torch::equal(*stored, item.value()));
    ++parameters;
  }
  CHECK(parameters > 0);
}

TEST_CASE("a prefix-limited init loads only the selected parameters, under a head of another shape",
          "[training][checkpoint]") {
  torch::manual_seed(3);
  TinyNet net;
  const std::string path = sfvo::test::make_temp_dir("ckpt") + "/c.pt";
  save_checkpoint(path, *net, nullptr, {});
  OtherNet other(2, true);  // fc2 of another shape, an extra parameter: a full load refuses both
  CHECK_THROWS(load_checkpoint_weights(path, *other));
  const torch::Tensor fc2_before = other->named_parameters()["fc2.weight"].clone();
  load_checkpoint_weights(path, *other, {"fc1."});
  CHECK(torch::equal(other->named_parameters()["fc1.weight"], net->named_parameters()["fc1.weight"]));
  CHECK(torch::equal(other->named_parameters()["fc1.bias"], net->named_parameters()["fc1.bias"]));
  CHECK(torch::equal(other->named_parameters()["fc2.weight"], fc2_before));
  CHECK_THROWS_WITH(load_checkpoint_weights(path, *other, {"head."}),
                    Contains("init prefix \"head.\"") && Contains("got none"));
  // A selected parameter of another shape is still refused.
  CHECK_THROWS_WITH(load_checkpoint_weights(path, *other, {"fc2."}), Contains("model/fc2.weight: expected [2, 16]"));
}

TEST_CASE("weights load from contents already read, with the same checks and the file named", "[training][checkpoint]") {
  torch::manual_seed(4);
  TinyNet net;
  const std::string path = sfvo::test::make_temp_dir("ckpt") + "/c.pt";
  save_checkpoint(path, *net, nullptr, {});
  const auto contents = read_checkpoint(path);
  torch::manual_seed(5);
  TinyNet fresh;
  REQUIRE_FALSE(torch::equal(fresh->named_parameters()["fc1.weight"], net->named_parameters()["fc1.weight"]));
  load_checkpoint_weights(contents, path, *fresh);
  for (const auto& item : net->named_parameters()) CHECK(torch::equal(fresh->named_parameters()[item.key()], item.value()));
  OtherNet other(2, true);
  CHECK_THROWS_WITH(load_checkpoint_weights(contents, path, *other), Contains("c.pt") && Contains("missing from the checkpoint"));
  auto partial = contents;
  partial.tensors.erase("model/fc1.bias");
  CHECK_THROWS_WITH(load_checkpoint_weights(partial, path, *fresh), Contains("c.pt") && Contains("model/fc1.bias"));
}
