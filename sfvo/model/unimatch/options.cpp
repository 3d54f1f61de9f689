#include "sfvo/model/unimatch/options.h"

#include <sstream>
#include <vector>

#include "sfvo/core/error.h"

namespace sfvo::unimatch {

std::string to_string(Task task) { return task == Task::kFlow ? "flow" : "stereo"; }

Task task_from_string(const std::string& name) {
  if (name == "flow") return Task::kFlow;
  if (name == "stereo") return Task::kStereo;
  throw InputError("expected task 'flow' or 'stereo', got '" + name + "'");
}

void UniMatchOptions::validate(const std::string& key_prefix) const {
  std::vector<std::string> problems;
  auto rule = [&](bool ok, const char* field, int64_t value, const char* what) {
    if (!ok) problems.push_back(key_prefix + field + " = " + std::to_string(value) + " violates " + what);
  };
  rule(feature_channels > 0 && feature_channels % 4 == 0, "feature_channels", feature_channels,
       "> 0 and divisible by 4 (sine position encoding)");
  rule(num_transformer_layers >= 1, "num_transformer_layers", num_transformer_layers, ">= 1");
  rule(ffn_dim_expansion >= 1, "ffn_dim_expansion", ffn_dim_expansion, ">= 1");
  // The official code implements single-head attention only (multi-head raises there too).
  rule(num_head == 1, "num_head", num_head, "== 1");
  rule(attn_splits >= 1, "attn_splits", attn_splits, ">= 1");
  // The scale-1 encoder has three stride-2 stages plus the stride-2 stem: 1/8, fixed.
  rule(upsample_factor == 8, "upsample_factor", upsample_factor, "== 8 (scale-1 encoder stride)");
  if (problems.empty()) return;
  std::ostringstream message;
  for (size_t i = 0; i < problems.size(); ++i) message << (i ? "; " : "") << problems[i];
  throw InputError(message.str());
}

}  // namespace sfvo::unimatch
