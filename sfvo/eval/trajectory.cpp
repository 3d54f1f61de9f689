#include "sfvo/eval/trajectory.h"

#include "sfvo/core/error.h"

namespace sfvo::eval {

TrajectoryFormat parse_trajectory_format(const std::string& name, const std::string& what) {
  if (name == "kitti") return TrajectoryFormat::kKitti;
  if (name == "tum") return TrajectoryFormat::kTum;
  if (name == "euroc") return TrajectoryFormat::kEuroc;
  throw InputError(what + ": expected one of kitti, tum, euroc, got '" + name + "'");
}

std::string to_string(TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::kKitti: return "kitti";
    case TrajectoryFormat::kTum: return "tum";
    case TrajectoryFormat::kEuroc: return "euroc";
  }
  return "unknown";
}

}  // namespace sfvo::eval
