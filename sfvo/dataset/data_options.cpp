#include "sfvo/dataset/data_options.h"

#include <stdexcept>

#include "sfvo/dataset/open_sequence.h"

namespace sfvo::dataset {

void DataOptions::validate() const {
  std::string problems;
  auto rule = [&](bool ok, const std::string& what) {
    if (!ok) problems += (problems.empty() ? "" : "; ") + what;
  };
  auto check_sets = [&](const std::vector<SequenceSet>& sets, const std::string& name) {
    for (size_t i = 0; i < sets.size(); ++i) {
      const std::string at = "data." + name + "[" + std::to_string(i) + "]";
      const auto& s = sets[i];
      rule(s.dataset == "kitti" || s.dataset == "kitti-gray" || s.dataset == "kitti-color" || s.dataset == "euroc" ||
               s.dataset == "rig",
           at + ".dataset = \"" + s.dataset + "\" violates one of kitti, kitti-gray, kitti-color, euroc, rig");
      rule(!s.sequences.empty(), at + ".sequences = [] violates non-empty");
      rule(s.dataset != "rig" || !s.rig.empty(), at + ".rig = \"\" violates set for dataset rig");
      rule(s.dataset == "rig" || !s.root.empty(), at + ".root = \"\" violates set");
      rule(s.synthetic_frames >= 2,
           at + ".synthetic_frames = " + std::to_string(s.synthetic_frames) + " violates >= 2");
      rule(s.synthetic_texture_variants >= 0 && s.synthetic_texture_variants <= 16,
           at + ".synthetic_texture_variants = " + std::to_string(s.synthetic_texture_variants) + " violates 0 <= x <= 16");
    }
  };
  check_sets(train, "train");
  check_sets(validation, "validation");
  try {
    samples.validate("data.samples.");
  } catch (const std::invalid_argument& e) {
    rule(false, e.what());
  }
  rule(validation_max_frames >= 0 && validation_max_frames != 1,
       "data.validation_max_frames = " + std::to_string(validation_max_frames) + " violates 0 or >= 2");
  rule(prefetch_batches >= 1, "data.prefetch_batches = " + std::to_string(prefetch_batches) + " violates >= 1");
  if (!problems.empty()) throw std::invalid_argument(problems);
}

std::vector<std::shared_ptr<const StereoSequence>> open_sequence_sets(const std::vector<SequenceSet>& sets) {
  std::vector<std::shared_ptr<const StereoSequence>> out;
  for (const auto& set : sets) {
    for (const auto& name : set.sequences) out.push_back(open_sequence(set.dataset, set.root, name, set.rig));
  }
  return out;
}

}  // namespace sfvo::dataset
