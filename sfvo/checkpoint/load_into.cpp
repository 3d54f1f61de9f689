#include "sfvo/checkpoint/load_into.h"

#include <set>
#include <sstream>

#include "sfvo/core/error.h"
#include "sfvo/core/finite_check.h"

namespace sfvo::checkpoint {
namespace {

std::string describe(const torch::Tensor& t) {
  std::ostringstream s;
  s << t.sizes() << " " << c10::toString(t.scalar_type());
  return s.str();
}

void list(std::ostringstream& out, const char* what, const std::vector<std::string>& names, bool& first) {
  if (names.empty()) return;
  out << (first ? "" : "; ") << names.size() << " " << what << " (";
  for (size_t i = 0; i < names.size() && i < 8; ++i) out << (i ? ", " : "") << names[i];
  if (names.size() > 8) out << ", ...";
  out << ")";
  first = false;
}

}  // namespace

std::string LoadReport::summary() const {
  std::ostringstream out;
  bool first = true;
  list(out, "missing", missing, first);
  list(out, "unexpected", unexpected, first);
  list(out, "mis-shaped", mismatched, first);
  if (first) out << loaded.size() << " tensors loaded";
  return out.str();
}

LoadReport load_into(torch::nn::Module& module, const StateDict& state, const std::string& source, bool strict) {
  std::vector<std::pair<std::string, torch::Tensor>> targets;
  std::set<std::string> parameters;
  for (const auto& item : module.named_parameters()) {
    targets.emplace_back(item.key(), item.value());
    parameters.insert(item.key());
  }
  for (const auto& item : module.named_buffers()) targets.emplace_back(item.key(), item.value());

  LoadReport report;
  std::set<std::string> known;
  std::vector<std::pair<torch::Tensor, const torch::Tensor*>> copies;
  for (const auto& [name, target] : targets) {
    known.insert(name);
    const torch::Tensor* found = state.find(name);
    if (!found) {
      report.missing.push_back(name);
      continue;
    }
    const bool same_kind = found->is_floating_point() == target.is_floating_point() &&
                           (target.is_floating_point() || found->scalar_type() == target.scalar_type());
    if (found->sizes() != target.sizes() || !same_kind) {
      report.mismatched.push_back(name + ": expected " + describe(target) + ", got " + describe(*found));
      continue;
    }
    // Buffers may hold -inf by design (masks); parameters never do.
    if (parameters.count(name)) require_finite(source, name, *found);
    copies.emplace_back(target, found);
    report.loaded.push_back(name);
  }
  for (const auto& entry : state.entries)
    if (!known.count(entry.first)) report.unexpected.push_back(entry.first);

  if (strict && !report.complete()) throw_input_error(source, "expected the checkpoint's keys to match the model, got " + report.summary());
  torch::NoGradGuard no_grad;
  for (auto& [target, found] : copies) target.copy_(*found);
  return report;
}

}  // namespace sfvo::checkpoint
