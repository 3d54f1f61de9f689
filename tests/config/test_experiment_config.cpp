#include <catch2/catch.hpp>

#include <fstream>

#include "sfvo/config/experiment_config.h"
#include "sfvo/core/error.h"
#include "tests/support.h"

using namespace sfvo::config;
using Catch::Matchers::Contains;
using Catch::Matchers::Equals;
using Catch::Matchers::StartsWith;

namespace {

std::string write_config(const std::string& text) {
  const std::string path = sfvo::test::make_temp_dir("config") + "/x.json";
  std::ofstream(path) << text;
  return path;
}

}  // namespace

TEST_CASE("an empty config resolves to every default", "[config][experiment]") {
  const ExperimentConfig config = parse_experiment_config(Json::parse("{}"), "e.json");
  CHECK(config.training.lr == 1e-4);
  CHECK(config.solver.iterations == 20);
  const Json resolved = to_json(config);
  CHECK(resolved["training"]["scheduler"]["type"] == "constant");
  CHECK(resolved["solver"]["mode"] == "decoupled");
  CHECK(resolved["loss"]["reference_form"] == "weight");  // the paper's
}

TEST_CASE("loss.reference_form reads, writes back and names its choices", "[config][experiment]") {
  const ExperimentConfig config = load_experiment_config(write_config("{}"), {"loss.reference_form=log_weight"});
  CHECK(config.loss.terms.confidence.reference_form == sfvo::loss::ReferenceForm::kLogWeight);
  CHECK(to_json(config)["loss"]["reference_form"] == "log_weight");
  CHECK(parse_experiment_config(to_json(config), "r.json").loss.terms.confidence.reference_form ==
        sfvo::loss::ReferenceForm::kLogWeight);
  CHECK_THROWS_WITH(load_experiment_config(write_config(R"({"loss": {"reference_form": "logit"}})")),
                    Contains("loss.reference_form") && Contains("logit") && Contains("log_weight"));
}

TEST_CASE("loss.translation_weight and rotation_weight read and write back, the paper's 1 by default",
          "[config][experiment]") {
  const ExperimentConfig paper = load_experiment_config(write_config("{}"));
  CHECK(paper.loss.terms.translation_weight == 1.0);
  CHECK(paper.loss.terms.rotation_weight == 1.0);
  const ExperimentConfig config = load_experiment_config(write_config("{}"), {"loss.rotation_weight=20"});
  CHECK(config.loss.terms.rotation_weight == 20.0);
  const auto again = parse_experiment_config(to_json(config), "r.json");
  CHECK(again.loss.terms.rotation_weight == 20.0);
  CHECK(again.loss.terms.translation_weight == 1.0);
}

TEST_CASE("data sets' synthetic_frames, _texture_variants and _textures read, write back and are validated", "[config][experiment]") {
  const auto config = parse_experiment_config(
      Json::parse(R"({"data": {"train": [{"dataset": "euroc", "root": "r", "sequences": ["SYNTH_00"],)"
                  R"( "synthetic_frames": 24, "synthetic_textures": "photos/wide"},)"
                  R"( {"dataset": "euroc", "root": "r", "sequences": ["SYNTH_01"]}]}})"),
      "e.json");
  REQUIRE(config.data.train.size() == 2);
  CHECK(config.data.train[0].synthetic_frames == 24);
  CHECK(config.data.train[1].synthetic_frames == 120);  // every run before session 33 rendered 120
  CHECK(to_json(config)["data"]["train"][0]["synthetic_frames"] == 24);
  CHECK(config.data.train[0].synthetic_texture_variants == 0);
  CHECK(to_json(config)["data"]["train"][0]["synthetic_texture_variants"] == 0);
  CHECK(config.data.train[0].synthetic_textures == "photos/wide");
  CHECK(config.data.train[1].synthetic_textures.empty());  // the render script's default folder
  CHECK(to_json(config)["data"]["train"][0]["synthetic_textures"] == "photos/wide");
  const std::string path = write_config(
      R"({"data": {"train": [{"dataset": "euroc", "root": "r", "sequences": ["SYNTH_00"], "synthetic_frames": 1}]}})");
  CHECK_THROWS_WITH(load_experiment_config(path), Contains("data.train[0].synthetic_frames = 1 violates >= 2"));
  const std::string variants = write_config(
      R"({"data": {"train": [{"dataset": "euroc", "root": "r", "sequences": ["SYNTH_00"], "synthetic_texture_variants": 17}]}})");
  CHECK_THROWS_WITH(load_experiment_config(variants),
                    Contains("data.train[0].synthetic_texture_variants = 17 violates 0 <= x <= 16"));
}

TEST_CASE("an unknown top-level section is named with the registered sections", "[config][experiment]") {
  CHECK_THROWS_WITH(parse_experiment_config(Json::parse(R"({"trainig": {}})"), "c.json"),
                    Equals("c.json: trainig: unknown key; allowed keys: training, model, solver, loss, data"));
}

TEST_CASE("an unknown nested key is named by its full path", "[config][experiment]") {
  CHECK_THROWS_WITH(parse_experiment_config(Json::parse(R"({"training": {"scheduler": {"kind": "cosine"}}})"), "c.json"),
                    StartsWith("c.json: training.scheduler.kind: unknown key; allowed keys in training.scheduler: type,"));
}

TEST_CASE("the resolved config reads back to the same resolved config", "[config][experiment]") {
  ExperimentConfig config;
  config.training.lr = 3e-4;
  config.training.mixed_precision = sfvo::training::MixedPrecision::kBf16;
  config.training.tf32 = false;  // not the default, so a key that is not read back shows
  config.training.scheduler.type = sfvo::training::SchedulerType::kCosine;
  config.training.init.from = sfvo::training::InitFrom::kSfvo;
  config.training.init.checkpoint = "runs/a/checkpoint.pt";
  config.solver.mode = sfvo::PnpMode::kCoupled;
  const std::string path = sfvo::test::make_temp_dir("config") + "/resolved.json";
  write_resolved_config(path, config);
  const ExperimentConfig back = load_experiment_config(path);
  CHECK(to_json(back) == to_json(config));
  CHECK(back.training.mixed_precision == sfvo::training::MixedPrecision::kBf16);
  CHECK_FALSE(back.training.tf32);
  CHECK(back.solver.mode == sfvo::PnpMode::kCoupled);
}

TEST_CASE("validation reports every problem of every section at once", "[config][experiment]") {
  const std::string path = write_config(R"({"training": {"lr": -1, "epochs": 0}, "solver": {"iterations": 0}})");
  CHECK_THROWS_WITH(load_experiment_config(path),
                    Equals(path + ": training.epochs = 0 violates > 0; training.lr = -1 violates > 0; "
                                  "training.scheduler.min_lr = 0 violates 0 <= x <= lr; solver.iterations = 0 violates > 0"));
}

TEST_CASE("validation names nested keys as the config spells them, with their values", "[config][experiment]") {
  const std::string path = write_config(
      R"({"data": {"samples": {"stride": 0, "brightness": 1.5}}, "model": {"flow": {"feature_channels": 6}},)"
      R"( "solver": {"relative_damping": 1.5}, "loss": {"weight_epsilon": 0, "rotation_weight": -2}})");
  try {
    load_experiment_config(path);
    FAIL("expected a validation error");
  } catch (const std::exception& e) {
    const std::string message = e.what();
    INFO(message);
    CHECK_THAT(message, Contains("data.samples.stride = 0 violates >= 1"));
    CHECK_THAT(message, Contains("data.samples.brightness = 1.5 violates"));
    CHECK_THAT(message, Contains("model.flow.feature_channels = 6 violates > 0 and divisible by 4"));
    CHECK_THAT(message, Contains("solver.relative_damping = 1.5 violates 0 <= x < 1"));
    CHECK_THAT(message, Contains("loss.weight_epsilon = 0 violates > 0"));
    CHECK_THAT(message, Contains("loss.rotation_weight = -2 violates >= 0 and finite"));
    CHECK_THAT(message, !Contains("SampleOptions") && !Contains("UniMatchOptions") && !Contains("000000"));
  }
}

TEST_CASE("an init source without its path is a validation problem", "[config][experiment]") {
  const std::string path = write_config(R"({"training": {"init": {"from": "unimatch", "unimatch_flow": "f.pth"}}})");
  CHECK_THROWS_WITH(load_experiment_config(path),
                    Contains("training.init.unimatch_stereo = \"\" violates non-empty when init.from = \"unimatch\""));
}

TEST_CASE("a JSON syntax error names the file and the line", "[config][experiment]") {
  const std::string path = write_config("{\n  \"training\": {\n    \"lr\": 1e-4,,\n  }\n}\n");
  CHECK_THROWS_WITH(load_experiment_config(path), StartsWith(path + ":3: invalid JSON"));
}

TEST_CASE("a number beyond double's range names the file or the override", "[config][experiment]") {
  // nlohmann reports it as out_of_range, not parse_error (found by fuzz/fuzz_text_inputs.cpp).
  const std::string path = write_config("{\n  \"training\": {\"lr\": 1e999}\n}\n");
  CHECK_THROWS_WITH(load_experiment_config(path), StartsWith(path + ": invalid JSON") && Contains("number overflow"));
  CHECK_THROWS_WITH(load_experiment_config(write_config("{}"), {"training.lr=1e999"}),
                    Equals("--set training.lr=1e999: training.lr: expected number, got \"1e999\""));
}

TEST_CASE("a --set override takes the type of the key it replaces", "[config][experiment][override]") {
  const std::string path = write_config(R"({"training": {"epochs": 3}})");
  const ExperimentConfig config = load_experiment_config(
      path, {"training.lr=3e-4", "training.epochs=7", "training.scheduler.type=cosine", "solver.record_history=true",
             "training.grad_clip_norm=2"});
  CHECK(config.training.lr == Approx(3e-4));
  CHECK(config.training.epochs == 7);
  CHECK(config.training.scheduler.type == sfvo::training::SchedulerType::kCosine);
  CHECK(config.solver.record_history);
  CHECK(config.training.grad_clip_norm == 2.0);
}

TEST_CASE("a --set of a key missing from the file overrides its default", "[config][experiment][override]") {
  const std::string path = write_config("{}");
  CHECK(load_experiment_config(path, {"solver.iterations=5"}).solver.iterations == 5);
}

TEST_CASE("a --set of an unknown path names it with the allowed keys", "[config][experiment][override]") {
  const std::string path = write_config("{}");
  CHECK_THROWS_WITH(load_experiment_config(path, {"training.lrr=1"}),
                    StartsWith("--set training.lrr=1: training.lrr: unknown key; allowed keys in training: epochs, batch_size, lr,"));
  CHECK_THROWS_WITH(load_experiment_config(path, {"training.lr.x=1"}), Contains("training.lr.x: unknown key"));
}

TEST_CASE("a --set with a value of the wrong type names the key and the expected type", "[config][experiment][override]") {
  const std::string path = write_config("{}");
  CHECK_THROWS_WITH(load_experiment_config(path, {"training.epochs=x"}),
                    Equals("--set training.epochs=x: training.epochs: expected number, got \"x\""));
  CHECK_THROWS_WITH(load_experiment_config(path, {"training.epochs=2.5"}),
                    Equals("--set training.epochs=2.5: training.epochs: expected an integer, got 2.5"));
  CHECK_THROWS_WITH(load_experiment_config(path, {"solver.record_history=1"}),
                    Equals("--set solver.record_history=1: solver.record_history: expected true or false, got 1"));
  CHECK_THROWS_WITH(load_experiment_config(path, {"training.lr"}), Contains("expected key=value"));
}

TEST_CASE("an overridden value is validated like one from the file", "[config][experiment][override]") {
  const std::string path = write_config("{}");
  CHECK_THROWS_WITH(load_experiment_config(path, {"training.batch_size=0"}),
                    Equals(path + ": training.batch_size = 0 violates > 0"));
  CHECK_THROWS_WITH(load_experiment_config(path, {"training.freeze=everything"}),
                    Contains("training.freeze: expected \"none\" | \"backbone\" | \"head\", got \"everything\""));
}
