#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "sfvo/dataset/samples.h"
#include "sfvo/experiment/reduced_ground_truth.h"
#include "sfvo/model/sfvo_network.h"

namespace sfvo::experiment {

/// The median pose error over the pairs after each solver iteration 1..K.
struct ConvergenceCurve {
  std::vector<double> rotation_deg, translation_m;
};

/// The PnP error of a network against the number of solver iterations (the paper's iteration
/// figure): from the identity, and warm-started from the previous pair's identity-started motion as
/// the odometry runs it (the first pair has no warm start).
struct ConvergenceStudy {
  std::string sequence;
  size_t pairs = 0;
  int iterations = 0;
  PnpMode mode = PnpMode::kDecoupled;
  ConvergenceCurve from_identity, warm_started;
};

/// The first iteration (1-based) from which `errors` stay within 5 % (or 1e-4 absolute) of the last
/// value; `errors.size()` when only the last one does. Throws std::invalid_argument when empty.
int settles_at(const std::vector<double>& errors);

/// Runs `network` on the first `count` pairs of `pairs` (0: all usable) and solves each pair with
/// its own solver at K = `iterations`, recording every iterate. With `oracle`, the network's
/// flow, disparity or both are replaced by the reduced ground truth (sfvo_synth data; a pair then
/// needs the next one, so the last pair is not usable). Throws InputError naming `sequence_name`
/// when fewer than 2 pairs are usable or `iterations` is outside 1..1000.
ConvergenceStudy study_convergence(model::SfvoNetwork network, const dataset::StereoPairDataset& pairs, size_t count,
                                   int iterations, std::optional<OracleFields> oracle, const std::string& sequence_name);

}  // namespace sfvo::experiment
