#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "sfvo/checkpoint/load_into.h"
#include "sfvo/checkpoint/state_dict.h"
#include "sfvo/core/error.h"
#include "tests/support.h"

namespace {

std::string fixture_checkpoint() { return sfvo::test::shared_path("fixtures/unimatch/flow/checkpoint.pth"); }

using sfvo::test::read_file;

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

struct TinyNet : torch::nn::Module {
  TinyNet() {
    fc = register_module("fc", torch::nn::Linear(3, 2));
    norm = register_module("norm", torch::nn::BatchNorm1d(2));
  }
  torch::nn::Linear fc{nullptr};
  torch::nn::BatchNorm1d norm{nullptr};
};

}  // namespace

TEST_CASE("an official torch.save checkpoint loads with its keys, shapes and metadata", "[checkpoint]") {
  const auto state = sfvo::checkpoint::load_state_dict(fixture_checkpoint());
  CHECK(state.format == "torch.save");
  CHECK(state.entries.size() == 123);
  CHECK(state.entries.front().first == "backbone.conv1.weight");
  CHECK(state.entries.front().second.sizes() == torch::IntArrayRef({64, 3, 7, 7}));
  CHECK(state.metadata.at("step") == "1007");
  CHECK(state.metadata.at("epoch") == "3");
  const auto* bias = state.find("upsampler.2.bias");
  REQUIRE(bias != nullptr);
  CHECK(bias->sizes() == torch::IntArrayRef({576}));
  CHECK(std::isfinite(bias->abs().sum().item<double>()));
}

TEST_CASE("every truncation of the official checkpoint is an InputError", "[checkpoint][robustness]") {
  const auto bytes = read_file(fixture_checkpoint());
  const auto dir = sfvo::test::make_temp_dir("sfvo_truncated");
  const std::vector<size_t> lengths = {0, 3, 4, 100, 30000, bytes.size() / 2, bytes.size() - 23, bytes.size() - 1};
  for (size_t n : lengths) {
    CAPTURE(n);
    const auto path = dir + "/truncated.pth";
    write_file(path, bytes.substr(0, n));
    CHECK_THROWS_AS(sfvo::checkpoint::load_state_dict(path), sfvo::InputError);
  }
}

TEST_CASE("bit flips in the official checkpoint load or raise InputError, never crash", "[checkpoint][robustness]") {
  const auto bytes = read_file(fixture_checkpoint());
  // Without the fixture the offsets below would divide by zero: fail by name instead of crashing.
  REQUIRE_FALSE(bytes.empty());
  const auto dir = sfvo::test::make_temp_dir("sfvo_flipped");
  std::mt19937_64 rng(42);
  // The pickle and zip directory are where structure lives: flip there more often than in weights.
  const size_t pickle_start = bytes.find("data.pkl") + 8;
  int errors = 0;
  for (int trial = 0; trial < 40; ++trial) {
    std::string mutated = bytes;
    for (int k = 0; k < 4; ++k) {
      const size_t region = trial % 3;
      size_t at = region == 0 ? pickle_start + rng() % 24000
                 : region == 1 ? bytes.size() - 1 - rng() % 12000
                               : rng() % bytes.size();
      mutated[at] = static_cast<char>(mutated[at] ^ (1 << (rng() % 8)));
    }
    const auto path = dir + "/flipped.pth";
    write_file(path, mutated);
    try {
      sfvo::checkpoint::load_state_dict(path);
    } catch (const sfvo::InputError& error) {
      CHECK_THAT(error.what(), Catch::Contains(path));
      ++errors;
    }
  }
  CHECK(errors > 20);  // CRC checks and the strict reader catch most corruption
}

TEST_CASE("a file that is not a checkpoint is an InputError naming it", "[checkpoint]") {
  const auto dir = sfvo::test::make_temp_dir("sfvo_notckpt");
  write_file(dir + "/text.pth", "hello, world\n");
  CHECK_THROWS_WITH(sfvo::checkpoint::load_state_dict(dir + "/text.pth"), Catch::Contains("text.pth") && Catch::Contains("not a zip"));
  write_file(dir + "/legacy.pth", std::string("\x80\x02\x8a\x0a", 4));
  CHECK_THROWS_WITH(sfvo::checkpoint::load_state_dict(dir + "/legacy.pth"), Catch::Contains("legacy"));
  CHECK_THROWS_WITH(sfvo::checkpoint::load_state_dict(dir + "/absent.pth"), Catch::Contains("absent.pth"));
}

TEST_CASE("an SFVO checkpoint round-trips tensors and metadata through the same entry point", "[checkpoint]") {
  torch::manual_seed(3);
  auto net = std::make_shared<TinyNet>();
  auto state = sfvo::checkpoint::state_dict_of(*net);
  state.metadata["task"] = "flow";
  const auto path = sfvo::test::make_temp_dir("sfvo_ckpt") + "/ours.pt";
  sfvo::checkpoint::save_state_dict(path, state);

  const auto loaded = sfvo::checkpoint::load_state_dict(path);
  CHECK(loaded.format == "sfvo");
  CHECK(loaded.metadata.at("task") == "flow");
  REQUIRE(loaded.entries.size() == state.entries.size());
  for (const auto& [name, tensor] : state.entries) {
    const auto* found = loaded.find(name);
    REQUIRE(found != nullptr);
    CHECK(torch::equal(*found, tensor));
  }
  auto other = std::make_shared<TinyNet>();
  const auto report = sfvo::checkpoint::load_into(*other, loaded, path);
  CHECK(report.complete());
  CHECK(torch::equal(other->fc->weight, net->fc->weight));
}

TEST_CASE("strict loading names the missing, unexpected and mis-shaped keys", "[checkpoint]") {
  auto net = std::make_shared<TinyNet>();
  auto state = sfvo::checkpoint::state_dict_of(*net);
  state.entries.erase(state.entries.begin());  // fc.weight missing
  state.entries.emplace_back("extra.weight", torch::zeros({1}));
  for (auto& entry : state.entries)
    if (entry.first == "fc.bias") entry.second = torch::zeros({5});
  try {
    sfvo::checkpoint::load_into(*net, state, "model.pth");
    FAIL("a mismatching state dict loaded strictly");
  } catch (const sfvo::InputError& error) {
    const std::string what = error.what();
    CHECK_THAT(what, Catch::Contains("model.pth") && Catch::Contains("missing (fc.weight)") &&
                         Catch::Contains("unexpected (extra.weight)") && Catch::Contains("fc.bias: expected [2]"));
  }
  const auto report = sfvo::checkpoint::load_into(*net, state, "model.pth", /*strict=*/false);
  CHECK(report.missing == std::vector<std::string>{"fc.weight"});
  CHECK(report.unexpected == std::vector<std::string>{"extra.weight"});
  CHECK(report.mismatched.size() == 1);
}

TEST_CASE("loading refuses a weight with NaN or inf, strict or not, and copies nothing", "[checkpoint]") {
  torch::manual_seed(4);
  auto net = std::make_shared<TinyNet>();
  auto state = sfvo::checkpoint::state_dict_of(*net);
  for (auto& entry : state.entries) {
    if (entry.first == "fc.bias") {
      entry.second = entry.second.clone();
      entry.second[1] = -std::numeric_limits<float>::infinity();
    }
  }
  auto other = std::make_shared<TinyNet>();
  const auto before = other->fc->weight.clone();
  for (bool strict : {true, false}) {
    CHECK_THROWS_WITH(sfvo::checkpoint::load_into(*other, state, "model.pth", strict),
                      Catch::Equals("model.pth: fc.bias: expected finite values, got 1 of 2 NaN or inf"));
  }
  CHECK(torch::equal(other->fc->weight, before));
}

TEST_CASE("a checkpoint held in memory loads like the file, and a truncated one names its source", "[checkpoint]") {
  const auto bytes = read_file(fixture_checkpoint());
  const auto state = sfvo::checkpoint::load_state_dict_from_memory(bytes, "download.pth");
  const auto reference = sfvo::checkpoint::load_state_dict(fixture_checkpoint());
  REQUIRE(state.entries.size() == reference.entries.size());
  CHECK(torch::equal(state.entries.back().second, reference.entries.back().second));
  CHECK_THROWS_WITH(sfvo::checkpoint::load_state_dict_from_memory(bytes.substr(0, bytes.size() / 3), "download.pth"),
                    Catch::Contains("download.pth"));
}
