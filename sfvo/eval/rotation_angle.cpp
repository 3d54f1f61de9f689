#include "sfvo/eval/rotation_angle.h"

#include <cmath>

namespace sfvo::eval {

namespace {

// The unit quaternion (x, y, z, w) of R with w >= 0, or zero for a matrix with none (all NaN).
Eigen::Vector4d unit_quaternion(const Eigen::Matrix3d& R) {
  // Build the quaternion from the largest of (R00, R11, R22, trace): its component is then the
  // largest, so the division-free formulas below never lose it to cancellation.
  const double trace = R.trace();
  const double decision[4] = {R(0, 0), R(1, 1), R(2, 2), trace};
  int choice = 0;
  for (int i = 1; i < 4; ++i)
    if (decision[i] > decision[choice]) choice = i;
  Eigen::Vector4d q;  // x, y, z, w
  if (choice == 3) {
    q << R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1), 1.0 + trace;
  } else {
    const int i = choice, j = (i + 1) % 3, k = (j + 1) % 3;
    q(i) = 1.0 - trace + 2.0 * R(i, i);
    q(j) = R(j, i) + R(i, j);
    q(k) = R(k, i) + R(i, k);
    q(3) = R(k, j) - R(j, k);
  }
  const double norm = q.norm();
  if (!(norm > 0.0)) return Eigen::Vector4d::Zero();
  q /= norm;
  return q(3) < 0.0 ? Eigen::Vector4d(-q) : q;
}

}  // namespace

double rotation_angle_rad(const Eigen::Matrix3d& R) {
  const Eigen::Vector4d q = unit_quaternion(R);
  return 2.0 * std::atan2(q.head<3>().norm(), q(3));
}

Eigen::Vector3d rotation_vector_rad(const Eigen::Matrix3d& R) {
  const Eigen::Vector4d q = unit_quaternion(R);
  const double sine = q.head<3>().norm();
  if (!(sine > 0.0)) return Eigen::Vector3d::Zero();
  return q.head<3>() * (2.0 * std::atan2(sine, q(3)) / sine);
}

}  // namespace sfvo::eval
