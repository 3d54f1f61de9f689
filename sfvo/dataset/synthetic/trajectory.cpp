#include "sfvo/dataset/synthetic/trajectory.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include "sfvo/dataset/synthetic/random_draw.h"

namespace sfvo::dataset::synthetic {
namespace {

constexpr double kCameraHeightM = 1.65;
constexpr double kTwoPi = 6.283185307179586;

// Camera rotation whose z axis is `forward` and whose y axis is as close to world-down as possible.
Eigen::Matrix3d look_rotation(const Eigen::Vector3d& forward) {
  const Eigen::Vector3d z = forward.normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z);
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return R;
}

}  // namespace

CarTrajectory::CarTrajectory(uint64_t seed, double duration_s) {
  if (!(duration_s > 0.0) || duration_s > 1e5) throw std::invalid_argument("CarTrajectory: duration_s must be in (0, 1e5]");
  std::mt19937_64 rng(seed * 2654435761u + 17u);
  speed_mean_ = uniform(rng, 6.0, 9.0);
  speed_amp_ = uniform(rng, 0.5, 2.0);
  speed_freq_ = uniform(rng, 0.1, 0.3);
  speed_phase_ = uniform(rng, 0.0, kTwoPi);
  for (int k = 0; k < 3; ++k) {
    yaw_amp_[k] = uniform(rng, 0.05, 0.35) / (k + 1);
    yaw_freq_[k] = uniform(rng, 0.05, 0.25) * (k + 1);
    yaw_phase_[k] = uniform(rng, 0.0, kTwoPi);
  }
  pitch_amp_ = uniform(rng, 0.002, 0.008);
  roll_amp_ = uniform(rng, 0.002, 0.008);
  bob_freq_ = uniform(rng, 1.0, 2.0);
  // Midpoint integration of the ground path; the pose is then a pure function of time.
  const size_t n = static_cast<size_t>(std::ceil(duration_s / dt_s_)) + 2;
  xz_.reserve(n);
  Eigen::Vector2d p(0.0, 0.0);
  xz_.push_back(p);
  for (size_t i = 1; i < n; ++i) {
    const double tm = (static_cast<double>(i) - 0.5) * dt_s_;
    const double psi = yaw(tm);
    p += dt_s_ * speed(tm) * Eigen::Vector2d(std::sin(psi), std::cos(psi));
    xz_.push_back(p);
  }
}

double CarTrajectory::yaw(double t) const {
  double psi = 0.0;
  for (int k = 0; k < 3; ++k) psi += yaw_amp_[k] * (std::sin(yaw_freq_[k] * t + yaw_phase_[k]) - std::sin(yaw_phase_[k]));
  return psi;
}

double CarTrajectory::speed(double t) const { return speed_mean_ + speed_amp_ * std::sin(speed_freq_ * t + speed_phase_); }

Eigen::Isometry3d CarTrajectory::T_w_c0(double t) const {
  Eigen::Vector2d xz;
  const double last_t = static_cast<double>(xz_.size() - 1) * dt_s_;
  if (t <= 0.0) {
    const double psi = yaw(0.0);
    xz = xz_.front() + t * speed(0.0) * Eigen::Vector2d(std::sin(psi), std::cos(psi));
  } else if (t >= last_t) {
    const double psi = yaw(last_t);
    xz = xz_.back() + (t - last_t) * speed(last_t) * Eigen::Vector2d(std::sin(psi), std::cos(psi));
  } else {
    const double s = t / dt_s_;
    const size_t i = static_cast<size_t>(s);
    const double a = s - static_cast<double>(i);
    xz = (1.0 - a) * xz_[i] + a * xz_[i + 1];
  }
  const double psi = yaw(t);
  const double pitch = pitch_amp_ * std::sin(bob_freq_ * kTwoPi * t * 0.5);
  const double roll = roll_amp_ * std::sin(bob_freq_ * kTwoPi * t * 0.37 + 1.0);
  const double bob = 0.01 * std::sin(bob_freq_ * kTwoPi * t * 0.61);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(xz.x(), -kCameraHeightM + bob, xz.y());
  return T;
}

HandheldTrajectory::HandheldTrajectory(uint64_t seed, const Eigen::Vector3d& centre_w, const Eigen::Vector3d& amplitude_m)
    : centre_(centre_w), amplitude_(amplitude_m) {
  std::mt19937_64 rng(seed * 40503u + 3u);
  for (int k = 0; k < 2; ++k) {
    for (int a = 0; a < 3; ++a) {
      freq_[k][a] = uniform(rng, 0.25, 0.6) * (1.0 + 1.7 * k);
      phase_[k][a] = uniform(rng, 0.0, kTwoPi);
    }
  }
  for (int a = 0; a < 3; ++a) {
    look_freq_[a] = uniform(rng, 0.1, 0.3);
    look_phase_[a] = uniform(rng, 0.0, kTwoPi);
  }
  roll_amp_ = uniform(rng, 0.05, 0.2);
  roll_freq_ = uniform(rng, 0.3, 0.8);
  roll_phase_ = uniform(rng, 0.0, kTwoPi);
}

Eigen::Isometry3d HandheldTrajectory::T_w_c0(double t) const {
  Eigen::Vector3d p = centre_;
  for (int k = 0; k < 2; ++k) {
    const double weight = k == 0 ? 0.8 : 0.2;
    for (int a = 0; a < 3; ++a) p[a] += weight * amplitude_[a] * std::sin(freq_[k][a] * t + phase_[k][a]);
  }
  // The target wanders on a wide ellipse around the centre, so the camera sweeps the walls.
  Eigen::Vector3d target = centre_;
  target.x() += 3.0 * amplitude_.x() * std::sin(look_freq_.x() * t + look_phase_.x());
  target.y() += 0.5 * amplitude_.y() * std::sin(look_freq_.y() * t + look_phase_.y());
  target.z() += 3.0 * amplitude_.z() * std::cos(look_freq_.x() * t + look_phase_.x());
  const Eigen::Matrix3d R = look_rotation(target - p) *
                            Eigen::AngleAxisd(roll_amp_ * std::sin(roll_freq_ * t + roll_phase_), Eigen::Vector3d::UnitZ())
                                .toRotationMatrix();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

std::vector<Eigen::Vector3d> sample_positions(const Trajectory& trajectory, double start_s, double end_s, double step_s) {
  std::vector<Eigen::Vector3d> out;
  for (double t = start_s; t <= end_s + 1e-9; t += step_s) out.push_back(trajectory.T_w_c0(t).translation());
  return out;
}

}  // namespace sfvo::dataset::synthetic
