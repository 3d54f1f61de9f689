#include "sfvo/dataset/open_sequence.h"

#include "sfvo/core/error.h"
#include "sfvo/dataset/euroc.h"
#include "sfvo/dataset/kitti.h"
#include "sfvo/dataset/rig.h"

#include <filesystem>

namespace sfvo::dataset {

std::unique_ptr<StereoSequence> open_sequence(const std::string& kind, const std::string& root,
                                              const std::string& sequence, const std::string& rig_path) {
  if (kind == "kitti" || kind == "kitti-gray" || kind == "kitti-color") {
    if (sequence.empty()) throw InputError("--sequence: expected a KITTI sequence such as 00, got none");
    KittiCamera camera = kind == "kitti-color" ? KittiCamera::kColor : KittiCamera::kGray;
    if (kind == "kitti" && !std::filesystem::is_directory(std::filesystem::path(root) / "sequences" / sequence / "image_0")) {
      camera = KittiCamera::kColor;
    }
    return std::make_unique<KittiSequence>(root, sequence, camera);
  }
  if (kind == "euroc") {
    if (sequence.empty()) throw InputError("--sequence: expected a EuRoC sequence such as MH_01_easy, got none");
    return std::make_unique<EurocSequence>(root, sequence);
  }
  if (kind == "rig") {
    if (rig_path.empty()) throw InputError("--rig: expected a rig JSON file for --dataset rig, got none");
    return std::make_unique<RigSequence>(rig_path, root, sequence);
  }
  throw InputError("--dataset: expected one of kitti, kitti-gray, kitti-color, euroc, rig, got '" + kind + "'");
}

}  // namespace sfvo::dataset
