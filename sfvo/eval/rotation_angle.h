#pragma once

#include <Eigen/Core>

namespace sfvo::eval {

/// Angle of the rotation R in radians, in [0, pi], computed through the unit quaternion of R
/// (Shepperd's branch choice, then 2 atan2(|q_xyz|, |q_w|)). This is stable at every angle, unlike
/// acos((tr R - 1) / 2) near 0 and pi, and for a matrix that is only nearly orthonormal (poses
/// stored in float precision) it gives the same angle as scipy's Rotation.from_matrix, which evo uses.
double rotation_angle_rad(const Eigen::Matrix3d& R);

/// Rotation vector of R (unit axis times angle, radians, angle in [0, pi]) through the same
/// quaternion: its components say about which axis a rotation error lies.
Eigen::Vector3d rotation_vector_rad(const Eigen::Matrix3d& R);

}  // namespace sfvo::eval
