// libFuzzer target for the readers of the text files a user hands over: trajectories (KITTI, TUM,
// EuRoC), KITTI calib.txt / poses / times.txt, EuRoC sensor.yaml / data.csv / ground truth, the
// rectified_camera.yaml of synthetic EuRoC dense ground truth, a rig JSON file, PFM depth, the
// experiment config, a --set override and the training log of a resumed run. The first byte picks
// the reader; the rest is the file. Any input must parse or raise sfvo::InputError; anything else
// is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_input_file.h"
#include "sfvo/config/experiment_config.h"
#include "sfvo/core/error.h"
#include "sfvo/dataset/euroc.h"
#include "sfvo/dataset/ground_truth.h"
#include "sfvo/dataset/gt_codecs.h"
#include "sfvo/dataset/kitti.h"
#include "sfvo/dataset/rig.h"
#include "sfvo/eval/trajectory_io.h"
#include "sfvo/training/training_log.h"

namespace {

std::string write_input(const std::string& name, const uint8_t* data, size_t size) {
  return sfvo::fuzz::write_input_file(name, std::string(reinterpret_cast<const char*>(data), size));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const int reader = data[0] % 16;
  ++data;
  --size;
  using sfvo::eval::TrajectoryFormat;
  try {
    switch (reader) {
      case 0: sfvo::eval::read_trajectory(write_input("poses.txt", data, size), TrajectoryFormat::kKitti); break;
      case 1: sfvo::eval::read_trajectory(write_input("traj.tum", data, size), TrajectoryFormat::kTum); break;
      case 2: sfvo::eval::read_trajectory(write_input("data.csv", data, size), TrajectoryFormat::kEuroc); break;
      case 3: sfvo::dataset::read_kitti_calibration(write_input("calib.txt", data, size)).stereo(sfvo::dataset::KittiCamera::kGray); break;
      case 4: sfvo::dataset::read_kitti_poses(write_input("00.txt", data, size)); break;
      case 5: sfvo::dataset::read_kitti_times(write_input("times.txt", data, size)); break;
      case 6: sfvo::dataset::read_euroc_sensor_yaml(write_input("sensor.yaml", data, size)); break;
      case 7: sfvo::dataset::read_euroc_image_list(write_input("images.csv", data, size)); break;
      case 8: sfvo::dataset::read_euroc_ground_truth(write_input("gt.csv", data, size)); break;
      case 9: sfvo::dataset::read_tum_trajectory(write_input("gt.tum", data, size)); break;
      case 10: sfvo::dataset::read_depth(write_input("depth.pfm", data, size)); break;
      case 11: sfvo::dataset::RigSequence(write_input("rig.json", data, size)); break;
      case 12: sfvo::config::load_experiment_config(write_input("config.json", data, size)); break;
      case 13: {  // a --set override on the default config, as sfvo_train applies it
        auto resolved = sfvo::config::to_json(sfvo::config::ExperimentConfig{});
        sfvo::config::apply_override(resolved, std::string(reinterpret_cast<const char*>(data), size));
        sfvo::config::validate(sfvo::config::parse_experiment_config(resolved, "--set"), "--set");
        break;
      }
      case 14: {  // a resumed run's train_log.jsonl, whose kept lines are parsed back
        const auto path = write_input("train_log.jsonl", data, size);
        sfvo::training::TrainingLog(path, 1 << 20);
        break;
      }
      case 15: sfvo::dataset::read_dense_ground_truth_camera(write_input("rectified_camera.yaml", data, size)); break;
    }
  } catch (const sfvo::InputError&) {
  }
  return 0;
}
