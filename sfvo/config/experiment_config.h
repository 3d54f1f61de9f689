#pragma once

#include <functional>
#include <string>
#include <vector>

#include "sfvo/config/json_object.h"
#include "sfvo/dataset/data_options.h"
#include "sfvo/model/sfvo_network.h"
#include "sfvo/model/sfvo_objective.h"
#include "sfvo/solver/pnp_options.h"
#include "sfvo/training/training_options.h"

namespace sfvo::config {

/// The whole experiment: one options struct per module, each a top-level JSON section.
/// Adding a module: a field here, its codec (sections.h) and one line in config_sections().
struct ExperimentConfig {
  training::TrainingOptions training;
  model::SfvoNetworkOptions model;
  PnpOptions solver;
  model::ObjectiveOptions loss;
  dataset::DataOptions data;
};

/// One top-level section: how to read it strictly, write it whole, and validate it (the validator
/// throws std::invalid_argument with "; "-joined "section.key = value violates rule" problems).
struct ConfigSection {
  std::string name;
  std::function<void(JsonObject&, ExperimentConfig&)> read;
  std::function<Json(const ExperimentConfig&)> write;
  std::function<void(const ExperimentConfig&)> validate;
};

/// The registered sections, in the order they are written.
const std::vector<ConfigSection>& config_sections();

/// Reads a config document strictly: unknown sections or keys, and values of the wrong type, throw
/// InputError naming `source` and the JSON path; missing keys keep their defaults. Does not validate.
ExperimentConfig parse_experiment_config(const Json& document, const std::string& source);

/// The resolved config: every section and key, defaults filled in.
Json to_json(const ExperimentConfig& config);

/// Throws InputError("<source>: training.lr = -1 violates > 0; solver.iterations = 0 violates > 0")
/// listing every problem of every section at once.
void validate(const ExperimentConfig& config, const std::string& source);

/// Reads `path` (JSON), applies `overrides` ("dotted.key=value", see apply_override), and validates.
/// Throws InputError naming the file (with the line of a JSON syntax error) or the override.
ExperimentConfig load_experiment_config(const std::string& path, const std::vector<std::string>& overrides = {});

/// Sets one key of a resolved config from "dotted.path=value". The value is parsed as the type the
/// key already has (integer, number, boolean, string; objects and arrays as JSON text).
/// Throws InputError naming the override for an unknown path or a value of the wrong type.
void apply_override(Json& resolved, const std::string& assignment);

/// Writes the resolved config as indented JSON, atomically. Throws InputError naming the path.
void write_resolved_config(const std::string& path, const ExperimentConfig& config);

}  // namespace sfvo::config
