#include "sfvo/experiment/confidence_collapse_watch.h"

#include "sfvo/core/number_text.h"

namespace sfvo::experiment {
namespace {

bool ends_with(const std::string& text, const std::string& tail) {
  return text.size() >= tail.size() && text.compare(text.size() - tail.size(), tail.size(), tail) == 0;
}

bool is_reference_term(const std::string& name) {
  return name.rfind("conf/", 0) == 0 && (ends_with(name, "/ref_t") || ends_with(name, "/ref_r"));
}

std::string what_collapsed(const std::string& name) {
  const std::string direction = name.find("/fwd/") != std::string::npos ? "forward" : "backward";
  const std::string kind = name.back() == 't' ? "translation" : "rotation";
  return "the " + direction + " " + kind + " weights";
}

}  // namespace

// A margin of 0 turns the reference terms off; a threshold of 0 then turns the watch off.
ConfidenceCollapseWatch::ConfidenceCollapseWatch(double margin, int64_t patience_steps)
    : threshold_(margin > 0.0 ? margin * (1.0 - 1e-3) : 0.0), patience_(patience_steps < 1 ? 1 : patience_steps) {}

std::vector<std::string> ConfidenceCollapseWatch::observe(const training::StepRecord& record) {
  std::vector<std::string> warnings;
  if (threshold_ <= 0.0 || record.skipped) return warnings;
  for (const auto& [name, value] : record.terms) {
    if (!is_reference_term(name)) continue;
    Run& run = runs_[name];
    if (!(value >= threshold_)) {
      run.length = 0;
      continue;
    }
    if (run.length++ == 0) run.since_step = record.step;
    if (run.length >= patience_ && !run.warned) {
      run.warned = true;
      warnings.push_back(what_collapsed(name) + " have collapsed to about 0: " + name + " = " + number_text(value) +
                         ", its maximum (loss.reference_margin), for " + std::to_string(run.length) +
                         " steps since step " + std::to_string(run.since_step) +
                         "; in this project's runs weights that got there stayed near 0 (docs/training.md, \"Reading a run's log\"). "
                         "Checkpoints from before step " + std::to_string(run.since_step) + " are the ones to go on from");
    }
  }
  return warnings;
}

}  // namespace sfvo::experiment
