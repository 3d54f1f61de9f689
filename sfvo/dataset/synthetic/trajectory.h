#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

namespace sfvo::dataset::synthetic {

/// A smooth camera trajectory, deterministic from its seed.
/// Frames: world y down (the ground is y = 0 for streets), camera x right, y down, z forward.
class Trajectory {
 public:
  virtual ~Trajectory() = default;
  /// Pose of the reference camera (cam0) at time t in seconds: maps cam0 points into the world.
  virtual Eigen::Isometry3d T_w_c0(double time_s) const = 0;
};

/// Car-like motion (KITTI): planar driving at a smoothly varying speed and heading, camera 1.65 m
/// above the ground, with the small pitch and roll of a suspension.
class CarTrajectory : public Trajectory {
 public:
  /// `duration_s` bounds the precomputed path; later times extrapolate along the final heading.
  CarTrajectory(uint64_t seed, double duration_s);
  Eigen::Isometry3d T_w_c0(double time_s) const override;

 private:
  double yaw(double time_s) const;
  double speed(double time_s) const;

  double dt_s_ = 1e-3;
  std::vector<Eigen::Vector2d> xz_;  // integrated ground position every dt_s_
  double speed_mean_, speed_amp_, speed_freq_, speed_phase_;
  double yaw_amp_[3], yaw_freq_[3], yaw_phase_[3];
  double pitch_amp_, roll_amp_, bob_freq_;
};

/// Six-degree-of-freedom hand-held or drone-like motion (EuRoC): a Lissajous-like path inside a box
/// around `centre_w`, looking at a slowly wandering target, with roll.
class HandheldTrajectory : public Trajectory {
 public:
  HandheldTrajectory(uint64_t seed, const Eigen::Vector3d& centre_w, const Eigen::Vector3d& amplitude_m);
  Eigen::Isometry3d T_w_c0(double time_s) const override;

 private:
  Eigen::Vector3d centre_, amplitude_;
  Eigen::Vector3d freq_[2], phase_[2];
  Eigen::Vector3d look_freq_, look_phase_;
  double roll_amp_, roll_freq_, roll_phase_;
};

/// Positions of cam0 sampled every `step_s` over [start_s, end_s] (for placing scene objects).
std::vector<Eigen::Vector3d> sample_positions(const Trajectory& trajectory, double start_s, double end_s,
                                              double step_s);

}  // namespace sfvo::dataset::synthetic
