// The configs in configs/ are what users start from: each must load as sfvo_train would load it.
#include <catch2/catch.hpp>

#include <filesystem>
#include <set>

#include "sfvo/config/experiment_config.h"

namespace fs = std::filesystem;

TEST_CASE("every shipped config loads strictly, validates, and fits the network it builds", "[config][shipped]") {
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(SFVO_CONFIG_DIR)) {
    if (entry.path().extension() == ".json") names.insert(entry.path().string());
  }
  // kitti, euroc, finetune_rig and the synthetic family: a lost file would shrink the set silently.
  REQUIRE(names.size() >= 12);
  for (const auto& path : names) {
    CAPTURE(path);
    sfvo::config::ExperimentConfig config;
    REQUIRE_NOTHROW(config = sfvo::config::load_experiment_config(path));
    // The checks sfvo_train makes beyond the sections' own (train_experiment).
    CHECK_FALSE(config.data.train.empty());
    CHECK(config.data.samples.factor % config.model.size_divisor() == 0);
    const int64_t divisor = config.model.size_divisor();
    CHECK(config.data.samples.width % divisor == 0);
    CHECK(config.data.samples.height % divisor == 0);
    // Relative data and checkpoint paths, so that a config works from any checkout.
    for (const auto& set : config.data.train) CHECK_FALSE(fs::path(set.root).is_absolute());
    CHECK_FALSE(fs::path(config.training.init.checkpoint).is_absolute());
    // Its resolved form reads back to itself (what sfvo_train writes as config.json).
    const auto resolved = sfvo::config::to_json(config);
    CHECK(sfvo::config::to_json(sfvo::config::parse_experiment_config(resolved, path)) == resolved);
  }
}
