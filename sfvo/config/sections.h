#pragma once

#include "sfvo/config/json_object.h"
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

}  // namespace sfvo::config
