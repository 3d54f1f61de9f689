#include <catch2/catch.hpp>

#include <cmath>

#include "sfvo/loss/pose_loss.h"
#include "tests/support.h"

using sfvo::loss::rotation_angle;

namespace {

using sfvo::test::kF64;

// Rotation by `angle` about the unit `axis` (Rodrigues), [3, 3] float64.
torch::Tensor rotation(double angle, std::array<double, 3> axis) {
  const double n = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  const double x = axis[0] / n, y = axis[1] / n, z = axis[2] / n, c = std::cos(angle), s = std::sin(angle);
  const double C = 1 - c;
  return torch::tensor({x * x * C + c, x * y * C - z * s, x * z * C + y * s,  //
                        y * x * C + z * s, y * y * C + c, y * z * C - x * s,  //
                        z * x * C - y * s, z * y * C + x * s, z * z * C + c},
                       kF64)
      .view({3, 3});
}

}  // namespace

TEST_CASE("translation loss is the batch mean of the L1 distance", "[loss][pose]") {
  const torch::Tensor t_pred = torch::tensor({1.0, 2.0, 3.0, 0.0, 0.0, 0.0}, kF64).view({2, 3});
  const torch::Tensor t_gt = torch::tensor({1.5, 2.0, 2.0, 0.0, -1.0, 0.0}, kF64).view({2, 3});
  // By hand: (0.5 + 0 + 1) and (0 + 1 + 0), mean 1.25.
  CHECK(sfvo::loss::translation_loss(t_pred, t_gt).item<double>() == Approx(1.25).epsilon(1e-15));
}

TEST_CASE("rotation loss of a 30 degree rotation about z is pi / 6", "[loss][pose]") {
  const torch::Tensor R_pred = rotation(M_PI / 6, {0, 0, 1}).unsqueeze(0);
  const torch::Tensor R_gt = torch::eye(3, kF64).unsqueeze(0);
  CHECK(sfvo::loss::rotation_loss(R_pred, R_gt).item<double>() == Approx(0.5235987756).epsilon(1e-10));
  // R_pred^T R_gt, not R_pred R_gt^T: both give the same angle, so also check a composite batch.
  const torch::Tensor R_a = torch::stack({rotation(0.3, {1, 2, 3}), rotation(2.5, {0, 1, 0})});
  const torch::Tensor R_b = torch::stack({rotation(0.3, {1, 2, 3}).matmul(rotation(0.2, {3, -1, 1})),
                                          rotation(2.5, {0, 1, 0}).matmul(rotation(1.0, {1, 0, 0}))});
  const torch::Tensor angles = rotation_angle(R_a, R_b);
  CHECK(angles[0].item<double>() == Approx(0.2).epsilon(1e-12));
  CHECK(angles[1].item<double>() == Approx(1.0).epsilon(1e-12));
}

TEST_CASE("rotation angle has finite gradients at exactly 0 and pi", "[loss][pose]") {
  for (const torch::Tensor& R : {torch::eye(3, kF64), rotation(M_PI, {1, 0, 0}), rotation(M_PI, {1, 1, 1})}) {
    const torch::Tensor R_pred = R.unsqueeze(0).clone().requires_grad_(true);
    const torch::Tensor angle = rotation_angle(R_pred, torch::eye(3, kF64).unsqueeze(0));
    angle.sum().backward();
    CHECK(torch::isfinite(angle).all().item<bool>());
    CHECK(torch::isfinite(R_pred.grad()).all().item<bool>());
  }
  // float32, as training runs: the same holds.
  for (const torch::Tensor& R : {torch::eye(3, kF64), rotation(M_PI, {0, 1, 0})}) {
    const torch::Tensor R_pred = R.to(torch::kFloat32).unsqueeze(0).requires_grad_(true);
    const torch::Tensor angle = rotation_angle(R_pred, torch::eye(3).unsqueeze(0));
    angle.sum().backward();
    CHECK(torch::isfinite(angle).all().item<bool>());
    CHECK(torch::isfinite(R_pred.grad()).all().item<bool>());
  }
  const torch::Tensor at_pi = rotation_angle(rotation(M_PI, {1, 1, 1}).unsqueeze(0), torch::eye(3, kF64).unsqueeze(0));
  CHECK(at_pi.item<double>() == Approx(M_PI).epsilon(1e-7));
}

TEST_CASE("rotation angle gradients match central differences away from 0", "[loss][pose]") {
  const torch::Tensor R_gt = rotation(0.4, {0.2, -1.0, 0.5}).unsqueeze(0);
  for (double angle : {1e-4, 0.1, 1.0, 3.0}) {
    const torch::Tensor R0 = R_gt[0].matmul(rotation(angle, {1.0, 0.3, -0.7})).unsqueeze(0);
    const torch::Tensor R_pred = R0.clone().requires_grad_(true);
    rotation_angle(R_pred, R_gt).sum().backward();
    const torch::Tensor analytic = R_pred.grad();
    const double h = 1e-7;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        torch::Tensor plus = R0.clone(), minus = R0.clone();
        plus[0][i][j] += h;
        minus[0][i][j] -= h;
        const double numeric =
            (rotation_angle(plus, R_gt).item<double>() - rotation_angle(minus, R_gt).item<double>()) / (2 * h);
        CHECK(analytic[0][i][j].item<double>() == Approx(numeric).margin(1e-6).epsilon(1e-5));
      }
  }
}
