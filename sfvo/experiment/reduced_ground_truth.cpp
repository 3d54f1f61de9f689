#include "sfvo/experiment/reduced_ground_truth.h"

#include "sfvo/core/error.h"
#include "sfvo/loss/flow_supervision.h"
#include "sfvo/model/sfvo_network.h"

namespace sfvo::experiment {
namespace {

void require(const torch::Tensor& field, const char* name) {
  if (!field.defined()) {
    throw InputError(std::string("reduced ground truth: the batch has no ") + name +
                     " (a sequence with dense ground truth, loaded with load_dense_ground_truth, is expected)");
  }
}

// The four fields at 1/factor, each with where it is defined.
struct ReducedFields {
  loss::ReducedField disparity, disparity_next, flow_fw, flow_bw;
};

ReducedFields reduce(const dataset::StereoPairBatch& pair, const dataset::StereoPairBatch& next, int64_t factor) {
  require(pair.disparity, "disparity");
  require(pair.flow_fw, "forward flow");
  require(pair.flow_bw, "backward flow");
  require(next.disparity, "disparity of frame t+1");
  return {loss::reduce_field(pair.disparity, pair.disparity_valid, factor),
          loss::reduce_field(next.disparity, next.disparity_valid, factor),
          loss::reduce_field(pair.flow_fw, pair.flow_fw_valid, factor),
          loss::reduce_field(pair.flow_bw, pair.flow_bw_valid, factor)};
}

// A network field kept as it is: defined at every pixel (the geometry's own checks still apply).
loss::ReducedField as_given(const torch::Tensor& values) {
  return {values, torch::ones({values.size(0), 1, values.size(2), values.size(3)}, values.options().dtype(torch::kBool))};
}

DenseCorrespondences correspondences_of(const ReducedFields& f, const torch::Tensor& intrinsics,
                                        const torch::Tensor& baseline_m, double min_disparity) {
  const auto dtype = f.flow_fw.values.scalar_type();
  auto dense = dense_correspondences(f.disparity.values.to(dtype), f.disparity_next.values.to(dtype), f.flow_fw.values,
                                     f.flow_bw.values.to(dtype), intrinsics.to(dtype), baseline_m.to(dtype),
                                     min_disparity);
  dense.forward.valid = dense.forward.valid & f.disparity.valid.flatten(1) & f.flow_fw.valid.flatten(1);
  dense.backward.valid = dense.backward.valid & f.disparity_next.valid.flatten(1) & f.flow_bw.valid.flatten(1);
  return dense;
}

}  // namespace

DenseCorrespondences reduced_ground_truth_correspondences(const dataset::StereoPairBatch& pair,
                                                          const dataset::StereoPairBatch& next, int64_t factor,
                                                          double min_disparity) {
  return correspondences_of(reduce(pair, next, factor), model::eighth_intrinsics(pair.intrinsics, factor),
                            pair.baseline_m, min_disparity);
}

OracleFields parse_oracle_fields(const std::string& name) {
  if (name == "both") return OracleFields::kBoth;
  if (name == "flow") return OracleFields::kFlow;
  if (name == "disparity") return OracleFields::kDisparity;
  throw InputError("oracle: expected both, flow or disparity, got \"" + name + "\"");
}

DenseCorrespondences oracle_correspondences(const model::SfvoOutput& network, const dataset::StereoPairBatch& pair,
                                            const dataset::StereoPairBatch& next, OracleFields fields,
                                            double min_disparity) {
  const int64_t factor = pair.left.size(2) / network.disparity_t.size(2);
  ReducedFields f = reduce(pair, next, factor);
  if (fields == OracleFields::kFlow) {
    f.disparity = as_given(network.disparity_t);
    f.disparity_next = as_given(network.disparity_t1);
  }
  if (fields == OracleFields::kDisparity) {
    f.flow_fw = as_given(network.flow_forward);
    f.flow_bw = as_given(network.flow_backward);
  }
  return correspondences_of(f, network.intrinsics, pair.baseline_m, min_disparity);
}

}  // namespace sfvo::experiment
