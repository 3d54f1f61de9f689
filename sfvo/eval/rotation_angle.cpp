#include "sfvo/eval/rotation_angle.h"

#include <cmath>

namespace sfvo::eval {

double rotation_angle_rad(const Eigen::Matrix3d& R) {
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
  if (!(norm > 0.0)) return 0.0;
  q /= norm;
  return 2.0 * std::atan2(q.head<3>().norm(), std::abs(q(3)));
}

}  // namespace sfvo::eval
