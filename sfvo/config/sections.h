#pragma once

#include "sfvo/config/json_object.h"
#include "sfvo/dataset/data_options.h"
#include "sfvo/model/sfvo_network.h"
#include "sfvo/model/sfvo_objective.h"
#include "sfvo/solver/pnp_options.h"
#include "sfvo/training/training_options.h"

namespace sfvo::config {

// The JSON codec of each module's options: `read_section` takes every field strictly (missing keys
// keep the struct's defaults), `write_section` writes every field. A new section of the experiment
// config adds one overload pair here (or in its own header) and one line in experiment_config.cpp.

void read_section(JsonObject& in, training::TrainingOptions& out);
Json write_section(const training::TrainingOptions& options);

void read_section(JsonObject& in, PnpOptions& out);
Json write_section(const PnpOptions& options);

void read_section(JsonObject& in, model::SfvoNetworkOptions& out);
Json write_section(const model::SfvoNetworkOptions& options);

void read_section(JsonObject& in, model::ObjectiveOptions& out);
Json write_section(const model::ObjectiveOptions& options);

void read_section(JsonObject& in, dataset::DataOptions& out);
Json write_section(const dataset::DataOptions& options);

}  // namespace sfvo::config
