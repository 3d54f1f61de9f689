#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "sfvo/dataset/samples.h"
#include "sfvo/dataset/stereo_sequence.h"
#include "sfvo/model/sfvo_network.h"
#include "sfvo/pipeline/network_correspondences.h"
#include "sfvo/pipeline/odometry.h"
#include "sfvo/training/trainable_model.h"

namespace sfvo::experiment {

/// An in-process network for the odometry (its own solve is skipped: the odometry runs its own,
/// warm-started from the previous frame).
std::shared_ptr<pipeline::CorrespondenceNetwork> in_process_network(model::SfvoNetwork network);

struct OdometryValidatorOptions {
  /// Frames of each sequence to run, the first included (0: all).
  size_t max_frames = 0;
  pipeline::NetworkCorrespondencesOptions correspondences;
  pipeline::OdometryOptions odometry;
  /// How the pairs of the correspondence check are cut (the training samples' size, no
  /// augmentation); unset: no check.
  std::optional<dataset::SampleOptions> correspondence_samples;
};

/// The per-epoch validation of paper §IV: the network's odometry over held-out sequences (from
/// frame 0, warm-started frame to frame) against their ground truth. Metrics per sequence
/// "<name>/ate_m" (SE(3)-aligned ATE RMSE), "<name>/rpe_trans_m", "<name>/rpe_rot_deg" (RMSE of the
/// frame-to-frame RPE), then their means "ate_m", "rpe_trans_m", "rpe_rot_deg". Ranks split the
/// sequences; metrics are those of this rank's share (rank 0's are logged).
///
/// With `correspondence_samples`, a sequence with dense ground truth (sfvo_synth data) also gets
/// the end-point error at 1/8 of its first pairs (as many as the odometry runs) and a zero field's:
/// "<name>/epe/<field>" and "<name>/epe_zero/<field>" for stereo_t, flow_fwd and flow_bwd, and
/// their means "epe/<field>", "epe_zero/<field>". A flow that fits the training sequences and
/// nothing else shows there during the run, while the odometry of a good disparity can still look
/// fine (session 32).
class OdometryValidator final : public training::Validator {
 public:
  /// Sequences without ground truth for any frame are skipped with no metric.
  OdometryValidator(model::SfvoNetwork network, std::vector<std::shared_ptr<const dataset::StereoSequence>> sequences,
                    OdometryValidatorOptions options, int rank = 0, int world_size = 1);
  training::ValidationMetrics validate(torch::nn::Module& module, int64_t epoch, int64_t step) override;

 private:
  model::SfvoNetwork network_;
  std::vector<std::shared_ptr<const dataset::StereoSequence>> sequences_;
  OdometryValidatorOptions options_;
};

}  // namespace sfvo::experiment
