#pragma once

#include <memory>
#include <string>
#include <vector>

#include "sfvo/dataset/samples.h"
#include "sfvo/dataset/stereo_sequence.h"

namespace sfvo::dataset {

/// Sequences of one dataset on disk, opened as open_sequence(dataset, root, sequence, rig) does.
struct SequenceSet {
  std::string dataset = "kitti";  ///< kitti | kitti-gray | kitti-color | euroc | rig
  std::string root;
  std::vector<std::string> sequences;
  std::string rig;                ///< the rig JSON for dataset "rig"
  /// Frames per sequence when tools/render_training_data.sh renders the set with sfvo_synth; kept
  /// in the config so that a run's config.json says what its data was (sfvo_train reads only the
  /// files). Many short sequences show more scenes than a few long ones for the same rendering time.
  int synthetic_frames = 120;
  /// Likewise, sfvo_synth's --texture-variants: seeded variants of each photograph (0: none).
  int synthetic_texture_variants = 0;
  /// Likewise, sfvo_synth's --textures: the folder of photographs the set's surfaces come from
  /// ("": the render script's SFVO_TEXTURES, by default ../shared/textures).
  std::string synthetic_textures{};
};

/// The data of an experiment (config section `data`): what trains, what validates, and how the
/// training samples are cut.
struct DataOptions {
  std::vector<SequenceSet> train;
  /// Held-out sequences for the per-epoch odometry validation (ATE, RPE); may be empty.
  std::vector<SequenceSet> validation;
  SampleOptions samples;
  /// Validation runs at most this many frames of each sequence (0: all).
  int validation_max_frames = 0;
  /// Batches the loader prepares ahead.
  int prefetch_batches = 4;

  /// Throws std::invalid_argument naming every field ("data.<key> = <value> violates <rule>").
  void validate() const;
};

/// Opens every sequence of the sets. Throws InputError naming the file of a sequence that is
/// missing or malformed.
std::vector<std::shared_ptr<const StereoSequence>> open_sequence_sets(const std::vector<SequenceSet>& sets);

}  // namespace sfvo::dataset
