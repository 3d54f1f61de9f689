#pragma once

#include <torch/torch.h>

#include "sfvo/dataset/samples.h"
#include "sfvo/geometry/dense_correspondences.h"
#include "sfvo/model/sfvo_network.h"

namespace sfvo::experiment {

/// The dense correspondences the network would build if its 1/f disparity and flow were the ground
/// truth the end-point-error terms teach (loss::reduce_field of the sample's fields), with the camera
/// reduced as the network reduces it. A pixel is valid where the geometry and every reduced field
/// are. What it is for: telling whether a pose error comes from the correspondences or from the
/// confidence weights and the solver (sfvo_convergence --oracle), and checking that the 1/8 targets
/// carry the sample's motion (a test).
/// `pair`: a batch of one or more pairs with dense ground truth; `next`: the batch of the following
/// pairs, whose left disparity is frame t+1's (its flow is not used). Throws InputError naming the
/// missing field when the batches lack dense ground truth.
DenseCorrespondences reduced_ground_truth_correspondences(const dataset::StereoPairBatch& pair,
                                                          const dataset::StereoPairBatch& next, int64_t factor,
                                                          double min_disparity);

/// Which of the network's fields an oracle replaces by the reduced ground truth.
enum class OracleFields { kBoth, kFlow, kDisparity };

/// "both", "flow" or "disparity"; throws InputError naming the value otherwise.
OracleFields parse_oracle_fields(const std::string& name);

/// The network's correspondences with its flow, its disparity or both replaced by the reduced
/// ground truth of `pair` and `next` (as above), at the network's grid: which field a pose error
/// comes from. Valid where the geometry and every ground-truth field used are.
DenseCorrespondences oracle_correspondences(const model::SfvoOutput& network, const dataset::StereoPairBatch& pair,
                                            const dataset::StereoPairBatch& next, OracleFields fields,
                                            double min_disparity);

}  // namespace sfvo::experiment
